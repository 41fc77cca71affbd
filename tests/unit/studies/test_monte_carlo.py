"""Tests of the Monte Carlo engines (sightline.studies): kernels against the reference code,
determinism, the report's 2-D static result, and the shapes of every study's output."""

from __future__ import annotations

import numpy as np
import polars as pl
import pytest
import yaml
from support import REPO_ROOT

from sightline import uncertainty as U
from sightline.intersect import intersect_bearings_2d, intersect_ls
from sightline.settings.studies import Layout, Studies
from sightline.studies import blocks, common, efficiency, kernels, mc2d, mc3d, moments

ROOT = REPO_ROOT
CONFIG = Studies.from_mapping(
    yaml.safe_load((ROOT / "config" / "config.yaml").read_text())["studies"], "studies"
)
PAPER = yaml.safe_load((ROOT / "data" / "paper_values.yaml").read_text())

# the compiled kernels are built once per worker: keep their users on one worker
pytestmark = pytest.mark.xdist_group("studies_numba")


def small(name: str, iterations: int = 2000, **changes):
    """The configured section ``studies.<name>`` with fewer draws and ``changes``."""
    full = getattr(CONFIG, name)
    return type(full).from_mapping({**full.to_dict(), "iterations": iterations, **changes}, name)


# --------------------------------------------------------------------------------------------
# kernels
# --------------------------------------------------------------------------------------------


def test_grid_is_inclusive():
    np.testing.assert_allclose(common.grid(0, 10, 0.1)[[0, 1, -1]], [0.0, 0.1, 10.0])
    assert len(common.grid(100, 900, 20)) == 41
    with pytest.raises(ValueError):
        common.grid(5, 1, 1)


def test_two_line_kernels_match_the_intersect_module():
    rng = np.random.default_rng(1)
    pa, pb = rng.normal(0, 50, (500, 2)), rng.normal(0, 50, (500, 2))
    aa, ab = rng.uniform(0, 360, 500), rng.uniform(0, 360, 500)
    p, ra, rb, par = common.intersect_two_2d(
        pa, common.unit_2d(np.radians(aa)), pb, common.unit_2d(np.radians(ab))
    )
    ref = intersect_bearings_2d(pa, aa, pb, ab)
    np.testing.assert_allclose(p[:, 0], ref.x_m, rtol=1e-9, atol=1e-7)
    np.testing.assert_allclose(ra, ref.range_a_m, rtol=1e-9, atol=1e-7)
    a3 = rng.normal(0, 50, (500, 2, 3))
    u3 = rng.normal(0, 1, (500, 2, 3))
    u3 /= np.linalg.norm(u3, axis=-1, keepdims=True)
    w = rng.uniform(0.1, 2, (500, 2))
    p3, r3, _ = common.ls_point(a3, u3, w)
    ref3 = intersect_ls(a3, u3, w)
    np.testing.assert_allclose(p3, ref3.point_m, rtol=1e-7, atol=1e-6)
    np.testing.assert_allclose(r3, ref3.range_m, rtol=1e-7, atol=1e-6)


@pytest.mark.parametrize("dims,k", [(2, 3), (3, 3)])
def test_k_line_ls_and_weighted_kernel_match_reference(dims, k):
    rng = np.random.default_rng(2)
    a = rng.normal(0, 100, (300, k, dims))
    u = rng.normal(0, 1, (300, k, dims))
    u /= np.linalg.norm(u, axis=-1, keepdims=True)
    p0, _, p1, r1, _ = common.weighted_ls_point(a, u, 0.02, np.array([1.0, 2.0, 3.0]))
    pad = (
        (lambda x: np.concatenate([x, np.zeros(x.shape[:-1] + (1,))], axis=-1))
        if dims == 2
        else (lambda x: x)
    )
    ref0 = intersect_ls(pad(a), pad(u))
    ref1 = U.weighted_ls(pad(a), pad(u), 0.02, np.array([1.0, 2.0, 3.0]))
    np.testing.assert_allclose(p0, ref0.point_m[:, :dims], rtol=1e-7, atol=1e-6)
    np.testing.assert_allclose(p1, ref1.point_m[:, :dims], rtol=1e-7, atol=1e-6)
    np.testing.assert_allclose(r1, ref1.range_m, rtol=1e-7, atol=1e-6)


