"""Beyond the report: is the weighted least-squares intersection efficient?

For each layout (2-D or 3-D, two or three observers at given ranges) and each angle between
observers A and B, the Monte Carlo RMSE of the unweighted least-squares point (the report's
estimator, Eq. 2-29) and of the weighted one (each line weighted by the inverse of its
perpendicular error variance ``r^2 sigma_angle^2 + sigma_pos^2``, one iteration from the
unweighted point; :func:`sightline.uncertainty.weighted_ls`) is compared with the Cramer-Rao
lower bound (:func:`sightline.uncertainty.crlb_bearing_2d` / ``crlb_bearing_3d``).
"""

from __future__ import annotations

import numpy as np
import polars as pl
from numpy.typing import NDArray

from sightline.settings.studies import Efficiency, Layout
from sightline.studies.common import rms_se, standard_draws, unit_2d, unit_3d, weighted_ls_point
from sightline.uncertainty import crlb_bearing_2d, crlb_bearing_3d


def layout_geometry(
    layout: Layout, angle_deg: float, target: NDArray
) -> tuple[NDArray, NDArray, NDArray]:
    """True observer positions and pointing of one layout at one angle between A and B.

    Observer ``j`` stands ``ranges_m[j]`` (horizontal) from the target, in the direction
    ``bearing_factors[j] * angle + bearing_offsets_deg[j]`` (clockwise from north) seen from
    it; 3-D observers stand at height 0 and look up at the target.

    Parameters
    ----------
    layout : Layout
        One layout of the ``studies.efficiency`` config section.
    angle_deg : float
        Angle between observers A and B, deg.
    target : ndarray, shape (3,)
        True target, m (2-D layouts use its east and north).

    Returns
    -------
    points (K, D), az_deg (K,), el_deg (K,)
    """
    dims = int(layout.dims)
    r = np.asarray(layout.ranges_m, float)
    fac = np.asarray(layout.bearing_factors, float)
    off = np.asarray(layout.bearing_offsets_deg, float)
    if not (len(r) == len(fac) == len(off)):
        raise ValueError(
            f"studies.efficiency.layouts[{layout.name}]: ranges_m, bearing_factors and "
            "bearing_offsets_deg must have the same length"
        )
    b = fac * angle_deg + off
    xy = target[:2] + r[:, None] * unit_2d(np.radians(b))
    az = (b + 180.0) % 360.0
    if dims == 2:
        return xy, az, np.zeros_like(az)
    pts = np.column_stack([xy, np.zeros_like(r)])
    el = np.degrees(np.arctan2(target[2] - pts[:, 2], r))
    return pts, az, el


def simulate_layout(
    points: NDArray,
    az_deg: NDArray,
    el_deg: NDArray,
    sigma_pos_m: float,
    sigma_angle_deg: float,
    z: NDArray,
) -> tuple[NDArray, NDArray, NDArray]:
    """Unweighted and weighted LS points of noisy draws of one layout.

    Parameters
    ----------
    points : (K, D) true observer positions, m; az_deg, el_deg : (K,) true pointing, deg.
    z : (N, K * (D + 2)) standard-normal draws (per observer: D position, azimuth, elevation).

    Returns
    -------
    p_unweighted (N, D), p_weighted (N, D), valid (N,)
        ``valid`` is False where either solution lies behind an observer or is singular.
    """
    k, dims = points.shape
    zz = z.reshape(z.shape[0], k, dims + 2)
    a = points[None] + sigma_pos_m * zz[..., :dims]
    sig_ang = np.radians(sigma_angle_deg)
    az = np.radians(az_deg)[None] + sig_ang * zz[..., dims]
    if dims == 2:
        u = unit_2d(az)
    else:
        u = unit_3d(az, np.radians(el_deg)[None] + sig_ang * zz[..., dims + 1])
    p0, r0, p1, r1, singular = weighted_ls_point(a, u, sig_ang, sigma_pos_m)
    valid = ~singular & np.all(r0 >= 0, axis=-1) & np.all(r1 >= 0, axis=-1)
    return p0, p1, valid


def efficiency(cfg: Efficiency) -> pl.DataFrame:
    """RMSE of the unweighted and weighted LS intersections against the Cramer-Rao bound.

    Parameters
    ----------
    cfg : Efficiency
        The ``studies.efficiency`` config section.

    Returns
    -------
    polars.DataFrame
        One row per (layout, angle): ``configuration, layout, dims, n_observers, angle_deg,
        n_total, n_excluded, rmse_unweighted_m (+ _se), rmse_weighted_m (+ _se), crlb_m,
        ratio_unweighted, ratio_weighted, in_angle_range, meets_bound``.
    """
    target = np.asarray(cfg.target_m, float)
    sp = float(cfg.sigma_position_m)
    sa = float(cfg.sigma_angle_deg)
    lo, hi = (float(v) for v in cfg.efficient_angle_range_deg)
    max_ratio = float(cfg.max_ratio)
    rows = []
    for layout in cfg.layouts:
        dims = int(layout.dims)
        k = len(layout.ranges_m)
        z = standard_draws(int(cfg.seed), int(cfg.iterations), k * (dims + 2))
        tgt = target[:dims]
        for ang in cfg.angles_deg:
            pts, az, el = layout_geometry(layout, float(ang), target)
            p0, p1, valid = simulate_layout(pts, az, el, sp, sa, z)
            e0 = np.where(valid[:, None], p0 - tgt, np.nan)
            e1 = np.where(valid[:, None], p1 - tgt, np.nan)
            r0, r0_se = rms_se(np.linalg.norm(e0, axis=-1))
            r1, r1_se = rms_se(np.linalg.norm(e1, axis=-1))
            if dims == 2:
                crlb = crlb_bearing_2d(tgt, pts, np.radians(sa), sp**2).rmse_m
            else:
                crlb = crlb_bearing_3d(tgt, pts, np.radians(sa), np.radians(sa), sp**2).rmse_m
            crlb = float(crlb)
            in_range = lo <= float(ang) <= hi
            rows.append(
                {
                    "configuration": f"{layout.name}_{float(ang):g}deg",
                    "layout": str(layout.name),
                    "dims": dims,
                    "n_observers": k,
                    "angle_deg": float(ang),
                    "n_total": int(z.shape[0]),
                    "n_excluded": int((~valid).sum()),
                    "rmse_unweighted_m": float(r0),
                    "rmse_unweighted_se_m": float(r0_se),
                    "rmse_weighted_m": float(r1),
                    "rmse_weighted_se_m": float(r1_se),
                    "crlb_m": crlb,
                    "ratio_unweighted": float(r0) / crlb,
                    "ratio_weighted": float(r1) / crlb,
                    "in_angle_range": in_range,
                    "meets_bound": float(r1) / crlb <= max_ratio,
                }
            )
    return pl.DataFrame(rows)
