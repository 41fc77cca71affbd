"""Synthetic inertial recordings with known orientation, for tests and benchmarks.

The true orientation is a smooth function of time; the gyroscope sample ``k`` is the exact
body rate that turns ``q_{k-1}`` into ``q_k`` (the propagation model of both filters), the
accelerometer the gravity reaction (plus, for ``kind="swing"``, the sustained linear
acceleration of a phone swinging at the end of an arm, as in the hand of a walker) and the
magnetometer the Earth's field, both in device axes, with white noise, a gyroscope bias, an
optional magnetic disturbance span and an optional magnetometer delay.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sightline.quaternion import conjugate, from_rotvec, multiply, normalize, rotate, to_rotvec

EARTH_FIELD_ENU_UT = np.array([-4.9, 19.5, -48.1])  # Wachusett Mountain, 2018 (WMM)
GRAVITY_MPS2 = 9.80665


@dataclass
class SyntheticRecording:
    """Streams (device axes) and the true device -> ENU orientation."""

    t_s: np.ndarray  # (N,)
    gyr: np.ndarray  # (N, 3) rad/s
    acc: np.ndarray  # (N, 3) m/s^2
    mag: np.ndarray  # (N, 3) uT
    q_true: np.ndarray  # (N, 4)
    declination_deg: float  # of the field used (true north frame)


def trajectory(kind: str, t: np.ndarray, q0: np.ndarray, rate_rad_s: float) -> np.ndarray:
    """True orientations (N, 4): ``static``, ``constant_rate`` (fixed axis), ``wobble`` or
    ``swing`` (a pendulum about the east axis of peak rate ``rate_rad_s``)."""
    if kind == "static":
        return np.tile(normalize(q0), (len(t), 1))
    if kind == "constant_rate":
        axis = np.array([0.3, 0.2, 1.0]) / np.linalg.norm([0.3, 0.2, 1.0])
        return normalize(multiply(q0, from_rotvec(np.outer(t * rate_rad_s, axis))))
    if kind == "wobble":
        amp = rate_rad_s
        rv = np.stack(
            [
                0.6 * amp / 1.3 * np.sin(1.3 * t),
                0.5 * amp / 0.7 * np.sin(0.7 * t + 1.0),
                amp / 0.4 * np.sin(0.4 * t + 0.3),
            ],
            axis=1,
        )
        return normalize(multiply(q0, from_rotvec(rv)))
    if kind == "swing":
        theta = swing_angle(t, rate_rad_s)
        turn = np.stack([theta, 0 * t, 0 * t], axis=1)  # about ENU east
        return normalize(multiply(from_rotvec(turn), q0))
    raise ValueError(
        f"unknown trajectory {kind!r}: expected static, constant_rate, wobble or swing"
    )


#: The swinging arm: pendulum radius (m) and frequency (Hz) of ``kind="swing"``.
SWING_RADIUS_M = 0.6
SWING_FREQUENCY_HZ = 0.9


def swing_angle(t: np.ndarray, peak_rate_rad_s: float) -> np.ndarray:
    """Arm angle (rad) of the swing: ``theta0 sin(2 pi f t)`` with peak rate ``theta0 2 pi f``."""
    w = 2 * np.pi * SWING_FREQUENCY_HZ
    return peak_rate_rad_s / w * np.sin(w * t)


def swing_acceleration_enu(t: np.ndarray, peak_rate_rad_s: float) -> np.ndarray:
    """Linear acceleration (N, 3) m/s^2 in ENU of a device at the end of an arm of
    ``SWING_RADIUS_M`` swinging about the east axis through the shoulder: position
    ``r (0, sin theta, -cos theta)``, so ``a = r (0, th'' cos - th'^2 sin, th'' sin + th'^2 cos)``
    (tangential and centripetal parts; the centripetal one points along the arm at the device
    for the whole swing)."""
    w = 2 * np.pi * SWING_FREQUENCY_HZ
    th0 = peak_rate_rad_s / w
    th = th0 * np.sin(w * t)
    thd = th0 * w * np.cos(w * t)
    thdd = -th0 * w * w * np.sin(w * t)
    r = SWING_RADIUS_M
    return np.stack(
        [
            0 * t,
            r * (thdd * np.cos(th) - thd**2 * np.sin(th)),
            r * (thdd * np.sin(th) + thd**2 * np.cos(th)),
        ],
        axis=1,
    )


def simulate(
    kind: str = "wobble",
    duration_s: float = 60.0,
    fs_hz: float = 100.0,
    rate_rad_s: float = 0.5,
    q0: np.ndarray | None = None,
    gyro_bias_rad_s: tuple[float, float, float] = (0.0, 0.0, 0.0),
    sigma_gyro_rad_s: float = 0.002,
    sigma_acc_mps2: float = 0.02,
    sigma_mag_uT: float = 0.3,
    field_enu_uT: np.ndarray = EARTH_FIELD_ENU_UT,
    disturbance_uT: tuple[float, float, float] | None = None,
    disturbance_span_s: tuple[float, float] = (0.0, 0.0),
    disturbance_frame: str = "enu",
    mag_delay_s: float = 0.0,
    seed: int = 0,
) -> SyntheticRecording:
    """A synthetic recording (see the module docstring).

    ``disturbance_uT`` is added to the field over ``disturbance_span_s``, fixed in ENU
    (``disturbance_frame="enu"``: iron nearby) or in device axes (``"device"``: a magnet
    attached to the phone). The declination of the result is that of ``field_enu_uT``.
    """
    rng = np.random.default_rng(seed)
    n = int(round(duration_s * fs_hz)) + 1
    t = np.arange(n) / fs_hz
    q0 = np.array([0.9, 0.1, -0.2, 0.35]) if q0 is None else np.asarray(q0, float)
    q = trajectory(kind, t, q0, rate_rad_s)
    # gyro sample k turns q_{k-1} into q_k (k = 0: the rate towards q_1)
    rel = to_rotvec(multiply(conjugate(q[:-1]), q[1:])) * fs_hz
    gyr = np.vstack([rel[:1], rel]) + np.asarray(gyro_bias_rad_s, float)
    gyr = gyr + rng.normal(scale=sigma_gyro_rad_s, size=gyr.shape)
    qc = conjugate(q)
    specific = np.tile([0.0, 0.0, GRAVITY_MPS2], (n, 1))  # at rest: the reaction to gravity
    if kind == "swing":
        specific = specific + swing_acceleration_enu(t, rate_rad_s)
    acc = rotate(qc, specific)
    acc = acc + rng.normal(scale=sigma_acc_mps2, size=acc.shape)
    field = np.tile(np.asarray(field_enu_uT, float), (n, 1))
    mag = rotate(qc, field)
    if disturbance_uT is not None:
        sel = (t >= disturbance_span_s[0]) & (t < disturbance_span_s[1])
        d = np.asarray(disturbance_uT, float)
        mag[sel] += (
            d if disturbance_frame == "device" else rotate(qc[sel], np.tile(d, (sel.sum(), 1)))
        )
    if mag_delay_s:
        mag = np.stack([np.interp(t - mag_delay_s, t, mag[:, i]) for i in range(3)], 1)
    mag = mag + rng.normal(scale=sigma_mag_uT, size=mag.shape)
    decl = float(np.degrees(np.arctan2(field_enu_uT[0], field_enu_uT[1])))
    return SyntheticRecording(t, gyr, acc, mag, q, decl)
