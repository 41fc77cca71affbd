"""``target.geojson`` of a field session: the estimate on a map (RFC 7946).

A FeatureCollection in WGS-84 with ``[longitude, latitude(, altitude)]`` positions. Each
feature's ``properties.role`` says what it is:

* ``estimate``: a Point per method (the joint observer set, GPS positions) with the method,
  the epoch count, the status, the observed and predicted sigmas and the 95 % ellipse;
* ``ellipse95``: the 95 % ellipse of that estimate as a Polygon (closed ring,
  counterclockwise exterior);
* ``observer``: each observer's mean GPS position as a Point;
* ``line_of_sight``: each observer's mean line of sight as a LineString from that position,
  ``LOS_LENGTH_FACTOR`` times the distance to the first estimate (``LOS_DEFAULT_M`` without
  one);
* ``truth``: the surveyed target as a Point, when the session has one.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import polars as pl

from sightline.geodesy import enu_to_geodetic, geodetic_to_enu

#: Vertices of the ellipse ring (the closing vertex repeats the first).
ELLIPSE_VERTICES = 72
#: Line of sight drawn to this multiple of the distance from the observer to the estimate.
LOS_LENGTH_FACTOR = 1.25
#: Its length (m) when there is no estimate.
LOS_DEFAULT_M = 100.0
#: Decimals of the coordinates (1e-9 deg is 0.1 mm).
COORD_DIGITS = 9

#: Metrics columns copied into an estimate's properties.
ESTIMATE_PROPERTIES = (
    "method",
    "set_id",
    "positions",
    "n_epochs",
    "n_eff_epochs",
    "est_lat_deg",
    "est_lon_deg",
    "est_alt_m",
    "sigma_lat_m",
    "sigma_lon_m",
    "pred_sigma_lat_m",
    "pred_sigma_lon_m",
    "ellipse95_a_m",
    "ellipse95_b_m",
    "ellipse95_azimuth_deg",
    "sigma_scatter_m",
    "sigma_position_bias_m",
    "sigma_heading_bias_m",
    "abs_error_m",
)


def clean_json(value: Any) -> Any:
    """A JSON value: NaN / inf as null, numpy scalars as Python numbers."""
    if isinstance(value, (float, np.floating)):
        return float(value) if np.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


def _position(lat: float, lon: float) -> list[float]:
    return [round(float(lon), COORD_DIGITS), round(float(lat), COORD_DIGITS)]


def feature(geometry: dict[str, Any], properties: Mapping[str, Any]) -> dict[str, Any]:
    props = {k: clean_json(v) for k, v in properties.items()}
    return {"type": "Feature", "geometry": geometry, "properties": props}


def ellipse_ring(
    lat_deg: float,
    lon_deg: float,
    a_m: float,
    b_m: float,
    azimuth_deg: float,
    n: int = ELLIPSE_VERTICES,
) -> list[list[float]]:
    """Closed, counterclockwise ring ``[[lon, lat], ...]`` (n + 1 positions) of an ellipse.

    Semi-axes ``a_m`` (major, along ``azimuth_deg`` clockwise from north) and ``b_m``, about
    the centre; the vertices are placed in the local ENU frame of the centre and converted to
    WGS-84.
    """
    az = np.radians(azimuth_deg)
    major = np.array([np.sin(az), np.cos(az)])  # (east, north)
    minor = np.array([-major[1], major[0]])  # major turned 90 deg counterclockwise
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    en = a_m * np.cos(t)[:, None] * major + b_m * np.sin(t)[:, None] * minor
    enu = np.column_stack([en, np.zeros(n)])
    geo = enu_to_geodetic(enu, lat_deg, lon_deg, 0.0).reshape(-1, 3)
    ring = [_position(g[0], g[1]) for g in geo]
    return [*ring, ring[0]]


def _line_of_sight(
    lat: float, lon: float, azimuth_deg: float, length_m: float
) -> list[list[float]]:
    """From an observer's position ``length_m`` along a horizontal azimuth."""
    az = np.radians(azimuth_deg)
    end = enu_to_geodetic(
        np.array([[length_m * np.sin(az), length_m * np.cos(az), 0.0]]), lat, lon, 0.0
    ).reshape(3)
    return [_position(lat, lon), _position(end[0], end[1])]


