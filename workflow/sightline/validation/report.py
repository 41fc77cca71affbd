"""The readable twin of a validation report: its tables, and the notes and tables of its page.

:func:`summary_tables` turns the JSON-able report of
:func:`sightline.validation.streams.validate_streams` into frames (the ``sightline validate``
command prints the ``streams`` one); :func:`page_notes` and :func:`page_tables` are the
content of ``reports/sessions/<s>/validation_<o>.html``, worded in ``validation/prose.yaml``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import polars as pl
from great_tables import GT

from sightline.io.canonical import STREAMS
from sightline.report.prose import prose, prose_html
from sightline.report.tables import gt_table

#: columns of the ``streams`` table: one row per canonical stream
STREAMS_TABLE: dict[str, pl.DataType] = {
    "stream": pl.String,
    "source": pl.String,
    "required": pl.Boolean,
    "rows_read": pl.Int64,
    "rows_validated": pl.Int64,
    "rate_hz": pl.Float64,
    "span_s": pl.Float64,
    "nan_rows_pct": pl.Float64,
    "gaps": pl.Int64,
    "max_gap_s": pl.Float64,
    "samples_in_window": pl.Int64,
    "dropped": pl.Int64,
    "repaired": pl.Int64,
}
#: columns of the ``rejections`` table: one row per action and reason
REJECTIONS_TABLE: dict[str, pl.DataType] = {
    "action": pl.String,
    "reason": pl.String,
    "rows": pl.Int64,
}
#: columns of the ``clock`` table: one row per stream compared
CLOCK_TABLE: dict[str, pl.DataType] = {
    "stream": pl.String,
    "start_s": pl.Float64,
    "end_s": pl.Float64,
    "status": pl.String,
    "offset_s": pl.Float64,
    "correction_s": pl.Float64,
}


def _stream_row(stream: str, e: Mapping[str, Any]) -> dict[str, Any]:
    return {
        "stream": stream,
        "source": e.get("source") or "",
        "required": bool(e["required"]),
        "rows_read": int(e["rows_read"]),
        "rows_validated": int(e["rows_validated"]),
        "rate_hz": e["rate_hz"],
        "span_s": float(e["span_s"]),
        "nan_rows_pct": 100.0 * float(e["nan_row_fraction"]),
        "gaps": int(e["gaps"]),
        "max_gap_s": e["max_gap_s"],
        "samples_in_window": int(e["samples_in_window"]),
        "dropped": int(sum(e["dropped_by_reason"].values())),
        "repaired": int(sum(e["repaired_by_reason"].values())),
    }


def summary_tables(report: Mapping[str, Any]) -> dict[str, pl.DataFrame]:
    """Tables of a validation report: ``streams``, ``rejections``, ``clock``.

    ``streams`` has one row per canonical stream: rows read / validated, median rate (Hz),
    span (s), NaN rows (%), gaps, samples in the window, dropped and repaired counts.
    ``rejections`` counts the rows per action and reason; ``clock`` gives each compared
    stream's span (s), status, offset (s) and correction (s).
    """
    streams = pl.DataFrame(
        [_stream_row(s, report["streams"][s]) for s in STREAMS], schema=STREAMS_TABLE
    )
    rej = []
    for key, n in sorted(report["rejected_by_reason"].items()):
        action, _, reason = key.partition(":")
        rej.append({"action": action, "reason": reason, "rows": int(n)})
    rejections = pl.DataFrame(rej, schema=REJECTIONS_TABLE)
    clock_rows = [
        {
            "stream": s,
            **{c: e[c] for c in ("start_s", "end_s", "status")},
            **{c: e.get(c) for c in ("offset_s", "correction_s")},
        }
        for s, e in report["clock"]["streams"].items()
    ]
    clock = pl.DataFrame(clock_rows, schema=CLOCK_TABLE)
    return {"streams": streams, "rejections": rejections, "clock": clock}


def page_title(session: str, observer: str) -> str:
    """Title of the validation page of one observer."""
    return prose("validation", "page.title", session=session, observer=observer)


def page_notes(report: Mapping[str, Any]) -> list[str]:
    """Notes of the validation page: the verdict, every problem and warning, the time base.

    The sentences (``validation/prose.yaml``, ``page.*``) take their values from ``report``;
    the verdict (which names the log file) is HTML with its values escaped, the others text.
    """
    verdict = prose("validation", "page.usable" if report["usable"] else "page.not_usable")
    window = report["time"]["window_s"] or prose("validation", "page.whole_log")
    return [
        prose_html("validation", "page.verdict", verdict=verdict, **report),
        *[prose("validation", "page.problem", text=p) for p in report["problems"]],
        *[prose("validation", "page.warning", text=w) for w in report["warnings"]],
        prose("validation", "page.time", window=window, **report),
    ]


def page_tables(tables: Mapping[str, pl.DataFrame]) -> list[GT]:
    """The great-tables of the page from :func:`summary_tables`: streams, rejections, clock."""

    def caption(name: str, key: str) -> str:
        return prose("validation", f"page.tables.{name}.{key}")

    return [
        gt_table(
            tables["streams"],
            caption("streams", "title"),
            caption("streams", "subtitle"),
            decimals=3,
        ),
        gt_table(tables["rejections"], caption("rejections", "title"), decimals=0),
        gt_table(tables["clock"], caption("clock", "title"), decimals=3),
    ]
