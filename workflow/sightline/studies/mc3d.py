"""3-D Monte Carlo studies of report Section 5.2 and the 3-D covariance mapping.

Poses are the report's ``[x, y, z, yaw, pitch]`` with yaw clockwise from +y (= azimuth) and
pitch positive up (= elevation). Noise is added to each observer's position (per axis) and to
yaw and pitch; each draw is intersected by least squares (two lines: the midpoint of their
common perpendicular, identical to Eq. 2-29). Errors are taken about the zero-error solution
(the true lines' least-squares point, which is the target when the true lines meet).

As in :mod:`sightline.studies.mc2d`, each study is a chunk step (``*_chunk(cfg, blocks)``) and
a gather step (``*_gather(cfg, tables)``); ``mc3d_static(cfg)`` etc. run both in this process.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np
import polars as pl
from numpy.typing import NDArray

from sightline.settings.studies import Mc3dMoving, Mc3dNoiseSweep, Mc3dStatic
from sightline.studies import blocks as B
from sightline.studies import moments as M
from sightline.studies.common import (
    closest_points_two_3d,
    gaussian_mean_norm,
    grid,
    noisy_sincos,
    radial_stats,
    unit_2d,
    unit_3d,
)
from sightline.studies.mc2d import Tables, kernels
from sightline.uncertainty import (
    cov_from_sigmas,
    crlb_bearing_3d,
    ls_covariance_3d,
)

#: Variants of the moving-observer study (Figures 5-59, 5-60, 5-61).
VARIANTS_3D = ("both", "location_only", "orientation_only")

#: Noise sweeps of Section 5.2.2 (Figures 5-43..5-46).
SWEEPS = ("xy_position_m", "z_position_m", "yaw_deg", "pitch_deg")


def _noisy_dirs(yaw_deg, pitch_deg, s_yaw, s_pitch, z_yaw, z_pitch) -> NDArray:
    sy, cy = noisy_sincos(yaw_deg, s_yaw, z_yaw)
    sp, cp = noisy_sincos(pitch_deg, s_pitch, z_pitch)
    return np.stack([cp * sy, cp * cy, sp], axis=-1)


def pair_3d(
    pose_a: NDArray,
    pose_b: NDArray,
    sig_a: NDArray,
    sig_b: NDArray,
    z: NDArray,
    truth: NDArray,
) -> tuple[NDArray, NDArray, NDArray]:
    """Least-squares intersection errors of noisy two-observer draws (configurations C).

    Parameters
    ----------
    pose_a, pose_b : ndarray, shape (C, 5)
        True ``[x_m, y_m, z_m, yaw_deg, pitch_deg]`` of observers A and B.
    sig_a, sig_b : ndarray, shape (C, 5)
        Noise standard deviations in the same order (m, m, m, deg, deg).
    z : ndarray, shape (N, 10)
        Standard-normal draws: A's five inputs, then B's.
    truth : ndarray, shape (C, 3)
        Point the errors are taken from, m.

    Returns
    -------
    err (C, N, 3), behind (C, N) bool, parallel (C, N) bool
        NaN rows for solutions behind an observer (negative range to the closest point) or
        from parallel lines.
    """
    qa = pose_a[:, None, 0:3] + sig_a[:, None, 0:3] * z[None, :, 0:3]
    qb = pose_b[:, None, 0:3] + sig_b[:, None, 0:3] * z[None, :, 5:8]
    ua = _noisy_dirs(pose_a[:, 3], pose_a[:, 4], sig_a[:, 3], sig_a[:, 4], z[:, 3], z[:, 4])
    ub = _noisy_dirs(pose_b[:, 3], pose_b[:, 4], sig_b[:, 3], sig_b[:, 4], z[:, 8], z[:, 9])
    ca, cb, s, t, parallel = closest_points_two_3d(qa, ua, qb, ub)
    err = 0.5 * (ca + cb) - truth[:, None, :]
    behind = ~parallel & ((s < 0) | (t < 0))
    err[behind | parallel] = np.nan
    return err, behind, parallel


def simulate_pair_3d(
    pose_a: NDArray,
    pose_b: NDArray,
    sig_a: NDArray,
    sig_b: NDArray,
    z: NDArray,
    truth: NDArray,
) -> tuple[NDArray, NDArray, NDArray]:
    """:func:`pair_3d` with the exclusions counted: ``err (C, N, 3), n_behind (C,),
    n_parallel (C,)``."""
    err, behind, parallel = pair_3d(pose_a, pose_b, sig_a, sig_b, z, truth)
    return err, behind.sum(axis=-1), parallel.sum(axis=-1)


def zero_error_point(pose_a: NDArray, pose_b: NDArray) -> NDArray:
    """Least-squares point (C, 3) of the true lines of poses (C, 5)."""
    ua = unit_3d(np.radians(pose_a[:, 3]), np.radians(pose_a[:, 4]))
    ub = unit_3d(np.radians(pose_b[:, 3]), np.radians(pose_b[:, 4]))
    ca, cb, *_ = closest_points_two_3d(pose_a[:, 0:3], ua, pose_b[:, 0:3], ub)
    return 0.5 * (ca + cb)


def _lines(pose_a, pose_b, sig_a, sig_b) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray]:
    """Observer points and directions (C, 2, 3), position covariances, angle sigmas (rad)."""
    pts = np.stack([pose_a[:, 0:3], pose_b[:, 0:3]], axis=-2)
    dirs = np.stack(
        [
            unit_3d(np.radians(pose_a[:, 3]), np.radians(pose_a[:, 4])),
            unit_3d(np.radians(pose_b[:, 3]), np.radians(pose_b[:, 4])),
        ],
        axis=-2,
    )
    sig = np.stack([sig_a, sig_b], axis=-2)  # (C, 2, 5)
    return (
        pts,
        dirs,
        cov_from_sigmas(sig[..., 0:3]),
        np.radians(sig[..., 3]),
        np.radians(sig[..., 4]),
    )


def _predicted_sigma(pose_a, pose_b, sig_a, sig_b) -> NDArray:
    """First-order total sigma ``sqrt(trace)`` of the LS point of configurations (C,), m."""
    pts, dirs, cov_pos, s_az, s_el = _lines(pose_a, pose_b, sig_a, sig_b)
    pred = ls_covariance_3d(pts, dirs, cov_pos, s_az**2, s_el**2)
    return np.sqrt(np.trace(pred, axis1=-2, axis2=-1))


def _bounds(pose_a, pose_b, sig_a, sig_b, truth) -> dict[str, NDArray]:
    """First-order LS covariance and Cramer-Rao bound columns for configurations (C,)."""
    pts, dirs, cov_pos, s_az, s_el = _lines(pose_a, pose_b, sig_a, sig_b)
    pred = ls_covariance_3d(pts, dirs, cov_pos, s_az**2, s_el**2)
    crlb = crlb_bearing_3d(truth, pts, s_az, s_el, cov_pos)
    out: dict[str, NDArray] = {}
    for i, c in enumerate("xyz"):
        out[f"sigma_{c}_predicted_m"] = np.sqrt(pred[:, i, i])
        out[f"crlb_{c}_m"] = np.sqrt(crlb.cov_m2[:, i, i])
    out["sigma_predicted_m"] = np.sqrt(np.trace(pred, axis1=-2, axis2=-1))
    out["crlb_rmse_m"] = crlb.rmse_m
    out["crlb_mean_radial_m"] = gaussian_mean_norm(crlb.cov_m2)
    return out


class Configs3d(NamedTuple):
    """C two-observer 3-D configurations: poses and noise (C, 5) of A and B, truth (C, 3)."""

    pose_a: NDArray
    pose_b: NDArray
    sig_a: NDArray
    sig_b: NDArray
    truth: NDArray


def _draws(cfg: Any, blocks: range):
    return B.blocks_of(int(cfg.seed), int(cfg.iterations), int(cfg.block_draws), 10, blocks)


def _reference_3d(c: Configs3d) -> NDArray:
    """Histogram reference radii: the first-order sigma of each configuration."""
    return M.reference_radius(_predicted_sigma(c.pose_a, c.pose_b, c.sig_a, c.sig_b))


def sweep_chunk(cfg: Any, blocks: range, c: Configs3d) -> dict[str, pl.DataFrame]:
    """Kernel sums (table ``sums``) and radial histograms (``hist``) of 3-D configurations."""
    k = kernels()
    r_ref = _reference_3d(c)
    hist, ext = k.new_histogram(len(r_ref))
    frames = []
    for b, z in _draws(cfg, blocks):
        counts, sums = k.pair3d_sums(
            c.pose_a, c.pose_b, (c.sig_a, c.sig_b), z, c.truth, (r_ref, hist, ext)
        )
        frames.append(M.sums_frame(b, counts, sums, 3))
    sums = pl.concat(frames) if frames else M.empty_sums(3)
    return {"sums": sums, "hist": M.hist_frame(hist, ext)}


def sweep_stats(cfg: Any, tables: Tables, c: Configs3d, what: str) -> dict[str, NDArray]:
    """Statistics (``moments.stat_names(3)``) and bounds of configurations from the chunks."""
    cols = M.cloud_stats(
        pl.concat(list(tables["sums"])),
        tables["hist"],
        _reference_3d(c),
        B.n_blocks(int(cfg.iterations), int(cfg.block_draws)),
        3,
        what,
    )
    return _with_bounds(cols, c, int(cfg.iterations))


def _with_bounds(cols: dict[str, NDArray], c: Configs3d, iterations: int) -> dict[str, NDArray]:
    cols.update(_bounds(c.pose_a, c.pose_b, c.sig_a, c.sig_b, c.truth))
    cols["n_total"] = np.full(c.pose_a.shape[0], iterations)
    cols["n_excluded"] = cols["n_behind"] + cols["n_parallel"]
    return cols


def _int_cols(df: pl.DataFrame) -> pl.DataFrame:
    names = [c for c in ("n", "n_total", "n_behind", "n_parallel", "n_excluded") if c in df.columns]
    return df.with_columns([pl.col(c).cast(pl.Int64) for c in names])


# --------------------------------------------------------------------------------------------
# 5.2.1 static scenarios
# --------------------------------------------------------------------------------------------


def _static_configs(cfg: Mc3dStatic) -> Configs3d:
    pose_a = np.array([sc.A for sc in cfg.scenarios], float)
    pose_b = np.array([sc.B for sc in cfg.scenarios], float)
    sig = np.array([*cfg.sigma_position_m, cfg.sigma_yaw_deg, cfg.sigma_pitch_deg], float)
    sig_a = np.tile(sig, (len(pose_a), 1))
    return Configs3d(pose_a, pose_b, sig_a, sig_a.copy(), zero_error_point(pose_a, pose_b))


def mc3d_static_chunk(cfg: Mc3dStatic, blocks: range) -> dict[str, pl.DataFrame]:
    """The raw errors of every scenario in ``blocks`` (table ``samples``)."""
    c = _static_configs(cfg)
    frames = [B.samples_frame(b, *pair_3d(*c[:4], z, c.truth)) for b, z in _draws(cfg, blocks)]
    return {"samples": pl.concat(frames) if frames else B.empty_samples(3)}


def mc3d_static_gather(cfg: Mc3dStatic, tables: Tables) -> tuple[pl.DataFrame, dict[str, NDArray]]:
    """Section 5.2.1 from the chunks' raw errors (see :func:`mc3d_static`)."""
    names = [str(s.name) for s in cfg.scenarios]
    c = _static_configs(cfg)
    n_blocks = B.n_blocks(int(cfg.iterations), int(cfg.block_draws))
    err, status = B.gather_samples(tables["samples"], n_blocks, len(names), 3, "mc3d_static")
    st = radial_stats(err)
    st["n_behind"] = np.sum(status == B.BEHIND, axis=-1)
    st["n_parallel"] = np.sum(status == B.PARALLEL, axis=-1)
    cols = _with_bounds({k: st[k] for k in M.stat_names(3)}, c, int(cfg.iterations))
    df = pl.DataFrame(
        {
            "scenario": names,
            "truth_x_m": c.truth[:, 0],
            "truth_y_m": c.truth[:, 1],
            "truth_z_m": c.truth[:, 2],
            **{k: np.asarray(v) for k, v in cols.items()},
        }
    )
    return _int_cols(df), {name: err[i] for i, name in enumerate(names)}


