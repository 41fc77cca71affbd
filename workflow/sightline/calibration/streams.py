"""The calibrate stage of one field observer: its streams pre-filtered and calibrated on one
time grid (report Section 4.1).

* :func:`resample` -- acc / gyr / mag onto one uniform time grid (:func:`time_grid`).
* :func:`calibrate_streams` -- NaN fill, grid, magnetometer and gyroscope calibrations,
  Butterworth filters; :func:`calibrated_frame` is its ``calibrated.parquet`` table.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import polars as pl
from numpy.typing import NDArray

from sightline.calibration import CalibrationError
from sightline.calibration.filters import fill_nan_last_valid, prefilter
from sightline.calibration.gyroscope import detect_still_span, gyro_bias, still_thresholds
from sightline.calibration.magnetometer import apply_mag_calibration
from sightline.io.canonical import REQUIRED_VALUES
from sightline.settings.calibration import Calibration

F64 = NDArray[np.float64]

#: the value columns of the calibrated streams (as in the validated ones)
COLUMNS: dict[str, tuple[str, ...]] = {s: REQUIRED_VALUES[s] for s in ("acc", "gyr", "mag")}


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
Stream = tuple[F64, F64]


def _filled(streams: Mapping[str, Stream], applied: dict[str, Any]) -> dict[str, Stream]:
    """Each stream with its NaNs filled (counts and median rates recorded in ``applied``)."""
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
    return filled


def _magnetometer_applied(out: dict[str, F64], mag_cal: Mapping[str, Any] | None) -> dict:
    """Hard / soft iron of the named calibration applied to ``out["mag"]`` (in place)."""
    if mag_cal is None:
        return {"source": None, "note": "no magnetometer calibration named"}
    out["mag"] = apply_mag_calibration(out["mag"], mag_cal["offset_uT"], mag_cal["matrix"])
    return {
        "source": mag_cal.get("session", "calibration"),
        "offset_uT": list(mag_cal["offset_uT"]),
        "matrix": [list(r) for r in mag_cal["matrix"]],
    }


def _gyro_bias_applied(
    out: dict[str, F64],
    still: tuple[float, float] | None,
    gyro_cal: Mapping[str, Any] | None,
    source: str,
) -> dict[str, Any]:
    """Subtract the gyroscope bias from ``out["gyr"]`` (in place); where it came from.

    ``source`` (``calibration.gyro_bias.source``): ``auto`` prefers the named calibration,
    else the still span of this log; ``calibration`` or ``still`` take only that one;
    ``none`` subtracts nothing.
    """
    bias = None
    if gyro_cal is not None and source in ("auto", "calibration"):
        bias = np.asarray(gyro_cal["bias_rad_s"], float)
        record: dict[str, Any] = {"source": gyro_cal.get("session", "calibration")}
    elif still is not None and source in ("auto", "still"):
        sel = (out["t_s"] >= still[0]) & (out["t_s"] <= still[1])
        bias = np.asarray(gyro_bias(out["gyr"][sel])["bias_rad_s"])
        record = {"source": "still span of this log"}
    else:
        record = {
            "source": None,
            "note": "no gyroscope calibration and no still span found"
            if source != "none"
            else "disabled (calibration.gyro_bias.source: none)",
        }
    if bias is not None:
        out["gyr"] = out["gyr"] - bias
        record["bias_rad_s"] = bias.tolist()
    return record


def calibrate_streams(
    acc: Stream,
    gyr: Stream | None,
    mag: Stream,
    cfg: Calibration,
    mag_cal: Mapping[str, Any] | None = None,
    gyro_cal: Mapping[str, Any] | None = None,
) -> tuple[dict[str, F64], dict[str, Any]]:
    """The calibrate stage for one observer: NaN fill, grid, filters, calibrations.

    Order: NaN correction per stream, linear resampling of all streams onto one uniform grid
    (``resample_hz``; None: the accelerometer's median rate), magnetometer hard/soft-iron
    correction, gyroscope bias subtraction, then the Butterworth filters (the gyroscope's
    high-pass after the bias so that the bias is not removed twice).

    Parameters
    ----------
    acc, mag : (t_s (N,), values (N, 3))
        Validated accelerometer (m/s^2) and magnetometer (uT) streams.
    gyr : (t_s, values) or None
        Validated gyroscope (rad/s); ``None`` or empty when the phone has none.
    cfg : Calibration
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
    filled = _filled({"acc": acc, "mag": mag} | ({"gyr": gyr} if has_gyro else {}), applied)
    rate = float(cfg.resample_hz or applied["rates_hz"]["acc"])
    grid = time_grid([t[0] for t, _ in filled.values()], [t[-1] for t, _ in filled.values()], rate)
    applied["grid"] = {"rate_hz": rate, "t0_s": float(grid[0]), "n": int(len(grid))}
    out = {"t_s": grid} | {name: resample(t, x, grid) for name, (t, x) in filled.items()}
    if not has_gyro:
        out["gyr"] = np.full((len(grid), 3), np.nan)
    applied["magnetometer"] = _magnetometer_applied(out, mag_cal)
    gp = cfg.gyro_bias
    gyr_still = out["gyr"] if has_gyro else None
    still = detect_still_span(grid, out["acc"], gyr_still, *still_thresholds(gp))
    applied["still_span_s"] = list(still) if still else None
    if has_gyro:
        applied["gyroscope"] = _gyro_bias_applied(out, still, gyro_cal, gp.source)
    else:
        applied["gyroscope"] = {"source": None, "note": "the log has no gyroscope"}
    applied["filters"] = prefilter(out, cfg, rate, has_gyro)
    return out, applied


def calibrated_frame(columns: Mapping[str, F64]) -> pl.DataFrame:
    """``calibrated.parquet``: ``t_s`` and the acc, gyr, mag columns of :data:`COLUMNS`."""
    return pl.DataFrame(
        {
            "t_s": columns["t_s"],
            **{
                c: columns[s][:, i] for s in ("acc", "gyr", "mag") for i, c in enumerate(COLUMNS[s])
            },
        }
    )


def applied_record(
    applied: Mapping[str, Any], session: str, observer: str, named: Mapping[str, Any]
) -> dict[str, Any]:
    """``calibration_applied.json``: what :func:`calibrate_streams` applied, and for whom.

    ``named``: the calibration sessions ``session.yaml`` names (``magnetometer``,
    ``gyroscope``); without a magnetometer one, the record says the field is used as logged.
    """
    record = {"session": session, "observer": observer, "calibration_sessions": dict(named)}
    record |= applied
    if not named.get("magnetometer"):
        record["magnetometer"]["note"] = (
            "session.yaml names no magnetometer calibration: the magnetometer is used as logged"
        )
    return record
