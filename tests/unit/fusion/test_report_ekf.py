"""The report's EKF (Section 4.1, Eq. 4-2..4-22) on synthetic motion with known truth."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sightline.fusion import angle_deg, fuse
from sightline.fusion.report_ekf import EkfNoise, measurement_quat, run_report_ekf
from sightline.fusion.synthetic import simulate
from sightline.quaternion import conjugate, from_ypr_deg, normalize, rotate

NOISE = EkfNoise((0.02,) * 3, (0.3,) * 3, (0.002,) * 3)


def rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def test_measurement_quaternion_is_exact_and_its_jacobian_matches_backward_differences():
    rng = np.random.default_rng(0)
    q = normalize(rng.normal(size=(50, 4)))
    a = rotate(conjugate(q), np.tile([0, 0, 9.81], (50, 1)))
    field = np.array([-4.9, 19.5, -48.1])
    m = rotate(conjugate(q), np.tile(field, (50, 1)))
    decl = math.atan2(field[0], field[1])
    jac = np.zeros((4, 6))
    for k in range(50):
        z = np.array(measurement_quat(*a[k], *m[k], decl, jac))
        assert abs(abs(z @ q[k]) - 1.0) < 1e-12  # the sensors' exact orientation
        x0 = np.r_[a[k], m[k]]
        fd = np.zeros((4, 6))
        for j in range(6):
            h = 1e-6 * max(1.0, abs(x0[j]))
            xm = x0.copy()
            xm[j] -= h
            zm = np.array(measurement_quat(*xm, decl, np.zeros((0, 0))))
            fd[:, j] = (z - zm) / h  # first backward differences (report Eq. 4-15)
        np.testing.assert_allclose(jac, fd, atol=2e-5 * np.abs(jac).max())


def test_measurement_follows_the_report_angle_conventions():
    # yaw 30, pitch 20, roll -10 (README conventions) and no declination
    q = from_ypr_deg(30.0, 20.0, -10.0)
    a = rotate(conjugate(q), [0, 0, 9.81])
    m = rotate(conjugate(q), [0.0, 20.0, -45.0])
    z = np.array(measurement_quat(*a, *m, 0.0, np.zeros((0, 0))))
    assert angle_deg(z[None], q[None])[0] < 1e-9
    assert math.isclose(math.degrees(math.asin(a[1] / np.linalg.norm(a))), 20.0)  # Eq. 4-9


@pytest.mark.parametrize(
    ("kind", "rate", "bound_deg"), [("static", 0.0, 0.5), ("constant_rate", 0.5, 0.8)]
)
def test_ekf_tracks_static_and_constant_rate_motion(kind, rate, bound_deg):
    rec = simulate(kind, duration_s=20.0, fs_hz=100.0, rate_rad_s=rate, seed=1)
    q, cov, used = run_report_ekf(rec.t_s, rec.gyr, rec.acc, rec.mag, NOISE, rec.declination_deg)
    err = angle_deg(q, rec.q_true)
    assert rms(err[100:]) < bound_deg
    assert used.all()
    assert np.all(np.linalg.eigvalsh(cov) > 0)  # attitude covariance positive definite
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)  # renormalised


def test_ekf_follows_a_magnetic_disturbance_the_smoother_rejects():
    rec = simulate(
        "wobble",
        duration_s=40.0,
        fs_hz=100.0,
        rate_rad_s=0.6,
        seed=2,
        disturbance_uT=(20.0, 0.0, 10.0),
        disturbance_span_s=(15.0, 25.0),
    )
    span = (rec.t_s >= 15.0) & (rec.t_s < 25.0)
    q, _, _ = run_report_ekf(rec.t_s, rec.gyr, rec.acc, rec.mag, NOISE, rec.declination_deg)
    ekf = angle_deg(q, rec.q_true)
    params = {"method": "smoother", "smoother": {}}
    sm = angle_deg(
        fuse(rec.t_s, rec.gyr, rec.acc, rec.mag, params, rec.declination_deg).q, rec.q_true
    )
    assert rms(ekf[span]) > 5.0  # no gating in the report's filter: the heading is pulled away
    assert rms(ekf[~span & (rec.t_s > 1)]) < 1.0
    assert rms(sm[span]) < 0.5


def test_ekf_without_gyroscope_fuses_accelerometer_and_magnetometer():
    rec = simulate("static", duration_s=10.0, fs_hz=100.0, seed=3)
    params = {
        "method": "report_ekf",
        "report_ekf": {
            "noise": "given",
            "sigma_acc_mps2": [0.02] * 3,
            "sigma_mag_uT": [0.3] * 3,
            "sigma_gyro_rad_s": [0.002] * 3,
            "nogyro_attitude_walk_rad_sqrt_s": 0.05,
            "eps_reg": 1e-12,
        },
    }
    res = fuse(rec.t_s, None, rec.acc, rec.mag, params, rec.declination_deg)
    assert res.info["gyro_used"] is False
    assert rms(angle_deg(res.q, rec.q_true)) < 1.0
    assert np.all(np.isfinite(res.cov))
