"""Intersection stage of field tests: methods, covariance, flags, surveyed positions."""

from __future__ import annotations

import numpy as np
import polars as pl
import pytest

from sightline.field.intersect import (
    INTERSECTIONS_SCHEMA,
    LineSet,
    intersect_session,
    intersection_angle_deg,
    solve_lines,
    surveyed_positions,
)
from sightline.field.pairing import pair_epochs
from sightline.geodesy import enu_to_azel, enu_to_geodetic, surveyed_position_enu
from sightline.settings.field import Intersection

ORIGIN = (42.4890544777778, -71.8867415611111, 611.0)
PARAMS = Intersection.from_mapping(
    {
        "methods": ["2d", "ls3d", "ls3d_weighted"],
        "positions": ["gps", "surveyed"],
        "min_angle_deg": 10.0,
        "surveyed_sigma_m": 0.1,
    },
    "intersection",
)


def lines_at(target, observers, sig_pos=0.5, sig_ang=1.0, az_err=None):
    """Exact lines of sight from observer positions (K, 3) to the target, E = 1."""
    p = np.asarray(observers, float)[None]
    az, el = enu_to_azel(np.asarray(target, float) - p)
    if az_err is not None:
        az = az + np.asarray(az_err)
    k = p.shape[1]
    return LineSet(
        p, az, el, np.full((1, k, 3), sig_pos), np.full((1, k), sig_ang), np.full((1, k), sig_ang)
    )


@pytest.mark.parametrize("method", ["2d", "ls3d", "ls3d_weighted"])
def test_exact_lines_meet_at_the_target(method):
    target = np.array([3.0, 4.0, 1.5])
    lines = lines_at(target, [[3.0, -26.0, 1.5], [33.0, 4.0, 1.5]])
    sol = solve_lines(lines, method, 10.0)
    assert sol["e_m"][0] == pytest.approx(3.0, abs=1e-9)
    assert sol["n_m"][0] == pytest.approx(4.0, abs=1e-9)
    if method == "2d":
        assert np.isnan(sol["u_m"][0])
    else:
        assert sol["u_m"][0] == pytest.approx(1.5, abs=1e-9)
    assert sol["angle_deg"][0] == pytest.approx(90.0)
    assert sol["flag"][0] == "ok" and sol["included"][0]
    assert sol["min_range_m"][0] == pytest.approx(30.0, abs=1e-9)
    # 90-degree geometry, equal ranges and sigmas: a circular ellipse
    assert sol["ellipse_a_m"][0] == pytest.approx(sol["ellipse_b_m"][0], rel=1e-6)


def test_behind_observer_and_near_parallel_are_flagged_and_excluded():
    target = np.array([0.0, 0.0, 0.0])
    behind = lines_at(target, [[0.0, -30.0, 0.0], [30.0, 0.0, 0.0]], az_err=[[180.0, 0.0]])
    s = solve_lines(behind, "2d", 10.0)
    assert s["behind_observer"][0] and not s["included"][0]
    assert s["flag"][0] == "behind_observer"
    s3 = solve_lines(behind, "ls3d", 10.0)
    assert s3["behind_observer"][0] and not s3["included"][0]
    # observers nearly in line with the target: 5 degrees between the lines of sight
    par = lines_at(
        target, [[0.0, -30.0, 0.0], [30 * np.sin(np.radians(5)), -30 * np.cos(np.radians(5)), 0.0]]
    )
    p = solve_lines(par, "2d", 10.0)
    assert p["angle_deg"][0] == pytest.approx(5.0, abs=1e-6)
    assert p["near_parallel"][0] and p["flag"][0] == "near_parallel" and not p["included"][0]
    assert solve_lines(par, "2d", 4.0)["included"][0]
    # anti-parallel lines (observers facing each other across the target) are degenerate too
    anti = lines_at(target, [[0.0, -30.0, 0.0], [0.0, 30.0, 0.0]])
    assert intersection_angle_deg(anti.az)[0] == pytest.approx(180.0)
    a = solve_lines(anti, "ls3d", 10.0)
    assert a["near_parallel"][0] and not a["included"][0]


