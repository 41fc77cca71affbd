"""The pipeline on a real SLURM scheduler (``make test-slurm``; not part of ``make test``).

A one-node SLURM cluster is brought up on this machine (:mod:`slurm`); a clean clone of the
repository (the committed tree, with its own environment from ``uv.lock``) runs a small
configuration through ``profiles/slurm``: two field tests, their calibration sessions, the
Chapter 5 studies at a small draw count, the BROAD benchmark on the test trials. Checked:

* every job ran as a SLURM job (but the rules declared ``localrules:``), and the scheduler
  knows each job id as COMPLETED;
* each session's stages ran as one grouped job;
* at least ten SLURM job ids;
* every CSV under ``reports/`` equals a local run's of the same configuration, value by value
  (floats to 1e-9 relative: a numba kernel compiled afresh may differ in the last digit from
  one loaded from its cache), the benchmarks' measured ``samples_per_s`` aside.
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import subprocess
import time
from pathlib import Path

import polars as pl
import pytest
import yaml
from cluster.slurm import Cluster, ensure_installed
from support import REPO_ROOT, tiny_studies

pytestmark = pytest.mark.cluster

FIELD = ["wachusett_90_tripod", "wachusett_90_user"]
CALIBRATION = ["mag_sweep_clean", "gyro_stationary"]
LOCAL_RULES = {"all", "index", "check_session"}
#: columns measured rather than computed (they differ between any two runs)
MEASURED = {"samples_per_s"}
TIMEOUT_S = 3600


def _clone(dst: Path, env: str = "env") -> None:
    """A clean clone of the committed tree with its environment (``make <env>``) and the small
    configuration."""
    subprocess.run(["git", "clone", "-q", str(REPO_ROOT), str(dst)], check=True)
    head = subprocess.run(
        ["git", "-C", str(REPO_ROOT), "rev-parse", "HEAD"], capture_output=True, text=True
    ).stdout.strip()
    subprocess.run(["git", "-C", str(dst), "checkout", "-q", head], check=True)
    for session in (dst / "raw").iterdir():
        if session.name not in FIELD + CALIBRATION:
            shutil.rmtree(session)
    small = {"studies": tiny_studies(), "benchmarks": {"broad_dir": "tests/data/broad"}}
    (dst / "config" / "small.yaml").write_text(yaml.safe_dump(small))
    subprocess.run(["make", "-s", env], cwd=dst, check=True, capture_output=True)


def _run(clone: Path, *args: str, env: dict[str, str] | None = None) -> str:
    log = clone / "run.log"
    with open(log, "w") as fh:
        proc = subprocess.run(
            [
                str(clone / ".venv/bin/sightline"),
                "run",
                "--configfile",
                "config/config.yaml",
                "config/small.yaml",
                *args,
            ],  # fmt: skip
            cwd=clone,
            stdout=fh,
            stderr=subprocess.STDOUT,
            env=env,
            timeout=TIMEOUT_S,
        )
    text = log.read_text()
    assert proc.returncode == 0, text[-6000:]
    return text


def _frames_equal(a: pl.DataFrame, b: pl.DataFrame, where: str) -> None:
    assert a.columns == b.columns, where
    assert a.height == b.height, where
    for col in a.columns:
        if col in MEASURED:
            continue
        x, y = a[col], b[col]
        if x.dtype.is_float() and y.dtype.is_float():
            for i, (u, v) in enumerate(zip(x.to_list(), y.to_list(), strict=True)):
                same = (u is None and v is None) or (
                    u is not None
                    and v is not None
                    and (
                        (math.isnan(u) and math.isnan(v))
                        or math.isclose(u, v, rel_tol=1e-9, abs_tol=1e-12)
                    )
                )
                assert same, f"{where}: column {col}, row {i}: {u} != {v}"
        else:
            assert x.to_list() == y.to_list(), f"{where}: column {col}"


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """(log of the SLURM run, its clone, the local clone, the scheduler's job states)."""
    ensure_installed()
    base = tmp_path_factory.mktemp("slurm")
    local, cluster_clone = base / "local", base / "cluster"
    _clone(local)
    _clone(cluster_clone, "env-cluster")  # with the SLURM executor plugin
    t0 = time.perf_counter()
    _run(local, "--cores", "2")
    t_local = time.perf_counter() - t0
    with Cluster(base / "scheduler") as cluster:
        env = {k: v for k, v in cluster.env.items() if k != "SLURM_CONF"}  # configless node
        t0 = time.perf_counter()
        log = _run(
            cluster_clone,
            "--profile", "profiles/slurm",
            "--slurm-init-seconds-before-status-checks", "5",
            env=env,
        )  # fmt: skip
        t_slurm = time.perf_counter() - t0
        states = cluster.job_states()
    # what the run measured, for docs/cluster.md (printed with `pytest -s`, kept beside the clones)
    measured = {
        "local_run_s": round(t_local, 1),
        "slurm_run_s": round(t_slurm, 1),
        "slurm_jobs": len(re.findall(r"has been submitted with SLURM jobid (\d+)", log)),
    }
    (base / "measured.json").write_text(json.dumps(measured, indent=1))
    print(f"\nSLURM test measured: {measured} (in {base})")
    return log, cluster_clone, local, states


def test_every_job_ran_on_slurm(runs):
    log, clone, _, states = runs
    submitted = re.findall(r"has been submitted with SLURM jobid (\d+)", log)
    assert len(submitted) >= 10, log[-4000:]
    assert len(set(submitted)) == len(submitted)
    assert all(states.get(j) == "COMPLETED" for j in submitted), states
    local = set(re.findall(r"^localrule (\w+):", log, re.M))
    assert local <= LOCAL_RULES, local
    # every job of the run is either one of those or part of a submitted SLURM job
    remote_logs = list((clone / ".snakemake" / "slurm_logs").rglob("*.log"))
    assert len(remote_logs) == len(submitted)


def test_each_session_ran_as_one_grouped_job(runs):
    log, clone, _, _ = runs
    for session in FIELD + CALIBRATION:
        jobs = re.findall(rf"slurm_logs/group_session_{session}_(\w+?)[^\w]", log)
        assert len(jobs) == 1, (session, jobs)
        group_log = next((clone / ".snakemake" / "slurm_logs").glob(f"group_session_{session}_*"))
        text = "\n".join(p.read_text() for p in group_log.glob("*.log"))
        stages = {"ingest", "validate"}
        stages |= {"calibrate", "fuse", "pose", "pair", "intersect", "field_metrics"} if (
            session in FIELD) else set()  # fmt: skip
        ran = set(re.findall(r"^localrule (\w+):", text, re.M))
        assert stages <= ran, (session, ran)


def test_reports_equal_the_local_run(runs):
    _, clone, local, _ = runs
    csvs = sorted(p.relative_to(local) for p in (local / "reports").rglob("*.csv"))
    assert len(csvs) > 20
    assert csvs == sorted(p.relative_to(clone) for p in (clone / "reports").rglob("*.csv"))
    for rel in csvs:
        a = pl.read_csv(local / rel, infer_schema_length=None)
        b = pl.read_csv(clone / rel, infer_schema_length=None)
        _frames_equal(a, b, str(rel))


def test_profile_is_documented():
    profile = yaml.safe_load((REPO_ROOT / "profiles" / "slurm" / "config.yaml").read_text())
    assert profile["executor"] == "slurm"
    assert profile["slurm-status-command"] == "squeue"
    assert {"mem_mb", "runtime"} <= set(profile["default-resources"])
    assert "latency-wait" in profile and "jobs" in profile
    assert os.path.exists(REPO_ROOT / "docs" / "cluster.md")
