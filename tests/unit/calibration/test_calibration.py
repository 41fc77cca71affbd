"""Calibrate stage: NaN fill, Butterworth filters, ellipsoid fit, gyro bias, resampling."""

from __future__ import annotations

import numpy as np
import pytest

from sightline.calibration import CalibrationError
from sightline.calibration.filters import apply_filter, butterworth, fill_nan_last_valid
from sightline.calibration.gyroscope import detect_still_span, gyro_bias
from sightline.calibration.magnetometer import (
    apply_mag_calibration,
    fit_ellipsoid,
    magnetometer_calibration,
)
from sightline.calibration.streams import calibrate_streams, time_grid
from sightline.settings.calibration import Calibration

PARAMS = Calibration.from_mapping(
    {
        "resample_hz": None,
        "zero_phase": True,
        "lowpass": {"enabled": True, "order": 4, "cutoff_hz": 25.0},
        "highpass_gyro": {"enabled": False, "order": 4, "cutoff_hz": 0.001},
        "magnetometer": {"reference": "mean_radius", "min_samples": 100, "min_radius_ratio": 0.2},
        "gyro_bias": {
            "source": "auto",
            "still_window_s": 1.0,
            "still_min_s": 2.0,
            "still_gyro_std_rad_s": 0.02,
            "still_acc_std_mps2": 0.1,
        },
    }
)
FIT = PARAMS.magnetometer  # the ellipsoid-fit settings


def sphere_points(n: int, radius: float, seed: int) -> np.ndarray:
    u = np.random.default_rng(seed).normal(size=(n, 3))
    return radius * u / np.linalg.norm(u, axis=1, keepdims=True)


def test_nan_fill_uses_the_last_valid_value():
    x = np.array([[np.nan, 1.0], [2.0, np.nan], [np.nan, np.nan], [5.0, 4.0], [np.nan, 7.0]])
    filled, n = fill_nan_last_valid(x)
    assert n == 5
    np.testing.assert_array_equal(
        filled[:, 0], [2.0, 2.0, 2.0, 5.0, 5.0]
    )  # leading NaN: first valid
    np.testing.assert_array_equal(filled[:, 1], [1.0, 1.0, 1.0, 4.0, 7.0])


def test_lowpass_removes_high_frequency_and_zero_phase_has_no_lag():
    fs = 200.0
    t = np.arange(4000) / fs
    slow = np.sin(2 * np.pi * 1.0 * t)
    x = np.stack([slow + 0.5 * np.sin(2 * np.pi * 60.0 * t)] * 3, axis=1)
    sos = butterworth(4, 25.0, fs, "lowpass", "calibration.lowpass")
    zp = apply_filter(x, sos, True, "test")
    causal = apply_filter(x, sos, False, "test")
    mid = slice(400, 3600)
    assert np.max(np.abs(zp[mid, 0] - slow[mid])) < 0.01  # 60 Hz gone, 1 Hz intact, no delay
    lags = np.arange(0, 20)
    err = [np.mean((causal[mid, 0] - np.roll(slow, lag)[mid]) ** 2) for lag in lags]
    assert int(np.argmin(err)) > 0  # the causal filter delays the signal


def test_filter_errors_clearly_when_the_rate_is_too_low():
    with pytest.raises(CalibrationError, match=r"needs a sampling rate above 50 Hz.*40 Hz"):
        butterworth(4, 25.0, 40.0, "lowpass", "calibration.lowpass")
    sos = butterworth(4, 25.0, 100.0, "lowpass", "calibration.lowpass")
    with pytest.raises(CalibrationError, match="too few for the zero-phase filter"):
        apply_filter(np.zeros((10, 3)), sos, True, "calibration.lowpass (acc)")
    t = np.arange(200) / 40.0
    acc = (t, np.tile([0.0, 0.0, 9.81], (200, 1)))
    mag = (t, np.tile([0.0, 20.0, -40.0], (200, 1)))
    with pytest.raises(CalibrationError, match="calibration.lowpass"):
        calibrate_streams(acc, None, mag, PARAMS)


def test_gyro_highpass_removes_a_constant_rate():
    fs = 100.0
    x = np.full((6000, 3), 0.02)
    sos = butterworth(4, 0.05, fs, "highpass", "calibration.highpass_gyro")
    y = apply_filter(x, sos, False, "test")
    assert np.max(np.abs(y)) < 1e-6  # steady-state start: a constant bias is removed at once


