"""Reader for Android GnssLogger text logs (``shared/docs/formats.md`` section 2).

Comma-separated; a line starting with ``#`` is a comment or a header line naming the columns
of one record type (``# Fix,Provider,LatitudeDegrees,...``). Columns are looked up by name
(case-insensitively: ``MagXmicroT`` and ``MagXMicroT`` both occur) from those header lines,
never by hard-coded position, because the layout grew between app versions; data rows may
carry more trailing fields than their header (newer app) but not fewer than the columns used.

Canonical streams:

* acc from ``Accel``, else ``UncalAccel`` minus its bias columns (m/s^2);
* gyr from ``Gyro``, else ``UncalGyro`` minus its drift columns (rad/s);
* mag from ``Mag``, else ``UncalMag`` minus its bias columns (uT);
* ori from ``OrientationDeg`` (yaw, roll, pitch in degrees, Android's ``getOrientation``
  angles) converted to a device -> ENU quaternion (``sightline.quaternion``; Android's pitch
  has the opposite sign of the project's);
* gps from ``Fix``: latitude, longitude, altitude (NaN when empty), accuracy (null when
  empty) and provider (``GPS``, ``FLP``, ``NLP``), every provider kept.

Time: ``t_raw`` is ``utcTimeMillis`` (sensor rows) or ``UnixTimeMillis`` (``Fix``), Unix
milliseconds, the one clock every record type of every app version carries.

``Raw``, ``Status``, ``Agc``, ``Nav`` and any other record type named by a header line are
counted and left out. Rejected lines (reason): ``malformed``, ``unknown_tag`` (a record type
with no header line and not canonical), ``no_header`` (a canonical type without its header
line), ``bad_header`` (its header lacks a column used), ``field_count`` (fewer fields than
the columns used), ``bad_timestamp``, ``missing_value`` (an empty required field),
``bad_number``, ``truncated_last_line``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import polars as pl

from sightline import quaternion
from sightline.errors import LogError
from sightline.io.canonical import (
    STREAMS,
    ParsedLog,
    add_time,
    conform,
    empty_stream,
    rejected_frame,
)
from sightline.io.lines import check_text, ends_with_newline, plain_text, scan_lines
from sightline.io.sensorfusion import TAG_PATTERN, mark_truncated_last_line

TIME_UNIT_S = 1e-3


# record type -> (stream, time column, required value columns, subtracted columns, optional)
RECORDS: dict[str, tuple[str, str, tuple[str, ...], tuple[str, ...], tuple[str, ...]]] = {
    "Accel": ("acc", "utcTimeMillis", ("AccelXMps2", "AccelYMps2", "AccelZMps2"), (), ()),
    "UncalAccel": (
        "acc",
        "utcTimeMillis",
        ("UncalAccelXMps2", "UncalAccelYMps2", "UncalAccelZMps2"),
        ("BiasXMps2", "BiasYMps2", "BiasZMps2"),
        (),
    ),
    "Gyro": (
        "gyr",
        "utcTimeMillis",
        ("GyroXRadPerSec", "GyroYRadPerSec", "GyroZRadPerSec"),
        (),
        (),
    ),
    "UncalGyro": (
        "gyr",
        "utcTimeMillis",
        ("UncalGyroXRadPerSec", "UncalGyroYRadPerSec", "UncalGyroZRadPerSec"),
        ("DriftXRadPerSec", "DriftYRadPerSec", "DriftZRadPerSec"),
        (),
    ),
    "Mag": ("mag", "utcTimeMillis", ("MagXMicroT", "MagYMicroT", "MagZMicroT"), (), ()),
    "UncalMag": (
        "mag",
        "utcTimeMillis",
        ("UncalMagXMicroT", "UncalMagYMicroT", "UncalMagZMicroT"),
        ("BiasXMicroT", "BiasYMicroT", "BiasZMicroT"),
        (),
    ),
    "OrientationDeg": ("ori", "utcTimeMillis", ("yawDeg", "rollDeg", "pitchDeg"), (), ()),
    "Fix": (
        "gps",
        "UnixTimeMillis",
        ("LatitudeDegrees", "LongitudeDegrees"),
        (),
        ("AltitudeMeters", "AccuracyMeters", "Provider"),
    ),
}
#: preferred record type first, per stream
PREFERENCE: dict[str, tuple[str, ...]] = {
    "acc": ("Accel", "UncalAccel"),
    "gyr": ("Gyro", "UncalGyro"),
    "mag": ("Mag", "UncalMag"),
    "ori": ("OrientationDeg",),
    "gps": ("Fix",),
}
N_SLOTS = 6  # value slots: 3 required + 3 subtracted, or lat lon + alt accuracy


def parse_headers(header_lines: list[str]) -> dict[str, list[str]]:
    """``{record type: [column names after the type]}`` from ``# Type,col,col`` lines."""
    headers: dict[str, list[str]] = {}
    for text in header_lines:
        body = text.lstrip("#").strip()
        if "," not in body:
            continue
        parts = [p.strip() for p in body.split(",")]
        rtype = parts[0]
        if rtype and all(parts[1:]) and rtype not in headers and len(parts) > 1:
            headers[rtype] = parts[1:]
    return headers


