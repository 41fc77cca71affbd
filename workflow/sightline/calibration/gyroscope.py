"""Gyroscope bias from a still recording or from a still span of the log (report Section 4.1).

:func:`detect_still_span` finds where the device lies still, :func:`gyro_bias` gives the
bias and noise there, :func:`integrated_drift_deg` the drift of Figures 4-10 / 4-12, and
:func:`stationary_calibration` is the ``calibrate_gyroscope`` stage on one still log.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sightline.calibration import CalibrationError
from sightline.calibration.filters import fill_nan_last_valid
from sightline.report.prose import prose
from sightline.settings.calibration import GyroBias

F64 = NDArray[np.float64]


def still_thresholds(gp: GyroBias) -> tuple[float, float, float, float]:
    """``(window_s, min_duration_s, gyro_std_rad_s, acc_std_mps2)`` of ``calibration.gyro_bias``.

    The arguments of :func:`detect_still_span` after the data: s, s, rad/s, m/s^2.
    """
    return (gp.still_window_s, gp.still_min_s, gp.still_gyro_std_rad_s, gp.still_acc_std_mps2)


def detect_still_span(
    t_s: F64,
    acc: F64,
    gyr: F64 | None,
    window_s: float,
    min_duration_s: float,
    gyro_std_rad_s: float,
    acc_std_mps2: float,
) -> tuple[float, float] | None:
    """Longest span where the device lies still, or ``None``.

    A sample is still when, over a centred window of ``window_s``, the standard deviations of
    the specific-force norm and of every gyroscope axis stay below the thresholds. Returns
    ``(t_start_s, t_stop_s)`` of the longest still run lasting at least ``min_duration_s``.
    """
    from scipy.ndimage import uniform_filter1d

    t = np.asarray(t_s, float)
    if len(t) < 3:
        return None
    dt = float(np.median(np.diff(t)))
    w = max(3, int(round(window_s / dt)))

    def moving_std(x: F64) -> F64:
        x = np.nan_to_num(x, nan=np.nanmedian(x))
        mean = uniform_filter1d(x, w, mode="nearest")
        sq = uniform_filter1d(x * x, w, mode="nearest")
        return np.sqrt(np.maximum(sq - mean * mean, 0.0))

    still = moving_std(np.linalg.norm(acc, axis=1)) < acc_std_mps2
    if gyr is not None and np.isfinite(gyr).any():
        for j in range(3):
            still &= moving_std(gyr[:, j]) < gyro_std_rad_s
    edges = np.flatnonzero(np.diff(np.r_[0, still.astype(np.int8), 0]))
    best = None
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        dur = t[b - 1] - t[a]
        if dur >= min_duration_s and (best is None or dur > best[1] - best[0]):
            best = (float(t[a]), float(t[b - 1]))
    return best


def gyro_bias(gyr: F64) -> dict[str, list[float]]:
    """Bias (mean) and noise standard deviation per axis of a still gyroscope record (rad/s)."""
    g = np.asarray(gyr, float)
    g = g[np.isfinite(g).all(axis=1)]
    if len(g) < 2:
        raise CalibrationError(f"gyroscope bias: {len(g)} valid samples, need at least 2")
    return {
        "bias_rad_s": g.mean(axis=0).tolist(),
        "noise_std_rad_s": g.std(axis=0, ddof=1).tolist(),
    }


def integrated_drift_deg(t_s: F64, gyr: F64) -> F64:
    """Per-axis integral of the angular rate (degrees), (N, 3): the drift of Figs 4-10/4-12."""
    g = np.nan_to_num(np.asarray(gyr, float))
    dt = np.diff(np.asarray(t_s, float), prepend=t_s[0])
    return np.degrees(np.cumsum(g * dt[:, None], axis=0))


@dataclass(frozen=True)
class StationaryGyro:
    """A still gyroscope log calibrated: the record for ``gyro_bias.json`` and the series.

    Attributes
    ----------
    t_s : (N,) seconds
    rate_rad_s : (N, 3) the NaN-filled gyroscope readings
    bias_rad_s : (3,) the bias estimated over the still span
    drift_before_deg, drift_after_deg : (N, 3) integrated rate with and without the bias
    still_found : bool
        False when no still span passed the thresholds (the whole log was used).
    result : dict
        Bias, noise, span, counts and final drifts (JSON-ready).
    """

    t_s: F64
    rate_rad_s: F64
    bias_rad_s: F64
    drift_before_deg: F64
    drift_after_deg: F64
    still_found: bool
    result: dict[str, Any]


def stationary_calibration(
    t_s: F64, gyr: F64, t_acc_s: F64, acc: F64, gp: GyroBias
) -> StationaryGyro:
    """The ``calibrate_gyroscope`` stage: bias over the longest still span of a still log.

    Parameters
    ----------
    t_s, gyr : (N,) s, (N, 3) rad/s
        The validated gyroscope.
    t_acc_s, acc : (K,) s, (K, 3) m/s^2
        The validated accelerometer (interpolated onto the gyroscope's stamps).
    gp : GyroBias
        The ``calibration.gyro_bias`` config section (still-span thresholds).
    """
    g, n_filled = fill_nan_last_valid(gyr)
    a, _ = fill_nan_last_valid(acc)
    a_on_g = np.stack([np.interp(t_s, t_acc_s, a[:, j]) for j in range(3)], 1)
    span = detect_still_span(t_s, a_on_g, g, *still_thresholds(gp))
    still_found = span is not None
    if span is None:
        span = (float(t_s[0]), float(t_s[-1]))
    note = prose(
        "calibration", "gyroscope.span_note.still" if still_found else "gyroscope.span_note.whole"
    )
    sel = (t_s >= span[0]) & (t_s <= span[1])
    est = gyro_bias(g[sel])
    bias = np.asarray(est["bias_rad_s"])
    drift_before = integrated_drift_deg(t_s, g)
    drift_after = integrated_drift_deg(t_s, g - bias)
    result = {
        **est,
        "span_s": list(span),
        "span_note": note,
        "n_samples": int(sel.sum()),
        "nan_filled": n_filled,
        "duration_s": float(t_s[-1] - t_s[0]),
        "drift_deg_before": drift_before[-1].tolist(),
        "drift_deg_after": drift_after[-1].tolist(),
    }
    return StationaryGyro(t_s, g, bias, drift_before, drift_after, still_found, result)
