"""Uncertainty of intersections of lines of sight: first-order covariance, the Cramer-Rao lower
bound, a weighted least-squares estimator, error ellipses and robust statistics.

Shared by the Monte Carlo studies (report Chapter 5) and the field stage. Every function is
vectorised over leading batch dimensions ``(...)`` (Monte Carlo configurations, epochs).

Conventions (README "Conventions"): ENU metres; azimuth clockwise from north (the report's
Chapter 5 "heading with respect to the positive y-axis"); elevation positive up; angles in
degrees at interfaces and radians inside, as the argument names say.

The measurement model used throughout
-------------------------------------
Observer ``j`` stands at the true position ``p_j`` and reports a noisy position
``p~_j = p_j + e_j`` with ``e_j ~ N(0, S_j)`` and a noisy bearing (azimuth ``az_j``, and in 3-D
elevation ``el_j``) of the true direction from ``p_j`` to the target ``x``, with independent
zero-mean Gaussian angle errors. A line is built from the noisy position and bearing.

To first order, the displacement of line ``j`` perpendicular to itself at the target (range
``r_j``) is Gaussian with the *equivalent perpendicular covariance*

    C_j = r_j^2 diag(cos^2(el_j) var_az_j, var_el_j) + B_j^T S_j B_j        (2 x 2; 1 x 1 in 2-D)

where ``B_j = [h_j, v_j]`` holds the unit vectors of increasing azimuth and elevation. This is
the 3-D form of the "range^2 sigma_angle^2 + sigma_position^2" of the weighted estimator.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from sightline.intersect import LeastSquares3D, intersect_bearings_2d, intersect_ls

#: Floor added to perpendicular variances (m^2) so that noise-free lines (infinite information)
#: stay finite; 1e-12 m^2 is (1 micrometre)^2, far below any physical error.
VAR_FLOOR_M2 = 1e-12

#: In the bounds, a line's perpendicular variance is also floored at this fraction of the
#: largest line's, so that a noise-free line next to noisy ones keeps the information matrix
#: invertible in float64 (its effect on the bound is below 1e-5 relative).
VAR_FLOOR_REL = 1e-10

#: Matrices whose smallest/largest eigenvalue ratio is below this are treated as singular.
SINGULAR_RCOND = 1e-14


class BearingCRLB(NamedTuple):
    """Cramer-Rao lower bound of a bearing-only localisation; batch shape (...)."""

    cov_m2: NDArray[np.float64]  # (..., D, D) bound on the covariance of any unbiased estimator
    rmse_m: NDArray[np.float64]  # (...) sqrt(trace(cov_m2)): bound on the RMS radial error


# --------------------------------------------------------------------------------------------
# small batched linear-algebra helpers
# --------------------------------------------------------------------------------------------


def _as_cov(cov: ArrayLike, dim: int) -> NDArray[np.float64]:
    """A covariance argument as (..., dim, dim) matrices.

    A scalar or an array whose last two axes are not ``(dim, dim)`` is an isotropic variance
    (``var * I``), broadcast over the batch; otherwise the array holds full matrices.
    """
    c = np.asarray(cov, dtype=np.float64)
    if c.ndim >= 2 and c.shape[-2:] == (dim, dim):
        return c
    return c[..., None, None] * np.eye(dim)


def cov_from_sigmas(sigmas: ArrayLike) -> NDArray[np.float64]:
    """Diagonal covariance matrices (..., D, D) from per-axis standard deviations (..., D)."""
    s = np.asarray(sigmas, dtype=np.float64)
    return s[..., :, None] * np.eye(s.shape[-1]) * s[..., None, :]


def _inv_spd(m: NDArray[np.float64]) -> NDArray[np.float64]:
    """Inverse of symmetric positive (semi-)definite matrices (..., D, D); NaN where singular."""
    lam = np.linalg.eigvalsh(m)
    singular = ~(lam[..., 0] > SINGULAR_RCOND * np.abs(lam[..., -1]))
    safe = np.where(singular[..., None, None], np.eye(m.shape[-1]), m)
    inv = np.linalg.inv(safe)
    inv = 0.5 * (inv + np.swapaxes(inv, -1, -2))
    return np.where(singular[..., None, None], np.nan, inv)


def _azel_basis(u: NDArray[np.float64]) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Azimuth, elevation and the unit vectors of increasing az / el of unit vectors (..., 3).

    Returns ``az (...)``, ``el (...)`` in radians, ``h (..., 3)`` = d u / d az / cos(el) and
    ``v (..., 3)`` = d u / d el.
    """
    az = np.arctan2(u[..., 0], u[..., 1])
    el = np.arctan2(u[..., 2], np.hypot(u[..., 0], u[..., 1]))
    sa, ca, se, ce = np.sin(az), np.cos(az), np.sin(el), np.cos(el)
    h = np.stack([ca, -sa, np.zeros_like(az)], axis=-1)
    v = np.stack([-se * sa, -se * ca, ce], axis=-1)
    return az, el, h, v