def _column_index(columns: list[str], name: str) -> int | None:
    lower = [c.lower() for c in columns]
    try:
        return lower.index(name.lower()) + 1  # +1: field 0 is the record type
    except ValueError:
        return None


def _layouts(headers: dict[str, list[str]]) -> dict[str, dict[str, int | None]]:
    """Field positions of the columns each canonical record type uses (None: not in header)."""
    out: dict[str, dict[str, int | None]] = {}
    for rtype, (_, tcol, req, sub, opt) in RECORDS.items():
        if rtype not in headers:
            continue
        cols = headers[rtype]
        out[rtype] = {name: _column_index(cols, name) for name in (tcol, *req, *sub, *opt)}
    return out


def _parsed(lines: pl.LazyFrame, layouts: dict[str, dict[str, int | None]], known: set[str]):
    """Split, select by header layout, cast and classify every non-comment line (lazy)."""
    f = pl.col("text").str.split(",")
    rtype = pl.col("rtype")

    def field(pos: int | None) -> pl.Expr:
        if pos is None:
            return pl.lit(None, dtype=pl.String)
        return f.list.get(pos, null_on_oob=True).str.strip_chars()

    t_expr = pl.lit(None, dtype=pl.String)
    slots = [pl.lit(None, dtype=pl.String)] * N_SLOTS
    provider = pl.lit(None, dtype=pl.String)
    need = pl.lit(None, dtype=pl.Int32)  # number of fields the row must have
    missing_layout = pl.lit(False)
    for name, lay in layouts.items():
        _, tcol, req, sub, opt = RECORDS[name]
        used = [c for c in (tcol, *req, *sub) if lay[c] is not None]
        is_t = rtype == name
        if any(lay[c] is None for c in (tcol, *req, *sub)):
            missing_layout = missing_layout | is_t
        t_expr = pl.when(is_t).then(field(lay[tcol])).otherwise(t_expr)
        value_cols = (*req, *sub) if name != "Fix" else (*req, "AltitudeMeters", "AccuracyMeters")
        for i, c in enumerate(value_cols):
            slots[i] = pl.when(is_t).then(field(lay.get(c))).otherwise(slots[i])
        if name == "Fix":
            provider = pl.when(is_t).then(field(lay.get("Provider"))).otherwise(provider)
        top = max((lay[c] for c in used), default=0)
        need = pl.when(is_t).then(pl.lit(top + 1, dtype=pl.Int32)).otherwise(need)

    lf = lines.with_columns(
        f.list.len().alias("n"),
        f.list.get(0, null_on_oob=True).str.strip_chars().alias("rtype"),
        (pl.col("text").is_null() | (pl.col("text").str.strip_chars() == "")).alias("blank"),
        pl.col("text").str.starts_with("#").fill_null(False).alias("comment"),
    )
    lf = lf.with_columns(
        t_expr.alias("t_str"),
        *[s.alias(f"s{i}") for i, s in enumerate(slots)],
        provider.alias("provider"),
        need.alias("need"),
        missing_layout.alias("missing_layout"),
    ).with_columns(
        pl.col("t_str").cast(pl.Float64, strict=False).alias("t"),
        *[pl.col(f"s{i}").cast(pl.Float64, strict=False).alias(f"v{i}") for i in range(N_SLOTS)],
    )
    n_required = {name: len(RECORDS[name][2]) + len(RECORDS[name][3]) for name in layouts}
    empty_required = pl.lit(False)
    bad_number = pl.lit(False)
    for name in layouts:
        k = n_required[name]
        is_t = rtype == name
        empty_required = empty_required | (
            is_t & pl.any_horizontal([pl.col(f"s{i}").fill_null("") == "" for i in range(k)])
        )
        n_slots = k + (2 if name == "Fix" else 0)
        bad_number = bad_number | (
            is_t
            & pl.any_horizontal(
                [
                    pl.col(f"v{i}").is_null() & (pl.col(f"s{i}").fill_null("") != "")
                    for i in range(n_slots)
                ]
            )
        )
    canonical = rtype.is_in(list(RECORDS))
    reason = (
        pl.when(pl.col("blank") | pl.col("comment"))
        .then(pl.lit(None, dtype=pl.String))
        .when(pl.col("bad") | (pl.col("n") < 2) | (rtype == ""))
        .then(pl.lit("malformed"))
        .when(canonical & ~rtype.is_in(list(layouts)))
        .then(pl.lit("no_header"))
        .when(rtype.is_in(sorted(known - set(RECORDS))))
        .then(pl.lit(None, dtype=pl.String))
        .when(~canonical & rtype.str.contains(TAG_PATTERN))
        .then(pl.lit("unknown_tag"))
        .when(~canonical)
        .then(pl.lit("malformed"))
        .when(pl.col("missing_layout"))
        .then(pl.lit("bad_header"))
        .when(pl.col("n") < pl.col("need"))
        .then(pl.lit("field_count"))
        .when(pl.col("t").is_null() | ~pl.col("t").is_finite() | (pl.col("t") < 0))
        .then(pl.lit("bad_timestamp"))
        .when(empty_required)
        .then(pl.lit("missing_value"))
        .when(bad_number)
        .then(pl.lit("bad_number"))
        .otherwise(pl.lit(None, dtype=pl.String))
    )
    return (
        lf.with_columns(reason.alias("reason"))
        .filter(~pl.col("blank") & ~pl.col("comment"))
        .select(
            "line",
            pl.col("rtype").cast(pl.Categorical),
            "t",
            *[f"v{i}" for i in range(N_SLOTS)],
            "provider",
            "reason",
            pl.when(pl.col("reason").is_not_null()).then(pl.col("text")).alias("text"),
        )
    )


