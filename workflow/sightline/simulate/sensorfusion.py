"""Writer of Sensor Fusion app logs (formats.md section 1), with the app's quirks.

One sample per line, TAB-separated, no header: ``<timestamp_ms> <TAG> <v1> <v2> ...``.
Numbers are Java float text (``Float.toString`` for the sensor values, which are ``float``
in Android; ``Double.toString`` for GPS, which is ``double``): shortest round-trip digits,
at least one digit after the point, exponent form ``4.02E-4`` below 1e-3 and from 1e7.

Realism added here (each a parameter of the ``log`` section): NaN bursts in IMU samples,
repeated stamps within a tag, exact duplicate lines, lines written in arrival order (so a MAG
line may carry an earlier stamp than the ACC line before it), an optional truncated last line.
``.gz`` logs are written with ``mtime=0`` and no file name, so the bytes are reproducible.
"""

from __future__ import annotations

import gzip
import io
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

IMU_TAGS = ("ACC", "GYR", "MAG")


def java_float_text(value: float, double: bool = False) -> str:
    """Java ``Float.toString`` (or ``Double.toString`` with ``double=True``) of a value.

    >>> java_float_text(4.02e-4), java_float_text(9.80665), java_float_text(1.0)
    ('4.02E-4', '9.80665', '1.0')
    """
    v = np.float64(value) if double else np.float32(value)
    if np.isnan(v):
        return "NaN"
    if np.isinf(v):
        return "Infinity" if v > 0 else "-Infinity"
    if v == 0:
        return "-0.0" if np.signbit(v) else "0.0"
    mant, exp_text = np.format_float_scientific(v, unique=True, trim="-").split("e")
    exp = int(exp_text)
    sign = "-" if mant.startswith("-") else ""
    digits = mant.lstrip("-").replace(".", "")
    if -3 <= exp < 7:
        if exp >= 0:
            whole = digits[: exp + 1].ljust(exp + 1, "0")
            frac = digits[exp + 1 :] or "0"
        else:
            whole, frac = "0", "0" * (-exp - 1) + digits
        return f"{sign}{whole}.{frac}"
    return f"{sign}{digits[0]}.{digits[1:] or '0'}E{exp}"


@dataclass
class Stream:
    """One tag's samples: integer stamps (ms) and values (N, k)."""

    tag: str
    stamps_ms: NDArray[np.int64]
    values: NDArray[np.float64]
    double: bool = False  # GPS values are Java doubles


@dataclass
class LogStats:
    """What the writer did to a log (recorded in the truth file)."""

    lines: dict[str, int] = field(default_factory=dict)
    nan_samples: dict[str, int] = field(default_factory=dict)
    repeated_stamps: dict[str, int] = field(default_factory=dict)
    duplicate_lines: int = 0
    out_of_order_lines: int = 0
    truncated_last_line: bool = False


def _nan_mask(rng: np.random.Generator, n: int, fraction: float, burst_mean: float) -> NDArray:
    """Boolean mask (n,) of NaN samples in bursts, about ``fraction`` of them."""
    mask = np.zeros(n, bool)
    if fraction <= 0 or n == 0:
        return mask
    n_bursts = rng.poisson(fraction * n / max(burst_mean, 1.0))
    starts = rng.integers(0, n, n_bursts)
    lengths = 1 + rng.poisson(max(burst_mean - 1.0, 0.0), n_bursts)
    for s, ln in zip(starts, lengths, strict=True):
        mask[s : s + ln] = True
    return mask


def render_log(
    rng: np.random.Generator, streams: list[Stream], p: dict[str, Any]
) -> tuple[bytes, LogStats]:
    """Text of a log (bytes, UTF-8) from the streams, with the ``log`` section's quirks."""
    stats = LogStats()
    stamps, arrival, texts, tags = [], [], [], []
    for s in streams:
        n = s.stamps_ms.size
        values = np.array(s.values, float)
        st = s.stamps_ms.astype(np.int64).copy()
        if s.tag in IMU_TAGS:
            nan = _nan_mask(rng, n, p["nan_fraction"], p["nan_burst_mean"])
            values[nan] = np.nan
            stats.nan_samples[s.tag] = int(nan.sum())
            rep = np.flatnonzero(rng.random(n) < p["dup_stamp_prob"])
            rep = rep[rep > 0]
            st[rep] = st[rep - 1]
            stats.repeated_stamps[s.tag] = int(rep.size)
        lo, hi = p["latency_ms"].get(s.tag, [0.0, 0.0])
        arr = np.maximum.accumulate(st + rng.uniform(lo, hi, n))  # per-tag order is kept
        dup = rng.random(n) < p["dup_line_prob"]
        cache: dict[float, str] = {}
        for k in range(n):
            parts = []
            for v in values[k]:
                key = float(v)
                txt = cache.get(key) if not np.isnan(key) else "NaN"
                if txt is None:
                    txt = java_float_text(key, double=s.double)
                    cache[key] = txt
                parts.append(txt)
            line = f"{st[k]}\t{s.tag}\t" + "\t".join(parts)
            copies = 2 if dup[k] else 1
            for _ in range(copies):
                stamps.append(st[k])
                arrival.append(arr[k])
                texts.append(line)
                tags.append(s.tag)
        stats.lines[s.tag] = n + int(dup.sum())
        stats.duplicate_lines += int(dup.sum())
    order = np.argsort(np.asarray(arrival), kind="stable")
    ordered_stamps = np.asarray(stamps)[order]
    stats.out_of_order_lines = int(np.sum(ordered_stamps[1:] < ordered_stamps[:-1]))
    lines = [texts[i] for i in order]
    body = "\n".join(lines) + "\n"
    if p["truncate_last_line"] and lines:
        last = lines[-1]
        body = "\n".join(lines[:-1]) + "\n" + last[: max(len(last) // 2, 1)]
        stats.truncated_last_line = True
    return body.encode("utf-8"), stats


def write_bytes(path: Path, data: bytes) -> None:
    """Write a log; a ``.gz`` name is gzip-compressed with a reproducible header."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix == ".gz":
        buf = io.BytesIO()
        with gzip.GzipFile(fileobj=buf, mode="wb", mtime=0, filename="", compresslevel=9) as gz:
            gz.write(data)
        data = buf.getvalue()
    path.write_bytes(data)
