"""2-D Monte Carlo studies of report Section 5.1 and the 2-D covariance mapping (5.1.4).

Headings are the report's Chapter 5 convention, degrees clockwise from +y (= compass azimuth
in ENU, so no conversion is needed). Noise is added to each observer's true position (per axis)
and heading, as the report describes (Section 5.1.1, "Methods"); each draw is intersected with
the two-bearing linear solve (mathematically the report's law-of-sines form, Eq. 2-1..2-15).
Solutions behind an observer or from parallel lines are counted and excluded from statistics.

Each study is a chunk step and a gather step (:mod:`sightline.studies.blocks`): ``*_chunk(cfg,
blocks)`` draws the given blocks and returns their partial results as tables; ``*_gather(cfg,
tables)`` combines every chunk's tables into the study's result. ``mc2d_static(cfg)`` etc. run
both in this process.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np
import polars as pl
from numpy.typing import NDArray

from sightline.settings.studies import AngleSweep2d, Mc2dDistance, Mc2dStatic
from sightline.studies import blocks as B
from sightline.studies import moments as M
from sightline.studies.common import (
    Pairs2D,
    gaussian_mean_norm,
    grid,
    intersect_two_2d,
    ks_normal,
    ks_rayleigh,
    noisy_sincos,
    radial_stats,
    rayleigh_scale,
    unit_2d,
)
from sightline.uncertainty import crlb_bearing_2d, intersection_2d_covariance

#: Variants of the angle sweep (Figures 5-19, 5-20, 5-21).
VARIANTS_2D = ("both", "position_only", "orientation_only")

#: Chunk tables (sightline.studies.blocks): a study's partial results from some blocks.
Tables = Mapping[str, Sequence[pl.DataFrame]]


def pair_2d(pairs: Pairs2D, z: NDArray, target: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """Intersection errors of noisy two-observer draws, and which were excluded.

    Parameters
    ----------
    pairs : Pairs2D
        C configurations: true positions (C, 2) and headings (C,) of A and B, the noise
        standard deviations (C,).
    z : ndarray, shape (N, 6)
        Standard-normal draws: A's x, y, heading, B's x, y, heading.
    target : ndarray, shape (2,)
        True target, m.

    Returns
    -------
    err (C, N, 2), behind (C, N) bool, parallel (C, N) bool
        Error of each solution (NaN where excluded), solutions behind an observer, parallel
        lines.
    """
    pa, ha_deg, pb, hb_deg, sigma_pos_m, sigma_heading_deg = pairs
    sp = sigma_pos_m[:, None, None]
    qa = pa[:, None, :] + sp * z[None, :, 0:2]
    qb = pb[:, None, :] + sp * z[None, :, 3:5]
    ua = np.stack(noisy_sincos(ha_deg, sigma_heading_deg, z[:, 2]), axis=-1)
    ub = np.stack(noisy_sincos(hb_deg, sigma_heading_deg, z[:, 5]), axis=-1)
    p, ra, rb, parallel = intersect_two_2d(qa, ua, qb, ub)
    behind = ~parallel & ((ra < 0) | (rb < 0))
    err = p - target
    err[behind | parallel] = np.nan
    return err, behind, parallel


def simulate_pair_2d(
    pairs: Pairs2D, z: NDArray, target: NDArray
) -> tuple[NDArray, NDArray, NDArray]:
    """:func:`pair_2d` with the exclusions counted: ``err (C, N, 2), n_behind (C,),
    n_parallel (C,)``."""
    err, behind, parallel = pair_2d(pairs, z, target)
    return err, behind.sum(axis=-1), parallel.sum(axis=-1)


def _crlb_cols(target, pa, pb, sigma_pos_m, sigma_heading_deg) -> dict[str, NDArray]:
    obs = np.stack([pa, pb], axis=-2)
    sp2 = np.asarray(sigma_pos_m, float) ** 2
    crlb = crlb_bearing_2d(
        target, obs, np.radians(np.asarray(sigma_heading_deg, float))[..., None], sp2[..., None]
    )
    return {
        "crlb_rmse_m": crlb.rmse_m,
        "crlb_mean_radial_m": gaussian_mean_norm(crlb.cov_m2),
    }


def _predicted_cols(pa, ha, pb, hb, sigma_pos_m, sigma_heading_deg) -> dict[str, NDArray]:
    sp2 = np.asarray(sigma_pos_m, float) ** 2
    vh = np.radians(np.asarray(sigma_heading_deg, float)) ** 2
    cov = intersection_2d_covariance(pa, ha, pb, hb, sp2, sp2, vh, vh)
    return {
        "sigma_x_predicted_m": np.sqrt(cov[..., 0, 0]),
        "sigma_y_predicted_m": np.sqrt(cov[..., 1, 1]),
        "sigma_predicted_m": np.sqrt(cov[..., 0, 0] + cov[..., 1, 1]),
    }


def _with_excluded(df: pl.DataFrame) -> pl.DataFrame:
    """``df`` with ``n_excluded = n_behind + n_parallel`` (solutions left out) appended."""
    return df.with_columns((pl.col("n_behind") + pl.col("n_parallel")).alias("n_excluded"))


def _frame(cols: Mapping[str, Any]) -> pl.DataFrame:
    return pl.DataFrame({k: np.asarray(v).ravel() for k, v in cols.items()})


def _stat_cols(st: Mapping[str, NDArray]) -> dict[str, NDArray]:
    """Cloud statistics in table order: ``n`` first, then those of ``moments.stat_names(2)``."""
    return {"n": st["n"], **{k: st[k] for k in M.stat_names(2) if k not in M.COUNT_COLUMNS}}


def _n_blocks(cfg: Any) -> int:
    return B.n_blocks(int(cfg.iterations), int(cfg.block_draws))


def _draws(cfg: Any, blocks: range, n_inputs: int = 6):
    return B.blocks_of(int(cfg.seed), int(cfg.iterations), int(cfg.block_draws), n_inputs, blocks)


def sweep_chunk(
    cfg: Any, blocks: range, pairs: Pairs2D, target: NDArray, r_ref: NDArray
) -> dict[str, pl.DataFrame]:
    """Kernel sums (table ``sums``) and radial histograms (``hist``) of 2-D configurations."""
    hist, ext = kernels().new_histogram(len(r_ref))
    frames = []
    for b, z in _draws(cfg, blocks):
        counts, sums = kernels().pair2d_sums(pairs, z, target, r_ref, hist, ext)
        frames.append(M.sums_frame(b, counts, sums, 2))
    return {"sums": _concat(frames, M.empty_sums(2)), "hist": M.hist_frame(hist, ext)}


def kernels():
    """The compiled kernels (numba is imported when a study first needs them)."""
    from sightline.studies import kernels as k

    return k


def _concat(frames: list[pl.DataFrame], empty: pl.DataFrame) -> pl.DataFrame:
    return pl.concat(frames) if frames else empty


# --------------------------------------------------------------------------------------------
# 5.1.1 static scenario
# --------------------------------------------------------------------------------------------


class _Variant(NamedTuple):
    name: str
    pb: NDArray
    hb_deg: float
    sigma_heading_deg: float


def _static_variants(cfg: Mc2dStatic) -> list[_Variant]:
    """The static scenario and its zero-orientation-error / 90-degree variants."""
    return [
        _Variant(
            "static",
            np.asarray(cfg.observer_b_m, float),
            float(cfg.heading_b_deg),
            float(cfg.sigma_heading_deg),
        ),
        _Variant(
            "zero_orientation", np.asarray(cfg.observer_b_m, float), float(cfg.heading_b_deg), 0.0
        ),
        _Variant(
            "zero_orientation_90deg",
            np.asarray(cfg.observer_b_90deg_m, float),
            float(cfg.heading_b_90deg_deg),
            0.0,
        ),
    ]


def _static_pairs(cfg: Mc2dStatic) -> Pairs2D:
    v = _static_variants(cfg)
    pa = np.asarray(cfg.observer_a_m, float)
    return Pairs2D(
        np.tile(pa, (len(v), 1)),
        np.full(len(v), float(cfg.heading_a_deg)),
        np.stack([x.pb for x in v]),
        np.array([x.hb_deg for x in v]),
        np.full(len(v), float(cfg.sigma_position_m)),
        np.array([x.sigma_heading_deg for x in v]),
    )


def mc2d_static_chunk(cfg: Mc2dStatic, blocks: range) -> dict[str, pl.DataFrame]:
    """The raw errors of every variant in ``blocks`` (table ``samples``)."""
    pairs, target = _static_pairs(cfg), np.asarray(cfg.target_m, float)
    frames = []
    for b, z in _draws(cfg, blocks):
        frames.append(B.samples_frame(b, *pair_2d(pairs, z, target)))
    return {"samples": _concat(frames, B.empty_samples(2))}


def mc2d_static_gather(cfg: Mc2dStatic, tables: Tables) -> tuple[pl.DataFrame, dict[str, NDArray]]:
    """Section 5.1.1 from the chunks' raw errors (see :func:`mc2d_static`)."""
    variants = _static_variants(cfg)
    err_all, status = B.gather_samples(
        tables["samples"], _n_blocks(cfg), len(variants), 2, "mc2d_static"
    )
    target = np.asarray(cfg.target_m, float)
    pa = np.asarray(cfg.observer_a_m, float)
    ha, sp = float(cfg.heading_a_deg), float(cfg.sigma_position_m)
    rows, samples = [], {}
    for i, (name, pb, hb, sh) in enumerate(variants):
        e = err_all[i]
        st = {k: float(v[0]) for k, v in radial_stats(e[None]).items()}
        radial = np.linalg.norm(e, axis=-1)
        rows.append(
            {
                "variant": name,
                "observer_b_x_m": pb[0],
                "observer_b_y_m": pb[1],
                "heading_b_deg": hb,
                "sigma_position_m": sp,
                "sigma_heading_deg": sh,
                "n_total": int(e.shape[0]),
                "n_behind": int(np.sum(status[i] == B.BEHIND)),
                "n_parallel": int(np.sum(status[i] == B.PARALLEL)),
                **st,
                "n": int(st["n"]),
                **{k: float(v) for k, v in _predicted_cols(pa, ha, pb, hb, sp, sh).items()},
                **{k: float(v) for k, v in _crlb_cols(target, pa, pb, sp, sh).items()},
                "ks_normal_x": ks_normal(e[:, 0]),
                "ks_normal_y": ks_normal(e[:, 1]),
                "rayleigh_sigma_m": rayleigh_scale(radial),
                "ks_rayleigh": ks_rayleigh(radial),
            }
        )
        samples[name] = e
    return _with_excluded(pl.DataFrame(rows)), samples


