"""Tables as a CSV twin (machine-readable) plus a standalone great-tables HTML page.

Both writers are where session text meets HTML and CSV (:mod:`sightline.report.safe`): the
page escapes its title, every note that is not :class:`~sightline.report.safe.Html` and the
image paths; great-tables escapes the plain strings it is given (titles, cells); the CSV
writer keeps text cells from being run as spreadsheet formulas.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any
from urllib.parse import quote

import polars as pl
from great_tables import GT

from sightline.records import in_job, stamp
from sightline.report.safe import csv_safe_frame, csv_unguard_frame, escape_text

PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{title}</title>
<style>body{{font-family:system-ui,sans-serif;margin:2em;max-width:80em}}
p.note{{color:#444;max-width:60em}}
footer.provenance{{color:#555;font-size:85%;max-width:60em;border-top:1px solid #ccc;
margin-top:2em;padding-top:.4em}}</style></head>
<body>
{body}
</body></html>
"""


def write_csv(df: pl.DataFrame, path: str | Path, float_precision: int | None = None) -> Path:
    """Write the machine-readable twin of a table (UTF-8, header, ``.`` decimal).

    Text cells that a spreadsheet would run as a formula (``=``, ``+``, ``-``, ``@`` first)
    get a leading ``'`` (:func:`sightline.report.safe.csv_safe_cell`); numbers are unchanged.
    Read it back with :func:`read_csv`. In a job, the job's provenance record is written
    beside it (``<path>.provenance.json``, :func:`sightline.records.stamp`).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    csv_safe_frame(df).write_csv(path, float_precision=float_precision)
    return stamp(path)


def read_csv(path: str | Path, **kwargs: Any) -> pl.DataFrame:
    """Read a CSV written by :func:`write_csv` (``polars.read_csv`` options), guards removed."""
    return csv_unguard_frame(pl.read_csv(path, **kwargs))


def gt_table(
    df: pl.DataFrame,
    title: str,
    subtitle: str | None = None,
    decimals: int | Mapping[str, int] = 4,
    source_note: str | None = None,
) -> GT:
    """A great-tables table of ``df`` with numbers formatted.

    ``decimals`` is one count for every float column or a ``{column: count}`` mapping.
    """
    table_id = re.sub(r"[^a-z0-9]+", "-", title.lower()).strip("-") or "table"
    gt = GT(df, id=table_id).tab_header(title=title, subtitle=subtitle)
    floats = [c for c, t in df.schema.items() if t.is_float()]
    if isinstance(decimals, Mapping):
        for col, n in decimals.items():
            if col in df.columns:
                gt = gt.fmt_number(columns=col, decimals=n)
        rest = [c for c in floats if c not in decimals]
        if rest:
            gt = gt.fmt_number(columns=rest, n_sigfig=5)
    elif floats:
        gt = gt.fmt_number(columns=floats, decimals=decimals)
    if source_note:
        gt = gt.tab_source_note(source_note)
    return gt


def write_html_page(
    path: str | Path,
    title: str,
    tables: Sequence[GT] = (),
    notes: Sequence[str] = (),
    images: Sequence[str] = (),
) -> Path:
    """Write a standalone HTML page (opens offline) with notes, tables and relative images.

    The title and every note are text, escaped, unless they are
    :class:`~sightline.report.safe.Html` (prose filled by ``prose_html``); image paths are
    URL-quoted. In a job, the page ends with its provenance footer
    (:mod:`sightline.report.footer`) and the job's record is embedded in a ``<meta>`` element
    (:func:`sightline.records.stamp`).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    title = escape_text(title)
    parts = [f"<h1>{title}</h1>"]
    parts += [f'<p class="note">{escape_text(n)}</p>' for n in notes]
    parts += [t.as_raw_html() for t in tables]
    parts += [
        f'<p><img src="{escape_text(quote(src))}" alt="{escape_text(src)}" '
        'style="max-width:100%"></p>'
        for src in images
    ]
    if in_job():  # what the page was made from, and how to audit it
        from sightline.report.footer import footer_html

        parts.append(footer_html(path))
    path.write_text(PAGE.format(title=title, body="\n".join(parts)))
    return stamp(path)


def write_table(
    df: pl.DataFrame,
    csv_path: str | Path,
    html_path: str | Path,
    title: str,
    subtitle: str | None = None,
    decimals: int | Mapping[str, int] = 4,
    notes: Sequence[str] = (),
    images: Sequence[str] = (),
) -> None:
    """Write ``df`` as CSV and as a great-tables HTML page with optional notes and figures."""
    write_csv(df, csv_path)
    write_html_page(html_path, title, [gt_table(df, title, subtitle, decimals)], notes, images)
