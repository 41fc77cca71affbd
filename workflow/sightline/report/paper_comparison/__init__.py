"""The paper-comparison table: one row per number or finding of the reference report.

Columns: ``section, quantity, paper_value, reproduced_value, ci95_low, ci95_high, tolerance,
status (agrees | differs), note, unit, source``. A reproduced Monte Carlo value carries its
interval ``value +- z * se``. A numeric row agrees when the report's value lies within the
interval widened by the tolerance (``|paper - value| <= tolerance + z * se``); a finding (a
qualitative claim, ``paper_value`` empty) agrees when the stated criterion (in ``note``) holds.

:func:`build_comparison` is pure: it takes the study frames (any may be missing; its rows are
then left out), the report's values (``data/paper_values.yaml``) and the tolerances. The
wording of every row is in ``report/prose.yaml`` (key ``paper_comparison``). Modules:
:mod:`.rows` (the row writers and shared helpers), :mod:`.rows_2d` (Sections 4.2, 5.1.x),
:mod:`.rows_3d` (4.3, 5.2.x), :mod:`.rows_field` (Chapter 6).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import polars as pl

from sightline.report.paper_comparison.rows import COLUMNS, Rows, Section, wording
from sightline.report.paper_comparison.rows_2d import (
    angle_sweep_2d_rows,
    covariance_mapping_rows,
    mc2d_distance_rows,
    mc2d_static_rows,
    zero_error_2d_rows,
)
from sightline.report.paper_comparison.rows_3d import (
    mc3d_moving_rows,
    mc3d_noise_sweep_rows,
    mc3d_static_rows,
    zero_error_3d_rows,
)
from sightline.report.paper_comparison.rows_field import field_rows
from sightline.settings.studies import PaperComparison
from sightline.studies.common import z_of

__all__ = ["COLUMNS", "Rows", "Section", "build_comparison", "page_notes", "summary_by_section"]


def build_comparison(
    frames: Mapping[str, pl.DataFrame | None],
    paper: Mapping[str, Any],
    tolerances: PaperComparison,
    zero_error_2d_tolerance_m: float,
) -> pl.DataFrame:
    """Assemble the paper-comparison table.

    Parameters
    ----------
    frames : mapping
        Any of ``mc2d_static, mc2d_distance, mc2d_distance_bias, angle_sweep_2d,
        covariance_mapping, mc3d_static, mc3d_noise_sweep, mc3d_moving, zero_error_2d,
        zero_error_3d, field_summary``; a missing or None frame leaves its rows out.
    paper : mapping
        ``data/paper_values.yaml``.
    tolerances : PaperComparison
        The ``studies.paper_comparison`` config section.
    zero_error_2d_tolerance_m : float
        Acceptance bound of the 2-D zero-error errors (config ``zero_error.max_error_2d_m``).

    Returns
    -------
    polars.DataFrame
        Columns :data:`COLUMNS`, in section order.
    """
    r = Rows(z_of(float(tolerances.ci_level)), [])

    def get(name: str) -> pl.DataFrame | None:
        df = frames.get(name)
        return df if df is not None and df.height else None

    zero_error_2d_rows(r, get("zero_error_2d"), paper, zero_error_2d_tolerance_m)
    zero_error_3d_rows(r, get("zero_error_3d"), tolerances.zero_error_3d_tolerance_m)
    if (df := get("mc2d_static")) is not None:
        mc2d_static_rows(r, df, paper["mc_2d_static"], tolerances)
    if (runs := get("mc2d_distance")) is not None and (
        bias := get("mc2d_distance_bias")
    ) is not None:
        mc2d_distance_rows(r, runs, bias, paper["mc_2d_distance"], tolerances)
    if (df := get("angle_sweep_2d")) is not None:
        angle_sweep_2d_rows(r, df, paper["mc_2d_angle_distance"], tolerances)
    if (df := get("covariance_mapping")) is not None:
        covariance_mapping_rows(r, df, paper["covariance_mapping_2d"], tolerances)
    if (df := get("mc3d_static")) is not None:
        mc3d_static_rows(r, df, paper["mc_3d_static"], tolerances)
    if (df := get("mc3d_noise_sweep")) is not None:
        mc3d_noise_sweep_rows(r, df, tolerances)
    if (df := get("mc3d_moving")) is not None:
        mc3d_moving_rows(r, df, paper["mc_3d_moving_observers"], tolerances)
    field_rows(r, get("field_summary"), float(tolerances.field_tolerance_rel))
    return (
        pl.DataFrame(r.rows, schema=COLUMNS, orient="row")
        if r.rows
        else pl.DataFrame(schema=COLUMNS)
    )


def summary_by_section(df: pl.DataFrame) -> pl.DataFrame:
    """Rows, agreeing and differing rows per section (in the table's order)."""
    return df.group_by("section", maintain_order=True).agg(
        pl.len().alias("rows"),
        (pl.col("status") == "agrees").sum().alias("agrees"),
        (pl.col("status") == "differs").sum().alias("differs"),
    )


def page_notes(df: pl.DataFrame) -> list[str]:
    """Notes of the comparison page: the counts and how a row is judged."""
    n_ok = int((df["status"] == "agrees").sum())
    return wording("page.notes", n_rows=df.height, n_agree=n_ok, n_differ=df.height - n_ok)
