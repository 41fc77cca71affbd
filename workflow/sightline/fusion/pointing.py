"""Pointing direction of an observer's phone: azimuth / elevation with standard deviations.

The pointing axis is a device-frame unit vector (``session.yaml`` ``pointing_axis``; the back
camera is ``[0, 0, -1]``). With the device -> ENU quaternion ``q`` (true north) the pointing
direction is ``d = R(q) p``; azimuth is clockwise from true north, elevation positive up.
Their standard deviations follow to first order from the attitude-error covariance ``Sigma``
(ENU, rad^2, ``q_true = exp(dtheta) q``): ``d_true = d + dtheta x d = d - [d x] dtheta``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from sightline.errors import SightlineError
from sightline.quaternion import rotate

F64 = NDArray[np.float64]


def pointing_angles(q: ArrayLike, cov: ArrayLike, axis: ArrayLike) -> tuple[F64, F64, F64, F64]:
    """Azimuth, elevation and their standard deviations (degrees) of ``axis`` under ``q``.

    Parameters
    ----------
    q : array (N, 4)
        Device -> ENU quaternions.
    cov : array (N, 3, 3)
        Attitude-error covariance, ENU, rad^2.
    axis : array (3,)
        Device-frame pointing axis (normalised here).

    Returns
    -------
    azimuth_deg, elevation_deg, sigma_azimuth_deg, sigma_elevation_deg : ndarray (N,)
    """
    p = np.asarray(axis, float)
    norm = np.linalg.norm(p)
    if not norm > 0:
        raise SightlineError(f"pointing_axis {p.tolist()}: must be a non-zero vector")
    q = np.asarray(q, float)
    d = rotate(q, np.broadcast_to(p / norm, q.shape[:-1] + (3,)))
    e, n, u = d[..., 0], d[..., 1], d[..., 2]
    h2 = e * e + n * n
    az = np.degrees(np.arctan2(e, n)) % 360.0
    el = np.degrees(np.arcsin(np.clip(u, -1.0, 1.0)))
    # d(az)/dd = (n, -e, 0) / h^2 ; d(el)/dd = (0, 0, 1) / h ; dd/dtheta = -[d x]
    with np.errstate(invalid="ignore", divide="ignore"):
        gaz = np.stack([n, -e, np.zeros_like(e)], -1) / h2[..., None]
        gel = (
            np.stack([np.zeros_like(e), np.zeros_like(e), np.ones_like(e)], -1)
            / np.sqrt(h2)[..., None]
        )
    skew = np.zeros(d.shape + (3,))
    skew[..., 0, 1], skew[..., 0, 2] = -u, n
    skew[..., 1, 0], skew[..., 1, 2] = u, -e
    skew[..., 2, 0], skew[..., 2, 1] = -n, e
    jaz = -np.einsum("...i,...ij->...j", gaz, skew)
    jel = -np.einsum("...i,...ij->...j", gel, skew)
    c = np.asarray(cov, float)
    var_az = np.einsum("...i,...ij,...j->...", jaz, c, jaz)
    var_el = np.einsum("...i,...ij,...j->...", jel, c, jel)
    return (
        az,
        el,
        np.degrees(np.sqrt(np.maximum(var_az, 0.0))),
        np.degrees(np.sqrt(np.maximum(var_el, 0.0))),
    )


def resolve_declination(
    session_declination_deg: float | None,
    gps_lat_lon_alt: tuple[float, float, float] | None,
    date: str | None,
    fallback_deg: float | None,
    where: str,
) -> tuple[float, str]:
    """Magnetic declination (degrees east) for a session, and where it came from.

    Order: ``session.yaml`` ``declination_deg``; the World Magnetic Model at the mean GPS
    position and the session ``date``; the configured fallback. Raises ``SightlineError``
    naming ``where`` (the session file) when none applies.
    """
    if session_declination_deg is not None:
        return float(session_declination_deg), "session.yaml declination_deg"
    if gps_lat_lon_alt is not None and date is not None:
        from sightline.magnetic import declination_deg

        lat, lon, alt = gps_lat_lon_alt
        try:
            value = declination_deg(lat, lon, alt if math.isfinite(alt) else 0.0, date)
        except ValueError as exc:
            raise SightlineError(f"{where}: key 'date': {exc}") from exc
        return float(value), f"{WMM_SOURCE} at {lat:.5f}, {lon:.5f} on {date}"
    if fallback_deg is not None:
        return float(fallback_deg), "config fusion.declination_fallback_deg"
    missing = "no GPS fix" if gps_lat_lon_alt is None else "no 'date'"
    raise SightlineError(
        f"{where}: no magnetic declination: key 'declination_deg' is absent and the World "
        f"Magnetic Model cannot be used ({missing}); add declination_deg or date to "
        "session.yaml, or set fusion.declination_fallback_deg"
    )


WMM_SOURCE = "World Magnetic Model"


def declination_sigma_deg(
    source: str, gps_lat_lon_alt: tuple[float, float, float] | None, date: str | None
) -> float:
    """1-sigma (deg) of a declination from :func:`resolve_declination`: the World Magnetic
    Model's own uncertainty (:func:`sightline.magnetic.declination_uncertainty_deg`) when the
    value came from the model; 0 for a value stated in ``session.yaml`` or the config fallback
    (taken as given). Every observer of a session shares this error: it turns all their lines
    of sight alike (:func:`sightline.field.estimate.bias_covariances`)."""
    if not source.startswith(WMM_SOURCE) or gps_lat_lon_alt is None or date is None:
        return 0.0
    from sightline.magnetic import declination_uncertainty_deg

    lat, lon, alt = gps_lat_lon_alt
    return declination_uncertainty_deg(lat, lon, alt if math.isfinite(alt) else 0.0, date)


def mean_position(
    lat: ArrayLike, lon: ArrayLike, alt: ArrayLike
) -> tuple[float, float, float] | None:
    """Mean of the finite GPS fixes, or ``None`` when there is none."""
    lat, lon, alt = (np.asarray(v, float) for v in (lat, lon, alt))
    ok = np.isfinite(lat) & np.isfinite(lon)
    if not ok.any():
        return None
    a = alt[ok]
    return (
        float(lat[ok].mean()),
        float(lon[ok].mean()),
        float(np.nanmean(a)) if np.isfinite(a).any() else float("nan"),
    )


def orientation_columns(
    t_s: ArrayLike, q: ArrayLike, cov: ArrayLike, axis: ArrayLike
) -> dict[str, Any]:
    """The columns of ``orientation.parquet`` (docs/artifacts.md) as arrays."""
    from sightline.quaternion import to_ypr_deg

    q = np.asarray(q, float)
    q = np.where(q[:, :1] < 0, -q, q)  # w >= 0: one sign per rotation in the artifact
    ypr = to_ypr_deg(q)
    az, el, saz, sel = pointing_angles(q, cov, axis)
    return {
        "t_s": np.asarray(t_s, float),
        "qw": q[:, 0],
        "qx": q[:, 1],
        "qy": q[:, 2],
        "qz": q[:, 3],
        "roll_deg": ypr[:, 2],
        "pitch_deg": ypr[:, 1],
        "yaw_deg": ypr[:, 0],
        "azimuth_deg": az,
        "elevation_deg": el,
        "sigma_azimuth_deg": saz,
        "sigma_elevation_deg": sel,
    }
