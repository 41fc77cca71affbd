"""BROAD benchmark: loading, the error metric, a short run of our methods and the report."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import polars as pl
import pytest
import yaml
from scipy.io import savemat
from support import report_outputs

from sightline.adapters import benchmarks as broad_adapter
from sightline.benchmarks.broad import load_trial, orientation_errors, run_ours
from sightline.quaternion import from_rotvec, multiply


@pytest.fixture(scope="module")
def config(repo_root):
    return yaml.safe_load((repo_root / "config" / "config.yaml").read_text())


@pytest.fixture(scope="module")
def trial_paths(repo_root):
    paths = sorted((repo_root / "tests" / "data" / "broad").glob("*.mat"))
    assert len(paths) == 2 and (repo_root / "tests" / "data" / "broad" / "ATTRIBUTION.md").is_file()
    return paths


def test_metric_separates_heading_and_inclination():
    rng = np.random.default_rng(0)
    q = rng.normal(size=(200, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    move = np.ones(200, bool)
    assert orientation_errors(q, q, move)["total_rmse_deg"] < 1e-5  # acos near 1: ~1e-6 deg
    heading = multiply(from_rotvec([0.0, 0.0, math.radians(10.0)]), q)  # about ENU up
    e = orientation_errors(heading, q, move)
    assert (
        math.isclose(e["heading_rmse_deg"], 10.0, rel_tol=1e-9) and e["inclination_rmse_deg"] < 1e-5
    )
    tilt = multiply(from_rotvec([math.radians(5.0), 0.0, 0.0]), q)  # about ENU east
    e = orientation_errors(tilt, q, move)
    assert (
        math.isclose(e["inclination_rmse_deg"], 5.0, rel_tol=1e-9) and e["heading_rmse_deg"] < 1e-5
    )
    truth = q.copy()
    truth[:50] = np.nan  # lost by the motion capture: not scored
    move[50:100] = False  # not movement: not scored
    assert orientation_errors(heading, truth, move)["n"] == 100


def test_shipped_trial_loads(trial_paths):
    tr = load_trial(trial_paths[0])
    assert tr.gyr.shape == tr.acc.shape == tr.mag.shape and tr.q_true.shape == (len(tr.t_s), 4)
    assert 285 < tr.fs_hz < 286 and tr.movement.dtype == bool and tr.movement.any()


def _short_trial(path, tmp_path, start_s=25.0, stop_s=75.0):
    tr = load_trial(path)
    sel = slice(int(start_s * tr.fs_hz), int(stop_s * tr.fs_hz))
    out = tmp_path / f"{tr.name}_short.mat"
    savemat(
        out,
        {
            "imu_gyr": tr.gyr[sel],
            "imu_acc": tr.acc[sel],
            "imu_mag": tr.mag[sel],
            "opt_quat": tr.q_true[sel],
            "movement": tr.movement[sel],
            "sampling_rate": tr.fs_hz,
        },
    )
    return out


def test_smoother_is_accurate_on_a_real_trial_slice(trial_paths, tmp_path, config):
    tr = load_trial(_short_trial(trial_paths[0], tmp_path))
    q, seconds = run_ours(tr, "smoother", config["fusion"], config["calibration"])
    err = orientation_errors(q, tr.q_true, tr.movement)
    assert err["total_rmse_deg"] < 3.0 and seconds > 0


def test_benchmark_report_files(trial_paths, tmp_path, config):
    short = _short_trial(trial_paths[0], tmp_path, 30.0, 55.0)
    bench = {
        **config["benchmarks"],
        "peers": {"vqf_offline": True, "vqf_online": False, "imufusion": False},
    }
    out = report_outputs(tmp_path, "broad")
    params = SimpleNamespace(
        benchmarks=bench, fusion=config["fusion"], calibration=config["calibration"]
    )
    broad_adapter.run(
        SimpleNamespace(trials=[str(short)]),
        out,
        params,
        SimpleNamespace(),
        [str(tmp_path / "broad.log")],
    )
    df = pl.read_csv(out.csv)
    assert df.columns == broad_adapter.COLUMNS
    methods = set(df["method"])
    assert {"report_ekf", "report_ekf_report_filters", "smoother", "vqf_offline"} == methods
    assert set(df["trial"]) == {short.stem, "mean"} and (df["samples_per_s"] > 0).all()
    assert "BROAD benchmark" in (tmp_path / "broad.html").read_text()
    assert (tmp_path / "broad.png").stat().st_size > 1000
