"""Planning is light: parsing the workflow and building the DAG imports no heavy library.

Every job on a cluster parses the workflow again, so the rule files may import only session
discovery, paths, params and code fingerprints (``sightline.dag``, ``sightline.layout``,
``sightline.sessions.discovery``, ``sightline.adapters.runner``); the adapters, which import
numba, polars, matplotlib and great-tables, are imported inside the job.
"""

from __future__ import annotations

import re
import subprocess
import sys

import pytest
from support import copy_repo

HEAVY = ("numba", "polars", "matplotlib", "great_tables")
SESSIONS = ["wachusett_90_tripod", "mag_sweep_clean", "gyro_stationary", "gps_static_marker_1"]


def imported_modules(importtime_log: str) -> set[str]:
    """Top-level names of every module in a ``python -X importtime`` log."""
    names = re.findall(r"^import time:\s+\d+ \|\s+\d+ \|\s*([\w.]+)\s*$", importtime_log, re.M)
    return {n.split(".")[0] for n in names}


def test_imported_modules_parses_importtime_lines():
    log = (
        "import time: self [us] | cumulative | imported package\n"
        "import time:       120 |        340 |   polars.dataframe\n"
        "import time:        12 |         12 | yaml\n"
    )
    assert imported_modules(log) == {"polars", "yaml"}


@pytest.mark.slow
def test_planning_imports_no_heavy_library(tmp_path):
    work = tmp_path / "work"
    copy_repo(work, SESSIONS)
    run = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "snakemake", "-n", "--cores", "1"],
        cwd=work,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-4000:]
    assert "field_metrics" in run.stdout  # the DAG was built: the field chain is planned
    modules = imported_modules(run.stderr)
    assert "sightline" in modules and "snakemake" in modules
    heavy = sorted(m for m in HEAVY if m in modules)
    assert not heavy, f"planning imported {heavy}: move the import into the job"