def test_2d_covariance_matches_monte_carlo_scatter(rng):
    target = np.array([0.0, 0.0, 0.0])
    obs = np.array([[0.0, -30.0, 0.0], [40.0, 0.0, 0.0]])
    n = 4000
    sig_pos, sig_az = 0.8, 1.5
    p = obs[None] + rng.normal(0, sig_pos, (n, 2, 3)) * np.array([1, 1, 0])
    az, el = enu_to_azel(target - obs)
    az = az[None] + rng.normal(0, sig_az, (n, 2))
    lines = LineSet(
        p,
        az,
        np.zeros((n, 2)),
        np.full((n, 2, 3), sig_pos),
        np.full((n, 2), sig_az),
        np.full((n, 2), sig_az),
    )
    sol = solve_lines(lines, "2d", 10.0)
    assert sol["included"].all()
    obs_std = np.array([np.std(sol["e_m"]), np.std(sol["n_m"])])
    pred_std = np.sqrt([np.mean(sol["cov_ee_m2"]), np.mean(sol["cov_nn_m2"])])
    np.testing.assert_allclose(obs_std, pred_std, rtol=0.06)
    ls = solve_lines(lines, "ls3d", 10.0)
    np.testing.assert_allclose(ls["e_m"], sol["e_m"], atol=1e-6)
    np.testing.assert_allclose(np.sqrt(np.mean(ls["cov_ee_m2"])), pred_std[0], rtol=0.01)


def test_weighted_ls_trusts_the_better_line():
    """Three lines, one of them poor: the weighted point sits closer to the good pair."""
    target = np.array([0.0, 0.0, 0.0])
    obs = np.array([[0.0, -30.0, 0.0], [30.0, 0.0, 0.0], [-30.0, 0.0, 0.0]])
    lines = lines_at(target, obs, az_err=[[0.0, 0.0, 4.0]])
    lines.sig_az = np.array([[0.2, 0.2, 5.0]])
    lines.sig_el = lines.sig_az.copy()
    un = solve_lines(lines, "ls3d", 10.0)
    w = solve_lines(lines, "ls3d_weighted", 10.0)
    err_un = np.hypot(un["e_m"][0], un["n_m"][0])
    err_w = np.hypot(w["e_m"][0], w["n_m"][0])
    assert err_w < 0.25 * err_un
    assert w["cov_nn_m2"][0] < un["cov_nn_m2"][0]


def test_joint_2d_of_three_observers_is_least_squares():
    target = np.array([5.0, -2.0, 0.0])
    obs = np.array([[0.0, -30.0, 3.0], [30.0, 0.0, -2.0], [-20.0, 20.0, 1.0]])
    sol = solve_lines(lines_at(target, obs), "2d", 10.0)
    assert sol["e_m"][0] == pytest.approx(5.0, abs=1e-9)
    assert sol["n_m"][0] == pytest.approx(-2.0, abs=1e-9)
    assert np.isfinite(sol["cov_ee_m2"][0]) and sol["cov_ee_m2"][0] > 0


def test_surveyed_positions_from_tape_and_target():
    t = np.array([1.0, 2.0, 10.0])
    surv = {
        "A": {"distance_m": 30.0, "bearing_deg": 180.0},
        "B": {"distance_m": 20.0, "bearing_deg": 270.0, "height_m": 1.0},
    }
    sp = surveyed_positions(t, surv, ["A", "B"], {"A": 7.0, "B": 8.0})
    np.testing.assert_allclose(sp, [[1.0, 32.0, 7.0], [21.0, 2.0, 11.0]], atol=1e-9)
    assert surveyed_positions(t, {"A": surv["A"]}, ["A", "B"], {"A": 0, "B": 0}) is None


