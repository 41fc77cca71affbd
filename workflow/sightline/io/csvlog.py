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

from pathlib import Path

import polars as pl

from sightline.errors import LogError
from sightline.io.canonical import (
    REQUIRED_VALUES,
    STREAMS,
    VALUE_COLUMNS,
    ParsedLog,
    add_time,
    conform,
    empty_rejected,
    empty_stream,
    rejected_frame,
)
from sightline.io.lines import check_text, ends_with_newline, plain_text, scan_lines
from sightline.io.sensorfusion import mark_truncated_last_line

TIME_UNITS: dict[str, float] = {"t_s": 1.0, "t_ms": 1e-3, "t_us": 1e-6, "t_ns": 1e-9}
STREAM_FILES = tuple(f"{s}.csv" for s in STREAMS)


def stream_files(folder: str | Path) -> dict[str, Path]:
    """``{stream: path}`` of the per-stream files present in ``folder``."""
    folder = Path(folder)
    out = {}
    for s in STREAMS:
        for name in (f"{s}.csv", f"{s}.csv.gz"):
            if (folder / name).is_file():
                out[s] = folder / name
                break
    return out


def read_header(path: str | Path) -> tuple[int, list[str]] | None:
    """``(line number, column names)`` of the header line, or None when there is none."""
    with plain_text(path) as p:
        df = (
            scan_lines(p)
            .filter(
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


def _time_column(path: Path, names: list[str]) -> str:
    found = [c for c in names if c in TIME_UNITS]
    if len(found) != 1:
        raise LogError(
            f"{path}: CSV header must have exactly one time column of {sorted(TIME_UNITS)}, "
            f"found {found or 'none'} in {names}"
        )
    return found[0]


def _parse_file(
    path: Path, stream: str | None
) -> tuple[dict[str, pl.DataFrame], pl.DataFrame, dict]:
    """Parse one CSV file; ``stream`` fixed (per-stream file) or None (long file)."""
    check_text(path)
    header = read_header(path)
    if header is None:
        raise LogError(f"{path}: CSV file has no header line")
    header_line, names = header
    tcol = _time_column(path, names)
    if stream is None and "stream" not in names:
        raise LogError(
            f"{path}: a single CSV log needs a 'stream' column (or use one file per stream in a "
            f"folder: {', '.join(STREAM_FILES)}); header is {names}"
        )
    index = {c: i for i, c in enumerate(names) if c}
    all_values = [c for s in STREAMS for c in VALUE_COLUMNS[s]]
    f = pl.col("text").str.split(",")

    def field(name: str) -> pl.Expr:
        if name not in index:
            return pl.lit(None, dtype=pl.String)
        return f.list.get(index[name], null_on_oob=True).str.strip_chars()

    with plain_text(path) as p:
        lines = scan_lines(p)
        n_lines, n_comments = (
            lines.select(pl.len(), pl.col("text").str.starts_with("#").sum())
            .collect(engine="streaming")
            .row(0)
        )
        lf = (
            lines.filter(pl.col("line") > header_line)
            .with_columns(
                f.list.len().alias("n"),
                (pl.col("text").is_null() | (pl.col("text").str.strip_chars() == "")).alias(
                    "blank"
                ),
                pl.col("text").str.starts_with("#").fill_null(False).alias("comment"),
                (field("stream") if stream is None else pl.lit(stream)).alias("stream"),
                field(tcol).cast(pl.Float64, strict=False).alias("t"),
                *[field(c).alias(f"s_{c}") for c in all_values],
            )
            .with_columns(
                *[
                    pl.col(f"s_{c}").cast(pl.Float64, strict=False).alias(c)
                    for c in all_values
                    if c != "provider"
                ],
                pl.col("s_provider").replace("", None).alias("provider"),
            )
        )
        missing = pl.lit(False)
        bad_number = pl.lit(False)
        bad_header = pl.lit(False)
        for s in STREAMS:
            is_s = pl.col("stream") == s
            req = REQUIRED_VALUES[s]
            if any(c not in index for c in req):
                bad_header = bad_header | is_s
            missing = missing | (
                is_s & pl.any_horizontal([pl.col(f"s_{c}").fill_null("") == "" for c in req])
            )
            numeric = [c for c in VALUE_COLUMNS[s] if c != "provider"]
            bad_number = bad_number | (
                is_s
                & pl.any_horizontal(
                    [pl.col(c).is_null() & (pl.col(f"s_{c}").fill_null("") != "") for c in numeric]
                )
            )
        reason = (
            pl.when(pl.col("blank") | pl.col("comment"))
            .then(pl.lit(None, dtype=pl.String))
            .when(pl.col("bad"))
            .then(pl.lit("malformed"))
            .when(~pl.col("stream").is_in(list(STREAMS)).fill_null(False))
            .then(
                pl.when(pl.col("n") == len(names))
                .then(pl.lit("unknown_tag"))
                .otherwise(pl.lit("malformed"))
            )
            .when(pl.col("n") != len(names))
            .then(pl.lit("field_count"))
            .when(bad_header)
            .then(pl.lit("bad_header"))
            .when(pl.col("t").is_null() | ~pl.col("t").is_finite() | (pl.col("t") < 0))
            .then(pl.lit("bad_timestamp"))
            .when(missing)
            .then(pl.lit("missing_value"))
            .when(bad_number)
            .then(pl.lit("bad_number"))
            .otherwise(pl.lit(None, dtype=pl.String))
        )
        rows = (
            lf.with_columns(reason.alias("reason"))
            .filter(~pl.col("blank") & ~pl.col("comment"))
            .select(
                "line",
                "stream",
                "t",
                *all_values,
                "reason",
                pl.when(pl.col("reason").is_not_null()).then(pl.col("text")).alias("text"),
            )
            .collect(engine="streaming")
        )
        complete = ends_with_newline(p)
    rows = mark_truncated_last_line(rows, complete)
    good = rows.filter(pl.col("reason").is_null())
    streams = {}
    for s in STREAMS if stream is None else (stream,):
        sel = good.filter(pl.col("stream") == s)
        frame = conform(s, sel.rename({"t": "t_raw"}))
        if "alt_m" in frame.columns:
            frame = frame.with_columns(pl.col("alt_m").fill_null(float("nan")))
        streams[s] = frame
    bad = rows.filter(pl.col("reason").is_not_null())
    info = {
        "lines": int(n_lines),
        "comment_lines": int(n_comments),
        "blank_lines": int(n_lines - n_comments - rows.height - 1),
        "time_column": tcol,
        "ignored_columns": sorted(c for c in names if c not in {*all_values, "stream", tcol}),
    }
    return streams, rejected_frame(bad), info


def read_csv_log(path: str | Path) -> ParsedLog:
    """Read a CSV log: one long file, or a folder with one file per stream.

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
            got, rej, info = _parse_file(file, s)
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
        streams, rej, info = _parse_file(path, None)
        rejected = [rej]
        unit = TIME_UNITS[info["time_column"]]
        sources = {s: f"stream={s} rows" for s in STREAMS if streams[s].height}
        lines = info["lines"]
        extra = {k: info[k] for k in ("comment_lines", "blank_lines", "time_column")}
        extra["ignored_columns"] = info["ignored_columns"]
    streams = {s: streams.get(s, empty_stream(s)) for s in STREAMS}
    streams, time_info = add_time(streams, unit)
    unread = pl.concat(rejected).sort("stream", "line")
    info = {
        "format": "csv",
        "layout": "per_stream" if path.is_dir() else "long",
        "lines": int(lines),
        "tag_counts": {s: streams[s].height for s in STREAMS if streams[s].height},
        "unknown_tags": {
            str(r["stream"]): int(r["len"])
            for r in unread.filter(pl.col("reason") == "unknown_tag")
            .group_by("stream")
            .len()
            .sort("stream")
            .iter_rows(named=True)
        },
        "unread_by_reason": {
            r["reason"]: int(r["len"])
            for r in unread.group_by("reason").len().sort("reason").iter_rows(named=True)
        },
        "sources": sources,
        **extra,
        **time_info,
    }
    return ParsedLog(path, "csv", streams, unread, info)
