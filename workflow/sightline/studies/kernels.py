"""Compiled (numba) Monte Carlo kernels: simulate every draw of every configuration and reduce
each configuration's error cloud to its statistics without materialising the cloud.

The kernels compute exactly what the numpy reference path does (``mc2d.simulate_pair_2d`` /
``mc3d.simulate_pair_3d`` followed by ``common.radial_stats``); the tests check the two agree.
Parallel over configurations only (each configuration is reduced by one thread, in draw
order), so results do not depend on the number of threads.
"""

from __future__ import annotations

import numba as nb
import numpy as np
from numpy.typing import NDArray

from sightline.studies.common import PARALLEL_SIN_TOL, Pairs2D

#: Output columns of the kernels for D = 2 / 3 (axis statistics first).
_AXIS = (
    "mean_{c}_err_m",
    "mean_{c}_err_se_m",
    "sigma_{c}_m",
    "sigma_{c}_se_m",
    "rms_{c}_m",
    "rms_{c}_se_m",
)
_TAIL = (
    "sigma_m",
    "sigma_se_m",
    "mean_radial_m",
    "mean_radial_se_m",
    "rms_m",
    "rms_se_m",
    "median_radial_m",
    "cep95_m",
    "n",
    "n_behind",
    "n_parallel",
)


def stat_names(dim: int) -> list[str]:
    """Column names of a kernel's output matrix for ``dim`` = 2 or 3."""
    return [f.format(c=c) for c in "xyz"[:dim] for f in _AXIS] + list(_TAIL)


@nb.njit(cache=True)
def _quantile_sorted_free(v: NDArray, n: int, q: float) -> float:
    """Linear-interpolation quantile (numpy's default) of the first n entries of v (permuted)."""
    h = (n - 1) * q
    lo = int(np.floor(h))
    part = np.partition(v[:n], lo)
    a = part[lo]
    if lo + 1 < n:
        b = np.min(part[lo + 1 : n])
        return a + (h - lo) * (b - a)
    return a


@nb.njit(cache=True)
def _reduce(err: NDArray, n: int, dim: int, out: NDArray) -> None:
    """Statistics of the first n rows of err (n, dim) into out (see ``stat_names``)."""
    if n < 2:
        out[:] = np.nan
        out[dim * 6 + 8] = n
        return
    rad = np.empty(n)
    for i in range(n):
        s = 0.0
        for c in range(dim):
            s += err[i, c] * err[i, c]
        rad[i] = np.sqrt(s)
    means = np.zeros(dim)
    for c in range(dim):
        m = 0.0
        for i in range(n):
            m += err[i, c]
        means[c] = m / n
    qtot = np.zeros(n)
    for c in range(dim):
        m = means[c]
        var = 0.0
        ms = 0.0
        for i in range(n):
            d = err[i, c] - m
            var += d * d
            ms += err[i, c] * err[i, c]
        var /= n - 1
        ms /= n
        qbar = var * (n - 1) / n
        vq = 0.0
        vs = 0.0
        for i in range(n):
            d = err[i, c] - m
            q = d * d
            qtot[i] += q
            vq += (q - qbar) ** 2
            vs += (err[i, c] * err[i, c] - ms) ** 2
        sd = np.sqrt(var)
        rms = np.sqrt(ms)
        base = c * 6
        out[base + 0] = m
        out[base + 1] = sd / np.sqrt(n)
        out[base + 2] = sd
        out[base + 3] = np.sqrt(vq / (n - 1)) / np.sqrt(n) / (2 * sd) if sd > 0 else 0.0
        out[base + 4] = rms
        out[base + 5] = np.sqrt(vs / (n - 1)) / np.sqrt(n) / (2 * rms) if rms > 0 else 0.0
    t = dim * 6
    var = 0.0
    for i in range(n):
        var += qtot[i]
    qbar = var / n
    var /= n - 1
    vq = 0.0
    for i in range(n):
        vq += (qtot[i] - qbar) ** 2
    sd = np.sqrt(var)
    out[t + 0] = sd
    out[t + 1] = np.sqrt(vq / (n - 1)) / np.sqrt(n) / (2 * sd) if sd > 0 else 0.0
    m = 0.0
    ms = 0.0
    for i in range(n):
        m += rad[i]
        ms += rad[i] * rad[i]
    m /= n
    ms /= n
    vd = 0.0
    vs = 0.0
    for i in range(n):
        vd += (rad[i] - m) ** 2
        vs += (rad[i] * rad[i] - ms) ** 2
    rms = np.sqrt(ms)
    out[t + 2] = m
    out[t + 3] = np.sqrt(vd / (n - 1)) / np.sqrt(n)
    out[t + 4] = rms
    out[t + 5] = np.sqrt(vs / (n - 1)) / np.sqrt(n) / (2 * rms) if rms > 0 else 0.0
    out[t + 6] = _quantile_sorted_free(rad, n, 0.5)
    out[t + 7] = _quantile_sorted_free(rad, n, 0.95)
    out[t + 8] = n


