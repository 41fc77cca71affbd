"""Clock agreement between the streams of one log (check 7 of ``sightline.validation.streams``).

The inertial streams must start and end together within ``clock_disagreement_s``; GPS must
overlap them (its first fix may come late). The reference is the largest group of inertial
streams that agree with each other. A stream offset from the reference by a constant is
detected; when the offset is within the tolerance of exactly 2^k s (k >= the configured
minimum, e.g. 2^17 s = 131 072 s) and ``correct_power_of_two_offsets`` is true, the stream is
to be shifted by exactly 2^k s; any other disagreement makes the log unusable (misaligned
streams are never fused silently).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import polars as pl

from sightline.io.canonical import IMU_STREAMS, STREAM_NAMES
from sightline.settings.validation import Validation

#: tie-break order of the inertial streams when two reference groups are as large
REFERENCE_PRIORITY = ("gyr", "mag", "acc", "ori")

Span = tuple[float, float]


def span(df: pl.DataFrame) -> Span | None:
    """``(first, last)`` of ``t_s`` in seconds, or None for an empty frame."""
    if df.height == 0:
        return None
    return float(df["t_s"].min()), float(df["t_s"].max())


def power_of_two(offset_s: float, tol_s: float, min_exp: int) -> float | None:
    """The signed 2^k s (k >= ``min_exp``) within ``tol_s`` of ``offset_s``, else None."""
    if not math.isfinite(offset_s) or abs(offset_s) < 2.0**min_exp - tol_s:
        return None
    k = round(math.log2(abs(offset_s)))
    for kk in (k - 1, k, k + 1):
        if kk >= min_exp and abs(abs(offset_s) - 2.0**kk) <= tol_s:
            return math.copysign(2.0**kk, offset_s)
    return None


def _exponent(p2: float) -> int:
    return int(round(math.log2(abs(p2))))


def _agrees(stream: str, sp: Span, ref: Span, thr: float) -> bool:
    if stream == "gps":  # GPS must overlap the inertial span (first fix may come late)
        return sp[0] <= ref[1] + thr and sp[1] >= ref[0] - thr
    return abs(sp[0] - ref[0]) <= thr and abs(sp[1] - ref[1]) <= thr


def _overlaps(a: Span, b: Span) -> bool:
    return a[0] <= b[1] and a[1] >= b[0]


def reference_span(spans: Mapping[str, Span], imu: Sequence[str], thr: float) -> tuple[list, Span]:
    """The reference group of inertial streams and its span (medians of starts and ends, s).

    The group is the largest set of inertial streams agreeing with one of them within
    ``thr`` s; on a tie the first in :data:`REFERENCE_PRIORITY` order.
    """
    groups = [
        [s for s in imu if _agrees(s, spans[s], spans[c], thr)]
        for c in sorted(imu, key=REFERENCE_PRIORITY.index)
    ]
    ref_group = max(groups, key=len)  # first of the largest: priority order breaks ties
    ref = (
        float(np.median([spans[s][0] for s in ref_group])),
        float(np.median([spans[s][1] for s in ref_group])),
    )
    return ref_group, ref


@dataclass
class StreamClock:
    """One stream's clock verdict: its report entry and at most one message."""

    entry: dict[str, Any]
    correction_s: float | None = None  # seconds to subtract from the stream's t_s
    problem: str | None = None
    warning: str | None = None


def _exact_offset(stream: str, sp: Span, ref: Span, thr: float, min_exp: int) -> tuple:
    """``(constant, offset_s, p2)`` of a stream that disagrees with the reference.

    ``constant``: the start and end offsets agree (GPS: always); ``offset_s``: their mean
    (GPS: the start offset); ``p2``: the exact signed power of two that realigns the stream,
    or None.
    """
    ds, de = sp[0] - ref[0], sp[1] - ref[1]
    constant = stream == "gps" or abs(ds - de) <= thr
    offset = 0.5 * (ds + de) if stream != "gps" else ds
    if constant:
        for cand in (ds, de) if stream == "gps" else (offset,):
            p2 = power_of_two(cand, thr, min_exp)
            if p2 is not None and _agrees(stream, (sp[0] - p2, sp[1] - p2), ref, thr):
                return constant, offset, p2
    return constant, offset, None