def mc3d_static(cfg: Mc3dStatic) -> tuple[pl.DataFrame, dict[str, NDArray]]:
    """Section 5.2.1: the four static scenarios of Figure 5-25.

    Parameters
    ----------
    cfg : Mc3dStatic
        The ``studies.mc3d_static`` config section (its scenarios are ``Scenario3d``).

    Returns
    -------
    summary : polars.DataFrame
        One row per scenario: the zero-error point, per-axis RMS about it (the report's "RMS
        error", Figures 5-28/33/37/41) with SEs, per-axis sigma, mean radial error, median,
        CEP95 (exact sample quantiles), exclusions, the first-order prediction and the
        Cramer-Rao bound per axis.
    samples : dict
        ``{scenario name: err (N, 3)}`` for the PDF figures (NaN rows: excluded draws).
    """
    return B.run_in_process(mc3d_static_chunk, mc3d_static_gather, cfg)


#: Columns the ``mc3d_static`` table leads with: our per-axis RMS, then the report's.
STATIC_LEAD = [
    "scenario",
    "rms_x_m",
    "rms_y_m",
    "rms_z_m",
    "paper_rms_x_m",
    "paper_rms_y_m",
    "paper_rms_z_m",
]


def with_paper_rms(df: pl.DataFrame, paper_rms: Mapping[str, Sequence[float]]) -> pl.DataFrame:
    """The static scenarios with the report's RMS values beside ours.

    Parameters
    ----------
    df : polars.DataFrame
        :func:`mc3d_static`'s summary.
    paper_rms : mapping
        ``{scenario name: [rms_x, rms_y, rms_z]}`` as the report prints them, m.

    Returns
    -------
    polars.DataFrame
        ``df`` with ``paper_rms_{x,y,z}_m`` (null for a scenario the report does not list) and
        ``rel_diff_{x,y,z}`` = reproduced / report - 1 appended.
    """
    return df.with_columns(
        *[
            pl.col("scenario")
            .replace_strict(
                {k: v[i] for k, v in paper_rms.items()}, default=None, return_dtype=pl.Float64
            )
            .alias(f"paper_rms_{c}_m")
            for i, c in enumerate("xyz")
        ]
    ).with_columns(
        *[
            (pl.col(f"rms_{c}_m") / pl.col(f"paper_rms_{c}_m") - 1).alias(f"rel_diff_{c}")
            for c in "xyz"
        ]
    )


