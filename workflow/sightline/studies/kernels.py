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

from sightline.studies.common import PARALLEL_SIN_TOL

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


@nb.njit(parallel=True, cache=True)
def pair2d_stats(
    pose_a: NDArray,
    pose_b: NDArray,
    sig_pos: NDArray,
    trig_idx: NDArray,
    sin_tab: NDArray,
    cos_tab: NDArray,
    z: NDArray,
    target: NDArray,
) -> NDArray:
    """Statistics of C two-observer 2-D configurations.

    Parameters
    ----------
    pose_a, pose_b : (C, 3)
        ``x_m, y_m, heading_rad`` (clockwise from +y).
    sig_pos : (C,)
        Position noise per axis, m (both observers).
    trig_idx : (C, 2) int
        Rows of ``sin_tab`` / ``cos_tab`` holding ``sin/cos(sigma_h * z_heading)`` for A and B.
    sin_tab, cos_tab : (T, N)
    z : (N, 6)
        Standard-normal draws (A x, y, heading, B x, y, heading).
    target : (2,)

    Returns
    -------
    (C, len(stat_names(2))) float64
    """
    n_cfg = pose_a.shape[0]
    n = z.shape[0]
    out = np.empty((n_cfg, len(_AXIS) * 2 + len(_TAIL)))
    for k in nb.prange(n_cfg):
        err = np.empty((n, 2))
        sa, ca = np.sin(pose_a[k, 2]), np.cos(pose_a[k, 2])
        sb, cb = np.sin(pose_b[k, 2]), np.cos(pose_b[k, 2])
        ta, tb = trig_idx[k, 0], trig_idx[k, 1]
        sp = sig_pos[k]
        m = 0
        n_behind = 0
        n_par = 0
        for i in range(n):
            ax = pose_a[k, 0] + sp * z[i, 0]
            ay = pose_a[k, 1] + sp * z[i, 1]
            bx = pose_b[k, 0] + sp * z[i, 3]
            by = pose_b[k, 1] + sp * z[i, 4]
            uax = sa * cos_tab[ta, i] + ca * sin_tab[ta, i]
            uay = ca * cos_tab[ta, i] - sa * sin_tab[ta, i]
            ubx = sb * cos_tab[tb, i] + cb * sin_tab[tb, i]
            uby = cb * cos_tab[tb, i] - sb * sin_tab[tb, i]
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
        _reduce(err, m, 2, out[k])
        out[k, -2] = n_behind
        out[k, -1] = n_par
    return out


@nb.njit(parallel=True, cache=True)
def pair3d_stats(
    pose_a: NDArray,
    pose_b: NDArray,
    sig_pos_a: NDArray,
    sig_pos_b: NDArray,
    trig_idx: NDArray,
    sin_tab: NDArray,
    cos_tab: NDArray,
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
    trig_idx : (C, 4) int
        Rows of the tables for A's yaw, A's pitch, B's yaw, B's pitch noise.
    sin_tab, cos_tab : (T, N)
    z : (N, 10)
        Standard-normal draws (A x, y, z, yaw, pitch, then B).
    truth : (C, 3)

    Returns
    -------
    (C, len(stat_names(3))) float64
    """
    n_cfg = pose_a.shape[0]
    n = z.shape[0]
    out = np.empty((n_cfg, len(_AXIS) * 3 + len(_TAIL)))
    for k in nb.prange(n_cfg):
        err = np.empty((n, 3))
        sya, cya = np.sin(pose_a[k, 3]), np.cos(pose_a[k, 3])
        spa, cpa = np.sin(pose_a[k, 4]), np.cos(pose_a[k, 4])
        syb, cyb = np.sin(pose_b[k, 3]), np.cos(pose_b[k, 3])
        spb, cpb = np.sin(pose_b[k, 4]), np.cos(pose_b[k, 4])
        t0, t1, t2, t3 = trig_idx[k, 0], trig_idx[k, 1], trig_idx[k, 2], trig_idx[k, 3]
        m = 0
        n_behind = 0
        n_par = 0
        for i in range(n):
            a0 = pose_a[k, 0] + sig_pos_a[k, 0] * z[i, 0]
            a1 = pose_a[k, 1] + sig_pos_a[k, 1] * z[i, 1]
            a2 = pose_a[k, 2] + sig_pos_a[k, 2] * z[i, 2]
            b0 = pose_b[k, 0] + sig_pos_b[k, 0] * z[i, 5]
            b1 = pose_b[k, 1] + sig_pos_b[k, 1] * z[i, 6]
            b2 = pose_b[k, 2] + sig_pos_b[k, 2] * z[i, 7]
            s_ya = sya * cos_tab[t0, i] + cya * sin_tab[t0, i]
            c_ya = cya * cos_tab[t0, i] - sya * sin_tab[t0, i]
            s_pa = spa * cos_tab[t1, i] + cpa * sin_tab[t1, i]
            c_pa = cpa * cos_tab[t1, i] - spa * sin_tab[t1, i]
            s_yb = syb * cos_tab[t2, i] + cyb * sin_tab[t2, i]
            c_yb = cyb * cos_tab[t2, i] - syb * sin_tab[t2, i]
            s_pb = spb * cos_tab[t3, i] + cpb * sin_tab[t3, i]
            c_pb = cpb * cos_tab[t3, i] - spb * sin_tab[t3, i]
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
            err[m, 0] = 0.5 * ((a0 + s * ua0) + (b0 + t * ub0)) - truth[k, 0]
            err[m, 1] = 0.5 * ((a1 + s * ua1) + (b1 + t * ub1)) - truth[k, 1]
            err[m, 2] = 0.5 * ((a2 + s * ua2) + (b2 + t * ub2)) - truth[k, 2]
            m += 1
        _reduce(err, m, 3, out[k])
        out[k, -2] = n_behind
        out[k, -1] = n_par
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


def run_pair2d(
    pa: NDArray,
    ha_deg: NDArray,
    pb: NDArray,
    hb_deg: NDArray,
    sigma_pos_m: NDArray,
    sigma_heading_deg: NDArray,
    z: NDArray,
    target: NDArray,
) -> dict[str, NDArray]:
    """Kernel statistics of 2-D configurations (same arguments as ``mc2d.simulate_pair_2d``)."""
    pose_a = np.column_stack([pa, np.radians(ha_deg)])
    pose_b = np.column_stack([pb, np.radians(hb_deg)])
    sh = np.column_stack([sigma_heading_deg, sigma_heading_deg]).astype(float)
    idx, st, ct = trig_tables(sh, np.array([2, 5]), z)
    out = pair2d_stats(
        np.ascontiguousarray(pose_a, dtype=float),
        np.ascontiguousarray(pose_b, dtype=float),
        np.ascontiguousarray(sigma_pos_m, dtype=float),
        idx,
        st,
        ct,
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
    idx, st, ct = trig_tables(sig_ang, np.array([3, 4, 8, 9]), z)
    out = pair3d_stats(
        pa,
        pb,
        np.ascontiguousarray(sig_a[:, 0:3], dtype=float),
        np.ascontiguousarray(sig_b[:, 0:3], dtype=float),
        idx,
        st,
        ct,
        np.ascontiguousarray(z),
        np.ascontiguousarray(truth, dtype=float),
    )
    return dict(zip(stat_names(3), out.T, strict=True))
