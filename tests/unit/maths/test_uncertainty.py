"""Tests of sightline.uncertainty: Jacobian, first-order covariances, Cramer-Rao bounds,
the weighted least-squares estimator, ellipses and robust statistics."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sightline import uncertainty as U
from sightline.geodesy import azel_to_enu
from sightline.intersect import intersect_bearings_2d, intersect_ls

RNG_SEED = 20240601


def _numeric_jacobian(f, x0, h=1e-6):
    cols = [(f(x0 + e * h) - f(x0 - e * h)) / (2 * h) for e in np.eye(len(x0))]
    return np.stack(cols, axis=-1)


# --------------------------------------------------------------------------------------------
# 2-D Jacobian and covariance
# --------------------------------------------------------------------------------------------


def _intersect(theta):
    s = intersect_bearings_2d(theta[0:2], np.degrees(theta[2]), theta[3:5], np.degrees(theta[5]))
    return np.array([s.x_m, s.y_m])


@pytest.mark.parametrize(
    "geom",
    [
        (100.0, 200.0, 90.0, 450.0, 450.0, -135.0),  # report Fig. 5-1
        (0.0, 0.0, 45.0, 100.0, 0.0, -45.0),
        (-30.0, 10.0, 10.0, 80.0, -40.0, 300.0),
    ],
)
def test_jacobian_matches_finite_differences(geom):
    xa, ya, aa, xb, yb, ab = geom
    jac = U.intersection_2d_jacobian([xa, ya], aa, [xb, yb], ab)
    th0 = np.array([xa, ya, np.radians(aa), xb, yb, np.radians(ab)])
    assert jac.shape == (2, 6)
    np.testing.assert_allclose(jac, _numeric_jacobian(_intersect, th0), atol=1e-5, rtol=1e-6)


def test_jacobian_is_batched_and_nan_for_parallel_lines():
    pa = np.array([[100.0, 200.0], [0.0, 0.0]])
    pb = np.array([[450.0, 450.0], [0.0, 10.0]])
    jac = U.intersection_2d_jacobian(pa, [90.0, 90.0], pb, [-135.0, 90.0])
    assert jac.shape == (2, 2, 6)
    assert np.all(np.isfinite(jac[0])) and np.all(np.isnan(jac[1]))
    single = U.intersection_2d_jacobian(pa[0], 90.0, pb[0], -135.0)
    np.testing.assert_allclose(jac[0], single)


def test_covariance_2d_matches_report_static_scenario_and_monte_carlo():
    args = ([100.0, 200.0], 90.0, [450.0, 450.0], -135.0)
    var_h = np.radians(1.0) ** 2
    cov = U.intersection_2d_covariance(*args, 2.5**2, 2.5**2, var_h, var_h)
    # the report's Monte Carlo (Section 5.1.1): 9.8897 / 3.0396 m
    np.testing.assert_allclose(np.sqrt(np.diag(cov)), [9.8897, 3.0396], rtol=0.01)
    rng = np.random.default_rng(RNG_SEED)
    n = 200_000
    z = rng.standard_normal((n, 6)) * 0.2  # small noise: first order is accurate
    s = intersect_bearings_2d(
        np.asarray(args[0]) + 2.5 * z[:, 0:2],
        90.0 + z[:, 2],
        np.asarray(args[2]) + 2.5 * z[:, 3:5],
        -135.0 + z[:, 5],
    )
    cov_small = U.intersection_2d_covariance(
        *args, (0.5) ** 2, 0.5**2, np.radians(0.2) ** 2, np.radians(0.2) ** 2
    )
    mc = np.cov(np.stack([s.x_m, s.y_m]))
    np.testing.assert_allclose(mc, cov_small, rtol=0.03, atol=0.01 * cov_small[0, 0])


def test_covariance_2d_accepts_full_matrices():
    args = ([0.0, 0.0], 45.0, [100.0, 0.0], -45.0)
    iso = U.intersection_2d_covariance(*args, 4.0, 4.0, 1e-4, 1e-4)
    full = U.intersection_2d_covariance(*args, 4.0 * np.eye(2), np.diag([4.0, 4.0]), 1e-4, 1e-4)
    np.testing.assert_allclose(iso, full)
    aniso = U.intersection_2d_covariance(*args, np.diag([9.0, 1.0]), 4.0, 0.0, 0.0)
    assert not np.allclose(aniso, iso)


# --------------------------------------------------------------------------------------------
# Cramer-Rao bounds against a brute-force Fisher information
# --------------------------------------------------------------------------------------------


def _brute_crlb(x, obs, sig_az, sig_el, cov_pos):
    """Invert the full Fisher information of (target, observer positions) numerically."""
    k, d = obs.shape

    def h(theta):
        xx = theta[:d]
        out = []
        for j in range(k):
            v = xx - theta[d + d * j : 2 * d + d * j]
            out.append(np.arctan2(v[0], v[1]))
            if d == 3:
                out.append(np.arctan2(v[2], np.hypot(v[0], v[1])))
        return np.concatenate([np.array(out), theta[d:]])

    theta = np.concatenate([x, obs.ravel()])
    hm = _numeric_jacobian(h, theta)
    m_ang = k * (d - 1)
    r = np.zeros((len(hm), len(hm)))
    for j in range(k):
        if d == 2:
            r[j, j] = sig_az[j] ** 2
        else:
            r[2 * j, 2 * j], r[2 * j + 1, 2 * j + 1] = sig_az[j] ** 2, sig_el[j] ** 2
        r[m_ang + d * j : m_ang + d * (j + 1), m_ang + d * j : m_ang + d * (j + 1)] = cov_pos[j]
    fim = hm.T @ np.linalg.inv(r) @ hm
    return np.linalg.inv(fim)[:d, :d]


def test_crlb_2d_equals_brute_force_fisher_information():
    x = np.array([10.0, 60.0])
    obs = np.array([[0.0, 0.0], [120.0, 10.0], [-50.0, 80.0]])
    saz = np.array([0.01, 0.03, 0.02])
    cov = U.cov_from_sigmas(np.array([[1.0, 2.0], [2.5, 2.5], [0.5, 3.0]]))
    got = U.crlb_bearing_2d(x, obs, saz, cov)
    np.testing.assert_allclose(got.cov_m2, _brute_crlb(x, obs, saz, None, cov), rtol=1e-6)
    assert got.rmse_m == pytest.approx(np.sqrt(np.trace(got.cov_m2)))


def test_crlb_3d_equals_brute_force_fisher_information():
    x = np.array([10.0, 50.0, 5.0])
    obs = np.array([[0.0, 0.0, 0.0], [100.0, 0.0, 20.0], [30.0, -80.0, 0.0]])
    saz, sel = np.array([0.01, 0.02, 0.015]), np.array([0.02, 0.01, 0.03])
    cov = U.cov_from_sigmas(np.array([[1.0, 2.0, 3.0], [2.5, 2.5, 5.0], [1.0, 1.0, 1.0]]))
    got = U.crlb_bearing_3d(x, obs, saz, sel, cov)
    np.testing.assert_allclose(got.cov_m2, _brute_crlb(x, obs, saz, sel, cov), rtol=1e-6)


def test_crlb_2d_two_observers_equals_first_order_intersection_covariance():
    pa, pb = np.array([100.0, 200.0]), np.array([450.0, 450.0])
    crlb = U.crlb_bearing_2d([200.0, 200.0], np.stack([pa, pb]), np.radians(1.0), 6.25)
    cov = U.intersection_2d_covariance(
        pa, 90.0, pb, -135.0, 6.25, 6.25, np.radians(1) ** 2, np.radians(1) ** 2
    )
    np.testing.assert_allclose(crlb.cov_m2, cov, rtol=1e-9)


def test_crlb_batched_and_singular_geometry():
    target = np.array([[0.0, 0.0], [0.0, 0.0]])
    obs = np.array(
        [[[-100.0, 0.0], [0.0, -100.0]], [[-100.0, 0.0], [-200.0, 0.0]]]
    )  # 2nd: collinear
    got = U.crlb_bearing_2d(target, obs, 0.01, 1.0)
    assert got.cov_m2.shape == (2, 2, 2)
    assert np.isfinite(got.rmse_m[0]) and np.isnan(got.rmse_m[1])


def test_crlb_noise_free_observer_stays_finite():
    # one perfect observer: the bound is tiny along its perpendicular but finite and not NaN
    got = U.crlb_bearing_3d(
        [50.0, 50.0, 0.0],
        [[0, 0, 0.0], [100, 0, 0.0]],
        [0.05, 0.0],
        [0.0, 0.0],
        np.array([0.0, 0.0]),
    )
    assert np.all(np.isfinite(got.cov_m2))


@settings(max_examples=25, deadline=None)
@given(
    st.lists(st.floats(-150, 150), min_size=6, max_size=6),
    st.floats(0.002, 0.05),
    st.floats(0.1, 5.0),
)
def test_first_order_ls_covariance_never_beats_the_bound(coords, s_ang, s_pos):
    """Loewner order: cov(LS) - CRLB is positive semi-definite for any geometry."""
    target = np.array([0.0, 0.0, 20.0])
    obs = np.array(
        [[coords[0], coords[1], 0.0], [coords[2], coords[3], 5.0], [coords[4], coords[5], -3.0]]
    )
    d = target - obs
    if np.min(np.linalg.norm(d[:, :2], axis=1)) < 10:
        return
    u = d / np.linalg.norm(d, axis=1, keepdims=True)
    if abs(np.linalg.det(u)) < 1e-3 and np.linalg.matrix_rank(u, tol=1e-3) < 2:
        return
    ls = U.ls_covariance_3d(obs, u, s_pos**2, s_ang**2, s_ang**2)
    crlb = U.crlb_bearing_3d(target, obs, s_ang, s_ang, s_pos**2).cov_m2
    if not np.all(np.isfinite(crlb)):
        return
    lam = np.linalg.eigvalsh(ls - crlb)
    assert lam.min() >= -1e-7 * max(1.0, np.abs(lam).max())


# --------------------------------------------------------------------------------------------
# 3-D least-squares covariance and the weighted estimator
# --------------------------------------------------------------------------------------------


def _draw_lines(rng, target, obs, s_pos, s_az_deg, s_el_deg, n):
    d = target - obs
    u = d / np.linalg.norm(d, axis=1, keepdims=True)
    az = np.degrees(np.arctan2(u[:, 0], u[:, 1]))
    el = np.degrees(np.arcsin(u[:, 2]))
    k = len(obs)
    pts = obs + rng.standard_normal((n, k, 3)) * s_pos
    dirs = azel_to_enu(
        az + s_az_deg * rng.standard_normal((n, k)), el + s_el_deg * rng.standard_normal((n, k))
    )
    return pts, dirs, u


def test_ls_covariance_3d_matches_monte_carlo():
    rng = np.random.default_rng(RNG_SEED)
    target = np.array([10.0, 50.0, 5.0])
    obs = np.array([[0.0, 0.0, 0.0], [100.0, 0.0, 20.0], [30.0, -80.0, 0.0]])
    sig = np.array([[1.0, 2.0, 3.0], [2.5, 2.5, 5.0], [1.0, 1.0, 1.0]])
    saz, sel = np.array([0.5, 1.0, 0.8]), np.array([1.0, 0.5, 1.5])
    pts, dirs, u = _draw_lines(rng, target, obs, sig, saz, sel, 100_000)
    mc = np.cov(intersect_ls(pts, dirs).point_m.T)
    pred = U.ls_covariance_3d(
        obs, u, U.cov_from_sigmas(sig), np.radians(saz) ** 2, np.radians(sel) ** 2
    )
    np.testing.assert_allclose(np.sqrt(np.diag(mc)), np.sqrt(np.diag(pred)), rtol=0.03)
    w = np.array([1.0, 0.2, 3.0])
    mc_w = np.cov(intersect_ls(pts, dirs, w).point_m.T)
    pred_w = U.ls_covariance_3d(
        obs, u, U.cov_from_sigmas(sig), np.radians(saz) ** 2, np.radians(sel) ** 2, w
    )
    np.testing.assert_allclose(np.sqrt(np.diag(mc_w)), np.sqrt(np.diag(pred_w)), rtol=0.03)


def test_weighted_ls_reaches_the_bound_on_unequal_ranges():
    """Three observers at 100, 400, 250 m with isotropic errors: weighted LS is efficient."""
    rng = np.random.default_rng(RNG_SEED)
    target = np.array([0.0, 0.0, 0.0])
    bear = np.radians([0.0, 70.0, 215.0])
    rng_m = np.array([100.0, 400.0, 250.0])
    obs = np.column_stack([rng_m * np.sin(bear), rng_m * np.cos(bear), np.zeros(3)])
    pts, dirs, _ = _draw_lines(rng, target, obs, 2.5, 1.0, 1.0, 20_000)
    wls = U.weighted_ls(pts, dirs, np.radians(1.0), 2.5)
    uls = intersect_ls(pts, dirs)
    rmse_w = np.sqrt(np.mean(np.sum((wls.point_m - target) ** 2, axis=1)))
    rmse_u = np.sqrt(np.mean(np.sum((uls.point_m - target) ** 2, axis=1)))
    bound = U.crlb_bearing_3d(target, obs, np.radians(1.0), np.radians(1.0), 2.5**2).rmse_m
    assert rmse_w / bound == pytest.approx(1.0, abs=0.03)
    assert rmse_u / bound > 1.05


def test_weighted_ls_shapes_and_two_planar_lines_ignore_weights():
    obs = np.array([[0.0, 0.0, 0.0], [100.0, 0.0, 0.0]])
    dirs = np.array([[1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]])
    batch = np.broadcast_to(obs, (4, 5, 2, 3)), np.broadcast_to(dirs, (4, 5, 2, 3))
    out = U.weighted_ls(*batch, np.full((4, 5, 2), 0.01), np.array([1.0, 7.0]))
    assert out.point_m.shape == (4, 5, 3) and out.range_m.shape == (4, 5, 2)
    np.testing.assert_allclose(out.point_m[2, 3], [50.0, 50.0, 0.0], atol=1e-9)
    assert out.condition.shape == (4, 5)


def test_line_weights_normalised_and_finite_for_perfect_lines():
    w = U.line_weights([[100.0, 200.0, 0.0]], 0.0, 0.0)
    assert np.all(np.isfinite(w)) and w.max() == 1.0


# --------------------------------------------------------------------------------------------
# ellipses and robust statistics
# --------------------------------------------------------------------------------------------


def test_error_ellipse_known_cases():
    a, b, o = U.error_ellipse(np.diag([4.0, 1.0]), 0.95)
    k = np.sqrt(-2 * np.log(0.05))
    assert a == pytest.approx(2 * k) and b == pytest.approx(k) and o == pytest.approx(90.0)
    # major axis along north-east (45 deg clockwise from north)
    r = np.array([[np.sin(np.pi / 4), np.cos(np.pi / 4)], [np.cos(np.pi / 4), -np.sin(np.pi / 4)]])
    cov = r @ np.diag([9.0, 1.0]) @ r.T
    a, b, o = U.error_ellipse(np.stack([cov, np.diag([1.0, 4.0])]), 0.5)
    assert o[0] == pytest.approx(45.0) and o[1] == pytest.approx(0.0)
    assert a[0] == pytest.approx(3 * np.sqrt(-2 * np.log(0.5)))
    with pytest.raises(ValueError):
        U.error_ellipse(np.eye(2), 1.0)


def test_cep_and_robust_summary():
    rng = np.random.default_rng(RNG_SEED)
    d = np.hypot(*rng.standard_normal((2, 200_000)))
    assert U.cep(d, 0.5) == pytest.approx(np.sqrt(2 * np.log(2)), rel=0.01)  # Rayleigh median
    assert U.cep(d, 0.95) == pytest.approx(np.sqrt(-2 * np.log(0.05)), rel=0.01)
    with_nan = np.concatenate([d[:1000], [np.nan] * 10])
    s = U.robust_summary(with_nan)
    assert s["n"] == 1000 and s["cep50_m"] == s["median_radial_m"]
    assert s["mean_radial_m"] == pytest.approx(np.mean(d[:1000]))
    assert s["rms_m"] == pytest.approx(np.sqrt(np.mean(d[:1000] ** 2)))
