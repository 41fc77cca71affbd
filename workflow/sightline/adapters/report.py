"""Rule adapters of the report family: ``paper_comparison`` (``reports/paper_comparison.*``)
and ``index`` (``reports/index.html``)."""

from __future__ import annotations

import csv
from pathlib import Path

import polars as pl
import yaml

from sightline import failures
from sightline.adapters.common import param, stage_log
from sightline.provenance import write_parquet
from sightline.records import stamp
from sightline.report.footer import add_footer
from sightline.report.index import write_index
from sightline.report.prose import prose
from sightline.report.tables import gt_table, read_csv, write_csv, write_html_page
from sightline.settings.studies import PaperComparison


def run_index(input, output, params, log) -> None:
    """List the run's files in the index's folder (``reports/``); the inputs are all targets.

    Inputs: ``summary`` (the field-test summary, built from the run's sessions) and every other
    target. Params: ``sessions`` (the ids of the sessions whose stages the run builds: the
    folders of other sessions under ``reports/`` are named as orphaned, not linked),
    ``failed_sessions``, ``simulated_sessions``, ``plans`` (the run's plan ids: the folders of
    other plans under ``reports/plans/`` are named as orphaned too).
    """
    with stage_log(log, "index") as logger:
        missing = [str(p) for p in input if not Path(p).exists()]
        if missing:  # cannot happen under snakemake; guards direct calls
            logger.warning("inputs missing: %s", ", ".join(missing))
        reports_dir = Path(output[0]).parent
        summary = Path(param(input, "summary", reports_dir / "field_tests" / "summary.csv"))
        failed = dict(param(params, "failed_sessions") or {})
        for f in failures.failed_sessions(summary):
            failed[f["session"]] = f"{f['failed_stage']}: {f['error']}"
        sessions = param(params, "sessions", None)
        path = write_index(
            reports_dir,
            output[0],
            failed,
            list(param(params, "simulated_sessions") or []),
            answer=_summary_rows(summary),
            sessions=None if sessions is None else list(sessions),
            failed_plans=_failed_plans(reports_dir / "plans"),
            plans=param(params, "plans", None),
        )
        add_footer(path)
        stamp(path)
        logger.info("wrote %s listing the reports under %s", path, reports_dir)


def _failed_plans(plans_dir: Path) -> dict[str, str]:
    """{plan: message} of every plan whose table is a failure record (rule ``plan``)."""
    out = {}
    for path in sorted(plans_dir.glob("*/placements.csv")):
        failure = failures.read(path)
        if failure is not None:
            out[path.parent.name] = f"{failure['failed_stage']}: {failure['error']}"
    return out


def _summary_rows(path: Path) -> list[dict[str, str]]:
    """The rows of the field-test summary (``[]`` when there is none), as text."""
    if not path.is_file():
        return []
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _read_optional_csv(path: str | None, logger) -> pl.DataFrame | None:
    if not path or not Path(path).exists():
        logger.warning("paper_comparison: %s missing; its rows are left out", path)
        return None
    return read_csv(path, infer_schema_length=None)


def run_paper_comparison(input, output, params, log) -> None:  # noqa: A002
    """``reports/paper_comparison.{csv,html}``: every number and finding of the report."""
    from sightline.report.paper_comparison import build_comparison, page_notes, summary_by_section

    tol = dict(param(params, "comparison"))
    tolerances = PaperComparison.from_mapping(tol, "studies.paper_comparison")
    with stage_log(log, "paper_comparison") as logger:
        paper = yaml.safe_load(Path(input.paper).read_text())
        names = [
            "mc2d_static",
            "mc2d_distance",
            "mc2d_distance_bias",
            "angle_sweep_2d",
            "covariance_mapping",
            "mc3d_static",
            "mc3d_noise_sweep",
            "mc3d_moving",
        ]
        frames: dict[str, pl.DataFrame | None] = {n: pl.read_parquet(input[n]) for n in names}
        for n in ("zero_error_2d", "zero_error_3d", "field_summary"):
            frames[n] = _read_optional_csv(input.get(n), logger)
        df = build_comparison(
            frames, paper, tolerances, float(param(params, "zero_error")["max_error_2d_m"])
        )
        present = [f for f in [str(p) for p in input] if Path(f).exists()]
        write_parquet(df, output.parquet, "paper_comparison", {"tolerances": tol}, present)
        write_csv(df, output.csv)
        page = "paper_comparison.page"
        gts = [
            gt_table(summary_by_section(df), prose("report", f"{page}.summary_table"), decimals=0),
            gt_table(df.drop("source"), prose("report", f"{page}.table"), decimals=4),
        ]
        write_html_page(output.html, prose("report", f"{page}.title"), gts, page_notes(df))
        logger.info(
            "paper_comparison: %d rows, %d agree", df.height, (df["status"] == "agrees").sum()
        )
