"""Adapters of the 2-D Monte Carlo rules: the static scenario (report Section 5.1.1), the
varying distance (5.1.2) and the distance x angle sweep (5.1.3), engines in
:mod:`sightline.studies.mc2d`.
"""

from __future__ import annotations

from sightline.adapters.common import stage_log
from sightline.adapters.studies.writing import (
    ChunkedStudy,
    SingleFrameStudy,
    chunk_tables,
    named,
    run_chunk,
    run_single,
    study_settings,
    write_frame,
    write_study_page,
)
from sightline.settings.studies import AngleSweep2d, Mc2dDistance, Mc2dStatic
from sightline.studies import figures, mc2d, pages

#: Output names of the figures of ``mc2d_static`` (the figure roles).
MC2D_STATIC_FIGURES = (
    "cloud",
    "x_hist",
    "y_hist",
    "radial_hist",
    "radial_zero_orientation",
    "radial_zero_orientation_90deg",
)
#: Figure roles of ``mc2d_distance`` -> output names.
MC2D_DISTANCE_FIGURES = {
    "first": "fig_first",
    "all": "fig_all",
    "bias": "fig_bias",
    "share": "fig_share",
}
#: Figure roles (noise variants and the comparison) of ``angle_sweep_2d`` -> output names.
ANGLE_SWEEP_FIGURES = {
    "both": "fig_both",
    "position_only": "fig_position",
    "orientation_only": "fig_orientation",
    "compare": "fig_compare",
}

#: The chunk steps of the rules ``*_chunk``.
CHUNKS = {
    "mc2d_static": ChunkedStudy("mc2d_static", Mc2dStatic, mc2d.mc2d_static_chunk),
    "mc2d_distance": ChunkedStudy("mc2d_distance", Mc2dDistance, mc2d.mc2d_distance_chunk),
    "angle_sweep_2d": ChunkedStudy("angle_sweep_2d", AngleSweep2d, mc2d.angle_sweep_2d_chunk),
}

#: Gather, figures and page of the rule ``angle_sweep_2d``.
ANGLE_SWEEP_2D = SingleFrameStudy(
    "angle_sweep_2d",
    AngleSweep2d,
    mc2d.angle_sweep_2d_gather,
    ("sums", "hist"),
    lambda df, p, out: figures.variant_sweeps(
        "angle_sweep_2d",
        df,
        "distance_m",
        ("orientation_only", "position_only"),
        named(out, ANGLE_SWEEP_FIGURES),
    ),
    lambda df, p: pages.angle_sweep_2d(df),
)


def run_mc2d_static_chunk(input, output, params, wildcards, log) -> None:  # noqa: A002
    """Rule ``mc2d_static_chunk``: the raw errors of one chunk's blocks."""
    run_chunk(CHUNKS["mc2d_static"], output, params, wildcards, log)


def run_mc2d_distance_chunk(input, output, params, wildcards, log) -> None:  # noqa: A002
    """Rule ``mc2d_distance_chunk``: sums, histograms and pair sums of one chunk's blocks."""
    run_chunk(CHUNKS["mc2d_distance"], output, params, wildcards, log)


def run_angle_sweep_2d_chunk(input, output, params, wildcards, log) -> None:  # noqa: A002
    """Rule ``angle_sweep_2d_chunk``: sums and histograms of one chunk's blocks."""
    run_chunk(CHUNKS["angle_sweep_2d"], output, params, wildcards, log)


def run_mc2d_static(input, output, params, log) -> None:  # noqa: A002
    """Section 5.1.1: ``mc2d_static`` table, cloud and histograms (Figures 5-4..5-9)."""
    cfg, raw = study_settings(params, Mc2dStatic, "mc2d_static")
    with stage_log(log, "mc2d_static") as logger:
        tables = chunk_tables(input, ["samples"], "mc2d_static", raw)
        df, samples = mc2d.mc2d_static_gather(cfg, tables)
        write_frame(df, output.parquet, output.csv, "mc2d_static", raw, input)
        images = figures.mc2d_static(samples, cfg, named(output, MC2D_STATIC_FIGURES))
        write_study_page(output.html, pages.mc2d_static(df, cfg), images)
        logger.info("mc2d_static: %d variants, %d draws", df.height, cfg.iterations)


def run_mc2d_distance(input, output, params, log) -> None:  # noqa: A002
    """Section 5.1.2: the twelve runs, the position-error bias and its share (Figs 5-13..5-16)."""
    cfg, raw = study_settings(params, Mc2dDistance, "mc2d_distance")
    tables = ("sums", "hist", "pairs")
    with stage_log(log, "mc2d_distance") as logger:
        runs, bias = mc2d.mc2d_distance_gather(
            cfg, chunk_tables(input, tables, "mc2d_distance", raw)
        )
        write_frame(runs, output.parquet, output.csv, "mc2d_distance", raw, input)
        write_frame(bias, output.bias_parquet, output.bias_csv, "mc2d_distance", raw, input)
        images = figures.mc2d_distance(
            runs, bias, int(cfg.figure_5_13_run), named(output, MC2D_DISTANCE_FIGURES)
        )
        write_study_page(output.html, pages.mc2d_distance(runs, bias), images)
        logger.info("mc2d_distance: %d rows", runs.height)


def run_angle_sweep_2d(input, output, params, log) -> None:  # noqa: A002
    """Section 5.1.3: ``angle_sweep_2d`` and Figures 5-19..5-22."""
    run_single(ANGLE_SWEEP_2D, input, output, params, log)
