"""Pieces the line readers share: fields of split lines, one rejection reason per line, counts.

Each reader (Sensor Fusion, GnssLogger, CSV) splits the lines of :func:`log_lines` into
fields with polars expressions and classifies every line by an ordered list of
``(condition, reason)`` rules (:func:`first_reason`): the first rule that holds gives the
line's reason, ``None`` keeps the line. Nothing here runs Python code per line.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import polars as pl

from sightline.io.canonical import STREAMS, ParsedLog, add_time, empty_stream
from sightline.io.lines import ReadLimits, check_text, ends_with_newline, plain_text, scan_lines

#: a record type or tag as the formats write them (a word)
TAG_PATTERN = r"^[A-Za-z][A-Za-z0-9_]*$"

#: reasons of a last line that the file's missing final newline explains
TRUNCATION_REASONS = ("malformed", "field_count", "bad_number", "bad_timestamp")


@dataclass(frozen=True)
class LogLines:
    """The numbered lines of a log being read (inside :func:`log_lines`).

    Attributes
    ----------
    path : Path
        The uncompressed text (a temporary copy for a gzip log).
    lines : LazyFrame
        ``line``, ``text``, ``bad`` (see :func:`sightline.io.lines.scan_lines`).
    """

    path: Path
    lines: pl.LazyFrame

    def count(self, comments: bool = True) -> tuple[int, int]:
        """``(lines, comment lines)``: physical lines, and those starting with ``#``.

        With ``comments=False`` the second count is not computed (0).
        """
        if not comments:
            return int(self.lines.select(pl.len()).collect(engine="streaming").item()), 0
        n_lines, n_comments = (
            self.lines.select(pl.len(), pl.col("text").str.starts_with("#").sum())
            .collect(engine="streaming")
            .row(0)
        )
        return int(n_lines), int(n_comments)

    def rows(self, parsed: pl.LazyFrame) -> pl.DataFrame:
        """Collect a reader's classified rows; mark a cut-off last line (see below).

        A rejected last line of a file that does not end with a newline gets the reason
        ``truncated_last_line`` (:func:`mark_truncated_last_line`).
        """
        rows = parsed.collect(engine="streaming")
        return mark_truncated_last_line(rows, ends_with_newline(self.path))


@contextmanager
def log_lines(path: str | Path, limits: ReadLimits | None = None) -> Iterator[LogLines]:
    """The numbered lines of a text log (plain or gzip), after :func:`check_text`, within
    ``limits`` (:func:`sightline.io.lines.plain_text`)."""
    check_text(path)
    with plain_text(path, limits) as p:
        yield LogLines(p, scan_lines(p))


def mark_truncated_last_line(rows: pl.DataFrame, ends_with_newline: bool) -> pl.DataFrame:
    """Re-label a rejected last line as ``truncated_last_line`` when the file ends mid-line."""
    if rows.height == 0 or ends_with_newline:
        return rows
    last = rows["line"].max()
    return rows.with_columns(
        pl.when((pl.col("line") == last) & pl.col("reason").is_in(list(TRUNCATION_REASONS)))
        .then(pl.lit("truncated_last_line"))
        .otherwise(pl.col("reason"))
        .alias("reason")
    )


def field_at(parts: pl.Expr, pos: int | None) -> pl.Expr:
    """Field ``pos`` (0-based) of the split line ``parts``, stripped; null when absent."""
    if pos is None:
        return pl.lit(None, dtype=pl.String)
    return parts.list.get(pos, null_on_oob=True).str.strip_chars()


def blank_line() -> pl.Expr:
    """True for an empty or whitespace-only line (``text`` null or blank)."""
    return pl.col("text").is_null() | (pl.col("text").str.strip_chars() == "")


def comment_line() -> pl.Expr:
    """True for a line starting with ``#``."""
    return pl.col("text").str.starts_with("#").fill_null(False)