def paper_first(df: pl.DataFrame) -> pl.DataFrame:
    """The columns of :func:`with_paper_rms`'s frame reordered to start with :data:`STATIC_LEAD`."""
    return df.select(STATIC_LEAD + [c for c in df.columns if c not in STATIC_LEAD])


# --------------------------------------------------------------------------------------------
# 5.2.2 noise-input sweeps
# --------------------------------------------------------------------------------------------


def _noise_sweep_configs(cfg: Mc3dNoiseSweep) -> tuple[dict[str, Any], Configs3d]:
    """Every (sweep, level): its table columns and configuration (only A noisy)."""
    levels = grid(cfg.level_start, cfg.level_stop, cfg.level_step)
    n, n_s = len(levels), len(cfg.sweeps)
    pa = np.tile(np.asarray(cfg.observer_a, float), (n * n_s, 1))
    pb = np.tile(np.asarray(cfg.observer_b, float), (n * n_s, 1))
    sig_a = np.zeros((n * n_s, 5))
    for i, sweep in enumerate(cfg.sweeps):
        rows = slice(i * n, (i + 1) * n)
        if sweep == "xy_position_m":
            sig_a[rows, 0] = sig_a[rows, 1] = levels
        elif sweep == "z_position_m":
            sig_a[rows, 2] = levels
        elif sweep == "yaw_deg":
            sig_a[rows, 3] = levels
        elif sweep == "pitch_deg":
            sig_a[rows, 4] = levels
        else:
            raise ValueError(
                f"studies.mc3d_noise_sweep.sweeps: unknown sweep {sweep!r}; expected one of "
                f"{SWEEPS}"
            )
    meta = {"sweep": [s for s in cfg.sweeps for _ in range(n)], "level": np.tile(levels, n_s)}
    return meta, Configs3d(pa, pb, sig_a, np.zeros_like(sig_a), zero_error_point(pa, pb))


