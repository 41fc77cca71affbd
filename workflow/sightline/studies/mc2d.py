"""2-D Monte Carlo studies of report Section 5.1 and the 2-D covariance mapping (5.1.4).

Headings are the report's Chapter 5 convention, degrees clockwise from +y (= compass azimuth
in ENU, so no conversion is needed). Noise is added to each observer's true position (per axis)
and heading, as the report describes (Section 5.1.1, "Methods"); each draw is intersected with
the two-bearing linear solve (mathematically the report's law-of-sines form, Eq. 2-1..2-15).
Solutions behind an observer or from parallel lines are counted and excluded from statistics.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import polars as pl
from numpy.typing import NDArray

from sightline.settings.studies import AngleSweep2d, Mc2dDistance, Mc2dStatic
from sightline.studies.common import (
    Pairs2D,
    gaussian_mean_norm,
    grid,
    intersect_two_2d,
    ks_normal,
    ks_rayleigh,
    mean_se,
    noisy_sincos,
    radial_stats,
    rayleigh_scale,
    standard_draws,
    unit_2d,
)
from sightline.studies.kernels import run_pair2d
from sightline.uncertainty import crlb_bearing_2d, intersection_2d_covariance

#: Variants of the angle sweep (Figures 5-19, 5-20, 5-21).
VARIANTS_2D = ("both", "position_only", "orientation_only")


def simulate_pair_2d(
    pairs: Pairs2D, z: NDArray, target: NDArray
) -> tuple[NDArray, NDArray, NDArray]:
    """Intersection errors of noisy two-observer draws, vectorised over configurations.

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
    err (C, N, 2), n_behind (C,), n_parallel (C,)
        Error of each solution (NaN where excluded) and the exclusion counts.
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


