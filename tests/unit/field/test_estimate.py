"""The estimate of a field session and the 95 % ellipse of the mean (sightline.field.estimate)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from sightline import uncertainty as unc
from sightline.field import estimate as est
from sightline.field.intersect import LineSet, solve_lines, solve_points
from sightline.settings.field import EstimateUncertainty

CHI2_95 = stats.chi2.ppf(0.95, 2)


def _lines(p_en, az_deg, epochs=1):
    """Constant horizontal lines of sight of K observers at ``epochs`` epochs."""
    k = len(p_en)
    p = np.zeros((epochs, k, 3))
    p[:, :, :2] = np.asarray(p_en, float)
    az = np.broadcast_to(np.asarray(az_deg, float), (epochs, k)).copy()
    ones = np.ones((epochs, k))
    return LineSet(p, az, 0 * ones, np.ones((epochs, k, 3)), ones, ones)


def test_ellipse95_axes_and_azimuth():
    a, b, az = est.ellipse95(np.diag([4.0, 1.0]))  # sigma east 2 m, north 1 m
    assert a == pytest.approx(2.0 * np.sqrt(CHI2_95)) and b == pytest.approx(np.sqrt(CHI2_95))
    assert az == pytest.approx(90.0)  # the major axis points east
    _, _, az_n = est.ellipse95(np.diag([1.0, 9.0]))
    assert az_n == pytest.approx(0.0) or az_n == pytest.approx(180.0)
    assert np.isnan(est.ellipse95(np.full((2, 2), np.nan))[0])


def test_batch_means_white_and_correlated():
    rng = np.random.default_rng(1)
    white = rng.normal(0, 1.0, (2000, 2))
    cov = est.batch_means_cov(white, 20)
    assert np.trace(cov) / 2 == pytest.approx(1.0 / 2000, rel=0.5)
    # a random walk-like (AR(1), phi = 0.99) series: the mean is far less certain than 1/E
    x = np.zeros((2000, 2))
    for i in range(1, 2000):
        x[i] = 0.99 * x[i - 1] + rng.normal(0, 1.0, 2)
    iid = np.trace(np.cov(x.T)) / 2000
    assert np.trace(est.batch_means_cov(x, 10)) > 5 * iid
    assert np.isnan(est.batch_means_cov(np.zeros((1, 2)), 10)).all()


def test_bias_jacobian_matches_the_analytic_2d_jacobian():
    p_en = [[0.0, -30.0], [30.0, 0.0]]
    az = [0.0, 270.0]
    lines = _lines(p_en, az, epochs=5)
    jac = est.bias_jacobian(lines, "2d", np.ones(5, bool))
    ana = unc.intersection_2d_jacobian(np.array(p_en[0]), az[0], np.array(p_en[1]), az[1])
    # columns (x_a, y_a, az_a, x_b, y_b, az_b): the same order as ours
    np.testing.assert_allclose(jac, ana, rtol=1e-5, atol=1e-6)
    # the 3-D least squares agrees for horizontal lines
    jac3 = est.bias_jacobian(lines, "ls3d", np.ones(5, bool))
    np.testing.assert_allclose(jac3, ana, rtol=1e-5, atol=1e-6)


def test_epoch_jacobian_per_epoch_matches_the_analytic_2d_jacobian():
    """One "epoch" per geometry (a plan's placements): each row is that geometry's Jacobian."""
    geoms = [
        ([[0.0, -30.0], [30.0, 0.0]], [0.0, 270.0]),
        ([[0.0, -80.0], [50.0, 50.0]], [0.0, 225.0]),
    ]
    p = np.zeros((2, 2, 3))
    p[:, :, :2] = [g[0] for g in geoms]
    az = np.array([g[1] for g in geoms])
    ones = np.ones((2, 2))
    jac = est.epoch_jacobian(LineSet(p, az, 0 * ones, np.ones((2, 2, 3)), ones, ones), "2d")
    for i, (pe, a) in enumerate(geoms):
        ana = unc.intersection_2d_jacobian(np.array(pe[0]), a[0], np.array(pe[1]), a[1])
        np.testing.assert_allclose(jac[i], ana, rtol=1e-5, atol=1e-6)


def test_mean_ellipse_batched_equals_one_at_a_time():
    rng = np.random.default_rng(7)
    jac = rng.normal(0, 30.0, (5, 2, 6))
    x = rng.normal(0, 0.3, (5, 2, 2))
    scatter = x @ np.swapaxes(x, -1, -2)
    batches = np.array([5, 10, 20, 5, 2])
    pos, head = rng.uniform(1, 4, (5, 2)), rng.uniform(0.5, 3, (5, 2))
    many = est.mean_ellipse(jac, scatter, batches, pos, head)
    for i in range(5):
        one = est.mean_ellipse(jac[i], scatter[i], batches[i], pos[i], head[i])
        np.testing.assert_allclose(many["cov"][i], one["cov"])
        for key in ("a_m", "b_m", "azimuth_deg", "dof"):
            np.testing.assert_equal(np.asarray(many[key][i]), np.asarray(one[key]))
    assert np.isnan(many["a_m"][4])  # 2 batches: no honest region
    # priors given once (K,) apply to every placement
    same = est.mean_ellipse(jac, scatter, batches, [2.9, 2.9], [1.5, 1.5])
    alone = est.mean_ellipse(jac[0], scatter[0], 5, [2.9, 2.9], [1.5, 1.5])
    assert same["a_m"][0] == pytest.approx(alone["a_m"])


def test_biases_are_not_divided_by_the_number_of_epochs():
    rng = np.random.default_rng(2)
    out = {}
    for epochs in (10, 1000):
        lines = _lines([[0.0, -100.0], [100.0, 0.0]], [0.0, 270.0], epochs)
        lines.az = lines.az + rng.normal(0, 0.5, lines.az.shape)
        sol = solve_lines(lines, "2d", 0.0)
        en = np.column_stack([sol["e_m"], sol["n_m"]])
        out[epochs] = est.mean_covariance(
            lines, "2d", np.ones(epochs, bool), en, [2.9, 2.9], [1.5, 1.5], EstimateUncertainty()
        )
    for part in ("position", "heading"):
        np.testing.assert_allclose(out[10][part], out[1000][part], rtol=0.02, atol=0.1)
    assert np.trace(out[1000]["scatter"]) < np.trace(out[10]["scatter"])
    # at 100 m a 1.5 deg heading error moves each line 2.6 m: about 3.7 m in all
    assert np.sqrt(np.trace(out[1000]["heading"])) == pytest.approx(
        100 * np.radians(1.5) * np.sqrt(2), rel=0.05
    )


def test_heading_prior_depends_on_calibration():
    cfg = EstimateUncertainty()
    calibrated = est.heading_sigmas_deg(["A", "B"], {"magnetometer": "sweep"}, cfg)
    assert calibrated == [cfg.heading_bias_sigma_deg] * 2
    assert est.heading_sigmas_deg(["A"], None, cfg) == [cfg.heading_bias_uncalibrated_sigma_deg]


def test_heading_prior_grows_with_the_magnetic_disturbance():
    cfg = EstimateUncertainty()
    base = cfg.heading_bias_sigma_deg
    assert est.heading_prior_deg(None, cfg) == base == est.heading_prior_deg(float("nan"), cfg)
    near_iron = est.heading_prior_deg(60.0, cfg)
    assert near_iron == pytest.approx(np.hypot(base, cfg.heading_bias_per_disturbance * 60.0))
    assert near_iron > est.heading_prior_deg(5.0, cfg) > base
    # without a magnetometer calibration the hard-iron prior stands as it is
    assert est.heading_prior_deg(60.0, cfg, calibrated=False) == (
        cfg.heading_bias_uncalibrated_sigma_deg
    )
    sig = est.heading_sigmas_deg(["A", "B"], {"magnetometer": "sweep"}, cfg, {"A": 60.0})
    assert sig == [near_iron, base]


def test_ellipse_covers_simulated_biases_95_percent():
    """Monte Carlo of the model itself: constant GPS and heading biases drawn from the priors
    plus correlated epoch noise; the truth is inside the 95 % ellipse ~95 % of the time."""
    rng = np.random.default_rng(3)
    truth_p = np.array([[0.0, -200.0], [150.0, 60.0], [-120.0, 90.0]])
    true_az = np.degrees(np.arctan2(-truth_p[:, 0], -truth_p[:, 1]))  # observer -> origin
    inside, trials, epochs = 0, 200, 60
    for _ in range(trials):
        bias_p = rng.normal(0, 2.9, (3, 2))
        bias_az = rng.normal(0, 1.5, 3)
        wander = np.cumsum(rng.normal(0, 0.05, (epochs, 3)), axis=0)  # correlated sway, deg
        p = np.zeros((epochs, 3, 3))
        p[:, :, :2] = truth_p + bias_p
        az = true_az + bias_az + wander
        ones = np.ones((epochs, 3))
        lines = LineSet(p, az, 0 * ones, np.ones((epochs, 3, 3)), ones, ones)
        sol = solve_lines(lines, "ls3d", 0.0)
        en = np.column_stack([sol["e_m"], sol["n_m"]])
        parts = est.mean_covariance(
            lines, "ls3d", np.ones(epochs, bool), en, [2.9] * 3, [1.5] * 3, EstimateUncertainty()
        )
        a, b, azm = est.ellipse95(parts["cov"], parts["dof"])
        inside += est.inside_ellipse(-en.mean(axis=0), a, b, azm)
    assert 0.90 <= inside / trials <= 0.99


def test_inside_and_scale():
    assert est.inside_ellipse([0.0, 2.9], 3.0, 1.0, 0.0)  # along the major axis (north)
    assert not est.inside_ellipse([1.1, 0.0], 3.0, 1.0, 0.0)
    assert est.ellipse_scale([2.0, 0.0], 4.0, 1.0, 90.0) == pytest.approx(0.5)


def _ar1(rng, trials, epochs, phi):
    """Stationary AR(1) series (trials, epochs, 2) of unit innovations."""
    from scipy.signal import lfilter

    e = rng.normal(0.0, 1.0, (trials, epochs, 2))
    e[:, 0] /= np.sqrt(1 - phi**2)  # start in the stationary distribution
    return lfilter([1.0], [1.0, -phi], e, axis=1)


def test_region_quantile_is_hotelling_and_tends_to_chi2():
    for k in (3, 5, 10, 20):
        hotelling = 2 * (k - 1) / (k - 2) * stats.f.ppf(0.95, 2, k - 2)
        assert est.region_quantile(k - 1) == pytest.approx(hotelling)
    assert est.region_quantile(float("inf")) == pytest.approx(CHI2_95)
    assert est.region_quantile(1e6) == pytest.approx(CHI2_95, rel=1e-4)
    q = [est.region_quantile(d) for d in (2, 4, 9, 19, 100)]
    assert all(a > b for a, b in zip(q, q[1:], strict=False)) and q[-1] > CHI2_95
    assert est.region_quantile(9) / CHI2_95 == pytest.approx(10.04 / 5.99, rel=1e-3)  # k = 10
    assert np.isnan(est.region_quantile(1.0)) and np.isnan(est.region_quantile(float("nan")))


def test_effective_dof_limits():
    s = np.diag([1.0, 0.3])
    assert est.effective_dof(s, s, 10) == pytest.approx(9.0)  # no known part: k - 1
    assert est.effective_dof(np.zeros((2, 2)), s, 10) == float("inf")  # no scatter
    assert 9.0 < est.effective_dof(s, s + np.eye(2), 10) < 100.0
    assert np.isnan(est.effective_dof(s, s, 2))
    # the ellipse grows by sqrt(q(nu) / chi2) over the known-covariance one
    a_known, _, _ = est.ellipse95(s)
    a_est, _, _ = est.ellipse95(s, 4.0)
    assert a_est / a_known == pytest.approx(np.sqrt(est.region_quantile(4.0) / CHI2_95))


def test_choose_batches_merges_correlated_batch_means_only():
    rng = np.random.default_rng(11)
    white = _ar1(rng, 200, 140, 0.0)
    ks = np.array([est.choose_batches(x, 20, 5, 0.10) for x in white])
    assert set(ks) <= {20, 10, 5}
    # independent epochs: two one-sided 10 % tests per stage; most keep all 20 batches
    assert np.mean(ks == 20) > 0.7
    slow = _ar1(rng, 200, 140, 0.97)  # correlation time ~65 epochs: batches of 7 see nothing
    assert np.mean([est.choose_batches(x, 20, 5, 0.10) == 5 for x in slow]) > 0.85
    assert est.choose_batches(white[0][:5], 20, 5, 0.10) == 5  # under 6 epochs: each a batch
    cov, k = est.scatter_of_mean(white[0][:2], 20, 5, 0.10)
    assert k == 0 and np.isnan(cov).all()


def test_small_sample_region_covers_95_percent_with_few_batches():
    """Correlated (AR(1)) epochs, 5 long batches: the chi2 ellipse of the batch-means
    covariance under-covers; the Hotelling one covers 95 %."""
    rng = np.random.default_rng(12)
    hot = chi = 0
    series = _ar1(rng, 3000, 300, 0.5)  # batches of 60 epochs, correlation time 3 epochs
    for x in series:
        cov, k = est.scatter_of_mean(x, 5, 5, 0.10)
        m = x.mean(axis=0)
        d2 = m @ np.linalg.solve(cov, m)
        hot += d2 <= est.region_quantile(k - 1)
        chi += d2 <= CHI2_95
    assert 0.935 <= hot / len(series) <= 0.965
    assert chi / len(series) < 0.85


def test_effective_dof_region_with_priors_covers_95_percent():
    """Scatter from 5 batch means plus a known bias of comparable size and another shape:
    the effective-dof ellipse covers 95 % (chi2 would not; Hotelling on all would over-cover)."""
    rng = np.random.default_rng(13)
    sig, prior, k, trials = np.diag([1.0, 0.3]), np.diag([0.3, 1.0]), 5, 4000
    inside = {"nu": 0, "chi2": 0}
    all_means = rng.multivariate_normal([0, 0], sig * k, (trials, k))  # cov of the mean: sig
    all_bias = rng.multivariate_normal([0, 0], prior, trials)
    for means, bias in zip(all_means, all_bias, strict=True):
        m = means.mean(axis=0) + bias
        s = np.cov(means.T) / k
        d2 = m @ np.linalg.solve(s + prior, m)
        inside["nu"] += d2 <= est.region_quantile(est.effective_dof(s, s + prior, k))
        inside["chi2"] += d2 <= CHI2_95
    assert 0.935 <= inside["nu"] / trials <= 0.965
    assert inside["chi2"] / trials < 0.92


def test_batch_rule_and_correction_on_correlated_epochs():
    """The whole scatter rule (20 batches down to 5) on 14 s of 10 Hz epochs with a 2 s
    correlation time: far closer to 95 % than 10 fixed batches with chi2."""
    rng = np.random.default_rng(14)
    series = _ar1(rng, 1000, 140, 0.9)
    ours = old = 0
    for x in series:
        m = x.mean(axis=0)
        cov, k = est.scatter_of_mean(x, 20, 5, 0.10)
        ours += m @ np.linalg.solve(cov, m) <= est.region_quantile(k - 1)
        fixed = est.batch_means_cov(x, 10)
        old += m @ np.linalg.solve(fixed, m) <= CHI2_95
    assert ours / len(series) > 0.85 and old / len(series) < 0.75


def test_a_shared_heading_offset_turns_every_line_alike():
    # two observers 100 m south and east of the target: a common turn of both azimuths by d
    # moves the solution by sum_k J_h,k d, which an independent offset per observer does not
    p = np.array([[[0.0, -100.0, 0.0], [100.0, 0.0, 0.0]]])
    az = np.array([[0.0, 270.0]])
    ones = np.ones((1, 2))
    lines = LineSet(p, az, 0 * ones, np.ones((1, 2, 3)), ones, ones)
    jac = est.epoch_jacobian(lines, "2d")
    d = 0.5  # deg
    turned = LineSet(p, az + d, 0 * ones, np.ones((1, 2, 3)), ones, ones)
    moved = solve_points(turned, "2d")[0] - solve_points(lines, "2d")[0]
    _, head = est.bias_covariances(jac, [0.0, 0.0], [0.0, 0.0], common_heading_sigma_deg=d)
    turn = jac[0, :, [2, 5]].sum(axis=0) * np.radians(d)
    assert np.allclose(turn, moved, rtol=0.02)  # first order in d
    assert np.allclose(head[0], np.outer(turn, turn), rtol=1e-9)
    _, independent = est.bias_covariances(jac, [0.0, 0.0], [d, d])
    # both lines turned alike move the crossing along the circle through the observers:
    # the shared offset has its own covariance, not that of two independent ones
    assert not np.allclose(head[0], independent[0], rtol=0.05)
    _, none = est.bias_covariances(jac, [0.0, 0.0], [0.0, 0.0])
    assert np.allclose(none, 0.0)
