"""Adapters of the zero-error validation rules (``zero_error_2d``, ``zero_error_3d``).

Read the scenario file, call :mod:`sightline.studies.zero_error`, write the CSV twin, the
great-tables HTML page and the figures under ``reports/validation/``.
"""

from __future__ import annotations

from pathlib import Path

from sightline.adapters.common import param, stage_log
from sightline.adapters.studies.writing import write_page
from sightline.report.tables import gt_table, write_csv
from sightline.settings.studies import ZeroError
from sightline.studies import pages
from sightline.studies import zero_error as ze
from sightline.studies.pages import say


def run_zero_error_2d(input, output, params, log) -> None:  # noqa: A002
    """Rule ``zero_error_2d``: Appendix A scenarios -> CSV, HTML, Figure 4-18/4-19 PNGs."""
    with stage_log(log, "zero_error_2d") as logger:
        raw = dict(param(params, "zero_error"))
        cfg = ZeroError.from_mapping(raw, "zero_error")
        two_d = ze.load_scenarios(input.scenarios)["two_d"]
        df = ze.zero_error_2d(two_d, cfg.max_error_2d_m, cfg.max_forms_diff_m)
        write_csv(df, output.csv)
        ze.figure_2d(df, two_d["target_m"], output.figure)
        reported = two_d.get("reported_max_error_m")
        ze.figure_2d_errors(df, cfg.max_error_2d_m, reported, output.errors_figure)
        logger.info(
            "max error %.3e m, max forms diff %.3e m, pass=%s",
            df["error_m"].max(),
            df["forms_diff_m"].max(),
            bool(df["within_bound"].all()),
        )
        x, y = two_d["target_m"][:2]
        table = gt_table(
            df.select(pages.ZERO_ERROR_2D_COLUMNS),
            say("zero_error_2d.table"),
            subtitle=say("zero_error_2d.subtitle", x=x, y=y),
            decimals=4,
        ).fmt_scientific(columns=["error_m", "forms_diff_m", "error_printed_angles_m"], n_sigfig=3)
        write_page(
            output.html,
            say("zero_error_2d.title"),
            [table],
            pages.zero_error_2d_notes(df, cfg, reported),
            [output.figure, output.errors_figure],
        )


def run_zero_error_3d(input, output, params, log) -> None:  # noqa: A002
    """Rule ``zero_error_3d``: Figures 4-20..4-23 scenarios -> CSV, HTML, one PNG per group."""
    with stage_log(log, "zero_error_3d") as logger:
        three_d = ze.load_scenarios(input.scenarios)["three_d"]
        df = ze.zero_error_3d(three_d)
        write_csv(df, output.csv)
        by_id = {Path(f).stem.removeprefix("zero_error_3d_"): str(f) for f in output.figures}
        for group in three_d["groups"]:
            ze.figure_3d_group(df, group, by_id[group["id"]])
        logger.info(
            "%d/%d match the printed values; max |diff| %.3e m",
            int(df["matches_paper"].sum()),
            df.height,
            df["max_abs_diff_m"].max(),
        )
        table = (
            gt_table(
                df.select(pages.ZERO_ERROR_3D_COLUMNS),
                say("zero_error_3d.table"),
                subtitle=say("zero_error_3d.subtitle"),
                decimals=4,
            )
            .fmt_scientific(
                columns=["diff_m", "max_abs_diff_m", "dist_to_A_m", "dist_to_B_m"], n_sigfig=3
            )
            .fmt_number(columns="condition_r", decimals=3)
        )
        write_page(
            output.html,
            say("zero_error_3d.title"),
            [table],
            pages.zero_error_3d_notes(df),
            [by_id[g["id"]] for g in three_d["groups"]],
        )
