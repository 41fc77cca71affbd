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
from typing import NamedTuple

import numpy as np
import polars as pl

from sightline import quaternion
from sightline.errors import LogError
from sightline.io import parsing
from sightline.io.canonical import REQUIRED_VALUES, STREAMS, ParsedLog, conform, rejected_frame
from sightline.io.lines import ReadLimits

TIME_UNIT_S = 1e-3


class Record(NamedTuple):
    """The columns a canonical record type is read from (names as in its header line)."""

    stream: str
    values: tuple[str, ...]  # required value columns
    minus: tuple[str, ...] = ()  # subtracted from the values (bias, drift)
    optional: tuple[str, ...] = ()
    time: str = "utcTimeMillis"

    @property
    def used(self) -> tuple[str, ...]:
        """Columns a row of this type must carry: time, values, subtracted columns."""
        return (self.time, *self.values, *self.minus)


def _xyz(prefix: str, unit: str) -> tuple[str, ...]:
    """``(<prefix>X<unit>, <prefix>Y<unit>, <prefix>Z<unit>)``: GnssLogger's axis columns."""
    return tuple(f"{prefix}{axis}{unit}" for axis in "XYZ")


#: record type -> the columns it is read from
RECORDS: dict[str, Record] = {
    "Accel": Record("acc", _xyz("Accel", "Mps2")),
    "UncalAccel": Record("acc", _xyz("UncalAccel", "Mps2"), _xyz("Bias", "Mps2")),
    "Gyro": Record("gyr", _xyz("Gyro", "RadPerSec")),
    "UncalGyro": Record("gyr", _xyz("UncalGyro", "RadPerSec"), _xyz("Drift", "RadPerSec")),
    "Mag": Record("mag", _xyz("Mag", "MicroT")),
    "UncalMag": Record("mag", _xyz("UncalMag", "MicroT"), _xyz("Bias", "MicroT")),
    "OrientationDeg": Record("ori", ("yawDeg", "rollDeg", "pitchDeg")),
    "Fix": Record(
        "gps",
        ("LatitudeDegrees", "LongitudeDegrees"),
        optional=("AltitudeMeters", "AccuracyMeters", "Provider"),
        time="UnixTimeMillis",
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
#: the numeric optional columns of a fix, in the value slots after latitude and longitude
FIX_NUMBERS = ("AltitudeMeters", "AccuracyMeters")

Layout = dict[str, int | None]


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


def _layouts(headers: dict[str, list[str]]) -> dict[str, Layout]:
    """Field positions of the columns each canonical record type uses (None: not in header)."""
    out: dict[str, Layout] = {}
    for rtype, rec in RECORDS.items():
        if rtype not in headers:
            continue
        cols = headers[rtype]
        out[rtype] = {name: _column_index(cols, name) for name in (*rec.used, *rec.optional)}
    return out


def _slot_columns(rtype: str) -> tuple[str, ...]:
    """The columns of ``rtype`` in the value slots ``s0``, ``s1``, ... (text) in order."""
    rec = RECORDS[rtype]
    return (*rec.values, *FIX_NUMBERS) if rtype == "Fix" else (*rec.values, *rec.minus)


def _selected_fields(parts: pl.Expr, layouts: dict[str, Layout]) -> list[pl.Expr]:
    """Per row, by its record type's layout: ``t_str``, slots ``s0..s5``, ``provider``, ``need``
    (fields the row must have) and ``missing_layout`` (its header lacks a used column)."""
    rtype = pl.col("rtype")
    t_expr = pl.lit(None, dtype=pl.String)
    slots = [pl.lit(None, dtype=pl.String)] * N_SLOTS
    provider = pl.lit(None, dtype=pl.String)
    need = pl.lit(None, dtype=pl.Int32)
    missing_layout = pl.lit(False)
    for name, lay in layouts.items():
        rec = RECORDS[name]
        is_t = rtype == name
        if any(lay[c] is None for c in rec.used):
            missing_layout = missing_layout | is_t
        t_expr = pl.when(is_t).then(parsing.field_at(parts, lay[rec.time])).otherwise(t_expr)
        for i, c in enumerate(_slot_columns(name)):
            slots[i] = pl.when(is_t).then(parsing.field_at(parts, lay.get(c))).otherwise(slots[i])
        if name == "Fix":
            provider = (
                pl.when(is_t).then(parsing.field_at(parts, lay.get("Provider"))).otherwise(provider)
            )
        top = max((lay[c] for c in rec.used if lay[c] is not None), default=0)
        need = pl.when(is_t).then(pl.lit(top + 1, dtype=pl.Int32)).otherwise(need)
    return [
        t_expr.alias("t_str"),
        *[s.alias(f"s{i}") for i, s in enumerate(slots)],
        provider.alias("provider"),
        need.alias("need"),
        missing_layout.alias("missing_layout"),
    ]


def _value_flags(layouts: dict[str, Layout]) -> tuple[pl.Expr, pl.Expr]:
    """``(empty_required, bad_number)``: a required value field is empty; a number does not
    parse (required and subtracted values, and a fix's altitude and accuracy)."""
    empty_required = pl.lit(False)
    bad_number = pl.lit(False)
    for name in layouts:
        rec = RECORDS[name]
        k = len(rec.values) + len(rec.minus)
        is_t = pl.col("rtype") == name
        empty_required = empty_required | (is_t & parsing.any_empty([f"s{i}" for i in range(k)]))
        n_slots = k + (len(FIX_NUMBERS) if name == "Fix" else 0)
        bad_number = bad_number | (
            is_t & parsing.any_unparsed([(f"v{i}", f"s{i}") for i in range(n_slots)])
        )
    return empty_required, bad_number


def _parsed(lines: pl.LazyFrame, layouts: dict[str, Layout], known: set[str]) -> pl.LazyFrame:
    """Split, select by header layout, cast and classify every non-comment line (lazy)."""
    f = pl.col("text").str.split(",")
    rtype = pl.col("rtype")
    lf = (
        lines.with_columns(
            f.list.len().alias("n"),
            parsing.field_at(f, 0).alias("rtype"),
            parsing.blank_line().alias("blank"),
            parsing.comment_line().alias("comment"),
        )
        .with_columns(*_selected_fields(f, layouts))
        .with_columns(
            pl.col("t_str").cast(pl.Float64, strict=False).alias("t"),
            *[
                pl.col(f"s{i}").cast(pl.Float64, strict=False).alias(f"v{i}")
                for i in range(N_SLOTS)
            ],
        )
    )
    empty_required, bad_number = _value_flags(layouts)
    canonical = rtype.is_in(list(RECORDS))
    reason = parsing.first_reason(
        [
            (pl.col("blank") | pl.col("comment"), None),
            (pl.col("bad") | (pl.col("n") < 2) | (rtype == ""), "malformed"),
            (canonical & ~rtype.is_in(list(layouts)), "no_header"),
            (rtype.is_in(sorted(known - set(RECORDS))), None),
            (~canonical & rtype.str.contains(parsing.TAG_PATTERN), "unknown_tag"),
            (~canonical, "malformed"),
            (pl.col("missing_layout"), "bad_header"),
            (pl.col("n") < pl.col("need"), "field_count"),
            (parsing.bad_timestamp(), "bad_timestamp"),
            (empty_required, "missing_value"),
            (bad_number, "bad_number"),
        ]
    )
    columns = [
        "line",
        pl.col("rtype").cast(pl.Categorical),
        "t",
        *[f"v{i}" for i in range(N_SLOTS)],
        "provider",
    ]
    return parsing.kept_rows(lf, reason, parsing.data_line(), columns)


def _stream_frame(stream: str, rtype: str, rows: pl.DataFrame) -> pl.DataFrame:
    """Canonical frame of ``stream`` from the accepted rows of record type ``rtype``."""
    sel = rows.filter(pl.col("rtype") == rtype)
    base = [pl.col("line"), pl.col("t").alias("t_raw")]
    if stream in ("acc", "gyr", "mag"):
        has_bias = bool(RECORDS[rtype].minus)
        vals = [
            (pl.col(f"v{i}") - pl.col(f"v{i + 3}") if has_bias else pl.col(f"v{i}")).alias(n)
            for i, n in enumerate(REQUIRED_VALUES[stream])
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
            pl.Series(c, q[:, i]) for i, c in enumerate(REQUIRED_VALUES["ori"])
        ),
    )


def _streams(good: pl.DataFrame, counts: dict[str, int]) -> tuple[dict, dict[str, str]]:
    """The streams present, each from its preferred record type, and their sources."""
    streams: dict[str, pl.DataFrame] = {}
    sources: dict[str, str] = {}
    for stream in STREAMS:
        for rtype in PREFERENCE[stream]:
            if counts.get(rtype):
                streams[stream] = _stream_frame(stream, rtype, good)
                sources[stream] = rtype + (" minus bias" if RECORDS[rtype].minus else "")
                break
    return streams, sources


def read_gnsslogger(path: str | Path, limits: ReadLimits | None = None) -> ParsedLog:
    """Read an Android GnssLogger log (plain or gzip) into canonical streams.

    Parameters
    ----------
    path : path
        The log; never modified. Its header lines (``# Type,col,...``) are read first: they
        name the columns of every record type (see the module's description).
    limits : ReadLimits, optional
        Bounds on reading it (:class:`sightline.io.lines.ReadLimits`; default the defaults).

    Returns
    -------
    ParsedLog
        Canonical streams (``t_raw`` Unix ms, ``t_s`` s from the log's start), the rejected
        lines, and counts (``info``: record types, header columns used, sources).
    """
    path = Path(path)
    with parsing.log_lines(path, limits) as log:
        header_rows = (
            log.lines.filter(pl.col("text").str.starts_with("#"))
            .select("text")
            .collect(engine="streaming")["text"]
        )
        headers = parse_headers(header_rows.to_list())
        n_lines, n_comments = log.count()
        rows = log.rows(_parsed(log.lines, _layouts(headers), set(headers)))
    if not headers:
        raise LogError(
            f"{path}: no GnssLogger header lines ('# Fix,Provider,...', '# Accel,...'): "
            "cannot name the columns"
        )
    good = rows.filter(pl.col("reason").is_null())
    counts = parsing.row_counts(good, "rtype")
    streams, sources = _streams(good, counts)
    unread = rejected_frame(rows.filter(pl.col("reason").is_not_null()), stream_col="rtype")
    info = {
        "lines": n_lines,
        "blank_lines": n_lines - n_comments - rows.height,
        "comment_lines": n_comments,
        "tag_counts": counts,
        "sources": sources,
        "header_types": sorted(headers),
    }
    return parsing.parsed_log(path, "gnsslogger", streams, unread, TIME_UNIT_S, info)