def data_line() -> pl.Expr:
    """True for a line that is a row (neither blank nor a comment; needs both flags)."""
    return ~pl.col("blank") & ~pl.col("comment")


def bad_timestamp(col: str = "t") -> pl.Expr:
    """True where the stamp is missing, not finite or negative."""
    return pl.col(col).is_null() | ~pl.col(col).is_finite() | (pl.col(col) < 0)


def any_empty(texts: Sequence[str]) -> pl.Expr:
    """True where any of the text columns ``texts`` is null or empty."""
    return pl.any_horizontal([pl.col(s).fill_null("") == "" for s in texts])


def any_unparsed(pairs: Sequence[tuple[str, str]]) -> pl.Expr:
    """True where a ``(number, text)`` pair has text that did not cast to a number."""
    return pl.any_horizontal(
        [pl.col(v).is_null() & (pl.col(s).fill_null("") != "") for v, s in pairs]
    )


def first_reason(rules: Sequence[tuple[pl.Expr, str | None]]) -> pl.Expr:
    """The reason of the first rule whose condition holds (a null condition does not), else null.

    Parameters
    ----------
    rules : sequence of (condition, reason)
        Boolean expressions, in order; a reason ``None`` keeps the line (blank lines,
        comments, record types that are only counted).
    """
    (cond, reason), *rest = rules
    chain = pl.when(cond).then(pl.lit(reason, dtype=pl.String))
    for cond, reason in rest:
        chain = chain.when(cond).then(pl.lit(reason, dtype=pl.String))
    return chain.otherwise(pl.lit(None, dtype=pl.String))


def kept_rows(lf: pl.LazyFrame, reason: pl.Expr, keep: pl.Expr, columns: Sequence) -> pl.LazyFrame:
    """Rows of ``lf`` with their ``reason``; ``text`` only on rejected rows.

    Parameters
    ----------
    keep : expression
        The lines that are rows at all (not blank, not comments).
    columns : sequence of str or expression
        The columns to keep before ``reason`` and ``text``.
    """
    return (
        lf.with_columns(reason.alias("reason"))
        .filter(keep)
        .select(
            *columns,
            "reason",
            pl.when(pl.col("reason").is_not_null()).then(pl.col("text")).alias("text"),
        )
    )


def row_counts(frame: pl.DataFrame | pl.LazyFrame, *by: str) -> dict[str, int]:
    """Rows per value of the ``by`` columns, sorted by them; keys ``"a:b"`` for two columns."""
    counts = frame.lazy().group_by(*by).len().sort(*by).collect()
    return {":".join(str(r[c]) for c in by): int(r["len"]) for r in counts.iter_rows(named=True)}


def parsed_log(
    path: Path,
    fmt: str,
    streams: Mapping[str, pl.DataFrame],
    unread: pl.DataFrame,
    unit_s: float,
    info: Mapping[str, Any],
) -> ParsedLog:
    """What a reader returns: every canonical stream with ``t_s``, the unread lines, ``info``.

    Parameters
    ----------
    streams : mapping str -> DataFrame
        The canonical frames read (``t_raw`` in the log's unit); a missing stream is empty.
    unread : DataFrame
        The rejected lines (``sightline.io.canonical.REJECTED_SCHEMA``).
    unit_s : float
        Seconds per unit of ``t_raw``.
    info : mapping
        The reader's counts; ``format``, ``unknown_tags`` and ``unread_by_reason`` (rows of
        ``unread`` per tag and per reason) and the time base
        (:func:`sightline.io.canonical.add_time`) are added.
    """
    complete = {s: streams.get(s, empty_stream(s)) for s in STREAMS}
    timed, time_info = add_time(complete, unit_s)
    full = {
        "format": fmt,
        **info,
        "unknown_tags": row_counts(unread.filter(pl.col("reason") == "unknown_tag"), "stream"),
        "unread_by_reason": row_counts(unread, "reason"),
        **time_info,
    }
    return ParsedLog(path, fmt, timed, unread, full)
