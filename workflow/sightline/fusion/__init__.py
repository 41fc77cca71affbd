"""Orientation fusion: the report's EKF and the error-state smoother behind one entry point.

:func:`fuse` takes the calibrated streams of one observer (one time grid) and the ``fusion``
config section and returns device -> ENU quaternions (true north), the per-sample attitude
covariance and a record of what was done.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sightline.errors import ConfigError

METHODS = ("report_ekf", "smoother", "vqf_offline", "vqf")


@dataclass
class FusionResult:
    """Per-sample output of :func:`fuse`."""

    q: np.ndarray  # (N, 4) device -> ENU, scalar first, true north
    cov: np.ndarray  # (N, 3, 3) attitude-error covariance in ENU, rad^2
    acc_used: np.ndarray  # (N,) bool
    mag_used: np.ndarray  # (N,) bool
    info: dict[str, Any] = field(default_factory=dict)


def estimate_noise(
    t_s: np.ndarray,
    gyr: np.ndarray,
    acc: np.ndarray,
    mag: np.ndarray,
    still_span_s: tuple[float, float] | None,
    given: Mapping[str, Any],
    min_samples: int = 20,
) -> tuple[dict[str, list[float]], str]:
    """Per-axis sensor noise for the report's EKF (Eq. 4-12).

    The variances over the still span (the report's "built-in function determining the
    variance values"), or the given values when there is no still span or ``given`` asks for
    them (``noise: given``). Returns the standard deviations and where they came from.
    """
    keys = ("sigma_acc_mps2", "sigma_mag_uT", "sigma_gyro_rad_s")
    fixed = {k: [float(v) for v in given[k]] for k in keys}
    if given.get("noise", "estimate") == "given":
        return fixed, "given (fusion.report_ekf)"
    if still_span_s is None:
        return fixed, "given (fusion.report_ekf): no still span to estimate from"
    sel = (t_s >= still_span_s[0]) & (t_s <= still_span_s[1])
    if sel.sum() < min_samples:
        return fixed, f"given (fusion.report_ekf): still span has {int(sel.sum())} samples"
    out = dict(fixed)
    for key, x in zip(keys, (acc, mag, gyr), strict=True):
        s = np.nanstd(x[sel], axis=0, ddof=1)
        if np.isfinite(s).all() and (s > 0).all():
            out[key] = s.tolist()
    return out, f"estimated over the still span {still_span_s[0]:.2f}-{still_span_s[1]:.2f} s"


def fuse(
    t_s: np.ndarray,
    gyr: np.ndarray | None,
    acc: np.ndarray,
    mag: np.ndarray,
    params: Mapping[str, Any],
    declination_deg: float,
    still_span_s: tuple[float, float] | None = None,
) -> FusionResult:
    """Fuse one observer's calibrated streams with ``params["method"]``.

    Parameters
    ----------
    t_s : ndarray (N,)
        Time (s) of the common grid.
    gyr : ndarray (N, 3) or None
        Angular rate (rad/s); ``None`` / all NaN: accelerometer + magnetometer only.
    acc, mag : ndarray (N, 3)
        Specific force (m/s^2), magnetic field (uT).
    params : mapping
        The ``fusion`` config section (``method``, ``report_ekf``, ``smoother``, ``vqf``).
    declination_deg : float
        Magnetic declination (degrees east); the output refers to true north.
    still_span_s : (float, float), optional
        A still span (from the calibrate stage) for the EKF's noise estimate.

    Returns
    -------
    FusionResult
    """
    method = params.get("method", "smoother")
    has_gyro = gyr is not None and bool(np.isfinite(gyr).any())
    g = gyr if has_gyro else None
    if method == "report_ekf":
        from sightline.fusion.report_ekf import EkfNoise, run_report_ekf

        p = params["report_ekf"]
        sig, source = estimate_noise(
            t_s, gyr if has_gyro else np.full_like(acc, np.nan), acc, mag, still_span_s, p
        )
        if not has_gyro:
            sig["sigma_gyro_rad_s"] = [float("nan")] * 3
        noise = EkfNoise(
            tuple(sig["sigma_acc_mps2"]),
            tuple(sig["sigma_mag_uT"]),
            tuple(np.nan_to_num(sig["sigma_gyro_rad_s"])),
        )
        q, cov, used = run_report_ekf(
            t_s,
            g,
            acc,
            mag,
            noise,
            declination_deg,
            nogyro_attitude_walk_rad_sqrt_s=p["nogyro_attitude_walk_rad_sqrt_s"],
            eps_reg=p["eps_reg"],
        )
        info = {"method": method, "gyro_used": has_gyro, "noise": sig, "noise_source": source}
        return FusionResult(q, cov, used, used.copy(), info)
    if method == "smoother":
        from sightline.fusion.smoother import SmootherParams, run_smoother

        sp = SmootherParams.from_mapping(params.get("smoother"), "fusion.smoother")
        res = run_smoother(t_s, g, acc, mag, sp, declination_deg)
        info = {"method": method, **res.info}
        return FusionResult(res.q, res.cov, res.flags & 1 > 0, res.flags & 2 > 0, info)
    if method in ("vqf_offline", "vqf"):
        from sightline.fusion.vqf import run_vqf

        q, acc_used, mag_used, vinfo = run_vqf(
            t_s, g, acc, mag, method == "vqf_offline", declination_deg, params.get("vqf")
        )
        cov = np.full((len(t_s), 3, 3), np.nan)
        info = {"method": method, "gyro_used": has_gyro, **vinfo}
        return FusionResult(q, cov, acc_used, mag_used, info)
    raise ConfigError(f"config fusion.method: expected one of {list(METHODS)}, got {method!r}")


def angle_deg(q_a: np.ndarray, q_b: np.ndarray) -> np.ndarray:
    """Rotation angle (degrees) between two sets of unit quaternions (N, 4)."""
    dot = np.abs(np.sum(np.asarray(q_a) * np.asarray(q_b), axis=-1))
    return np.degrees(2.0 * np.arccos(np.clip(dot, 0.0, 1.0)))


__all__ = ["METHODS", "FusionResult", "angle_deg", "estimate_noise", "fuse"]
