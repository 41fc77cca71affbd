"""Adapters of the rules that hold the Monte Carlo against the first-order covariance and the
Cramer-Rao bound: ``covariance_mapping`` (report Section 5.1.4 and its 3-D form) and
``efficiency`` (beyond the report: the weighted least squares).

Each ``run_*`` takes Snakemake's ``(input, output, params, log)`` (outputs by name, see
``workflow/rules/studies.smk``).
"""

from __future__ import annotations

import polars as pl

from sightline.adapters.common import stage_log
from sightline.adapters.studies.writing import (
    ChunkedStudy,
    SingleFrameStudy,
    named,
    run_chunk,
    run_single,
    study_settings,
    write_frame,
    write_study_page,
)
from sightline.settings.studies import CovarianceMapping, Efficiency
from sightline.studies import efficiency as eff
from sightline.studies import figures, mc2d, mc3d, pages

#: Figure roles of ``covariance_mapping`` -> output names.
COVARIANCE_FIGURES = {"predicted": "fig_predicted", "diff": "fig_diff", "three_d": "fig_3d"}

#: The chunk step of the rule ``efficiency_chunk``.
EFFICIENCY_CHUNK = ChunkedStudy("efficiency", Efficiency, eff.efficiency_chunk)

#: Gather, figures and page of the rule ``efficiency``.
EFFICIENCY = SingleFrameStudy(
    "efficiency",
    Efficiency,
    eff.efficiency_gather,
    ("sums",),
    lambda df, p, out: figures.efficiency(df, out.fig),
    pages.efficiency,
)


def run_covariance_mapping(input, output, params, log) -> None:  # noqa: A002
    """Section 5.1.4 and its 3-D form: Monte Carlo vs first-order covariance."""
    cfg, raw = study_settings(params, CovarianceMapping, "covariance_mapping")
    with stage_log(log, "covariance_mapping") as logger:
        cm = mc2d.covariance_mapping_2d(pl.read_parquet(input.sweep), cfg.exclude_distances_m)
        cm3 = mc3d.covariance_mapping_3d(
            pl.read_parquet(input.static3d), pl.read_parquet(input.moving)
        )
        write_frame(cm, output.parquet, output.csv, "covariance_mapping", raw, input)
        write_frame(cm3, output.parquet_3d, output.csv_3d, "covariance_mapping", raw, input)
        images = figures.covariance_mapping(cm, cm3, named(output, COVARIANCE_FIGURES))
        write_study_page(output.html, pages.covariance_mapping(cm, cm3, cfg), images)
        logger.info("covariance_mapping: %d 2-D rows, %d 3-D rows", cm.height, cm3.height)


def run_efficiency_chunk(input, output, params, wildcards, log) -> None:  # noqa: A002
    """Rule ``efficiency_chunk``: the sums of one chunk's blocks."""
    run_chunk(EFFICIENCY_CHUNK, output, params, wildcards, log)


def run_efficiency(input, output, params, log) -> None:  # noqa: A002
    """Beyond the report: weighted vs unweighted least squares against the bound."""
    run_single(EFFICIENCY, input, output, params, log)
