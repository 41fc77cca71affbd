"""Numba kernels of the error-state Kalman smoother (:mod:`sightline.fusion.smoother`).

The forward error-state filter (:func:`forward_kernel`), the Rauch-Tung-Striebel backward pass
(:func:`backward_kernel`), their 6 x 6 helpers (packed covariance storage, Cholesky solve,
measurement update) and the magnetometer-lag scores (:func:`_lag_scores`). The model and the
meaning of every argument are described in :mod:`sightline.fusion.smoother`. Compiled with
``cache=True`` and the fast-math flags of :data:`sightline.fusion.quatmath.FASTMATH`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from sightline.compiled import guard_cache
from sightline.fusion.quatmath import (
    FASTMATH,
    qexp,
    qlog,
    qmatrix,
    qmul,
    qnormalize,
    qrot,
    qrot_inv,
    qstep,
)

guard_cache(__name__)  # before any kernel is compiled or loaded from the cache

# packed upper-triangle index of a symmetric 6 x 6 matrix
_PACK = np.zeros((6, 6), dtype=np.int64)
_c = 0
for _i in range(6):
    for _j in range(_i, 6):
        _PACK[_i, _j] = _c
        _PACK[_j, _i] = _c
        _c += 1
del _c, _i, _j


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _pack(p, out, k, idx):
    """Store the upper triangle of the symmetric 6 x 6 ``p`` as row ``k`` of ``out`` (N, 21)."""
    c = 0
    for i in range(6):
        for j in range(i, 6):
            out[k, c] = p[i, j]
            c += 1


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _unpack(src, k, p, idx):
    """Inverse of :func:`_pack`."""
    c = 0
    for i in range(6):
        for j in range(i, 6):
            v = src[k, c]
            p[i, j] = v
            p[j, i] = v
            c += 1


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _chol_solve6(a, b, out, lo, y):
    """Solve ``a X = b`` (6 x 6 SPD ``a``, 6 x 6 ``b``) by Cholesky; ``lo`` (6, 6) work array.

    The diagonal of ``lo`` holds the reciprocals of the Cholesky factor's diagonal; the
    substitutions run over all six right-hand sides at once (contiguous rows, vectorised).
    """
    for i in range(6):
        for j in range(i + 1):
            acc = a[i, j]
            for k in range(j):
                acc -= lo[i, k] * lo[j, k]
            if i == j:
                lo[i, i] = 1.0 / math.sqrt(acc if acc > 1e-300 else 1e-300)
            else:
                lo[i, j] = acc * lo[j, j]
    # forward substitution L Y = B (Y in out)
    for i in range(6):
        for c in range(6):
            out[i, c] = b[i, c]
        for k in range(i):
            lik = lo[i, k]
            for c in range(6):
                out[i, c] -= lik * out[k, c]
        d = lo[i, i]
        for c in range(6):
            out[i, c] *= d
    # back substitution L^T X = Y
    for i in range(5, -1, -1):
        for k in range(i + 1, 6):
            lki = lo[k, i]
            for c in range(6):
                out[i, c] -= lki * out[k, c]
        d = lo[i, i]
        for c in range(6):
            out[i, c] *= d
    _ = y


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _update(p, hrow0, hrow1, nrows, y0, y1, r0, dx, ph0, ph1, k0, k1):
    """Kalman update of the 6-state error with 1 or 2 measurement rows touching only dtheta.

    ``hrow*`` (3,) are the dtheta parts of the rows of H; ``y*`` the residuals; ``r0`` the
    variance of each row. Updates ``p`` in place and writes the error estimate into ``dx``;
    ``ph0, ph1, k0, k1`` (6,) are work arrays.
    """
    for i in range(6):
        ph0[i] = p[i, 0] * hrow0[0] + p[i, 1] * hrow0[1] + p[i, 2] * hrow0[2]
        ph1[i] = 0.0
        if nrows == 2:
            ph1[i] = p[i, 0] * hrow1[0] + p[i, 1] * hrow1[1] + p[i, 2] * hrow1[2]
    s00 = hrow0[0] * ph0[0] + hrow0[1] * ph0[1] + hrow0[2] * ph0[2] + r0
    if nrows == 1:
        inv = 1.0 / s00
        for i in range(6):
            dx[i] = ph0[i] * inv * y0
        for i in range(6):
            ki = ph0[i] * inv
            for j in range(i, 6):
                v = p[i, j] - ki * ph0[j]
                p[i, j] = v
                p[j, i] = v
        return
    s01 = hrow0[0] * ph1[0] + hrow0[1] * ph1[1] + hrow0[2] * ph1[2]
    s11 = hrow1[0] * ph1[0] + hrow1[1] * ph1[1] + hrow1[2] * ph1[2] + r0
    det = s00 * s11 - s01 * s01
    i00, i01, i11 = s11 / det, -s01 / det, s00 / det
    for i in range(6):
        k0[i] = ph0[i] * i00 + ph1[i] * i01
        k1[i] = ph0[i] * i01 + ph1[i] * i11
        dx[i] = k0[i] * y0 + k1[i] * y1
    for i in range(6):
        for j in range(i, 6):
            v = p[i, j] - k0[i] * ph0[j] - k1[i] * ph1[j]
            p[i, j] = v
            p[j, i] = v


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", nogil=True)
def _update_bias(p, i, y, r, dx, ph):
    """Scalar Kalman update of the 6-state error with the measurement ``db_i = y`` (variance
    ``r``): a rest observation of the gyroscope bias. Updates ``p`` in place and writes the
    error estimate into ``dx``; ``ph`` (6,) is a work array."""
    c = 3 + i
    s = p[c, c] + r
    for m in range(6):
        ph[m] = p[m, c]
    for m in range(6):
        dx[m] = ph[m] / s * y
    for m in range(6):
        km = ph[m] / s
        for j in range(m, 6):
            v = p[m, j] - km * ph[j]
            p[m, j] = v
            p[j, m] = v


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", nogil=True)
def forward_kernel(
    t,
    gyr,
    nodes,
    acc_dir,
    acc_var,
    mag,
    mag_var,
    rest,
    gyr_rest,
    rest_var,
    use_gyro,
    decl_rad,
    q0,
    b0,
    p0,
    gyro_var_density,
    bias_var_density,
    tilt_coupling,
    q_plus,
    b_plus,
    q_minus,
    pp_plus,
    pp_minus,
    s_mat,
    idx,
    flags,
):
    """Forward error-state Kalman filter (see :mod:`sightline.fusion.smoother`).

    The nominal orientation is propagated with the gyroscope at every sample; the covariance
    and the measurement updates run at the ``nodes`` (M,) sample indices (increasing, first 0,
    last N - 1): between nodes ``F = [[I, -S], [0, I]]`` with ``S = sum_k R(q_k) dt_k`` and the
    process noise of the elapsed time.

    Measurements come with a per-sample variance *density* (the variance of one update is the
    density over the node interval); a non-finite density skips that measurement:

    * ``acc_dir`` (N, 3): the gravity direction ("up") in device axes, unit vectors;
      ``acc_var`` (N,) its density, rad^2 s;
    * ``mag`` (N, 3): the magnetic field (any unit); ``mag_var`` (N,) the heading density,
      rad^2 s;
    * ``rest`` (N,) bool, ``gyr_rest`` (N, 3) rad/s: at rest the (moving-mean) gyroscope reads
      its bias; ``rest_var`` its density per axis, (rad/s)^2 s.

    Writes, per node, ``q_plus`` (M, 4), ``b_plus`` (M, 3), ``q_minus`` (M, 4) the
    prediction, packed covariances ``pp_plus`` / ``pp_minus`` (M, 21), ``s_mat`` (M, 9) the
    ``S`` from the previous node, and ``flags`` (M,) int8: bit 0 accelerometer used, bit 1
    magnetometer used, bit 2 rest update.
    """
    m_nodes = nodes.shape[0]
    p = np.empty((6, 6))
    rm = np.empty((3, 3))
    sm = np.empty((3, 3))
    mm = np.empty((3, 3))
    nn = np.empty((3, 3))
    h0 = np.empty(3)
    h1 = np.empty(3)
    dx = np.empty(6)
    w0 = np.empty(6)
    w1 = np.empty(6)
    w2 = np.empty(6)
    w3 = np.empty(6)
    for i in range(6):
        for j in range(6):
            p[i, j] = p0[i, j]
    qw, qx, qy, qz = q0[0], q0[1], q0[2], q0[3]
    bx, by, bz = b0[0], b0[1], b0[2]
    n = t.shape[0]
    dt0 = (t[n - 1] - t[0]) / (n - 1) if n > 1 else 1.0
    for jn in range(m_nodes):
        k = nodes[jn]
        span = dt0
        for i in range(3):
            for j in range(3):
                sm[i, j] = 0.0
        if jn > 0:
            span = t[k] - t[nodes[jn - 1]]
            for kk in range(nodes[jn - 1] + 1, k + 1):
                if use_gyro:
                    dt = t[kk] - t[kk - 1]
                    g0, g1, g2 = gyr[kk, 0], gyr[kk, 1], gyr[kk, 2]
                    qw, qx, qy, qz = qstep(qw, qx, qy, qz, g0, g1, g2, bx, by, bz, dt)
                    qmatrix(qw, qx, qy, qz, rm)
                    for i in range(3):
                        for j in range(3):
                            sm[i, j] += rm[i, j] * dt
            if use_gyro:
                # F = [[I, -S], [0, I]]: M = S Pbb, N = Pab S^T
                for i in range(3):
                    for j in range(3):
                        a_ = 0.0
                        c_ = 0.0
                        for m in range(3):
                            a_ += sm[i, m] * p[3 + m, 3 + j]
                            c_ += p[i, 3 + m] * sm[j, m]
                        mm[i, j] = a_
                        nn[i, j] = c_
                qa = gyro_var_density * span
                for i in range(3):
                    for j in range(i, 3):
                        mr = 0.0
                        for m in range(3):
                            mr += mm[i, m] * sm[j, m]
                        v = p[i, j] - (nn[i, j] + nn[j, i]) + mr
                        if i == j:
                            v += qa
                        p[i, j] = v
                        p[j, i] = v
                for i in range(3):
                    for j in range(3):
                        v = p[i, 3 + j] - mm[i, j]
                        p[i, 3 + j] = v
                        p[3 + j, i] = v
                qb = bias_var_density * span
                for i in range(3):
                    p[3 + i, 3 + i] += qb
            else:
                qa = gyro_var_density * span
                for i in range(3):
                    p[i, i] += qa
        for i in range(3):
            for j in range(3):
                s_mat[jn, 3 * i + j] = sm[i, j]
        q_minus[jn, 0], q_minus[jn, 1], q_minus[jn, 2], q_minus[jn, 3] = qw, qx, qy, qz
        _pack(p, pp_minus, jn, idx)
        fl = 0
        # accelerometer: the gravity direction
        va = acc_var[k]
        if math.isfinite(va):
            ux, uy, uz = acc_dir[k, 0], acc_dir[k, 1], acc_dir[k, 2]
            if math.isfinite(ux) and math.isfinite(uy) and math.isfinite(uz):
                aex, aey, aez = qrot(qw, qx, qy, qz, ux, uy, uz)
                # residual e_U - a_e = -[a_e x] dtheta, rows E and N
                h0[0], h0[1], h0[2] = 0.0, aez, -aey
                h1[0], h1[1], h1[2] = -aez, 0.0, aex
                _update(p, h0, h1, 2, -aex, -aey, va / span, dx, w0, w1, w2, w3)
                ew, ex, ey, ez = qexp(dx[0], dx[1], dx[2])
                qw, qx, qy, qz = qnormalize(*qmul(ew, ex, ey, ez, qw, qx, qy, qz))
                if use_gyro:
                    bx, by, bz = bx + dx[3], by + dx[4], bz + dx[5]
                fl |= 1
        # magnetometer: heading only
        vm = mag_var[k]
        if math.isfinite(vm):
            mx, my, mz = mag[k, 0], mag[k, 1], mag[k, 2]
            mn = math.sqrt(mx * mx + my * my + mz * mz)
            if math.isfinite(mn) and mn > 0.0:
                mex, mey, mez = qrot(qw, qx, qy, qz, mx / mn, my / mn, mz / mn)
                hh = mex * mex + mey * mey
                if hh > 1e-6:
                    y = decl_rad - math.atan2(mex, mey)
                    y = (y + math.pi) % (2.0 * math.pi) - math.pi
                    if tilt_coupling:
                        h0[0], h0[1], h0[2] = mez * mex / hh, mez * mey / hh, -1.0
                    else:
                        h0[0], h0[1], h0[2] = 0.0, 0.0, -1.0
                    _update(p, h0, h1, 1, y, 0.0, vm / span, dx, w0, w1, w2, w3)
                    ew, ex, ey, ez = qexp(dx[0], dx[1], dx[2])
                    qw, qx, qy, qz = qnormalize(*qmul(ew, ex, ey, ez, qw, qx, qy, qz))
                    if use_gyro:
                        bx, by, bz = bx + dx[3], by + dx[4], bz + dx[5]
                    fl |= 2
        # rest: the moving-mean gyroscope is its bias
        if use_gyro and rest[k]:
            r = rest_var / span
            for i in range(3):
                bi = bx if i == 0 else (by if i == 1 else bz)
                _update_bias(p, i, gyr_rest[k, i] - bi, r, dx, w0)
                ew, ex, ey, ez = qexp(dx[0], dx[1], dx[2])
                qw, qx, qy, qz = qnormalize(*qmul(ew, ex, ey, ez, qw, qx, qy, qz))
                bx, by, bz = bx + dx[3], by + dx[4], bz + dx[5]
            fl |= 4
        flags[jn] = fl
        q_plus[jn, 0], q_plus[jn, 1], q_plus[jn, 2], q_plus[jn, 3] = qw, qx, qy, qz
        b_plus[jn, 0], b_plus[jn, 1], b_plus[jn, 2] = bx, by, bz
        _pack(p, pp_plus, jn, idx)


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", nogil=True)
def rotate_kernel(q, v, inverse, out):
    """``R(q_k) v_k`` (or ``R(q_k)^T v_k`` with ``inverse``) for (N, 4) and (N, 3)."""
    for k in range(q.shape[0]):
        if inverse:
            a, b, c = qrot_inv(q[k, 0], q[k, 1], q[k, 2], q[k, 3], v[k, 0], v[k, 1], v[k, 2])
        else:
            a, b, c = qrot(q[k, 0], q[k, 1], q[k, 2], q[k, 3], v[k, 0], v[k, 1], v[k, 2])
        out[k, 0], out[k, 1], out[k, 2] = a, b, c


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", nogil=True)
def backward_kernel(
    use_gyro, q_plus, b_plus, q_minus, pp_plus, pp_minus, s_mat, idx, q_s, b_s, cov_s
):
    """Rauch-Tung-Striebel backward pass over the forward results at the M nodes.

    ``F_{k+1} = [[I, -S_{k+1}], [0, I]]`` (``s_mat`` (M, 9) from :func:`forward_kernel`);
    ``C_k = P_k^+ F_{k+1}^T (P_{k+1}^-)^{-1}``; the smoothed error at ``k`` is ``C_k`` times the
    difference between the smoothed and the predicted state at ``k+1``, injected into
    ``x_k^+``; ``P_k^s = P_k^+ + C_k (P_{k+1}^s - P_{k+1}^-) C_k^T``. Writes ``q_s`` (N, 4),
    ``b_s`` (M, 3) and the attitude block of ``P^s`` into ``cov_s`` (M, 3, 3) (rad^2).
    """
    n = q_plus.shape[0]
    ps = np.empty((6, 6))
    pp = np.empty((6, 6))
    pm = np.empty((6, 6))
    fp = np.empty((6, 6))
    ct = np.empty((6, 6))
    dd = np.empty((6, 6))
    tmp = np.empty((6, 6))
    lo = np.empty((6, 6))
    yv = np.empty(6)
    d = np.empty(6)
    e = np.empty(6)
    k = n - 1
    _unpack(pp_plus, k, ps, idx)
    for i in range(4):
        q_s[k, i] = q_plus[k, i]
    for i in range(3):
        b_s[k, i] = b_plus[k, i]
        for j in range(3):
            cov_s[k, i, j] = ps[i, j]
    for k in range(n - 2, -1, -1):
        _unpack(pp_plus, k, pp, idx)
        _unpack(pp_minus, k + 1, pm, idx)
        # F P^+ with F = [[I, -S], [0, I]] (S accumulated up to node k+1)
        if use_gyro:
            for i in range(3):
                for j in range(6):
                    a_ = pp[i, j]
                    for m in range(3):
                        a_ -= s_mat[k + 1, 3 * i + m] * pp[3 + m, j]
                    fp[i, j] = a_
            for i in range(3, 6):
                for j in range(6):
                    fp[i, j] = pp[i, j]
        else:
            for i in range(6):
                for j in range(6):
                    fp[i, j] = pp[i, j]
        # C^T = (P^-)^{-1} F P^+
        _chol_solve6(pm, fp, ct, lo, yv)
        # d = x^s_{k+1} - x^-_{k+1}
        sw, sx, sy, sz = q_s[k + 1, 0], q_s[k + 1, 1], q_s[k + 1, 2], q_s[k + 1, 3]
        mw, mx, my, mz = q_minus[k + 1, 0], q_minus[k + 1, 1], q_minus[k + 1, 2], q_minus[k + 1, 3]
        d[0], d[1], d[2] = qlog(*qmul(sw, sx, sy, sz, mw, -mx, -my, -mz))
        for i in range(3):
            d[3 + i] = b_s[k + 1, i] - b_plus[k, i]
        for i in range(6):
            a_ = 0.0
            for m in range(6):
                a_ += ct[m, i] * d[m]
            e[i] = a_
        ew, ex, ey, ez = qexp(e[0], e[1], e[2])
        qw, qx, qy, qz = qnormalize(
            *qmul(ew, ex, ey, ez, q_plus[k, 0], q_plus[k, 1], q_plus[k, 2], q_plus[k, 3])
        )
        q_s[k, 0], q_s[k, 1], q_s[k, 2], q_s[k, 3] = qw, qx, qy, qz
        for i in range(3):
            b_s[k, i] = b_plus[k, i] + (e[3 + i] if use_gyro else 0.0)
        # P^s_k = P^+ + C (P^s_{k+1} - P^-_{k+1}) C^T, in axpy form (contiguous rows)
        for i in range(6):
            for j in range(6):
                dd[i, j] = ps[i, j] - pm[i, j]
        for i in range(6):
            for j in range(6):
                tmp[i, j] = 0.0
            for m in range(6):
                cim = ct[m, i]
                for j in range(6):
                    tmp[i, j] += cim * dd[m, j]
        for i in range(6):
            for j in range(6):
                ps[i, j] = pp[i, j]
            for m in range(6):
                tim = tmp[i, m]
                for j in range(6):
                    ps[i, j] += tim * ct[m, j]
        for i in range(6):
            for j in range(i + 1, 6):
                v = 0.5 * (ps[i, j] + ps[j, i])
                ps[i, j] = v
                ps[j, i] = v
        for i in range(3):
            for j in range(3):
                cov_s[k, i, j] = ps[i, j]


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", nogil=True)
def _lag_scores(q, mag, ok, shifts, stride, chunk, scores):
    """Spread of the magnetometer in the frame of ``q``, ``1 - |mean unit vector|`` per chunk
    of ``chunk`` samples (weighted by their count, so a slowly drifting ``q`` does no harm),
    for each integer shift.

    ``q`` (N, 4) orientations, ``mag`` (N, 3), ``ok`` (N,) usable samples, ``shifts`` (S,)
    sample shifts (the field at ``k`` is read from ``k + shift``), every ``stride``-th sample.
    """
    n = q.shape[0]
    for si in range(shifts.shape[0]):
        s = shifts[si]
        total = 0.0
        cnt_all = 0
        for c0 in range(0, n, chunk):
            sx = 0.0
            sy = 0.0
            sz = 0.0
            cnt = 0
            for k in range(c0, min(n, c0 + chunk), stride):
                j = k + s
                if j < 0 or j >= n or not ok[k] or not ok[j]:
                    continue
                mx, my, mz = mag[j, 0], mag[j, 1], mag[j, 2]
                mn = math.sqrt(mx * mx + my * my + mz * mz)
                if not (mn > 0.0):
                    continue
                ex, ey, ez = qrot(q[k, 0], q[k, 1], q[k, 2], q[k, 3], mx / mn, my / mn, mz / mn)
                sx += ex
                sy += ey
                sz += ez
                cnt += 1
            if cnt > 0:
                total += cnt - math.sqrt(sx * sx + sy * sy + sz * sz)
                cnt_all += cnt
        if cnt_all == 0:
            scores[si] = math.nan
        else:
            scores[si] = total / cnt_all


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", nogil=True)
def fill_kernel(t, gyr, nodes, use_gyro, blend, q_n, b_n, cov_n, q_out, b_out, cov_out):
    """Every sample from the node estimates: from node ``j`` the gyroscope (less the node's
    bias) is integrated up to node ``j + 1``; with ``blend`` the mismatch
    ``e = log(q_{j+1} * conj(q_prop))`` there is spread linearly over the interval,
    ``q_k = exp(f e) * q_prop_k`` (exact at both nodes), else (a forward filter) none. Without
    a gyroscope the nodes are slerped. Bias and covariance are the node's before the next."""
    m_nodes = nodes.shape[0]
    for jn in range(m_nodes):
        k0 = nodes[jn]
        for i in range(4):
            q_out[k0, i] = q_n[jn, i]
        for i in range(3):
            b_out[k0, i] = b_n[jn, i]
            for j in range(3):
                cov_out[k0, i, j] = cov_n[jn, i, j]
        if jn == m_nodes - 1:
            break
        k1 = nodes[jn + 1]
        qw, qx, qy, qz = q_n[jn, 0], q_n[jn, 1], q_n[jn, 2], q_n[jn, 3]
        bx, by, bz = b_n[jn, 0], b_n[jn, 1], b_n[jn, 2]
        for kk in range(k0 + 1, k1 + 1):
            if use_gyro:
                dt = t[kk] - t[kk - 1]
                g0, g1, g2 = gyr[kk, 0], gyr[kk, 1], gyr[kk, 2]
                qw, qx, qy, qz = qstep(qw, qx, qy, qz, g0, g1, g2, bx, by, bz, dt)
            q_out[kk, 0], q_out[kk, 1], q_out[kk, 2], q_out[kk, 3] = qw, qx, qy, qz
        ex_, ey_, ez_ = 0.0, 0.0, 0.0
        if blend or not use_gyro:
            ex_, ey_, ez_ = qlog(
                *qmul(
                    q_n[jn + 1, 0],
                    q_n[jn + 1, 1],
                    q_n[jn + 1, 2],
                    q_n[jn + 1, 3],
                    qw,
                    -qx,
                    -qy,
                    -qz,
                )
            )
        span = t[k1] - t[k0]
        for kk in range(k0 + 1, k1):
            f = (t[kk] - t[k0]) / span
            ew, ex, ey, ez = qexp(f * ex_, f * ey_, f * ez_)
            pw, px, py, pz = q_out[kk, 0], q_out[kk, 1], q_out[kk, 2], q_out[kk, 3]
            pw, px, py, pz = qnormalize(*qmul(ew, ex, ey, ez, pw, px, py, pz))
            q_out[kk, 0], q_out[kk, 1], q_out[kk, 2], q_out[kk, 3] = pw, px, py, pz
            for i in range(3):
                b_out[kk, i] = b_n[jn, i]
                for j in range(3):
                    cov_out[kk, i, j] = cov_n[jn, i, j]
