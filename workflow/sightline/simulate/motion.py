"""True motion of a phone: position (ENU about the target) and orientation over time.

Every model returns a :class:`Motion` on a dense 1 kHz grid; the sensor models sample it at
their own (jittered) instants. Orientation is a scalar-first quaternion rotating Android
device axes (x right, y up the screen, z out of the screen; back camera along -z) into ENU.

Models (Section 6.2 / 6.3 of the reference report):

* ``tripod``: portrait phone clamped on a 5-ft tripod, camera (-z) aimed at the target;
  sub-0.1 deg jitter plus a short disturbance when the user taps start / stop;
* ``flat_tripod``: phone lying on its back on the tripod, top edge (+y) toward the target;
* ``hand``: portrait phone held up by a standing user, camera on the target, with slow
  aiming sway (~0.5-1 deg), physiological tremor, and the phone raised into the aim at the
  start and lowered at the end;
* ``walk``: hand-held phone aimed at the target while the user walks toward another point
  and back (the dynamic test), with step bounce and step-induced tilt;
* ``sweep``: phone turned through every direction in the hand (magnetometer calibration);
* ``lying``: phone lying still on its back (gyroscope calibration, GPS on the marker).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.signal import butter, sosfiltfilt

from sightline import quaternion as quat

#: Dense grid rate of the true motion, Hz.
GRID_HZ = 1000.0
UP = np.array([0.0, 0.0, 1.0])


@dataclass
class Motion:
    """True motion on the dense grid.

    Attributes
    ----------
    t_s : (N,) seconds from the log's start
    pos_enu_m : (N, 3) phone position, ENU metres about the target (the aimed point)
    q : (N, 4) orientation, device -> ENU, scalar first
    aim_enu : (N, 3) unit direction from the phone to the target (the line a perfect observer
        would report), or NaN rows where the phone is not being aimed (raising it, the taps
        that start and stop a tripod log)
    nominal_pos_enu_m : (3,) the surveyed standing point's phone position (start of a walk)
    pointing_axis : (3,) the device-frame axis that is aimed
    """

    t_s: NDArray[np.float64]
    pos_enu_m: NDArray[np.float64]
    q: NDArray[np.float64]
    aim_enu: NDArray[np.float64]
    nominal_pos_enu_m: NDArray[np.float64]
    pointing_axis: NDArray[np.float64]


@dataclass(frozen=True)
class Aim:
    """An aimed phone's placement (ENU metres about the target).

    Attributes
    ----------
    pos : (3,) the phone's nominal position (a walk's starting point)
    target : (3,) the aimed point
    axis : (3,) the device-frame axis that is aimed
    """

    pos: NDArray[np.float64]
    target: NDArray[np.float64]
    axis: NDArray[np.float64]


def grid(duration_s: float) -> NDArray[np.float64]:
    """Dense time grid (N,) from 0 to ``duration_s`` inclusive at :data:`GRID_HZ`."""
    n = int(round(duration_s * GRID_HZ)) + 1
    return np.arange(n) / GRID_HZ


def smooth_noise(
    rng: np.random.Generator,
    n: int,
    sigma: float | NDArray[np.float64],
    cutoff_hz: float | tuple[float, float],
    dims: int = 3,
    fs: float = GRID_HZ,
) -> NDArray[np.float64]:
    """Zero-mean band-limited Gaussian noise (n, dims) with sample std ``sigma`` per column.

    White noise through a zero-phase 4th-order Butterworth filter (low-pass for a scalar
    cutoff, band-pass for a pair). The sample mean is removed, so a jittered aim averages
    exactly to the nominal aim.
    """
    pad = int(2.0 * fs)
    white = rng.standard_normal((n + 2 * pad, dims))
    btype = "bandpass" if isinstance(cutoff_hz, (tuple, list)) else "lowpass"
    sos = butter(4, cutoff_hz, btype=btype, fs=fs, output="sos")
    y = sosfiltfilt(sos, white, axis=0)[pad : pad + n]
    y = y - y.mean(axis=0)
    std = y.std(axis=0)
    return y * (np.asarray(sigma, float) / np.where(std > 0, std, 1.0))


def ar1(
    rng: np.random.Generator, t_s: NDArray[np.float64], tau_s: float, sigma: float, dims: int = 3
) -> NDArray[np.float64]:
    """First-order Gauss-Markov process (len(t_s), dims) with correlation time ``tau_s``.

    Generated on a 10 Hz grid from its stationary distribution and linearly interpolated.
    """
    dt = 0.1
    m = int(np.ceil((t_s[-1] - t_s[0]) / dt)) + 2
    phi = np.exp(-dt / tau_s) if tau_s > 0 else 0.0
    x = np.empty((m, dims))
    x[0] = rng.standard_normal(dims) * sigma
    e = rng.standard_normal((m, dims)) * sigma * np.sqrt(1.0 - phi**2)
    for k in range(1, m):
        x[k] = phi * x[k - 1] + e[k]
    tg = t_s[0] + np.arange(m) * dt
    return np.stack([np.interp(t_s, tg, x[:, j]) for j in range(dims)], axis=-1)


def smoothstep(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """C2-continuous ramp from 0 (x <= 0) to 1 (x >= 1)."""
    x = np.clip(x, 0.0, 1.0)
    return x**3 * (10 - 15 * x + 6 * x**2)


def aim_matrix(u_enu: NDArray[np.float64], pointing_axis: NDArray[np.float64]) -> NDArray:
    """Device -> ENU rotation matrices (..., 3, 3) that put ``pointing_axis`` along ``u_enu``.

    * camera ``[0, 0, -1]``: the phone upright (portrait), screen toward the user, device +y
      as close to up as possible;
    * top edge ``[0, 1, 0]``: the phone flat, screen up, +y along ``u_enu``.
    """
    u = np.asarray(u_enu, float)
    u = u / np.linalg.norm(u, axis=-1, keepdims=True)
    axis = np.asarray(pointing_axis, float)
    if np.allclose(axis, [0, 0, -1]):
        z = -u
        y = UP - np.sum(UP * z, axis=-1, keepdims=True) * z
        y = y / np.linalg.norm(y, axis=-1, keepdims=True)
        x = np.cross(y, z)
    elif np.allclose(axis, [0, 1, 0]):
        y = u
        z = UP - np.sum(UP * y, axis=-1, keepdims=True) * y
        z = z / np.linalg.norm(z, axis=-1, keepdims=True)
        x = np.cross(y, z)
    else:
        raise ValueError(f"pointing_axis {axis.tolist()}: expected [0, 0, -1] or [0, 1, 0]")
    return np.stack([x, y, z], axis=-1)  # columns are the device axes in ENU


def _rotvec_deg(v: NDArray[np.float64]) -> NDArray[np.float64]:
    return quat.from_rotvec(np.radians(v))


def _roll_about(axis: NDArray[np.float64], angle_deg: float) -> NDArray[np.float64]:
    return _rotvec_deg(np.asarray(axis, float) * angle_deg)


def _aim_quaternions(
    pos: NDArray[np.float64], target: NDArray[np.float64], axis: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    u = target - pos
    u = u / np.linalg.norm(u, axis=-1, keepdims=True)
    return quat.from_matrix(aim_matrix(u, axis)), u


def _bump(t: NDArray[np.float64], t0: float, width: float) -> NDArray[np.float64]:
    """Smooth bump (Hann window) of unit height centred at ``t0`` and ``width`` long."""
    x = (t - t0) / width
    return np.where(np.abs(x) < 0.5, np.cos(np.pi * x) ** 2, 0.0)


def static_aim(
    rng: np.random.Generator, t: NDArray[np.float64], aim: Aim, p: dict[str, Any]
) -> Motion:
    """A phone on a tripod aimed at the target (portrait camera or flat top edge)."""
    n = t.size
    pos, axis = aim.pos, aim.axis
    q0, u = _aim_quaternions(pos, aim.target, axis)
    roll = rng.normal(0.0, p["mount_tilt_sigma_deg"])
    q0 = quat.multiply(q0, _roll_about(axis, roll))  # mount roll about the aimed axis
    jitter = smooth_noise(rng, n, p["jitter_sigma_deg"], p["jitter_cutoff_hz"])
    # The user's touch to start and stop logging: a short swing that dies out.
    w = p["touch_s"]
    direction = rng.normal(0.0, 1.0, (2, 3)) * p["touch_sigma_deg"]
    touch = (
        _bump(t, 0.5 * w, w)[:, None] * direction[0]
        + _bump(t, t[-1] - 0.5 * w, w)[:, None] * direction[1]
    )
    qs = quat.multiply(q0[None], _rotvec_deg(jitter + touch))
    touched = (t < w) | (t > t[-1] - w)
    aim_enu = np.where(touched[:, None], np.nan, np.broadcast_to(u, (n, 3)))
    return Motion(t, np.broadcast_to(pos, (n, 3)).copy(), quat.normalize(qs), aim_enu, pos, axis)


def _raise_blend(
    t: NDArray[np.float64], q_aim: NDArray[np.float64], q_rest: NDArray[np.float64], raise_s: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Blend from a resting pose into the aim at the start and back at the end.

    Returns the quaternions (N, 4) and the blend weight (N,) (1 = fully aimed).
    """
    if raise_s <= 0:
        return q_aim, np.ones(t.size)
    w_in = smoothstep((t - 0.3 * raise_s) / (0.7 * raise_s))
    w_out = smoothstep((t[-1] - 0.3 * raise_s - t) / (0.7 * raise_s))
    w = np.minimum(w_in, w_out)
    return quat.slerp(q_rest, q_aim, w), w


