"""Smartphone attitude benchmark: the trial list, the readers (Android and iOS), the frames,
the scoring and the report, on two trials of the training split copied into
``tests/data/phone_attitude`` (an Android and an iOS trial, in the upstream layout; see
``ATTRIBUTION.md`` there).

Data: T. Michel, H. Fourati, P. Geneves, N. Layaida, "On Attitude Estimation with
Smartphones", PerCom 2017; github.com/tyrex-team/benchmarks-attitude-smartphones, CeCILL 2.1.
"""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import numpy as np
import polars as pl
import pytest
import yaml
from support import TEST_DATA, report_outputs

from sightline.benchmarks import phone
from sightline.benchmarks.metrics import pointing_errors, truth_at
from sightline.errors import SightlineError
from sightline.quaternion import conjugate, from_rotvec, multiply, rotate

ANDROID = "Thibaud_Nexus5_NoDist_AR"
IOS = "Thibaud_iPhone5_NoDist_Phoning"
#: Bounds (docs/fusion.md, "Smartphone benchmark"): total RMSE and, for the aiming trial, the
#: back-camera azimuth RMSE of the default method on these two trials, degrees.
TOTAL_BOUND_DEG = 4.0
AIM_AZIMUTH_BOUND_DEG = 3.5


@pytest.fixture(scope="module")
def root():
    return TEST_DATA / "phone_attitude"


@pytest.fixture(scope="module")
def config(repo_root):
    return yaml.safe_load((repo_root / "config" / "config.yaml").read_text())


def _spec(root, name):
    return next(s for s in phone.available_trials(root) if s.name == name)


def test_trial_list_from_json_and_from_the_authors_code(root):
    listed = phone.trial_list(root)
    assert len(listed) == 126
    from_m = phone.parse_attitude_benchmarks_m(
        (root / "src" / "Benchmark" / "AttitudeBenchmarks.m").read_text()
    )
    assert [s.name for s in from_m] == [s.name for s in listed]
    for a, b in zip(from_m, listed, strict=True):
        assert (a.device, a.disturbed, a.motion, a.calibration, a.bad_intervals_s) == (
            b.device,
            b.disturbed,
            b.motion,
            b.calibration,
            b.bad_intervals_s,
        )
    avail = phone.available_trials(root)  # the two trials copied here, one per platform
    assert [s.name for s in avail] == sorted([ANDROID, IOS], key=[s.name for s in listed].index)
    assert {s.platform for s in avail} == {"android", "ios"}


def test_trial_list_errors_name_the_folder(tmp_path):
    with pytest.raises(SightlineError, match="trials.json"):
        phone.trial_list(tmp_path)
    (tmp_path / "trials.json").write_text("{not json")
    with pytest.raises(SightlineError, match="not a trial list"):
        phone.trial_list(tmp_path)


def test_a_bad_text_line_is_named(tmp_path):
    bad = tmp_path / "accelerometer.txt"
    bad.write_text("0.0 1 2 3\n0.1 1 2\n")
    with pytest.raises(SightlineError, match="line 2"):
        phone.read_table(bad, 4)


@pytest.mark.parametrize("name", [ANDROID, IOS])
def test_reader_frames_and_clock(root, name):
    """Gravity from the truth agrees with the accelerometer (frames and sign), and the gyro
    rate lines up with the truth's rate at zero extra lag (timeAlignment and the iOS boot time
    applied with the right sign)."""
    tr = phone.load_trial(root, _spec(root, name))
    ok = np.isfinite(tr.truth_q).all(axis=1)
    up = rotate(conjugate(tr.truth_q[ok]), np.array([0.0, 0.0, 1.0]))
    acc = np.stack(
        [np.interp(tr.truth_t_s[ok], tr.acc.t_s, tr.acc.values[:, j]) for j in range(3)], 1
    )
    acc /= np.linalg.norm(acc, axis=1, keepdims=True)
    assert np.median(np.degrees(np.arccos(np.clip((acc * up).sum(1), -1, 1)))) < 8.0
    q = tr.truth_q
    dot = np.abs(np.sum(q[:-1] * q[1:], axis=1))
    rate = 2.0 * np.arccos(np.clip(dot, 0.0, 1.0)) * 60.0  # |omega| (rad/s) at 60 Hz
    t_mid = tr.truth_t_s[:-1] + 1 / 120
    good = np.isfinite(rate)
    gyr = np.linalg.norm(tr.gyr.values, axis=1)

    def corr(lag):
        return np.corrcoef(np.interp(t_mid[good], tr.gyr.t_s + lag, gyr), rate[good])[0, 1]

    lags = np.arange(-0.5, 0.51, 0.05)
    best = lags[int(np.argmax([corr(v) for v in lags]))]
    assert abs(best) <= 0.05 and corr(0.0) > 0.8


