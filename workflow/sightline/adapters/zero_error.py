"""Rule adapters of the zero-error validation (rules ``zero_error_2d``, ``zero_error_3d``).

Read the scenario file, call :mod:`sightline.studies.zero_error`, write the CSV twin, the
great-tables HTML page and the figures under ``reports/validation/``. The report writers
(great-tables, matplotlib) are imported when a rule runs, not when snakemake parses the rules.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from sightline.adapters.common import relpath, stage_log
from sightline.provenance import provenance_record
from sightline.studies import zero_error as ze

HTML_2D_COLUMNS = [
    "scenario",
    "x_a_m",
    "y_a_m",
    "theta_a_deg",
    "theta_a_printed_deg",
    "x_b_m",
    "y_b_m",
    "theta_b_deg",
    "theta_b_printed_deg",
    "x_m",
    "y_m",
    "error_m",
    "forms_diff_m",
    "error_printed_angles_m",
    "status",
    "status_printed_angles",
    "note",
]
HTML_3D_COLUMNS = [
    "scenario",
    "x_m",
    "y_m",
    "z_m",
    "paper_x_m",
    "paper_y_m",
    "paper_z_m",
    "diff_m",
    "max_abs_diff_m",
    "matches_paper",
    "dist_to_A_m",
    "dist_to_B_m",
    "condition_r",
]


def group_ids(scenarios_file: str | Path) -> list[str]:
    """Ids of the 3-D scenario groups (for the rule's figure outputs)."""
    return ze.group_ids(ze.load_scenarios(scenarios_file))


def _provenance_note(stage: str, params: Mapping[str, Any], inputs: list[str]) -> str:
    rec = provenance_record(stage, params, inputs)
    files = ", ".join(f"{p} (sha256 {h[:12]})" for p, h in rec["inputs"].items())
    return f"Produced by sightline {rec['version']}, rule {stage}, from {files}."


def run_2d(input, output, params, log) -> None:
    """Rule ``zero_error_2d``: Appendix A scenarios -> CSV, HTML, Figure 4-18/4-19 PNGs."""
    from sightline.report.tables import gt_table, write_csv, write_html_page

    with stage_log(log, "zero_error_2d") as logger:
        cfg = dict(params.zero_error)
        spec = ze.load_scenarios(input.scenarios)
        two_d = spec["two_d"]
        df = ze.zero_error_2d(two_d, cfg["max_error_2d_m"], cfg["max_forms_diff_m"])
        write_csv(df, output.csv)
        ze.figure_2d(df, two_d["target_m"], output.figure)
        reported = two_d.get("reported_max_error_m")
        ze.figure_2d_errors(df, cfg["max_error_2d_m"], reported, output.errors_figure)
        max_err = df["error_m"].max()
        max_forms = df["forms_diff_m"].max()
        printed = df["error_printed_angles_m"]
        passed = bool(df["within_bound"].all())
        logger.info("max error %.3e m, max forms diff %.3e m, pass=%s", max_err, max_forms, passed)
        notes = [
            f"<b>{'PASS' if passed else 'FAIL'}</b>: largest error with the angles derived from "
            f"the positions and the target (Eq. 4-23 with atan2, Eq. 4-24): {max_err:.3e} m "
            f"(bound {cfg['max_error_2d_m']:g} m); largest distance between the law-of-sines "
            f"(Eq. 2-1..2-15) and the linear-solve solutions: {max_forms:.3e} m "
            f"(bound {cfg['max_forms_diff_m']:g} m).",
            f"With the angles as printed in Appendix A (4 decimals) the error is "
            f"{printed.filter(printed > 0).min():.1e} to {printed.max():.1e} m "
            f"({(printed == 0).sum()} scenario(s) with exact inputs: 0): the rounding of the "
            f"printed inputs, not the algorithm. The report states errors of at most "
            f"{reported if reported is not None else 'n/a'} m, which its printed inputs "
            f"cannot reproduce.",
            "Angles: theta counter-clockwise from +x (Appendix A); the CSV also carries the "
            "heading from +y (Eq. 4-24). status: 'ok', or which observer the solution lies "
            "behind.",
        ]
        notes += [
            f"Scenario {r['scenario']}: {r['note']}" for r in df.iter_rows(named=True) if r["note"]
        ]
        notes.append(_provenance_note("zero_error_2d", cfg, [input.scenarios]))
        table = gt_table(
            df.select(HTML_2D_COLUMNS),
            "2-D zero-error validation (report Section 4.2, Appendix A)",
            subtitle=f"target ({two_d['target_m'][0]:g} m, {two_d['target_m'][1]:g} m)",
            decimals=4,
        ).fmt_scientific(columns=["error_m", "forms_diff_m", "error_printed_angles_m"], n_sigfig=3)
        write_html_page(
            output.html,
            "2-D zero-error validation",
            [table],
            notes,
            [relpath(output.figure, output.html), relpath(output.errors_figure, output.html)],
        )


def run_3d(input, output, params, log) -> None:
    """Rule ``zero_error_3d``: Figures 4-20..4-23 scenarios -> CSV, HTML, one PNG per group."""
    from sightline.report.tables import gt_table, write_csv, write_html_page

    with stage_log(log, "zero_error_3d") as logger:
        cfg = dict(params.zero_error)
        spec = ze.load_scenarios(input.scenarios)
        three_d = spec["three_d"]
        df = ze.zero_error_3d(three_d)
        write_csv(df, output.csv)
        figures = [str(f) for f in output.figures]
        by_id = {Path(f).stem.removeprefix("zero_error_3d_"): f for f in figures}
        for group in three_d["groups"]:
            ze.figure_3d_group(df, group, by_id[group["id"]])
        matches = int(df["matches_paper"].sum())
        max_abs = df["max_abs_diff_m"].max()
        meeting = df.filter(df["dist_to_A_m"] + df["dist_to_B_m"] < 1e-9)["scenario"].to_list()
        logger.info(
            "%d/%d match the printed values; max |diff| %.3e m", matches, df.height, max_abs
        )
        notes = [
            f"<b>{'PASS' if matches == df.height else 'FAIL'}</b>: {matches} of {df.height} "
            f"least-squares points (Eq. 2-16..2-32, Moore-Penrose pseudo-inverse) equal the "
            f"report's MATLAB values to the decimals printed; largest coordinate difference "
            f"{max_abs:.2e} m (the printed values are rounded to 0-4 decimals).",
            "Line of sight u = (cos p sin yaw, cos p cos yaw, sin p): yaw clockwise from +y "
            "(+x = 90 deg), pitch up. dist_to_A_m / dist_to_B_m: perpendicular distance from "
            "the point to each line; equal for two lines, as the report checks (Section 4.3); "
            f"zero where the lines truly intersect (scenarios {', '.join(map(str, meeting))}). "
            "condition_r: condition number of R (Eq. 2-25).",
            _provenance_note("zero_error_3d", cfg, [input.scenarios]),
        ]
        table = (
            gt_table(
                df.select(HTML_3D_COLUMNS),
                "3-D zero-error validation (report Section 4.3, Appendix B)",
                subtitle="least-squares intersection vs the report's MATLAB values",
                decimals=4,
            )
            .fmt_scientific(
                columns=["diff_m", "max_abs_diff_m", "dist_to_A_m", "dist_to_B_m"], n_sigfig=3
            )
            .fmt_number(columns="condition_r", decimals=3)
        )
        write_html_page(
            output.html,
            "3-D zero-error validation",
            [table],
            notes,
            [relpath(by_id[g["id"]], output.html) for g in three_d["groups"]],
        )