@nb.njit(cache=True)
def _stats_matrix(n_cfg: int, dim: int) -> NDArray:
    """Uninitialised output (n_cfg, len(stat_names(dim))) of a kernel."""
    return np.empty((n_cfg, len(_AXIS) * dim + len(_TAIL)))


@nb.njit(cache=True)
def _store(err: NDArray, m: int, n_behind: int, n_par: int, dim: int, row: NDArray) -> None:
    """One configuration's statistics of its m kept solutions and its exclusion counts."""
    _reduce(err, m, dim, row)
    row[-2] = n_behind
    row[-1] = n_par


@nb.njit(cache=True)
def _plus_noise(
    s: float, c: float, row: int, i: int, sin_tab: NDArray, cos_tab: NDArray
) -> tuple[float, float]:
    """``sin`` and ``cos`` of an angle (given as ``s``, ``c``) plus its i-th noise draw.

    The noise's sine and cosine are ``sin_tab[row, i]`` and ``cos_tab[row, i]``.
    """
    return s * cos_tab[row, i] + c * sin_tab[row, i], c * cos_tab[row, i] - s * sin_tab[row, i]


@nb.njit(cache=True)
def _pair2d_one(
    pa: NDArray, pb: NDArray, sp: float, rows: NDArray, tabs: tuple, z: NDArray, target: NDArray
) -> tuple[NDArray, int, int, int]:
    """Errors of one 2-D configuration's draws (see :func:`pair2d_stats`).

    Returns the error buffer (N, 2) whose first ``m`` rows are the kept solutions, ``m`` and
    the counts of solutions behind an observer and of parallel lines.
    """
    sin_tab, cos_tab = tabs
    err = np.empty((z.shape[0], 2))
    sa, ca = np.sin(pa[2]), np.cos(pa[2])
    sb, cb = np.sin(pb[2]), np.cos(pb[2])
    m = 0
    n_behind = 0
    n_par = 0
    for i in range(z.shape[0]):
        ax = pa[0] + sp * z[i, 0]
        ay = pa[1] + sp * z[i, 1]
        bx = pb[0] + sp * z[i, 3]
        by = pb[1] + sp * z[i, 4]
        uax, uay = _plus_noise(sa, ca, rows[0], i, sin_tab, cos_tab)
        ubx, uby = _plus_noise(sb, cb, rows[1], i, sin_tab, cos_tab)
        cross = uax * uby - uay * ubx
        if abs(cross) < PARALLEL_SIN_TOL:
            n_par += 1
            continue
        dx, dy = bx - ax, by - ay
        ra = (dx * uby - dy * ubx) / cross
        rb = (dx * uay - dy * uax) / cross
        if ra < 0 or rb < 0:
            n_behind += 1
            continue
        err[m, 0] = ax + ra * uax - target[0]
        err[m, 1] = ay + ra * uay - target[1]
        m += 1
    return err, m, n_behind, n_par


@nb.njit(parallel=True, cache=True)
def pair2d_stats(
    pose_a: NDArray, pose_b: NDArray, sig_pos: NDArray, trig: tuple, z: NDArray, target: NDArray
) -> NDArray:
    """Statistics of C two-observer 2-D configurations.

    Parameters
    ----------
    pose_a, pose_b : (C, 3)
        ``x_m, y_m, heading_rad`` (clockwise from +y).
    sig_pos : (C,)
        Position noise per axis, m (both observers).
    trig : (trig_idx (C, 2) int, sin_tab (T, N), cos_tab (T, N))
        :func:`trig_tables`: the rows of ``sin_tab`` / ``cos_tab`` holding
        ``sin/cos(sigma_h * z_heading)`` for A and B.
    z : (N, 6)
        Standard-normal draws (A x, y, heading, B x, y, heading).
    target : (2,)

    Returns
    -------
    (C, len(stat_names(2))) float64
    """
    trig_idx, sin_tab, cos_tab = trig
    out = _stats_matrix(pose_a.shape[0], 2)
    for k in nb.prange(pose_a.shape[0]):
        err, m, n_behind, n_par = _pair2d_one(
            pose_a[k], pose_b[k], sig_pos[k], trig_idx[k], (sin_tab, cos_tab), z, target
        )
        _store(err, m, n_behind, n_par, 2, out[k])
    return out


