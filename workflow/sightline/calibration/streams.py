"""Pre-filtering and calibration of the inertial streams (report Section 4.1).

Pure functions on numpy arrays (time in seconds, SI units, device axes):

* :func:`fill_nan_last_valid` -- NaN correction by the most recent valid value.
* :func:`butterworth` / :func:`apply_filter` -- 4th-order Butterworth low-pass (25 Hz) on the
  accelerometer and magnetometer, high-pass (0.001 Hz) on the gyroscope, zero-phase or causal;
  a too-low sampling rate is a :class:`CalibrationError`, not a crash.
* :func:`fit_ellipsoid` / :func:`magnetometer_calibration` -- hard- and soft-iron calibration
  from a sweep: the ellipsoid's centre, radii and eigenvectors give the offset and the 3 x 3
  correction ``m_cal = W (m - c)`` (report Figures 4-1..4-8).
* :func:`detect_still_span` / :func:`gyro_bias` -- gyroscope bias from a still recording or
  from a still span of the log itself.
* :func:`resample` -- acc / gyr / mag onto one uniform time grid.
* :func:`calibrate_streams` -- the whole calibrate stage for one observer.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sightline.errors import SightlineError

F64 = NDArray[np.float64]


class CalibrationError(SightlineError):
    """A stream cannot be filtered or calibrated as configured (message names what and why)."""


# --------------------------------------------------------------------------- NaN correction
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


# --------------------------------------------------------------------------- Butterworth filters
def butterworth(order: int, cutoff_hz: float, fs_hz: float, btype: str, what: str) -> F64:
    """Second-order sections of a digital Butterworth filter.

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


# --------------------------------------------------------------------------- ellipsoid fit
@dataclass(frozen=True)
class EllipsoidFit:
    """Ellipsoid ``(m - c)^T A (m - c) = 1`` fitted to a magnetometer point cloud."""

    center: F64  # (3,) hard-iron offset, uT
    radii: F64  # (3,) semi-axes, uT, in the order of the eigenvector columns
    evecs: F64  # (3, 3) unit semi-axis directions (columns)
    rms_residual: float  # RMS of |W (m - c)| - r_ref over the points, uT


def fit_ellipsoid(points: F64) -> EllipsoidFit:
    """Least-squares ellipsoid through a point cloud (N, 3): centre, radii, eigenvectors.

    Algebraic fit of ``A x^2 + B y^2 + C z^2 + 2D xy + 2E xz + 2F yz + 2G x + 2H y + 2I z = 1``
    (the form of the widely used MATLAB ``ellipsoid_fit`` with its centre, radii and eigenvectors,
    as the report's "spherical fit"), then the centre from the linear terms and the radii and
    axes from the eigen-decomposition of the translated quadric.

    Raises
    ------
    CalibrationError
        Fewer than 9 points, or a fit that is not an ellipsoid (the sweep did not turn the
        device through enough directions).
    """
    p = np.asarray(points, dtype=np.float64)
    p = p[np.isfinite(p).all(axis=1)]
    if len(p) < 9:
        raise CalibrationError(f"ellipsoid fit: {len(p)} valid samples, need at least 9")
    shift = p.mean(axis=0)  # conditioning: fit about the mean
    x, y, z = (p - shift).T
    design = np.stack(
        [x * x, y * y, z * z, 2 * x * y, 2 * x * z, 2 * y * z, 2 * x, 2 * y, 2 * z], 1
    )
    scale = np.max(np.abs(design), axis=0)
    scale[scale == 0] = 1.0
    sol, *_ = np.linalg.lstsq(design / scale, np.ones(len(p)), rcond=None)
    v = sol / scale
    a3 = np.array([[v[0], v[3], v[4]], [v[3], v[1], v[5]], [v[4], v[5], v[2]]])
    try:
        c = np.linalg.solve(a3, -v[6:9])
    except np.linalg.LinAlgError as exc:
        raise CalibrationError("ellipsoid fit: singular quadric (degenerate sweep)") from exc
    k = 1.0 + c @ a3 @ c  # (m-c)^T A3 (m-c) = 1 + c^T A3 c
    if not k > 0:
        raise CalibrationError("ellipsoid fit: the fitted quadric is not an ellipsoid")
    evals, evecs = np.linalg.eigh(a3 / k)
    if not np.all(evals > 0):
        raise CalibrationError(
            "ellipsoid fit: the fitted quadric is not an ellipsoid (eigenvalues "
            f"{np.round(evals, 6).tolist()}); the sweep must turn the phone through all directions"
        )
    radii = 1.0 / np.sqrt(evals)
    center = c + shift
    w = evecs @ np.diag(np.cbrt(np.prod(radii)) / radii) @ evecs.T
    res = np.linalg.norm((p - center) @ w.T, axis=1) - np.cbrt(np.prod(radii))
    return EllipsoidFit(center, radii, evecs, float(np.sqrt(np.mean(res**2))))