def _pose(pos_enu, az, n, sig_az=1.0):
    geo = enu_to_geodetic(np.tile(pos_enu, (n, 1)), *ORIGIN)
    return pl.DataFrame(
        {
            "t_s": np.arange(n) * 0.1,
            "lat_deg": geo[:, 0],
            "lon_deg": geo[:, 1],
            "alt_m": geo[:, 2],
            "e_m": np.full(n, pos_enu[0]),
            "n_m": np.full(n, pos_enu[1]),
            "u_m": np.full(n, pos_enu[2]),
            "sigma_e_m": np.full(n, 2.0),
            "sigma_n_m": np.full(n, 2.0),
            "sigma_u_m": np.full(n, 3.0),
            "azimuth_deg": np.asarray(az, float),
            "elevation_deg": np.zeros(n),
            "sigma_azimuth_deg": np.full(n, sig_az),
            "sigma_elevation_deg": np.full(n, sig_az),
        }
    )


def test_intersect_session_gps_bias_vs_surveyed_positions(rng):
    """A GPS bias moves the GPS solutions; the surveyed positions recover the target."""
    n = 50
    target = np.array([0.0, 0.0, 0.0])
    surv = {
        "A": {"distance_m": 30.0, "bearing_deg": 180.0},
        "B": {"distance_m": 30.0, "bearing_deg": 270.0},
    }
    true = {
        o: np.append(surveyed_position_enu(s["distance_m"], s["bearing_deg"]), 0.0)
        for o, s in surv.items()
    }
    bias = {"A": np.array([2.0, 0.0, 0.0]), "B": np.array([0.0, 0.0, 0.0])}
    poses = {}
    for o in ("A", "B"):
        az = np.full(n, surv[o]["bearing_deg"]) + rng.normal(0, 0.2, n)
        az[3] = surv[o]["bearing_deg"] + 180.0 if o == "A" else az[3]  # one reversed line
        poses[o] = _pose(true[o] + bias[o], az, n)
    pairs, _ = pair_epochs({o: p["t_s"].to_numpy() for o, p in poses.items()}, {}, 0.01)
    sols, counts = intersect_session(pairs, poses, ORIGIN, PARAMS, target, surv)
    assert dict(sols.schema) == INTERSECTIONS_SCHEMA
    assert sols.height == n * 3 * 2
    assert counts["groups"]["A+B/2d/gps"] == {
        "solutions": n,
        "included": n - 1,
        "behind_observer": 1,
        "near_parallel": 0,
        "degenerate": 0,
    }
    gps = sols.filter(
        (pl.col("method") == "2d") & (pl.col("positions") == "gps") & pl.col("included")
    )
    sv = sols.filter(
        (pl.col("method") == "2d") & (pl.col("positions") == "surveyed") & pl.col("included")
    )
    assert gps["e_m"].mean() == pytest.approx(2.0, abs=0.1)  # A's east bias moves the solution east
    assert abs(sv["e_m"].mean()) < 0.1 and abs(sv["n_m"].mean()) < 0.1
    # lat/lon of each solution agree with its ENU
    back = enu_to_geodetic(np.column_stack([gps["e_m"], gps["n_m"], np.zeros(gps.height)]), *ORIGIN)
    np.testing.assert_allclose(gps["lat_deg"], back[:, 0], atol=1e-9)
    assert gps["alt_m"].is_nan().all()  # the 2-D method has no altitude
    ls = sols.filter((pl.col("method") == "ls3d") & (pl.col("positions") == "gps"))
    assert ls["alt_m"].is_finite().all()
    # predicted sigma includes the 2 m GPS sigma; the surveyed one only 0.1 m and the angles
    assert gps["cov_ee_m2"].mean() > 4 * sv["cov_ee_m2"].mean()


def test_surveyed_positions_skipped_without_target():
    n = 5
    poses = {
        "A": _pose(np.array([0.0, 30.0, 0.0]), np.full(n, 180.0), n),
        "B": _pose(np.array([30.0, 0.0, 0.0]), np.full(n, 270.0), n),
    }
    pairs, _ = pair_epochs({o: p["t_s"].to_numpy() for o, p in poses.items()}, {}, 0.01)
    sols, counts = intersect_session(pairs, poses, ORIGIN, PARAMS, None, {})
    assert set(sols["positions"].unique()) == {"gps"}
    assert "A+B/*/surveyed" in counts["skipped"]
