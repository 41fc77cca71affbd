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
from sightline.studies import blocks as B
from sightline.studies import moments as M
from sightline.studies.common import unit_2d, unit_3d, weighted_ls_point
from sightline.studies.mc2d import Tables, kernels
from sightline.uncertainty import crlb_bearing_2d, crlb_bearing_3d

#: The estimators compared; each (layout, angle) has one sums row per estimator.
ESTIMATORS = ("unweighted", "weighted")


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
    """Unweighted and weighted LS points of noisy draws of one layout (or of several, ``...``).

    Parameters
    ----------
    points : (..., K, D) true observer positions, m; az_deg, el_deg : (..., K) true pointing,
        deg (a leading shape, e.g. the angles of a layout, shares the draws).
    z : (N, K * (D + 2)) standard-normal draws (per observer: D position, azimuth, elevation).

    Returns
    -------
    p_unweighted (..., N, D), p_weighted (..., N, D), singular (..., N), behind (..., N)
        Draws whose normal matrix is singular, and the others whose unweighted or weighted
        solution lies behind an observer; both are excluded from the statistics.
    """
    k, dims = points.shape[-2:]
    zz = z.reshape(z.shape[0], k, dims + 2)
    a = points[..., None, :, :] + sigma_pos_m * zz[..., :dims]
    sig_ang = np.radians(sigma_angle_deg)
    az = np.radians(az_deg)[..., None, :] + sig_ang * zz[..., dims]
    if dims == 2:
        u = unit_2d(az)
    else:
        u = unit_3d(az, np.radians(el_deg)[..., None, :] + sig_ang * zz[..., dims + 1])
    p0, r0, p1, r1, singular = weighted_ls_point(a, u, sig_ang, sigma_pos_m)
    ahead = np.all(r0 >= 0, axis=-1) & np.all(r1 >= 0, axis=-1)
    return p0, p1, singular, ~singular & ~ahead


def _configurations(cfg: Efficiency) -> list[tuple[Layout, float]]:
    """Every (layout, angle) in table order; sums row ``2 i + e`` is estimator ``e`` of ``i``."""
    return [(layout, float(ang)) for layout in cfg.layouts for ang in cfg.angles_deg]


def efficiency_chunk(cfg: Efficiency, blocks: range) -> dict[str, pl.DataFrame]:
    """Sums (table ``sums``, 3-D; 2-D layouts with z = 0) of both estimators in ``blocks``.

    Each layout draws ``K (D + 2)`` standard normals per draw from the block's generator; its
    angles share them.
    """
    target = np.asarray(cfg.target_m, float)
    sp, sa = float(cfg.sigma_position_m), float(cfg.sigma_angle_deg)
    angles = [float(a) for a in cfg.angles_deg]
    n_cfg = 2 * len(cfg.layouts) * len(angles)
    r_ref = np.ones(n_cfg)
    hist, ext = kernels().new_histogram(n_cfg)  # not kept: the study reports no quantiles
    frames = []
    for b in blocks:
        size = B.block_size(int(cfg.iterations), int(cfg.block_draws), b)
        # rows (layout, angle, estimator), as _configurations (sums row 2 i + e)
        err = np.zeros((len(cfg.layouts), len(angles), 2, size, 3))
        counts = np.zeros((len(cfg.layouts), len(angles), 2, 3), np.int64)
        for i, layout in enumerate(cfg.layouts):
            dims, k = int(layout.dims), len(layout.ranges_m)
            z = B.block_normals(int(cfg.seed), b, size, k * (dims + 2))
            geo = [layout_geometry(layout, ang, target) for ang in angles]
            pts, az, el = (np.stack([g[j] for g in geo]) for j in range(3))
            p0, p1, singular, behind = simulate_layout(pts, az, el, sp, sa, z)
            bad = (singular | behind)[..., None]
            for e, p in enumerate((p0, p1)):
                err[i, :, e, :, :dims] = np.where(bad, np.nan, p - target[:dims])
                counts[i, :, e, 1] = behind.sum(axis=-1)
                counts[i, :, e, 2] = singular.sum(axis=-1)
        n, sums = kernels().error_sums(err.reshape(n_cfg, size, 3), r_ref, hist, ext)
        counts = counts.reshape(n_cfg, 3)
        counts[:, 0] = n
        frames.append(M.sums_frame(b, counts, sums, 3))
    return {"sums": pl.concat(frames) if frames else M.empty_sums(3)}


def efficiency_gather(cfg: Efficiency, tables: Tables) -> pl.DataFrame:
    """The efficiency table from the chunks' sums (see :func:`efficiency`)."""
    target = np.asarray(cfg.target_m, float)
    sp, sa = float(cfg.sigma_position_m), float(cfg.sigma_angle_deg)
    lo, hi = (float(v) for v in cfg.efficient_angle_range_deg)
    max_ratio = float(cfg.max_ratio)
    total = B.n_blocks(int(cfg.iterations), int(cfg.block_draws))
    n, counts, sums = M.fold_sums(pl.concat(list(tables["sums"])), total, 3, "efficiency")
    st = M.stats_from_sums(n, sums, 3)
    rows = []
    for i, (layout, ang) in enumerate(_configurations(cfg)):
        dims, k = int(layout.dims), len(layout.ranges_m)
        pts, _, _ = layout_geometry(layout, ang, target)
        tgt = target[:dims]
        if dims == 2:
            crlb = crlb_bearing_2d(tgt, pts, np.radians(sa), sp**2).rmse_m
        else:
            crlb = crlb_bearing_3d(tgt, pts, np.radians(sa), np.radians(sa), sp**2).rmse_m
        crlb = float(crlb)
        r0, r1 = float(st["rms_m"][2 * i]), float(st["rms_m"][2 * i + 1])
        rows.append(
            {
                "configuration": f"{layout.name}_{ang:g}deg",
                "layout": str(layout.name),
                "dims": dims,
                "n_observers": k,
                "angle_deg": ang,
                "n_total": int(cfg.iterations),
                "n_excluded": int(counts[2 * i, 1] + counts[2 * i, 2]),
                "rmse_unweighted_m": r0,
                "rmse_unweighted_se_m": float(st["rms_se_m"][2 * i]),
                "rmse_weighted_m": r1,
                "rmse_weighted_se_m": float(st["rms_se_m"][2 * i + 1]),
                "crlb_m": crlb,
                "ratio_unweighted": r0 / crlb,
                "ratio_weighted": r1 / crlb,
                "in_angle_range": lo <= ang <= hi,
                "meets_bound": r1 / crlb <= max_ratio,
            }
        )
    return pl.DataFrame(rows)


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
    return B.run_in_process(efficiency_chunk, efficiency_gather, cfg)
