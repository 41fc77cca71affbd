"""Compiled (numba) Monte Carlo kernels: simulate every draw of one block for every
configuration and reduce each configuration's errors to power sums and a radial histogram
(:mod:`sightline.studies.moments`) without materialising the cloud.

The kernels compute exactly what the numpy definitions do (``mc2d.simulate_pair_2d`` /
``mc3d.simulate_pair_3d`` followed by ``moments.moment_sums`` and
``moments.radial_histogram``); the tests check the two agree. Parallel over configurations
only (each configuration is reduced by one thread, in draw order), so results do not depend on
the number of threads; :func:`set_threads` gives a job's parallel kernels its ``threads``.
"""

from __future__ import annotations

import numba as nb
import numpy as np
from numpy.typing import NDArray

from sightline.compiled import guard_cache
from sightline.studies.common import PARALLEL_SIN_TOL, Pairs2D
from sightline.studies.moments import HIST_EDGES, HIST_LO, HIST_LOG_WIDTH, sum_names

guard_cache(__name__)  # before any kernel is compiled or loaded from the cache

#: Power sums per configuration in 2-D and 3-D (the order of ``moments.sum_names``).
K2 = len(sum_names(2))
K3 = len(sum_names(3))
_LOG_LO = float(np.log(HIST_LO))
_INV_W = float(1.0 / HIST_LOG_WIDTH)


def set_threads(threads: int) -> None:
    """Run the parallel kernels called from this thread on ``threads`` threads.

    The chunk jobs call it with their rule's ``threads:`` (numba's setting is per calling
    thread, so jobs run in threads of one Snakemake process do not disturb each other).
    """
    nb.set_num_threads(max(1, min(int(threads), nb.config.NUMBA_NUM_THREADS)))


@nb.njit(cache=True)
def _bin(rel: float, edges: NDArray) -> int:
    """Histogram index of a radial error ``rel`` (relative to the reference radius).

    0 below ``edges[0]``, ``len(edges)`` at or above ``edges[-1]``, else ``j`` with
    ``edges[j-1] <= rel < edges[j]`` (the log gives a first guess, the edges decide, so the
    index is the one ``numpy.searchsorted(edges, rel, "right")`` gives).
    """
    last = edges.shape[0] - 1
    if not rel >= edges[0]:
        return 0
    if rel >= edges[last]:
        return last + 1
    i = int((np.log(rel) - _LOG_LO) * _INV_W)
    i = min(max(i, 0), last - 1)
    while rel < edges[i]:
        i -= 1
    while rel >= edges[i + 1]:
        i += 1
    return i + 1


@nb.njit(cache=True)
def _radial(r: float, r_ref: float, edges: NDArray, hist: NDArray, ext: NDArray) -> None:
    """Count radial error ``r`` in a histogram row and update the row's extremes."""
    hist[_bin(r / r_ref, edges)] += 1
    if r < ext[0]:
        ext[0] = r
    if r > ext[1]:
        ext[1] = r


@nb.njit(cache=True)
def _acc2(acc: NDArray, x: float, y: float, r: float) -> None:
    """Add one 2-D error to the power sums (order of ``moments.sum_names(2)``)."""
    x2, y2 = x * x, y * y
    acc[0] += x
    acc[1] += x2
    acc[2] += x2 * x
    acc[3] += x2 * x2
    acc[4] += y
    acc[5] += y2
    acc[6] += y2 * y
    acc[7] += y2 * y2
    acc[8] += x * y
    acc[9] += x2 * y
    acc[10] += x * y2
    acc[11] += x2 * y2
    acc[12] += r