def test_gaussian_mean_norm():
    assert common.gaussian_mean_norm(4.0 * np.eye(2)) == pytest.approx(
        2 * np.sqrt(np.pi / 2), rel=1e-9
    )
    assert common.gaussian_mean_norm(np.diag([9.0, 0.0])) == pytest.approx(
        3 * np.sqrt(2 / np.pi), rel=1e-4
    )
    assert common.gaussian_mean_norm(np.eye(3)) == pytest.approx(2 * np.sqrt(2 / np.pi), rel=1e-4)
    rng = np.random.default_rng(20240601)
    cov = np.array([[4.0, 1.0, 0.5], [1.0, 2.0, 0.0], [0.5, 0.0, 1.0]])
    x = rng.multivariate_normal(np.zeros(3), cov, 400_000)
    assert common.gaussian_mean_norm(cov) == pytest.approx(
        np.mean(np.linalg.norm(x, axis=1)), rel=0.005
    )
    with pytest.raises(ValueError):
        common.gaussian_mean_norm(np.eye(4))


def _check_block(counts, sums, hist_ext, err, n_behind, r_ref):
    """Kernel sums / histogram of one block against the numpy definitions and radial_stats."""
    hist, ext = hist_ext
    n_ref, sums_ref = moments.moment_sums(err)
    np.testing.assert_array_equal(counts[:, 0], n_ref)
    np.testing.assert_array_equal(counts[:, 1], n_behind)
    np.testing.assert_allclose(sums, sums_ref, rtol=1e-9, atol=1e-9)
    hist_ref, ext_ref = moments.radial_histogram(np.linalg.norm(err, axis=-1), r_ref)
    # the kernel's errors differ from numpy's in the last bits: a draw on a bin edge may move
    assert np.abs(hist.astype(np.int64) - hist_ref).sum() <= 2
    np.testing.assert_allclose(ext, ext_ref, rtol=1e-12)
    ref = common.radial_stats(err)
    got = moments.stats_from_sums(counts[:, 0], sums, err.shape[-1])
    for key, val in got.items():
        np.testing.assert_allclose(val, ref[key], rtol=1e-9, atol=1e-11, err_msg=key)
    q = moments.hist_quantiles(hist, ext, r_ref, (0.5, 0.95))
    # quantiles from the histogram: within a bin (0.25 %) of the sample quantiles
    np.testing.assert_allclose(q[0], ref["median_radial_m"], rtol=2.5e-3)
    np.testing.assert_allclose(q[1], ref["cep95_m"], rtol=2.5e-3)


def test_compiled_2d_kernel_matches_numpy_reference():
    z = blocks.block_normals(3, 0, 3000, 6)
    target = np.array([200.0, 200.0])
    pa, ha, pb, hb = mc2d.angle_sweep_geometry(target, 270.0, np.array([20.0, 90.0, 155.0]), 25.0)
    sp, sh = np.array([2.5, 2.5, 0.0]), np.array([1.0, 0.0, 1.0])
    pairs = common.Pairs2D(pa, ha, pb, hb, sp, sh)
    err, n_behind, n_par = mc2d.simulate_pair_2d(pairs, z, target)
    r_ref = np.array([3.0, 3.0, 0.5])
    hist_ext = kernels.new_histogram(3)
    counts, sums = kernels.pair2d_sums(pairs, z, target, r_ref, *hist_ext)
    _check_block(counts, sums, hist_ext, err, n_behind, r_ref)
    assert n_behind[0] > 0  # 25 m, 20 deg: some solutions fall behind an observer