def test_ellipsoid_fit_recovers_a_known_hard_and_soft_iron_distortion():
    true = sphere_points(3000, 50.0, seed=1)
    soft = np.array([[1.25, 0.08, 0.04], [0.08, 0.85, -0.06], [0.04, -0.06, 1.05]])
    hard = np.array([31.5, 12.4, -43.2])
    rng = np.random.default_rng(2)
    measured = true @ soft.T + hard + rng.normal(scale=0.2, size=true.shape)
    fit = fit_ellipsoid(measured)
    np.testing.assert_allclose(fit.center, hard, atol=0.05)
    np.testing.assert_allclose(
        np.sort(fit.radii), np.sort(50.0 * np.linalg.eigvalsh(soft)), rtol=2e-3
    )
    cal = magnetometer_calibration(measured, FIT.reference, FIT.min_radius_ratio)
    corrected = apply_mag_calibration(measured, cal["offset_uT"], cal["matrix"])
    norms = np.linalg.norm(corrected, axis=1)
    assert norms.std() / norms.mean() < 0.01  # back on a sphere
    # W undoes the symmetric soft-iron matrix up to the field strength: W S = k I
    ws = np.asarray(cal["matrix"]) @ soft
    np.testing.assert_allclose(ws / ws[0, 0], np.eye(3), atol=3e-3)
    stages = cal["stages"]
    assert np.allclose(stages["offset_removed"]["range_uT"], stages["uncalibrated"]["range_uT"])
    assert np.all(np.abs(stages["fully_calibrated"]["mean_uT"]) < 2.0)  # centred (Fig. 4-8)


def test_ellipsoid_fit_rejects_a_sweep_without_coverage():
    flat = sphere_points(500, 50.0, seed=3)
    flat[:, 2] = 0.0  # all readings in one plane: the phone was only turned about one axis
    with pytest.raises(CalibrationError):
        magnetometer_calibration(
            flat + np.random.default_rng(4).normal(scale=0.1, size=flat.shape),
            FIT.reference,
            FIT.min_radius_ratio,
        )
    with pytest.raises(CalibrationError, match="at least 9"):
        fit_ellipsoid(np.ones((5, 3)))


def test_still_span_and_gyro_bias():
    fs = 100.0
    t = np.arange(3000) / fs
    rng = np.random.default_rng(5)
    gyr = rng.normal(scale=0.002, size=(3000, 3)) + [0.01, -0.02, 0.005]
    acc = np.tile([0.0, 0.0, 9.81], (3000, 1)) + rng.normal(scale=0.02, size=(3000, 3))
    moving = (t > 8) & (t < 18)
    gyr[moving] += np.sin(t[moving])[:, None] * [1.0, 0.5, 0.2]
    acc[moving] += np.cos(3 * t[moving])[:, None] * 2.0
    span = detect_still_span(t, acc, gyr, 1.0, 2.0, 0.02, 0.1)
    assert span is not None and span[0] >= 17.0 and span[1] > 29.0  # the longer still part
    sel = (t >= span[0]) & (t <= span[1])
    est = gyro_bias(gyr[sel])
    np.testing.assert_allclose(est["bias_rad_s"], [0.01, -0.02, 0.005], atol=5e-4)
    assert detect_still_span(t[moving], acc[moving], gyr[moving], 1.0, 2.0, 0.02, 0.1) is None


def test_calibrate_streams_grid_calibrations_and_no_gyroscope():
    rng = np.random.default_rng(6)
    t_acc = np.sort(rng.uniform(0, 30, 3000))
    t_mag = np.arange(0.05, 29.9, 0.02)  # 50 Hz, starts later, ends earlier
    acc = np.tile([0.0, 0.0, 9.81], (len(t_acc), 1)) + rng.normal(scale=0.01, size=(len(t_acc), 3))
    acc[5, 1] = np.nan
    mag = np.tile([10.0, 30.0, -40.0], (len(t_mag), 1))
    gyr = (t_acc, np.tile([0.01, 0.0, -0.01], (len(t_acc), 1)))
    mag_cal = {"session": "sweep", "offset_uT": [10.0, 10.0, 0.0], "matrix": np.eye(3).tolist()}
    gyro_cal = {"session": "still", "bias_rad_s": [0.01, 0.0, -0.01]}
    cols, applied = calibrate_streams((t_acc, acc), gyr, (t_mag, mag), PARAMS, mag_cal, gyro_cal)
    dt = np.diff(cols["t_s"])
    assert np.allclose(dt, dt[0]) and cols["t_s"][0] >= 0.05 and cols["t_s"][-1] <= t_mag[-1]
    np.testing.assert_allclose(
        cols["mag"], np.tile([0.0, 20.0, -40.0], (len(cols["t_s"]), 1)), atol=1e-6
    )
    np.testing.assert_allclose(cols["gyr"], 0.0, atol=1e-9)
    assert applied["nan_filled"]["acc"] == 1 and applied["gyroscope"]["source"] == "still"
    assert applied["magnetometer"]["source"] == "sweep" and applied["gyro_present"]
    cols, applied = calibrate_streams((t_acc, acc), None, (t_mag, mag), PARAMS)
    assert not applied["gyro_present"] and np.isnan(cols["gyr"]).all()
    assert applied["gyroscope"]["note"] == "the log has no gyroscope"
    assert applied["magnetometer"]["source"] is None
    with pytest.raises(CalibrationError, match="do not overlap"):
        time_grid([0.0, 10.0], [5.0, 20.0], 100.0)