def mc2d_static(cfg: Mc2dStatic) -> tuple[pl.DataFrame, dict[str, NDArray]]:
    """Section 5.1.1: the static scenario and its zero-orientation-error / 90-degree variants.

    Parameters
    ----------
    cfg : Mc2dStatic
        The ``studies.mc2d_static`` config section.

    Returns
    -------
    summary : polars.DataFrame
        One row per variant (``static``, ``zero_orientation``, ``zero_orientation_90deg``):
        n, exclusion counts, sigma_x_m / sigma_y_m / sigma_m (the report's standard deviations
        about the cloud mean, with SEs), mean offsets, mean radial error (Eq. 5-1), RMS,
        median / CEP50, CEP95 (exact sample quantiles), the first-order prediction, the
        Cramer-Rao bound, and the KS distances of the Gaussian fits to x, y and of the
        Rayleigh fit to the radial error.
    samples : dict
        ``{variant: err (N, 2)}`` error clouds in draw order (NaN rows: excluded draws).
    """
    return B.run_in_process(mc2d_static_chunk, mc2d_static_gather, cfg)


# --------------------------------------------------------------------------------------------
# 5.1.2 varying distance
# --------------------------------------------------------------------------------------------


class _DistanceLayout(NamedTuple):
    """Configurations of the distance study: every (distance, run), distance-major."""

    distances: NDArray
    pairs: Pairs2D
    #: (P, 2) configuration indices of (run with sigma_position, run with ~0 position error)
    #: for every (distance, matched pair of runs)
    pair_configs: NDArray
    #: (P, 3) the pair's distance index and its two run indices (0-based)
    pair_keys: NDArray