def mc3d_noise_sweep_chunk(cfg: Mc3dNoiseSweep, blocks: range) -> dict[str, pl.DataFrame]:
    """Kernel sums and histograms of every (sweep, level) in ``blocks``."""
    return sweep_chunk(cfg, blocks, _noise_sweep_configs(cfg)[1])


def mc3d_noise_sweep_gather(cfg: Mc3dNoiseSweep, tables: Tables) -> pl.DataFrame:
    """Section 5.2.2 from the chunks' tables (see :func:`mc3d_noise_sweep`)."""
    meta, c = _noise_sweep_configs(cfg)
    cols = sweep_stats(cfg, tables, c, "mc3d_noise_sweep")
    return _int_cols(pl.DataFrame({**meta, **cols}))


def mc3d_noise_sweep(cfg: Mc3dNoiseSweep) -> pl.DataFrame:
    """Section 5.2.2: one input of observer A swept at a time, B noise-free.

    Parameters
    ----------
    cfg : Mc3dNoiseSweep
        The ``studies.mc3d_noise_sweep`` config section.

    Returns
    -------
    polars.DataFrame
        One row per (sweep, level): per-axis RMS about the target (with SEs), the first-order
        prediction and the Cramer-Rao bound per axis (with B noise-free the bound is the
        information of an estimator that trusts B completely; the unweighted least squares
        does not, which is why it stays far above the bound in some sweeps).
    """
    return B.run_in_process(mc3d_noise_sweep_chunk, mc3d_noise_sweep_gather, cfg)


