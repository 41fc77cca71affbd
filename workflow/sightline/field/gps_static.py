"""GPS characterisation on a surveyed point (the report's Figures 6-2 and 6-3).

The phone lies on a marker of known position; the spread of its fixes is the GPS precision
(standard deviation north and east, metres) and the offset of their mean from the marker its
bias (distance and compass direction).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import polars as pl

from sightline import uncertainty as unc
from sightline.field.metrics import cep_column, ellipse_from_cov
from sightline.geodesy import enu_to_azel, enu_to_geodetic, geodetic_to_enu, haversine_m

COMPASS_8 = ("north", "northeast", "east", "southeast", "south", "southwest", "west", "northwest")


def compass_direction(azimuth_deg: float) -> str:
    """Eight-point compass name of an azimuth (deg clockwise from north)."""
    if not np.isfinite(azimuth_deg):
        return ""
    return COMPASS_8[int(np.floor(((azimuth_deg % 360.0) + 22.5) / 45.0)) % 8]


def static_fix_enu(gps: pl.DataFrame, truth_lat: float, truth_lon: float) -> np.ndarray:
    """ENU (N, 3) of the fixes about the marker (the marker at the fixes' mean altitude)."""
    alt = gps["alt_m"].fill_null(np.nan).to_numpy().astype(float)
    alt0 = float(np.nanmean(alt)) if np.isfinite(alt).any() else 0.0
    alt = np.where(np.isfinite(alt), alt, alt0)
    return geodetic_to_enu(
        gps["lat_deg"].to_numpy(), gps["lon_deg"].to_numpy(), alt, truth_lat, truth_lon, alt0
    ).reshape(-1, 3)


def gps_static_stats(
    gps: pl.DataFrame, truth_lat: float, truth_lon: float, cep_levels: Sequence[float]
) -> dict[str, Any]:
    """Precision and bias of GPS fixes taken on a surveyed marker.

    Parameters
    ----------
    gps : polars.DataFrame
        Validated GPS (``lat_deg, lon_deg, alt_m, accuracy_m``).
    truth_lat, truth_lon : float
        The marker, degrees.
    cep_levels : sequence of float
        Probabilities of the empirical CEP about the marker.

    Returns
    -------
    dict
        ``n_fixes, duration_s, sigma_lat_m, sigma_lon_m, mean_lat_deg, mean_lon_deg,
        mean_offset_m`` (Haversine, mean fix to marker), ``offset_e_m, offset_n_m,
        offset_azimuth_deg, direction`` (8-point compass), ``mean_accuracy_m``, CEP columns,
        and the 1-sigma ellipse of the fixes.
    """
    fixes = gps.filter(pl.col("lat_deg").is_not_null() & pl.col("lon_deg").is_not_null())
    nan = float("nan")
    out: dict[str, Any] = {"n_fixes": fixes.height}
    if fixes.height == 0:
        return out | {"direction": ""}
    enu = static_fix_enu(fixes, truth_lat, truth_lon)
    m = enu.mean(axis=0)
    alt = fixes["alt_m"].fill_null(np.nan).to_numpy().astype(float)
    alt0 = float(np.nanmean(alt)) if np.isfinite(alt).any() else 0.0
    mean_geo = enu_to_geodetic(m[None], truth_lat, truth_lon, alt0)[0]
    off_az, _ = enu_to_azel(np.array([m[0], m[1], 0.0]))
    t = fixes["t_s"].to_numpy()
    cov = np.cov(enu[:, :2].T) if fixes.height >= 3 else np.full((2, 2), nan)
    a, b, ell_az = ellipse_from_cov(cov)
    acc = (
        fixes["accuracy_m"].cast(pl.Float64).fill_null(np.nan).to_numpy()
        if "accuracy_m" in fixes.columns
        else np.array([nan])
    )
    out |= {
        "duration_s": float(t.max() - t.min()),
        "sigma_lat_m": float(np.std(enu[:, 1], ddof=1)) if fixes.height > 1 else nan,
        "sigma_lon_m": float(np.std(enu[:, 0], ddof=1)) if fixes.height > 1 else nan,
        "mean_lat_deg": float(mean_geo[0]),
        "mean_lon_deg": float(mean_geo[1]),
        "mean_offset_m": float(haversine_m(mean_geo[0], mean_geo[1], truth_lat, truth_lon)),
        "offset_e_m": float(m[0]),
        "offset_n_m": float(m[1]),
        "offset_azimuth_deg": float(off_az),
        "direction": compass_direction(float(off_az)),
        "mean_accuracy_m": float(np.nanmean(acc)) if np.isfinite(acc).any() else nan,
        "ellipse_a_m": a,
        "ellipse_b_m": b,
        "ellipse_azimuth_deg": ell_az,
    }
    r = np.hypot(enu[:, 0], enu[:, 1])
    for level in cep_levels:
        out[cep_column(level)] = float(unc.cep(r, level))
    return out


def gps_static_row(
    session: str, stats: Mapping[str, Any], paper: Mapping[str, Any] | None
) -> dict[str, Any]:
    """The row of ``gps_static.csv``: the session, its statistics and the report's values."""
    paper = paper or {}
    row = {"session": session, **stats}
    return row | {
        "paper_sigma_lat_m": paper.get("sigma_lat_m"),
        "paper_sigma_lon_m": paper.get("sigma_lon_m"),
        "paper_mean_offset_m": paper.get("mean_offset_m"),
        "paper_direction": paper.get("direction"),
    }


def fixes_en(gps: pl.DataFrame, truth_lat: float, truth_lon: float) -> np.ndarray:
    """East / north (N, 2), m, about the marker of the fixes with a latitude
    (``static_fix_enu``)."""
    fixes = gps.filter(pl.col("lat_deg").is_not_null())
    if fixes.height == 0:
        return np.zeros((0, 2))
    return static_fix_enu(fixes, truth_lat, truth_lon)[:, :2]


def figure_title(session: str, stats: Mapping[str, Any]) -> str:
    """The figure's title: the session, its sigmas north / east and the mean offset."""
    nan = float("nan")
    return (
        f"{session}: sigma {stats.get('sigma_lat_m', nan):.3f} m lat, "
        f"{stats.get('sigma_lon_m', nan):.3f} m lon; mean "
        f"{stats.get('mean_offset_m', nan):.1f} m {stats.get('direction', '')}"
    )
