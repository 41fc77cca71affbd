"""Reader for the Sensor Fusion app's text logs (``shared/docs/formats.md`` section 1).

One sample per line, TAB-separated, no header: ``<timestamp_ms> <TAG> <v1> <v2> ...``.
Parsing is vectorised (polars string splitting and casting on the lazily scanned lines); no
Python code runs per line.

Canonical streams: ``ACC`` -> acc, ``GYR`` -> gyr, ``MAG`` -> mag, ``GPS`` -> gps (lat, lon,
alt; no accuracy or provider in this format), ``ORI`` -> ori (w, x, y, z as logged). When a
log has no ``GYR`` (``MAG``) rows but has ``RAWGYR`` (``RAWMAG``) rows, the stream is taken
from those as reading minus the OS's bias estimate (what the calibrated sensor reports).
``PRS``, ``LGT``, ``PRX``, ``TMP``, ``BAT``, ``RSSWIFI`` and unused ``RAW*`` rows are checked
for their field count and counted, not kept. Every other line is rejected with its line
number and one reason:

* ``malformed``: no ``<number> TAB <tag>`` structure (garbage);
* ``unknown_tag``: a well-formed line with a tag this reader does not know (kept aside);
* ``bad_timestamp``: the stamp is not a finite non-negative number;
* ``field_count``: a known tag with the wrong number of fields;
* ``bad_number``: a value is not a number (``NaN`` *is* a number: NaN rows are kept);
* ``truncated_last_line``: the file ends without a newline and its last line is cut short
  (any of the above).
"""

from __future__ import annotations

from pathlib import Path

import polars as pl

from sightline.io.canonical import (
    STREAMS,
    UNIX_TIME_MIN_S,
    ParsedLog,
    add_time,
    conform,
    empty_stream,
    rejected_frame,
)
from sightline.io.lines import check_text, ends_with_newline, plain_text, scan_lines

#: tag -> (stream, number of values)
CANONICAL_TAGS: dict[str, tuple[str, int]] = {
    "ACC": ("acc", 3),
    "GYR": ("gyr", 3),
    "MAG": ("mag", 3),
    "GPS": ("gps", 3),
    "ORI": ("ori", 4),
}
#: uncalibrated tags used when the calibrated one is absent: tag -> stream (x y z bx by bz)
FALLBACK_TAGS: dict[str, str] = {"RAWGYR": "gyr", "RAWMAG": "mag"}
#: other known tags -> number of values after the tag
OTHER_TAGS: dict[str, int] = {
    "RAWGYR": 6,
    "RAWMAG": 6,
    "PRS": 1,
    "LGT": 1,
    "PRX": 1,
    "TMP": 1,
    "BAT": 1,
    "RSSWIFI": 4,
}
#: value positions (0-based after the tag) that must be numeric, per tag
NUMERIC_POSITIONS: dict[str, tuple[int, ...]] = {
    **{tag: tuple(range(k)) for tag, (_, k) in CANONICAL_TAGS.items()},
    **{tag: tuple(range(k)) for tag, k in OTHER_TAGS.items() if tag != "RSSWIFI"},
    "RSSWIFI": (2, 3),  # bssid ssid frequency rss
}
N_VALUES = 6
TIME_UNIT_S = 1e-3
TAG_PATTERN = r"^[A-Za-z][A-Za-z0-9_]*$"

VALUE_NAMES: dict[str, tuple[str, ...]] = {
    "acc": ("ax_mps2", "ay_mps2", "az_mps2"),
    "gyr": ("gx_rad_s", "gy_rad_s", "gz_rad_s"),
    "mag": ("mx_uT", "my_uT", "mz_uT"),
    "gps": ("lat_deg", "lon_deg", "alt_m"),
    "ori": ("qw", "qx", "qy", "qz"),
}


def _parsed(lines: pl.LazyFrame) -> pl.LazyFrame:
    """Split, cast and classify every line (lazy; vectorised)."""
    known = {**{t: k for t, (_, k) in CANONICAL_TAGS.items()}, **OTHER_TAGS}
    f = pl.col("text").str.split("\t")
    stripped = pl.col("text").str.strip_chars()
    lf = lines.with_columns(
        f.list.len().alias("n"),
        f.list.get(0, null_on_oob=True).str.strip_chars().alias("t_str"),
        f.list.get(1, null_on_oob=True).str.strip_chars().alias("tag"),
        *[
            f.list.get(2 + i, null_on_oob=True)
            .str.strip_chars()
            .cast(pl.Float64, strict=False)
            .alias(f"v{i}")
            for i in range(N_VALUES)
        ],
        (pl.col("text").is_null() | (stripped == "")).alias("blank"),
    ).with_columns(
        pl.col("t_str").cast(pl.Float64, strict=False).alias("t"),
        pl.col("tag").replace_strict(known, default=None, return_dtype=pl.Int32).alias("k"),
    )
    missing_number = pl.lit(False)
    for tag, positions in NUMERIC_POSITIONS.items():
        cond = pl.any_horizontal([pl.col(f"v{i}").is_null() for i in positions])
        missing_number = missing_number | ((pl.col("tag") == tag) & cond)
    reason = (
        pl.when(pl.col("blank"))
        .then(pl.lit(None, dtype=pl.String))
        .when(pl.col("bad") | (pl.col("n") < 2))
        .then(pl.lit("malformed"))
        .when(pl.col("k").is_null() & pl.col("tag").str.contains(TAG_PATTERN))
        .then(
            pl.when(pl.col("t").is_not_null())
            .then(pl.lit("unknown_tag"))
            .otherwise(pl.lit("malformed"))
        )
        .when(pl.col("k").is_null())
        .then(pl.lit("malformed"))
        .when(pl.col("t").is_null() | ~pl.col("t").is_finite() | (pl.col("t") < 0))
        .then(pl.lit("bad_timestamp"))
        .when(pl.col("n") != pl.col("k") + 2)
        .then(pl.lit("field_count"))
        .when(missing_number)
        .then(pl.lit("bad_number"))
        .otherwise(pl.lit(None, dtype=pl.String))
    )
    return (
        lf.with_columns(reason.alias("reason"))
        .filter(~pl.col("blank"))
        .select(
            "line",
            pl.col("tag").cast(pl.Categorical),
            "t",
            *[f"v{i}" for i in range(N_VALUES)],
            "reason",
            pl.when(pl.col("reason").is_not_null()).then(pl.col("text")).alias("text"),
        )
    )


