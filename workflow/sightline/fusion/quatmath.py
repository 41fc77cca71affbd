"""Quaternion and small-matrix maths shared by the compiled fusion kernels.

Scalar functions compiled with numba (``cache=True``) for use inside the per-sample loops of
:mod:`sightline.fusion.report_ekf` and :mod:`sightline.fusion.smoother`. Conventions are those
of :mod:`sightline.quaternion`: scalar-first ``(w, x, y, z)`` Hamilton quaternions rotating
device -> ENU, ``v_enu = q * v_device * conj(q)``. Quaternions are passed as four floats and
returned as tuples so that nothing is allocated inside the loops.
"""

from __future__ import annotations

import math

from numba import njit

from sightline.compiled import guard_cache

guard_cache(__name__)  # before any kernel is compiled or loaded from the cache

# fast-math flags that keep NaN/inf semantics (the kernels test isfinite) and give the same
# machine results whether a kernel is compiled afresh or loaded from numba's cache: with
# "reassoc" the two differed in the last digits (about 1e-8 relative, measured 2026-12-24), so
# a clean clone's first run and every later run disagreed; without it they agree bit for bit
FASTMATH = {"nsz", "arcp", "contract"}


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def qmul(aw, ax, ay, az, bw, bx, by, bz):
    """Hamilton product ``a * b``; returns ``(w, x, y, z)``."""
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def qnormalize(w, x, y, z):
    """Unit quaternion of ``(w, x, y, z)``."""
    n = math.sqrt(w * w + x * x + y * y + z * z)
    return w / n, x / n, y / n, z / n


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def qexp(rx, ry, rz):
    """Quaternion of the rotation vector ``(rx, ry, rz)`` (axis * angle, rad): the exp map."""
    a2 = rx * rx + ry * ry + rz * rz
    if a2 < 4e-4:  # below 0.02 rad the series to angle^2 is exact to 1e-10 (no trigonometry)
        k = 0.5 - a2 / 48.0
        return 1.0 - a2 / 8.0 + a2 * a2 / 384.0, k * rx, k * ry, k * rz
    angle = math.sqrt(a2)
    k = math.sin(0.5 * angle) / angle
    return math.cos(0.5 * angle), k * rx, k * ry, k * rz


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def qstep(w, x, y, z, gx, gy, gz, bx, by, bz, dt):
    """``q * exp((g - b) dt)`` normalised: one gyroscope step of ``q`` with the rate ``g``
    less the bias ``b`` (rad/s) over ``dt``; a non-finite rate is no rotation."""
    wx, wy, wz = gx - bx, gy - by, gz - bz
    if not (math.isfinite(wx) and math.isfinite(wy) and math.isfinite(wz)):
        return w, x, y, z
    ew, ex, ey, ez = qexp(wx * dt, wy * dt, wz * dt)
    return qnormalize(*qmul(w, x, y, z, ew, ex, ey, ez))


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def qlog(w, x, y, z):
    """Rotation vector (rad) of a unit quaternion, the shorter way round (angle in [0, pi])."""
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    s = math.sqrt(x * x + y * y + z * z)
    if s < 1e-12:
        return 2.0 * x, 2.0 * y, 2.0 * z
    k = 2.0 * math.atan2(s, w) / s
    return k * x, k * y, k * z


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def qrot(w, x, y, z, vx, vy, vz):
    """Rotate device vector ``v`` into ENU by the unit quaternion ``q``: ``q v conj(q)``."""
    # t = 2 q_v x v ; v' = v + w t + q_v x t
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    return (
        vx + w * tx + (y * tz - z * ty),
        vy + w * ty + (z * tx - x * tz),
        vz + w * tz + (x * ty - y * tx),
    )


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def qrot_inv(w, x, y, z, vx, vy, vz):
    """Rotate ENU vector ``v`` into the device frame: ``conj(q) v q``."""
    return qrot(w, -x, -y, -z, vx, vy, vz)


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def qmatrix(w, x, y, z, out):
    """Write the rotation matrix (3, 3) of ``q`` (``v_enu = R v_device``) into ``out``."""
    out[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    out[0, 1] = 2.0 * (x * y - w * z)
    out[0, 2] = 2.0 * (x * z + w * y)
    out[1, 0] = 2.0 * (x * y + w * z)
    out[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    out[1, 2] = 2.0 * (y * z - w * x)
    out[2, 0] = 2.0 * (x * z - w * y)
    out[2, 1] = 2.0 * (y * z + w * x)
    out[2, 2] = 1.0 - 2.0 * (x * x + y * y)


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def triad_quat(ax, ay, az, mx, my, mz, ref_az_rad):
    """Device -> ENU quaternion from a gravity reaction ``a`` and a magnetic field ``m``.

    Up is ``a/|a|``; the horizontal part of ``m`` points to azimuth ``ref_az_rad`` (clockwise
    from north; the declination for a true-north frame). Returns ``(w, x, y, z)``, or NaNs
    when ``a`` and ``m`` are parallel or zero.
    """
    na = math.sqrt(ax * ax + ay * ay + az * az)
    if not na > 0.0:
        return math.nan, math.nan, math.nan, math.nan
    ux, uy, uz = ax / na, ay / na, az / na
    # magnetic east = m x up, magnetic north = up x east (device frame)
    ex = my * uz - mz * uy
    ey = mz * ux - mx * uz
    ez = mx * uy - my * ux
    ne = math.sqrt(ex * ex + ey * ey + ez * ez)
    if not ne > 0.0:
        return math.nan, math.nan, math.nan, math.nan
    ex, ey, ez = ex / ne, ey / ne, ez / ne
    nx = uy * ez - uz * ey
    ny = uz * ex - ux * ez
    nz = ux * ey - uy * ex
    # magnetic north lies at true azimuth D: N_m = cos D N + sin D E, E_m = cos D E - sin D N
    c, s = math.cos(ref_az_rad), math.sin(ref_az_rad)
    tex, tey, tez = c * ex + s * nx, c * ey + s * ny, c * ez + s * nz
    tnx, tny, tnz = c * nx - s * ex, c * ny - s * ey, c * nz - s * ez
    # rows of R (device -> ENU) are east, north, up in device coordinates
    return mat_to_quat(tex, tey, tez, tnx, tny, tnz, ux, uy, uz)


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def mat_to_quat(r00, r01, r02, r10, r11, r12, r20, r21, r22):
    """Unit quaternion (w >= 0) of a rotation matrix given row by row (Shepperd's method)."""
    tr = r00 + r11 + r22
    if tr > 0.0:
        s = 2.0 * math.sqrt(tr + 1.0)
        w, x, y, z = 0.25 * s, (r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s
    elif r00 > r11 and r00 > r22:
        s = 2.0 * math.sqrt(1.0 + r00 - r11 - r22)
        w, x, y, z = (r21 - r12) / s, 0.25 * s, (r01 + r10) / s, (r02 + r20) / s
    elif r11 > r22:
        s = 2.0 * math.sqrt(1.0 + r11 - r00 - r22)
        w, x, y, z = (r02 - r20) / s, (r01 + r10) / s, 0.25 * s, (r12 + r21) / s
    else:
        s = 2.0 * math.sqrt(1.0 + r22 - r00 - r11)
        w, x, y, z = (r10 - r01) / s, (r02 + r20) / s, (r12 + r21) / s, 0.25 * s
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    return qnormalize(w, x, y, z)