def test_compiled_3d_kernel_matches_numpy_reference():
    z = blocks.block_normals(4, 0, 3000, 10)
    pa, pb = mc3d.moving_geometry(
        np.array([200.0, 200.0, 0.0]), 270.0, 50.0, np.array([25.0, 90.0])
    )
    sig = np.array([[2.5, 2.5, 5.0, 1.0, 1.0], [0.0, 0.0, 0.0, 3.0, 2.0]])
    truth = np.tile([200.0, 200.0, 0.0], (2, 1))
    err, n_behind, _ = mc3d.simulate_pair_3d(pa, pb, sig, sig[::-1].copy(), z, truth)
    r_ref = np.array([5.0, 2.0])
    hist_ext = kernels.new_histogram(2)
    counts, sums = kernels.pair3d_sums(
        pa, pb, (sig, sig[::-1].copy()), z, truth, (r_ref, *hist_ext)
    )
    _check_block(counts, sums, hist_ext, err, n_behind, r_ref)


@pytest.mark.parametrize("dim", [2, 3])
def test_error_kernel_and_stats_from_sums_match_the_whole_cloud(dim):
    """Offset, skewed, correlated clouds with excluded (NaN) rows, summed in two blocks."""
    rng = np.random.default_rng(7)
    x = rng.standard_normal((3, 4000, dim)) * [3.0, 0.5, 2.0][:dim]
    x[..., 0] += 0.4 * x[..., 1] + 0.05 * x[..., 0] ** 2 + 1.5  # correlated, skewed, offset
    x[1, ::7] = np.nan
    r_ref = np.array([3.0, 1.0, 1e-4])
    hist, ext = kernels.new_histogram(3)
    n1, s1 = kernels.error_sums(x[:, :2500], r_ref, hist, ext)
    n2, s2 = kernels.error_sums(x[:, 2500:], r_ref, hist, ext)
    n_ref, sums_ref = moments.moment_sums(x)
    np.testing.assert_array_equal(n1 + n2, n_ref)
    np.testing.assert_allclose(s1 + s2, sums_ref, rtol=1e-9)
    ref = common.radial_stats(x)
    got = moments.stats_from_sums(n1 + n2, s1 + s2, dim)
    for key, val in got.items():
        np.testing.assert_allclose(val, ref[key], rtol=1e-9, err_msg=key)
    hist_ref, _ = moments.radial_histogram(np.linalg.norm(x, axis=-1), r_ref)
    np.testing.assert_array_equal(hist, hist_ref)
    assert hist[2, -1] == n_ref[2]  # r_ref far too small: every draw in the overflow bin
    q = moments.hist_quantiles(hist, ext, r_ref, (0.5,))[0]
    np.testing.assert_allclose(q[:2], ref["median_radial_m"][:2], rtol=2.5e-3)
    assert ext[2, 0] <= q[2] <= ext[2, 1]  # outside the bins: between the exact extremes


def test_histogram_quantiles_resolution_and_edges():
    rng = np.random.default_rng(11)
    r = np.abs(rng.standard_normal((2, 200_000))) * np.array([[2.0], [3.0]]) + 0.1
    for r_ref in (np.array([1.0, 3.0]), np.array([20.0, 0.2])):
        hist, ext = moments.radial_histogram(r, r_ref)
        q = moments.hist_quantiles(hist, ext, r_ref, (0.5, 0.95))
        exact = np.quantile(r, [0.5, 0.95], axis=-1)
        assert np.max(np.abs(q / exact - 1)) < 1e-3
    empty, ext = moments.radial_histogram(np.full((1, 5), np.nan), np.ones(1))
    assert np.isnan(moments.hist_quantiles(empty, ext, np.ones(1), (0.5,))).all()
    assert moments.HIST_EDGES[0] == moments.HIST_LO and moments.HIST_EDGES[-1] >= moments.HIST_HI


