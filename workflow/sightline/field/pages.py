"""The HTML pages of the field-test family: title, tables and notes of ``metrics.html`` (one
session), ``summary.html`` (all sessions) and ``gps_static.html`` (GPS on a marker).

The wording is in ``field/prose.yaml``; the tables are the frames the stage writes as CSV.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import polars as pl
from great_tables import GT

from sightline.field.tables import metrics_html_columns, observer_html_columns
from sightline.report.prose import prose, prose_html
from sightline.report.safe import join_html
from sightline.report.tables import gt_table


@dataclass(frozen=True)
class Page:
    """What ``sightline.report.tables.write_html_page`` writes, but for the images.

    Notes are text (escaped on the page) or :class:`~sightline.report.safe.Html`.
    """

    title: str
    tables: list[GT] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


def _text(key: str, **values: Any) -> Any:
    return prose("field", key, **values)


def metrics_page(
    session: str,
    description: str | None,
    comparison: pl.DataFrame,
    metrics: pl.DataFrame,
    observers: pl.DataFrame,
) -> Page:
    """``metrics.html`` of one session: the report's table, the metrics and the observers
    (what made them is the page's footer, :mod:`sightline.report.footer`)."""
    tables = [
        gt_table(comparison, _text("metrics.comparison_caption")),
        gt_table(
            metrics.select(metrics_html_columns(metrics)),
            _text("metrics.metrics_caption"),
            subtitle=_text("metrics.metrics_subtitle"),
            decimals=3,
        ),
        gt_table(
            observers.select(observer_html_columns(observers)),
            _text("metrics.observers_caption"),
            decimals=3,
        ),
    ]
    notes = [
        prose_html("field", "metrics.session", session=session, description=description or ""),
        _text("metrics.notes"),
    ]
    return Page(_text("metrics.title", session=session), tables, notes)


def summary_page(summary: pl.DataFrame, failed: Mapping[str, Mapping[str, str]]) -> Page:
    """``summary.html``: the summary table, what it holds, and the sessions that failed
    (``failed``: {session: {"failed_stage": rule, "error": message}})."""
    notes = list(_text("summary.notes"))
    if failed:
        sessions = join_html(
            "; ",
            (
                prose_html(
                    "field",
                    "summary.failed_session",
                    session=s,
                    stage=w["failed_stage"],
                    error=w["error"],
                )
                for s, w in sorted(failed.items())
            ),
        )
        notes.append(prose_html("field", "summary.failed", sessions=sessions))
    decimals = {c: 3 for c, t in summary.schema.items() if t.is_float()}
    table = gt_table(summary, _text("summary.caption"), decimals=decimals)
    return Page(_text("summary.title"), [table], notes)


def gps_static_page(session: str, description: str | None, table: pl.DataFrame) -> Page:
    """``gps_static.html`` of one marker session: the precision and bias row."""
    return Page(
        _text("gps_static.title", session=session),
        [gt_table(table, _text("gps_static.caption"), decimals=3)],
        [description or "", _text("gps_static.notes")],
    )
