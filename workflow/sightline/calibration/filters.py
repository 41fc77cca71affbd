"""NaN correction and the Butterworth pre-filters of the calibrate stage (report Section 4.1).

* :func:`fill_nan_last_valid` -- NaN correction by the most recent valid value.
* :func:`butterworth` / :func:`apply_filter` -- 4th-order Butterworth low-pass (25 Hz) on the
  accelerometer and magnetometer, high-pass (0.001 Hz) on the gyroscope, zero-phase or causal;
  a too-low sampling rate is a :class:`CalibrationError`, not a crash.
* :func:`prefilter` -- the filters the ``calibration`` config section enables, applied.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sightline.calibration import CalibrationError
from sightline.settings.calibration import Calibration

F64 = NDArray[np.float64]


def fill_nan_last_valid(x: F64) -> tuple[F64, int]:
    """Replace every NaN by the most recent valid value of its column (report Section 4.1).

    Leading NaNs (no earlier value) take the first valid value. A column without any valid
    value stays NaN.

    Parameters
    ----------
    x : ndarray (N,) or (N, K)

    Returns
    -------
    filled : ndarray, same shape
    n_filled : int
        Number of values replaced.
    """
    a = np.array(x, dtype=np.float64, copy=True)
    squeeze = a.ndim == 1
    if squeeze:
        a = a[:, None]
    n_filled = 0
    for j in range(a.shape[1]):
        col = a[:, j]
        bad = ~np.isfinite(col)
        if not bad.any() or bad.all():
            continue
        n_filled += int(bad.sum())
        idx = np.where(~bad, np.arange(len(col)), 0)
        np.maximum.accumulate(idx, out=idx)
        first = int(np.argmax(~bad))
        idx[:first] = first
        a[:, j] = col[idx]
    return (a[:, 0] if squeeze else a), n_filled


def butterworth(order: int, cutoff_hz: float, fs_hz: float, btype: str, what: str) -> F64:
    """Second-order sections (n, 6) of a digital Butterworth filter.

    Raises
    ------
    CalibrationError
        When the cut-off is not below the Nyquist frequency ``fs_hz / 2`` (sampling rate too low
        for the filter), naming ``what`` (the config key) and the numbers.
    """
    from scipy.signal import butter

    if not (fs_hz > 0 and math.isfinite(fs_hz)):
        raise CalibrationError(f"{what}: sampling rate {fs_hz!r} Hz is not a positive number")
    nyquist = 0.5 * fs_hz
    if not 0 < cutoff_hz < nyquist:
        raise CalibrationError(
            f"{what}: cut-off {cutoff_hz:g} Hz needs a sampling rate above {2 * cutoff_hz:g} Hz "
            f"(Nyquist), but the stream is sampled at {fs_hz:.4g} Hz; lower the cut-off, raise "
            "calibration.resample_hz, or disable the filter"
        )
    return butter(int(order), cutoff_hz / nyquist, btype=btype, output="sos")


def apply_filter(x: F64, sos: F64, zero_phase: bool, what: str) -> F64:
    """Filter the columns of ``x`` (N, K) with ``sos``: forward-backward or causal.

    The causal filter starts in the steady state of the first sample (no start-up transient).
    Raises :class:`CalibrationError` when the log is too short for the zero-phase padding.
    """
    from scipy.signal import sosfilt, sosfilt_zi, sosfiltfilt

    x = np.asarray(x, dtype=np.float64)
    if zero_phase:
        padlen = 3 * (2 * len(sos) + 1 - min((sos[:, 2] == 0).sum(), (sos[:, 5] == 0).sum()))
        if x.shape[0] <= padlen:
            raise CalibrationError(
                f"{what}: {x.shape[0]} samples are too few for the zero-phase filter "
                f"(needs more than {padlen}); use the causal filter or a longer log"
            )
        return sosfiltfilt(sos, x, axis=0)
    zi = sosfilt_zi(sos)[:, :, None] * x[0][None, None, :]
    return sosfilt(sos, x, axis=0, zi=zi)[0]


def prefilter(
    out: dict[str, F64], cfg: Calibration, fs_hz: float, has_gyro: bool
) -> dict[str, Any]:
    """The enabled Butterworth filters on the grid's streams, in place; what was applied.

    Parameters
    ----------
    out : dict
        ``acc`` (m/s^2), ``mag`` (uT), ``gyr`` (rad/s), each (M, 3) on one grid.
    cfg : Calibration
        The ``calibration`` config section (``zero_phase``, ``lowpass``, ``highpass_gyro``).
    fs_hz : float
        The grid's rate, Hz.
    has_gyro : bool
        False: the gyroscope (all NaN) is not filtered.
    """
    zero_phase = bool(cfg.zero_phase)
    lp = cfg.lowpass
    if lp.enabled:
        sos = butterworth(lp.order, lp.cutoff_hz, fs_hz, "lowpass", "calibration.lowpass")
        for name in ("acc", "mag"):
            out[name] = apply_filter(out[name], sos, zero_phase, f"calibration.lowpass ({name})")
    hp = cfg.highpass_gyro
    if hp.enabled and has_gyro:
        what = "calibration.highpass_gyro"
        sos = butterworth(hp.order, hp.cutoff_hz, fs_hz, "highpass", what)
        out["gyr"] = apply_filter(out["gyr"], sos, zero_phase, what)
    return {
        "zero_phase": zero_phase,
        "lowpass_acc_mag": lp.to_dict() if lp.enabled else None,
        "highpass_gyro": hp.to_dict() if hp.enabled and has_gyro else None,
    }
