"""Pose stage: GPS track joined with the orientation stream (sightline.field.pose)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import polars as pl
import pytest

from sightline import quaternion as quat
from sightline.errors import LogError
from sightline.field.pose import POSE_COLUMNS, accuracy_to_sigma_m, build_pose, session_origin
from sightline.geodesy import enu_to_azel, enu_to_geodetic
from sightline.settings.field import Pose

ORIGIN = (42.4890544777778, -71.8867415611111, 611.0)
PARAMS = Pose.from_mapping(
    {
        "interpolation": "orientation_at_gps",
        "output_rate_hz": 10.0,
        "gps_interpolation": "linear",
        "max_gps_age_s": 5.0,
        "default_gps_sigma_m": 2.5,
        "accuracy_confidence": 0.68,
        "vertical_sigma_factor": 1.5,
        "default_sigma_azimuth_deg": 1.0,
        "default_sigma_elevation_deg": 2.0,
    },
    "pose",
)


def orientation_frame(t, yaw_deg, pitch_deg=0.0, axis=(0.0, 1.0, 0.0), sigma=0.5):
    """An orientation.parquet-shaped frame; pointing along the device ``axis``."""
    yaw = np.broadcast_to(np.asarray(yaw_deg, float), t.shape)
    q = quat.from_ypr_deg(yaw, np.full(t.shape, pitch_deg), np.zeros(t.shape))
    az, el = enu_to_azel(quat.rotate(q, np.asarray(axis, float)))
    return pl.DataFrame(
        {
            "t_s": t,
            "qw": q[:, 0],
            "qx": q[:, 1],
            "qy": q[:, 2],
            "qz": q[:, 3],
            "azimuth_deg": az,
            "elevation_deg": el,
            "sigma_azimuth_deg": np.full(t.shape, sigma),
            "sigma_elevation_deg": np.full(t.shape, sigma),
        }
    )


def gps_frame(t, enu, accuracy=None):
    geo = enu_to_geodetic(np.asarray(enu, float), *ORIGIN)
    n = len(t)
    return pl.DataFrame(
        {
            "line": np.arange(n),
            "t_raw": np.asarray(t) * 1000,
            "t_s": np.asarray(t, float),
            "lat_deg": geo[:, 0],
            "lon_deg": geo[:, 1],
            "alt_m": geo[:, 2],
            "accuracy_m": pl.Series(
                accuracy if accuracy is not None else [None] * n, dtype=pl.Float64
            ),
            "provider": ["gps"] * n,
        }
    )


def test_accuracy_to_sigma_inverts_the_68_percent_circle():
    k = math.sqrt(-2 * math.log(1 - 0.68))
    sig = accuracy_to_sigma_m(np.array([k, 2 * k, np.nan, 0.0]), 2.5, 0.68)
    np.testing.assert_allclose(sig, [1.0, 2.0, 2.5, 2.5])
    # the accuracy circle holds 68 % of a circular Gaussian with that sigma
    rng = np.random.default_rng(1)
    xy = rng.normal(0, 1.0, (200_000, 2))
    assert np.mean(np.hypot(*xy.T) < k) == pytest.approx(0.68, abs=0.005)


def test_session_origin_counts_each_observer_once():
    g1 = gps_frame(np.arange(10.0), np.tile([10.0, 0.0, 0.0], (10, 1)))
    g2 = gps_frame(np.arange(2.0), np.tile([-10.0, 20.0, 4.0], (2, 1)))
    lat, lon, alt = session_origin([g1, g2])
    mid = enu_to_geodetic(np.array([[0.0, 10.0, 2.0]]), *ORIGIN)[0]
    assert lat == pytest.approx(mid[0], abs=1e-7)
    assert lon == pytest.approx(mid[1], abs=1e-7)
    assert alt == pytest.approx(ORIGIN[2] + 2.0, abs=0.05)
    with pytest.raises(LogError):
        session_origin([g1.head(0)])


def test_orientation_at_gps_slerps_the_pointing_direction():
    t = np.arange(0.0, 10.01, 0.5)
    ori = orientation_frame(t, yaw_deg=9.0 * t)  # 9 deg/s about up
    fixes = np.array([1.25, 4.1, 9.9, 12.0])  # the last is outside the orientation span
    gps = gps_frame(fixes, np.zeros((4, 3)), accuracy=[3.0, 3.0, None, 3.0])
    pose = build_pose(ori, gps, ORIGIN, PARAMS)
    assert pose.columns == list(POSE_COLUMNS)
    np.testing.assert_allclose(pose["t_s"], fixes[:3])
    np.testing.assert_allclose(pose["azimuth_deg"], 9.0 * fixes[:3], atol=1e-9)
    np.testing.assert_allclose(pose["elevation_deg"], 0.0, atol=1e-9)
    k = math.sqrt(-2 * math.log(0.32))
    np.testing.assert_allclose(pose["sigma_e_m"], [3.0 / k, 3.0 / k, 2.5])
    np.testing.assert_allclose(pose["sigma_u_m"], 1.5 * pose["sigma_n_m"].to_numpy())
    np.testing.assert_allclose(pose["e_m"], 0.0, atol=1e-6)
    assert pose["origin_lat_deg"].unique().to_list() == [ORIGIN[0]]


def test_pointing_axis_is_taken_from_the_fused_direction_not_assumed():
    """A camera (-z) pointing observer, phone upright: slerp rotates the fused vector."""
    t = np.arange(0.0, 4.01, 1.0)
    ori = orientation_frame(t, yaw_deg=20.0 * t, pitch_deg=90.0, axis=(0.0, 0.0, -1.0))
    gps = gps_frame(np.array([0.5, 2.5]), np.zeros((2, 3)))
    pose = build_pose(ori, gps, ORIGIN, PARAMS)
    ref = orientation_frame(np.array([0.5, 2.5]), 20.0 * np.array([0.5, 2.5]), 90.0, (0, 0, -1))
    np.testing.assert_allclose(pose["azimuth_deg"], ref["azimuth_deg"], atol=1e-9)
    np.testing.assert_allclose(pose["elevation_deg"], ref["elevation_deg"], atol=1e-9)


def test_gps_at_orientation_interpolates_or_holds_the_position():
    t = np.arange(0.0, 6.0, 0.02)
    ori = orientation_frame(t, yaw_deg=180.0)
    fixes = np.array([1.0, 2.0, 3.0, 4.0])
    enu = np.column_stack([np.zeros(4), fixes * 2.0, np.zeros(4)])  # 2 m/s north
    gps = gps_frame(fixes, enu, accuracy=[1.0, 2.0, 3.0, 4.0])
    lin = build_pose(ori, gps, ORIGIN, replace(PARAMS, interpolation="gps_at_orientation"))
    assert lin["t_s"][0] == pytest.approx(1.0) and lin["t_s"][-1] == pytest.approx(4.0)
    np.testing.assert_allclose(np.diff(lin["t_s"].to_numpy()), 0.1, atol=1e-9)
    np.testing.assert_allclose(lin["n_m"], 2.0 * lin["t_s"].to_numpy(), atol=1e-3)
    assert lin["gps_age_s"].max() == pytest.approx(0.5, abs=1e-9)
    np.testing.assert_allclose(lin["azimuth_deg"], 180.0, atol=1e-9)
    hold = build_pose(
        ori,
        gps,
        ORIGIN,
        replace(PARAMS, interpolation="gps_at_orientation", gps_interpolation="hold"),
    )
    assert hold["t_s"][-1] == pytest.approx(5.9)
    expected = 2.0 * np.minimum(np.floor(hold["t_s"].to_numpy() + 1e-9), 4.0)
    np.testing.assert_allclose(hold["n_m"], expected, atol=1e-3)
    # epochs more than max_gps_age_s after the last fix are dropped
    short = build_pose(
        ori,
        gps,
        ORIGIN,
        replace(
            PARAMS,
            interpolation="gps_at_orientation",
            gps_interpolation="hold",
            max_gps_age_s=0.55,
        ),
    )
    assert short["t_s"][-1] == pytest.approx(4.5)


def test_every_orientation_sample_when_rate_is_zero():
    t = np.arange(0.0, 3.0, 0.037)
    ori = orientation_frame(t, yaw_deg=45.0)
    gps = gps_frame(np.array([0.0, 3.0]), np.zeros((2, 3)))
    pose = build_pose(
        ori, gps, ORIGIN, replace(PARAMS, interpolation="gps_at_orientation", output_rate_hz=0)
    )
    np.testing.assert_allclose(pose["t_s"], t)


def test_nan_orientation_rows_and_missing_sigmas():
    t = np.arange(0.0, 3.0, 0.5)
    ori = orientation_frame(t, yaw_deg=90.0).with_columns(
        pl.when(pl.col("t_s") == 1.0).then(float("nan")).otherwise(pl.col("qw")).alias("qw"),
        pl.lit(None, dtype=pl.Float64).alias("sigma_elevation_deg"),
    )
    pose = build_pose(ori, gps_frame(np.array([1.0]), np.zeros((1, 3))), ORIGIN, PARAMS)
    assert pose.height == 1
    assert pose["azimuth_deg"][0] == pytest.approx(90.0)
    assert pose["sigma_elevation_deg"][0] == pytest.approx(2.0)


def test_unusable_streams_raise_log_errors():
    t = np.arange(0.0, 3.0, 0.5)
    with pytest.raises(LogError, match="no fix"):
        build_pose(
            orientation_frame(t, 0.0), gps_frame(np.array([]), np.zeros((0, 3))), ORIGIN, PARAMS
        )
    with pytest.raises(LogError, match="usable samples"):
        build_pose(
            orientation_frame(t[:1], 0.0), gps_frame(t, np.zeros((len(t), 3))), ORIGIN, PARAMS
        )