def magnetometer_calibration(
    mag_uT: F64, reference: str = "mean_radius", min_radius_ratio: float = 0.2
) -> dict[str, Any]:
    """Hard- and soft-iron calibration of a magnetometer sweep (report Section 4.1).

    ``m_cal = W (m - offset)`` with ``offset`` the ellipsoid centre (Eq. 4-1) and
    ``W = V diag(r_ref / r) V^T`` (the scaling matrix from the radii times the transformation
    from the eigenvectors, applied in the eigenvector frame and rotated back so that the axes
    are not permuted). ``r_ref`` is the geometric mean radius (``reference: mean_radius``;
    the field strength is preserved) or 1 (``unit``).

    Returns a JSON-ready mapping: offset, matrix, centre, radii, eigenvectors, residuals and
    the before / offset-only / fully-calibrated per-axis mean and range (Figs 4-2, 4-6, 4-8).
    """
    m = np.asarray(mag_uT, dtype=np.float64)
    m = m[np.isfinite(m).all(axis=1)]
    fit = fit_ellipsoid(m)
    if fit.radii.min() / fit.radii.max() < min_radius_ratio:
        raise CalibrationError(
            f"magnetometer sweep: radii {np.round(fit.radii, 2).tolist()} uT differ by more than "
            f"the factor 1/{min_radius_ratio:g} allowed (calibration.magnetometer.min_radius_ratio)"
            "; the sweep does not cover enough directions"
        )
    r_ref = float(np.cbrt(np.prod(fit.radii))) if reference == "mean_radius" else 1.0
    w = fit.evecs @ np.diag(r_ref / fit.radii) @ fit.evecs.T
    offset_only = m - fit.center
    full = offset_only @ w.T
    return {
        "offset_uT": fit.center.tolist(),
        "matrix": w.tolist(),
        "center_uT": fit.center.tolist(),
        "radii_uT": fit.radii.tolist(),
        "eigenvectors": fit.evecs.tolist(),
        "reference_radius_uT": r_ref,
        "rms_residual_uT": fit.rms_residual,
        "n_samples": int(len(m)),
        "stages": {
            "uncalibrated": axis_stats(m),
            "offset_removed": axis_stats(offset_only),
            "fully_calibrated": axis_stats(full),
        },
    }


def axis_stats(m: F64) -> dict[str, list[float] | float]:
    """Per-axis mean and range (max - min) in uT, and the mean and std of ``|m|``."""
    n = np.linalg.norm(m, axis=1)
    return {
        "mean_uT": np.mean(m, axis=0).tolist(),
        "range_uT": np.ptp(m, axis=0).tolist(),
        "norm_mean_uT": float(np.mean(n)),
        "norm_std_uT": float(np.std(n)),
    }


def apply_mag_calibration(mag_uT: F64, offset_uT: F64, matrix: F64) -> F64:
    """``W (m - offset)`` for every row of ``mag_uT`` (N, 3)."""
    return (np.asarray(mag_uT, float) - np.asarray(offset_uT, float)) @ np.asarray(matrix, float).T


# --------------------------------------------------------------------------- gyroscope bias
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


# --------------------------------------------------------------------------- resampling
def stream_rate_hz(t_s: F64) -> float:
    """Median sampling rate (Hz) of a time stamp vector."""
    d = np.diff(np.asarray(t_s, float))
    d = d[d > 0]
    return float(1.0 / np.median(d)) if len(d) else math.nan


def resample(t_src: F64, x: F64, t_grid: F64) -> F64:
    """Linear interpolation of the columns of ``x`` (N, K) from ``t_src`` onto ``t_grid``."""
    x = np.asarray(x, float)
    return np.stack([np.interp(t_grid, t_src, x[:, j]) for j in range(x.shape[1])], axis=1)


def time_grid(starts: list[float], stops: list[float], rate_hz: float) -> F64:
    """Uniform grid at ``rate_hz`` over the overlap of the streams' spans."""
    t0, t1 = max(starts), min(stops)
    if not t1 > t0:
        raise CalibrationError(
            f"the streams do not overlap in time (latest start {t0:.3f} s, earliest end {t1:.3f} s)"
        )
    n = int(math.floor((t1 - t0) * rate_hz + 1e-6)) + 1
    return t0 + np.arange(n) / rate_hz


# --------------------------------------------------------------------------- the stage
def _enabled(section: Mapping[str, Any]) -> bool:
    return bool(section.get("enabled", True))


