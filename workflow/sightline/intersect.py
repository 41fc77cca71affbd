"""Intersection of lines of sight: the report's 2-D closed form, a direct linear solve, and
the 3-D least-squares closest point of N lines (report Section 2.1.2).

All functions are vectorised: leading dimensions are epochs (Monte Carlo draws, time steps).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

# Status bits of a 2-D solution (combine with |).
OK = 0
PARALLEL = 1  # the two lines are parallel or anti-parallel: no intersection (NaN)
BEHIND_A = 2  # the solution lies behind observer A (negative range along A's line)
BEHIND_B = 4  # the solution lies behind observer B

#: Lines whose |sin(angle between them)| is below this are treated as parallel.
PARALLEL_SIN_TOL = 1e-12


class Intersection2D(NamedTuple):
    """A batch of 2-D intersections; every field has the batch shape (...)."""

    x_m: NDArray[np.float64]
    y_m: NDArray[np.float64]
    range_a_m: NDArray[np.float64]  # signed distance from A along its line (< 0: behind)
    range_b_m: NDArray[np.float64]
    status: NDArray[np.uint8]  # OK | PARALLEL | BEHIND_A | BEHIND_B


def status_reason(status: int) -> str:
    """Human-readable reason for a status code (``"ok"`` when none)."""
    if status & PARALLEL:
        return "parallel or anti-parallel lines of sight: no intersection"
    parts = [
        name
        for bit, name in ((BEHIND_A, "behind observer A"), (BEHIND_B, "behind observer B"))
        if status & bit
    ]
    return ", ".join(parts) if parts else "ok"


def _status(range_a: NDArray, range_b: NDArray, parallel: NDArray) -> NDArray[np.uint8]:
    s = np.where(parallel, PARALLEL, OK).astype(np.uint8)
    s |= np.where(~parallel & (range_a < 0), BEHIND_A, OK).astype(np.uint8)
    s |= np.where(~parallel & (range_b < 0), BEHIND_B, OK).astype(np.uint8)
    return s


def intersect_2d_law_of_sines(
    x_a: ArrayLike,
    y_a: ArrayLike,
    theta_a_deg: ArrayLike,
    x_b: ArrayLike,
    y_b: ArrayLike,
    theta_b_deg: ArrayLike,
) -> Intersection2D:
    """The report's closed-form 2-D intersection (law of sines, Eq. 2-1..2-15).

    Parameters
    ----------
    x_a, y_a, x_b, y_b : array_like, shape (...)
        Observer positions, m.
    theta_a_deg, theta_b_deg : array_like, shape (...)
        Line-of-sight angles, degrees counter-clockwise from +x (the report's Section 2.1.2
        convention; use ``geodesy.azimuth_to_theta_deg`` for compass azimuths).

    Returns
    -------
    Intersection2D
        With NaN position where the lines are parallel.

    Notes
    -----
    The observers are relabelled so that B lies on the +x side of A, as the report requires.
    Signed angles make Eq. 2-8/2-9 exact for every geometry (a negative d_A or d_B means the
    solution lies behind that observer). Eq. 2-15 of the report prints ``+ X_A``; the
    intersection's y is ``d_A sin(theta_A) + Y_A``, which is what is implemented.
    """
    xa, ya, ta, xb, yb, tb = np.broadcast_arrays(
        *(np.asarray(v, dtype=np.float64) for v in (x_a, y_a, theta_a_deg, x_b, y_b, theta_b_deg))
    )
    swap = xb < xa
    x1, y1, t1 = np.where(swap, xb, xa), np.where(swap, yb, ya), np.where(swap, tb, ta)
    x2, y2, t2 = np.where(swap, xa, xb), np.where(swap, ya, yb), np.where(swap, ta, tb)
    t1r, t2r = np.radians(t1), np.radians(t2)
    base = np.hypot(x2 - x1, y2 - y1)  # Eq. 2-2
    with np.errstate(invalid="ignore", divide="ignore"):
        # Eq. 2-3, Delta = asin(dY / BASE), evaluated as atan2(dY, dX): identical for dX >= 0
        # (guaranteed by the relabelling), but accurate when the baseline is near vertical
        # (asin loses ~sqrt(eps) there) and defined when the observers coincide (BASE = 0).
        delta = np.arctan2(y2 - y1, x2 - x1)
        theta_b0 = np.pi - t2r  # Eq. 2-1: B's line against the -x axis
        th_a = t1r - delta  # Eq. 2-4
        th_b = theta_b0 + delta  # Eq. 2-5
        th_c = np.pi - th_a - th_b  # Eq. 2-6
        sin_c = np.sin(th_c)
        parallel = np.abs(sin_c) < PARALLEL_SIN_TOL
        d1 = np.where(parallel, np.nan, base * np.sin(th_b) / sin_c)  # Eq. 2-8
        d2 = np.where(parallel, np.nan, base * np.sin(th_a) / sin_c)  # Eq. 2-9
    xi = d1 * np.cos(t1r) + x1  # Eq. 2-12
    yi = d1 * np.sin(t1r) + y1  # Eq. 2-15 (with Y_A; the report prints X_A)
    ra, rb = np.where(swap, d2, d1), np.where(swap, d1, d2)
    return Intersection2D(xi, yi, ra, rb, _status(ra, rb, parallel))


def intersect_2d_linear(
    p_a: ArrayLike, u_a: ArrayLike, p_b: ArrayLike, u_b: ArrayLike
) -> Intersection2D:
    """2-D intersection of two lines by a direct linear solve (Cramer's rule).

    Parameters
    ----------
    p_a, p_b : array_like, shape (..., 2)
        Points on the lines (observer positions), m.
    u_a, u_b : array_like, shape (..., 2)
        Line directions (need not be unit; ranges are in units of |u|).

    Returns
    -------
    Intersection2D
        Solves ``p_a + r_a u_a = p_b + r_b u_b``.
    """
    pa, ua, pb, ub = (np.asarray(v, dtype=np.float64) for v in (p_a, u_a, p_b, u_b))
    d = pb - pa
    cross = ua[..., 0] * ub[..., 1] - ua[..., 1] * ub[..., 0]
    norm = np.hypot(ua[..., 0], ua[..., 1]) * np.hypot(ub[..., 0], ub[..., 1])
    parallel = np.abs(cross) < PARALLEL_SIN_TOL * norm
    with np.errstate(invalid="ignore", divide="ignore"):
        ra = np.where(parallel, np.nan, (d[..., 0] * ub[..., 1] - d[..., 1] * ub[..., 0]) / cross)
        rb = np.where(parallel, np.nan, (d[..., 0] * ua[..., 1] - d[..., 1] * ua[..., 0]) / cross)
    x = pa[..., 0] + ra * ua[..., 0]
    y = pa[..., 1] + ra * ua[..., 1]
    return Intersection2D(x, y, ra, rb, _status(ra, rb, parallel))


def intersect_bearings_2d(
    p_a: ArrayLike, az_a_deg: ArrayLike, p_b: ArrayLike, az_b_deg: ArrayLike
) -> Intersection2D:
    """2-D intersection of two compass bearings.

    ``p_a``, ``p_b`` are ENU east/north positions (..., 2) in m; ``az_a_deg``, ``az_b_deg``
    azimuths (...) in degrees clockwise from north. Ranges are in metres along each bearing.
    """
    az_a, az_b = np.radians(np.asarray(az_a_deg, float)), np.radians(np.asarray(az_b_deg, float))
    u_a = np.stack([np.sin(az_a), np.cos(az_a)], axis=-1)
    u_b = np.stack([np.sin(az_b), np.cos(az_b)], axis=-1)
    return intersect_2d_linear(p_a, u_a, p_b, u_b)


class LeastSquares3D(NamedTuple):
    """A batch of least-squares intersections of K lines; E = batch (epochs)."""

    point_m: NDArray[np.float64]  # (E, 3) the closest point p
    condition: NDArray[np.float64]  # (E,) condition number of R (Eq. 2-25)
    distance_m: NDArray[np.float64]  # (E, K) perpendicular distance from p to each line
    range_m: NDArray[np.float64]  # (E, K) signed distance along each line to the foot of p


def intersect_ls(
    points_m: ArrayLike, directions: ArrayLike, weights: ArrayLike | None = None
) -> LeastSquares3D:
    """Least-squares closest point of K >= 2 lines (Eq. 2-16..2-32), batched over epochs.

    Parameters
    ----------
    points_m : array_like, shape (E, K, 3) or (K, 3)
        A point on each line (the observers' positions, ``a_j``), m.
    directions : array_like, shape (E, K, 3) or (K, 3)
        Line directions ``n_j``; normalised here (Eq. 2-17).
    weights : array_like, shape (E, K) or (K,), optional
        Weight of each line's squared distance (1 when absent), e.g. the inverse of its
        perpendicular error variance.

    Returns
    -------
    LeastSquares3D
        ``p = R^+ q`` with ``R = sum_j w_j (u_j u_j^T - I)`` (Eq. 2-25) and
        ``q = sum_j w_j (u_j u_j^T - I) a_j`` (Eq. 2-26), the Moore-Penrose pseudo-inverse
        (Eq. 2-29), which also gives the minimum-norm answer when R is singular.
    """
    a = np.asarray(points_m, dtype=np.float64)
    n = np.asarray(directions, dtype=np.float64)
    single = a.ndim == 2
    if single:
        a, n = a[None], n[None]
    if a.shape != n.shape or a.shape[-1] != 3 or a.shape[-2] < 2:
        raise ValueError(
            f"points and directions must both be (E, K>=2, 3); got {a.shape} and {n.shape}"
        )
    u = n / np.linalg.norm(n, axis=-1, keepdims=True)  # Eq. 2-17
    w = (
        np.ones(a.shape[:-1])
        if weights is None
        else np.broadcast_to(np.asarray(weights, float), a.shape[:-1])
    )
    m = u[..., :, None] * u[..., None, :] - np.eye(3)  # (E, K, 3, 3): u u^T - I
    r = np.einsum("ek,ekij->eij", w, m)  # Eq. 2-25
    q = np.einsum("ek,ekij,ekj->ei", w, m, a)  # Eq. 2-26
    p = np.einsum("eij,ej->ei", np.linalg.pinv(r), q)  # Eq. 2-29
    cond = np.linalg.cond(r)
    d = p[:, None, :] - a  # (E, K, 3)
    t = np.einsum("eki,eki->ek", d, u)
    perp = d - t[..., None] * u
    dist = np.linalg.norm(perp, axis=-1)
    out = LeastSquares3D(p, cond, dist, t)
    if single:
        out = LeastSquares3D(p[0], cond[0], dist[0], t[0])
    return out