def test_pair_sums():
    rng = np.random.default_rng(3)
    a, b = rng.uniform(0, 5, (2, 3, 500))
    a[0, ::5] = np.nan
    n, s = kernels.pair_sums(a, b)
    ok = np.isfinite(a) & np.isfinite(b)
    d = np.where(ok, a - b, 0.0)
    aa = np.where(ok, a, 0.0)
    np.testing.assert_array_equal(n, ok.sum(axis=-1))
    ref = np.stack([d.sum(-1), (d * d).sum(-1), aa.sum(-1), (aa * aa).sum(-1), (d * aa).sum(-1)])
    np.testing.assert_allclose(s, ref.T, rtol=1e-12)


def test_std_se_covers_the_truth():
    x = np.random.default_rng(5).standard_normal((400, 2000)) * 3.0
    s, se = common.std_se(x)
    cover = np.mean(np.abs(s - 3.0) <= 1.96 * se)
    assert 0.9 <= cover <= 0.99


# --------------------------------------------------------------------------------------------
# 5.1 (2-D)
# --------------------------------------------------------------------------------------------


def test_static_2d_full_size_agrees_with_the_report():
    """Section 5.1.1 at the configured size and seed: the report's sigmas lie in the 95% "
    "interval."""
    df, samples = mc2d.mc2d_static(CONFIG.mc2d_static)
    row = df.filter(pl.col("variant") == "static").row(0, named=True)
    for key in ("sigma_x_m", "sigma_y_m", "sigma_m"):
        paper = PAPER["mc_2d_static"]["result"][key]
        assert abs(row[key] - paper) <= 1.96 * row[key.replace("_m", "_se_m")], key
    assert samples["static"].shape == (CONFIG.mc2d_static.iterations, 2)
    ks = dict(zip(df["variant"], df["ks_rayleigh"], strict=True))
    assert ks["zero_orientation_90deg"] < 0.01 < ks["static"]


def test_static_2d_is_deterministic_per_seed():
    a, _ = mc2d.mc2d_static(small("mc2d_static"))
    b, _ = mc2d.mc2d_static(small("mc2d_static"))
    c, _ = mc2d.mc2d_static(small("mc2d_static", seed=1))
    assert a.equals(b)
    assert not a.equals(c)


def test_distance_study_bias_and_shapes():
    p = small("mc2d_distance", 1500, distance_step_m=400.0)
    runs, bias = mc2d.mc2d_distance(p)
    assert runs.height == 12 * 3 and set(runs["run"]) == set(range(1, 13))
    b0 = bias.filter(pl.col("sigma_heading_deg") == 0.0)
    assert b0["bias_m"].max() - b0["bias_m"].min() < 1e-9  # position error: a constant bias
    b1 = bias.filter(pl.col("sigma_heading_deg") == 1.0).sort("distance_m")
    assert b1["bias_m"][0] > b1["bias_m"][-1] > 0
    assert set(bias["sigma_heading_deg"]) == {0.0, 1.0, 1.2, 1.5, 2.0}


def test_angle_sweep_and_covariance_mapping():
    p = small("angle_sweep_2d", 3000, angle_step_deg=35.0, distance_step_m=150.0)
    df = mc2d.angle_sweep_2d(p)
    angles, dists = common.grid(20, 160, 35), common.grid(25, 350, 150)
    assert df.height == 3 * len(angles) * len(dists)
    assert set(df["variant"]) == set(mc2d.VARIANTS_2D)
    both = df.filter((pl.col("variant") == "both") & (pl.col("distance_m") == 175.0)).sort(
        "mean_radial_m"
    )
    assert both["angle_deg"][0] == 90.0
    cm = mc2d.covariance_mapping_2d(df, [25.0])
    assert cm.columns[:6] == [
        "distance_m",
        "angle_deg",
        "sigma_mc_m",
        "sigma_mc_se_m",
        "sigma_predicted_m",
        "diff_m",
    ]
    assert cm.filter(pl.col("distance_m") == 25.0)["in_paper_range"].to_list() == [False] * len(
        angles
    )
    inr = cm.filter(pl.col("in_paper_range") & pl.col("angle_deg").is_between(40, 140))
    assert inr["rel_diff"].abs().max() < 0.06