@nb.njit(cache=True)
def _pair3d_one(
    pa: NDArray, pb: NDArray, sig: tuple, rows: NDArray, tabs: tuple, z: NDArray, truth: NDArray
) -> tuple[NDArray, int, int, int]:
    """Errors of one 3-D configuration's draws (see :func:`pair3d_stats`); as :func:`_pair2d_one`.

    ``sig`` holds the position noise (3,) of A and of B, m.
    """
    sin_tab, cos_tab = tabs
    spos_a, spos_b = sig
    err = np.empty((z.shape[0], 3))
    sya, cya = np.sin(pa[3]), np.cos(pa[3])
    spa, cpa = np.sin(pa[4]), np.cos(pa[4])
    syb, cyb = np.sin(pb[3]), np.cos(pb[3])
    spb, cpb = np.sin(pb[4]), np.cos(pb[4])
    m = 0
    n_behind = 0
    n_par = 0
    for i in range(z.shape[0]):
        a0 = pa[0] + spos_a[0] * z[i, 0]
        a1 = pa[1] + spos_a[1] * z[i, 1]
        a2 = pa[2] + spos_a[2] * z[i, 2]
        b0 = pb[0] + spos_b[0] * z[i, 5]
        b1 = pb[1] + spos_b[1] * z[i, 6]
        b2 = pb[2] + spos_b[2] * z[i, 7]
        s_ya, c_ya = _plus_noise(sya, cya, rows[0], i, sin_tab, cos_tab)
        s_pa, c_pa = _plus_noise(spa, cpa, rows[1], i, sin_tab, cos_tab)
        s_yb, c_yb = _plus_noise(syb, cyb, rows[2], i, sin_tab, cos_tab)
        s_pb, c_pb = _plus_noise(spb, cpb, rows[3], i, sin_tab, cos_tab)
        ua0, ua1, ua2 = c_pa * s_ya, c_pa * c_ya, s_pa
        ub0, ub1, ub2 = c_pb * s_yb, c_pb * c_yb, s_pb
        w0, w1, w2 = a0 - b0, a1 - b1, a2 - b2
        bb = ua0 * ub0 + ua1 * ub1 + ua2 * ub2
        d = ua0 * w0 + ua1 * w1 + ua2 * w2
        e = ub0 * w0 + ub1 * w1 + ub2 * w2
        den = 1.0 - bb * bb
        if den < PARALLEL_SIN_TOL * PARALLEL_SIN_TOL:
            n_par += 1
            continue
        s = (bb * e - d) / den
        t = (e - bb * d) / den
        if s < 0 or t < 0:
            n_behind += 1
            continue
        err[m, 0] = 0.5 * ((a0 + s * ua0) + (b0 + t * ub0)) - truth[0]
        err[m, 1] = 0.5 * ((a1 + s * ua1) + (b1 + t * ub1)) - truth[1]
        err[m, 2] = 0.5 * ((a2 + s * ua2) + (b2 + t * ub2)) - truth[2]
        m += 1
    return err, m, n_behind, n_par