def _hand_aim(
    rng: np.random.Generator,
    t: NDArray[np.float64],
    pos_t: NDArray[np.float64],
    aim: Aim,
    hand: dict[str, Any],
    sway_sigma_deg: float,
    extra_deg: NDArray[np.float64] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Orientation of a phone aimed by hand from ``pos_t`` (N, 3) at ``aim.target``.

    The aim gets a roll about the aimed axis, slow sway (``sway_sigma_deg``), physiological
    tremor and ``extra_deg`` (N, 3) rotation vectors (the walk's step tilt), and is blended
    from a resting pose (chest height, tilted back ~50 deg) at the start and back at the end.

    Returns
    -------
    q, w, u
        Quaternions (N, 4), the blend weight (N,) (1 = fully aimed) and the unit directions
        (N, 3) from the phone to the target.
    """
    n = t.size
    q_aim, u = _aim_quaternions(pos_t, aim.target, aim.axis)
    roll = rng.normal(0.0, hand["roll_sigma_deg"])
    sway = smooth_noise(rng, n, sway_sigma_deg, hand["sway_cutoff_hz"])
    tremor = smooth_noise(rng, n, hand["tremor_sigma_deg"], tuple(hand["tremor_band_hz"]))
    wobble = sway + tremor if extra_deg is None else sway + tremor + extra_deg
    q_aim = quat.multiply(
        quat.multiply(q_aim, _roll_about(aim.axis, roll)[None]), _rotvec_deg(wobble)
    )
    # Before raising: the phone held at chest height, tilted back ~50 deg toward the user.
    q_rest = quat.multiply(q_aim[0], _rotvec_deg(np.array([-50.0, 0.0, rng.normal(0, 10.0)])))
    q, w = _raise_blend(t, q_aim, np.broadcast_to(q_rest, q_aim.shape), hand["raise_s"])
    return q, w, u


def _aimed_while_raised(w: NDArray[np.float64], u: NDArray[np.float64]) -> NDArray[np.float64]:
    """The aim directions (N, 3) where the phone is fully raised (w = 1), NaN elsewhere."""
    return np.where((w >= 1.0 - 1e-12)[:, None], u, np.nan)


def _lowered(w: NDArray[np.float64]) -> NDArray[np.float64]:
    """Position offset (N, 3) of the phone lowered 0.3 m while not raised (blend ``w``)."""
    return (1.0 - w)[:, None] * np.array([0.0, 0.0, -0.3])


def handheld(
    rng: np.random.Generator, t: NDArray[np.float64], aim: Aim, p: dict[str, Any]
) -> Motion:
    """A standing user aiming the phone at the target by hand."""
    n = t.size
    sway_pos = smooth_noise(rng, n, p["position_sway_m"], p["position_cutoff_hz"])
    pos_t = aim.pos[None] + sway_pos
    q, w, u = _hand_aim(rng, t, pos_t, aim, p, p["sway_sigma_deg"])
    towards = (1.0 - w)[:, None] * 0.2 * np.append(-u[:, :2], np.zeros((n, 1)), axis=1)
    pos_out = pos_t + _lowered(w) + towards
    return Motion(t, pos_out, quat.normalize(q), _aimed_while_raised(w, u), aim.pos, aim.axis)


def walk(
    rng: np.random.Generator,
    t: NDArray[np.float64],
    aim: Aim,
    toward: NDArray[np.float64],
    p: dict[str, Any],
    hand: dict[str, Any],
) -> Motion:
    """The dynamic test's observer A: walks from ``aim.pos`` toward ``toward`` and back.

    The phone is held in portrait with the camera on the target throughout. The walk covers
    ``turn_fraction`` of the way at a mean speed ``speed_mps`` with smooth starts and stops,
    pausing ``pause_s`` at the start and the turn, and standing for the rest of the log at
    the end. A log too short for the pauses and the whole trip at that speed makes the walker
    turn back earlier (a shorter trip), never walk faster: a walk sped up to fit once made a
    20-s log's walker cover 750 m at up to 350 m/s, with sustained accelerations of 3-4 g.
    """
    n = t.size
    start = aim.pos
    leg = (toward - start) * np.array([1.0, 1.0, 0.0])
    length = float(np.linalg.norm(leg)) * p["turn_fraction"]
    direction = leg / max(np.linalg.norm(leg), 1e-12)
    pause = p["pause_s"]
    leg_s = length / p["speed_mps"]
    fits_s = max((t[-1] - 3 * pause) / 2.0, 1e-3)
    if leg_s > fits_s:  # turn back where the log's time runs out, at the walking speed
        leg_s, length = fits_s, p["speed_mps"] * fits_s
    t1, t2 = pause, pause + leg_s
    t3, t4 = t2 + pause, t2 + pause + leg_s
    s = length * (smoothstep((t - t1) / leg_s) - smoothstep((t - t3) / leg_s))
    moving = ((t > t1) & (t < t2)) | ((t > t3) & (t < t4))
    phase = 2 * np.pi * p["step_hz"] * t
    gait = np.where(moving, 1.0, 0.0)
    gait = np.convolve(gait, np.ones(500) / 500, mode="same")  # ease the gait in and out
    lateral = np.cross(UP, direction)
    bounce = gait * p["bounce_m"] * np.sin(phase)
    sway_l = gait * p["lateral_m"] * np.sin(0.5 * phase)
    hand_sway = smooth_noise(rng, n, hand["position_sway_m"], hand["position_cutoff_hz"])
    pos_t = (
        start[None]
        + s[:, None] * direction[None]
        + bounce[:, None] * UP[None]
        + sway_l[:, None] * lateral[None]
        + hand_sway
    )
    step = (
        gait[:, None]
        * p["step_tilt_deg"]
        * np.stack(
            [np.sin(phase + 0.4), 0.5 * np.sin(0.5 * phase), np.sin(0.5 * phase + 1.0)], axis=-1
        )
    )
    q, w, u = _hand_aim(rng, t, pos_t, aim, hand, p["sway_sigma_deg"], step)
    aim_enu = _aimed_while_raised(w, u)
    return Motion(t, pos_t + _lowered(w), quat.normalize(q), aim_enu, start, aim.axis)


def sweep(rng: np.random.Generator, t: NDArray[np.float64], pos: NDArray[np.float64]) -> Motion:
    """The phone turned through every direction in the hand (Section 4.1's data sweep).

    Three rotations at incommensurate, slowly varying rates (about 40-90 deg/s in total)
    so the body-frame field direction covers the sphere.
    """
    n = t.size
    rates = np.array([0.113, 0.0717, 0.0523]) * 2 * np.pi  # rad/s
    wobble = smooth_noise(rng, n, 0.6, 0.05)  # rad, slow variation of each angle
    ang = rates[None] * t[:, None] + wobble + rng.uniform(0, 2 * np.pi, 3)
    qz = np.stack([np.cos(ang[:, 0] / 2), 0 * t, 0 * t, np.sin(ang[:, 0] / 2)], -1)
    qx = np.stack([np.cos(ang[:, 1] / 2), np.sin(ang[:, 1] / 2), 0 * t, 0 * t], -1)
    qy = np.stack([np.cos(ang[:, 2] / 2), 0 * t, np.sin(ang[:, 2] / 2), 0 * t], -1)
    q = quat.normalize(quat.multiply(quat.multiply(qz, qx), qy))
    pos_t = pos[None] + smooth_noise(rng, n, 0.05, 0.4)
    aim = np.full((n, 3), np.nan)
    return Motion(t, pos_t, q, aim, pos, np.array([0.0, 0.0, -1.0]))


def lying(
    rng: np.random.Generator,
    t: NDArray[np.float64],
    pos: NDArray[np.float64],
    heading_deg: float,
    tilt_sigma_deg: float = 0.3,
    jitter_deg: float = 0.002,
) -> Motion:
    """The phone lying still on its back (screen up, z up), top edge toward ``heading_deg``."""
    n = t.size
    tilt = rng.normal(0.0, tilt_sigma_deg, 2)
    q0 = quat.from_ypr_deg(heading_deg, tilt[0], tilt[1])
    q = quat.multiply(q0[None], _rotvec_deg(smooth_noise(rng, n, jitter_deg, 5.0)))
    aim = np.full((n, 3), np.nan)
    return Motion(
        t,
        np.broadcast_to(pos, (n, 3)).copy(),
        quat.normalize(q),
        aim,
        pos,
        np.array([0.0, 1.0, 0.0]),
    )
