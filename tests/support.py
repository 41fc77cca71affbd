"""Paths and small helpers shared by the tests (importable: ``pythonpath`` in pyproject)."""

from __future__ import annotations

import copy
from pathlib import Path

import yaml

#: Root of the repository (the folder holding the Snakefile).
REPO_ROOT = Path(__file__).resolve().parents[1]
#: Test data (``tests/data``: small real and synthetic logs, BROAD excerpts).
TEST_DATA = REPO_ROOT / "tests" / "data"


def tiny_studies() -> dict:
    """The ``studies`` config section at test size (a few hundred draws, coarse grids)."""
    full = yaml.safe_load((REPO_ROOT / "config" / "config.yaml").read_text())
    s = copy.deepcopy(full["studies"])
    for key in (
        "mc2d_static",
        "mc2d_distance",
        "angle_sweep_2d",
        "mc3d_static",
        "mc3d_noise_sweep",
        "mc3d_moving",
        "efficiency",
    ):
        s[key]["iterations"] = 400
    s["mc2d_distance"]["distance_step_m"] = 160.0
    s["angle_sweep_2d"].update(angle_step_deg=10.0, distance_step_m=75.0)
    s["mc3d_noise_sweep"]["level_step"] = 1.0
    s["mc3d_moving"].update(angle_step_deg=10.0, radius_step_m=100.0)
    s["efficiency"]["angles_deg"] = [30.0, 90.0, 150.0]
    return s