def _stream_frame(stream: str, rtype: str, rows: pl.DataFrame) -> pl.DataFrame:
    """Canonical frame of ``stream`` from the accepted rows of record type ``rtype``."""
    sel = rows.filter(pl.col("rtype") == rtype)
    base = [pl.col("line"), pl.col("t").alias("t_raw")]
    if stream in ("acc", "gyr", "mag"):
        names = {
            "acc": ("ax_mps2", "ay_mps2", "az_mps2"),
            "gyr": ("gx_rad_s", "gy_rad_s", "gz_rad_s"),
            "mag": ("mx_uT", "my_uT", "mz_uT"),
        }[stream]
        has_bias = bool(RECORDS[rtype][3])
        vals = [
            (pl.col(f"v{i}") - pl.col(f"v{i + 3}") if has_bias else pl.col(f"v{i}")).alias(n)
            for i, n in enumerate(names)
        ]
        return conform(stream, sel.select(*base, *vals))
    if stream == "gps":
        return conform(
            stream,
            sel.select(
                *base,
                pl.col("v0").alias("lat_deg"),
                pl.col("v1").alias("lon_deg"),
                pl.col("v2").fill_null(float("nan")).alias("alt_m"),
                pl.col("v3").alias("accuracy_m"),
                pl.col("provider").replace("", None),
            ),
        )
    # ori: Android yaw (azimuth of +y), roll, pitch (= -project pitch), degrees
    yaw, roll, pitch = (sel[f"v{i}"].to_numpy().astype(np.float64) for i in range(3))
    q = quaternion.from_ypr_deg(yaw, -pitch, roll).reshape(-1, 4)
    return conform(
        stream,
        sel.select(*base).with_columns(
            pl.Series("qw", q[:, 0]),
            pl.Series("qx", q[:, 1]),
            pl.Series("qy", q[:, 2]),
            pl.Series("qz", q[:, 3]),
        ),
    )


