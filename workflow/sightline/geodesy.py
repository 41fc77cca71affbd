"""Geodesy and direction conventions, defined once for the whole package.

Conventions (the README states them too):

* local frame: ENU (east, north, up) in metres about a stated geodetic origin, WGS-84;
* azimuth: degrees clockwise from true north (0 = north, 90 = east);
* elevation: degrees above the local horizontal (positive up);
* angles are degrees at interfaces and radians inside computations.
"""

from __future__ import annotations

import numpy as np
import pymap3d
from geographiclib.geodesic import Geodesic
from numpy.typing import ArrayLike, NDArray

#: Mean Earth radius (IUGG R1), m, used by the haversine distance.
EARTH_MEAN_RADIUS_M = 6_371_008.8


def geodetic_to_enu(
    lat_deg: ArrayLike,
    lon_deg: ArrayLike,
    alt_m: ArrayLike,
    lat0_deg: float,
    lon0_deg: float,
    alt0_m: float,
) -> NDArray[np.float64]:
    """WGS-84 geodetic coordinates to local ENU about an origin.

    Parameters
    ----------
    lat_deg, lon_deg, alt_m : array_like, shape (N,) or scalar
        Points; degrees and metres above the ellipsoid.
    lat0_deg, lon0_deg, alt0_m : float
        Origin of the ENU frame.

    Returns
    -------
    ndarray, shape (N, 3)
        East, north, up in metres.
    """
    e, n, u = pymap3d.geodetic2enu(
        np.asarray(lat_deg, float),
        np.asarray(lon_deg, float),
        np.asarray(alt_m, float),
        lat0_deg,
        lon0_deg,
        alt0_m,
    )
    return np.stack(np.broadcast_arrays(e, n, u), axis=-1).astype(np.float64)


def enu_to_geodetic(
    enu_m: ArrayLike, lat0_deg: float, lon0_deg: float, alt0_m: float
) -> NDArray[np.float64]:
    """Local ENU (shape (N, 3), metres) back to WGS-84; returns (N, 3) lat_deg, lon_deg, alt_m."""
    enu = np.asarray(enu_m, float)
    lat, lon, alt = pymap3d.enu2geodetic(
        enu[..., 0], enu[..., 1], enu[..., 2], lat0_deg, lon0_deg, alt0_m
    )
    return np.stack(np.broadcast_arrays(lat, lon, alt), axis=-1).astype(np.float64)


def haversine_m(
    lat1_deg: ArrayLike,
    lon1_deg: ArrayLike,
    lat2_deg: ArrayLike,
    lon2_deg: ArrayLike,
    radius_m: float = EARTH_MEAN_RADIUS_M,
) -> NDArray[np.float64]:
    """Great-circle (haversine) distance on a sphere of radius ``radius_m``; metres."""
    p1, l1, p2, l2 = (
        np.radians(np.asarray(a, float)) for a in (lat1_deg, lon1_deg, lat2_deg, lon2_deg)
    )
    a = np.sin((p2 - p1) / 2) ** 2 + np.cos(p1) * np.cos(p2) * np.sin((l2 - l1) / 2) ** 2
    return 2 * radius_m * np.arcsin(np.sqrt(np.clip(a, 0.0, 1.0)))


def geodesic_m(
    lat1_deg: ArrayLike, lon1_deg: ArrayLike, lat2_deg: ArrayLike, lon2_deg: ArrayLike
) -> NDArray[np.float64]:
    """Ellipsoidal (WGS-84, Karney's algorithm via geographiclib) ground distance; metres."""
    arrays = np.broadcast_arrays(
        *(np.asarray(a, float) for a in (lat1_deg, lon1_deg, lat2_deg, lon2_deg))
    )
    flat = [a.ravel() for a in arrays]
    out = np.array(
        [
            Geodesic.WGS84.Inverse(a, b, c, d, Geodesic.DISTANCE)["s12"]
            for a, b, c, d in zip(*flat, strict=True)
        ],
        dtype=np.float64,
    )
    return out.reshape(arrays[0].shape)


def azel_to_enu(az_deg: ArrayLike, el_deg: ArrayLike) -> NDArray[np.float64]:
    """Unit line-of-sight vectors from azimuth/elevation.

    Parameters
    ----------
    az_deg : array_like, shape (...)
        Azimuth, degrees clockwise from true north.
    el_deg : array_like, shape (...)
        Elevation, degrees, positive up.

    Returns
    -------
    ndarray, shape (..., 3)
        ENU unit vectors ``(cos el sin az, cos el cos az, sin el)``.
    """
    az = np.radians(np.asarray(az_deg, float))
    el = np.radians(np.asarray(el_deg, float))
    az, el = np.broadcast_arrays(az, el)
    return np.stack([np.cos(el) * np.sin(az), np.cos(el) * np.cos(az), np.sin(el)], axis=-1)


def enu_to_azel(v: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Azimuth (deg, clockwise from north, in [0, 360)) and elevation (deg) of ENU vectors.

    ``v`` has shape (..., 3); both outputs have shape (...).
    """
    v = np.asarray(v, float)
    az = np.degrees(np.arctan2(v[..., 0], v[..., 1])) % 360.0
    el = np.degrees(np.arctan2(v[..., 2], np.hypot(v[..., 0], v[..., 1])))
    return az, el


def wrap_deg(angle_deg: ArrayLike) -> NDArray[np.float64]:
    """Wrap angles to (-180, 180] degrees."""
    a = np.asarray(angle_deg, float)
    return 180.0 - (180.0 - a) % 360.0


def azimuth_to_theta_deg(az_deg: ArrayLike) -> NDArray[np.float64]:
    """Compass azimuth (clockwise from north / +y) to the report's 2-D angle (CCW from +x)."""
    return 90.0 - np.asarray(az_deg, float)


def surveyed_position_enu(distance_m: ArrayLike, bearing_deg: ArrayLike) -> NDArray[np.float64]:
    """Horizontal ENU position (shape (..., 2)) of an observer relative to its target.

    The observer stands ``distance_m`` from the target and looks along ``bearing_deg``
    (clockwise from true north) toward it, so it stands opposite that bearing.
    """
    b = np.radians(np.asarray(bearing_deg, float))
    d = np.asarray(distance_m, float)
    return np.stack([-d * np.sin(b), -d * np.cos(b)], axis=-1)