# --------------------------------------------------------------------------------------------
# 5.1.1 static scenario
# --------------------------------------------------------------------------------------------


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
        median / CEP50, CEP95, the first-order prediction, the Cramer-Rao bound, and the KS
        distances of the Gaussian fits to x, y and of the Rayleigh fit to the radial error.
    samples : dict
        ``{variant: err (N, 2)}`` error clouds (NaN rows excluded) for the histograms.
    """
    z = standard_draws(int(cfg.seed), int(cfg.iterations), 6)
    target = np.asarray(cfg.target_m, float)
    pa = np.asarray(cfg.observer_a_m, float)
    variants = [
        ("static", cfg.observer_b_m, cfg.heading_b_deg, cfg.sigma_heading_deg),
        ("zero_orientation", cfg.observer_b_m, cfg.heading_b_deg, 0.0),
        ("zero_orientation_90deg", cfg.observer_b_90deg_m, cfg.heading_b_90deg_deg, 0.0),
    ]
    rows, samples = [], {}
    sp = float(cfg.sigma_position_m)
    for name, pb_list, hb, sh in variants:
        pb = np.asarray(pb_list, float)
        ha = float(cfg.heading_a_deg)
        one = Pairs2D(
            pa[None],
            np.array([ha]),
            pb[None],
            np.array([float(hb)]),
            np.array([sp]),
            np.array([float(sh)]),
        )
        err, n_behind, n_par = simulate_pair_2d(one, z, target)
        e = err[0]
        st = {k: float(v[0]) if np.ndim(v) else float(v) for k, v in radial_stats(err).items()}
        radial = np.linalg.norm(e, axis=-1)
        rows.append(
            {
                "variant": name,
                "observer_b_x_m": pb[0],
                "observer_b_y_m": pb[1],
                "heading_b_deg": float(hb),
                "sigma_position_m": sp,
                "sigma_heading_deg": float(sh),
                "n_total": int(z.shape[0]),
                "n_behind": int(n_behind[0]),
                "n_parallel": int(n_par[0]),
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


# --------------------------------------------------------------------------------------------
# 5.1.2 varying distance
# --------------------------------------------------------------------------------------------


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
    z = standard_draws(int(cfg.seed), int(cfg.iterations), 6)
    target = np.asarray(cfg.target_m, float)
    pb0 = np.asarray(cfg.observer_b_m, float)
    runs = np.asarray(cfg.runs, float)
    sp, sh = runs[:, 0], runs[:, 1]
    n_runs = len(runs)
    distances = grid(cfg.distance_start_m, cfg.distance_stop_m, cfg.distance_step_m)
    ha, hb = float(cfg.heading_a_deg), float(cfg.heading_b_deg)
    full = np.flatnonzero(sp == sp.max())
    nopos = np.flatnonzero(sp == sp.min())
    pairs = [(i, j) for i in full for j in nopos if sh[i] == sh[j] and i != j]
    run_rows, bias_rows = [], []
    for d in distances:
        pa = np.tile([target[0] - d, target[1]], (n_runs, 1))
        pb = np.tile(pb0, (n_runs, 1))
        configs = Pairs2D(pa, np.full(n_runs, ha), pb, np.full(n_runs, hb), sp, sh)
        err, n_behind, n_par = simulate_pair_2d(configs, z, target)
        st = radial_stats(err)
        crlb = _crlb_cols(target, pa, pb, sp, sh)
        for r in range(n_runs):
            run_rows.append(
                {
                    "run": r + 1,
                    "sigma_position_m": sp[r],
                    "sigma_heading_deg": sh[r],
                    "distance_m": float(d),
                    "n_total": int(z.shape[0]),
                    "n_behind": int(n_behind[r]),
                    "n_parallel": int(n_par[r]),
                    **{k: float(v[r]) for k, v in st.items()},
                    **{k: float(v[r]) for k, v in crlb.items()},
                }
            )
        radial = np.linalg.norm(err, axis=-1)
        for i, j in pairs:
            diff = radial[i] - radial[j]
            bias, bias_se = mean_se(diff)
            total = np.nanmean(radial[i])
            ok = np.isfinite(diff)
            g = diff[ok] / total - bias * radial[i][ok] / total**2
            bias_rows.append(
                {
                    "sigma_heading_deg": sh[i],
                    "run_full": i + 1,
                    "run_no_position": j + 1,
                    "distance_m": float(d),
                    "total_mean_radial_m": float(total),
                    "bias_m": float(bias),
                    "bias_se_m": float(bias_se),
                    "share": float(bias / total),
                    "share_se": float(np.std(g, ddof=1) / np.sqrt(ok.sum())),
                }
            )
    run_df = pl.DataFrame(run_rows).with_columns(pl.col("n").cast(pl.Int64))
    return _with_excluded(run_df.sort(["run", "distance_m"])), pl.DataFrame(bias_rows).sort(
        ["sigma_heading_deg", "distance_m"]
    )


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
    z = standard_draws(int(cfg.seed), int(cfg.iterations), 6)
    target = np.asarray(cfg.target_m, float)
    angles = grid(cfg.angle_start_deg, cfg.angle_stop_deg, cfg.angle_step_deg)
    distances = grid(cfg.distance_start_m, cfg.distance_stop_m, cfg.distance_step_m)
    sp0, sh0 = float(cfg.sigma_position_m), float(cfg.sigma_heading_deg)
    sig = {"both": (sp0, sh0), "position_only": (sp0, 0.0), "orientation_only": (0.0, sh0)}
    frames = []
    n_ang = len(angles)
    for variant in VARIANTS_2D:
        geo = [
            angle_sweep_geometry(target, float(cfg.observer_a_bearing_deg), angles, float(d))
            for d in distances
        ]
        pa, ha, pb, hb = (np.concatenate([g[i] for g in geo]) for i in range(4))
        n_cfg = len(ha)
        sp, sh = np.full(n_cfg, sig[variant][0]), np.full(n_cfg, sig[variant][1])
        cols = {
            "distance_m": np.repeat(distances, n_ang),
            "angle_deg": np.tile(angles, len(distances)),
            "variant": np.full(n_cfg, variant),
            "sigma_position_m": sp,
            "sigma_heading_deg": sh,
            "n_total": np.full(n_cfg, z.shape[0]),
            **run_pair2d(Pairs2D(pa, ha, pb, hb, sp, sh), z, target),
            **_predicted_cols(pa, ha, pb, hb, sp, sh),
            **_crlb_cols(target, pa, pb, sp, sh),
        }
        frames.append(_frame(cols))
    df = pl.concat(frames)
    return df.with_columns(
        pl.col("n").cast(pl.Int64),
        pl.col("n_total").cast(pl.Int64),
        pl.col("n_behind").cast(pl.Int64),
        pl.col("n_parallel").cast(pl.Int64),
        (pl.col("n_behind") + pl.col("n_parallel")).cast(pl.Int64).alias("n_excluded"),
    ).sort(["variant", "distance_m", "angle_deg"])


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
