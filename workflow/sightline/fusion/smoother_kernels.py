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

from sightline.fusion.quatmath import (
    FASTMATH,
    qexp,
    qlog,
    qmatrix,
    qmul,
    qnormalize,
    qrot,
)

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


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def forward_kernel(
    t,
    gyr,
    acc,
    mag,
    mag_ok,
    use_gyro,
    decl_rad,
    q0,
    b0,
    p0,
    gyro_var_density,
    bias_var_density,
    acc_var_density,
    acc_gate,
    acc_dev_var_density,
    g_ref,
    heading_var_density,
    mag_norm_gate,
    mag_dip_gate,
    m_ref,
    dip_ref,
    tilt_coupling,
    q_plus,
    b_plus,
    q_minus,
    pp_plus,
    pp_minus,
    idx,
    flags,
):
    """Forward error-state Kalman filter over N samples (see the module docstring).

    Noise is given as densities so that the result does not depend on the sampling rate:
    process variances per step are ``density * dt``, measurement variances ``density / dt``.
    ``mag_ok`` (N,) bool marks the magnetometer samples that may be used at all.

    Writes ``q_plus`` (N, 4), ``b_plus`` (N, 3), ``q_minus`` (N, 4) the prediction at k, packed
    covariances ``pp_plus`` / ``pp_minus`` (N, 21) and ``flags`` (N,) int8: bit 0 accelerometer
    used, bit 1 magnetometer used.
    """
    n = t.shape[0]
    p = np.empty((6, 6))
    rm = np.empty((3, 3))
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
    dt0 = t[1] - t[0] if n > 1 else 1.0
    for k in range(n):
        dt = t[k] - t[k - 1] if k > 0 else dt0
        if k > 0:
            if use_gyro:
                wx, wy, wz = gyr[k, 0] - bx, gyr[k, 1] - by, gyr[k, 2] - bz
                if not (math.isfinite(wx) and math.isfinite(wy) and math.isfinite(wz)):
                    wx, wy, wz = 0.0, 0.0, 0.0
                ew, ex, ey, ez = qexp(wx * dt, wy * dt, wz * dt)
                qw, qx, qy, qz = qnormalize(*qmul(qw, qx, qy, qz, ew, ex, ey, ez))
                qmatrix(qw, qx, qy, qz, rm)
                # F = [[I, -R dt], [0, I]]: M = R Pbb, N = Pab R^T
                for i in range(3):
                    for j in range(3):
                        a_ = 0.0
                        c_ = 0.0
                        for m in range(3):
                            a_ += rm[i, m] * p[3 + m, 3 + j]
                            c_ += p[i, 3 + m] * rm[j, m]
                        mm[i, j] = a_
                        nn[i, j] = c_
                qa = gyro_var_density * dt
                for i in range(3):
                    for j in range(i, 3):
                        mr = 0.0
                        for m in range(3):
                            mr += mm[i, m] * rm[j, m]
                        v = p[i, j] - dt * (nn[i, j] + nn[j, i]) + dt * dt * mr
                        if i == j:
                            v += qa
                        p[i, j] = v
                        p[j, i] = v
                for i in range(3):
                    for j in range(3):
                        v = p[i, 3 + j] - dt * mm[i, j]
                        p[i, 3 + j] = v
                        p[3 + j, i] = v
                qb = bias_var_density * dt
                for i in range(3):
                    p[3 + i, 3 + i] += qb
            else:
                qa = gyro_var_density * dt
                for i in range(3):
                    p[i, i] += qa
        q_minus[k, 0], q_minus[k, 1], q_minus[k, 2], q_minus[k, 3] = qw, qx, qy, qz
        _pack(p, pp_minus, k, idx)
        fl = 0
        # accelerometer: gravity direction, linear-acceleration gating
        ax, ay, az = acc[k, 0], acc[k, 1], acc[k, 2]
        an = math.sqrt(ax * ax + ay * ay + az * az)
        if math.isfinite(an) and an > 0.0:
            dev = abs(an - g_ref)
            if dev <= acc_gate:
                aex, aey, aez = qrot(qw, qx, qy, qz, ax / an, ay / an, az / an)
                # residual e_U - a_e = -[a_e x] dtheta, rows E and N
                h0[0], h0[1], h0[2] = 0.0, aez, -aey
                h1[0], h1[1], h1[2] = -aez, 0.0, aex
                r = (acc_var_density + acc_dev_var_density * dev * dev) / dt
                _update(p, h0, h1, 2, -aex, -aey, r, dx, w0, w1, w2, w3)
                ew, ex, ey, ez = qexp(dx[0], dx[1], dx[2])
                qw, qx, qy, qz = qnormalize(*qmul(ew, ex, ey, ez, qw, qx, qy, qz))
                if use_gyro:
                    bx, by, bz = bx + dx[3], by + dx[4], bz + dx[5]
                fl |= 1
        # magnetometer: heading only, magnetic-disturbance gating
        if mag_ok[k]:
            mx, my, mz = mag[k, 0], mag[k, 1], mag[k, 2]
            mn = math.sqrt(mx * mx + my * my + mz * mz)
            if math.isfinite(mn) and mn > 0.0 and abs(mn - m_ref) <= mag_norm_gate:
                mex, mey, mez = qrot(qw, qx, qy, qz, mx / mn, my / mn, mz / mn)
                dip = math.asin(max(-1.0, min(1.0, -mez)))  # positive down
                hh = mex * mex + mey * mey
                if abs(dip - dip_ref) <= mag_dip_gate and hh > 1e-6:
                    y = decl_rad - math.atan2(mex, mey)
                    y = (y + math.pi) % (2.0 * math.pi) - math.pi
                    if tilt_coupling:
                        h0[0], h0[1], h0[2] = mez * mex / hh, mez * mey / hh, -1.0
                    else:
                        h0[0], h0[1], h0[2] = 0.0, 0.0, -1.0
                    r = heading_var_density / dt
                    _update(p, h0, h1, 1, y, 0.0, r, dx, w0, w1, w2, w3)
                    ew, ex, ey, ez = qexp(dx[0], dx[1], dx[2])
                    qw, qx, qy, qz = qnormalize(*qmul(ew, ex, ey, ez, qw, qx, qy, qz))
                    if use_gyro:
                        bx, by, bz = bx + dx[3], by + dx[4], bz + dx[5]
                    fl |= 2
        flags[k] = fl
        q_plus[k, 0], q_plus[k, 1], q_plus[k, 2], q_plus[k, 3] = qw, qx, qy, qz
        b_plus[k, 0], b_plus[k, 1], b_plus[k, 2] = bx, by, bz
        _pack(p, pp_plus, k, idx)


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def backward_kernel(t, use_gyro, q_plus, b_plus, q_minus, pp_plus, pp_minus, idx, q_s, b_s, cov_s):
    """Rauch-Tung-Striebel backward pass over the forward results.

    ``C_k = P_k^+ F_{k+1}^T (P_{k+1}^-)^{-1}``; the smoothed error at ``k`` is ``C_k`` times the
    difference between the smoothed and the predicted state at ``k+1``, injected into
    ``x_k^+``; ``P_k^s = P_k^+ + C_k (P_{k+1}^s - P_{k+1}^-) C_k^T``. Writes ``q_s`` (N, 4),
    ``b_s`` (N, 3) and the attitude block of ``P^s`` into ``cov_s`` (N, 3, 3) (rad^2).
    """
    n = t.shape[0]
    ps = np.empty((6, 6))
    pp = np.empty((6, 6))
    pm = np.empty((6, 6))
    fp = np.empty((6, 6))
    ct = np.empty((6, 6))
    dd = np.empty((6, 6))
    tmp = np.empty((6, 6))
    rm = np.empty((3, 3))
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
        dt = t[k + 1] - t[k]
        # F P^+ with F = [[I, -R dt], [0, I]] (R of the prediction at k+1)
        if use_gyro:
            qmatrix(q_minus[k + 1, 0], q_minus[k + 1, 1], q_minus[k + 1, 2], q_minus[k + 1, 3], rm)
            for i in range(3):
                for j in range(6):
                    a_ = pp[i, j]
                    for m in range(3):
                        a_ -= dt * rm[i, m] * pp[3 + m, j]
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


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _lag_scores(q, mag, ok, shifts, stride, scores):
    """Spread of the magnetometer in ENU, ``1 - |mean unit vector|``, for each integer shift.

    ``q`` (N, 4) orientations, ``mag`` (N, 3), ``ok`` (N,) usable samples, ``shifts`` (S,)
    sample shifts (the field at ``k`` is read from ``k + shift``), every ``stride``-th sample.
    """
    n = q.shape[0]
    for si in range(shifts.shape[0]):
        s = shifts[si]
        sx = 0.0
        sy = 0.0
        sz = 0.0
        cnt = 0
        for k in range(0, n, stride):
            j = k + s
            if j < 0 or j >= n or not ok[k] or not ok[j]:
                continue
            mx, my, mz = mag[j, 0], mag[j, 1], mag[j, 2]
            mn = math.sqrt(mx * mx + my * my + mz * mz)
            ex, ey, ez = qrot(q[k, 0], q[k, 1], q[k, 2], q[k, 3], mx / mn, my / mn, mz / mn)
            sx += ex
            sy += ey
            sz += ez
            cnt += 1
        if cnt == 0:
            scores[si] = math.nan
        else:
            scores[si] = 1.0 - math.sqrt(sx * sx + sy * sy + sz * sz) / cnt
