"""Integration: ``fusion.method: vqf_offline`` and ``vqf`` through a whole field session.

Two copies of one bundled field test, each with the method in its ``session.yaml``
``params:``, run to the summary in a temporary copy of the repository: both have estimates
and 95 % ellipses, their pose takes the pointing sigmas from ``pose.default_sigma_*_deg``
(VQF has no covariance) and ``fusion.json`` names the method.
"""

from __future__ import annotations

import json
import shutil
import subprocess

import polars as pl
import pytest
import yaml
from support import REPO_ROOT, copy_repo

BUNDLED = "wachusett_90_tripod"
SUMMARY = "reports/field_tests/summary.csv"
METHODS = ("vqf_offline", "vqf")

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("workflow_fusion_methods")]


def test_vqf_methods_run_through_a_field_session(tmp_path):
    spec = yaml.safe_load((REPO_ROOT / "raw" / BUNDLED / "session.yaml").read_text())
    calib = sorted(set((spec.get("calibration") or {}).values()))
    work = tmp_path / "repo"
    copy_repo(work, [BUNDLED, *calib])
    config = yaml.safe_load((work / "config" / "config.yaml").read_text())
    for method in METHODS:
        dst = work / "raw" / f"{BUNDLED}_{method}"
        shutil.copytree(work / "raw" / BUNDLED, dst)
        sess = dict(spec)
        sess.pop("paper_ref", None)
        sess["params"] = {"fusion": {"method": method}}
        (dst / "session.yaml").write_text(yaml.safe_dump(sess, sort_keys=False))
    shutil.rmtree(work / "raw" / BUNDLED)
    proc = subprocess.run(
        [str(REPO_ROOT / ".venv" / "bin" / "snakemake"), "--cores", "2", SUMMARY],
        cwd=work,
        capture_output=True,
        text=True,
        timeout=1500,
    )
    assert proc.returncode == 0, (proc.stdout + proc.stderr)[-5000:]
    summary = pl.read_csv(work / SUMMARY)
    assert summary["status"].to_list() == ["ok"] * summary.height
    assert summary.height == len(METHODS) * len(config["intersection"]["methods"])
    for c in ("abs_error_m", "ellipse95_a_m", "ellipse95_b_m"):
        assert summary[c].is_not_null().all(), c
    default_az = config["pose"]["default_sigma_azimuth_deg"]
    for method in METHODS:
        sess = f"{BUNDLED}_{method}"
        info = json.loads((work / "intermediate" / sess / "A" / "fusion.json").read_text())
        assert info["method"] == method
        # the field against the World Magnetic Model, for the heading prior (outdoors: small)
        assert 0.0 <= info["magnetic_disturbance"]["disturbance_deg"] < 10.0
        pose = pl.read_parquet(work / "intermediate" / sess / "A" / "pose.parquet")
        assert (pose["sigma_azimuth_deg"] == default_az).all()
        row = summary.filter(pl.col("session") == sess).row(0, named=True)
        assert row["abs_error_m"] < 20.0, row