def _disagreeing(
    stream: str, entry: dict[str, Any], ref: Span, ref_names: str, limits: Validation
) -> StreamClock:
    """The verdict on a stream outside the reference's tolerance: corrected, or why not."""
    thr = float(limits.clock_disagreement_s)
    sp = (entry["start_s"], entry["end_s"])
    name = STREAM_NAMES[stream]
    constant, offset, p2 = _exact_offset(
        stream, sp, ref, thr, int(limits.power_of_two_min_exponent)
    )
    if p2 is not None and limits.correct_power_of_two_offsets:
        k = _exponent(p2)
        entry.update(status="corrected", offset_s=offset, correction_s=-p2, power_of_two=k)
        return StreamClock(
            entry,
            correction_s=p2,
            warning=f"{name} stamps were offset by {offset:+.3f} s from {ref_names}: "
            f"corrected by exactly {-p2:+.0f} s (2^{k} s)",
        )
    if constant or not _overlaps(sp, ref):
        entry.update(status="disagrees", offset_s=offset)
        hint = (
            f" (exactly 2^{_exponent(p2)} s, but correct_power_of_two_offsets is false)"
            if p2 is not None
            else ""
        )
        return StreamClock(
            entry,
            problem=f"clock disagreement: {name} is offset by {offset:+.3f} s from "
            f"{ref_names}{hint}; misaligned streams are not fused",
        )
    entry["status"] = "span_mismatch"
    return StreamClock(
        entry,
        warning=f"{name} spans {sp[0]:.3f}..{sp[1]:.3f} s, the reference "
        f"{ref_names} {ref[0]:.3f}..{ref[1]:.3f} s (started late or stopped early; "
        "not a constant clock offset)",
    )


def stream_clock(
    stream: str, sp: Span, ref_group: Sequence[str], ref: Span, limits: Validation
) -> StreamClock:
    """The clock verdict of one stream against the reference group and span."""
    entry: dict[str, Any] = {"start_s": sp[0], "end_s": sp[1]}
    entry["start_offset_s"], entry["end_offset_s"] = sp[0] - ref[0], sp[1] - ref[1]
    if stream in ref_group:
        entry["status"] = "reference"
    elif _agrees(stream, sp, ref, float(limits.clock_disagreement_s)):
        entry["status"] = "ok"
    else:
        return _disagreeing(stream, entry, ref, "/".join(ref_group), limits)
    return StreamClock(entry)


def check_clocks(
    streams: Mapping[str, pl.DataFrame], limits: Validation, skip: Sequence[str] = ()
) -> tuple[dict[str, float], dict[str, Any], list[str], list[str]]:
    """Compare the streams' time spans; find constant offsets and exact power-of-two ones.

    Parameters
    ----------
    streams : mapping str -> DataFrame
        Canonical frames with ``t_s`` (s); empty ones and those in ``skip`` are left out.
    limits : Validation
        ``clock_disagreement_s``, ``power_of_two_min_exponent``,
        ``correct_power_of_two_offsets`` of the config section ``validation``.
    skip : sequence of str
        Streams not on the log's clock (foreign time base).

    Returns
    -------
    corrections, report, problems, warnings
        ``corrections``: seconds to subtract from a stream's ``t_s``; ``report``: reference
        streams, spans and per-stream status (``reference``, ``ok``, ``corrected``,
        ``span_mismatch``, ``disagrees``).
    """
    thr = float(limits.clock_disagreement_s)
    spans = {s: span(df) for s, df in streams.items() if s not in skip and df.height}
    imu = [s for s in IMU_STREAMS if s in spans]
    report: dict[str, Any] = {"threshold_s": thr, "streams": {}}
    corrections: dict[str, float] = {}
    problems: list[str] = []
    warnings: list[str] = []
    if not imu:
        report["reference"] = []
        for s, sp in spans.items():
            report["streams"][s] = {"start_s": sp[0], "end_s": sp[1], "status": "ok"}
        return corrections, report, problems, warnings
    ref_group, ref = reference_span(spans, imu, thr)
    report["reference"] = ref_group
    report["reference_span_s"] = list(ref)
    for s, sp in spans.items():
        verdict = stream_clock(s, sp, ref_group, ref, limits)
        if verdict.correction_s is not None:
            corrections[s] = verdict.correction_s
        problems += [verdict.problem] if verdict.problem else []
        warnings += [verdict.warning] if verdict.warning else []
        report["streams"][s] = verdict.entry
    return corrections, report, problems, warnings