@nb.njit(parallel=True, cache=True)
def pair3d_stats(
    pose_a: NDArray,
    pose_b: NDArray,
    sig_pos_a: NDArray,
    sig_pos_b: NDArray,
    trig: tuple,
    z: NDArray,
    truth: NDArray,
) -> NDArray:
    """Statistics of C two-observer 3-D least-squares configurations.

    Parameters
    ----------
    pose_a, pose_b : (C, 5)
        ``x_m, y_m, z_m, yaw_rad, pitch_rad``.
    sig_pos_a, sig_pos_b : (C, 3)
        Position noise per axis, m.
    trig : (trig_idx (C, 4) int, sin_tab, cos_tab)
        :func:`trig_tables` of A's yaw, A's pitch, B's yaw and B's pitch noise.
    z : (N, 10)
        Standard-normal draws (A x, y, z, yaw, pitch, then B).
    truth : (C, 3)
        Point each configuration's errors are taken from, m.

    Returns
    -------
    ndarray (C, len(stat_names(3)))
    """
    trig_idx, sin_tab, cos_tab = trig
    out = _stats_matrix(pose_a.shape[0], 3)
    for k in nb.prange(pose_a.shape[0]):
        sig = (sig_pos_a[k], sig_pos_b[k])
        tabs = (sin_tab, cos_tab)
        err, m, n_behind, n_par = _pair3d_one(
            pose_a[k], pose_b[k], sig, trig_idx[k], tabs, z, truth[k]
        )
        _store(err, m, n_behind, n_par, 3, out[k])
    return out


def trig_tables(
    sigmas_deg: NDArray, z_cols: NDArray, z: NDArray
) -> tuple[NDArray, NDArray, NDArray]:
    """Tables of ``sin/cos(radians(sigma) * z[:, col])`` for every distinct (sigma, col).

    Parameters
    ----------
    sigmas_deg : (C, J)
        Angle noise of each configuration's J angle inputs, deg.
    z_cols : (J,) int
        Column of ``z`` feeding each angle input.
    z : (N, M)

    Returns
    -------
    trig_idx (C, J) int64, sin_tab (T, N), cos_tab (T, N)
    """
    keys: dict[tuple[float, int], int] = {}
    idx = np.empty(sigmas_deg.shape, dtype=np.int64)
    for c in range(sigmas_deg.shape[0]):
        for j in range(sigmas_deg.shape[1]):
            key = (float(sigmas_deg[c, j]), int(z_cols[j]))
            idx[c, j] = keys.setdefault(key, len(keys))
    ang = np.empty((len(keys), z.shape[0]))
    for (s, col), row in keys.items():
        ang[row] = np.radians(s) * z[:, col]
    return idx, np.sin(ang), np.cos(ang)


def run_pair2d(pairs: Pairs2D, z: NDArray, target: NDArray) -> dict[str, NDArray]:
    """Kernel statistics of 2-D configurations (same arguments as ``mc2d.simulate_pair_2d``)."""
    pa, ha_deg, pb, hb_deg, sigma_pos_m, sigma_heading_deg = pairs
    pose_a = np.column_stack([pa, np.radians(ha_deg)])
    pose_b = np.column_stack([pb, np.radians(hb_deg)])
    sh = np.column_stack([sigma_heading_deg, sigma_heading_deg]).astype(float)
    out = pair2d_stats(
        np.ascontiguousarray(pose_a, dtype=float),
        np.ascontiguousarray(pose_b, dtype=float),
        np.ascontiguousarray(sigma_pos_m, dtype=float),
        trig_tables(sh, np.array([2, 5]), z),
        np.ascontiguousarray(z),
        np.asarray(target, float),
    )
    return dict(zip(stat_names(2), out.T, strict=True))


def run_pair3d(
    pose_a: NDArray, pose_b: NDArray, sig_a: NDArray, sig_b: NDArray, z: NDArray, truth: NDArray
) -> dict[str, NDArray]:
    """Kernel statistics of 3-D configurations (same arguments as ``mc3d.simulate_pair_3d``)."""
    pa = np.array(pose_a, dtype=float)
    pb = np.array(pose_b, dtype=float)
    pa[:, 3:5] = np.radians(pa[:, 3:5])
    pb[:, 3:5] = np.radians(pb[:, 3:5])
    sig_ang = np.column_stack([sig_a[:, 3], sig_a[:, 4], sig_b[:, 3], sig_b[:, 4]]).astype(float)
    out = pair3d_stats(
        pa,
        pb,
        np.ascontiguousarray(sig_a[:, 0:3], dtype=float),
        np.ascontiguousarray(sig_b[:, 0:3], dtype=float),
        trig_tables(sig_ang, np.array([3, 4, 8, 9]), z),
        np.ascontiguousarray(z),
        np.ascontiguousarray(truth, dtype=float),
    )
    return dict(zip(stat_names(3), out.T, strict=True))
