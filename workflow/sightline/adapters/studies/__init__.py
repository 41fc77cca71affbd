"""Adapters of the studies family (``workflow/rules/studies.smk``): the zero-error validation
(report Sections 4.2, 4.3) and the Monte Carlo studies of Chapter 5 with the Cramer-Rao bound.

Every ``run_*`` takes Snakemake's ``(input, output, params, log)`` (outputs by name, see
``workflow/rules/studies.smk``): it runs an engine of :mod:`sightline.studies` with the rule's
parameters, writes the Parquet twin with provenance and the CSV, draws the figures and writes
the page under ``reports/simulations/`` (``reports/validation/`` for the zero-error checks).

Modules: :mod:`.mc2d` (Sections 5.1.1-5.1.3), :mod:`.mc3d` (5.2.1-5.2.3), :mod:`.bounds`
(covariance mapping, efficiency), :mod:`.zero_error` (4.2, 4.3), :mod:`.writing` (the shared
writers and the runner of single-frame studies).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from sightline.adapters.studies.bounds import run_covariance_mapping, run_efficiency
from sightline.adapters.studies.mc2d import run_angle_sweep_2d, run_mc2d_distance, run_mc2d_static
from sightline.adapters.studies.mc3d import run_mc3d_moving, run_mc3d_noise_sweep, run_mc3d_static
from sightline.adapters.studies.zero_error import (
    run_zero_error_2d,
    run_zero_error_3d,
    zero_error_groups,
)
from sightline.settings.studies import Studies

__all__ = [
    "run_angle_sweep_2d",
    "run_covariance_mapping",
    "run_efficiency",
    "run_mc2d_distance",
    "run_mc2d_static",
    "run_mc3d_moving",
    "run_mc3d_noise_sweep",
    "run_mc3d_static",
    "run_zero_error_2d",
    "run_zero_error_3d",
    "study_outputs",
    "zero_error_groups",
]


def study_outputs(reports_dir: str, studies: Mapping[str, Any]) -> dict[str, list[str]]:
    """Figure file names of the studies whose count depends on the config (for the rules).

    ``studies`` is the config's ``studies`` mapping (read as :class:`Studies`).
    """
    cfg = Studies.from_mapping(studies, "studies")
    sim = f"{reports_dir}/simulations"
    return {
        "mc3d_static": [
            f"{sim}/mc3d_static_scenario{s.name}.png" for s in cfg.mc3d_static.scenarios
        ],
        "mc3d_noise_sweep": [f"{sim}/mc3d_noise_{s}.png" for s in cfg.mc3d_noise_sweep.sweeps],
    }