def _distance_layout(cfg: Mc2dDistance) -> _DistanceLayout:
    target = np.asarray(cfg.target_m, float)
    runs = np.asarray(cfg.runs, float)
    sp, sh = runs[:, 0], runs[:, 1]
    n_runs = len(runs)
    distances = grid(cfg.distance_start_m, cfg.distance_stop_m, cfg.distance_step_m)
    n_d = len(distances)
    full = np.flatnonzero(sp == sp.max())
    nopos = np.flatnonzero(sp == sp.min())
    matched = [(i, j) for i in full for j in nopos if sh[i] == sh[j] and i != j]
    x_a = target[0] - np.repeat(distances, n_runs)
    pa = np.column_stack([x_a, np.full(n_d * n_runs, target[1])])
    pairs = Pairs2D(
        pa,
        np.full(n_d * n_runs, float(cfg.heading_a_deg)),
        np.tile(np.asarray(cfg.observer_b_m, float), (n_d * n_runs, 1)),
        np.full(n_d * n_runs, float(cfg.heading_b_deg)),
        np.tile(sp, n_d),
        np.tile(sh, n_d),
    )
    cfgs = np.array([(d * n_runs + i, d * n_runs + j) for d in range(n_d) for i, j in matched])
    keys = np.array([(d, i, j) for d in range(n_d) for i, j in matched])
    return _DistanceLayout(distances, pairs, cfgs.reshape(-1, 2), keys.reshape(-1, 3))


