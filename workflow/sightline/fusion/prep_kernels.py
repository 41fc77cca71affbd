"""Numba kernels that prepare the smoother's measurements (:mod:`sightline.fusion.smoother`).

One pass each over the recording, no temporaries: centred moving means and RMS by prefix sums
(the window shrinks at the ends), the gravity smoothed in the gyroscope's frame (strapdown,
2nd-order low-pass forward and backward, back to device axes), the rest test, the field norm
and dip. Compiled with ``cache=True`` and ``nogil=True``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from sightline.compiled import guard_cache
from sightline.fusion.quatmath import FASTMATH, qrot, qrot_inv, qstep

guard_cache(__name__)  # before any kernel is compiled or loaded from the cache

_OPTS = {"cache": True, "fastmath": FASTMATH, "error_model": "numpy", "nogil": True}


@njit(**_OPTS)
def moving_mean(x, w, out):
    """Centred moving mean of the columns of ``x`` (N, C) over ``w`` samples into ``out``
    (N, C); the window shrinks at the ends; non-finite values count as 0."""
    n, c = x.shape
    h = w // 2
    cs = np.zeros((n + 1, c))
    for k in range(n):
        for j in range(c):
            v = x[k, j]
            cs[k + 1, j] = cs[k, j] + (v if math.isfinite(v) else 0.0)
    for k in range(n):
        lo = max(0, k - h)
        hi = min(n, k + h + 1)
        inv = 1.0 / (hi - lo)
        for j in range(c):
            out[k, j] = (cs[hi, j] - cs[lo, j]) * inv


@njit(**_OPTS)
def moving_dev_rms(x, w, mean, out):
    """Centred moving RMS over ``w`` samples of the deviation of every row of ``x`` (N, C)
    from its moving mean (N, C) (``mean`` is written): ``sqrt(sum_j (E[x_j^2] - E[x_j]^2))``,
    into ``out`` (N,)."""
    n, c = x.shape
    h = w // 2
    cs = np.zeros((n + 1, c))
    cq = np.zeros((n + 1, c))
    for k in range(n):
        for j in range(c):
            v = x[k, j]
            if not math.isfinite(v):
                v = 0.0
            cs[k + 1, j] = cs[k, j] + v
            cq[k + 1, j] = cq[k, j] + v * v
    for k in range(n):
        lo = max(0, k - h)
        hi = min(n, k + h + 1)
        inv = 1.0 / (hi - lo)
        acc = 0.0
        for j in range(c):
            m = (cs[hi, j] - cs[lo, j]) * inv
            mean[k, j] = m
            acc += (cq[hi, j] - cq[lo, j]) * inv - m * m
        out[k] = math.sqrt(acc) if acc > 0.0 else 0.0


@njit(**_OPTS)
def rest_kernel(gyr, acc, w, gyro_th, acc_th, max_rate, min_len, rest, gyr_lp):
    """At rest (N,) where, over a centred window of ``w`` samples, the RMS deviation of the
    gyroscope from its moving mean is below ``gyro_th`` (rad/s), that of the accelerometer
    below ``acc_th`` (m/s^2) and every axis of the moving-mean rate below ``max_rate``
    (rad/s), for runs of at least ``min_len`` samples. ``gyr_lp`` (N, 3): the moving mean."""
    n = gyr.shape[0]
    dev_g = np.empty(n)
    dev_a = np.empty(n)
    acc_lp = np.empty((n, 3))
    moving_dev_rms(gyr, w, gyr_lp, dev_g)
    moving_dev_rms(acc, w, acc_lp, dev_a)
    run = 0
    for k in range(n + 1):
        ok = False
        if k < n:
            ok = dev_g[k] < gyro_th and dev_a[k] < acc_th
            for j in range(3):
                if not (abs(gyr_lp[k, j]) < max_rate) or not math.isfinite(gyr[k, j]):
                    ok = False
        if ok:
            run += 1
            rest[k] = False
        else:
            if run >= min_len:
                for i in range(k - run, k):
                    rest[i] = True
            run = 0
            if k < n:
                rest[k] = False


@njit(**_OPTS)
def _biquad_pass(x, b0, b1, b2, a1, a2, backward, lead):
    """One direction of a 2nd-order IIR filter over the columns of ``x`` (N, 3) in place.

    The start is padded as ``scipy.signal.filtfilt`` pads: ``lead`` samples of the odd
    reflection ``2 x_0 - x_i`` about the first sample met, the filter started in the steady
    state of the farthest of them."""
    n = x.shape[0]
    gain = (b0 + b1 + b2) / (1.0 + a1 + a2)
    m = max(0, min(n - 1, lead))
    for j in range(3):
        first = x[n - 1, j] if backward else x[0, j]
        far = x[n - 1 - m, j] if backward else x[m, j]
        u0 = 2.0 * first - far
        y0 = gain * u0
        # direct form II transposed: steady state for a constant input u0
        z1 = y0 - b0 * u0
        z2 = b2 * u0 - a2 * y0
        for i in range(m, 0, -1):
            xi = 2.0 * first - (x[n - 1 - i, j] if backward else x[i, j])
            yi = b0 * xi + z1
            z1 = b1 * xi - a1 * yi + z2
            z2 = b2 * xi - a2 * yi
        for i in range(n):
            k = n - 1 - i if backward else i
            xi = x[k, j]
            yi = b0 * xi + z1
            z1 = b1 * xi - a1 * yi + z2
            z2 = b2 * xi - a2 * yi
            x[k, j] = yi


@njit(**_OPTS)
def smoothed_gravity_kernel(t, gyr, acc, bias, coeffs, lead, q_g, up):
    """Gravity ("up") in device axes (N, 3) that linear acceleration does not move.

    ``q_g`` (N, 4): the gyroscope strapdown from identity (rates less ``bias``); the specific
    force is turned into that frame, filtered forward and backward with the biquad
    ``coeffs = (b0, b1, b2, a1, a2)`` (each direction padded with ``lead`` samples of odd
    reflection), turned back and normalised."""
    n = t.shape[0]
    qw, qx, qy, qz = 1.0, 0.0, 0.0, 0.0
    b0, b1, b2 = bias[0], bias[1], bias[2]
    a_i = np.empty((n, 3))
    for k in range(n):
        if k > 0:
            g0, g1, g2 = gyr[k, 0], gyr[k, 1], gyr[k, 2]
            qw, qx, qy, qz = qstep(qw, qx, qy, qz, g0, g1, g2, b0, b1, b2, t[k] - t[k - 1])
        q_g[k, 0], q_g[k, 1], q_g[k, 2], q_g[k, 3] = qw, qx, qy, qz
        ax, ay, az = acc[k, 0], acc[k, 1], acc[k, 2]
        if not (math.isfinite(ax) and math.isfinite(ay) and math.isfinite(az)):
            ax, ay, az = 0.0, 0.0, 0.0
        a_i[k, 0], a_i[k, 1], a_i[k, 2] = qrot(qw, qx, qy, qz, ax, ay, az)
    c0, c1, c2, a1, a2 = coeffs[0], coeffs[1], coeffs[2], coeffs[3], coeffs[4]
    _biquad_pass(a_i, c0, c1, c2, a1, a2, False, lead)
    _biquad_pass(a_i, c0, c1, c2, a1, a2, True, lead)
    for k in range(n):
        ux, uy, uz = qrot_inv(
            q_g[k, 0], q_g[k, 1], q_g[k, 2], q_g[k, 3], a_i[k, 0], a_i[k, 1], a_i[k, 2]
        )
        nrm = math.sqrt(ux * ux + uy * uy + uz * uz)
        if nrm > 0.0:
            up[k, 0], up[k, 1], up[k, 2] = ux / nrm, uy / nrm, uz / nrm
        else:
            up[k, 0], up[k, 1], up[k, 2] = math.nan, math.nan, math.nan


@njit(**_OPTS)
def norm_dip_kernel(up, mag, norm, dip):
    """Field norm (N,) and dip angle (N,) rad (positive down) against ``up`` (N, 3)."""
    for k in range(mag.shape[0]):
        mx, my, mz = mag[k, 0], mag[k, 1], mag[k, 2]
        mn = math.sqrt(mx * mx + my * my + mz * mz)
        norm[k] = mn
        s = -(up[k, 0] * mx + up[k, 1] * my + up[k, 2] * mz) / mn if mn > 0.0 else math.nan
        dip[k] = math.asin(max(-1.0, min(1.0, s))) if math.isfinite(s) else math.nan


@njit(**_OPTS)
def acc_norm_dev_kernel(acc, g_ref, w, dev):
    """Moving RMS (N,) over ``w`` samples of ``|a| - g_ref`` (non-finite rows count as 0)."""
    n = acc.shape[0]
    x = np.empty((n, 1))
    for k in range(n):
        an = math.sqrt(acc[k, 0] ** 2 + acc[k, 1] ** 2 + acc[k, 2] ** 2)
        x[k, 0] = (an - g_ref) ** 2 if math.isfinite(an) else 0.0
    m = np.empty((n, 1))
    moving_mean(x, w, m)
    for k in range(n):
        dev[k] = math.sqrt(m[k, 0]) if m[k, 0] > 0.0 else 0.0


@njit(**_OPTS)
def shift_kernel(x, shift, out):
    """``x`` (N, C) read ``shift`` samples later (fractional, linear interpolation, ends
    held) into ``out``: ``out_k = x(k + shift)``."""
    n, c = x.shape
    for k in range(n):
        pos = k + shift
        if pos <= 0.0:
            for j in range(c):
                out[k, j] = x[0, j]
        elif pos >= n - 1:
            for j in range(c):
                out[k, j] = x[n - 1, j]
        else:
            i = int(pos)
            f = pos - i
            for j in range(c):
                out[k, j] = (1.0 - f) * x[i, j] + f * x[i + 1, j]
