"""Quaternion conventions and vectorised helpers, defined once for the whole package.

* Quaternions are scalar-first ``(w, x, y, z)``, unit norm, and rotate **device -> ENU**:
  ``v_enu = q * v_device * conj(q)``.
* Device axes are Android's: x to the right of the screen, y up along the screen, z out of
  the screen toward the user (the back camera looks along -z).
* Euler angles (degrees at interfaces), from the device->ENU rotation matrix ``R``:
  ``yaw_deg = atan2(R[0,1], R[1,1])`` the azimuth of the device +y axis (clockwise from true
  north, as Android's azimuth); ``pitch_deg = asin(R[2,1])`` the elevation of the device +y
  axis (positive when the top edge points up; Android's pitch has the opposite sign);
  ``roll_deg = atan2(-R[2,0], R[2,2])`` as Android's roll.

Shapes: every function takes ``(..., 4)`` quaternions and broadcasts over leading axes.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def normalize(q: ArrayLike) -> NDArray[np.float64]:
    """Unit quaternions (..., 4) with a non-negative scalar part."""
    q = np.asarray(q, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., :1] < 0, -q, q)


def multiply(p: ArrayLike, q: ArrayLike) -> NDArray[np.float64]:
    """Hamilton product ``p * q`` of quaternions (..., 4)."""
    p, q = np.asarray(p, float), np.asarray(q, float)
    pw, px, py, pz = np.moveaxis(p, -1, 0)
    qw, qx, qy, qz = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            pw * qw - px * qx - py * qy - pz * qz,
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw,
        ],
        axis=-1,
    )


def conjugate(q: ArrayLike) -> NDArray[np.float64]:
    """Conjugate (inverse of a unit quaternion), (..., 4)."""
    q = np.asarray(q, float)
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def to_matrix(q: ArrayLike) -> NDArray[np.float64]:
    """Rotation matrices (..., 3, 3) of unit quaternions: ``v_enu = R @ v_device``."""
    w, x, y, z = np.moveaxis(np.asarray(q, float), -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=-2,
    )


def from_matrix(r: ArrayLike) -> NDArray[np.float64]:
    """Unit quaternions (..., 4), scalar part >= 0, of rotation matrices (..., 3, 3)."""
    from scipy.spatial.transform import Rotation

    r = np.asarray(r, float)
    flat = Rotation.from_matrix(r.reshape(-1, 3, 3)).as_quat(scalar_first=True)
    return normalize(flat.reshape(r.shape[:-2] + (4,)))


def rotate(q: ArrayLike, v: ArrayLike) -> NDArray[np.float64]:
    """Rotate device-frame vectors (..., 3) into ENU by ``q`` (..., 4)."""
    return np.einsum("...ij,...j->...i", to_matrix(q), np.asarray(v, float))


def from_rotvec(rv: ArrayLike) -> NDArray[np.float64]:
    """Quaternions (..., 4) of rotation vectors (..., 3) (axis * angle, rad): the exp map."""
    rv = np.asarray(rv, float)
    angle = np.linalg.norm(rv, axis=-1, keepdims=True)
    half = 0.5 * angle
    with np.errstate(invalid="ignore", divide="ignore"):
        k = np.where(angle > 1e-12, np.sin(half) / angle, 0.5 - angle**2 / 48.0)
    return np.concatenate([np.cos(half), k * rv], axis=-1)


def to_rotvec(q: ArrayLike) -> NDArray[np.float64]:
    """Rotation vectors (..., 3) (rad) of quaternions (..., 4): the log map, angle in [0, pi]."""
    q = normalize(q)
    s = np.linalg.norm(q[..., 1:], axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(s, q[..., :1])
    with np.errstate(invalid="ignore", divide="ignore"):
        k = np.where(s > 1e-12, angle / s, 2.0)
    return k * q[..., 1:]


def slerp(q0: ArrayLike, q1: ArrayLike, frac: ArrayLike) -> NDArray[np.float64]:
    """Spherical linear interpolation from ``q0`` to ``q1`` (..., 4) at ``frac`` in [0, 1] (...)."""
    q0, q1 = np.asarray(q0, float), np.asarray(q1, float)
    dot = np.sum(q0 * q1, axis=-1, keepdims=True)
    q1 = np.where(dot < 0, -q1, q1)
    delta = to_rotvec(multiply(conjugate(q0), q1))
    return normalize(multiply(q0, from_rotvec(np.asarray(frac, float)[..., None] * delta)))


def to_ypr_deg(q: ArrayLike) -> NDArray[np.float64]:
    """Yaw, pitch, roll in degrees (..., 3) as defined in the module docstring."""
    r = to_matrix(q)
    yaw = np.degrees(np.arctan2(r[..., 0, 1], r[..., 1, 1])) % 360.0
    pitch = np.degrees(np.arcsin(np.clip(r[..., 2, 1], -1.0, 1.0)))
    roll = np.degrees(np.arctan2(-r[..., 2, 0], r[..., 2, 2]))
    return np.stack([yaw, pitch, roll], axis=-1)


def from_ypr_deg(
    yaw_deg: ArrayLike, pitch_deg: ArrayLike, roll_deg: ArrayLike
) -> NDArray[np.float64]:
    """Quaternions (device -> ENU) from yaw, pitch, roll (degrees), inverse of ``to_ypr_deg``.

    ``R = Rz(-yaw) @ Rx(pitch) @ Ry(roll)``: roll about the device y axis, then pitch about
    x, then the heading rotation about up (clockwise from north, hence ``-yaw``).
    """
    y, p, r = (np.radians(np.asarray(a, float)) for a in (yaw_deg, pitch_deg, roll_deg))
    y, p, r = np.broadcast_arrays(y, p, r)
    qz = np.stack([np.cos(-y / 2), 0 * y, 0 * y, np.sin(-y / 2)], -1)
    qx = np.stack([np.cos(p / 2), np.sin(p / 2), 0 * p, 0 * p], -1)
    qy = np.stack([np.cos(r / 2), 0 * r, np.sin(r / 2), 0 * r], -1)
    return normalize(multiply(multiply(qz, qx), qy))