#: Sums of each matched pair of runs per block (``kernels.pair_sums``).
PAIR_SUMS = ("s_d", "s_dd", "s_a", "s_aa", "s_da")


def _reference_2d(pairs: Pairs2D) -> NDArray:
    pa, ha, pb, hb, sp, sh = pairs
    return M.reference_radius(_predicted_cols(pa, ha, pb, hb, sp, sh)["sigma_predicted_m"])


def mc2d_distance_chunk(cfg: Mc2dDistance, blocks: range) -> dict[str, pl.DataFrame]:
    """Sums and histograms of every (distance, run) and the sums of the matched pairs.

    Tables ``sums`` and ``hist`` (:mod:`sightline.studies.moments`) and ``pairs``: per block
    and matched pair (``pair``), over the draws both runs kept, ``n`` and the sums of the
    difference ``d`` of their radial errors, of ``d^2``, of the full run's radial error ``a``,
    of ``a^2`` and of ``d a`` (:data:`PAIR_SUMS`).
    """
    lay = _distance_layout(cfg)
    target = np.asarray(cfg.target_m, float)
    r_ref = _reference_2d(lay.pairs)
    k = kernels()
    hist, ext = k.new_histogram(len(r_ref))
    sums_frames, pair_frames = [], []
    for b, z in _draws(cfg, blocks):
        err, behind, parallel = pair_2d(lay.pairs, z, target)
        n, sums = k.error_sums(err, r_ref, hist, ext)
        counts = np.column_stack([n, behind.sum(axis=-1), parallel.sum(axis=-1)])
        sums_frames.append(M.sums_frame(b, counts, sums, 2))
        radial = np.sqrt(np.sum(err * err, axis=-1))
        pn, ps = k.pair_sums(radial[lay.pair_configs[:, 0]], radial[lay.pair_configs[:, 1]])
        pair_frames.append(_pairs_frame(b, pn, ps))
    return {
        "sums": _concat(sums_frames, M.empty_sums(2)),
        "hist": M.hist_frame(hist, ext),
        "pairs": _concat(pair_frames, _pairs_frame(0, np.zeros(0), np.zeros((0, 5)))),
    }


