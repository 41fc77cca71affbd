"""Validation of canonical streams: what is dropped, what is repaired, whether the log serves.

``validate_streams`` takes the streams a reader produced (``sightline.io``) and returns the
validated streams, one row per dropped or repaired source line (with its reason), and a
JSON-able report. Checks, in order, per stream:

1. **structure**: the pandera model of the stream (``sightline.validation.models``);
2. **time base**: a row whose stamp is Unix time in a since-boot stream (or the reverse) is
   dropped (``time_base_outlier``); a whole stream on another base than the inertial streams
   (e.g. Unix-ms GPS in a boot-ms log) cannot be placed on the log's clock: the session fails
   (``foreign_time_base: fail``, default) or the stream is aligned by its first sample and
   flagged (``align_start``);
3. **order**: rows are sorted by time; rows whose stamp is earlier than a previous row of
   the same stream are counted and recorded as repaired (``out_of_order``);
4. **duplicates**: exact duplicates (same stamp, same values) are dropped (``duplicate``),
   keeping the first; equal stamps with different values are kept and counted;
5. **physical ranges** (pandera checks named after the reason): accelerometer norm,
   gyroscope rate, magnetometer magnitude, latitude, longitude, altitude, GPS accuracy,
   exact (0, 0) fixes, quaternion norm; then **GPS outliers**
   (:mod:`sightline.validation.gps`): a fix beyond a robust distance bound of the others
   (``gps_outlier_distance``) or implying a move faster than ``gps_max_speed_mps`` plus a
   jitter allowance (``gps_outlier_speed``) is dropped;
6. **NaN**: rows holding a NaN are *kept* (the calibrate stage fills them with the last valid
   value, report Section 4.1) and counted per column; a required stream with more than
   ``max_nan_fraction`` NaN rows is not usable;
7. **clock agreement between streams** (:mod:`sightline.validation.clocks`): the inertial
   streams must start and end together within ``clock_disagreement_s`` (GPS must overlap
   them). A stream offset by a constant is detected; when the offset is within the tolerance
   of exactly 2^k s (k >= the configured minimum, e.g. 2^17 s = 131 072 s) and
   ``correct_power_of_two_offsets`` is true, its ``t_s`` is shifted by exactly 2^k s and every
   row is recorded as repaired (``clock_offset_corrected``); any other disagreement makes the
   log unusable: misaligned streams are never fused silently;
8. **rate and gaps**: median and mean sampling rate, gaps longer than the threshold;
9. **window and counts**: each required stream must have ``min_samples`` finite samples inside
   the session's ``window_s``; GPS fixes are counted (per provider).

After the clock checks ``t_s`` is re-zeroed on the earliest validated sample; the report gives
the shift and the raw stamp of ``t_s = 0`` (``t0_raw``).

Per session kind, ``kind_overrides`` may replace limits: a magnetometer sweep's raw readings
carry the phone's hard-iron offset, which in some orientations nearly cancels the Earth's
field (the bundled sweep reads down to 7.7 uT), so its lower magnitude bound is 1 uT, not 10:
dropping those readings would bias the sphere fit of the calibration.

The tables and notes of the readable report are in :mod:`sightline.validation.report`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandera.polars as pa
import polars as pl

from sightline.errors import LogError
from sightline.io.canonical import (
    REJECTED_SCHEMA,
    REQUIRED_VALUES,
    STREAM_NAMES,
    STREAMS,
    UNIX_TIME_MIN_S,
    VALUE_COLUMNS,
    empty_rejected,
)
from sightline.io.parsing import row_counts
from sightline.report.prose import prose
from sightline.settings.validation import Validation
from sightline.validation.clocks import check_clocks, span
from sightline.validation.gps import gps_outliers, outlier_warnings
from sightline.validation.models import STREAM_MODELS, failing_rows, range_schema, validated_schema

KINDS = ("field_test", "magnetometer_sweep", "gyro_stationary", "gps_static")


def kind_limits(limits: Validation, kind: str) -> Validation:
    """The limits of one session kind: ``limits`` with ``kind_overrides.<kind>`` applied.

    Parameters
    ----------
    limits : Validation
        The config section ``validation``.
    kind : str
        Session kind (one of :data:`KINDS`); a kind without overrides keeps the general limits.

    Returns
    -------
    Validation
        ``limits`` with each limit the kind's override gives replaced (same keys and units).
    """
    override = getattr(limits.kind_overrides, kind) if kind in KINDS else None
    if override is None:
        return limits
    given = {f.name: getattr(override, f.name) for f in dataclasses.fields(override)}
    return dataclasses.replace(limits, **{k: v for k, v in given.items() if v is not None})


def required_streams(limits: Validation, kind: str) -> list[str]:
    """The streams a session of ``kind`` needs (``validation.required_streams``; [] if unknown)."""
    return list(getattr(limits.required_streams, kind)) if kind in KINDS else []


@dataclass
class ValidationResult:
    """Validated streams, rejected/repaired rows (``text`` empty until filled), the report."""

    streams: dict[str, pl.DataFrame]
    rejected: pl.DataFrame
    report: dict[str, Any]
    problems: list[str] = field(default_factory=list)

    @property
    def usable(self) -> bool:
        return not self.problems


def _finite_rows(stream: str) -> pl.Expr:
    return pl.all_horizontal([pl.col(c).is_finite() for c in REQUIRED_VALUES[stream]])


def _rows(stream: str, df: pl.DataFrame, reason: str, action: str) -> pl.DataFrame:
    return df.select(
        pl.lit(stream).alias("stream"),
        pl.col("line"),
        pl.lit(reason).alias("reason"),
        pl.lit(action).alias("action"),
        pl.lit("").alias("text"),
    )


def _reason_counts(rej: pl.DataFrame, action: str) -> dict[str, int]:
    return row_counts(rej.filter(pl.col("action") == action), "reason")


def _base_mask(df: pl.DataFrame, unit_s: float, base: str) -> pl.Series:
    unix = df["t_raw"] * unit_s > UNIX_TIME_MIN_S
    return unix if base == "unix" else ~unix


def _stream_base(df: pl.DataFrame, unit_s: float) -> str:
    unix = int((df["t_raw"] * unit_s > UNIX_TIME_MIN_S).sum())
    return "unix" if unix > df.height - unix else "boot"


def _clean_stream(
    stream: str,
    df: pl.DataFrame,
    unit_s: float,
    log_base: str,
    limits: Validation,
) -> tuple[pl.DataFrame, list[pl.DataFrame], dict[str, Any]]:
    """Steps 2-5 for one stream: time-base outliers, order, duplicates, ranges."""
    rej: list[pl.DataFrame] = []
    stats: dict[str, Any] = {"rows_read": df.height}
    df = df.sort("line")
    stream_base = _stream_base(df, unit_s) if df.height else log_base
    stats["time_base"] = stream_base
    if df.height:
        keep = _base_mask(df, unit_s, stream_base)
        rej.append(_rows(stream, df.filter(~keep), "time_base_outlier", "dropped"))
        df = df.filter(keep)
    # order: a row earlier than some previous row of the stream (in file order)
    prev_max = df["t_raw"].cum_max().shift(1)
    late = (df["t_raw"] < prev_max).fill_null(False)
    stats["out_of_order"] = int(late.sum())
    rej.append(_rows(stream, df.filter(late), "out_of_order", "repaired"))
    df = df.sort("t_raw", "line")
    # exact duplicates: same stamp and values; keep the first line
    values = list(VALUE_COLUMNS[stream])
    key = pl.struct("t_raw", *values)
    dup = df.select(key.is_first_distinct().not_()).to_series()
    rej.append(_rows(stream, df.filter(dup), "duplicate", "dropped"))
    df = df.filter(~dup)
    stats["same_time_different_values"] = int(df["t_raw"].is_duplicated().sum())
    # physical ranges (pandera checks named after the reason)
    if df.height:
        fails = failing_rows(range_schema(stream, limits), df)
        if fails.height:
            idx = pl.Series("i", np.arange(df.height, dtype=np.uint32))
            tagged = df.with_columns(idx).join(fails.rename({"index": "i"}), on="i", how="left")
            for reason in fails["check"].unique().sort().to_list():
                rej.append(
                    _rows(stream, tagged.filter(pl.col("check") == reason), reason, "dropped")
                )
            df = tagged.filter(pl.col("check").is_null()).drop("i", "check")
    if stream == "gps":  # 5b. GPS outliers (sightline.validation.gps)
        masks, stats["outliers"] = gps_outliers(df, unit_s, limits)
        rej += [_rows(stream, df.filter(m), reason, "dropped") for reason, m in masks.items()]
        df = df.filter(~pl.Series(np.logical_or.reduce([*masks.values()])))
    return df, rej, stats


def _rate_and_gaps(stream: str, df: pl.DataFrame, limits: Validation) -> dict[str, Any]:
    thr = limits.gps_gap_threshold_s if stream == "gps" else limits.gap_threshold_s
    out: dict[str, Any] = {"gap_threshold_s": thr}
    if df.height < 2:
        out.update(rate_hz=None, rate_hz_mean=None, gaps=0, max_gap_s=None, gap_list=[])
        return out
    t = df["t_s"].to_numpy()
    dt = np.diff(t)
    pos = dt[dt > 0]
    duration = float(t[-1] - t[0])
    out["rate_hz"] = float(1.0 / np.median(pos)) if pos.size else None
    out["rate_hz_mean"] = float((t.size - 1) / duration) if duration > 0 else None
    big = np.flatnonzero(dt > thr)
    out["gaps"] = int(big.size)
    out["max_gap_s"] = float(dt.max())
    order = big[np.argsort(-dt[big], kind="stable")][: int(limits.max_gaps_listed)]
    out["gap_list"] = [
        {"start_s": float(t[i]), "duration_s": float(dt[i])} for i in sorted(order.tolist())
    ]
    return out


def _nan_stats(stream: str, df: pl.DataFrame) -> dict[str, Any]:
    cols = [c for c, dt in VALUE_COLUMNS[stream].items() if dt == pl.Float64]
    n = df.height
    fractions = {}
    for c in cols:
        nan = int(df[c].is_nan().sum()) if n else 0
        fractions[c] = nan / n if n else 0.0
    nan_rows = (
        int(
            df.select(pl.any_horizontal([pl.col(c).is_nan() for c in REQUIRED_VALUES[stream]]))
            .to_series()
            .sum()
        )
        if n
        else 0
    )
    return {
        "nan_fraction": fractions,
        "nan_rows": nan_rows,
        "nan_row_fraction": nan_rows / n if n else 0.0,
    }


@dataclass
class _Findings:
    """What the checks found so far: problems, warnings and rejected rows, in order."""

    problems: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    rejected: list[pl.DataFrame] = field(default_factory=lambda: [empty_rejected()])


def _cleaned(
    streams: Mapping[str, pl.DataFrame],
    unit: float,
    log_base: str,
    limits: Validation,
    source: str,
    found: _Findings,
) -> tuple[dict[str, pl.DataFrame], dict[str, dict[str, Any]]]:
    """Checks 1-5 of every stream: its pandera model, then :func:`_clean_stream`.

    Raises
    ------
    LogError
        A stream that does not match its canonical model (a reader's bug), naming ``source``.
    """
    clean: dict[str, pl.DataFrame] = {}
    stats: dict[str, dict[str, Any]] = {}
    for s in STREAMS:
        df = streams[s]
        try:
            STREAM_MODELS[s].validate(df, lazy=True)
        except (pa.errors.SchemaErrors, pa.errors.SchemaError) as exc:
            raise LogError(
                f"{source}: stream {s} does not match the canonical schema: {exc}"
            ) from exc
        clean[s], rej, stats[s] = _clean_stream(s, df, unit, log_base, limits)
        found.rejected.extend(rej)
    return clean, stats


def _foreign_streams(
    clean: dict[str, pl.DataFrame],
    stats: Mapping[str, dict[str, Any]],
    log_base: str,
    required: Sequence[str],
    limits: Validation,
    found: _Findings,
) -> list[str]:
    """Whole streams on another time base than the log's: flagged, failed or dropped.

    With ``foreign_time_base: align_start`` they are kept (aligned later by their first
    sample); otherwise a required one is a problem and an optional one is dropped from
    ``clean`` (in place). Returns the foreign streams.
    """
    foreign = [s for s in STREAMS if clean[s].height and stats[s]["time_base"] != log_base]
    for s in foreign:
        stats[s]["foreign_time_base"] = True
        if limits.foreign_time_base == "align_start":
            found.warnings.append(
                f"{STREAM_NAMES[s]} is on {stats[s]['time_base']} time, the log on {log_base} "
                "time: aligned by its first sample (foreign_time_base: align_start)"
            )
            continue
        msg = (
            f"{STREAM_NAMES[s]} stamps are {stats[s]['time_base']} time but the log's "
            f"inertial streams are {log_base} time: the streams cannot be aligned "
            "(set validation.foreign_time_base: align_start to align them by their first "
            "sample)"
        )
        if s in required:
            found.problems.append(msg)
        else:
            found.warnings.append(msg + f"; {STREAM_NAMES[s]} dropped")
            found.rejected.append(_rows(s, clean[s], "foreign_time_base", "dropped"))
            clean[s] = clean[s].clear()
    return foreign


def _clock_check(
    clean: Mapping[str, pl.DataFrame],
    foreign: Sequence[str],
    limits: Validation,
    found: _Findings,
) -> tuple[dict[str, float], dict[str, Any]]:
    """Check 7: :func:`check_clocks`, its messages and one repaired row per corrected row."""
    corrections, clock, problems, warnings = check_clocks(clean, limits, skip=foreign)
    found.problems += problems
    found.warnings += warnings
    for s in corrections:
        found.rejected.append(_rows(s, clean[s], "clock_offset_corrected", "repaired"))
    return corrections, clock


def _retimed(
    clean: dict[str, pl.DataFrame],
    corrections: Mapping[str, float],
    foreign: Sequence[str],
    info: Mapping[str, Any],
    limits: Validation,
    found: _Findings,
) -> float:
    """Set ``t_s`` (s) from ``t_raw`` exactly, in place; return the raw stamp of ``t_s = 0``.

    ``t_s`` is ``t_raw`` minus the stream's correction, from the earliest validated sample of
    the streams on the log's clock; an aligned foreign-base stream counts from its own first
    sample (and every row of it is recorded as repaired).
    """
    unit = float(info["time_unit_s"])
    offset_raw = {s: corrections.get(s, 0.0) / unit for s in STREAMS}
    starts = [
        float(clean[s]["t_raw"].min()) - offset_raw[s]
        for s in STREAMS
        if clean[s].height and s not in foreign
    ]
    t0_raw = min(starts) if starts else float(info["t0_raw"])
    for s in STREAMS:
        if not clean[s].height:
            continue
        if s in foreign and limits.foreign_time_base == "align_start":
            first = float(clean[s]["t_raw"].min())
            clean[s] = clean[s].with_columns(((pl.col("t_raw") - first) * unit).alias("t_s"))
            found.rejected.append(_rows(s, clean[s], "foreign_time_base_aligned", "repaired"))
        elif s not in foreign:
            clean[s] = clean[s].with_columns(
                ((pl.col("t_raw") - offset_raw[s] - t0_raw) * unit).alias("t_s")
            )
    return t0_raw


def _in_window(df: pl.DataFrame, win: Sequence[float] | None) -> pl.DataFrame:
    return df if win is None else df.filter(pl.col("t_s").is_between(win[0], win[1]))


def _log_span(clean: Mapping[str, pl.DataFrame]) -> tuple[float, float] | None:
    """First and last ``t_s`` (s) over every validated stream, or None when all are empty."""
    spans = [span(clean[s]) for s in STREAMS if clean[s].height]
    if not spans:
        return None
    return min(a for a, _ in spans), max(b for _, b in spans)


def _stream_entry(
    stream: str,
    df: pl.DataFrame,
    rej: pl.DataFrame,
    stats: Mapping[str, Any],
    info: Mapping[str, Any],
    limits: Validation,
    required: Sequence[str],
    win: Sequence[float] | None,
) -> dict[str, Any]:
    """The report entry of one validated stream (checks 6, 8 and 9 and the counts)."""
    mine = rej.filter(pl.col("stream") == stream)
    sp = span(df)
    entry = {
        **stats,
        "present": df.height > 0,
        "source": info.get("sources", {}).get(stream),
        "rows_validated": df.height,
        "start_s": sp[0] if sp else None,
        "end_s": sp[1] if sp else None,
        "span_s": (sp[1] - sp[0]) if sp else 0.0,
        "dropped_by_reason": _reason_counts(mine, "dropped"),
        "repaired_by_reason": _reason_counts(mine, "repaired"),
        **_nan_stats(stream, df),
        **_rate_and_gaps(stream, df, limits),
    }
    in_win = _in_window(df, win)
    entry["samples_in_window"] = int(in_win.select(_finite_rows(stream)).to_series().sum())
    entry["required"] = stream in required
    entry["min_samples"] = int(getattr(limits.min_samples, stream))
    return entry


def _usability_problems(
    stream_report: Mapping[str, Mapping[str, Any]],
    required: Sequence[str],
    kind: str,
    limits: Validation,
    win: Sequence[float] | None,
    log_span: tuple[float, float] | None,
) -> list[str]:
    """Why the required streams cannot serve: absent, all rejected, NaN, too few samples."""
    problems: list[str] = []
    lo, hi = log_span or (0.0, 0.0)
    for s in required:
        e = stream_report[s]
        if e["rows_read"] == 0:
            problems.append(
                f"no {STREAM_NAMES[s]} stream: the log has no {s} rows, and a {kind} needs "
                f"{', '.join(required)}"
            )
        elif e["rows_validated"] == 0:
            problems.append(
                f"all {e['rows_read']} {STREAM_NAMES[s]} rows were rejected "
                f"({e['dropped_by_reason']})"
            )
        else:
            if e["nan_row_fraction"] > limits.max_nan_fraction:
                problems.append(
                    f"{STREAM_NAMES[s]}: {100 * e['nan_row_fraction']:.1f} % of rows hold NaN "
                    f"(at most {100 * limits.max_nan_fraction:.0f} % allowed)"
                )
            if e["samples_in_window"] < e["min_samples"]:
                where = f"window_s {win}" if win is not None else "the log"
                problems.append(
                    f"only {e['samples_in_window']} finite {STREAM_NAMES[s]} samples in {where} "
                    f"(log spans {lo:.3f}..{hi:.3f} s); at least {e['min_samples']} needed"
                )
    if win is not None and log_span and (win[0] > hi or win[1] < lo):
        problems.append(f"window_s {win} lies outside the log ({lo:.3f}..{hi:.3f} s)")
    return problems


def _gps_summary(gps: pl.DataFrame, win: Sequence[float] | None) -> dict[str, Any]:
    """Fixes (in the window, per provider) and their median accuracy (m)."""
    acc_med = gps["accuracy_m"].drop_nulls().drop_nans()
    by_provider = {
        (r["provider"] if r["provider"] is not None else "unspecified"): int(r["len"])
        for r in gps.group_by("provider")
        .len()
        .sort("provider", nulls_last=True)
        .iter_rows(named=True)
    }
    return {
        "fixes": gps.height,
        "fixes_in_window": _in_window(gps, win).height,
        "by_provider": by_provider,
        "median_accuracy_m": float(acc_med.median()) if acc_med.len() else None,
    }


def validate_streams(
    streams: Mapping[str, pl.DataFrame],
    info: Mapping[str, Any],
    limits: Validation,
    kind: str = "field_test",
    window_s: Sequence[float] | None = None,
    source: str = "log",
) -> ValidationResult:
    """Validate the canonical streams of one log.

    Parameters
    ----------
    streams : mapping str -> DataFrame
        One canonical frame per stream (``sightline.io``), as read.
    info : mapping
        The reader's ``info`` (``time_unit_s``, ``time_base``, ``t0_raw``, ``sources``, ...).
    limits : Validation
        The config section ``validation`` (``sightline.settings.validation``).
    kind : str
        Session kind; selects the required streams and the limits of
        ``validation.kind_overrides`` (:func:`kind_limits`).
    window_s : (start, end), optional
        Analysis window in seconds from the log's start; None: the whole log.
    source : str
        The log's path, used in every message.

    Returns
    -------
    ValidationResult
        ``problems`` lists every reason the log cannot serve (each naming ``source``).
    """
    limits = kind_limits(limits, kind)
    unit = float(info["time_unit_s"])
    log_base = str(info["time_base"])
    required = required_streams(limits, kind)
    found = _Findings()
    clean, stats = _cleaned(streams, unit, log_base, limits, source, found)
    found.warnings += outlier_warnings(stats["gps"]["outliers"])
    foreign = _foreign_streams(clean, stats, log_base, required, limits, found)
    corrections, clock = _clock_check(clean, foreign, limits, found)
    t0_raw = _retimed(clean, corrections, foreign, info, limits, found)
    shift = (t0_raw - float(info["t0_raw"])) * unit
    clock["t_shift_s"] = shift
    # final pandera validation of every validated frame
    for s in STREAMS:
        clean[s] = clean[s].sort("t_s", "line")
        validated_schema(s, limits).validate(clean[s])
    rej = pl.concat([r.cast(REJECTED_SCHEMA) for r in found.rejected]).sort(
        "line", "stream", "reason"
    )
    win = list(window_s) if window_s is not None else None
    stream_report = {
        s: _stream_entry(s, clean[s], rej, stats[s], info, limits, required, win) for s in STREAMS
    }
    log_span = _log_span(clean)
    problems = found.problems + _usability_problems(
        stream_report, required, kind, limits, win, log_span
    )
    gyro = stream_report["gyr"]["present"]
    if not gyro and kind == "field_test" and "gyr" not in required:
        found.warnings.append(
            "no gyroscope: the log has no usable GYR rows; later stages run without it "
            "(accelerometer + magnetometer only)"
        )
    report = {
        "source": source,
        "kind": kind,
        "t0_s": t0_raw * unit,
        "format": info.get("format"),
        "usable": not problems,
        "problems": [f"{source}: {p}" for p in problems],
        "warnings": found.warnings,
        "required_streams": required,
        "gyroscope_present": gyro,
        "lines": {
            k: info.get(k)
            for k in ("lines", "blank_lines", "comment_lines", "tag_counts", "unknown_tags")
        },
        "time": {
            "unit_s": unit,
            "base": log_base,
            "t0_raw": t0_raw,
            "t0_s": t0_raw * unit,
            "t_shift_s": shift,
            "window_s": win,
            "log_span_s": list(log_span or (0.0, 0.0)),
        },
        "out_of_order_across_streams": _out_of_order_across(streams),
        "streams": stream_report,
        "clock": clock,
        "gps": _gps_summary(clean["gps"], win),
        "rejected_by_reason": row_counts(rej, "action", "reason"),
        "nan_policy": prose("validation", "nan_policy"),
    }
    return ValidationResult(clean, rej, report, [f"{source}: {p}" for p in problems])


def _out_of_order_across(streams: Mapping[str, pl.DataFrame]) -> int:
    """Lines whose stamp is earlier than a previous line of any canonical stream (file order).

    Streams from different files (per-stream CSV) are not comparable; the count is then 0.
    """
    frames = [df.select("line", "t_raw") for df in streams.values() if df.height]
    if not frames:
        return 0
    allrows = pl.concat(frames).sort("line")
    if allrows["line"].is_duplicated().any():
        return 0
    prev = allrows["t_raw"].cum_max().shift(1)
    return int((allrows["t_raw"] < prev).fill_null(False).sum())


def merge_rejected(reader: pl.DataFrame, validation: pl.DataFrame) -> pl.DataFrame:
    """Reader rejects + validation rejects, one frame sorted by line (``REJECTED_SCHEMA``)."""
    return pl.concat([reader.cast(REJECTED_SCHEMA), validation.cast(REJECTED_SCHEMA)]).sort(
        "line", "stream", "reason"
    )
