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

from sightline.io import parsing
from sightline.io.canonical import (
    UNIX_TIME_MIN_S,
    VALUE_COLUMNS,
    ParsedLog,
    conform,
    rejected_frame,
)
from sightline.io.lines import ReadLimits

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


def _parsed(lines: pl.LazyFrame) -> pl.LazyFrame:
    """Split, cast and classify every line (lazy; vectorised)."""
    known = {**{t: k for t, (_, k) in CANONICAL_TAGS.items()}, **OTHER_TAGS}
    f = pl.col("text").str.split("\t")
    lf = lines.with_columns(
        f.list.len().alias("n"),
        parsing.field_at(f, 0).alias("t_str"),
        parsing.field_at(f, 1).alias("tag"),
        *[
            parsing.field_at(f, 2 + i).cast(pl.Float64, strict=False).alias(f"v{i}")
            for i in range(N_VALUES)
        ],
        parsing.blank_line().alias("blank"),
    ).with_columns(
        pl.col("t_str").cast(pl.Float64, strict=False).alias("t"),
        pl.col("tag").replace_strict(known, default=None, return_dtype=pl.Int32).alias("k"),
    )
    missing_number = pl.lit(False)
    for tag, positions in NUMERIC_POSITIONS.items():
        cond = pl.any_horizontal([pl.col(f"v{i}").is_null() for i in positions])
        missing_number = missing_number | ((pl.col("tag") == tag) & cond)
    unknown = pl.col("k").is_null()
    reason = parsing.first_reason(
        [
            (pl.col("blank"), None),
            (pl.col("bad") | (pl.col("n") < 2), "malformed"),
            (
                unknown
                & pl.col("tag").str.contains(parsing.TAG_PATTERN)
                & pl.col("t").is_not_null(),
                "unknown_tag",
            ),
            (unknown, "malformed"),
            (parsing.bad_timestamp(), "bad_timestamp"),
            (pl.col("n") != pl.col("k") + 2, "field_count"),
            (missing_number, "bad_number"),
        ]
    )
    columns = ["line", pl.col("tag").cast(pl.Categorical), "t", *[f"v{i}" for i in range(N_VALUES)]]
    return parsing.kept_rows(lf, reason, ~pl.col("blank"), columns)


def _tag_frame(rows: pl.DataFrame, tag: str, stream: str, values: list[pl.Expr]) -> pl.DataFrame:
    """Canonical frame of ``stream`` from the accepted rows of ``tag`` (values named)."""
    names = tuple(VALUE_COLUMNS[stream])
    return conform(
        stream,
        rows.lazy()
        .filter(pl.col("reason").is_null() & (pl.col("tag") == tag))
        .select(
            "line",
            pl.col("t").alias("t_raw"),
            *[v.alias(n) for v, n in zip(values, names, strict=False)],
        )
        .collect(),
    )


def _streams(
    rows: pl.DataFrame, tag_counts: dict[str, int]
) -> tuple[dict[str, pl.DataFrame], dict[str, str]]:
    """The canonical streams and the tag each came from (``RAWGYR minus bias``: a fallback)."""
    streams: dict[str, pl.DataFrame] = {}
    sources: dict[str, str] = {}
    for tag, (stream, k) in CANONICAL_TAGS.items():
        streams[stream] = _tag_frame(rows, tag, stream, [pl.col(f"v{i}") for i in range(k)])
        if streams[stream].height:
            sources[stream] = tag
    for tag, stream in FALLBACK_TAGS.items():
        if streams[stream].height or not tag_counts.get(tag):
            continue
        minus_bias = [pl.col(f"v{i}") - pl.col(f"v{i + 3}") for i in range(3)]
        streams[stream] = _tag_frame(rows, tag, stream, minus_bias)
        sources[stream] = f"{tag} minus bias"
    return streams, sources


def _other_time_bases(rows: pl.DataFrame) -> dict[str, dict[str, int]]:
    """Rows per non-canonical tag on Unix and on since-boot time."""
    unix = pl.col("t") * TIME_UNIT_S > UNIX_TIME_MIN_S
    return {
        str(r["tag"]): {"unix": int(r["unix"]), "boot": int(r["boot"])}
        for r in rows.lazy()
        .filter(pl.col("reason").is_null() & ~pl.col("tag").is_in(list(CANONICAL_TAGS)))
        .group_by("tag")
        .agg(unix.sum().alias("unix"), (~unix).sum().alias("boot"))
        .sort("tag")
        .collect()
        .iter_rows(named=True)
    }


def read_sensorfusion(path: str | Path, limits: ReadLimits | None = None) -> ParsedLog:
    """Read a Sensor Fusion log (plain or gzip) into canonical streams.

    Parameters
    ----------
    path : path
        The log; never modified.
    limits : ReadLimits, optional
        Bounds on reading it (:class:`sightline.io.lines.ReadLimits`; default the defaults).

    Returns
    -------
    ParsedLog
        Canonical streams (``t_raw`` in ms as logged, ``t_s`` in s from the log's start),
        the rejected lines, and counts (``info``).
    """
    path = Path(path)
    with parsing.log_lines(path, limits) as log:
        n_lines, _ = log.count(comments=False)
        rows = log.rows(_parsed(log.lines))
    # lazy selections of the parsed rows: no full copy of the accepted rows is made
    tag_counts = parsing.row_counts(rows.lazy().filter(pl.col("reason").is_null()), "tag")
    streams, sources = _streams(rows, tag_counts)
    info = {
        "lines": n_lines,
        "blank_lines": n_lines - rows.height,
        "comment_lines": 0,
        "tag_counts": tag_counts,
        "sources": sources,
        "other_time_bases": _other_time_bases(rows),
    }
    unread = rejected_frame(rows.filter(pl.col("reason").is_not_null()), stream_col="tag")
    del rows
    return parsing.parsed_log(path, "sensorfusion", streams, unread, TIME_UNIT_S, info)
