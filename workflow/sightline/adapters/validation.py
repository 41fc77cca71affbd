"""Rule adapter of the validation family: ``validate``.

Canonical streams -> ``validated/*.parquet``, ``rejected.parquet``, ``validation.json`` and
``reports/sessions/<s>/validation_<o>.{html,csv}``; a log that cannot serve fails the job with
``LogError`` (after the report is logged).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import polars as pl

from sightline.adapters.common import param, stage_log
from sightline.errors import LogError
from sightline.io.canonical import STREAMS
from sightline.io.lines import ReadLimits
from sightline.provenance import write_json, write_parquet
from sightline.report.tables import write_csv, write_html_page
from sightline.settings.validation import Validation
from sightline.validation.observer import validate_observer
from sightline.validation.report import page_notes, page_tables, page_title, summary_tables


def write_report_html(
    report: Mapping[str, Any], html: str | Path, csv: str | Path, title: str
) -> None:
    """The readable twin of ``validation.json``: notes + great-tables tables + CSV."""
    tables = summary_tables(report)
    write_csv(tables["streams"], csv, float_precision=6)
    write_html_page(html, title, page_tables(tables), page_notes(report))


def run_validate(input, output, params, wildcards, log) -> None:
    """Rule ``validate``: canonical streams -> validated streams, rejected rows, reports."""
    with stage_log(log, "validate") as logger:
        limits = Validation.from_mapping(param(params, "validation"), "validation")
        sess = dict(param(params, "session") or {})
        info = json.loads(Path(param(input, "info")).read_text())
        raw = Path(param(input, "log"))
        streams = {s: pl.read_parquet(param(input, s)) for s in STREAMS}
        unread = pl.read_parquet(param(input, "unread"))
        result = validate_observer(
            streams,
            unread,
            info,
            raw,
            limits,
            sess.get("kind", "field_test"),
            sess.get("window_s"),
            str(raw),
            ReadLimits.from_config(param(params, "limits", None)),
        )
        report = {**result.report, "session": wildcards.session, "observer": wildcards.observer}
        for row in summary_tables(report)["streams"].iter_rows(named=True):
            logger.info(
                "%s: %d read, %d validated, rate %s Hz, span %.3f s, NaN rows %.2f %%",
                row["stream"],
                row["rows_read"],
                row["rows_validated"],
                f"{row['rate_hz']:.4g}" if row["rate_hz"] is not None else "-",
                row["span_s"],
                row["nan_rows_pct"],
            )
        for w in report["warnings"]:
            logger.warning("%s", w)
        for key, n in report["rejected_by_reason"].items():
            logger.info("rejected %s: %d", key, n)
        if not result.usable:
            raise LogError("; ".join(result.problems))
        rec = {"validation": limits.to_dict(), "session": sess}
        inputs = [param(input, s) for s in STREAMS] + [param(input, "unread"), param(input, "info")]
        for s in STREAMS:
            write_parquet(result.streams[s], param(output, f"v_{s}"), "validate", rec, inputs)
        write_parquet(result.rejected, param(output, "rejected"), "validate", rec, inputs)
        write_json(report, param(output, "report"), "validate", rec, inputs)
        write_report_html(
            report,
            param(output, "html"),
            param(output, "csv"),
            page_title(wildcards.session, wildcards.observer),
        )
