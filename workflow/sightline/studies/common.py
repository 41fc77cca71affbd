"""Kernels and statistics shared by the Monte Carlo engines.

The kernels are closed forms of the estimators in :mod:`sightline.intersect` (same maths,
fewer temporaries) so that tens of millions of draws fit the time budget; the tests check them
against ``intersect_bearings_2d`` / ``intersect_ls`` / ``uncertainty.weighted_ls``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import stats

from sightline.uncertainty import VAR_FLOOR_M2

#: |sin| of the angle between two lines below which they count as parallel.
PARALLEL_SIN_TOL = 1e-12


class Pairs2D(NamedTuple):
    """C two-observer 2-D configurations, both observers with the same noise.

    Headings are degrees clockwise from +y (the report's Chapter 5 convention).
    """

    pa: NDArray  # (C, 2) true position of observer A, m
    ha_deg: NDArray  # (C,) true heading of A, deg
    pb: NDArray  # (C, 2) true position of observer B, m
    hb_deg: NDArray  # (C,) true heading of B, deg
    sigma_pos_m: NDArray  # (C,) position noise per axis, m
    sigma_heading_deg: NDArray  # (C,) heading noise, deg


def grid(start: float, stop: float, step: float) -> NDArray[np.float64]:
    """Inclusive arithmetic grid ``start, start + step, ..., stop`` (rounded to 1e-9)."""
    n = int(np.floor((stop - start) / step + 1e-9)) + 1
    if n < 1:
        raise ValueError(f"empty grid: start {start}, stop {stop}, step {step}")
    return np.round(start + step * np.arange(n), 9)


def unit_2d(az_rad: ArrayLike) -> NDArray[np.float64]:
    """Unit vectors (..., 2) of azimuths (rad, clockwise from north): (sin az, cos az)."""
    az = np.asarray(az_rad, dtype=np.float64)
    return np.stack([np.sin(az), np.cos(az)], axis=-1)


def unit_3d(az_rad: ArrayLike, el_rad: ArrayLike) -> NDArray[np.float64]:
    """Unit vectors (..., 3) of azimuth / elevation (rad)."""
    az, el = np.broadcast_arrays(np.asarray(az_rad, float), np.asarray(el_rad, float))
    ce = np.cos(el)
    return np.stack([ce * np.sin(az), ce * np.cos(az), np.sin(el)], axis=-1)


def noisy_sincos(angle_deg: ArrayLike, sigma_deg: ArrayLike, z: NDArray) -> tuple[NDArray, NDArray]:
    """``sin`` and ``cos`` (C, N) of noisy angles ``angle + sigma * z`` (degrees).

    Parameters
    ----------
    angle_deg, sigma_deg : array_like, shape (C,)
        True angles and noise standard deviations of C configurations, deg.
    z : ndarray, shape (N,)
        Standard-normal draws (shared by the configurations).

    Notes
    -----
    Uses ``sin(a + d) = sin a cos d + cos a sin d``: configurations sharing a sigma share
    ``sin/cos(sigma z)``, so the trigonometry costs O(N) per distinct sigma, not O(C N).
    """
    a = np.radians(np.atleast_1d(np.asarray(angle_deg, float)))
    sig = np.broadcast_to(np.asarray(sigma_deg, float), a.shape)
    sin_out = np.empty((a.size, z.size))
    cos_out = np.empty((a.size, z.size))
    for s in np.unique(sig):
        idx = np.flatnonzero(sig == s)
        dz = np.radians(s) * z
        sd, cd = np.sin(dz), np.cos(dz)
        sa, ca = np.sin(a[idx])[:, None], np.cos(a[idx])[:, None]
        sin_out[idx] = sa * cd + ca * sd
        cos_out[idx] = ca * cd - sa * sd
    return sin_out, cos_out


def intersect_two_2d(
    pa: NDArray, ua: NDArray, pb: NDArray, ub: NDArray
) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Intersection of two 2-D lines ``pa + ra ua = pb + rb ub`` (unit directions).

    Returns
    -------
    point (..., 2), range_a (...), range_b (...), parallel (...) bool
        Point and ranges are NaN where the lines are parallel.
    """
    d = pb - pa
    cross = ua[..., 0] * ub[..., 1] - ua[..., 1] * ub[..., 0]
    parallel = np.abs(cross) < PARALLEL_SIN_TOL
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(parallel, np.nan, 1.0 / cross)
    ra = (d[..., 0] * ub[..., 1] - d[..., 1] * ub[..., 0]) * inv
    rb = (d[..., 0] * ua[..., 1] - d[..., 1] * ua[..., 0]) * inv
    return pa + ra[..., None] * ua, ra, rb, parallel


def closest_points_two_3d(
    pa: NDArray, ua: NDArray, pb: NDArray, ub: NDArray
) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray]:
    """Closest points of two 3-D lines (unit directions): the ends of their common perpendicular.

    Returns
    -------
    ca (..., 3), cb (..., 3), s (...), t (...), parallel (...)
        ``ca = pa + s ua`` and ``cb = pb + t ub``. The (weighted) least-squares point of the two
        lines lies on the segment: ``(w_a ca + w_b cb) / (w_a + w_b)``.
    """
    w0 = pa - pb
    b = np.einsum("...i,...i->...", ua, ub)
    d = np.einsum("...i,...i->...", ua, w0)
    e = np.einsum("...i,...i->...", ub, w0)
    den = 1.0 - b * b
    parallel = den < PARALLEL_SIN_TOL**2
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(parallel, np.nan, 1.0 / den)
    s = (b * e - d) * inv
    t = (e - b * d) * inv
    return pa + s[..., None] * ua, pb + t[..., None] * ub, s, t, parallel