@nb.njit(cache=True)
def _acc3(acc: NDArray, x: float, y: float, z: float, r: float) -> None:
    """Add one 3-D error to the power sums (order of ``moments.sum_names(3)``)."""
    x2, y2, z2 = x * x, y * y, z * z
    acc[0] += x
    acc[1] += x2
    acc[2] += x2 * x
    acc[3] += x2 * x2
    acc[4] += y
    acc[5] += y2
    acc[6] += y2 * y
    acc[7] += y2 * y2
    acc[8] += z
    acc[9] += z2
    acc[10] += z2 * z
    acc[11] += z2 * z2
    acc[12] += x * y
    acc[13] += x2 * y
    acc[14] += x * y2
    acc[15] += x2 * y2
    acc[16] += x * z
    acc[17] += x2 * z
    acc[18] += x * z2
    acc[19] += x2 * z2
    acc[20] += y * z
    acc[21] += y2 * z
    acc[22] += y * z2
    acc[23] += y2 * z2
    acc[24] += r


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
    pa: NDArray,
    pb: NDArray,
    sp: float,
    rows: NDArray,
    tabs: tuple,
    z: NDArray,
    target: NDArray,
    hist_ref: tuple,
    acc: NDArray,
    counts: NDArray,
) -> None:
    """One 2-D configuration's draws into its sums ``acc``, ``counts`` and histogram row.

    ``hist_ref`` is ``(r_ref, edges, hist row, extremes row)``; ``counts`` gets
    ``n, n_behind, n_parallel``.
    """
    sin_tab, cos_tab = tabs
    r_ref, edges, hist, ext = hist_ref
    sa, ca = np.sin(pa[2]), np.cos(pa[2])
    sb, cb = np.sin(pb[2]), np.cos(pb[2])
    for i in range(z.shape[0]):
        ax = pa[0] + sp * z[i, 0]
        ay = pa[1] + sp * z[i, 1]
        bx = pb[0] + sp * z[i, 3]
        by = pb[1] + sp * z[i, 4]
        uax, uay = _plus_noise(sa, ca, rows[0], i, sin_tab, cos_tab)
        ubx, uby = _plus_noise(sb, cb, rows[1], i, sin_tab, cos_tab)
        cross = uax * uby - uay * ubx
        if abs(cross) < PARALLEL_SIN_TOL:
            counts[2] += 1
            continue
        dx, dy = bx - ax, by - ay
        ra = (dx * uby - dy * ubx) / cross
        rb = (dx * uay - dy * uax) / cross
        if ra < 0 or rb < 0:
            counts[1] += 1
            continue
        ex = ax + ra * uax - target[0]
        ey = ay + ra * uay - target[1]
        r = np.sqrt(ex * ex + ey * ey)
        _acc2(acc, ex, ey, r)
        _radial(r, r_ref, edges, hist, ext)
        counts[0] += 1


@nb.njit(parallel=True, cache=True)
def pair2d_block(
    pose_a: NDArray,
    pose_b: NDArray,
    sig_pos: NDArray,
    trig: tuple,
    z: NDArray,
    target: NDArray,
    hist_ref: tuple,
) -> tuple[NDArray, NDArray]:
    """Power sums of one block of C two-observer 2-D configurations.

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
        The block's standard-normal draws (A x, y, heading, B x, y, heading).
    target : (2,)
    hist_ref : (r_ref (C,), edges, hist (C, B) uint32, ext (C, 2))
        Reference radii, ``moments.HIST_EDGES``, and the histogram rows and extremes, which
        the block's kept errors are added to (in place).

    Returns
    -------
    counts (C, 3) int64 (n, n_behind, n_parallel), sums (C, K2) float64
    """
    trig_idx, sin_tab, cos_tab = trig
    r_ref, edges, hist, ext = hist_ref
    c = pose_a.shape[0]
    sums = np.zeros((c, K2))
    counts = np.zeros((c, 3), dtype=np.int64)
    for k in nb.prange(c):
        _pair2d_one(
            pose_a[k],
            pose_b[k],
            sig_pos[k],
            trig_idx[k],
            (sin_tab, cos_tab),
            z,
            target,
            (r_ref[k], edges, hist[k], ext[k]),
            sums[k],
            counts[k],
        )
    return counts, sums


@nb.njit(cache=True)
def _pair3d_one(
    pa: NDArray,
    pb: NDArray,
    sig: tuple,
    rows: NDArray,
    tabs: tuple,
    z: NDArray,
    truth: NDArray,
    hist_ref: tuple,
    acc: NDArray,
    counts: NDArray,
) -> None:
    """One 3-D configuration's draws into its sums (see :func:`pair3d_block`).

    ``sig`` holds the position noise (3,) of A and of B, m; the rest as :func:`_pair2d_one`.
    """
    sin_tab, cos_tab = tabs
    spos_a, spos_b = sig
    r_ref, edges, hist, ext = hist_ref
    sya, cya = np.sin(pa[3]), np.cos(pa[3])
    spa, cpa = np.sin(pa[4]), np.cos(pa[4])
    syb, cyb = np.sin(pb[3]), np.cos(pb[3])
    spb, cpb = np.sin(pb[4]), np.cos(pb[4])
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
            counts[2] += 1
            continue
        s = (bb * e - d) / den
        t = (e - bb * d) / den
        if s < 0 or t < 0:
            counts[1] += 1
            continue
        ex = 0.5 * ((a0 + s * ua0) + (b0 + t * ub0)) - truth[0]
        ey = 0.5 * ((a1 + s * ua1) + (b1 + t * ub1)) - truth[1]
        ez = 0.5 * ((a2 + s * ua2) + (b2 + t * ub2)) - truth[2]
        r = np.sqrt(ex * ex + ey * ey + ez * ez)
        _acc3(acc, ex, ey, ez, r)
        _radial(r, r_ref, edges, hist, ext)
        counts[0] += 1