@pytest.mark.parametrize("name", [ANDROID, IOS])
def test_trial_scored_end_to_end(root, config, name):
    """Read, calibrate with the trial's calibration recordings, fuse with the default and
    VQF offline, score: each below the bound the docs state."""
    p = phone.prepare_trial(root, _spec(root, name), config["calibration"])
    assert p.x["applied"]["magnetometer"]["source"].startswith("calib_mag_")
    assert p.x["applied"]["gyroscope"]["source"].startswith("calib_gyr_")
    assert 1.0 < p.declination_deg < 2.0  # WMM at Grenoble, 2016-05-31
    rows = phone.run_methods(
        p,
        [config["fusion"]["method"], "vqf_offline"],
        config["fusion"],
        [],
        True,
        (0.0, 0.0, -1.0),
        60.0,
        config["metrics"]["uncertainty"],
    )
    by = {r["method"]: r for r in rows}
    default = by[config["fusion"]["method"]]
    assert default["total_rmse_deg"] < TOTAL_BOUND_DEG, default
    assert by["vqf_offline"]["total_rmse_deg"] < TOTAL_BOUND_DEG
    assert default["aim_fraction"] > 0.9
    if name == ANDROID:
        assert default["aim_azimuth_rmse_deg"] < AIM_AZIMUTH_BOUND_DEG
    own = by[phone.OWN]
    assert np.isnan(own["samples_per_s"]) and own["total_rmse_deg"] < 30.0
    # the benchmark room's field is weaker and steeper than the model's: a disturbance of a
    # few degrees, and the heading prior grown with it, within its 95 % interval here
    assert 3.0 < default["magnetic_disturbance_deg"] < 20.0
    prior = default["heading_prior_deg"]
    assert prior > config["metrics"]["uncertainty"]["heading_bias_sigma_deg"]
    if name == ANDROID:
        assert abs(default["aim_azimuth_mean_deg"]) < 1.96 * prior
    assert 0.0 <= default["heading_coverage_2sigma"] <= 1.0


def test_truth_at_drops_lost_and_bad_frames():
    t_true = np.arange(10) / 10.0
    q = np.tile([1.0, 0.0, 0.0, 0.0], (10, 1))
    q[4] = np.nan
    t = np.array([0.05, 0.35, 0.45, 0.55, 0.75, 0.95, 2.0])
    out = truth_at(t, t_true, q, [(0.7, 0.8)])
    ok = np.isfinite(out).all(axis=1)
    # 0.35 and 0.45 touch the lost frame 0.4; 0.75 is in the bad interval; 0.95
    # and 2.0 lie after the last frame interval
    assert ok.tolist() == [True, False, False, True, False, False, False]


def test_pointing_errors_of_a_known_heading_offset():
    rng = np.random.default_rng(3)
    yaw = rng.uniform(0, 2 * math.pi, 500)
    q_true = from_rotvec(np.stack([np.full(500, math.pi / 2), 0 * yaw, 0 * yaw], 1))  # -z north
    q_true = multiply(from_rotvec(np.stack([0 * yaw, 0 * yaw, yaw], 1)), q_true)
    q_est = multiply(from_rotvec([0.0, 0.0, math.radians(-3.0)]), q_true)  # 3 deg clockwise
    e = pointing_errors(q_est, q_true, np.ones(500, bool))
    assert e["aim_fraction"] == 1.0
    assert math.isclose(e["aim_azimuth_mean_deg"], 3.0, abs_tol=1e-6)
    assert math.isclose(e["aim_azimuth_rmse_deg"], 3.0, abs_tol=1e-6)
    assert e["aim_elevation_rmse_deg"] < 1e-6
    # looking straight down: no aiming samples
    down = from_rotvec(np.zeros((10, 3)))
    assert np.isnan(pointing_errors(down, down, np.ones(10, bool))["aim_azimuth_rmse_deg"])


def test_phone_report_files(root, config, tmp_path, monkeypatch):
    """The rule adapter on one trial: CSV columns and group means, HTML, PNG."""
    from sightline.adapters import benchmarks as adapter

    keep = _spec(root, IOS)
    # a trial whose folder is gone is reported on the page, the others are scored
    gone = dataclasses.replace(keep, name="Thibaud_iPhone5_NoDist_Gone")
    monkeypatch.setattr(phone, "available_trials", lambda r: [keep, gone])
    bench = {
        **config["benchmarks"],
        "phone_dir": str(root),
        "peers": {"vqf_offline": True, "vqf_online": False, "imufusion": False, "phone_own": True},
    }
    out = report_outputs(tmp_path, "phone")
    params = SimpleNamespace(
        benchmarks=bench,
        fusion=config["fusion"],
        calibration=config["calibration"],
        uncertainty=config["metrics"]["uncertainty"],
    )
    adapter.run_phone(
        SimpleNamespace(trials=[]), out, params, SimpleNamespace(), [str(tmp_path / "p.log")]
    )
    df = pl.read_csv(out.csv)
    assert df.columns == adapter.PHONE_COLUMNS
    assert set(df["method"]) == {*config["benchmarks"]["methods"], "vqf_offline", phone.OWN}
    means = df.filter(pl.col("trial") == "mean")
    assert set(means["motion"]) == {"phoning", "all"}
    page = (tmp_path / "phone.html").read_text()
    assert "Smartphone attitude benchmark" in page
    assert "Not scored: Thibaud_iPhone5_NoDist_Gone" in page
    assert gone.name not in set(df["trial"])
    assert (tmp_path / "phone.png").stat().st_size > 1000