def _pairs_frame(block: int, n: NDArray, sums: NDArray) -> pl.DataFrame:
    cols = {
        "block": np.full(len(n), block, np.int64),
        "pair": np.arange(len(n), dtype=np.int64),
        "n": np.asarray(n, np.int64),
    }
    cols.update({name: sums[:, i] for i, name in enumerate(PAIR_SUMS)})
    return pl.DataFrame(cols)


def mc2d_distance_gather(cfg: Mc2dDistance, tables: Tables) -> tuple[pl.DataFrame, pl.DataFrame]:
    """Section 5.1.2 from the chunks' tables (see :func:`mc2d_distance`)."""
    lay = _distance_layout(cfg)
    total = _n_blocks(cfg)
    target = np.asarray(cfg.target_m, float)
    st = M.cloud_stats(
        pl.concat(list(tables["sums"])),
        tables["hist"],
        _reference_2d(lay.pairs),
        total,
        2,
        "mc2d_distance",
    )
    pa, _, pb, _, sp, sh = lay.pairs
    n_runs = len(cfg.runs)
    cols = {
        "run": np.tile(np.arange(1, n_runs + 1), len(lay.distances)),
        "sigma_position_m": sp,
        "sigma_heading_deg": sh,
        "distance_m": np.repeat(lay.distances, n_runs),
        "n_total": np.full(len(sp), int(cfg.iterations)),
        "n_behind": st["n_behind"],
        "n_parallel": st["n_parallel"],
        **_stat_cols(st),
        **_crlb_cols(target, pa, pb, sp, sh),
    }
    run_df = _frame(cols).with_columns(pl.col("n").cast(pl.Int64))
    bias = _bias_frame(lay, st, pl.concat(list(tables["pairs"])), total)
    return _with_excluded(run_df.sort(["run", "distance_m"])), bias


def _bias_frame(lay: _DistanceLayout, st: Mapping[str, NDArray], pairs: pl.DataFrame, total: int):
    """The position-error bias of every matched pair of runs at every distance.

    ``bias = mean(d)`` over the draws both runs kept, ``share = bias / total`` with ``total``
    the full run's mean radial error; the SEs are paired (the runs share their draws): the
    share's from the linearisation ``g = d / total - bias a / total^2``.
    """
    cnt, s = M.fold_blocks(pairs, total, ["n"], PAIR_SUMS, "mc2d_distance", "pair")
    n = cnt[:, 0].astype(float)
    s_d, s_dd, s_a, s_aa, s_da = s.T
    with np.errstate(invalid="ignore", divide="ignore"):
        bias = s_d / n
        bias_se = np.sqrt(np.maximum(s_dd - n * bias**2, 0.0) / (n - 1) / n)
        full = lay.pair_configs[:, 0]
        t = st["mean_radial_m"][full]
        # g = d / t - bias a / t^2: its sum and sum of squares from the pair sums
        sg = s_d / t - bias * s_a / t**2
        sgg = s_dd / t**2 - 2 * bias * s_da / t**3 + bias**2 * s_aa / t**4
        share_se = np.sqrt(np.maximum(sgg - sg**2 / n, 0.0) / (n - 1) / n)
    sh = lay.pairs.sigma_heading_deg
    df = pl.DataFrame(
        {
            "sigma_heading_deg": sh[full],
            "run_full": lay.pair_keys[:, 1] + 1,
            "run_no_position": lay.pair_keys[:, 2] + 1,
            "distance_m": lay.distances[lay.pair_keys[:, 0]],
            "total_mean_radial_m": t,
            "bias_m": bias,
            "bias_se_m": bias_se,
            "share": bias / t,
            "share_se": share_se,
        }
    )
    return df.sort(["sigma_heading_deg", "distance_m"])