@nb.njit(parallel=True, cache=True)
def pair3d_block(
    pose_a: NDArray,
    pose_b: NDArray,
    sig_pos: tuple,
    trig: tuple,
    z: NDArray,
    truth: NDArray,
    hist_ref: tuple,
) -> tuple[NDArray, NDArray]:
    """Power sums of one block of C two-observer 3-D least-squares configurations.

    Parameters
    ----------
    pose_a, pose_b : (C, 5)
        ``x_m, y_m, z_m, yaw_rad, pitch_rad``.
    sig_pos : (sig_pos_a (C, 3), sig_pos_b (C, 3))
        Position noise per axis, m.
    trig : (trig_idx (C, 4) int, sin_tab, cos_tab)
        :func:`trig_tables` of A's yaw, A's pitch, B's yaw and B's pitch noise.
    z : (N, 10)
        The block's standard-normal draws (A x, y, z, yaw, pitch, then B).
    truth : (C, 3)
        Point each configuration's errors are taken from, m.
    hist_ref : as :func:`pair2d_block`

    Returns
    -------
    counts (C, 3) int64 (n, n_behind, n_parallel), sums (C, K3) float64
    """
    trig_idx, sin_tab, cos_tab = trig
    sig_pos_a, sig_pos_b = sig_pos
    r_ref, edges, hist, ext = hist_ref
    c = pose_a.shape[0]
    sums = np.zeros((c, K3))
    counts = np.zeros((c, 3), dtype=np.int64)
    for k in nb.prange(c):
        _pair3d_one(
            pose_a[k],
            pose_b[k],
            (sig_pos_a[k], sig_pos_b[k]),
            trig_idx[k],
            (sin_tab, cos_tab),
            z,
            truth[k],
            (r_ref[k], edges, hist[k], ext[k]),
            sums[k],
            counts[k],
        )
    return counts, sums


@nb.njit(parallel=True, cache=True)
def error_block(err: NDArray, hist_ref: tuple) -> tuple[NDArray, NDArray]:
    """Power sums of given error clouds ``err`` (C, N, D), D = 2 or 3, NaN rows excluded.

    ``hist_ref`` as :func:`pair2d_block`. Returns ``n (C,) int64, sums (C, K2 or K3)``.
    """
    r_ref, edges, hist, ext = hist_ref
    c, n, dim = err.shape
    sums = np.zeros((c, K2 if dim == 2 else K3))
    kept = np.zeros(c, dtype=np.int64)
    for k in nb.prange(c):
        acc, h, x_ = sums[k], hist[k], ext[k]
        ref = r_ref[k]
        e = err[k]
        for i in range(n):
            x = e[i, 0]
            y = e[i, 1]
            zz = e[i, 2] if dim == 3 else 0.0
            if not (np.isfinite(x) and np.isfinite(y) and np.isfinite(zz)):
                continue
            if dim == 2:
                r = np.sqrt(x * x + y * y)
                _acc2(acc, x, y, r)
            else:
                r = np.sqrt(x * x + y * y + zz * zz)
                _acc3(acc, x, y, zz, r)
            _radial(r, ref, edges, h, x_)
            kept[k] += 1
    return kept, sums


@nb.njit(cache=True)
def pair_sums(ra: NDArray, rb: NDArray) -> tuple[NDArray, NDArray]:
    """Sums of paired radial errors (P, N) of two runs sharing their draws.

    Over the draws both runs kept (``d = ra - rb``): returns ``n (P,)`` and
    ``(sum d, sum d^2, sum ra, sum ra^2, sum d ra)`` (P, 5), in draw order.
    """
    p, n = ra.shape
    out = np.zeros((p, 5))
    cnt = np.zeros(p, dtype=np.int64)
    for k in range(p):
        for i in range(n):
            a = ra[k, i]
            b = rb[k, i]
            if not (np.isfinite(a) and np.isfinite(b)):
                continue
            d = a - b
            cnt[k] += 1
            out[k, 0] += d
            out[k, 1] += d * d
            out[k, 2] += a
            out[k, 3] += a * a
            out[k, 4] += d * a
    return cnt, out


