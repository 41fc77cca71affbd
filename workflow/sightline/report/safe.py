"""Text from a session, made safe where it meets HTML and CSV.

Session text (``description``, log file names, ``paper_ref``, error messages that quote a
log line or a YAML key) is written by whoever recorded the session, and reports are opened by
people who did not. Two boundaries make it inert:

* **HTML.** Every string a page prints is escaped (:func:`escape_text`) unless it is
  :class:`Html`: markup the package wrote itself. :func:`html_format` fills a template (the
  prose of a page, which may hold ``<b>``) with escaped values and returns :class:`Html`, so
  a value is escaped exactly once however the pieces are nested. great-tables receives plain
  strings only (never ``md()`` or ``html()``), which it escapes itself.
* **CSV.** A text cell that begins with ``=``, ``+``, ``-``, ``@``, a tab or a carriage
  return is written with a leading ``'`` (:func:`csv_safe_cell`), so that a spreadsheet shows
  it as text instead of running it as a formula; :func:`csv_unguard_frame` takes the quote
  off again when the pipeline reads its own CSV back. Numeric columns, and text cells that
  are a plain number (``-3.5``), are left as they are.
"""

from __future__ import annotations

import html
import re
import string
from collections.abc import Iterable
from typing import Any

import polars as pl

#: First characters that make a spreadsheet read a cell as a formula (OWASP CSV injection).
FORMULA_START = ("=", "+", "-", "@", "\t", "\r")
#: The prefix that makes a spreadsheet read such a cell as text.
CSV_GUARD = "'"
#: A plain decimal number (whole text; Python ``fullmatch``, or anchored for polars).
_NUMBER = r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?"
#: A formula character followed by at least one more character (a lone ``-`` is a placeholder).
_FORMULA = r"(?s)^[=+\-@\t\r]."


class Html(str):
    """A string that is already HTML (markup written by the package, values escaped).

    Anything else that reaches a page is escaped. Build one with :func:`html_format`,
    :func:`join_html` or :func:`escape_text`, never from session text directly.
    """

    __slots__ = ()


def escape_text(value: Any) -> Html:
    """``value`` as HTML text: ``& < > " '`` escaped; :class:`Html` is returned unchanged.

    Safe in element content and in quoted attribute values.
    """
    if isinstance(value, Html):
        return value
    return Html(html.escape(str(value), quote=True))


class _HtmlFormatter(string.Formatter):
    """``str.format`` that escapes every formatted field (after its format spec)."""

    def format_field(self, value: Any, format_spec: str) -> str:
        if isinstance(value, Html):
            return Html(format(str(value), format_spec))
        return escape_text(format(value, format_spec))

    def convert_field(self, value: Any, conversion: str | None) -> Any:
        if conversion is None or (isinstance(value, Html) and conversion == "s"):
            return value
        return super().convert_field(value, conversion)


_FORMATTER = _HtmlFormatter()


def html_format(template: str, **values: Any) -> Html:
    """Fill ``template`` (trusted HTML with ``{name}`` fields) with escaped ``values``.

    Works as ``template.format(**values)``: indexing (``{time[base]}``), attributes and format
    specs (``{x:.3f}``) apply to the value, then the text of the field is escaped, unless the
    value is :class:`Html`.
    """
    return Html(_FORMATTER.vformat(template, (), values))


def join_html(separator: str, items: Iterable[Any]) -> Html:
    """``separator.join(items)`` with the separator and each non-:class:`Html` item escaped."""
    return Html(escape_text(separator).join(escape_text(i) for i in items))


def _needs_guard(value: str) -> bool:
    """After any leading ``'``: a formula character and more, and not a plain number."""
    bare = value.lstrip(CSV_GUARD)
    return bool(re.match(_FORMULA, bare)) and not re.fullmatch(_NUMBER, bare)


def csv_safe_cell(value: Any) -> Any:
    """A text cell a spreadsheet will not run as a formula.

    A string that begins with one of :data:`FORMULA_START` gets a leading ``'``, unless it is
    a plain decimal number (``-3.5``, ``+1e-3``), which stays a number, or that character
    alone (``-``, a placeholder). A string that already
    begins with ``'`` and then such a character gets one more, so that
    :func:`csv_unguard_cell` gives back exactly what was written. Anything else (numbers,
    ``None``) is returned unchanged.
    """
    if isinstance(value, str) and _needs_guard(value):
        return CSV_GUARD + value
    return value


def csv_unguard_cell(value: Any) -> Any:
    """The inverse of :func:`csv_safe_cell` (for reading a CSV the pipeline wrote)."""
    if isinstance(value, str) and value.startswith(CSV_GUARD) and _needs_guard(value[1:]):
        return value[1:]
    return value


def _text_columns(df: pl.DataFrame) -> list[str]:
    return [c for c, t in df.schema.items() if t == pl.String]


def _needs_guard_expr(col: pl.Expr) -> pl.Expr:
    bare = col.str.replace(r"^'*", "")
    return bare.str.contains(_FORMULA) & ~bare.str.contains(f"^{_NUMBER}$")


def csv_safe_frame(df: pl.DataFrame) -> pl.DataFrame:
    """``df`` with :func:`csv_safe_cell` applied to every text (``String``) column."""
    return df.with_columns(
        pl.when(_needs_guard_expr(pl.col(c)))
        .then(pl.lit(CSV_GUARD) + pl.col(c))
        .otherwise(pl.col(c))
        .alias(c)
        for c in _text_columns(df)
    )


def csv_unguard_frame(df: pl.DataFrame) -> pl.DataFrame:
    """``df`` with :func:`csv_unguard_cell` applied to every text column (after reading)."""
    return df.with_columns(
        pl.when(pl.col(c).str.starts_with(CSV_GUARD) & _needs_guard_expr(pl.col(c).str.slice(1)))
        .then(pl.col(c).str.slice(1))
        .otherwise(pl.col(c))
        .alias(c)
        for c in _text_columns(df)
    )
