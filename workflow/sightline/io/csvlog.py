"""Reader for Sightline's plain CSV layout, for logs from any other app.

Two layouts, both comma-separated, UTF-8, ``.`` decimal point, no quoting, lines starting
with ``#`` are comments, the first other non-blank line is the header:

* **one long file**: a ``stream`` column (``acc``, ``gyr``, ``mag``, ``gps``, ``ori``), one
  time column, and the canonical value columns of the streams present (a row fills the
  columns of its own stream and leaves the others empty)::

      stream,t_ms,ax_mps2,ay_mps2,az_mps2,mx_uT,my_uT,mz_uT,lat_deg,lon_deg,alt_m
      acc,1000,0.12,0.30,9.79,,,,,,
      mag,1004,,,,21.5,-4.1,-43.0,,,
      gps,1500,,,,,,,42.48905,-71.88674,611.2

* **one file per stream**: a folder (the session's ``log:`` names the folder) holding any of
  ``acc.csv``, ``gyr.csv``, ``mag.csv``, ``gps.csv``, ``ori.csv`` (each may be gzipped), each
  with a time column and that stream's value columns; line numbers then refer to that file.

The time column is exactly one of ``t_s``, ``t_ms``, ``t_us``, ``t_ns`` (seconds, milli-,
micro-, nanoseconds; Unix or since-boot, like the phone's own clock). Value columns use the
canonical names and units (``docs/artifacts.md``): ``ax_mps2 ay_mps2 az_mps2`` (m/s^2, with
gravity), ``gx_rad_s gy_rad_s gz_rad_s`` (rad/s), ``mx_uT my_uT mz_uT`` (microtesla),
``lat_deg lon_deg`` and optional ``alt_m accuracy_m provider`` (GPS), ``qw qx qy qz``
(device -> ENU, scalar first). Other columns are ignored (and listed in ``info``). ``NaN``
is a valid value; an empty required field is not.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import polars as pl

from sightline.errors import LogError
from sightline.io import parsing
from sightline.io.canonical import (
    REQUIRED_VALUES,
    STREAMS,
    VALUE_COLUMNS,
    ParsedLog,
    conform,
    empty_rejected,
    rejected_frame,
)
from sightline.io.lines import ReadLimits, plain_text, scan_lines
from sightline.layout import stream_files

TIME_UNITS: dict[str, float] = {"t_s": 1.0, "t_ms": 1e-3, "t_us": 1e-6, "t_ns": 1e-9}
STREAM_FILES = tuple(f"{s}.csv" for s in STREAMS)
#: every value column of every stream, in stream order
ALL_VALUES: tuple[str, ...] = tuple(c for s in STREAMS for c in VALUE_COLUMNS[s])


def _header(lines: pl.LazyFrame) -> tuple[int, list[str]] | None:
    """``(line number, column names)`` of the first line neither blank nor a comment."""
    df = (
        lines.filter(
            pl.col("text").is_not_null()
            & (pl.col("text").str.strip_chars() != "")
            & ~pl.col("text").str.starts_with("#")
        )
        .head(1)
        .collect(engine="streaming")
    )
    if df.height == 0:
        return None
    return int(df["line"][0]), [c.strip() for c in df["text"][0].split(",")]


def read_header(path: str | Path, limits: ReadLimits | None = None) -> tuple[int, list[str]] | None:
    """``(line number, column names)`` of the header line, or None when there is none."""
    with plain_text(path, limits) as p:
        return _header(scan_lines(p))


@dataclass(frozen=True)
class CsvLayout:
    """The header of one CSV file: where it is, its columns, its time column."""

    header_line: int
    names: list[str]
    time_column: str

    @property
    def index(self) -> dict[str, int]:
        """Column name -> 0-based field position (unnamed columns left out)."""
        return {c: i for i, c in enumerate(self.names) if c}


def _layout(path: Path, lines: pl.LazyFrame, stream: str | None) -> CsvLayout:
    """The file's header, checked: one time column, and a ``stream`` column in a long file."""
    header = _header(lines)
    if header is None:
        raise LogError(f"{path}: CSV file has no header line")
    header_line, names = header
    found = [c for c in names if c in TIME_UNITS]
    if len(found) != 1:
        raise LogError(
            f"{path}: CSV header must have exactly one time column of {sorted(TIME_UNITS)}, "
            f"found {found or 'none'} in {names}"
        )
    if stream is None and "stream" not in names:
        raise LogError(
            f"{path}: a single CSV log needs a 'stream' column (or use one file per stream in a "
            f"folder: {', '.join(STREAM_FILES)}); header is {names}"
        )
    return CsvLayout(header_line, names, found[0])


def _fields(lines: pl.LazyFrame, layout: CsvLayout, stream: str | None) -> pl.LazyFrame:
    """The data lines split by the header: ``stream``, ``t``, ``s_<col>`` (text), ``<col>``."""
    f = pl.col("text").str.split(",")
    index = layout.index

    def field(name: str) -> pl.Expr:
        return parsing.field_at(f, index.get(name))

    return (
        lines.filter(pl.col("line") > layout.header_line)
        .with_columns(
            f.list.len().alias("n"),
            parsing.blank_line().alias("blank"),
            parsing.comment_line().alias("comment"),
            (field("stream") if stream is None else pl.lit(stream)).alias("stream"),
            field(layout.time_column).cast(pl.Float64, strict=False).alias("t"),
            *[field(c).alias(f"s_{c}") for c in ALL_VALUES],
        )
        .with_columns(
            *[
                pl.col(f"s_{c}").cast(pl.Float64, strict=False).alias(c)
                for c in ALL_VALUES
                if c != "provider"
            ],
            pl.col("s_provider").replace("", None).alias("provider"),
        )
    )