def ls_point(a: NDArray, u: NDArray, w: NDArray | None = None) -> tuple[NDArray, NDArray, NDArray]:
    """Weighted least-squares point of K lines in 2-D or 3-D (Eq. 2-25..2-29).

    Parameters
    ----------
    a : ndarray, shape (..., K, D)
        Points on the lines, m.
    u : ndarray, shape (..., K, D)
        Unit directions.
    w : ndarray, shape (..., K), optional
        Line weights (1 when absent).

    Returns
    -------
    point (..., D), ranges (..., K), singular (...)
        ``ranges`` are the signed distances along each line to the foot of the point
        (negative: behind the observer); NaN where the normal matrix is singular.
    """
    dim, k = a.shape[-1], a.shape[-2]
    if w is None:
        w = np.ones(a.shape[:-1])
    if dim == 3 and k == 2:
        ca, cb, _, _, singular = closest_points_two_3d(
            a[..., 0, :], u[..., 0, :], a[..., 1, :], u[..., 1, :]
        )
        wa, wb = w[..., 0:1], w[..., 1:2]
        p = (wa * ca + wb * cb) / (wa + wb)
    elif dim == 2:
        nrm = np.stack([u[..., 1], -u[..., 0]], axis=-1)
        m = np.einsum("...k,...ki,...kj->...ij", w, nrm, nrm)
        rhs = np.einsum("...k,...ki,...kj,...kj->...i", w, nrm, nrm, a)
        det = m[..., 0, 0] * m[..., 1, 1] - m[..., 0, 1] * m[..., 1, 0]
        scale = np.einsum("...k->...", w)
        singular = np.abs(det) < (PARALLEL_SIN_TOL * scale) ** 2
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = np.where(singular, np.nan, 1.0 / det)
        p = np.stack(
            [
                (m[..., 1, 1] * rhs[..., 0] - m[..., 0, 1] * rhs[..., 1]) * inv,
                (m[..., 0, 0] * rhs[..., 1] - m[..., 1, 0] * rhs[..., 0]) * inv,
            ],
            axis=-1,
        )
    else:
        proj = np.eye(dim) - u[..., :, None] * u[..., None, :]
        m = np.einsum("...k,...kij->...ij", w, proj)
        rhs = np.einsum("...k,...kij,...kj->...i", w, proj, a)
        lam = np.linalg.eigvalsh(m)
        singular = ~(lam[..., 0] > 1e-12 * lam[..., -1])
        safe = np.where(singular[..., None, None], np.eye(dim), m)
        p = np.linalg.solve(safe, rhs[..., None])[..., 0]
        p = np.where(singular[..., None], np.nan, p)
    ranges = np.einsum("...ki,...ki->...k", p[..., None, :] - a, u)
    return p, ranges, singular