def read_gnsslogger(path: str | Path) -> ParsedLog:
    """Read an Android GnssLogger log (plain or gzip) into canonical streams.

    Parameters
    ----------
    path : path
        The log; never modified.

    Returns
    -------
    ParsedLog
        Canonical streams (``t_raw`` Unix ms, ``t_s`` s from the log's start), the rejected
        lines, and counts (``info``: record types, header columns used, sources).
    """
    path = Path(path)
    check_text(path)
    with plain_text(path) as p:
        lines = scan_lines(p)
        header_rows = (
            lines.filter(pl.col("text").str.starts_with("#"))
            .select("text")
            .collect(engine="streaming")["text"]
        )
        headers = parse_headers(header_rows.to_list())
        layouts = _layouts(headers)
        n_lines, n_comments = (
            lines.select(pl.len(), pl.col("text").str.starts_with("#").sum())
            .collect(engine="streaming")
            .row(0)
        )
        rows = _parsed(lines, layouts, set(headers)).collect(engine="streaming")
        complete = ends_with_newline(p)
    if not headers:
        raise LogError(
            f"{path}: no GnssLogger header lines ('# Fix,Provider,...', '# Accel,...'): "
            "cannot name the columns"
        )
    rows = mark_truncated_last_line(rows, complete)
    good = rows.filter(pl.col("reason").is_null())
    counts = {
        str(r["rtype"]): int(r["len"])
        for r in good.group_by("rtype").len().sort("rtype").iter_rows(named=True)
    }
    streams: dict[str, pl.DataFrame] = {}
    sources: dict[str, str] = {}
    for stream in STREAMS:
        for rtype in PREFERENCE[stream]:
            if counts.get(rtype):
                streams[stream] = _stream_frame(stream, rtype, good)
                sources[stream] = rtype + (" minus bias" if RECORDS[rtype][3] else "")
                break
        else:
            streams[stream] = empty_stream(stream)
    streams, time_info = add_time(streams, TIME_UNIT_S)
    bad = rows.filter(pl.col("reason").is_not_null())
    unread = rejected_frame(bad.with_columns(pl.col("rtype").cast(pl.String).alias("stream")))
    unknown = bad.filter(pl.col("reason") == "unknown_tag").group_by("rtype").len().sort("rtype")
    info = {
        "format": "gnsslogger",
        "lines": int(n_lines),
        "blank_lines": int(n_lines - n_comments - rows.height),
        "comment_lines": int(n_comments),
        "tag_counts": counts,
        "unknown_tags": {str(r["rtype"]): int(r["len"]) for r in unknown.iter_rows(named=True)},
        "unread_by_reason": {
            r["reason"]: int(r["len"])
            for r in unread.group_by("reason").len().sort("reason").iter_rows(named=True)
        },
        "sources": sources,
        "header_types": sorted(headers),
        **time_info,
    }
    return ParsedLog(path, "gnsslogger", streams, unread, info)
