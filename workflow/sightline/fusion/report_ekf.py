"""The reference report's quaternion extended Kalman filter (Section 4.1, Eq. 4-2..4-22).

State: the unit quaternion ``x = q`` (device -> ENU, true north; Eq. 4-2). Prediction with
the gyroscope: ``x_k^- = Phi_k x_{k-1}^+`` with ``Phi_k = exp(1/2 [Omega x]_k dt)`` (Eq. 4-4..4-8,
4-18); covariance ``P_k^- = Phi_k P_{k-1}^+ Phi_k^T + Q_k`` (Eq. 4-19) with
``Q_k = (dt/2)^2 Xi_k Sigma_gyro Xi_k^T`` (Eq. 4-17). Measurement: the quaternion ``z_k`` of the
accelerometer tilt (pitch Eq. 4-9, roll Eq. 4-10) and the tilt-compensated magnetometer
heading (Eq. 4-11), plus the declination; its sign is chosen continuous with the prediction.
Its covariance ``R_k = J Sigma_am J^T`` (Eq. 4-13..4-16) with ``J = dq_meas / d(a, m)``. Update:
``G_k = P_k^- (P_k^- + R_k)^{-1}`` (Eq. 4-20), ``x_k^+ = x_k^- + G_k (z_k - x_k^-)`` (Eq. 4-21),
``P_k^+ = (I - G_k) P_k^-`` (Eq. 4-22), then renormalisation.

Where this departs from the printed equations, and why (all are typesetting slips, the
intended model is unambiguous):

* Eq. 4-6 prints ``exp([Omega x] dt)``; with ``q_dot = 1/2 [Omega x] q`` (Eq. 4-4) the exact
  discrete transition is ``exp(1/2 [Omega x] dt)``; the literal form doubles every rotation.
* Eq. 4-17 prints a ``Xi`` whose rows are not those of ``q * (0, omega)``; the matrix used is
  ``Xi(q)`` with ``q * (0, omega) = Xi(q) omega``, the linearisation the text describes.
* Eq. 4-9/4-10 are written for axes where pitch and roll have the opposite signs to this
  pipeline's (README Conventions); with our signs pitch = asin(a_y/|a|). Eq. 4-10's
  ``roll = asin(a_x/|a|)`` is exact only at zero pitch; its exact form ``atan2(-a_x, a_z)`` is
  used. Eq. 4-11 is used as printed (our signs), with atan2 for the quadrant.
* The Jacobian ``J`` (Eq. 4-14/4-15) is computed analytically (the report estimated it by first
  backward differences; the test suite checks the two agree).
* ``P_k^- + R_k`` is singular along ``x`` itself (both live in the tangent space of the unit
  sphere), so ``epsilon I`` (``eps_reg``) is added before solving.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from sightline.compiled import guard_cache
from sightline.fusion.quatmath import FASTMATH, qmul, qnormalize

guard_cache(__name__)  # before any kernel is compiled or loaded from the cache


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def measurement_quat(ax, ay, az, mx, my, mz, decl_rad, jac):
    """Measurement quaternion of Eq. 4-9..4-11 and, when ``jac`` has shape (4, 6), its Jacobian.

    Parameters
    ----------
    ax, ay, az : float
        Specific force in device axes (m/s^2).
    mx, my, mz : float
        Magnetic field in device axes (uT).
    decl_rad : float
        Magnetic declination (rad, east positive): yaw = magnetic heading + declination.
    jac : ndarray (4, 6) or (0, 0)
        Filled with ``dq / d(ax, ay, az, mx, my, mz)`` unless empty.

    Returns
    -------
    tuple of float
        ``(w, x, y, z)``; NaNs when the tilt or the heading is undefined.
    """
    n2 = ax * ax + ay * ay + az * az
    rho2 = ax * ax + az * az
    if not (n2 > 0.0 and rho2 > 0.0):
        return math.nan, math.nan, math.nan, math.nan
    n = math.sqrt(n2)
    rho = math.sqrt(rho2)
    pitch = math.asin(max(-1.0, min(1.0, ay / n)))  # Eq. 4-9 (our pitch sign)
    roll = math.atan2(-ax, az)  # Eq. 4-10, exact form
    sp, cp = math.sin(pitch), math.cos(pitch)
    sr, cr = math.sin(roll), math.cos(roll)
    yy = -(cr * mx + sr * mz)  # Eq. 4-11, "y"
    xx = sp * sr * mx + cp * my - sp * cr * mz  # Eq. 4-11, "x"
    h2 = xx * xx + yy * yy
    if not h2 > 0.0:
        return math.nan, math.nan, math.nan, math.nan
    yaw = math.atan2(yy, xx) + decl_rad
    # q = qz(-yaw) * qx(pitch) * qy(roll)  (sightline.quaternion.from_ypr_deg)
    ca, sa = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    cb, sb = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cc, sc = math.cos(0.5 * roll), math.sin(0.5 * roll)
    dw, dx, dy, dz = cb * cc, sb * cc, cb * sc, sb * sc
    qw = ca * dw + sa * dz
    qx = ca * dx + sa * dy
    qy = ca * dy - sa * dx
    qz = ca * dz - sa * dw
    if jac.shape[0] == 4:
        # dq/dyaw, dq/dpitch, dq/droll
        yw, yx, yy_, yz = qmul(-0.5 * sa, 0.0, 0.0, -0.5 * ca, dw, dx, dy, dz)
        bw, bx, by, bz = qmul(-0.5 * sb, 0.5 * cb, 0.0, 0.0, cc, 0.0, sc, 0.0)
        pw, px, py, pz = qmul(ca, 0.0, 0.0, -sa, bw, bx, by, bz)
        rw_, rx_, ry_, rz_ = qmul(cb, sb, 0.0, 0.0, -0.5 * sc, 0.0, 0.5 * cc, 0.0)
        rw, rx, ry, rz = qmul(ca, 0.0, 0.0, -sa, rw_, rx_, ry_, rz_)
        # angle derivatives w.r.t. (a, m)
        dp_da = (
            -ay * ax / (n2 * rho),
            (n2 - ay * ay) / (n2 * rho),
            -ay * az / (n2 * rho),
        )
        dr_da = (-az / rho2, 0.0, ax / rho2)
        dY_dr = sr * mx - cr * mz
        dX_dr = sp * cr * mx + sp * sr * mz
        dX_dp = cp * sr * mx - sp * my - cp * cr * mz
        dpsi_dr = (xx * dY_dr - yy * dX_dr) / h2
        dpsi_dp = (-yy * dX_dp) / h2
        dpsi_dm = (
            (xx * -cr - yy * sp * sr) / h2,
            (-yy * cp) / h2,
            (xx * -sr - yy * -sp * cr) / h2,
        )
        for j in range(6):
            if j < 3:
                dp = dp_da[j]
                dr = dr_da[j]
                dyaw = dpsi_dp * dp + dpsi_dr * dr
            else:
                dp = 0.0
                dr = 0.0
                dyaw = dpsi_dm[j - 3]
            jac[0, j] = yw * dyaw + pw * dp + rw * dr
            jac[1, j] = yx * dyaw + px * dp + rx * dr
            jac[2, j] = yy_ * dyaw + py * dp + ry * dr
            jac[3, j] = yz * dyaw + pz * dp + rz * dr
    return qw, qx, qy, qz


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _solve4_spd(s, b, out, lo, y):
    """Solve ``s X = b`` for symmetric positive-definite ``s`` (4, 4), ``b`` (4, 4) by Cholesky.

    ``lo`` (4, 4) and ``y`` (4,) are work arrays.
    """
    for i in range(4):
        for j in range(i + 1):
            acc = s[i, j]
            for k in range(j):
                acc -= lo[i, k] * lo[j, k]
            if i == j:
                lo[i, i] = math.sqrt(max(acc, 1e-300))
            else:
                lo[i, j] = acc / lo[j, j]
    for c in range(4):
        for i in range(4):
            acc = b[i, c]
            for k in range(i):
                acc -= lo[i, k] * y[k]
            y[i] = acc / lo[i, i]
        for i in range(3, -1, -1):
            acc = y[i]
            for k in range(i + 1, 4):
                acc -= lo[k, i] * out[k, c]
            out[i, c] = acc / lo[i, i]


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def ekf_kernel(
    t,
    gyr,
    acc,
    mag,
    use_gyro,
    decl_rad,
    var_acc,
    var_mag,
    var_gyro,
    walk_var_density,
    eps_reg,
    q_out,
    cov_out,
    used,
):
    """Run the report's EKF over N samples (the compiled per-sample loop).

    Parameters
    ----------
    t : ndarray (N,)
        Sample times (s), increasing.
    gyr, acc, mag : ndarray (N, 3)
        Angular rate (rad/s), specific force (m/s^2), magnetic field (uT), device axes.
    use_gyro : bool
        False: no gyroscope; the prediction is the identity and the attitude a random walk of
        variance ``walk_var_density * dt`` (rad^2) per step.
    decl_rad : float
        Magnetic declination (rad, east positive).
    var_acc, var_mag, var_gyro : ndarray (3,)
        Per-axis noise variances (Eq. 4-12): (m/s^2)^2, uT^2, (rad/s)^2.
    walk_var_density : float
        rad^2/s, used only without a gyroscope.
    eps_reg : float
        Regularisation added to ``P^- + R`` before the solve.
    q_out : ndarray (N, 4)
        Output quaternions ``x_k^+``.
    cov_out : ndarray (N, 3, 3)
        Output attitude-error covariance (ENU, rad^2) of ``P_k^+``: with
        ``q_true = exp(dtheta) q``, ``dtheta = 2 vec(dq * conj(q)) = G(q) dq``, ``G P G^T``.
    used : ndarray (N,) bool
        Whether the measurement update was applied at each sample.
    """
    n = t.shape[0]
    jac = np.zeros((4, 6))
    phi = np.zeros((4, 4))
    p = np.zeros((4, 4))
    pm = np.zeros((4, 4))
    tmp = np.zeros((4, 4))
    rr = np.zeros((4, 4))
    s = np.zeros((4, 4))
    gt = np.zeros((4, 4))
    xi = np.zeros((4, 3))
    gm = np.zeros((3, 4))
    gp = np.zeros((3, 4))
    lo = np.zeros((4, 4))
    yv = np.zeros(4)
    sig = np.empty(6)
    for i in range(3):
        sig[i] = var_acc[i]
        sig[i + 3] = var_mag[i]
    # initial state: the first valid measurement quaternion
    k0 = 0
    qw, qx, qy, qz = 1.0, 0.0, 0.0, 0.0
    while k0 < n:
        zw, zx, zy, zz = measurement_quat(
            acc[k0, 0], acc[k0, 1], acc[k0, 2], mag[k0, 0], mag[k0, 1], mag[k0, 2], decl_rad, jac
        )
        if math.isfinite(zw):
            qw, qx, qy, qz = zw, zx, zy, zz
            used[k0] = True
            for i in range(4):
                for j in range(4):
                    acc_ = 0.0
                    for m in range(6):
                        acc_ += jac[i, m] * sig[m] * jac[j, m]
                    p[i, j] = acc_ + (eps_reg if i == j else 0.0)
            break
        k0 += 1
    if k0 == n:
        for k in range(n):
            for i in range(4):
                q_out[k, i] = math.nan
            for i in range(3):
                for j in range(3):
                    cov_out[k, i, j] = math.nan
        return
    for k in range(n):
        if k > k0:
            dt = t[k] - t[k - 1]
            # Eq. 4-5..4-8 / 4-18: Phi = exp(1/2 [Omega x] dt)
            if use_gyro:
                wx, wy, wz = gyr[k, 0], gyr[k, 1], gyr[k, 2]
                if not (math.isfinite(wx) and math.isfinite(wy) and math.isfinite(wz)):
                    wx, wy, wz = 0.0, 0.0, 0.0
            else:
                wx, wy, wz = 0.0, 0.0, 0.0
            wn = math.sqrt(wx * wx + wy * wy + wz * wz)
            ch = math.cos(0.5 * wn * dt)
            sh = 0.5 * dt if wn < 1e-12 else math.sin(0.5 * wn * dt) / wn
            # [Omega x] of Eq. 4-5 (q_dot = 1/2 q * (0, omega))
            phi[0, 0], phi[0, 1], phi[0, 2], phi[0, 3] = ch, -sh * wx, -sh * wy, -sh * wz
            phi[1, 0], phi[1, 1], phi[1, 2], phi[1, 3] = sh * wx, ch, sh * wz, -sh * wy
            phi[2, 0], phi[2, 1], phi[2, 2], phi[2, 3] = sh * wy, -sh * wz, ch, sh * wx
            phi[3, 0], phi[3, 1], phi[3, 2], phi[3, 3] = sh * wz, sh * wy, -sh * wx, ch
            # Xi(q) with q * (0, omega) = Xi omega (Eq. 4-17)
            xi[0, 0], xi[0, 1], xi[0, 2] = -qx, -qy, -qz
            xi[1, 0], xi[1, 1], xi[1, 2] = qw, -qz, qy
            xi[2, 0], xi[2, 1], xi[2, 2] = qz, qw, -qx
            xi[3, 0], xi[3, 1], xi[3, 2] = -qy, qx, qw
            nw = phi[0, 0] * qw + phi[0, 1] * qx + phi[0, 2] * qy + phi[0, 3] * qz
            nx = phi[1, 0] * qw + phi[1, 1] * qx + phi[1, 2] * qy + phi[1, 3] * qz
            ny = phi[2, 0] * qw + phi[2, 1] * qx + phi[2, 2] * qy + phi[2, 3] * qz
            nz = phi[3, 0] * qw + phi[3, 1] * qx + phi[3, 2] * qy + phi[3, 3] * qz
            qw, qx, qy, qz = nw, nx, ny, nz
            # Eq. 4-19: P^- = Phi P Phi^T + Q
            for i in range(4):
                for j in range(4):
                    a_ = 0.0
                    for m in range(4):
                        a_ += phi[i, m] * p[m, j]
                    tmp[i, j] = a_
            c2 = 0.25 * dt * dt
            for i in range(4):
                for j in range(i, 4):
                    a_ = 0.0
                    for m in range(4):
                        a_ += tmp[i, m] * phi[j, m]
                    qq = 0.0
                    for m in range(3):
                        vg = var_gyro[m] if use_gyro else walk_var_density / dt
                        qq += xi[i, m] * vg * xi[j, m]
                    pm[i, j] = a_ + c2 * qq
                    pm[j, i] = pm[i, j]
        else:
            for i in range(4):
                for j in range(4):
                    pm[i, j] = p[i, j]
        # measurement quaternion (Eq. 4-9..4-11) and R = J Sigma J^T (Eq. 4-14..4-16)
        zw, zx, zy, zz = measurement_quat(
            acc[k, 0], acc[k, 1], acc[k, 2], mag[k, 0], mag[k, 1], mag[k, 2], decl_rad, jac
        )
        if (
            k > k0
            and math.isfinite(zw)
            and math.isfinite(zx)
            and math.isfinite(zy)
            and math.isfinite(zz)
        ):
            sign = 1.0
            if zw * qw + zx * qx + zy * qy + zz * qz < 0.0:
                sign = -1.0  # q and -q are the same rotation: take the one nearest x^-
            zw, zx, zy, zz = sign * zw, sign * zx, sign * zy, sign * zz
            for i in range(4):
                for j in range(i, 4):
                    a_ = 0.0
                    for m in range(6):
                        a_ += jac[i, m] * sig[m] * jac[j, m]
                    rr[i, j] = a_
                    rr[j, i] = a_
            # Eq. 4-20: G = P^- (P^- + R)^-1, computed as G^T = (P^- + R)^-1 P^-
            for i in range(4):
                for j in range(4):
                    s[i, j] = pm[i, j] + rr[i, j] + (eps_reg if i == j else 0.0)
            _solve4_spd(s, pm, gt, lo, yv)
            # Eq. 4-21: x^+ = x^- + G (z - x^-)
            d0, d1, d2, d3 = zw - qw, zx - qx, zy - qy, zz - qz
            uw = qw + gt[0, 0] * d0 + gt[1, 0] * d1 + gt[2, 0] * d2 + gt[3, 0] * d3
            ux = qx + gt[0, 1] * d0 + gt[1, 1] * d1 + gt[2, 1] * d2 + gt[3, 1] * d3
            uy = qy + gt[0, 2] * d0 + gt[1, 2] * d1 + gt[2, 2] * d2 + gt[3, 2] * d3
            uz = qz + gt[0, 3] * d0 + gt[1, 3] * d1 + gt[2, 3] * d2 + gt[3, 3] * d3
            # Eq. 4-22: P^+ = (I - G) P^-
            for i in range(4):
                for j in range(4):
                    a_ = 0.0
                    for m in range(4):
                        a_ += gt[m, i] * pm[m, j]
                    tmp[i, j] = pm[i, j] - a_
            for i in range(4):
                for j in range(i, 4):
                    v = 0.5 * (tmp[i, j] + tmp[j, i])
                    p[i, j] = v
                    p[j, i] = v
            qw, qx, qy, qz = qnormalize(uw, ux, uy, uz)  # renormalisation
            used[k] = True
        else:
            for i in range(4):
                for j in range(4):
                    p[i, j] = pm[i, j]
            qw, qx, qy, qz = qnormalize(qw, qx, qy, qz)
        q_out[k, 0], q_out[k, 1], q_out[k, 2], q_out[k, 3] = qw, qx, qy, qz
        # attitude-error covariance G P G^T, G = 2 [-q_v | q_w I + [q_v x]] (3 x 4)
        gm[0, 0], gm[0, 1], gm[0, 2], gm[0, 3] = -2.0 * qx, 2.0 * qw, -2.0 * qz, 2.0 * qy
        gm[1, 0], gm[1, 1], gm[1, 2], gm[1, 3] = -2.0 * qy, 2.0 * qz, 2.0 * qw, -2.0 * qx
        gm[2, 0], gm[2, 1], gm[2, 2], gm[2, 3] = -2.0 * qz, -2.0 * qy, 2.0 * qx, 2.0 * qw
        for i in range(3):
            for j in range(4):
                a_ = 0.0
                for m in range(4):
                    a_ += gm[i, m] * p[m, j]
                gp[i, j] = a_
        for i in range(3):
            for j in range(i, 3):
                a_ = 0.0
                for m in range(4):
                    a_ += gp[i, m] * gm[j, m]
                cov_out[k, i, j] = a_
                cov_out[k, j, i] = a_
    for k in range(k0):
        for i in range(4):
            q_out[k, i] = q_out[k0, i]
        for i in range(3):
            for j in range(3):
                cov_out[k, i, j] = cov_out[k0, i, j]


@dataclass(frozen=True)
class EkfNoise:
    """Per-axis noise standard deviations of Eq. 4-12 (m/s^2, uT, rad/s)."""

    sigma_acc_mps2: tuple[float, float, float]
    sigma_mag_uT: tuple[float, float, float]
    sigma_gyro_rad_s: tuple[float, float, float]


def run_report_ekf(
    t_s: np.ndarray,
    gyr: np.ndarray | None,
    acc: np.ndarray,
    mag: np.ndarray,
    noise: EkfNoise,
    declination_deg: float = 0.0,
    nogyro_attitude_walk_rad_sqrt_s: float = 0.05,
    eps_reg: float = 1e-12,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fuse one recording with the report's EKF.

    Parameters
    ----------
    t_s : ndarray (N,)
        Sample times, s.
    gyr : ndarray (N, 3) or None
        Angular rate (rad/s); ``None`` or all-NaN: fuse accelerometer + magnetometer only
        (the prediction is then the identity with a random-walk process noise).
    acc, mag : ndarray (N, 3)
        Specific force (m/s^2) and magnetic field (uT), device axes.
    noise : EkfNoise
        Sensor noise (Eq. 4-12).
    declination_deg : float
        Added to the magnetic heading so that the quaternions refer to true north.
    nogyro_attitude_walk_rad_sqrt_s : float
        Without a gyroscope: random-walk density of the attitude (rad/sqrt(s)).
    eps_reg : float
        Regularisation of ``P^- + R``.

    Returns
    -------
    q : ndarray (N, 4)
        Device -> ENU quaternions (continuous in time, sign not normalised).
    cov : ndarray (N, 3, 3)
        Covariance of the global attitude error (rad^2), mapped from ``P_k^+``.
    used : ndarray (N,) bool
        Samples whose measurement update was applied.
    """
    t = np.ascontiguousarray(t_s, dtype=np.float64)
    a = np.ascontiguousarray(acc, dtype=np.float64)
    m = np.ascontiguousarray(mag, dtype=np.float64)
    use_gyro = gyr is not None and bool(np.isfinite(np.asarray(gyr, float)).any())
    g = np.ascontiguousarray(gyr if use_gyro else np.zeros_like(a), dtype=np.float64)
    n = len(t)
    q = np.empty((n, 4))
    cov = np.empty((n, 3, 3))
    used = np.zeros(n, dtype=np.bool_)
    ekf_kernel(
        t,
        g,
        a,
        m,
        use_gyro,
        math.radians(declination_deg),
        np.square(np.asarray(noise.sigma_acc_mps2, float)),
        np.square(np.asarray(noise.sigma_mag_uT, float)),
        np.square(np.asarray(noise.sigma_gyro_rad_s, float)),
        float(nogyro_attitude_walk_rad_sqrt_s) ** 2,
        float(eps_reg),
        q,
        cov,
        used,
    )
    return q, cov, used