def mark_truncated_last_line(rows: pl.DataFrame, ends_with_newline: bool) -> pl.DataFrame:
    """Re-label a rejected last line as ``truncated_last_line`` when the file ends mid-line."""
    if rows.height == 0 or ends_with_newline:
        return rows
    last = rows["line"].max()
    return rows.with_columns(
        pl.when(
            (pl.col("line") == last)
            & pl.col("reason").is_in(["malformed", "field_count", "bad_number", "bad_timestamp"])
        )
        .then(pl.lit("truncated_last_line"))
        .otherwise(pl.col("reason"))
        .alias("reason")
    )


def read_sensorfusion(path: str | Path) -> ParsedLog:
    """Read a Sensor Fusion log (plain or gzip) into canonical streams.

    Parameters
    ----------
    path : path
        The log; never modified.

    Returns
    -------
    ParsedLog
        Canonical streams (``t_raw`` in ms as logged, ``t_s`` in s from the log's start),
        the rejected lines, and counts (``info``).
    """
    path = Path(path)
    check_text(path)
    with plain_text(path) as p:
        lines = scan_lines(p)
        n_lines = lines.select(pl.len()).collect(engine="streaming").item()
        rows = _parsed(lines).collect(engine="streaming")
        complete = ends_with_newline(p)
    rows = mark_truncated_last_line(rows, complete)
    ok = pl.col("reason").is_null()
    # lazy selections of the parsed rows: no full copy of the accepted rows is made
    tag_counts = {
        str(r["tag"]): int(r["len"])
        for r in rows.lazy()
        .filter(ok)
        .group_by("tag")
        .len()
        .sort("tag")
        .collect()
        .iter_rows(named=True)
    }
    streams: dict[str, pl.DataFrame] = {}
    sources: dict[str, str] = {}
    for tag, (stream, k) in CANONICAL_TAGS.items():
        names = VALUE_NAMES[stream]
        streams[stream] = conform(
            stream,
            rows.lazy()
            .filter(ok & (pl.col("tag") == tag))
            .select(
                "line",
                pl.col("t").alias("t_raw"),
                *[pl.col(f"v{i}").alias(names[i]) for i in range(k)],
            )
            .collect(),
        )
        if streams[stream].height:
            sources[stream] = tag
    for tag, stream in FALLBACK_TAGS.items():
        if streams[stream].height or not tag_counts.get(tag):
            continue
        names = VALUE_NAMES[stream]
        streams[stream] = conform(
            stream,
            rows.lazy()
            .filter(ok & (pl.col("tag") == tag))
            .select(
                "line",
                pl.col("t").alias("t_raw"),
                *[(pl.col(f"v{i}") - pl.col(f"v{i + 3}")).alias(names[i]) for i in range(3)],
            )
            .collect(),
        )
        sources[stream] = f"{tag} minus bias"
    streams = {s: streams.get(s, empty_stream(s)) for s in STREAMS}
    streams, time_info = add_time(streams, TIME_UNIT_S)
    unix = pl.col("t") * TIME_UNIT_S > UNIX_TIME_MIN_S
    other_bases = {
        str(r["tag"]): {"unix": int(r["unix"]), "boot": int(r["boot"])}
        for r in rows.lazy()
        .filter(ok & ~pl.col("tag").is_in(list(CANONICAL_TAGS)))
        .group_by("tag")
        .agg(unix.sum().alias("unix"), (~unix).sum().alias("boot"))
        .sort("tag")
        .collect()
        .iter_rows(named=True)
    }
    bad = rows.filter(pl.col("reason").is_not_null())
    n_rows = rows.height
    del rows
    unread = rejected_frame(bad.with_columns(pl.col("tag").cast(pl.String).alias("stream")))
    unknown = bad.filter(pl.col("reason") == "unknown_tag").group_by("tag").len().sort("tag")
    info = {
        "format": "sensorfusion",
        "lines": int(n_lines),
        "blank_lines": int(n_lines - n_rows),
        "comment_lines": 0,
        "tag_counts": tag_counts,
        "unknown_tags": {str(r["tag"]): int(r["len"]) for r in unknown.iter_rows(named=True)},
        "unread_by_reason": _count_reasons(unread),
        "sources": sources,
        "other_time_bases": other_bases,
        **time_info,
    }
    return ParsedLog(path, "sensorfusion", streams, unread, info)


def _count_reasons(unread: pl.DataFrame) -> dict[str, int]:
    return {
        r["reason"]: int(r["len"])
        for r in unread.group_by("reason").len().sort("reason").iter_rows(named=True)
    }
