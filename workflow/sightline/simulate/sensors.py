"""Sensor models: accelerometer, gyroscope, magnetometer and GPS of a phone.

* accelerometer: specific force ``f = a - g`` (the reaction to gravity plus the motion's
  acceleration) in device axes, + bias + white noise, quantised; a phone lying on its back
  reads about +9.81 m/s^2 on z;
* gyroscope: body rate (+ the Earth's rotation) in device axes + bias + white noise;
* magnetometer: ``W (R^T B) + h`` + noise: the soft-iron matrix ``W`` times the Earth field
  ``B`` (World Magnetic Model, plus a slowly varying local anomaly) in device axes, plus the
  hard-iron offset ``h``;
* GPS: true position + constant offset + slowly varying wander + white noise, at ~1 Hz,
  occasionally repeating the previous fix.

All functions are pure given their random generator.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sightline import quaternion as quat
from sightline.simulate.motion import GRID_HZ, Motion, ar1

#: Earth's rotation rate, rad/s (WGS-84).
OMEGA_EARTH = 7.292115e-5
#: Standard gravity, m/s^2 (the unit of mg).
G0 = 9.80665
DEG_PER_HOUR = np.pi / 180.0 / 3600.0

F64 = NDArray[np.float64]


def normal_gravity(lat_deg: float, alt_m: float) -> float:
    """Magnitude of normal gravity (Somigliana, WGS-84, free-air corrected), m/s^2."""
    s2 = np.sin(np.radians(lat_deg)) ** 2
    g = 9.7803253359 * (1 + 0.00193185265241 * s2) / np.sqrt(1 - 0.00669437999013 * s2)
    return float(g - 3.086e-6 * alt_m)


def sample_instants(
    rng: np.random.Generator,
    duration_s: float,
    rate_hz: float,
    jitter_ms: float,
    drop_prob: float,
    start_s: float | None = None,
) -> F64:
    """Sample instants (s from the log's start) of a stream with jitter and dropped samples.

    Intervals are ``1/rate`` plus Gaussian jitter (``jitter_ms``, clipped to +-40 %); with
    probability ``drop_prob`` a sample is missing (the interval doubles).
    """
    period = 1.0 / rate_hz
    n = int(duration_s * rate_hz * 1.05) + 4
    d = period + rng.normal(0.0, jitter_ms * 1e-3, n)
    d = np.clip(d, 0.6 * period, 1.4 * period)
    d = d + period * (rng.random(n) < drop_prob)
    t0 = rng.uniform(0.0, period) if start_s is None else start_s
    t = t0 + np.concatenate([[0.0], np.cumsum(d[:-1])])
    return t[t <= duration_s]


def _interp(t_grid: NDArray, values: NDArray, t: NDArray) -> NDArray:
    return np.stack([np.interp(t, t_grid, values[:, j]) for j in range(values.shape[1])], axis=-1)


def orientation_at(m: Motion, t: F64) -> F64:
    """True orientation (len(t), 4) at arbitrary instants (normalised linear interpolation)."""
    q = m.q.copy()
    flip = np.concatenate([[False], np.sum(q[1:] * q[:-1], axis=-1) < 0])
    sign = np.where(np.cumsum(flip) % 2 == 1, -1.0, 1.0)  # keep the sequence sign-continuous
    return quat.normalize(_interp(m.t_s, q * sign[:, None], t))


def body_rate(m: Motion) -> tuple[F64, F64]:
    """Body angular rate (rad/s, device axes) at the grid midpoints: (t_mid (N-1,), w (N-1, 3))."""
    dq = quat.multiply(quat.conjugate(m.q[:-1]), m.q[1:])
    w = quat.to_rotvec(dq) * GRID_HZ
    return 0.5 * (m.t_s[1:] + m.t_s[:-1]), w


def acceleration(m: Motion) -> F64:
    """Kinematic acceleration (N, 3) of the phone in ENU, m/s^2 (central second differences)."""
    p = m.pos_enu_m
    a = np.zeros_like(p)
    a[1:-1] = (p[2:] - 2 * p[1:-1] + p[:-2]) * GRID_HZ**2
    a[0], a[-1] = a[1], a[-2]
    return a


def quantise(x: F64, step: float) -> F64:
    """Round to the sensor's output step (no rounding when ``step`` <= 0)."""
    return np.round(x / step) * step if step > 0 else x


def to_device(m: Motion, t: F64, v_enu: F64) -> NDArray:
    """ENU vectors in device axes at the instants ``t``: ``R(t)^T v`` (len(t), 3).

    ``v_enu`` is one vector per instant (len(t), 3) or one vector (3,) for all of them.
    """
    r = quat.to_matrix(orientation_at(m, t))
    return np.einsum("nji,j->ni" if np.ndim(v_enu) == 1 else "nji,nj->ni", r, v_enu)


def reading(
    rng: np.random.Generator,
    true_dev: F64,
    bias: F64,
    sigma: float,
    step: float,
) -> F64:
    """A sensor's output (N, 3): the true device-axes value + ``bias`` + white noise of std
    ``sigma`` (one draw per value), quantised to ``step``."""
    return quantise(true_dev + bias + rng.normal(0.0, sigma, true_dev.shape), step)


@dataclass
class ImuBiases:
    """The realised sensor errors of one recording (device axes)."""

    acc_bias_mps2: F64
    gyr_bias_rad_s: F64
    hard_iron_uT: F64
    soft_iron: F64


def speaker_soft_iron(ratio: list[float], coupling: list[float], phone: NDArray) -> NDArray:
    """Soft-iron matrix with the speaker near the phone.

    Rows are scaled so each axis's range grows by ``ratio`` over the phone's own matrix (the
    range of axis i over a full sweep is ``2 |B| |row_i(W)|``); ``coupling`` (xy, xz, yz)
    tilts the ellipsoid (the "egg" of report Figure 4-3).
    """
    cxy, cxz, cyz = coupling
    n = np.array([[1.0, cxy, cxz], [cxy, 1.0, cyz], [cxz, cyz, 1.0]])
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    target = np.asarray(ratio, float) * np.linalg.norm(phone, axis=1)
    return n * target[:, None]


def draw_biases(
    phone_rng: np.random.Generator, rec_rng: np.random.Generator, p: dict[str, Any]
) -> ImuBiases:
    """Phone turn-on biases (same for every recording of the phone) plus per-recording changes."""
    acc, gyr, mag = p["accelerometer"], p["gyroscope"], p["magnetometer"]
    acc_phone = phone_rng.normal(0.0, acc["bias_sigma_mg"] * 1e-3 * G0, 3)
    gyr_phone = phone_rng.normal(0.0, np.radians(gyr["bias_sigma_dps"]), 3)
    acc_b = acc_phone + rec_rng.normal(0.0, acc["bias_change_sigma_mg"] * 1e-3 * G0, 3)
    gyr_b = gyr_phone + rec_rng.normal(0.0, gyr["bias_instability_dph"] * DEG_PER_HOUR, 3)
    w = np.asarray(mag["soft_iron"], float)
    if mag["interference"] == "speaker":
        h = np.asarray(mag["speaker_hard_iron_uT"], float)
        w = speaker_soft_iron(mag["speaker_range_ratio"], mag["speaker_coupling"], w)
    elif mag["interference"] == "none":
        h = np.asarray(mag["hard_iron_uT"], float)
    else:
        raise ValueError(
            f"magnetometer.interference: expected none or speaker, got {mag['interference']!r}"
        )
    h = h + rec_rng.normal(0.0, mag["hard_iron_change_sigma_uT"], 3)
    return ImuBiases(acc_b, gyr_b, h, w)


def accelerometer(
    rng: np.random.Generator,
    m: Motion,
    t: F64,
    g_mps2: float,
    bias: F64,
    p: dict[str, Any],
) -> F64:
    """Accelerometer samples (len(t), 3), m/s^2, device axes: specific force + bias + noise."""
    f_enu = _interp(m.t_s, acceleration(m), t) + np.array([0.0, 0.0, g_mps2])
    sigma = p["noise_density_mg_rthz"] * 1e-3 * G0 * np.sqrt(p["rate_hz"] / 2.0)
    return reading(rng, to_device(m, t, f_enu), bias, sigma, p["resolution_mps2"])


def gyroscope(
    rng: np.random.Generator,
    m: Motion,
    t: F64,
    lat_deg: float,
    bias: F64,
    p: dict[str, Any],
) -> F64:
    """Gyroscope samples (len(t), 3), rad/s, device axes: body rate + Earth rate + bias + noise."""
    t_mid, w = body_rate(m)
    w_t = _interp(t_mid, w, t)
    if p["earth_rate"]:
        phi = np.radians(lat_deg)
        w_ie = OMEGA_EARTH * np.array([0.0, np.cos(phi), np.sin(phi)])
        w_t = w_t + to_device(m, t, w_ie)
    sigma = np.radians(p["noise_density_dph_rthz"] / 3600.0) * np.sqrt(p["rate_hz"] / 2.0)
    return reading(rng, w_t, bias, sigma, p["resolution_rad_s"])


def magnetometer(
    rng: np.random.Generator,
    m: Motion,
    t: F64,
    field_enu_uT: F64,
    hard_iron_uT: F64,
    soft_iron: F64,
    p: dict[str, Any],
) -> F64:
    """Magnetometer samples (len(t), 3), uT, device axes: ``W (R^T (B + d(t))) + h + noise``."""
    d = ar1(rng, t, p["disturbance_tau_s"], p["disturbance_sigma_uT"])
    b_dev = to_device(m, t, field_enu_uT[None] + d)
    soft = b_dev @ np.asarray(soft_iron).T
    return reading(rng, soft, hard_iron_uT, p["noise_uT"], p["resolution_uT"])


@dataclass
class GpsErrors:
    """The realised GPS error model of one recording (ENU metres)."""

    bias_enu_m: F64
    sigma_enu_m: F64


def draw_gps_errors(rng: np.random.Generator, p: dict[str, Any]) -> GpsErrors:
    """The recording's constant offset and per-axis sigma.

    Explicit ``bias_enu_m`` / ``sigma_enu_m`` entries win over the draws; ``null`` entries are
    drawn (an explicit horizontal sigma sets the vertical one through ``vertical_sigma_factor``).
    """
    bias = rng.normal(0.0, np.asarray(p["bias_sigma_m"], float))
    lo, hi = p["sigma_range_m"]
    h = rng.uniform(lo, hi, 2)
    sigma = np.array([h[0], h[1], p["vertical_sigma_factor"] * h.mean()])
    given_h = p["sigma_enu_m"][:2] if p["sigma_enu_m"] is not None else [None, None]
    if None not in given_h:
        sigma[2] = p["vertical_sigma_factor"] * float(np.mean(given_h))
    return GpsErrors(_explicit(bias, p["bias_enu_m"]), _explicit(sigma, p["sigma_enu_m"]))


def _explicit(drawn: F64, given: list | None) -> F64:
    """``given`` [E, N, U] where not null, else the drawn value."""
    if given is None:
        return drawn
    return np.array([d if g is None else float(g) for d, g in zip(drawn, given, strict=True)])


def gps(
    rng: np.random.Generator,
    m: Motion,
    t: F64,
    errors: GpsErrors,
    p: dict[str, Any],
) -> F64:
    """GPS fixes (len(t), 3) in ENU metres about the target: truth + offset + wander + noise."""
    truth = _interp(m.t_s, m.pos_enu_m, t)
    f = p["white_fraction"]
    wander = ar1(rng, t, p["wander_tau_s"], 1.0) * errors.sigma_enu_m * np.sqrt(1.0 - f)
    white = rng.standard_normal(truth.shape) * errors.sigma_enu_m * np.sqrt(f)
    fixes = truth + errors.bias_enu_m + wander + white
    hold = rng.random(t.size) < p["hold_prob"]
    for k in range(1, t.size):
        if hold[k]:
            fixes[k] = fixes[k - 1]
    return fixes