def weighted_ls_point(
    a: NDArray, u: NDArray, sigma_angle_rad: ArrayLike, sigma_pos_m: ArrayLike
) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray]:
    """Unweighted LS point, then once more with weights ``1 / (r^2 s_angle^2 + s_pos^2)``.

    The same estimator as :func:`sightline.uncertainty.weighted_ls` (2-D or 3-D).

    Returns
    -------
    p0 (..., D), ranges0 (..., K), p1 (..., D), ranges1 (..., K), singular (...)
        Unweighted and weighted points and their signed ranges.
    """
    p0, r0, sing0 = ls_point(a, u)
    dist = np.linalg.norm(p0[..., None, :] - a, axis=-1)
    sa = np.asarray(sigma_angle_rad, dtype=np.float64)
    sp = np.asarray(sigma_pos_m, dtype=np.float64)
    w = 1.0 / (dist**2 * sa**2 + sp**2 + VAR_FLOOR_M2)
    w = w / np.max(w, axis=-1, keepdims=True)
    p1, r1, sing1 = ls_point(a, u, w)
    return p0, r0, p1, r1, sing0 | sing1


# --------------------------------------------------------------------------------------------
# the bound drawn as a mean radial error
# --------------------------------------------------------------------------------------------


def gaussian_mean_norm(cov: ArrayLike, n_dirs: int = 256) -> NDArray[np.float64]:
    """Mean Euclidean norm ``E|x|`` of ``x ~ N(0, cov)`` for 2-D or 3-D covariances.

    Parameters
    ----------
    cov : array_like, shape (..., D, D), D in {2, 3}
        Covariance, m^2.
    n_dirs : int
        Quadrature directions (2-D: equally spaced on the circle, spectrally accurate;
        3-D: a Fibonacci sphere of ``n_dirs**2 // 16`` points, accurate to ~1e-5 relative).

    Returns
    -------
    ndarray, shape (...)
        ``E|x| = E|z| * mean_dir sqrt(w^T cov w)`` with ``z`` standard normal and ``w`` uniform
        on the unit sphere (``|z|`` and ``z/|z|`` are independent): ``E|z| = sqrt(pi/2)`` in
        2-D and ``2 sqrt(2/pi)`` in 3-D. Used to draw the Cramer-Rao bound on mean-radial-error
        plots (the mean radial error of a Gaussian estimator at the bound).
    """
    c = np.asarray(cov, dtype=np.float64)
    dim = c.shape[-1]
    if dim == 2:
        t = (np.arange(n_dirs) + 0.5) * (2 * np.pi / n_dirs)
        w = np.stack([np.cos(t), np.sin(t)], axis=-1)
        scale = np.sqrt(np.pi / 2)
    elif dim == 3:
        m = max(n_dirs**2 // 16, 64)
        i = np.arange(m) + 0.5
        zc = 1 - 2 * i / m
        phi = np.pi * (1 + 5**0.5) * i
        rc = np.sqrt(1 - zc**2)
        w = np.stack([rc * np.cos(phi), rc * np.sin(phi), zc], axis=-1)
        scale = 2 * np.sqrt(2 / np.pi)
    else:
        raise ValueError(f"covariance must be 2 x 2 or 3 x 3; got {c.shape}")
    quad = np.einsum("di,...ij,dj->...d", w, c, w)
    return scale * np.mean(np.sqrt(np.clip(quad, 0.0, None)), axis=-1)


# --------------------------------------------------------------------------------------------
# statistics with standard errors (the Monte Carlo interval is estimate +- z * se)
# --------------------------------------------------------------------------------------------


def z_of(level: float) -> float:
    """Two-sided normal quantile of a confidence level (0.95 -> 1.96)."""
    return float(stats.norm.ppf(0.5 + level / 2.0))


def _count(x: NDArray, axis: int = -1) -> NDArray:
    return np.sum(np.isfinite(x), axis=axis)


def mean_se(x: NDArray, axis: int = -1) -> tuple[NDArray, NDArray]:
    """NaN-aware mean and its standard error along ``axis``."""
    n = _count(x, axis)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.nanmean(x, axis=axis), np.nanstd(x, axis=axis, ddof=1) / np.sqrt(n)


def std_se(x: NDArray, axis: int = -1) -> tuple[NDArray, NDArray]:
    """NaN-aware sample standard deviation (ddof 1) and its standard error.

    The SE comes from the variance of the squared deviations, ``se(s^2) = sd((x - m)^2)/sqrt(n)``
    and ``se(s) = se(s^2) / (2 s)``: valid for any kurtosis (heavy tails widen it).
    """
    n = _count(x, axis)
    m = np.nanmean(x, axis=axis, keepdims=True)
    q = (x - m) ** 2
    var = np.nansum(q, axis=axis) / (n - 1)
    s = np.sqrt(var)
    with np.errstate(invalid="ignore", divide="ignore"):
        se = np.nanstd(q, axis=axis, ddof=1) / np.sqrt(n) / (2 * s)
    return s, se


def total_sigma_se(x: NDArray, y: NDArray, z: NDArray | None = None, axis: int = -1):
    """``sqrt(s_x^2 + s_y^2 [+ s_z^2])`` (the report's overall standard deviation) and its SE."""
    comps = [x, y] if z is None else [x, y, z]
    n = _count(x, axis)
    q = sum((c - np.nanmean(c, axis=axis, keepdims=True)) ** 2 for c in comps)
    var = np.nansum(q, axis=axis) / (n - 1)
    s = np.sqrt(var)
    with np.errstate(invalid="ignore", divide="ignore"):
        se = np.nanstd(q, axis=axis, ddof=1) / np.sqrt(n) / (2 * s)
    return s, se


def rms_se(x: NDArray, axis: int = -1) -> tuple[NDArray, NDArray]:
    """NaN-aware root mean square and its SE (``se(ms) / (2 rms)``)."""
    n = _count(x, axis)
    q = x**2
    ms = np.nanmean(q, axis=axis)
    r = np.sqrt(ms)
    with np.errstate(invalid="ignore", divide="ignore"):
        se = np.nanstd(q, axis=axis, ddof=1) / np.sqrt(n) / (2 * r)
    return r, np.where(r > 0, se, 0.0)


def radial_stats(err: NDArray, axis: int = -1) -> dict[str, NDArray]:
    """Report-style statistics of an error cloud ``err`` (..., N, D) (NaN rows excluded).

    Returns per batch element: ``n``, mean and SE of each axis error, per-axis sigma (SE),
    overall sigma (SE), per-axis RMS about the truth (SE), mean radial error (the report's
    "mean RMS error", Eq. 5-1) (SE), RMS radial error (SE), median (= CEP50) and CEP95.
    """
    names = "xyz"[: err.shape[-1]]
    radial = np.linalg.norm(err, axis=-1)
    out: dict[str, NDArray] = {"n": _count(radial, -1)}
    for i, c in enumerate(names):
        m, se = mean_se(err[..., i])
        out[f"mean_{c}_err_m"], out[f"mean_{c}_err_se_m"] = m, se
        s, se = std_se(err[..., i])
        out[f"sigma_{c}_m"], out[f"sigma_{c}_se_m"] = s, se
        r, se = rms_se(err[..., i])
        out[f"rms_{c}_m"], out[f"rms_{c}_se_m"] = r, se
    comps = [err[..., i] for i in range(err.shape[-1])]
    out["sigma_m"], out["sigma_se_m"] = total_sigma_se(*comps)
    out["mean_radial_m"], out["mean_radial_se_m"] = mean_se(radial)
    out["rms_m"], out["rms_se_m"] = rms_se(radial)
    q = np.nanquantile(radial, [0.5, 0.95], axis=-1)
    out["median_radial_m"], out["cep95_m"] = q[0], q[1]
    return out


def ks_normal(x: NDArray) -> float:
    """Kolmogorov-Smirnov distance of a sample to the normal of its own mean and sd."""
    v = x[np.isfinite(x)]
    return float(stats.kstest(v, "norm", args=(np.mean(v), np.std(v, ddof=1))).statistic)


def rayleigh_scale(d: NDArray) -> float:
    """Maximum-likelihood Rayleigh scale ``sqrt(mean(d^2) / 2)`` of radial errors."""
    v = d[np.isfinite(d)]
    return float(np.sqrt(np.mean(v**2) / 2.0))


def ks_rayleigh(d: NDArray) -> float:
    """KS distance of radial errors to their maximum-likelihood Rayleigh fit."""
    v = d[np.isfinite(d)]
    return float(stats.kstest(v, "rayleigh", args=(0.0, rayleigh_scale(v))).statistic)