def _reason(layout: CsvLayout) -> pl.Expr:
    """The rejection reason of a data line (null: a valid row, a blank line or a comment)."""
    missing = pl.lit(False)
    bad_number = pl.lit(False)
    bad_header = pl.lit(False)
    for s in STREAMS:
        is_s = pl.col("stream") == s
        req = REQUIRED_VALUES[s]
        if any(c not in layout.index for c in req):
            bad_header = bad_header | is_s
        missing = missing | (is_s & parsing.any_empty([f"s_{c}" for c in req]))
        numeric = [(c, f"s_{c}") for c in VALUE_COLUMNS[s] if c != "provider"]
        bad_number = bad_number | (is_s & parsing.any_unparsed(numeric))
    unknown = ~pl.col("stream").is_in(list(STREAMS)).fill_null(False)
    n_columns = len(layout.names)
    return parsing.first_reason(
        [
            (pl.col("blank") | pl.col("comment"), None),
            (pl.col("bad"), "malformed"),
            (unknown & (pl.col("n") == n_columns), "unknown_tag"),
            (unknown, "malformed"),
            (pl.col("n") != n_columns, "field_count"),
            (bad_header, "bad_header"),
            (parsing.bad_timestamp(), "bad_timestamp"),
            (missing, "missing_value"),
            (bad_number, "bad_number"),
        ]
    )


def _stream_frames(good: pl.DataFrame, stream: str | None) -> dict[str, pl.DataFrame]:
    """Canonical frames of the valid rows (of ``stream`` alone in a per-stream file)."""
    streams = {}
    for s in STREAMS if stream is None else (stream,):
        frame = conform(s, good.filter(pl.col("stream") == s).rename({"t": "t_raw"}))
        if "alt_m" in frame.columns:
            frame = frame.with_columns(pl.col("alt_m").fill_null(float("nan")))
        streams[s] = frame
    return streams


def _parse_file(
    path: Path, stream: str | None, limits: ReadLimits | None
) -> tuple[dict[str, pl.DataFrame], pl.DataFrame, dict[str, Any]]:
    """Parse one CSV file; ``stream`` fixed (per-stream file) or None (long file)."""
    with parsing.log_lines(path, limits) as log:
        layout = _layout(path, log.lines, stream)
        n_lines, n_comments = log.count()
        columns = ["line", "stream", "t", *ALL_VALUES]
        lf = _fields(log.lines, layout, stream)
        rows = log.rows(parsing.kept_rows(lf, _reason(layout), parsing.data_line(), columns))
    tcol = layout.time_column
    info = {
        "lines": n_lines,
        "comment_lines": n_comments,
        "blank_lines": n_lines - n_comments - rows.height - 1,
        "time_column": tcol,
        "ignored_columns": sorted(
            c for c in layout.names if c not in {*ALL_VALUES, "stream", tcol}
        ),
    }
    good = rows.filter(pl.col("reason").is_null())
    bad = rows.filter(pl.col("reason").is_not_null())
    return _stream_frames(good, stream), rejected_frame(bad), info


def read_csv_log(path: str | Path, limits: ReadLimits | None = None) -> ParsedLog:
    """Read a CSV log: one long file, or a folder with one file per stream.

    ``limits`` bounds the reading of each file (:class:`sightline.io.lines.ReadLimits`).

    Returns
    -------
    ParsedLog
        Canonical streams (``t_raw`` in the time column's unit, ``t_s`` in s from the log's
        start), rejected lines, counts. ``info["sources"]`` maps each stream to its file.
    """
    path = Path(path)
    if path.is_dir():
        files = stream_files(path)
        if not files:
            raise LogError(
                f"{path}: folder holds none of the per-stream CSV files {', '.join(STREAM_FILES)}"
            )
        streams: dict[str, pl.DataFrame] = {}
        rejected = [empty_rejected()]
        infos = {}
        units = set()
        for s, file in files.items():
            got, rej, info = _parse_file(file, s, limits)
            streams[s] = got[s]
            rejected.append(rej)
            infos[s] = info
            units.add(info["time_column"])
        if len(units) > 1:
            raise LogError(f"{path}: per-stream files use different time columns {sorted(units)}")
        unit = TIME_UNITS[units.pop()]
        sources = {s: f.name for s, f in files.items()}
        lines = sum(i["lines"] for i in infos.values())
        extra = {"stream_files": {s: str(f) for s, f in files.items()}, "file_info": infos}
    else:
        streams, rej, info = _parse_file(path, None, limits)
        rejected = [rej]
        unit = TIME_UNITS[info["time_column"]]
        sources = {s: f"stream={s} rows" for s in STREAMS if streams[s].height}
        lines = info["lines"]
        extra = {k: info[k] for k in ("comment_lines", "blank_lines", "time_column")}
        extra["ignored_columns"] = info["ignored_columns"]
    unread = pl.concat(rejected).sort("stream", "line")
    info = {
        "layout": "per_stream" if path.is_dir() else "long",
        "lines": int(lines),
        "tag_counts": {s: df.height for s, df in streams.items() if df.height},
        "sources": sources,
        **extra,
    }
    return parsing.parsed_log(path, "csv", streams, unread, unit, info)
