"""The Chapter 5 study rules under Snakemake (tiny draws, a temporary output folder)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import polars as pl
import pytest
import yaml
from support import REPO_ROOT, tiny_studies

ROOT = REPO_ROOT
FULL = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())


@pytest.mark.slow
@pytest.mark.xdist_group("workflow")
def test_studies_rules_run_under_snakemake(tmp_path):
    cfg = {
        "paths": {
            **FULL["paths"],
            "reports_dir": str(tmp_path / "reports"),
            "intermediate_dir": str(tmp_path / "inter"),
        },
        "studies": tiny_studies(),
    }
    cfg_file = tmp_path / "config.yaml"
    cfg_file.write_text(yaml.safe_dump(cfg))
    sim = tmp_path / "reports" / "simulations"
    targets = [str(sim / "mc2d_static.html")]
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "snakemake",
            *targets,
            "--cores",
            "1",
            "--nolock",
            "--configfile",
            str(cfg_file),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert res.returncode == 0, res.stderr[-3000:]
    assert (sim / "mc2d_static_radial_zero_orientation_90deg.png").exists()
    df = pl.read_csv(sim / "mc2d_static.csv")
    assert np.isfinite(df["crlb_rmse_m"].to_numpy()).all() and df.height == 3
