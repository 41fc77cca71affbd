"""3-D Monte Carlo studies of report Section 5.2 and the 3-D covariance mapping.

Poses are the report's ``[x, y, z, yaw, pitch]`` with yaw clockwise from +y (= azimuth) and
pitch positive up (= elevation). Noise is added to each observer's position (per axis) and to
yaw and pitch; each draw is intersected by least squares (two lines: the midpoint of their
common perpendicular, identical to Eq. 2-29). Errors are taken about the zero-error solution
(the true lines' least-squares point, which is the target when the true lines meet).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import polars as pl
from numpy.typing import NDArray

from sightline.settings.studies import Mc3dMoving, Mc3dNoiseSweep, Mc3dStatic
from sightline.studies.common import (
    closest_points_two_3d,
    gaussian_mean_norm,
    grid,
    noisy_sincos,
    standard_draws,
    unit_2d,
    unit_3d,
)
from sightline.studies.kernels import run_pair3d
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


def simulate_pair_3d(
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
    err (C, N, 3), n_behind (C,), n_parallel (C,)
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
    return err, behind.sum(axis=-1), parallel.sum(axis=-1)


def zero_error_point(pose_a: NDArray, pose_b: NDArray) -> NDArray:
    """Least-squares point (C, 3) of the true lines of poses (C, 5)."""
    ua = unit_3d(np.radians(pose_a[:, 3]), np.radians(pose_a[:, 4]))
    ub = unit_3d(np.radians(pose_b[:, 3]), np.radians(pose_b[:, 4]))
    ca, cb, *_ = closest_points_two_3d(pose_a[:, 0:3], ua, pose_b[:, 0:3], ub)
    return 0.5 * (ca + cb)


def _bounds(pose_a, pose_b, sig_a, sig_b, truth) -> dict[str, NDArray]:
    """First-order LS covariance and Cramer-Rao bound columns for configurations (C,)."""
    pts = np.stack([pose_a[:, 0:3], pose_b[:, 0:3]], axis=-2)
    dirs = np.stack(
        [
            unit_3d(np.radians(pose_a[:, 3]), np.radians(pose_a[:, 4])),
            unit_3d(np.radians(pose_b[:, 3]), np.radians(pose_b[:, 4])),
        ],
        axis=-2,
    )
    sig = np.stack([sig_a, sig_b], axis=-2)  # (C, 2, 5)
    cov_pos = cov_from_sigmas(sig[..., 0:3])
    s_az, s_el = np.radians(sig[..., 3]), np.radians(sig[..., 4])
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


def _run(pose_a, pose_b, sig_a, sig_b, z, truth) -> dict[str, NDArray]:
    """Statistics (compiled kernel) and bounds of configurations (C,)."""
    cols = run_pair3d(pose_a, pose_b, sig_a, sig_b, z, truth)
    cols.update(_bounds(pose_a, pose_b, sig_a, sig_b, truth))
    cols["n_total"] = np.full(pose_a.shape[0], z.shape[0])
    cols["n_excluded"] = cols["n_behind"] + cols["n_parallel"]
    return cols


def _int_cols(df: pl.DataFrame) -> pl.DataFrame:
    names = [c for c in ("n", "n_total", "n_behind", "n_parallel", "n_excluded") if c in df.columns]
    return df.with_columns([pl.col(c).cast(pl.Int64) for c in names])


# --------------------------------------------------------------------------------------------
# 5.2.1 static scenarios
# --------------------------------------------------------------------------------------------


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
        CEP95, exclusions, the first-order prediction and the Cramer-Rao bound per axis.
    samples : dict
        ``{scenario name: err (N, 3)}`` for the PDF figures.
    """
    z = standard_draws(int(cfg.seed), int(cfg.iterations), 10)
    names = [str(s.name) for s in cfg.scenarios]
    pose_a = np.array([s.A for s in cfg.scenarios], float)
    pose_b = np.array([s.B for s in cfg.scenarios], float)
    sig = np.array([*cfg.sigma_position_m, cfg.sigma_yaw_deg, cfg.sigma_pitch_deg], float)
    sig_a = np.tile(sig, (len(names), 1))
    truth = zero_error_point(pose_a, pose_b)
    cols = _run(pose_a, pose_b, sig_a, sig_a.copy(), z, truth)
    df = pl.DataFrame(
        {
            "scenario": names,
            "truth_x_m": truth[:, 0],
            "truth_y_m": truth[:, 1],
            "truth_z_m": truth[:, 2],
            **{k: np.asarray(v) for k, v in cols.items()},
        }
    )
    samples = {}
    for i, name in enumerate(names):
        err, _, _ = simulate_pair_3d(
            pose_a[i : i + 1],
            pose_b[i : i + 1],
            sig_a[i : i + 1],
            sig_a[i : i + 1],
            z,
            truth[i : i + 1],
        )
        samples[name] = err[0]
    return _int_cols(df), samples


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
    z = standard_draws(int(cfg.seed), int(cfg.iterations), 10)
    levels = grid(cfg.level_start, cfg.level_stop, cfg.level_step)
    n = len(levels)
    pa = np.tile(np.asarray(cfg.observer_a, float), (n, 1))
    pb = np.tile(np.asarray(cfg.observer_b, float), (n, 1))
    truth = zero_error_point(pa, pb)
    frames = []
    for sweep in cfg.sweeps:
        sig_a = np.zeros((n, 5))
        if sweep == "xy_position_m":
            sig_a[:, 0] = sig_a[:, 1] = levels
        elif sweep == "z_position_m":
            sig_a[:, 2] = levels
        elif sweep == "yaw_deg":
            sig_a[:, 3] = levels
        elif sweep == "pitch_deg":
            sig_a[:, 4] = levels
        else:
            raise ValueError(
                f"studies.mc3d_noise_sweep.sweeps: unknown sweep {sweep!r}; expected one of "
                f"{SWEEPS}"
            )
        cols = _run(pa, pb, sig_a, np.zeros((n, 5)), z, truth)
        frames.append(pl.DataFrame({"sweep": [sweep] * n, "level": levels, **cols}))
    return _int_cols(pl.concat(frames))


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
    z = standard_draws(int(cfg.seed), int(cfg.iterations), 10)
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
    frames = []
    n = len(angles)
    for variant in VARIANTS_3D:
        s = np.tile(sig[variant], (n, 1))
        for r in radii:
            pa, pb = moving_geometry(target, float(cfg.centre_bearing_deg), float(r), angles)
            cols = _run(pa, pb, s, s.copy(), z, np.tile(target, (n, 1)))
            frames.append(
                pl.DataFrame(
                    {
                        "radius_m": np.full(n, r),
                        "angle_deg": angles,
                        "variant": [variant] * n,
                        **cols,
                    }
                )
            )
    return _int_cols(pl.concat(frames)).sort(["variant", "radius_m", "angle_deg"])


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