def _distance_m(lat: float, lon: float, to_lat: float, to_lon: float) -> float:
    v = geodetic_to_enu(to_lat, to_lon, 0.0, lat, lon, 0.0).reshape(3)
    return float(np.hypot(v[0], v[1]))


def _estimate_features(rows: Sequence[Mapping[str, Any]], session: str) -> list[dict[str, Any]]:
    """The estimate Point and ellipse Polygon of each metrics row (none without a position)."""
    out = []
    for r in rows:
        props = {"session": session, "role": "estimate"}
        props |= {k: r.get(k) for k in ESTIMATE_PROPERTIES}
        lat, lon = r.get("est_lat_deg"), r.get("est_lon_deg")
        if lat is None or lon is None or not np.isfinite(lat) or not np.isfinite(lon):
            continue
        props["status"] = "ok" if (r.get("n_epochs") or 0) > 0 else "no_solution"
        out.append(feature({"type": "Point", "coordinates": _position(lat, lon)}, props))
        ell = [r.get(c) for c in ("ellipse95_a_m", "ellipse95_b_m", "ellipse95_azimuth_deg")]
        if all(v is not None and np.isfinite(v) for v in ell) and ell[0] > 0 and ell[1] > 0:
            ring = ellipse_ring(lat, lon, *ell)
            props = {"session": session, "role": "ellipse95", "method": r.get("method")}
            props |= {"probability": 0.95, "a_m": ell[0], "b_m": ell[1], "azimuth_deg": ell[2]}
            out.append(feature({"type": "Polygon", "coordinates": [ring]}, props))
    return out


def target_geojson(
    session: str,
    metrics: pl.DataFrame,
    observers: pl.DataFrame,
    set_id: str,
    truth: tuple[float, float, float | None] | None,
) -> dict[str, Any]:
    """The FeatureCollection of ``target.geojson``.

    Parameters
    ----------
    session : str
        Session id (a property of every feature).
    metrics : polars.DataFrame
        ``metrics.csv`` rows (with the estimate columns of :mod:`sightline.field.estimate`).
    observers : polars.DataFrame
        ``observers.csv`` rows (``observer, mean_gps_lat_deg, mean_gps_lon_deg,
        mean_azimuth_deg, n_fixes``).
    set_id : str
        The observer set shown (the joint set); its GPS-position rows are the estimates.
    truth : (lat_deg, lon_deg, alt_m or None), optional
        The surveyed target.
    """
    rows: list[dict[str, Any]] = []
    if metrics.height and "set_id" in metrics.columns:
        sel = metrics.filter((pl.col("set_id") == set_id) & (pl.col("positions") == "gps"))
        rows = list(sel.iter_rows(named=True))
    features = _estimate_features(rows, session)
    first = next((f for f in features if f["properties"]["role"] == "estimate"), None)
    for ob in observers.iter_rows(named=True):
        lat, lon = ob.get("mean_gps_lat_deg"), ob.get("mean_gps_lon_deg")
        if lat is None or lon is None or not np.isfinite(lat) or not np.isfinite(lon):
            continue
        base = {"session": session, "observer": ob["observer"]}
        point = {"type": "Point", "coordinates": _position(lat, lon)}
        features.append(feature(point, base | {"role": "observer", "n_fixes": ob.get("n_fixes")}))
        az = ob.get("mean_azimuth_deg")
        if az is None or not np.isfinite(az):
            continue
        length = LOS_DEFAULT_M
        if first is not None:
            e_lon, e_lat = first["geometry"]["coordinates"]
            length = LOS_LENGTH_FACTOR * max(_distance_m(lat, lon, e_lat, e_lon), 1.0)
        line = {"type": "LineString", "coordinates": _line_of_sight(lat, lon, az, length)}
        props = base | {"role": "line_of_sight", "mean_azimuth_deg": az, "length_m": length}
        features.append(feature(line, props))
    if truth is not None:
        point = {"type": "Point", "coordinates": _position(truth[0], truth[1])}
        props = {"session": session, "role": "truth", "alt_m": truth[2]}
        features.append(feature(point, props))
    return {"type": "FeatureCollection", "features": features}