# --------------------------------------------------------------------------------------------
# 5.2.3 moving observers
# --------------------------------------------------------------------------------------------


def moving_geometry(
    target: NDArray, centre_bearing_deg: float, radius_m: float, angles_deg: NDArray
) -> tuple[NDArray, NDArray]:
    """Poses (A, 5) of two observers on a circle, ``angles_deg`` apart, looking at the target.

    The observers sit at bearings ``centre +- angle / 2`` (clockwise from north) seen from the
    target, at its height, with pitch 0 and yaw pointing at it.
    """
    ang = np.asarray(angles_deg, float)
    poses = []
    for sign in (+1.0, -1.0):
        b = centre_bearing_deg + sign * ang / 2.0
        xy = target[:2] + radius_m * unit_2d(np.radians(b))
        poses.append(
            np.column_stack(
                [xy, np.full_like(ang, target[2]), (b + 180.0) % 360.0, np.zeros_like(ang)]
            )
        )
    return poses[0], poses[1]


def _moving_configs(cfg: Mc3dMoving) -> tuple[dict[str, Any], Configs3d]:
    """Every (variant, radius, angle): its table columns and configuration."""
    target = np.asarray(cfg.target_m, float)
    radii = grid(cfg.radius_start_m, cfg.radius_stop_m, cfg.radius_step_m)
    angles = grid(cfg.angle_start_deg, cfg.angle_stop_deg, cfg.angle_step_deg)
    sp = np.asarray(cfg.sigma_position_m, float)
    so = np.array([cfg.sigma_yaw_deg, cfg.sigma_pitch_deg], float)
    sig = {
        "both": np.concatenate([sp, so]),
        "location_only": np.concatenate([sp, 0 * so]),
        "orientation_only": np.concatenate([0 * sp, so]),
    }
    geo = [moving_geometry(target, float(cfg.centre_bearing_deg), float(r), angles) for r in radii]
    pa = np.concatenate([g[0] for g in geo])
    pb = np.concatenate([g[1] for g in geo])
    n_v, n_cfg = len(VARIANTS_3D), len(pa)
    s = np.repeat(np.stack([sig[v] for v in VARIANTS_3D]), n_cfg, axis=0)
    meta = {
        "radius_m": np.tile(np.repeat(radii, len(angles)), n_v),
        "angle_deg": np.tile(np.tile(angles, len(radii)), n_v),
        "variant": [v for v in VARIANTS_3D for _ in range(n_cfg)],
    }
    configs = Configs3d(
        np.tile(pa, (n_v, 1)), np.tile(pb, (n_v, 1)), s, s.copy(), np.tile(target, (n_v * n_cfg, 1))
    )
    return meta, configs