def new_histogram(n_configs: int) -> tuple[NDArray, NDArray]:
    """Empty histogram rows (C, HIST_BINS + 2) uint32 and extremes (C, 2) (+inf, -inf)."""
    hist = np.zeros((n_configs, HIST_EDGES.size + 1), dtype=np.uint32)
    ext = np.empty((n_configs, 2))
    ext[:, 0], ext[:, 1] = np.inf, -np.inf
    return hist, ext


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
    sig = np.asarray(sigmas_deg, dtype=np.float64)
    cols = np.broadcast_to(np.asarray(z_cols), sig.shape)
    keys, inv = np.unique(np.column_stack([sig.ravel(), cols.ravel()]), axis=0, return_inverse=True)
    ang = np.radians(keys[:, 0])[:, None] * z[:, keys[:, 1].astype(np.int64)].T
    return inv.reshape(sig.shape).astype(np.int64), np.sin(ang), np.cos(ang)


def pair2d_sums(
    pairs: Pairs2D, z: NDArray, target: NDArray, r_ref: NDArray, hist: NDArray, ext: NDArray
) -> tuple[NDArray, NDArray]:
    """Kernel sums of one block of 2-D configurations (arguments of ``mc2d.simulate_pair_2d``).

    ``r_ref`` (C,) are the histogram reference radii; ``hist`` and ``ext``
    (:func:`new_histogram`) get the block's radial errors added. Returns ``counts (C, 3)``
    (n, n_behind, n_parallel) and ``sums (C, K2)``.
    """
    pa, ha_deg, pb, hb_deg, sigma_pos_m, sigma_heading_deg = pairs
    pose_a = np.column_stack([pa, np.radians(ha_deg)])
    pose_b = np.column_stack([pb, np.radians(hb_deg)])
    sh = np.column_stack([sigma_heading_deg, sigma_heading_deg]).astype(float)
    return pair2d_block(
        np.ascontiguousarray(pose_a, dtype=float),
        np.ascontiguousarray(pose_b, dtype=float),
        np.ascontiguousarray(sigma_pos_m, dtype=float),
        trig_tables(sh, np.array([2, 5]), z),
        np.ascontiguousarray(z),
        np.asarray(target, float),
        (np.ascontiguousarray(r_ref, dtype=float), HIST_EDGES, hist, ext),
    )


def pair3d_sums(
    pose_a: NDArray,
    pose_b: NDArray,
    sig: tuple[NDArray, NDArray],
    z: NDArray,
    truth: NDArray,
    hist_ref: tuple[NDArray, NDArray, NDArray],
) -> tuple[NDArray, NDArray]:
    """Kernel sums of one block of 3-D configurations (arguments of ``mc3d.simulate_pair_3d``).

    ``sig`` is ``(sig_a, sig_b)`` (C, 5) each; ``hist_ref`` is ``(r_ref, hist, ext)`` as
    :func:`pair2d_sums`. Returns ``counts (C, 3)`` and ``sums (C, K3)``.
    """
    sig_a, sig_b = sig
    r_ref, hist, ext = hist_ref
    pa = np.array(pose_a, dtype=float)
    pb = np.array(pose_b, dtype=float)
    pa[:, 3:5] = np.radians(pa[:, 3:5])
    pb[:, 3:5] = np.radians(pb[:, 3:5])
    sig_ang = np.column_stack([sig_a[:, 3], sig_a[:, 4], sig_b[:, 3], sig_b[:, 4]]).astype(float)
    return pair3d_block(
        pa,
        pb,
        (
            np.ascontiguousarray(sig_a[:, 0:3], dtype=float),
            np.ascontiguousarray(sig_b[:, 0:3], dtype=float),
        ),
        trig_tables(sig_ang, np.array([3, 4, 8, 9]), z),
        np.ascontiguousarray(z),
        np.ascontiguousarray(truth, dtype=float),
        (np.ascontiguousarray(r_ref, dtype=float), HIST_EDGES, hist, ext),
    )


def error_sums(
    err: NDArray, r_ref: NDArray, hist: NDArray, ext: NDArray
) -> tuple[NDArray, NDArray]:
    """:func:`error_block` of error clouds (C, N, D); returns ``n (C,)`` and ``sums``."""
    return error_block(
        np.ascontiguousarray(err, dtype=float),
        (np.ascontiguousarray(r_ref, dtype=float), HIST_EDGES, hist, ext),
    )
