"""The Chapter 5 study rules under Snakemake (tiny draws, a temporary output folder): one chunk
and seven chunks per study give byte-identical CSVs and the same tables."""

from __future__ import annotations

import re
import subprocess
import sys
from collections import Counter

import numpy as np
import polars as pl
import pytest
import yaml
from support import MONTE_CARLO_STUDIES, REPO_ROOT, tiny_studies

from sightline.provenance import read_provenance

ROOT = REPO_ROOT
FULL = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())

STUDIES = MONTE_CARLO_STUDIES


def snakemake(tmp_path, chunks: int) -> str:
    """Run every study page with ``studies.chunks: chunks``; returns Snakemake's log."""
    studies = {**tiny_studies(), "chunks": chunks}
    cfg = {
        "paths": {
            **FULL["paths"],
            "reports_dir": str(tmp_path / "reports"),
            "intermediate_dir": str(tmp_path / "inter"),
        },
        "studies": studies,
    }
    cfg_file = tmp_path / f"config_{chunks}.yaml"
    cfg_file.write_text(yaml.safe_dump(cfg))
    sim = tmp_path / "reports" / "simulations"
    targets = [str(sim / f"{s}.html") for s in (*STUDIES, "covariance_mapping")]
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "snakemake",
            *targets,
            "--cores",
            "2",
            "--nolock",
            "--configfile",
            str(cfg_file),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert res.returncode == 0, res.stderr[-3000:]
    return res.stdout + res.stderr


@pytest.mark.slow
@pytest.mark.xdist_group("workflow_studies")
def test_studies_give_the_same_bytes_for_one_and_seven_chunks(tmp_path):
    sim, data = tmp_path / "reports" / "simulations", tmp_path / "inter" / "studies"
    log1 = snakemake(tmp_path, 1)
    first = {p.name: p.read_bytes() for p in sorted(sim.glob("*.csv"))}
    first_parquet = {p.name: pl.read_parquet(p) for p in sorted(data.glob("*.parquet"))}
    assert len(first) == 10 and len(first_parquet) == 10
    chunk_jobs = Counter(re.findall(r"^(?:local)?rule (\w+)_chunk:", log1, re.M))
    assert chunk_jobs == {s: 1 for s in STUDIES}

    # the same folder, seven chunks: every chunk job runs, the gathers rerun, same bytes
    log7 = snakemake(tmp_path, 7)
    chunk_jobs = Counter(re.findall(r"^(?:local)?rule (\w+)_chunk:", log7, re.M))
    assert chunk_jobs == {s: 7 for s in STUDIES}, log7[-3000:]
    assert (data / "chunks" / "mc3d_moving" / "6of7.sums.parquet").exists()
    assert {p.name: p.read_bytes() for p in sorted(sim.glob("*.csv"))} == first
    # the tables too (their provenance records name the chunk files they were gathered from)
    again = {p.name: pl.read_parquet(p) for p in sorted(data.glob("*.parquet"))}
    assert again.keys() == first_parquet.keys()
    assert all(again[k].equals(first_parquet[k]) for k in again)
    record = read_provenance(data / "mc3d_moving.parquet")
    assert sum("mc3d_moving/" in p and "of7." in p for p in record["inputs"]) == 14

    assert (sim / "mc2d_static_radial_zero_orientation_90deg.png").exists()
    df = pl.read_csv(sim / "mc2d_static.csv")
    assert np.isfinite(df["crlb_rmse_m"].to_numpy()).all() and df.height == 3
    assert (pl.read_csv(sim / "mc3d_moving.csv")["n_total"] == 400).all()
