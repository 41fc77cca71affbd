"""sightline.intersect: the report's 2-D law of sines, the linear solve, and 3-D least squares."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from sightline import intersect as ix

coord = st.floats(-1000.0, 1000.0, allow_nan=False)
angle = st.floats(-360.0, 360.0, allow_nan=False)


def unit(theta_deg):
    t = np.radians(theta_deg)
    return np.stack([np.cos(t), np.sin(t)], axis=-1)


def both_forms(xa, ya, ta, xb, yb, tb):
    los = ix.intersect_2d_law_of_sines(xa, ya, ta, xb, yb, tb)
    lin = ix.intersect_2d_linear(np.stack([xa, ya], -1), unit(ta), np.stack([xb, yb], -1), unit(tb))
    return los, lin


# ----------------------------------------------------------------------------- 2-D


@given(coord, coord, coord, coord, coord, coord)
def test_forms_agree_and_recover_target(xa, ya, xb, yb, xt, yt):
    """Observers aim exactly at a target: both forms recover it and agree to 1e-9 m."""
    ta = np.degrees(np.arctan2(yt - ya, xt - xa))
    tb = np.degrees(np.arctan2(yt - yb, xt - xb))
    ra, rb = np.hypot(xt - xa, yt - ya), np.hypot(xt - xb, yt - yb)
    assume(ra > 1.0 and rb > 1.0)
    assume(abs(np.sin(np.radians(ta - tb))) > 0.05)  # well-conditioned (> ~3 deg apart)
    los, lin = both_forms(xa, ya, ta, xb, yb, tb)
    assert np.hypot(los.x_m - lin.x_m, los.y_m - lin.y_m) <= 1e-9
    assert np.hypot(los.x_m - xt, los.y_m - yt) <= 1e-9
    assert np.hypot(lin.x_m - xt, lin.y_m - yt) <= 1e-9
    np.testing.assert_allclose([los.range_a_m, los.range_b_m], [ra, rb], atol=1e-9)
    assert los.status == lin.status == ix.OK


@given(coord, coord, angle, coord, coord, angle)
def test_forms_agree_on_arbitrary_lines(xa, ya, ta, xb, yb, tb):
    """Any two non-parallel lines (solution possibly behind an observer): same point, same flags."""
    assume(abs(np.sin(np.radians(ta - tb))) > 0.05)
    los, lin = both_forms(xa, ya, ta, xb, yb, tb)
    scale = max(1.0, np.hypot(los.x_m, los.y_m) / 1e4)  # solutions can lie ~40 km out
    assert np.hypot(los.x_m - lin.x_m, los.y_m - lin.y_m) <= 1e-9 * scale
    np.testing.assert_allclose(los.range_a_m, lin.range_a_m, atol=1e-9 * scale)
    np.testing.assert_allclose(los.range_b_m, lin.range_b_m, atol=1e-9 * scale)
    if min(abs(lin.range_a_m), abs(lin.range_b_m)) > 1e-6:  # sign is unambiguous
        assert los.status == lin.status


def test_near_vertical_baseline_is_accurate():
    """Regression: Eq. 2-3 by asin lost ~1e-5 m when B is almost straight above A."""
    xa, ya, xb, yb, xt, yt = 100.0, -400.0, 100.0 + 1e-5, 450.0, 320.0, 35.0  # asin: 3e-6 m
    ta = np.degrees(np.arctan2(yt - ya, xt - xa))
    tb = np.degrees(np.arctan2(yt - yb, xt - xb))
    los, lin = both_forms(xa, ya, ta, xb, yb, tb)
    assert np.hypot(los.x_m - xt, los.y_m - yt) <= 1e-9
    assert np.hypot(los.x_m - lin.x_m, los.y_m - lin.y_m) <= 1e-9


def test_coincident_observers_meet_at_their_position():
    los, lin = both_forms(5.0, 7.0, 30.0, 5.0, 7.0, 100.0)
    np.testing.assert_allclose([los.x_m, los.y_m], [5.0, 7.0], atol=1e-12)
    np.testing.assert_allclose([lin.x_m, lin.y_m], [5.0, 7.0], atol=1e-12)


def test_relabelling_keeps_observer_identity():
    """B on the -x side of A: the report swaps labels internally; outputs stay per observer."""
    r1 = ix.intersect_2d_law_of_sines(0.0, 0.0, 45.0, 100.0, 0.0, 135.0)
    r2 = ix.intersect_2d_law_of_sines(100.0, 0.0, 135.0, 0.0, 0.0, 45.0)
    np.testing.assert_allclose([r1.x_m, r1.y_m], [50.0, 50.0], atol=1e-12)
    np.testing.assert_allclose([r2.x_m, r2.y_m], [50.0, 50.0], atol=1e-12)
    np.testing.assert_allclose([r1.range_a_m, r2.range_b_m], [np.sqrt(5000)] * 2)
    r3 = ix.intersect_2d_law_of_sines(100.0, 0.0, -45.0, 0.0, 0.0, 45.0)  # A looks away
    assert r3.status == ix.BEHIND_A


@pytest.mark.parametrize("tb", [30.0, 210.0, 30.0 + 360.0, -150.0])
def test_parallel_and_antiparallel_give_nan(tb):
    los, lin = both_forms(0.0, 0.0, 30.0, 100.0, 20.0, tb)
    for r in (los, lin):
        assert np.isnan(r.x_m) and np.isnan(r.y_m)
        assert r.status == ix.PARALLEL
        assert "parallel" in ix.status_reason(int(r.status))


def test_collinear_lines_are_parallel():
    los, lin = both_forms(0.0, 0.0, 0.0, 100.0, 0.0, 180.0)  # facing each other on one line
    assert los.status == lin.status == ix.PARALLEL


def test_behind_flags():
    # A at (0,0), B at (100,0); lines through (50, 50) unless an observer looks away
    cases = {
        (45.0, 135.0): ix.OK,
        (45.0 + 180.0, 135.0): ix.BEHIND_A,
        (45.0, 135.0 + 180.0): ix.BEHIND_B,
        (45.0 + 180.0, 135.0 + 180.0): ix.BEHIND_A | ix.BEHIND_B,
    }
    for (ta, tb), expected in cases.items():
        los, lin = both_forms(0.0, 0.0, ta, 100.0, 0.0, tb)
        np.testing.assert_allclose([los.x_m, los.y_m], [50.0, 50.0], atol=1e-9)
        assert los.status == lin.status == expected
    assert ix.status_reason(ix.OK) == "ok"
    assert ix.status_reason(ix.BEHIND_B) == "behind observer B"
    assert ix.status_reason(ix.BEHIND_A | ix.BEHIND_B) == "behind observer A, behind observer B"


def test_appendix_a_scenario_5_as_printed_is_behind_b():
    """theta_B = 0 printed for B at (300, 200) looking at (200, 200): the target is behind B."""
    r = ix.intersect_2d_law_of_sines(300.0, 373.2051, -120.0, 300.0, 200.0, 0.0)
    assert r.status == ix.BEHIND_B
    r = ix.intersect_2d_law_of_sines(300.0, 373.2051, -120.0, 300.0, 200.0, 180.0)
    assert r.status == ix.OK


def test_2d_batched_shapes(rng):
    shape = (5, 7)
    xa, ya, xb, yb = (rng.uniform(-100, 100, shape) for _ in range(4))
    ta, tb = rng.uniform(-180, 180, shape), rng.uniform(-180, 180, shape)
    los = ix.intersect_2d_law_of_sines(xa, ya, ta, xb, yb, tb)
    lin = ix.intersect_2d_linear(np.stack([xa, ya], -1), unit(ta), np.stack([xb, yb], -1), unit(tb))
    for r in (los, lin):
        for f in r:
            assert np.shape(f) == shape
    assert los.status.dtype == np.uint8
    one = ix.intersect_2d_law_of_sines(xa[2, 3], ya[2, 3], ta[2, 3], xb[2, 3], yb[2, 3], tb[2, 3])
    np.testing.assert_allclose([one.x_m, one.y_m], [los.x_m[2, 3], los.y_m[2, 3]])
    # scalar broadcast against arrays
    r = ix.intersect_2d_law_of_sines(0.0, 0.0, np.array([40.0, 45.0, 50.0]), 100.0, 0.0, 135.0)
    assert r.x_m.shape == (3,)


def test_linear_ranges_scale_with_direction_length():
    r = ix.intersect_2d_linear([0.0, 0.0], [2.0, 2.0], [100.0, 0.0], [-1.0, 1.0])
    np.testing.assert_allclose([r.x_m, r.y_m, r.range_a_m, r.range_b_m], [50, 50, 25, 50])


def test_bearings_2d_compass_convention():
    # A at the origin looking north-east (45), B 100 m east looking north-west (315)
    r = ix.intersect_bearings_2d([0.0, 0.0], 45.0, [100.0, 0.0], 315.0)
    np.testing.assert_allclose([r.x_m, r.y_m], [50.0, 50.0], atol=1e-12)
    np.testing.assert_allclose([r.range_a_m, r.range_b_m], [np.sqrt(5000)] * 2)
    assert r.status == ix.OK


# ----------------------------------------------------------------------------- 3-D


def skew_midpoint(a1, u1, a2, u2):
    """Independent closed form: midpoint of the common perpendicular of two lines."""
    w = a1 - a2
    b, d, e = u1 @ u2, u1 @ w, u2 @ w
    den = 1.0 - b * b
    s, t = (b * e - d) / den, (e - b * d) / den
    return 0.5 * ((a1 + s * u1) + (a2 + t * u2))


@given(st.integers(2, 6), st.integers(0, 2**32 - 1))
def test_ls_recovers_exact_intersection(k, seed):
    rng = np.random.default_rng(seed)
    target = rng.uniform(-500, 500, 3)
    obs = target + rng.uniform(-800, 800, (k, 3))
    assume(np.all(np.linalg.norm(obs - target, axis=1) > 10.0))
    dirs = (target - obs) * rng.uniform(0.1, 10.0, (k, 1))  # any length (Eq. 2-17 normalises)
    u = dirs / np.linalg.norm(dirs, axis=1, keepdims=True)
    assume(np.linalg.norm(np.cross(u[0], u[1])) > 0.05)
    r = ix.intersect_ls(obs, dirs)
    np.testing.assert_allclose(r.point_m, target, atol=1e-8)
    np.testing.assert_allclose(r.distance_m, 0.0, atol=1e-8)
    np.testing.assert_allclose(r.range_m, np.linalg.norm(target - obs, axis=1), atol=1e-8)
    assert np.isfinite(r.condition) and r.condition >= 1.0


def test_ls_two_skew_lines_match_closed_form(rng):
    for _ in range(20):
        a = rng.uniform(-100, 100, (2, 3))
        u = rng.normal(size=(2, 3))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        r = ix.intersect_ls(a, u)
        np.testing.assert_allclose(r.point_m, skew_midpoint(a[0], u[0], a[1], u[1]), atol=1e-9)
        np.testing.assert_allclose(r.distance_m[0], r.distance_m[1], rtol=1e-9, atol=1e-12)


def test_ls_distances_and_ranges_by_definition(rng):
    a = rng.uniform(-100, 100, (4, 3))
    n = rng.normal(size=(4, 3))
    r = ix.intersect_ls(a, n)
    u = n / np.linalg.norm(n, axis=1, keepdims=True)
    d = r.point_m - a
    np.testing.assert_allclose(r.distance_m, np.linalg.norm(np.cross(d, u), axis=1), atol=1e-9)
    np.testing.assert_allclose(r.range_m, np.einsum("ki,ki->k", d, u), atol=1e-9)


def test_ls_is_the_minimiser(rng):
    a = rng.uniform(-100, 100, (3, 3))
    n = rng.normal(size=(3, 3))
    w = np.array([1.0, 2.0, 0.5])
    r = ix.intersect_ls(a, n, w)
    u = n / np.linalg.norm(n, axis=1, keepdims=True)

    def cost(p):
        d = p - a
        return np.sum(w * np.linalg.norm(np.cross(d, u), axis=1) ** 2)

    c0 = cost(r.point_m)
    for step in rng.normal(size=(50, 3)):
        assert cost(r.point_m + 0.01 * step) > c0


def test_ls_weights():
    # three lines that do not meet: x-axis, y-axis lifted to z = 1, and a vertical line at (2,2)
    a = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [2.0, 2.0, 0.0]])
    n = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    plain = ix.intersect_ls(a, n)
    np.testing.assert_allclose(ix.intersect_ls(a, n, [3.0, 3.0, 3.0]).point_m, plain.point_m)
    heavy = ix.intersect_ls(a, n, [1.0, 1.0, 1e6])
    assert heavy.distance_m[2] < 1e-5 < plain.distance_m[2]
    # weight 0 drops a line
    np.testing.assert_allclose(
        ix.intersect_ls(a, n, [1.0, 1.0, 0.0]).point_m, ix.intersect_ls(a[:2], n[:2]).point_m
    )


def test_ls_condition_number():
    # perpendicular lines: R = diag(-1, -1, -2) (Eq. 2-25) -> condition number 2
    r = ix.intersect_ls([[0.0, 0, 0], [0, 0, 0]], [[1.0, 0, 0], [0, 1.0, 0]])
    np.testing.assert_allclose(r.condition, 2.0)
    # parallel lines: R is singular; the pseudo-inverse still returns a finite point
    par = ix.intersect_ls([[0.0, 0, 0], [0, 1.0, 0]], [[1.0, 0, 0], [1.0, 0, 0]])
    assert par.condition > 1e12
    assert np.all(np.isfinite(par.point_m))
    np.testing.assert_allclose(par.distance_m, [0.5, 0.5], atol=1e-9)


def test_ls_batched_shapes_and_equivalence(rng):
    e, k = 6, 3
    a = rng.uniform(-50, 50, (e, k, 3))
    n = rng.normal(size=(e, k, 3))
    w = rng.uniform(0.5, 2.0, (e, k))
    r = ix.intersect_ls(a, n, w)
    assert r.point_m.shape == (e, 3)
    assert r.condition.shape == (e,)
    assert r.distance_m.shape == (e, k)
    assert r.range_m.shape == (e, k)
    for i in range(e):
        one = ix.intersect_ls(a[i], n[i], w[i])
        assert one.point_m.shape == (3,) and one.distance_m.shape == (k,)
        assert np.ndim(one.condition) == 0
        np.testing.assert_allclose(one.point_m, r.point_m[i], atol=1e-9)
        np.testing.assert_allclose(one.distance_m, r.distance_m[i], atol=1e-9)
    # one weight vector for every epoch broadcasts
    r2 = ix.intersect_ls(a, n, w[0])
    np.testing.assert_allclose(r2.point_m[0], r.point_m[0], atol=1e-9)


@pytest.mark.parametrize(
    "points, dirs",
    [
        (np.zeros((1, 3)), np.ones((1, 3))),  # one line
        (np.zeros((2, 2)), np.ones((2, 2))),  # 2-D
        (np.zeros((2, 3)), np.ones((3, 3))),  # mismatch
    ],
)
def test_ls_rejects_bad_shapes(points, dirs):
    with pytest.raises(ValueError, match="must both be"):
        ix.intersect_ls(points, dirs)
