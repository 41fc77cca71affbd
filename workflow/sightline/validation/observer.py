"""Validation of one observer's log: the stream checks plus the reader's dropped lines.

:func:`validate_observer` runs :func:`sightline.validation.streams.validate_streams` on the
canonical streams of one log and completes its rejected rows with the lines the reader could
not parse (each with its line number, reason and text from the raw log).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import polars as pl

from sightline.io.canonical import REJECTED_SCHEMA
from sightline.io.lines import ReadLimits, fetch_lines
from sightline.settings.validation import Validation
from sightline.validation.streams import merge_rejected, validate_streams

#: rejected rows per stream and reason whose text is read back from the raw log
TEXT_ROWS_PER_REASON = 1000


def fill_text(
    rejected: pl.DataFrame,
    raw: str | Path,
    info: Mapping[str, Any],
    read_limits: ReadLimits | None = None,
) -> pl.DataFrame:
    """Fill the empty ``text`` of rejected rows from the raw log (per-stream files for CSV),
    read within ``read_limits`` (:class:`sightline.io.lines.ReadLimits`).

    Only the first :data:`TEXT_ROWS_PER_REASON` rows of each stream and reason get their text
    (every row is kept, with its line and reason): a log of millions of rejected lines (one
    line repeated) costs memory for what is kept, not for the whole log again.
    """
    rank = pl.int_range(pl.len()).over("stream", "reason", order_by="line")
    need = rejected.filter((pl.col("text") == "") & (rank < TEXT_ROWS_PER_REASON))
    if need.height == 0:
        return rejected
    files = info.get("stream_files") or {}
    parts = []
    for stream, group in need.group_by("stream"):
        stream = stream[0]
        source = files.get(stream, raw)
        texts = fetch_lines(source, group["line"].to_list(), read_limits)
        parts.append(
            group.with_columns(
                pl.col("line")
                .replace_strict(texts, default="", return_dtype=pl.String)
                .alias("text")
            )
        )
    filled = pl.concat(parts) if parts else need.clear()
    keep = rejected.filter((pl.col("text") != "") | (rank >= TEXT_ROWS_PER_REASON))
    return pl.concat([keep, filled.cast(REJECTED_SCHEMA)]).sort("line", "stream", "reason")


def validate_observer(
    streams: Mapping[str, pl.DataFrame],
    unread: pl.DataFrame,
    info: Mapping[str, Any],
    raw: str | Path,
    limits: Validation,
    kind: str,
    window_s: Any,
    source: str,
    read_limits: ReadLimits | None = None,
):
    """Validate one observer's streams; return the result with ``rejected`` complete.

    ``limits`` is the config section ``validation`` (:class:`Validation`, before the session
    kind's overrides, which :func:`validate_streams` applies); the other arguments are those
    of :func:`validate_streams`, plus the reader's ``unread`` lines and the ``raw`` log (read
    again within ``read_limits`` for the text of rejected rows).
    """
    result = validate_streams(streams, info, limits, kind=kind, window_s=window_s, source=source)
    rejected = merge_rejected(unread, result.rejected)
    result.rejected = fill_text(rejected, raw, info, read_limits)
    reader_counts = {f"dropped:{k}": v for k, v in info.get("unread_by_reason", {}).items()}
    merged = dict(result.report["rejected_by_reason"])
    for k, v in reader_counts.items():
        merged[k] = merged.get(k, 0) + v
    result.report["rejected_by_reason"] = dict(sorted(merged.items()))
    result.report["reader"] = {
        k: info.get(k)
        for k in (
            "format_given",
            "format_detected",
            "detection_evidence",
            "unread_by_reason",
            "other_time_bases",
            "sources",
            "header_types",
            "layout",
        )
        if k in info
    }
    return result
