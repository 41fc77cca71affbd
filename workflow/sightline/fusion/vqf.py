"""VQF (Laidig & Seel, "VQF: Highly accurate IMU orientation estimation with bias estimation
and magnetic disturbance rejection", Information Fusion 91, 2023) through the ``vqf`` package.

``fusion.method: vqf_offline`` runs its offline (forward-backward) estimator, ``vqf`` its
real-time filter, both with the parameters of ``fusion.vqf`` (VQF's published defaults unless
changed). VQF works on one uniform sample period (the calibrate stage's grid) and refers the
heading to magnetic north: the result is turned by the declination to true north. VQF gives
no attitude covariance: the covariance is NaN and the pose stage takes the pointing sigmas
from ``pose.default_sigma_azimuth_deg`` / ``default_sigma_elevation_deg``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sightline.errors import LogError
from sightline.quaternion import multiply

F64 = NDArray[np.float64]

#: config key (fusion.vqf) -> VQF parameter name
PARAMS = {
    "tau_acc_s": "tauAcc",
    "tau_mag_s": "tauMag",
    "mag_dist_rejection": "magDistRejectionEnabled",
    "rest_bias_estimation": "restBiasEstEnabled",
    "motion_bias_estimation": "motionBiasEstEnabled",
}


def turn_to_true_north(q: F64, declination_deg: float) -> F64:
    """Device -> ENU-about-magnetic-north quaternions (N, 4) referred to true north: a turn by
    ``declination_deg`` clockwise (seen from above) about up, ``q_true = Rz(-d) * q``."""
    half = math.radians(-declination_deg) / 2.0
    return multiply(np.array([math.cos(half), 0.0, 0.0, math.sin(half)]), np.asarray(q, float))


def sample_period_s(t_s: F64) -> float:
    """The uniform sample period of a grid (median step), s; ``LogError`` when it is not one."""
    d = np.diff(np.asarray(t_s, float))
    if len(d) < 1 or not np.all(d > 0):
        raise LogError("VQF needs increasing sample times")
    ts = float(np.median(d))
    if np.max(np.abs(d - ts)) > 0.01 * ts:
        raise LogError(
            f"VQF needs one uniform sample period; steps range {d.min():.6f}-{d.max():.6f} s "
            "(set calibration.resample_hz or keep the calibrate stage's grid)"
        )
    return ts


def vqf_params(cfg: Mapping[str, Any] | None) -> dict[str, Any] | None:
    """The VQF parameter dict of a ``fusion.vqf`` mapping (None: VQF's defaults)."""
    if not cfg:
        return None
    return {PARAMS[k]: (bool(v) if isinstance(v, bool) else float(v)) for k, v in cfg.items()}


def run_vqf(
    t_s: F64,
    gyr: F64 | None,
    acc: F64,
    mag: F64 | None,
    offline: bool,
    declination_deg: float,
    cfg: Mapping[str, Any] | None = None,
) -> tuple[F64, F64, F64, dict[str, Any]]:
    """VQF on one recording.

    Parameters
    ----------
    t_s : ndarray (N,)
        Uniform sample times, s.
    gyr, acc, mag : ndarray (N, 3)
        rad/s, m/s^2, uT; ``mag`` None or all NaN: 6-D (heading from the gyroscope alone).
    offline : bool
        ``offlineVQF`` (forward-backward) or the real-time filter.
    declination_deg : float
        Degrees east; the output refers to true north.
    cfg : mapping, optional
        ``fusion.vqf`` (keys of :data:`PARAMS`).

    Returns
    -------
    q : ndarray (N, 4)
        Device -> ENU, true north.
    acc_used, mag_used : ndarray (N,) bool
        Every sample's accelerometer; the magnetometer where VQF found no disturbance.
    info : dict
        ``rest_fraction``, ``mag_disturbed_fraction``, ``bias_final_rad_s``, ``sample_period_s``.
    """
    import vqf as vqf_pkg

    if gyr is None or not np.isfinite(gyr).any():
        raise LogError("fusion.method vqf / vqf_offline needs a gyroscope; this log has none")
    ts = sample_period_s(t_s)
    g = np.ascontiguousarray(np.nan_to_num(gyr), dtype=np.float64)
    a = np.ascontiguousarray(acc, dtype=np.float64)
    has_mag = mag is not None and bool(np.isfinite(mag).all(axis=1).any())
    m = np.ascontiguousarray(np.nan_to_num(mag), dtype=np.float64) if has_mag else None
    params = vqf_params(cfg)
    if offline:
        out = vqf_pkg.offlineVQF(g, a, m, ts, params)
    else:
        f = vqf_pkg.VQF(ts, **(params or {}))
        out = f.updateBatch(g, a, m) if m is not None else f.updateBatch(g, a)
    key = "quat9D" if m is not None else "quat6D"
    q = turn_to_true_north(np.asarray(out[key]), declination_deg if m is not None else 0.0)
    dist = np.asarray(out["magDistDetected"], bool) if m is not None else np.ones(len(t_s), bool)
    info = {
        "sample_period_s": ts,
        "rest_fraction": float(np.mean(out["restDetected"])),
        "mag_disturbed_fraction": float(np.mean(dist)) if m is not None else None,
        "bias_final_rad_s": [float(v) for v in np.asarray(out["bias"])[-1]],
        "covariance": "none (pose.default_sigma_azimuth_deg / default_sigma_elevation_deg)",
    }
    return q, np.ones(len(t_s), bool), ~dist if m is not None else np.zeros(len(t_s), bool), info