def mc2d_distance(cfg: Mc2dDistance) -> tuple[pl.DataFrame, pl.DataFrame]:
    """Section 5.1.2: A's x-distance swept, the twelve runs of Figure 5-12, and the bias.

    Parameters
    ----------
    cfg : Mc2dDistance
        The ``studies.mc2d_distance`` config section.

    Returns
    -------
    runs : polars.DataFrame
        One row per (run, distance): the run's sigmas, radial statistics, CRLB and the
        exclusion counts (``n_behind``, ``n_parallel``, ``n_excluded``).
    bias : polars.DataFrame
        One row per (heading sigma with a matched pair of runs, distance): the position-error
        bias ``mean radial(run with sigma_position) - mean radial(run with ~0 position
        error)`` (Figure 5-15), its share of the total (Figure 5-16), with paired SEs (the
        two runs share their standard-normal draws).
    """
    return B.run_in_process(mc2d_distance_chunk, mc2d_distance_gather, cfg)


# --------------------------------------------------------------------------------------------
# 5.1.3 distance x angle sweep, 5.1.4 covariance mapping
# --------------------------------------------------------------------------------------------


def angle_sweep_geometry(
    target: NDArray, bearing_a_deg: float, angles_deg: NDArray, distance_m: float
) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Observers at ``distance_m`` from the target, ``angles_deg`` apart (Figure 5-17).

    A sits in the direction ``bearing_a_deg`` (clockwise from north) seen from the target, B
    in ``bearing_a_deg + angle``; both look at the target. Returns ``pa (A, 2), ha (A,),
    pb (A, 2), hb (A,)`` with headings in degrees clockwise from +y.
    """
    ang = np.asarray(angles_deg, float)
    ba = np.full_like(ang, bearing_a_deg)
    bb = bearing_a_deg + ang
    pa = target + distance_m * unit_2d(np.radians(ba))
    pb = target + distance_m * unit_2d(np.radians(bb))
    return pa, (ba + 180.0) % 360.0, pb, (bb + 180.0) % 360.0


def _sweep_layout(cfg: AngleSweep2d) -> tuple[dict[str, NDArray], Pairs2D]:
    """Every (variant, distance, angle) of the sweep: its table columns and configuration."""
    target = np.asarray(cfg.target_m, float)
    angles = grid(cfg.angle_start_deg, cfg.angle_stop_deg, cfg.angle_step_deg)
    distances = grid(cfg.distance_start_m, cfg.distance_stop_m, cfg.distance_step_m)
    sp0, sh0 = float(cfg.sigma_position_m), float(cfg.sigma_heading_deg)
    sig = {"both": (sp0, sh0), "position_only": (sp0, 0.0), "orientation_only": (0.0, sh0)}
    geo = [
        angle_sweep_geometry(target, float(cfg.observer_a_bearing_deg), angles, float(d))
        for d in distances
    ]
    pa, ha, pb, hb = (np.concatenate([g[i] for g in geo]) for i in range(4))
    n_v, n_cfg = len(VARIANTS_2D), len(ha)
    meta = {
        "distance_m": np.tile(np.repeat(distances, len(angles)), n_v),
        "angle_deg": np.tile(np.tile(angles, len(distances)), n_v),
        "variant": np.repeat(np.array(VARIANTS_2D), n_cfg),
        "sigma_position_m": np.repeat([sig[v][0] for v in VARIANTS_2D], n_cfg),
        "sigma_heading_deg": np.repeat([sig[v][1] for v in VARIANTS_2D], n_cfg),
    }
    pairs = Pairs2D(
        np.tile(pa, (n_v, 1)),
        np.tile(ha, n_v),
        np.tile(pb, (n_v, 1)),
        np.tile(hb, n_v),
        meta["sigma_position_m"],
        meta["sigma_heading_deg"],
    )
    return meta, pairs


def angle_sweep_2d_chunk(cfg: AngleSweep2d, blocks: range) -> dict[str, pl.DataFrame]:
    """Kernel sums and histograms of every (variant, distance, angle) in ``blocks``."""
    _, pairs = _sweep_layout(cfg)
    return sweep_chunk(cfg, blocks, pairs, np.asarray(cfg.target_m, float), _reference_2d(pairs))


def angle_sweep_2d_gather(cfg: AngleSweep2d, tables: Tables) -> pl.DataFrame:
    """Section 5.1.3 from the chunks' tables (see :func:`angle_sweep_2d`)."""
    meta, pairs = _sweep_layout(cfg)
    pa, ha, pb, hb, sp, sh = pairs
    target = np.asarray(cfg.target_m, float)
    st = M.cloud_stats(
        pl.concat(list(tables["sums"])),
        tables["hist"],
        _reference_2d(pairs),
        _n_blocks(cfg),
        2,
        "angle_sweep_2d",
    )
    cols = {
        **meta,
        "n_total": np.full(len(sp), int(cfg.iterations)),
        **{k: st[k] for k in M.stat_names(2)},
        **_predicted_cols(pa, ha, pb, hb, sp, sh),
        **_crlb_cols(target, pa, pb, sp, sh),
    }
    return (
        _frame(cols)
        .with_columns(
            pl.col("n").cast(pl.Int64),
            pl.col("n_total").cast(pl.Int64),
            pl.col("n_behind").cast(pl.Int64),
            pl.col("n_parallel").cast(pl.Int64),
            (pl.col("n_behind") + pl.col("n_parallel")).cast(pl.Int64).alias("n_excluded"),
        )
        .sort(["variant", "distance_m", "angle_deg"])
    )