# --------------------------------------------------------------------------------------------
# 2-D intersection: Jacobian and first-order covariance (report Section 5.1.4)
# --------------------------------------------------------------------------------------------


def intersection_2d_jacobian(
    p_a: ArrayLike, az_a_deg: ArrayLike, p_b: ArrayLike, az_b_deg: ArrayLike
) -> NDArray[np.float64]:
    """Analytic Jacobian of the 2-D intersection of two bearings (report Eq. 5-5).

    Parameters
    ----------
    p_a, p_b : array_like, shape (..., 2)
        Observer positions (east, north), m.
    az_a_deg, az_b_deg : array_like, shape (...)
        Bearings, degrees clockwise from north.

    Returns
    -------
    ndarray, shape (..., 2, 6)
        ``d(x_i, y_i) / d(x_a, y_a, az_a_rad, x_b, y_b, az_b_rad)``; NaN for parallel lines.

    Notes
    -----
    With ``u = (sin az, cos az)`` and ``n = du/daz = (cos az, -sin az)``, the intersection ``p``
    solves ``F_j = n_j . (p - p_j) = 0`` for j = a, b, i.e. ``N p = c`` with rows ``n_j``. By
    the implicit-function theorem ``dp = -N^-1 dF``; ``dF_j/dp_j = -n_j`` and
    ``dF_j/daz_j = -u_j . (p - p_j) = -r_j`` (``r_j`` the signed range), so
    ``dp/dp_j = N^-1 e_j n_j^T`` and ``dp/daz_j = r_j N^-1 e_j``. The report's Eq. 5-5 is the
    transpose of this matrix (6 x 2) and its Eq. 5-7 reads ``J^T S J`` accordingly.
    """
    pa = np.asarray(p_a, dtype=np.float64)
    pb = np.asarray(p_b, dtype=np.float64)
    az_a = np.radians(np.asarray(az_a_deg, dtype=np.float64))
    az_b = np.radians(np.asarray(az_b_deg, dtype=np.float64))
    sol = intersect_bearings_2d(pa, np.degrees(az_a), pb, np.degrees(az_b))
    n_a = np.stack([np.cos(az_a), -np.sin(az_a)], axis=-1)
    n_b = np.stack([np.cos(az_b), -np.sin(az_b)], axis=-1)
    n_a, n_b = np.broadcast_arrays(n_a, n_b)
    det = n_a[..., 0] * n_b[..., 1] - n_a[..., 1] * n_b[..., 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        inv_det = np.where(np.abs(det) < 1e-15, np.nan, 1.0 / det)
    # columns of N^-1 (N = [[n_a], [n_b]])
    c_a = np.stack([n_b[..., 1], -n_b[..., 0]], axis=-1) * inv_det[..., None]
    c_b = np.stack([-n_a[..., 1], n_a[..., 0]], axis=-1) * inv_det[..., None]
    r_a, r_b = np.broadcast_arrays(sol.range_a_m, sol.range_b_m)
    jac = np.concatenate(
        [
            c_a[..., :, None] * n_a[..., None, :],  # d p / d (x_a, y_a)
            (c_a * r_a[..., None])[..., :, None],  # d p / d az_a
            c_b[..., :, None] * n_b[..., None, :],  # d p / d (x_b, y_b)
            (c_b * r_b[..., None])[..., :, None],  # d p / d az_b
        ],
        axis=-1,
    )
    return jac


def intersection_2d_covariance(
    p_a: ArrayLike,
    az_a_deg: ArrayLike,
    p_b: ArrayLike,
    az_b_deg: ArrayLike,
    cov_pos_a_m2: ArrayLike,
    cov_pos_b_m2: ArrayLike,
    var_az_a_rad2: ArrayLike,
    var_az_b_rad2: ArrayLike,
) -> NDArray[np.float64]:
    """First-order covariance of the 2-D intersection (report Eq. 5-4..5-7).

    Parameters
    ----------
    p_a, az_a_deg, p_b, az_b_deg : array_like
        The two bearings, as for :func:`intersection_2d_jacobian`.
    cov_pos_a_m2, cov_pos_b_m2 : array_like, shape (..., 2, 2) or (...) or scalar
        Observer position covariance, m^2 (a scalar / non-matrix array is an isotropic
        variance per axis).
    var_az_a_rad2, var_az_b_rad2 : array_like, shape (...)
        Bearing variances, rad^2.

    Returns
    -------
    ndarray, shape (..., 2, 2)
        ``J S J^T`` with ``J`` from :func:`intersection_2d_jacobian` and the block-diagonal
        system covariance ``S`` of Eq. 5-4 (observers independent of each other).
    """
    jac = intersection_2d_jacobian(p_a, az_a_deg, p_b, az_b_deg)
    ca, cb = _as_cov(cov_pos_a_m2, 2), _as_cov(cov_pos_b_m2, 2)
    va = np.asarray(var_az_a_rad2, dtype=np.float64)
    vb = np.asarray(var_az_b_rad2, dtype=np.float64)
    ja, jb = jac[..., :, 0:2], jac[..., :, 3:5]
    cov = ja @ ca @ np.swapaxes(ja, -1, -2) + jb @ cb @ np.swapaxes(jb, -1, -2)
    ga, gb = jac[..., :, 2], jac[..., :, 5]
    cov = cov + va[..., None, None] * ga[..., :, None] * ga[..., None, :]
    cov = cov + vb[..., None, None] * gb[..., :, None] * gb[..., None, :]
    return cov


# --------------------------------------------------------------------------------------------
# 3-D least squares: first-order covariance and the weighted estimator
# --------------------------------------------------------------------------------------------


def _ls_point(a: NDArray, u: NDArray, w: NDArray) -> tuple[NDArray, NDArray]:
    """Weighted LS point (Eq. 2-25..2-29, sign flipped: A = sum w (I - u u^T)) and A^+."""
    proj = np.eye(3) - u[..., :, None] * u[..., None, :]  # (..., K, 3, 3)
    amat = np.einsum("...k,...kij->...ij", w, proj)
    q = np.einsum("...k,...kij,...kj->...i", w, proj, a)
    ainv = np.linalg.pinv(amat)
    return np.einsum("...ij,...j->...i", ainv, q), ainv


def ls_covariance_3d(
    points_m: ArrayLike,
    directions: ArrayLike,
    cov_points_m2: ArrayLike,
    var_az_rad2: ArrayLike,
    var_el_rad2: ArrayLike,
    weights: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """First-order covariance of the (weighted) least-squares point of K lines.

    Parameters
    ----------
    points_m : array_like, shape (..., K, 3)
        Observer positions (points on the lines), ENU m.
    directions : array_like, shape (..., K, 3)
        Line directions (normalised here); their azimuth/elevation are the noisy angles.
    cov_points_m2 : array_like, shape (..., K, 3, 3) or (..., K) or scalar
        Position covariance of each observer, m^2 (non-matrix: isotropic variance per axis;
        use :func:`cov_from_sigmas` for per-axis sigmas).
    var_az_rad2, var_el_rad2 : array_like, shape (..., K) or scalar
        Azimuth and elevation variances, rad^2.
    weights : array_like, shape (..., K), optional
        Line weights of the estimator (1 when absent); treated as constants.

    Returns
    -------
    ndarray, shape (..., 3, 3)
        Covariance of the LS point to first order, ``sum_j J_j S_j J_j^T``.

    Notes
    -----
    The LS point ``p`` solves ``G = sum_j w_j P_j (p - a_j) = 0`` with ``P_j = I - u_j u_j^T``
    (Eq. 2-25/2-26). Implicit differentiation with ``A = sum_j w_j P_j``, ``d_j = p - a_j`` and
    ``t_j = u_j . d_j`` gives ``dp/da_j = A^-1 w_j P_j`` and
    ``dp/du_j = A^-1 w_j (t_j I + u_j d_j^T)``, chained with ``du/daz = cos(el) h`` and
    ``du/del = v``. Weights that depend on the data (the weighted estimator) contribute
    ``dw * P_j d_j``, which vanishes when the lines meet; it is neglected.
    """
    a = np.asarray(points_m, dtype=np.float64)
    n = np.asarray(directions, dtype=np.float64)
    a, n = np.broadcast_arrays(a, n)
    u = n / np.linalg.norm(n, axis=-1, keepdims=True)
    w = np.ones(a.shape[:-1]) if weights is None else np.asarray(weights, dtype=np.float64)
    w = np.broadcast_to(w, a.shape[:-1])
    p, ainv = _ls_point(a, u, w)
    d = p[..., None, :] - a
    t = np.einsum("...ki,...ki->...k", u, d)
    _, el, h, v = _azel_basis(u)
    proj = np.eye(3) - u[..., :, None] * u[..., None, :]
    cov_p = _as_cov(cov_points_m2, 3)
    cov_p = np.broadcast_to(cov_p, a.shape[:-1] + (3, 3))
    # sum over lines of w^2 [P S P + var_az g_az g_az^T + var_el g_el g_el^T]
    inner = np.einsum("...kij,...kjl,...kml->...kim", proj, cov_p, proj)
    g_az = np.cos(el)[..., None] * h
    g_el = v
    # (t I + u d^T) g = t g + u (d . g)
    m_az = t[..., None] * g_az + u * np.einsum("...ki,...ki->...k", d, g_az)[..., None]
    m_el = t[..., None] * g_el + u * np.einsum("...ki,...ki->...k", d, g_el)[..., None]
    vaz = np.broadcast_to(np.asarray(var_az_rad2, dtype=np.float64), a.shape[:-1])
    vel = np.broadcast_to(np.asarray(var_el_rad2, dtype=np.float64), a.shape[:-1])
    inner = inner + vaz[..., None, None] * m_az[..., :, None] * m_az[..., None, :]
    inner = inner + vel[..., None, None] * m_el[..., :, None] * m_el[..., None, :]
    s = np.einsum("...k,...kij->...ij", w**2, inner)
    cov = ainv @ s @ np.swapaxes(ainv, -1, -2)
    return 0.5 * (cov + np.swapaxes(cov, -1, -2))


def line_weights(
    range_m: ArrayLike, sigma_angle_rad: ArrayLike, sigma_pos_m: ArrayLike
) -> NDArray[np.float64]:
    """Inverse perpendicular error variance of lines, ``1 / (r^2 sigma_angle^2 + sigma_pos^2)``.

    Parameters
    ----------
    range_m : array_like, shape (..., K)
        Distance from each observer to the (current) solution, m.
    sigma_angle_rad, sigma_pos_m : array_like, broadcastable to (..., K)
        Angle (rad) and position (m, per axis) standard deviations of each line.

    Returns
    -------
    ndarray, shape (..., K)
        Weights normalised so that the largest of each batch element is 1 (the LS point does
        not depend on a common scale; this keeps noise-free lines finite).
    """
    r = np.asarray(range_m, dtype=np.float64)
    sa = np.asarray(sigma_angle_rad, dtype=np.float64)
    sp = np.asarray(sigma_pos_m, dtype=np.float64)
    w = 1.0 / (r**2 * sa**2 + sp**2 + VAR_FLOOR_M2)
    w = np.broadcast_to(w, np.broadcast_shapes(r.shape, sa.shape, sp.shape))
    return w / np.max(w, axis=-1, keepdims=True)


def weighted_ls(
    points_m: ArrayLike,
    directions: ArrayLike,
    sigma_angle_rad: ArrayLike,
    sigma_pos_m: ArrayLike,
) -> LeastSquares3D:
    """Weighted least-squares intersection of K lines, iterated once from the unweighted one.

    Parameters
    ----------
    points_m : array_like, shape (..., K, 3)
        Observer positions, ENU m.
    directions : array_like, shape (..., K, 3)
        Line directions (normalised inside).
    sigma_angle_rad : array_like, broadcastable to (..., K)
        Standard deviation of each line's pointing angle, rad (for different azimuth and
        elevation sigmas pass their RMS).
    sigma_pos_m : array_like, broadcastable to (..., K)
        Standard deviation of each observer's position per axis, m.

    Returns
    -------
    sightline.intersect.LeastSquares3D
        Fields with the batch shape (...) (point (..., 3), condition (...), distance and range
        (..., K)) of the weighted solution.

    Notes
    -----
    Step 1 is the unweighted LS point ``p0`` (Eq. 2-29). Each line then gets the weight
    ``w_j = 1 / (r_j^2 sigma_angle_j^2 + sigma_pos_j^2)`` with ``r_j = |p0 - a_j|``: the
    inverse of the variance of the line's perpendicular displacement at the target (the
    equivalent perpendicular variance of the module docstring), and the LS problem is solved
    once more with these weights. For isotropic perpendicular errors this is, to first order,
    the maximum-likelihood estimate and reaches the Cramer-Rao bound
    (:func:`crlb_bearing_3d`). With two lines in a plane the point does not depend on the
    weights (the intersection is exactly determined).
    """
    a = np.asarray(points_m, dtype=np.float64)
    n = np.asarray(directions, dtype=np.float64)
    a, n = np.broadcast_arrays(a, n)
    batch, k = a.shape[:-2], a.shape[-2]
    flat_a, flat_n = a.reshape(-1, k, 3), n.reshape(-1, k, 3)
    first = intersect_ls(flat_a, flat_n)
    rng = np.linalg.norm(first.point_m[:, None, :] - flat_a, axis=-1)
    sa = np.broadcast_to(np.asarray(sigma_angle_rad, dtype=np.float64), a.shape[:-1])
    sp = np.broadcast_to(np.asarray(sigma_pos_m, dtype=np.float64), a.shape[:-1])
    w = line_weights(rng, sa.reshape(-1, k), sp.reshape(-1, k))
    sol = intersect_ls(flat_a, flat_n, w)
    return LeastSquares3D(
        sol.point_m.reshape(batch + (3,)),
        sol.condition.reshape(batch),
        sol.distance_m.reshape(batch + (k,)),
        sol.range_m.reshape(batch + (k,)),
    )


# --------------------------------------------------------------------------------------------
# Cramer-Rao lower bound
# --------------------------------------------------------------------------------------------


def crlb_bearing_2d(
    target_m: ArrayLike,
    observers_m: ArrayLike,
    sigma_az_rad: ArrayLike,
    cov_pos_m2: ArrayLike,
) -> BearingCRLB:
    """Cramer-Rao lower bound for 2-D bearing-only localisation from noisy observer positions.

    Parameters
    ----------
    target_m : array_like, shape (..., 2)
        True target position (east, north), m.
    observers_m : array_like, shape (..., K, 2)
        True observer positions, m.
    sigma_az_rad : array_like, broadcastable to (..., K)
        Bearing standard deviation of each observer, rad.
    cov_pos_m2 : array_like, shape (..., K, 2, 2) or (..., K) or scalar
        Covariance of each reported observer position, m^2 (non-matrix: isotropic variance).

    Returns
    -------
    BearingCRLB
        ``cov_m2`` (..., 2, 2) and ``rmse_m`` (...); NaN when the geometry is singular (all
        lines parallel).

    Notes
    -----
    Model: unknowns are the target ``x`` and the true observer positions ``p_j`` (nuisance);
    data are ``p~_j = p_j + e_j``, ``e_j ~ N(0, S_j)`` and ``az~_j = az(x - p_j) + eta_j``,
    ``eta_j ~ N(0, s_j^2)``, all independent. With ``r_j = |x - p_j|`` and
    ``n_j = (cos az_j, -sin az_j)``, ``d az_j / dx = n_j / r_j = -d az_j / dp_j``. The Fisher
    information of ``(x, p_1..p_K)`` is block-structured; eliminating each nuisance block by
    its Schur complement (Woodbury identity) leaves, exactly,

        J_x = sum_j n_j n_j^T / (r_j^2 s_j^2 + n_j^T S_j n_j),

    i.e. each line contributes the inverse of its *equivalent perpendicular variance*. The
    bound is ``J_x^-1``; it does not depend on the estimator. For two observers it equals the
    first-order covariance of the intersection (:func:`intersection_2d_covariance`).
    """
    x = np.asarray(target_m, dtype=np.float64)
    p = np.asarray(observers_m, dtype=np.float64)
    d = x[..., None, :] - p
    r = np.hypot(d[..., 0], d[..., 1])
    az = np.arctan2(d[..., 0], d[..., 1])
    n = np.stack([np.cos(az), -np.sin(az)], axis=-1)
    s2 = np.broadcast_to(np.asarray(sigma_az_rad, dtype=np.float64) ** 2, r.shape)
    cov_p = np.broadcast_to(_as_cov(cov_pos_m2, 2), r.shape + (2, 2))
    perp = r**2 * s2 + np.einsum("...ki,...kij,...kj->...k", n, cov_p, n)
    perp = perp + VAR_FLOOR_M2 + VAR_FLOOR_REL * np.max(perp, axis=-1, keepdims=True)
    info = np.einsum("...k,...ki,...kj->...ij", 1.0 / perp, n, n)
    cov = _inv_spd(info)
    return BearingCRLB(cov, np.sqrt(np.trace(cov, axis1=-2, axis2=-1)))


def crlb_bearing_3d(
    target_m: ArrayLike,
    observers_m: ArrayLike,
    sigma_az_rad: ArrayLike,
    sigma_el_rad: ArrayLike,
    cov_pos_m2: ArrayLike,
) -> BearingCRLB:
    """Cramer-Rao lower bound for 3-D azimuth + elevation localisation, noisy observer positions.

    Parameters
    ----------
    target_m, observers_m : array_like, shapes (..., 3) and (..., K, 3)
        True positions of the target and of the observers, ENU m.
    sigma_az_rad, sigma_el_rad : array_like, broadcastable to (..., K)
        Azimuth and elevation standard deviations, rad.
    cov_pos_m2 : array_like, shape (..., K, 3, 3) or (..., K) or scalar
        Covariance of each reported observer position, m^2 (non-matrix: isotropic variance;
        :func:`cov_from_sigmas` builds per-axis ones).

    Returns
    -------
    BearingCRLB
        ``cov_m2`` (..., 3, 3) and ``rmse_m`` (...); NaN when singular.

    Notes
    -----
    Same model as :func:`crlb_bearing_2d`, with two angles per observer. With
    ``h_j = (cos az, -sin az, 0)`` and ``v_j = (-sin el sin az, -sin el cos az, cos el)``
    (unit vectors of increasing azimuth and elevation), ``d az / dx = h^T / (r cos el)`` and
    ``d el / dx = v^T / r`` (negated for ``p_j``). Eliminating the nuisance positions by the
    Schur complement gives, with ``B_j = [h_j, v_j]`` (3 x 2),

        J_x = sum_j B_j C_j^-1 B_j^T,
        C_j = r_j^2 diag(cos^2(el_j) s_az^2, s_el^2) + B_j^T S_j B_j,

    the equivalent perpendicular covariance of line ``j`` (exact for this Gaussian model;
    the only approximation in any estimator's reaching it is linearisation).
    """
    x = np.asarray(target_m, dtype=np.float64)
    p = np.asarray(observers_m, dtype=np.float64)
    d = x[..., None, :] - p
    r = np.linalg.norm(d, axis=-1)
    _, el, h, v = _azel_basis(d / r[..., None])
    b = np.stack([h, v], axis=-1)  # (..., K, 3, 2)
    saz2 = np.broadcast_to(np.asarray(sigma_az_rad, dtype=np.float64) ** 2, r.shape)
    sel2 = np.broadcast_to(np.asarray(sigma_el_rad, dtype=np.float64) ** 2, r.shape)
    cov_p = np.broadcast_to(_as_cov(cov_pos_m2, 3), r.shape + (3, 3))
    c = np.einsum("...kia,...kij,...kjb->...kab", b, cov_p, b)
    c = np.array(c)
    c[..., 0, 0] += r**2 * np.cos(el) ** 2 * saz2
    c[..., 1, 1] += r**2 * sel2
    scale = np.max(np.trace(c, axis1=-2, axis2=-1), axis=-1)[..., None, None, None]
    c = c + (VAR_FLOOR_M2 + VAR_FLOOR_REL * scale) * np.eye(2)
    det = c[..., 0, 0] * c[..., 1, 1] - c[..., 0, 1] * c[..., 1, 0]
    cinv = (
        np.stack(
            [
                np.stack([c[..., 1, 1], -c[..., 0, 1]], -1),
                np.stack([-c[..., 1, 0], c[..., 0, 0]], -1),
            ],
            axis=-2,
        )
        / det[..., None, None]
    )
    info = np.einsum("...kia,...kab,...kjb->...ij", b, cinv, b)
    cov = _inv_spd(info)
    return BearingCRLB(cov, np.sqrt(np.trace(cov, axis1=-2, axis2=-1)))


# --------------------------------------------------------------------------------------------
# error ellipses and robust statistics
# --------------------------------------------------------------------------------------------


def error_ellipse(
    cov_2x2: ArrayLike, prob: float = 0.95
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Confidence ellipse of a 2-D Gaussian.

    Parameters
    ----------
    cov_2x2 : array_like, shape (..., 2, 2)
        Covariance of (east, north), m^2.
    prob : float
        Probability mass inside the ellipse (0 < prob < 1).

    Returns
    -------
    semi_major_m, semi_minor_m, orientation_deg : ndarray, shape (...)
        Semi-axes scaled by ``sqrt(chi2_2(prob)) = sqrt(-2 ln(1 - prob))``, and the direction of
        the major axis in degrees clockwise from north, in [0, 180).
    """
    if not 0.0 < prob < 1.0:
        raise ValueError(f"prob must be in (0, 1); got {prob}")
    c = np.asarray(cov_2x2, dtype=np.float64)
    lam, vec = np.linalg.eigh(c)
    k2 = -2.0 * np.log1p(-prob)
    major = np.sqrt(k2 * np.clip(lam[..., 1], 0.0, None))
    minor = np.sqrt(k2 * np.clip(lam[..., 0], 0.0, None))
    e, nn = vec[..., 0, 1], vec[..., 1, 1]
    orient = np.degrees(np.arctan2(e, nn)) % 180.0
    return major, minor, orient


def cep(radial_errors: ArrayLike, q: float | ArrayLike = 0.5, axis: int = -1) -> NDArray:
    """Circular error probable: the ``q`` quantile of radial errors (NaN ignored).

    Parameters
    ----------
    radial_errors : array_like, shape (..., N)
        Radial (Euclidean) errors, m; NaN entries (excluded solutions) are ignored.
    q : float or array_like
        Quantile(s) in [0, 1]: 0.5 gives CEP50 (the median), 0.95 gives CEP95.
    axis : int
        Axis of the samples.

    Returns
    -------
    ndarray
        Shape of ``radial_errors`` without ``axis`` (with a leading axis for array ``q``), m.
    """
    return np.nanquantile(np.asarray(radial_errors, dtype=np.float64), q, axis=axis)


def robust_summary(radial_errors: ArrayLike, axis: int = -1) -> dict[str, NDArray]:
    """Mean, RMS, median (CEP50) and CEP95 of radial errors along ``axis``, NaN ignored.

    Returns
    -------
    dict
        ``mean_radial_m, rms_m, median_radial_m, cep50_m, cep95_m, n`` with the batch shape.
    """
    d = np.asarray(radial_errors, dtype=np.float64)
    q = cep(d, [0.5, 0.95], axis=axis)
    return {
        "mean_radial_m": np.nanmean(d, axis=axis),
        "rms_m": np.sqrt(np.nanmean(d**2, axis=axis)),
        "median_radial_m": q[0],
        "cep50_m": q[0],
        "cep95_m": q[1],
        "n": np.sum(np.isfinite(d), axis=axis),
    }
