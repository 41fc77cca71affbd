"""Error metrics of a field test: the report's Figure 6-7 rows and more.

Per solution group (observer set x method x observer positions) the statistics of the included
intersections; per observer the statistics of its GPS fixes and pointing. The report's
quantities, in its words:

* mean latitude/longitude of the intersections;
* standard deviation of the intersections, latitude and longitude, in metres (north and east
  in the local ENU frame, sample standard deviation);
* standard deviation of each observer's GPS (m);
* mean observer GPS location distance to the truth versus the surveyed (tape-measure)
  distance;
* the Haversine distance from the mean intersection to the truth (``abs_error_m``);
* each observer's angle error using its mean GPS location: the mean pointing azimuth minus the
  bearing from the mean GPS location to the truth.

Added: CEP at configured levels (empirical, radial distance of each solution to the truth, or to
the mean when there is no truth), RMS error, the first-order predicted standard deviations
(root-mean of the covariance diagonals) beside the observed ones, the observed error ellipse,
the mean intersection angle, and the same statistics with the surveyed observer positions.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import polars as pl
from numpy.typing import NDArray

from sightline import uncertainty as unc
from sightline.geodesy import (
    enu_to_azel,
    enu_to_geodetic,
    geodetic_to_enu,
    haversine_m,
    surveyed_position_enu,
    wrap_deg,
)

#: Probability of the 1-sigma ellipse of a 2-D Gaussian (semi-axes = sqrt of eigenvalues).
ONE_SIGMA_2D = 1.0 - float(np.exp(-0.5))


def cep_column(level: float) -> str:
    """Column name of the CEP at ``level`` (0.5 -> ``cep50_m``, 0.95 -> ``cep95_m``)."""
    return f"cep{level * 100:g}_m".replace(".", "p")


def circular_mean_deg(angles_deg: NDArray[np.float64]) -> float:
    """Circular mean of angles (degrees), in [0, 360); NaN for no angles."""
    a = np.radians(np.asarray(angles_deg, float))
    a = a[np.isfinite(a)]
    if a.size == 0:
        return float("nan")
    return float(np.degrees(np.arctan2(np.sin(a).mean(), np.cos(a).mean())) % 360.0)


def circular_std_deg(angles_deg: NDArray[np.float64]) -> float:
    """Sample standard deviation (deg) of angles about their circular mean (small spreads)."""
    a = np.asarray(angles_deg, float)
    a = a[np.isfinite(a)]
    if a.size < 2:
        return float("nan")
    return float(np.std(wrap_deg(a - circular_mean_deg(a)), ddof=1))


def _std(x: NDArray) -> float:
    return float(np.std(x, ddof=1)) if len(x) >= 2 else float("nan")


def ellipse_from_cov(
    cov_en: NDArray[np.float64], prob: float = ONE_SIGMA_2D
) -> tuple[float, float, float]:
    """Semi-axes (m) and major-axis azimuth (deg from north, [0, 180)) of a covariance's
    ellipse holding ``prob`` (1 sigma by default).

    ``cov_en`` is 2x2 in (east, north) order; NaN when it is not finite.
    """
    c = np.asarray(cov_en, float)
    if not np.all(np.isfinite(c)):
        return float("nan"), float("nan"), float("nan")
    a, b, az = unc.error_ellipse(c, prob=prob)
    return float(a), float(b), float(az)


def _mean_position(
    e: NDArray, n: NDArray, u: NDArray, origin: tuple[float, float, float]
) -> tuple[NDArray[np.float64], dict[str, float]]:
    """Mean ENU (3,) m of included solutions and its WGS-84 position and spreads.

    ``e, n, u`` (E,) m; the up mean is NaN when no solution has an altitude (2-D method).
    Returns the mean and ``mean_lat_deg, mean_lon_deg, mean_alt_m, sigma_lat_m,
    sigma_lon_m, sigma_alt_m``.
    """
    nan = float("nan")
    if len(e) == 0:
        mean_enu = np.full(3, nan)
    else:
        mean_enu = np.array([e.mean(), n.mean(), np.nanmean(u) if np.isfinite(u).any() else nan])
    geo = enu_to_geodetic(np.nan_to_num(mean_enu, nan=0.0)[None], *origin)[0]
    has_alt = bool(np.isfinite(mean_enu[2]))
    return mean_enu, {
        "mean_lat_deg": float(geo[0]) if len(e) else nan,
        "mean_lon_deg": float(geo[1]) if len(e) else nan,
        "mean_alt_m": float(geo[2]) if has_alt else nan,
        "sigma_lat_m": _std(n),
        "sigma_lon_m": _std(e),
        "sigma_alt_m": _std(u) if has_alt else nan,
    }


def _observed_ellipse(e: NDArray, n: NDArray) -> dict[str, float]:
    """Observed 1-sigma ellipse and east-north correlation of (E,) solutions (E >= 3)."""
    nan = float("nan")
    enough = len(e) >= 3
    cov = np.cov(np.vstack([e, n])) if enough else np.full((2, 2), nan)
    a, b, az = ellipse_from_cov(cov)
    corr = (
        float(cov[0, 1] / np.sqrt(cov[0, 0] * cov[1, 1]))
        if enough and cov[0, 0] > 0 and cov[1, 1] > 0
        else nan
    )
    return {"ellipse_a_m": a, "ellipse_b_m": b, "ellipse_azimuth_deg": az, "corr_lat_lon": corr}


def _errors(
    e: NDArray,
    n: NDArray,
    mean_enu: NDArray[np.float64],
    mean_geo: Mapping[str, float],
    origin: tuple[float, float, float],
    truth: tuple[float, float, float | None] | None,
) -> tuple[dict[str, Any], NDArray[np.float64]]:
    """Error of the mean to the truth and each solution's radial distance (E,) m for the CEP.

    Without a truth (or without solutions) the errors are NaN and the distances are about the
    mean.
    """
    nan = float("nan")
    if truth is None or len(e) == 0:
        r = np.hypot(e - mean_enu[0], n - mean_enu[1]) if len(e) else np.array([])
        out = {"abs_error_m": nan, "error_e_m": nan, "error_n_m": nan, "error_u_m": nan}
        return out | {"rms_error_m": nan, "cep_about": "mean"}, r
    t_alt = truth[2] if truth[2] is not None else origin[2]
    t_enu = geodetic_to_enu(truth[0], truth[1], t_alt, *origin).reshape(3)
    has_alt = bool(np.isfinite(mean_enu[2]))
    r = np.hypot(e - t_enu[0], n - t_enu[1])
    out = {
        "abs_error_m": float(
            haversine_m(mean_geo["mean_lat_deg"], mean_geo["mean_lon_deg"], *truth[:2])
        ),
        "error_e_m": float(mean_enu[0] - t_enu[0]),
        "error_n_m": float(mean_enu[1] - t_enu[1]),
        "error_u_m": float(mean_enu[2] - t_enu[2]) if has_alt and truth[2] is not None else nan,
        "rms_error_m": float(np.sqrt(np.mean(r**2))),
        "cep_about": "truth",
    }
    return out, r


def _predicted_sigmas(inc: pl.DataFrame) -> dict[str, float]:
    """First-order sigmas north / east, m: root-mean of the finite covariance diagonals."""
    nan = float("nan")
    pred_nn = inc["cov_nn_m2"].to_numpy()
    pred_ee = inc["cov_ee_m2"].to_numpy()
    ok = np.isfinite(pred_nn) & np.isfinite(pred_ee)
    return {
        "pred_sigma_lat_m": float(np.sqrt(pred_nn[ok].mean())) if ok.any() else nan,
        "pred_sigma_lon_m": float(np.sqrt(pred_ee[ok].mean())) if ok.any() else nan,
    }


def solution_stats(
    group: pl.DataFrame,
    origin: tuple[float, float, float],
    truth: tuple[float, float, float | None] | None,
    cep_levels: Sequence[float],
) -> dict[str, Any]:
    """Statistics of one group of intersections (one set, method and position source).

    Parameters
    ----------
    group : polars.DataFrame
        Rows of ``intersections.parquet`` of one group (all epochs, included or not).
    origin : (lat_deg, lon_deg, alt_m)
        The ENU origin of the solutions.
    truth : (lat_deg, lon_deg, alt_m or None), optional
        The surveyed target; without it the error columns are NaN and CEP is about the mean.
    cep_levels : sequence of float
        CEP probabilities, e.g. (0.5, 0.95).

    Returns
    -------
    dict
        One metrics row (see module docstring).
    """
    inc = group.filter(pl.col("included"))
    nan = float("nan")
    out: dict[str, Any] = {
        "n_solutions": group.height,
        "n_epochs": inc.height,
        "n_behind_observer": int(group["behind_observer"].sum()),
        "n_near_parallel": int(group["near_parallel"].sum()),
        "n_degenerate": int((~group["finite"]).sum()),
    }
    e, n, u = (inc[c].to_numpy() for c in ("e_m", "n_m", "u_m"))
    mean_enu, mean_geo = _mean_position(e, n, u, origin)
    out |= mean_geo | _observed_ellipse(e, n)
    errors, r = _errors(e, n, mean_enu, mean_geo, origin, truth)
    out |= errors
    for level in cep_levels:
        out[cep_column(level)] = float(unc.cep(r, level)) if len(r) else nan
    out |= _predicted_sigmas(inc)
    out["angle_deg"] = float(np.mean(inc["angle_deg"].to_numpy())) if inc.height else nan
    out["dt_max_s"] = float(inc["dt_max_s"].max()) if inc.height else nan
    return out


def bearing_deg(
    from_lat: float, from_lon: float, from_alt: float, to_lat: float, to_lon: float
) -> float:
    """Azimuth (deg, clockwise from true north) of the target seen from a point (local ENU)."""
    v = geodetic_to_enu(to_lat, to_lon, from_alt, from_lat, from_lon, from_alt).reshape(3)
    az, _ = enu_to_azel(v)
    return float(az)


def _gps_stats(
    fixes: pl.DataFrame, origin: tuple[float, float, float]
) -> tuple[dict[str, float], NDArray[np.float64] | None]:
    """Spread (m) and mean position of an observer's fixes, and the mean (lat, lon, alt).

    A missing altitude is the origin's; without fixes the values are NaN and the mean None.
    """
    nan = float("nan")
    if fixes.height == 0:
        out = {k: nan for k in ("gps_sigma_lat_m", "gps_sigma_lon_m")}
        return out | {"mean_gps_lat_deg": nan, "mean_gps_lon_deg": nan}, None
    alt = fixes["alt_m"].fill_null(np.nan).to_numpy().astype(float)
    alt = np.where(np.isfinite(alt), alt, origin[2])
    enu = geodetic_to_enu(
        fixes["lat_deg"].to_numpy(), fixes["lon_deg"].to_numpy(), alt, *origin
    ).reshape(-1, 3)
    mean_geo = enu_to_geodetic(enu.mean(axis=0)[None], *origin)[0]
    out = {
        "gps_sigma_lat_m": _std(enu[:, 1]),
        "gps_sigma_lon_m": _std(enu[:, 0]),
        "mean_gps_lat_deg": float(mean_geo[0]),
        "mean_gps_lon_deg": float(mean_geo[1]),
    }
    return out, mean_geo


def _pointing_stats(pose: pl.DataFrame) -> dict[str, float]:
    """Mean azimuth / elevation of the used pose epochs and the azimuth spread, deg.

    ``sigma_azimuth_obs_deg`` is the observed (circular) spread, ``sigma_azimuth_pred_deg``
    the root-mean of the fusion's own sigmas.
    """
    nan = float("nan")
    az = pose["azimuth_deg"].to_numpy() if pose.height else np.array([])
    return {
        "mean_azimuth_deg": circular_mean_deg(az),
        "mean_elevation_deg": float(pose["elevation_deg"].mean()) if pose.height else nan,
        "sigma_azimuth_obs_deg": circular_std_deg(az),
        "sigma_azimuth_pred_deg": (
            float(np.sqrt(np.mean(pose["sigma_azimuth_deg"].to_numpy() ** 2)))
            if pose.height
            else nan
        ),
    }


def _gps_offset_from_surveyed(
    mean_geo: NDArray[np.float64],
    origin: tuple[float, float, float],
    truth: tuple[float, float, float | None],
    surveyed: Mapping[str, float],
) -> dict[str, float]:
    """East / north offset (m) of the mean GPS position from the tape-measure position."""
    t_enu = geodetic_to_enu(truth[0], truth[1], origin[2], *origin).reshape(3)
    s_en = t_enu[:2] + surveyed_position_enu(surveyed["distance_m"], surveyed["bearing_deg"])
    g = geodetic_to_enu(mean_geo[0], mean_geo[1], origin[2], *origin).reshape(3)
    return {"gps_offset_e_m": float(g[0] - s_en[0]), "gps_offset_n_m": float(g[1] - s_en[1])}


def observer_stats(
    fixes: pl.DataFrame,
    pose: pl.DataFrame,
    origin: tuple[float, float, float],
    truth: tuple[float, float, float | None] | None,
    surveyed: Mapping[str, float] | None,
) -> dict[str, Any]:
    """Statistics of one observer: its GPS fixes and its pointing.

    Parameters
    ----------
    fixes : polars.DataFrame
        The observer's validated GPS fixes inside the analysis window (``lat_deg, lon_deg,
        alt_m``).
    pose : polars.DataFrame
        The observer's pose epochs that took part in the intersections (``azimuth_deg,
        elevation_deg, sigma_azimuth_deg``).
    origin : (lat_deg, lon_deg, alt_m)
        Session ENU origin.
    truth : (lat_deg, lon_deg, alt_m or None), optional
        The target.
    surveyed : mapping, optional
        ``distance_m`` and ``bearing_deg`` (observer -> target, true north) from the tape.

    Returns
    -------
    dict
        ``n_fixes, gps_sigma_lat_m, gps_sigma_lon_m, mean_gps_lat_deg, mean_gps_lon_deg,
        mean_azimuth_deg, mean_elevation_deg, sigma_azimuth_obs_deg, sigma_azimuth_pred_deg,
        surveyed_dist_m, surveyed_bearing_deg, gps_dist_m, bearing_gps_deg,
        angle_error_gps_deg, angle_error_surveyed_deg, gps_offset_e_m, gps_offset_n_m``.
    """
    nan = float("nan")
    gps, mean_geo = _gps_stats(fixes, origin)
    out: dict[str, Any] = {"n_fixes": fixes.height, **gps, **_pointing_stats(pose)}
    out["surveyed_dist_m"] = float(surveyed["distance_m"]) if surveyed else nan
    out["surveyed_bearing_deg"] = float(surveyed["bearing_deg"]) % 360.0 if surveyed else nan
    if truth is not None and mean_geo is not None:
        out["gps_dist_m"] = float(haversine_m(mean_geo[0], mean_geo[1], truth[0], truth[1]))
        out["bearing_gps_deg"] = bearing_deg(
            mean_geo[0], mean_geo[1], mean_geo[2], truth[0], truth[1]
        )
    else:
        out["gps_dist_m"] = nan
        out["bearing_gps_deg"] = nan
    out["angle_error_gps_deg"] = float(wrap_deg(out["mean_azimuth_deg"] - out["bearing_gps_deg"]))
    out["angle_error_surveyed_deg"] = float(
        wrap_deg(out["mean_azimuth_deg"] - out["surveyed_bearing_deg"])
    )
    if truth is not None and surveyed and mean_geo is not None:
        out |= _gps_offset_from_surveyed(mean_geo, origin, truth, surveyed)
    else:
        out |= {"gps_offset_e_m": nan, "gps_offset_n_m": nan}
    return out
