"""GPS outliers: fixes far from the others, or implying a move faster than the observer can.

Two checks on the finite fixes of one GPS stream (after the range checks), in local ENU
(metres) about the median fix:

1. **distance** (``gps_outlier_distance``): the robust centre is the median east and north;
   the robust spread is ``hypot(s_e, s_n)`` with ``s = 1.4826 MAD`` per axis (the standard
   deviation of Gaussian jitter, insensitive to a few wild fixes). A fix farther from the
   centre than ``max(gps_outlier_spread_k * spread, gps_outlier_floor_m)`` is an outlier. The
   floor keeps every fix of a log whose fixes agree to a few metres (spread near 0).
2. **speed** (``gps_outlier_speed``): from the kept fix nearest the centre, forward and
   backward in time, each fix is compared with the previous *accepted* one: it is an outlier
   when the step is longer than ``gps_max_speed_mps * dt`` plus a jitter allowance of
   ``gps_jitter_factor * sqrt(a_prev^2 + a^2)``, ``a`` being each fix's accuracy radius
   (``gps_default_accuracy_m`` when the fix reports none: Sensor Fusion logs never do). The
   allowance is what keeps the independent 1 Hz jitter of a static phone (a few metres per
   axis) from reading as motion. Starting from the central fix, a wild first fix cannot make
   every later fix look like a jump.

Rows whose latitude or longitude is NaN are left alone (NaN rows are kept and counted by the
NaN check). Rejected fixes are dropped from ``validated/gps.parquet``, so no later stage
(session origin, pose, GPS spread) sees them.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import polars as pl
from numpy.typing import NDArray

from sightline.geodesy import geodetic_to_enu
from sightline.settings.validation import Validation

#: MAD -> standard deviation of a Gaussian.
MAD_TO_SIGMA = 1.4826
DISTANCE = "gps_outlier_distance"
SPEED = "gps_outlier_speed"


def _local_en(lat: NDArray[np.float64], lon: NDArray[np.float64]) -> NDArray[np.float64]:
    """East, north (m), shape (N, 2), about the median fix (height ignored)."""
    zero = np.zeros_like(lat)
    enu = geodetic_to_enu(lat, lon, zero, float(np.median(lat)), float(np.median(lon)), 0.0)
    return enu.reshape(-1, 3)[:, :2]


def robust_bound(en_m: NDArray[np.float64], k: float, floor_m: float) -> dict[str, Any]:
    """Robust centre, spread and the distance bound of fixes in local ENU.

    Parameters
    ----------
    en_m : ndarray, shape (N, 2)
        East, north of the fixes, m (N >= 1).
    k : float
        Robust spreads a fix may lie from the centre.
    floor_m : float
        Smallest bound, m.

    Returns
    -------
    dict
        ``centre_m`` (east, north, m), ``spread_m`` (hypot of the per-axis 1.4826 MAD, m),
        ``bound_m`` (max(k spread, floor), m) and ``distance_m`` (ndarray (N,), each fix's
        distance from the centre, m).
    """
    centre = np.median(en_m, axis=0)
    sigma = MAD_TO_SIGMA * np.median(np.abs(en_m - centre), axis=0)
    spread = float(np.hypot(*sigma))
    return {
        "centre_m": centre,
        "spread_m": spread,
        "bound_m": max(k * spread, floor_m),
        "distance_m": np.hypot(*(en_m - centre).T),
    }


def speed_outliers(
    t_s: NDArray[np.float64],
    en_m: NDArray[np.float64],
    accuracy_m: NDArray[np.float64],
    max_speed_mps: float,
    jitter_factor: float,
    start: int,
) -> NDArray[np.bool_]:
    """Fixes implying a move faster than ``max_speed_mps`` from the previous accepted fix.

    Parameters
    ----------
    t_s : ndarray, shape (N,)
        Fix times, s, non-decreasing.
    en_m : ndarray, shape (N, 2)
        East, north, m.
    accuracy_m : ndarray, shape (N,)
        Accuracy radius of each fix, m (finite, > 0).
    max_speed_mps : float
        Fastest credible speed, m/s.
    jitter_factor : float
        Allowance per step: this times ``sqrt(a_prev^2 + a^2)``, m.
    start : int
        Index of the trusted fix the walk starts from (forward, then backward in time).

    Returns
    -------
    ndarray of bool, shape (N,)
        True for an outlier (``start`` never is).
    """
    out = np.zeros(t_s.size, dtype=bool)
    for order in (range(start + 1, t_s.size), range(start - 1, -1, -1)):
        prev = start
        for i in order:
            step = float(np.hypot(*(en_m[i] - en_m[prev])))
            allow = max_speed_mps * abs(t_s[i] - t_s[prev]) + jitter_factor * float(
                np.hypot(accuracy_m[i], accuracy_m[prev])
            )
            if step > allow:
                out[i] = True
            else:
                prev = i
    return out


def gps_outliers(
    gps: pl.DataFrame, unit_s: float, limits: Validation
) -> tuple[dict[str, pl.Series], dict[str, Any]]:
    """The outlier fixes of one GPS stream and what the checks found.

    Parameters
    ----------
    gps : DataFrame
        Canonical GPS rows (``t_raw``, ``lat_deg``, ``lon_deg``, ``accuracy_m``), sorted by
        ``t_raw``, range checks passed.
    unit_s : float
        Seconds per ``t_raw`` unit.
    limits : Validation
        The ``validation`` section (``reject_gps_outliers``, ``gps_outlier_spread_k``,
        ``gps_outlier_floor_m``, ``gps_max_speed_mps``, ``gps_jitter_factor``,
        ``gps_default_accuracy_m``), the session kind's overrides applied.

    Returns
    -------
    masks : dict reason -> ndarray of bool, shape (``gps.height``,)
        The rows to reject for ``gps_outlier_distance`` and ``gps_outlier_speed`` (disjoint).
    stats : dict
        ``enabled``, the bound (``spread_m``, ``bound_m``), the speed limits and the counts
        per reason; JSON-able.
    """
    n = gps.height
    masks = {DISTANCE: np.zeros(n, dtype=bool), SPEED: np.zeros(n, dtype=bool)}
    stats: dict[str, Any] = {
        "enabled": bool(limits.reject_gps_outliers),
        "spread_k": limits.gps_outlier_spread_k,
        "floor_m": limits.gps_outlier_floor_m,
        "max_speed_mps": limits.gps_max_speed_mps,
        "jitter_factor": limits.gps_jitter_factor,
        "default_accuracy_m": limits.gps_default_accuracy_m,
        "spread_m": None,
        "bound_m": None,
    }
    lat = gps["lat_deg"].to_numpy().astype(float)
    lon = gps["lon_deg"].to_numpy().astype(float)
    idx = np.flatnonzero(np.isfinite(lat) & np.isfinite(lon))
    if limits.reject_gps_outliers and idx.size:
        en = _local_en(lat[idx], lon[idx])
        b = robust_bound(en, limits.gps_outlier_spread_k, limits.gps_outlier_floor_m)
        stats.update(spread_m=b["spread_m"], bound_m=b["bound_m"])
        far = b["distance_m"] > b["bound_m"]
        masks[DISTANCE][idx[far]] = True
        kept = np.flatnonzero(~far)
    if limits.reject_gps_outliers and idx.size and kept.size:
        acc = gps["accuracy_m"].fill_null(np.nan).to_numpy().astype(float)[idx[kept]]
        acc = np.where(np.isfinite(acc) & (acc > 0), acc, limits.gps_default_accuracy_m)
        t = gps["t_raw"].to_numpy().astype(float)[idx[kept]] * unit_s
        fast = speed_outliers(
            t,
            en[kept],
            acc,
            limits.gps_max_speed_mps,
            limits.gps_jitter_factor,
            int(np.argmin(b["distance_m"][kept])),
        )
        masks[SPEED][idx[kept[fast]]] = True
    stats.update({r: int(m.sum()) for r, m in masks.items()})
    return masks, stats


def outlier_warnings(stats: dict[str, Any]) -> list[str]:
    """One warning naming the rejected GPS outliers and the bounds used ([] when none)."""
    dist, fast = stats.get(DISTANCE, 0), stats.get(SPEED, 0)
    if not dist + fast:
        return []
    return [
        f"GPS: {dist + fast} outlier fix(es) dropped: {dist} farther than {stats['bound_m']:.1f} m "
        f"from the median fix ({DISTANCE}; robust spread {stats['spread_m']:.1f} m), {fast} "
        f"implying more than {stats['max_speed_mps']:g} m/s plus the jitter allowance ({SPEED})"
    ]
