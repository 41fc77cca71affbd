"""Error metrics of the fusion benchmarks (BROAD and the smartphone benchmark).

* :func:`orientation_errors` -- BROAD's decomposition of ``e = q_est * conj(q_true)``: total
  error ``2 acos|e_w|``, heading error ``2 atan|e_z / e_w|``, inclination error
  ``2 acos sqrt(e_w^2 + e_z^2)``; RMS over the scored samples, degrees, no offset removed.
* :func:`pointing_errors` -- what matters for aiming: the azimuth (clockwise from north) and
  elevation errors of a device axis (the back camera, device ``-z``, by default) over the
  samples where that axis, under the truth, is within ``max_elevation_deg`` of horizontal
  (the smartphone benchmark's rule: AR almost all samples, texting almost none).
* :func:`truth_at` -- the truth slerped to the estimate's times, NaN where it cannot be used.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from sightline.errors import SightlineError
from sightline.quaternion import multiply, rotate, slerp

F64 = NDArray[np.float64]

#: The pointing columns of both benchmarks' CSVs.
POINTING_COLUMNS = (
    "aim_azimuth_rmse_deg",
    "aim_azimuth_mean_deg",
    "aim_azimuth_std_deg",
    "aim_elevation_rmse_deg",
    "aim_fraction",
)


def orientation_errors(
    q_est: np.ndarray, q_true: np.ndarray, movement: np.ndarray
) -> dict[str, float]:
    """BROAD's RMS errors (degrees) of ``q_est`` against ``q_true`` over ``movement``.

    Returns ``total_rmse_deg``, ``heading_rmse_deg``, ``inclination_rmse_deg`` and ``n``
    (samples scored).
    """
    q_true = np.asarray(q_true, float)
    conj = q_true * np.array([1.0, -1.0, -1.0, -1.0])
    e = multiply(np.asarray(q_est, float), conj)
    ok = np.asarray(movement, bool) & np.isfinite(q_true).all(axis=1) & np.isfinite(e).all(axis=1)
    if not ok.any():
        raise SightlineError("no movement samples with finite truth to score")
    ew, ez = e[ok, 0], e[ok, 3]
    total = 2.0 * np.arccos(np.clip(np.abs(ew), 0.0, 1.0))
    with np.errstate(divide="ignore"):
        heading = 2.0 * np.arctan(np.abs(ez / ew))
    inclination = 2.0 * np.arccos(np.clip(np.sqrt(ew**2 + ez**2), 0.0, 1.0))

    def rms(x: np.ndarray) -> float:
        return float(np.degrees(np.sqrt(np.mean(x**2))))

    return {
        "total_rmse_deg": rms(total),
        "heading_rmse_deg": rms(heading),
        "inclination_rmse_deg": rms(inclination),
        "n": int(ok.sum()),
    }


def azimuth_elevation_deg(q: F64, axis: Sequence[float]) -> tuple[F64, F64]:
    """Azimuth (deg clockwise from north, [0, 360)) and elevation (deg, up positive) of the
    device ``axis`` (3,) under device -> ENU quaternions ``q`` (N, 4)."""
    p = np.asarray(axis, float)
    n = np.linalg.norm(p)
    if not n > 0:
        raise SightlineError(f"pointing axis {p.tolist()}: must be a non-zero vector")
    d = rotate(q, np.broadcast_to(p / n, np.shape(q)[:-1] + (3,)))
    az = np.degrees(np.arctan2(d[..., 0], d[..., 1])) % 360.0
    el = np.degrees(np.arcsin(np.clip(d[..., 2], -1.0, 1.0)))
    return az, el


def wrap_deg(x: F64) -> F64:
    """Angles wrapped to [-180, 180)."""
    return (np.asarray(x, float) + 180.0) % 360.0 - 180.0


def pointing_errors(
    q_est: F64,
    q_true: F64,
    scored: F64,
    axis: Sequence[float] = (0.0, 0.0, -1.0),
    max_elevation_deg: float = 60.0,
) -> dict[str, float]:
    """Aiming errors of a device axis: azimuth RMS, mean (signed, est - true: the trial's
    heading bias) and standard deviation about that mean (the noise), and elevation RMS,
    degrees, over the ``scored`` samples with finite values whose true axis
    lies within ``max_elevation_deg`` of horizontal; ``aim_fraction`` is the share of the
    scored samples that qualify (NaN errors when none does)."""
    q_true = np.asarray(q_true, float)
    ok = np.asarray(scored, bool) & np.isfinite(q_true).all(axis=1)
    ok &= np.isfinite(np.asarray(q_est, float)).all(axis=1)
    nan = float("nan")
    if not ok.any():
        return dict.fromkeys(POINTING_COLUMNS, nan)
    az_e, el_e = azimuth_elevation_deg(q_est[ok], axis)
    az_t, el_t = azimuth_elevation_deg(q_true[ok], axis)
    aim = np.abs(el_t) <= max_elevation_deg
    out = {"aim_fraction": float(aim.mean())}
    if not aim.any():
        return {**dict.fromkeys(POINTING_COLUMNS, nan), **out}
    d_az = wrap_deg(az_e[aim] - az_t[aim])
    d_el = el_e[aim] - el_t[aim]
    mean_az = math.degrees(
        math.atan2(np.mean(np.sin(np.radians(d_az))), np.mean(np.cos(np.radians(d_az))))
    )
    return {
        "aim_azimuth_rmse_deg": float(np.sqrt(np.mean(d_az**2))),
        "aim_azimuth_mean_deg": mean_az,
        "aim_azimuth_std_deg": float(np.std(wrap_deg(d_az - mean_az))),
        "aim_elevation_rmse_deg": float(np.sqrt(np.mean(d_el**2))),
        **out,
    }


def truth_at(
    t_est: F64,
    t_true: F64,
    q_true: F64,
    bad_intervals_s: Sequence[tuple[float, float]] = (),
    span_s: tuple[float, float] | None = None,
) -> F64:
    """The truth (M, 4) on a uniform frame clock ``t_true`` slerped to ``t_est`` (N,).

    NaN where an estimate time lies outside the truth (or outside ``span_s``), where either
    bracketing frame is NaN (lost by the motion capture) or inside a hand-marked bad interval
    (the authors' ``interpNoValues``: no value interpolated from a bad frame is kept).
    """
    t_est = np.asarray(t_est, float)
    t_true = np.asarray(t_true, float)
    q_true = np.asarray(q_true, float)
    if len(t_true) < 2:
        raise SightlineError("the truth has fewer than 2 frames")
    frame_dt = float(t_true[1] - t_true[0])
    pos = (t_est - t_true[0]) / frame_dt
    i = np.floor(pos).astype(np.int64)
    inside = (i >= 0) & (i < len(t_true) - 1)
    if span_s is not None:
        inside &= (t_est >= span_s[0]) & (t_est <= span_s[1])
    i = np.clip(i, 0, len(t_true) - 2)
    good = np.isfinite(q_true).all(axis=1)
    for a, b in bad_intervals_s:
        good &= ~((t_true >= a) & (t_true <= b))
    ok = inside & good[i] & good[i + 1]
    out = np.full((len(t_est), 4), np.nan)
    if ok.any():
        out[ok] = slerp(q_true[i[ok]], q_true[i[ok] + 1], pos[ok] - i[ok])
    return out


def heading_coverage(q_est: F64, q_true: F64, cov: F64, k: float = 2.0) -> float:
    """Share of the scored samples (finite truth and covariance) whose heading error
    ``2 atan(e_z / e_w)`` (signed, ``e = q_est * conj(q_true)``) lies within ``k`` times the
    fusion's own heading sigma ``sqrt(cov[2, 2])`` (the up component of the ENU attitude
    error); NaN for a method without a covariance. About 0.95 when the covariance is honest."""
    q_true = np.asarray(q_true, float)
    cov = np.asarray(cov, float)
    e = multiply(np.asarray(q_est, float), q_true * np.array([1.0, -1.0, -1.0, -1.0]))
    var = cov[:, 2, 2]
    ok = np.isfinite(e).all(axis=1) & np.isfinite(var) & (var > 0)
    if not ok.any():
        return float("nan")
    ew, ez = e[ok, 0], e[ok, 3]
    with np.errstate(divide="ignore"):
        heading = 2.0 * np.arctan(ez / ew)
    return float(np.mean(np.abs(heading) <= k * np.sqrt(var[ok])))