def mc3d_moving_chunk(cfg: Mc3dMoving, blocks: range) -> dict[str, pl.DataFrame]:
    """Kernel sums and histograms of every (variant, radius, angle) in ``blocks``."""
    return sweep_chunk(cfg, blocks, _moving_configs(cfg)[1])


def mc3d_moving_gather(cfg: Mc3dMoving, tables: Tables) -> pl.DataFrame:
    """Section 5.2.3 from the chunks' tables (see :func:`mc3d_moving`)."""
    meta, c = _moving_configs(cfg)
    cols = sweep_stats(cfg, tables, c, "mc3d_moving")
    return _int_cols(pl.DataFrame({**meta, **cols})).sort(["variant", "radius_m", "angle_deg"])


def mc3d_moving(cfg: Mc3dMoving) -> pl.DataFrame:
    """Section 5.2.3: observers on circles of growing radius, angle between them swept.

    Parameters
    ----------
    cfg : Mc3dMoving
        The ``studies.mc3d_moving`` config section.

    Returns
    -------
    polars.DataFrame
        One row per (radius_m, angle_deg, variant in both | location_only | orientation_only):
        mean radial error (the report's "mean RMS error"), RMS, median, CEP95, overall sigma,
        the first-order prediction and the Cramer-Rao bound, exclusions.
    """
    return B.run_in_process(mc3d_moving_chunk, mc3d_moving_gather, cfg)


def covariance_mapping_3d(static: pl.DataFrame, moving: pl.DataFrame) -> pl.DataFrame:
    """The 3-D form of Section 5.1.4: Monte Carlo sigma against first-order LS covariance.

    Returns
    -------
    polars.DataFrame
        ``study, scenario, radius_m, angle_deg, sigma_mc_m, sigma_mc_se_m, sigma_predicted_m,
        diff_m, rel_diff`` for the static scenarios and the ``both`` moving-observer grid.
    """
    a = static.select(
        pl.lit("mc3d_static").alias("study"),
        pl.col("scenario"),
        pl.lit(None, dtype=pl.Float64).alias("radius_m"),
        pl.lit(None, dtype=pl.Float64).alias("angle_deg"),
        pl.col("sigma_m").alias("sigma_mc_m"),
        pl.col("sigma_se_m").alias("sigma_mc_se_m"),
        "sigma_predicted_m",
    )
    b = moving.filter(pl.col("variant") == "both").select(
        pl.lit("mc3d_moving").alias("study"),
        pl.lit(None, dtype=pl.String).alias("scenario"),
        "radius_m",
        "angle_deg",
        pl.col("sigma_m").alias("sigma_mc_m"),
        pl.col("sigma_se_m").alias("sigma_mc_se_m"),
        "sigma_predicted_m",
    )
    return (
        pl.concat([a, b])
        .with_columns((pl.col("sigma_mc_m") - pl.col("sigma_predicted_m")).alias("diff_m"))
        .with_columns((pl.col("diff_m") / pl.col("sigma_predicted_m")).alias("rel_diff"))
    )
