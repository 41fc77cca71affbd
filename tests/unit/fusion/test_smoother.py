"""Error-state smoother and pointing angles on synthetic motion with known truth."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from sightline.errors import SightlineError
from sightline.fusion import angle_deg, fuse
from sightline.fusion.pointing import orientation_columns, pointing_angles, resolve_declination
from sightline.fusion.smoother import SmootherParams, estimate_mag_lag, run_smoother
from sightline.fusion.synthetic import simulate
from sightline.quaternion import from_ypr_deg


@pytest.fixture(scope="module")
def fusion_cfg(repo_root):
    return yaml.safe_load((repo_root / "config" / "config.yaml").read_text())["fusion"]


def rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


@pytest.mark.parametrize("kind", ["static", "constant_rate", "wobble"])
def test_smoother_tracks_known_motion(kind):
    rec = simulate(kind, duration_s=30.0, fs_hz=100.0, rate_rad_s=0.6, seed=10)
    res = run_smoother(rec.t_s, rec.gyr, rec.acc, rec.mag, SmootherParams(), rec.declination_deg)
    assert rms(angle_deg(res.q, rec.q_true)) < 0.2
    assert res.info["gyro_used"] and res.info["passes"] == 1


def test_smoother_estimates_the_gyro_bias_and_smoothing_shrinks_the_covariance():
    bias = (0.01, -0.02, 0.015)
    rec = simulate(
        "wobble", duration_s=40.0, fs_hz=100.0, rate_rad_s=0.6, gyro_bias_rad_s=bias, seed=11
    )
    res = run_smoother(rec.t_s, rec.gyr, rec.acc, rec.mag, SmootherParams(), rec.declination_deg)
    np.testing.assert_allclose(res.bias[len(rec.t_s) // 2], bias, atol=1e-3)
    assert rms(angle_deg(res.q, rec.q_true)) < 0.3
    fwd = run_smoother(
        rec.t_s, rec.gyr, rec.acc, rec.mag, SmootherParams(smooth=False), rec.declination_deg
    )
    mid = slice(1000, 3000)
    assert (
        np.trace(res.cov[mid], axis1=1, axis2=2).mean()
        < np.trace(fwd.cov[mid], axis1=1, axis2=2).mean()
    )
    assert np.all(np.linalg.eigvalsh(res.cov) > 0)


@pytest.mark.parametrize("frame", ["enu", "device"])
def test_smoother_gates_a_magnetic_disturbance(frame):
    rec = simulate(
        "wobble",
        duration_s=40.0,
        fs_hz=100.0,
        rate_rad_s=0.6,
        seed=12,
        disturbance_uT=(15.0, 0.0, 10.0),
        disturbance_span_s=(15.0, 28.0),
        disturbance_frame=frame,
    )
    res = run_smoother(rec.t_s, rec.gyr, rec.acc, rec.mag, SmootherParams(), rec.declination_deg)
    span = (rec.t_s >= 15.0) & (rec.t_s < 28.0)
    assert rms(angle_deg(res.q, rec.q_true)[span]) < 0.3
    spans = res.info["mag_spans"]
    assert len(spans) == 1 and 14.0 < spans[0]["t_start_s"] < 16.0
    if frame == "device":  # an attached magnet: a constant offset, re-admitted after correction
        assert spans[0]["accepted"]
        np.testing.assert_allclose(spans[0]["offset_uT"], [15.0, 0.0, 10.0], atol=0.3)
        assert (res.flags[span] & 2 > 0).mean() > 0.7
    else:  # iron in the room: not an offset in device axes, stays rejected
        assert not spans[0]["accepted"] and (res.flags[span] & 2 > 0).mean() < 0.05


def test_swinging_sustained_acceleration_does_not_collapse_the_default(fusion_cfg):
    """A phone swinging at the end of an arm (peak 3 rad/s, centripetal acceleration up to
    5 m/s^2 along the arm for the whole swing, tangential up to 8 m/s^2), 60 s with a gyro
    bias: the default stays within 0.5 deg RMS (docs/fusion.md); taking the accelerometer's
    own direction as gravity instead (acc_lp_tau_s 0) collapses."""
    rec = simulate(
        "swing",
        duration_s=60.0,
        fs_hz=100.0,
        rate_rad_s=3.0,
        sigma_gyro_rad_s=0.003,
        gyro_bias_rad_s=(0.002, -0.003, 0.004),
        seed=5,
    )
    res = fuse(rec.t_s, rec.gyr, rec.acc, rec.mag, fusion_cfg, rec.declination_deg)
    err = angle_deg(res.q, rec.q_true)
    assert rms(err) < 0.5 and res.info["mag_used_fraction"] > 0.9
    raw = {**fusion_cfg, "smoother": {**fusion_cfg["smoother"], "acc_lp_tau_s": 0.0}}
    res_raw = fuse(rec.t_s, rec.gyr, rec.acc, rec.mag, raw, rec.declination_deg)
    assert rms(angle_deg(res_raw.q, rec.q_true)) > 10.0


def test_constant_magnetic_disturbance_while_swinging(fusion_cfg):
    """A constant disturbance (iron fixed in the room, 12.7 uT north-up, 20 s of a 60-s
    swinging recording: the dip changes by 14 deg, the norm by 5 uT): rejected on the dip
    against the smoothed gravity and the norm, so the default stays within 1 deg RMS over the
    disturbed span and overall (docs/fusion.md)."""
    rec = simulate(
        "swing",
        duration_s=60.0,
        fs_hz=100.0,
        rate_rad_s=2.5,
        sigma_gyro_rad_s=0.003,
        disturbance_uT=(0.0, 9.0, 9.0),
        disturbance_span_s=(20.0, 40.0),
        seed=6,
    )
    res = fuse(rec.t_s, rec.gyr, rec.acc, rec.mag, fusion_cfg, rec.declination_deg)
    err = angle_deg(res.q, rec.q_true)
    span = (rec.t_s >= 20.0) & (rec.t_s < 40.0)
    assert rms(err[span]) < 1.0 and rms(err) < 1.0
    assert res.mag_used[span].mean() < 0.05  # the magnetometer rejected there
    assert res.mag_used[~span].mean() > 0.8  # and used elsewhere


def test_smoother_finds_a_magnetometer_delay():
    rec = simulate(
        "wobble", duration_s=30.0, fs_hz=100.0, rate_rad_s=1.5, mag_delay_s=0.03, seed=13
    )
    res = run_smoother(rec.t_s, rec.gyr, rec.acc, rec.mag, SmootherParams(), rec.declination_deg)
    assert abs(res.info["mag_lag_s"] - 0.03) < 0.003
    still = simulate("static", duration_s=10.0, fs_hz=100.0, seed=14)
    assert (
        estimate_mag_lag(still.t_s, still.q_true, still.mag, np.ones(len(still.t_s), bool), 0.05)
        == 0.0
    )


def test_no_gyroscope_path_fuses_and_says_so():
    rec = simulate("static", duration_s=20.0, fs_hz=100.0, seed=15)
    res = fuse(
        rec.t_s, None, rec.acc, rec.mag, {"method": "smoother", "smoother": {}}, rec.declination_deg
    )
    assert res.info["gyro_used"] is False and res.info["passes"] == 1
    assert rms(angle_deg(res.q, rec.q_true)) < 0.3
    nan_gyro = np.full_like(rec.acc, np.nan)
    res2 = fuse(
        rec.t_s,
        nan_gyro,
        rec.acc,
        rec.mag,
        {"method": "smoother", "smoother": {}},
        rec.declination_deg,
    )
    assert res2.info["gyro_used"] is False


def test_pointing_angles_and_their_sigmas():
    # phone upright (pitch 90), user facing azimuth 30: the back camera (-z) looks at 30 deg
    q = from_ypr_deg(0.0, 90.0, -30.0)[None]
    sigma = math.radians(1.0)
    cov = (np.eye(3) * sigma**2)[None]
    az, el, saz, sel = pointing_angles(q, cov, [0, 0, -1])
    assert math.isclose(az[0], 30.0, abs_tol=1e-9) and math.isclose(el[0], 0.0, abs_tol=1e-9)
    assert math.isclose(saz[0], 1.0, rel_tol=1e-9) and math.isclose(sel[0], 1.0, rel_tol=1e-9)
    # a heading-only uncertainty does not touch the elevation
    cov_h = np.diag([0.0, 0.0, sigma**2])[None]
    _, _, saz, sel = pointing_angles(q, cov_h, [0, 0, -1])
    assert math.isclose(saz[0], 1.0, rel_tol=1e-9) and sel[0] < 1e-9
    cols = orientation_columns([0.0], -q, cov, [0, 0, -1])
    assert cols["qw"][0] >= 0 and math.isclose(cols["azimuth_deg"][0], 30.0, abs_tol=1e-9)


def test_declination_sources():
    assert resolve_declination(-14.3, None, None, None, "s.yaml") == (
        -14.3,
        "session.yaml declination_deg",
    )
    value, source = resolve_declination(
        None, (42.489, -71.887, 600.0), "2018-08-20", None, "s.yaml"
    )
    assert -15.0 < value < -13.5 and source.startswith("World Magnetic Model")
    assert resolve_declination(None, None, "2018-08-20", 2.0, "s.yaml")[0] == 2.0
    with pytest.raises(SightlineError, match="s.yaml: no magnetic declination.*no GPS fix"):
        resolve_declination(None, None, "2018-08-20", None, "s.yaml")