def calibrate_streams(
    acc: tuple[F64, F64],
    gyr: tuple[F64, F64] | None,
    mag: tuple[F64, F64],
    params: Mapping[str, Any],
    mag_cal: Mapping[str, Any] | None = None,
    gyro_cal: Mapping[str, Any] | None = None,
) -> tuple[dict[str, F64], dict[str, Any]]:
    """The calibrate stage for one observer: NaN fill, grid, filters, calibrations.

    Order: NaN correction per stream, linear resampling of all streams onto one uniform grid
    (``resample_hz``, default the accelerometer's median rate), magnetometer hard/soft-iron
    correction, gyroscope bias subtraction, then the Butterworth filters (the gyroscope's
    high-pass after the bias so that the bias is not removed twice).

    Parameters
    ----------
    acc, mag : (t_s (N,), values (N, 3))
        Validated accelerometer (m/s^2) and magnetometer (uT) streams.
    gyr : (t_s, values) or None
        Validated gyroscope (rad/s); ``None`` or empty when the phone has none.
    params : mapping
        The ``calibration`` config section.
    mag_cal : mapping, optional
        ``mag_calibration.json`` of the session's magnetometer calibration (offset, matrix).
    gyro_cal : mapping, optional
        ``gyro_bias.json`` of the session's gyroscope calibration.

    Returns
    -------
    columns : dict
        ``t_s`` (M,), ``acc`` / ``gyr`` / ``mag`` (M, 3); ``gyr`` all NaN without a gyroscope.
    applied : dict
        What was done, for the record (rates, NaN counts, filters, calibrations, still span).
    """
    has_gyro = gyr is not None and len(gyr[0]) >= 2 and np.isfinite(gyr[1]).any()
    applied: dict[str, Any] = {"gyro_present": bool(has_gyro)}
    streams = {"acc": acc, "mag": mag} | ({"gyr": gyr} if has_gyro else {})
    filled = {}
    for name, (t, x) in streams.items():
        t = np.asarray(t, float)
        if len(t) < 2:
            raise CalibrationError(f"{name}: {len(t)} samples, need at least 2 to calibrate")
        x, n_filled = fill_nan_last_valid(np.asarray(x, float))
        if not np.isfinite(x).all():
            raise CalibrationError(f"{name}: a column has no valid value at all")
        filled[name] = (t, x)
        applied.setdefault("nan_filled", {})[name] = n_filled
        applied.setdefault("rates_hz", {})[name] = stream_rate_hz(t)
    rate = params.get("resample_hz") or applied["rates_hz"]["acc"]
    grid = time_grid(
        [filled[k][0][0] for k in filled], [filled[k][0][-1] for k in filled], float(rate)
    )
    applied["grid"] = {"rate_hz": float(rate), "t0_s": float(grid[0]), "n": int(len(grid))}
    out = {"t_s": grid}
    for name, (t, x) in filled.items():
        out[name] = resample(t, x, grid)
    if not has_gyro:
        out["gyr"] = np.full((len(grid), 3), np.nan)
    # magnetometer hard / soft iron
    if mag_cal is not None:
        out["mag"] = apply_mag_calibration(out["mag"], mag_cal["offset_uT"], mag_cal["matrix"])
        applied["magnetometer"] = {
            "source": mag_cal.get("session", "calibration"),
            "offset_uT": list(mag_cal["offset_uT"]),
            "matrix": [list(r) for r in mag_cal["matrix"]],
        }
    else:
        applied["magnetometer"] = {"source": None, "note": "no magnetometer calibration named"}
    # gyroscope bias
    gp = params.get("gyro_bias", {})
    source = gp.get("source", "auto")
    still = detect_still_span(
        grid,
        out["acc"],
        out["gyr"] if has_gyro else None,
        gp.get("still_window_s", 1.0),
        gp.get("still_min_s", 2.0),
        gp.get("still_gyro_std_rad_s", 0.02),
        gp.get("still_acc_std_mps2", 0.1),
    )
    applied["still_span_s"] = list(still) if still else None
    bias = None
    if has_gyro:
        if gyro_cal is not None and source in ("auto", "calibration"):
            bias = np.asarray(gyro_cal["bias_rad_s"], float)
            applied["gyroscope"] = {"source": gyro_cal.get("session", "calibration")}
        elif still is not None and source in ("auto", "still"):
            sel = (grid >= still[0]) & (grid <= still[1])
            bias = np.asarray(gyro_bias(out["gyr"][sel])["bias_rad_s"])
            applied["gyroscope"] = {"source": "still span of this log"}
        else:
            applied["gyroscope"] = {
                "source": None,
                "note": "no gyroscope calibration and no still span found"
                if source != "none"
                else "disabled (calibration.gyro_bias.source: none)",
            }
        if bias is not None:
            out["gyr"] = out["gyr"] - bias
            applied["gyroscope"]["bias_rad_s"] = bias.tolist()
    else:
        applied["gyroscope"] = {"source": None, "note": "the log has no gyroscope"}
    # Butterworth filters
    zero_phase = bool(params.get("zero_phase", True))
    lp = params.get("lowpass", {})
    fs = float(rate)
    if _enabled(lp):
        sos = butterworth(lp["order"], lp["cutoff_hz"], fs, "lowpass", "calibration.lowpass")
        for name in ("acc", "mag"):
            out[name] = apply_filter(out[name], sos, zero_phase, f"calibration.lowpass ({name})")
    hp = params.get("highpass_gyro", {})
    if _enabled(hp) and has_gyro:
        sos = butterworth(hp["order"], hp["cutoff_hz"], fs, "highpass", "calibration.highpass_gyro")
        out["gyr"] = apply_filter(out["gyr"], sos, zero_phase, "calibration.highpass_gyro")
    applied["filters"] = {
        "zero_phase": zero_phase,
        "lowpass_acc_mag": dict(lp) if _enabled(lp) else None,
        "highpass_gyro": dict(hp) if _enabled(hp) and has_gyro else None,
    }
    return out, applied