def angle_sweep_2d(cfg: AngleSweep2d) -> pl.DataFrame:
    """Section 5.1.3 / Appendix C: every (distance, angle between observers, variant).

    Parameters
    ----------
    cfg : AngleSweep2d
        The ``studies.angle_sweep_2d`` config section.

    Returns
    -------
    polars.DataFrame
        One row per (distance_m, angle_deg, variant in both | position_only |
        orientation_only): mean radial error (the report's "mean RMS error"), rms_m, median,
        CEP95, sigma_m (overall standard deviation), the first-order prediction
        (sigma_predicted_m, Section 5.1.4), the Cramer-Rao bound (crlb_rmse_m, and
        crlb_mean_radial_m: the mean radial error of a Gaussian at the bound) and exclusions.
    """
    return B.run_in_process(angle_sweep_2d_chunk, angle_sweep_2d_gather, cfg)


def covariance_mapping_2d(
    sweep: pl.DataFrame, exclude_distances_m: Sequence[float]
) -> pl.DataFrame:
    """Section 5.1.4: Monte Carlo sigma of the ``both`` sweep against the first-order one.

    Returns
    -------
    polars.DataFrame
        ``distance_m, angle_deg, sigma_mc_m, sigma_mc_se_m, sigma_predicted_m, diff_m``
        (``diff = actual - expected`` as the report's Figure 5-24), ``rel_diff`` and
        ``in_paper_range`` (False for the distances the report excludes from its quoted range).
    """
    excl = [float(d) for d in exclude_distances_m]
    return (
        sweep.filter(pl.col("variant") == "both")
        .select(
            "distance_m",
            "angle_deg",
            pl.col("sigma_m").alias("sigma_mc_m"),
            pl.col("sigma_se_m").alias("sigma_mc_se_m"),
            "sigma_predicted_m",
        )
        .with_columns((pl.col("sigma_mc_m") - pl.col("sigma_predicted_m")).alias("diff_m"))
        .with_columns(
            (pl.col("diff_m") / pl.col("sigma_predicted_m")).alias("rel_diff"),
            (~pl.col("distance_m").is_in(excl)).alias("in_paper_range"),
        )
        .sort(["distance_m", "angle_deg"])
    )
