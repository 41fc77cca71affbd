"""Adapters of the 3-D Monte Carlo rules: the static scenarios with the report's RMS values
beside ours (report Section 5.2.1), the noise-input sweeps (5.2.2) and the moving observers
(5.2.3), engines in :mod:`sightline.studies.mc3d`.
"""

from __future__ import annotations

from pathlib import Path

import yaml

from sightline.adapters.common import stage_log
from sightline.adapters.studies.writing import (
    ChunkedStudy,
    SingleFrameStudy,
    chunk_tables,
    inputs_of,
    named,
    run_chunk,
    run_single,
    study_settings,
    write_study_page,
)
from sightline.errors import ConfigError
from sightline.provenance import write_parquet
from sightline.report.tables import write_csv
from sightline.settings.studies import Mc3dMoving, Mc3dNoiseSweep, Mc3dStatic
from sightline.studies import figures, mc3d, pages

#: Figure roles (noise variants and the comparison) of ``mc3d_moving`` -> output names.
MOVING_FIGURES = {
    "both": "fig_both",
    "location_only": "fig_location",
    "orientation_only": "fig_orientation",
    "compare": "fig_bounds",
}

#: The chunk steps of the rules ``*_chunk``.
CHUNKS = {
    "mc3d_static": ChunkedStudy("mc3d_static", Mc3dStatic, mc3d.mc3d_static_chunk),
    "mc3d_noise_sweep": ChunkedStudy(
        "mc3d_noise_sweep", Mc3dNoiseSweep, mc3d.mc3d_noise_sweep_chunk
    ),
    "mc3d_moving": ChunkedStudy("mc3d_moving", Mc3dMoving, mc3d.mc3d_moving_chunk),
}

#: Gather, figures and page of the rule ``mc3d_noise_sweep``.
NOISE_SWEEP = SingleFrameStudy(
    "mc3d_noise_sweep",
    Mc3dNoiseSweep,
    mc3d.mc3d_noise_sweep_gather,
    ("sums", "hist"),
    lambda df, p, out: figures.mc3d_noise_sweep(df, p.sweeps, list(out.figs)),
    lambda df, p: pages.mc3d_noise_sweep(df),
)
#: Gather, figures and page of the rule ``mc3d_moving``.
MOVING = SingleFrameStudy(
    "mc3d_moving",
    Mc3dMoving,
    mc3d.mc3d_moving_gather,
    ("sums", "hist"),
    lambda df, p, out: figures.variant_sweeps(
        "mc3d_moving", df, "radius_m", ("both", "location_only"), named(out, MOVING_FIGURES)
    ),
    pages.mc3d_moving,
)


def read_paper_rms(paper_file: str) -> dict[str, list[float]]:
    """The report's per-axis RMS of each static scenario, from ``data/paper_values.yaml``.

    Raises
    ------
    ConfigError
        Naming the file when ``mc_3d_static.scenarios.*.rms`` cannot be read.
    """
    try:
        data = yaml.safe_load(Path(paper_file).read_text())
        return {str(k): v["rms"] for k, v in data["mc_3d_static"]["scenarios"].items()}
    except (OSError, KeyError, TypeError, yaml.YAMLError) as exc:
        raise ConfigError(
            f"{paper_file}: cannot read mc_3d_static.scenarios.*.rms ({exc})"
        ) from exc


def run_mc3d_static_chunk(input, output, params, wildcards, log) -> None:  # noqa: A002
    """Rule ``mc3d_static_chunk``: the raw errors of one chunk's blocks."""
    run_chunk(CHUNKS["mc3d_static"], output, params, wildcards, log)


def run_mc3d_noise_sweep_chunk(input, output, params, wildcards, log) -> None:  # noqa: A002
    """Rule ``mc3d_noise_sweep_chunk``: sums and histograms of one chunk's blocks."""
    run_chunk(CHUNKS["mc3d_noise_sweep"], output, params, wildcards, log)


def run_mc3d_moving_chunk(input, output, params, wildcards, log) -> None:  # noqa: A002
    """Rule ``mc3d_moving_chunk``: sums and histograms of one chunk's blocks."""
    run_chunk(CHUNKS["mc3d_moving"], output, params, wildcards, log)


def run_mc3d_static(input, output, params, log) -> None:  # noqa: A002
    """Section 5.2.1: ``mc3d_static`` with the report's RMS values side by side."""
    cfg, raw = study_settings(params, Mc3dStatic, "mc3d_static")
    with stage_log(log, "mc3d_static") as logger:
        tables = chunk_tables(input, ["samples"], "mc3d_static", raw)
        df, samples = mc3d.mc3d_static_gather(cfg, tables)
        df = mc3d.with_paper_rms(df, read_paper_rms(input.paper))
        write_parquet(df, output.parquet, "mc3d_static", raw, inputs_of(input))
        df = mc3d.paper_first(df)
        write_csv(df, output.csv)
        names = [s.name for s in cfg.scenarios]
        images = figures.mc3d_static(samples, names, list(output.figs))
        write_study_page(output.html, pages.mc3d_static(df, cfg, mc3d.STATIC_LEAD), images)
        logger.info("mc3d_static: %d scenarios", df.height)


def run_mc3d_noise_sweep(input, output, params, log) -> None:  # noqa: A002
    """Section 5.2.2: the four noise sweeps with the per-axis bound."""
    run_single(NOISE_SWEEP, input, output, params, log)


def run_mc3d_moving(input, output, params, log) -> None:  # noqa: A002
    """Section 5.2.3: moving observers (Figures 5-59..5-62)."""
    run_single(MOVING, input, output, params, log)