# --------------------------------------------------------------------------------------------
# 5.2 (3-D)
# --------------------------------------------------------------------------------------------


def test_static_3d_truth_points_and_prediction():
    df, samples = mc3d.mc3d_static(small("mc3d_static", 4000))
    np.testing.assert_allclose(
        df.filter(pl.col("scenario") == "2").select("truth_x_m", "truth_y_m").row(0),
        [100.0, 165.8846],
        atol=1e-3,
    )
    np.testing.assert_allclose(
        df.filter(pl.col("scenario") == "4")["truth_z_m"][0], 10.0, atol=1e-9
    )
    np.testing.assert_allclose(df["rms_y_m"], df["sigma_y_predicted_m"], rtol=0.1)
    assert samples["1"].shape == (4000, 3)


def test_noise_sweep_physics():
    df = mc3d.mc3d_noise_sweep(small("mc3d_noise_sweep", 3000, level_step=2.5))
    assert df.height == 4 * 5
    zero = df.filter(pl.col("level") == 0.0)
    assert zero.select("rms_x_m", "rms_y_m", "rms_z_m").to_numpy().max() < 1e-9
    zs = df.filter(pl.col("sweep") == "z_position_m").sort("level")
    slope = np.polyfit(zs["level"], zs["rms_z_m"], 1)[0]
    assert slope == pytest.approx(0.5, rel=0.05)  # the LS point takes the midpoint in z
    assert zs["rms_x_m"].max() < 1e-9
    with pytest.raises(ValueError, match="unknown sweep"):
        mc3d.mc3d_noise_sweep(small("mc3d_noise_sweep", 100, sweeps=["roll_deg"]))


def test_moving_observers_and_3d_mapping():
    p = small("mc3d_moving", 3000, angle_step_deg=35.0, radius_step_m=300.0)
    df = mc3d.mc3d_moving(p)
    assert df.height == 3 * 5 * 2
    loc = df.filter(pl.col("variant") == "location_only").sort("angle_deg")
    a = loc.filter(pl.col("radius_m") == 50.0)["mean_radial_m"].to_numpy()
    b = loc.filter(pl.col("radius_m") == 350.0)["mean_radial_m"].to_numpy()
    np.testing.assert_allclose(a, b, rtol=0.02)
    st, _ = mc3d.mc3d_static(small("mc3d_static", 2000))
    cm3 = mc3d.covariance_mapping_3d(st, df)
    assert set(cm3["study"]) == {"mc3d_static", "mc3d_moving"}
    assert cm3["rel_diff"].abs().max() < 0.1


# --------------------------------------------------------------------------------------------
# efficiency
# --------------------------------------------------------------------------------------------


def test_efficiency_weighted_reaches_bound():
    p = small("efficiency", 5000, angles_deg=[45.0, 90.0])
    df = efficiency.efficiency(p)
    assert df.height == 2 * len(p.layouts)
    assert (df["rmse_weighted_m"] <= df["rmse_unweighted_m"] + 1e-12).all()
    assert (df["ratio_weighted"] - 1).abs().max() < 0.05
    two = df.filter(pl.col("layout") == "2d_two_equal")
    np.testing.assert_allclose(two["rmse_weighted_m"], two["rmse_unweighted_m"])
    assert (df.filter(pl.col("n_observers") == 3)["ratio_unweighted"] > 1.05).all()


def test_efficiency_layout_mismatch_is_reported():
    bad = Layout.from_mapping(
        {
            "name": "bad",
            "dims": 2,
            "ranges_m": [1.0, 2.0],
            "bearing_factors": [0.0],
            "bearing_offsets_deg": [0.0, 0.0],
        }
    )
    with pytest.raises(ValueError, match="same length"):
        efficiency.layout_geometry(bad, 90.0, np.zeros(3))
