"""Pose stage: an observer's GPS track joined with its orientation stream.

Per epoch the pose holds the observer's position (WGS-84 and ENU about the session origin),
the pointing azimuth/elevation (true north) with their standard deviations, and the GPS
position standard deviations. Two epoch choices (``interpolation``):

* ``orientation_at_gps``: one epoch per GPS fix; the orientation is interpolated at the fix
  time by quaternion slerp;
* ``gps_at_orientation``: epochs on the orientation time line (resampled to
  ``output_rate_hz`` by slerp, or every orientation sample when the rate is 0); the GPS
  position is interpolated linearly in ENU between fixes (``gps_interpolation: linear``) or
  held from the latest fix (``hold``, sample-and-hold as a logger would).

The pointing direction is interpolated with the same rotation as the quaternion:
``d(t) = R(slerp(q0, q1, f)) R(q0)^T d0``, where ``d0`` is the fused pointing vector at the
earlier sample, so the pose agrees exactly with the fusion stage at its own samples whatever
pointing axis the observer used.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import polars as pl
from numpy.typing import NDArray

from sightline import quaternion as quat
from sightline.errors import LogError
from sightline.geodesy import azel_to_enu, enu_to_azel, enu_to_geodetic, geodetic_to_enu

#: Columns of ``pose.parquet`` (docs/artifacts.md).
POSE_COLUMNS = (
    "t_s",
    "lat_deg",
    "lon_deg",
    "alt_m",
    "e_m",
    "n_m",
    "u_m",
    "sigma_e_m",
    "sigma_n_m",
    "sigma_u_m",
    "azimuth_deg",
    "elevation_deg",
    "sigma_azimuth_deg",
    "sigma_elevation_deg",
    "qw",
    "qx",
    "qy",
    "qz",
    "gps_age_s",
    "origin_lat_deg",
    "origin_lon_deg",
    "origin_alt_m",
)

INTERPOLATION_MODES = ("orientation_at_gps", "gps_at_orientation")
GPS_INTERPOLATION = ("linear", "hold")


def empty_pose() -> pl.DataFrame:
    """A pose frame with no rows and the contract's columns (all float64)."""
    return pl.DataFrame({c: pl.Series(c, [], dtype=pl.Float64) for c in POSE_COLUMNS})


def session_origin(gps_frames: Sequence[pl.DataFrame]) -> tuple[float, float, float]:
    """The session's ENU origin: the mean of the observers' mean GPS positions.

    Each observer counts once, however many fixes it has. A missing altitude counts as 0 m.

    Parameters
    ----------
    gps_frames : sequence of polars.DataFrame
        Validated GPS streams (``lat_deg, lon_deg, alt_m``), one per observer.

    Returns
    -------
    (lat_deg, lon_deg, alt_m)
    """
    means = []
    for g in gps_frames:
        if g.height == 0:
            continue
        lat = g["lat_deg"].to_numpy().astype(float)
        lon = g["lon_deg"].to_numpy().astype(float)
        alt = g["alt_m"].fill_null(np.nan).to_numpy().astype(float)
        alt_mean = float(np.nanmean(alt)) if np.isfinite(alt).any() else 0.0
        means.append((float(np.mean(lat)), float(np.mean(lon)), alt_mean))
    if not means:
        raise LogError("no observer of the session has a GPS fix: the session has no origin")
    m = np.asarray(means)
    return float(m[:, 0].mean()), float(m[:, 1].mean()), float(m[:, 2].mean())


def accuracy_to_sigma_m(
    accuracy_m: NDArray[np.float64], default_sigma_m: float, confidence: float
) -> NDArray[np.float64]:
    """Per-axis horizontal GPS standard deviation (m) from the fix's accuracy radius.

    Android's ``accuracy`` is the radius of the ``confidence`` (68 %) horizontal circle. For a
    circular 2-D Gaussian ``P(r < R) = 1 - exp(-R^2 / 2 sigma^2)``, so
    ``sigma = R / sqrt(-2 ln(1 - confidence))``. Fixes without a usable accuracy (missing,
    NaN, <= 0) get ``default_sigma_m``.
    """
    acc = np.asarray(accuracy_m, dtype=float)
    k = math.sqrt(-2.0 * math.log(1.0 - confidence))
    ok = np.isfinite(acc) & (acc > 0)
    return np.where(ok, acc / k, default_sigma_m)


def _interp_orientation(
    t_ori: NDArray, q: NDArray, d: NDArray, sig: NDArray, t: NDArray
) -> tuple[NDArray, NDArray, NDArray]:
    """Quaternions, pointing unit vectors and sigmas at times ``t`` (inside ``t_ori``'s span).

    ``q`` (M, 4), ``d`` (M, 3) pointing unit vectors, ``sig`` (M, 2); returns (N, 4), (N, 3),
    (N, 2).
    """
    i1 = np.clip(np.searchsorted(t_ori, t, side="right"), 1, len(t_ori) - 1)
    i0 = i1 - 1
    span = t_ori[i1] - t_ori[i0]
    with np.errstate(invalid="ignore", divide="ignore"):
        f = np.clip(np.where(span > 0, (t - t_ori[i0]) / span, 0.0), 0.0, 1.0)
    q0, q1 = q[i0], q[i1]
    qi = quat.slerp(q0, q1, f)
    rel = quat.multiply(qi, quat.conjugate(q0))  # rotation from sample i0 to t, in ENU
    di = quat.rotate(rel, d[i0])
    di /= np.linalg.norm(di, axis=-1, keepdims=True)
    sigi = sig[i0] + f[:, None] * (sig[i1] - sig[i0])
    return qi, di, sigi


def _interp_gps(
    t_fix: NDArray, enu: NDArray, sig_h: NDArray, t: NDArray, mode: str
) -> tuple[NDArray, NDArray, NDArray]:
    """GPS ENU (N, 3), horizontal sigma (N,) and age of the nearest fix (N,) at times ``t``."""
    if mode == "hold":
        i = np.clip(np.searchsorted(t_fix, t, side="right") - 1, 0, len(t_fix) - 1)
        return enu[i], sig_h[i], np.abs(t - t_fix[i])
    out = np.column_stack([np.interp(t, t_fix, enu[:, k]) for k in range(3)])
    s = np.interp(t, t_fix, sig_h)
    j = np.clip(np.searchsorted(t_fix, t), 1, len(t_fix) - 1)
    age = np.minimum(np.abs(t - t_fix[j - 1]), np.abs(t_fix[j] - t))
    return out, s, age


def build_pose(
    orientation: pl.DataFrame,
    gps: pl.DataFrame,
    origin: tuple[float, float, float],
    params: Mapping[str, Any],
) -> pl.DataFrame:
    """Join one observer's orientation and GPS into per-epoch poses.

    Parameters
    ----------
    orientation : polars.DataFrame
        ``orientation.parquet`` of the fuse stage (``t_s, qw..qz, azimuth_deg, elevation_deg,
        sigma_azimuth_deg, sigma_elevation_deg``).
    gps : polars.DataFrame
        Validated GPS (``t_s, lat_deg, lon_deg, alt_m, accuracy_m``) on the same clock.
    origin : (lat_deg, lon_deg, alt_m)
        Session ENU origin (``session_origin``).
    params : mapping
        The ``pose`` config section: ``interpolation``, ``output_rate_hz``,
        ``gps_interpolation``, ``default_gps_sigma_m``, ``accuracy_confidence``,
        ``vertical_sigma_factor``, ``default_sigma_azimuth_deg``,
        ``default_sigma_elevation_deg``, ``max_gps_age_s``.

    Returns
    -------
    polars.DataFrame
        Columns ``POSE_COLUMNS``, sorted by ``t_s``; epochs only where both streams cover.
    """
    mode = params["interpolation"]
    if mode not in INTERPOLATION_MODES:
        raise ValueError(f"pose.interpolation: expected one of {INTERPOLATION_MODES}, got {mode!r}")
    ori = orientation.sort("t_s").unique("t_s", keep="first", maintain_order=True)
    ori = ori.filter(
        pl.all_horizontal(pl.col(c).is_not_nan() for c in ("qw", "azimuth_deg", "elevation_deg"))
    )
    fixes = gps.filter(pl.col("lat_deg").is_not_null() & pl.col("lon_deg").is_not_null())
    fixes = fixes.sort("t_s").unique("t_s", keep="first", maintain_order=True)
    if ori.height < 2:
        raise LogError(f"orientation stream has {ori.height} usable samples; need at least 2")
    if fixes.height == 0:
        raise LogError("GPS stream has no fix: the observer has no position")

    t_ori = ori["t_s"].to_numpy().astype(float)
    q = quat.normalize(ori.select("qw", "qx", "qy", "qz").to_numpy().astype(float))
    d = azel_to_enu(ori["azimuth_deg"].to_numpy(), ori["elevation_deg"].to_numpy())
    sig = np.column_stack(
        [
            ori["sigma_azimuth_deg"].fill_null(np.nan).to_numpy().astype(float),
            ori["sigma_elevation_deg"].fill_null(np.nan).to_numpy().astype(float),
        ]
    )
    sig[:, 0] = np.where(np.isfinite(sig[:, 0]), sig[:, 0], params["default_sigma_azimuth_deg"])
    sig[:, 1] = np.where(np.isfinite(sig[:, 1]), sig[:, 1], params["default_sigma_elevation_deg"])

    t_fix = fixes["t_s"].to_numpy().astype(float)
    alt = fixes["alt_m"].fill_null(np.nan).to_numpy().astype(float)
    alt = np.where(np.isfinite(alt), alt, origin[2])
    enu_fix = geodetic_to_enu(
        fixes["lat_deg"].to_numpy(), fixes["lon_deg"].to_numpy(), alt, *origin
    ).reshape(-1, 3)
    acc = (
        fixes["accuracy_m"].cast(pl.Float64).fill_null(np.nan).to_numpy()
        if "accuracy_m" in fixes.columns
        else np.full(fixes.height, np.nan)
    )
    sig_h_fix = accuracy_to_sigma_m(
        acc, params["default_gps_sigma_m"], params["accuracy_confidence"]
    )

    if mode == "orientation_at_gps":
        t = t_fix[(t_fix >= t_ori[0]) & (t_fix <= t_ori[-1])]
        keep = np.isin(t_fix, t)
        enu, sig_h, age = enu_fix[keep], sig_h_fix[keep], np.zeros(len(t))
    else:
        rate = float(params["output_rate_hz"])
        hold = params["gps_interpolation"] == "hold" or len(t_fix) == 1
        lo = max(t_ori[0], t_fix[0])
        hi = t_ori[-1] if hold else min(t_ori[-1], t_fix[-1])
        if rate > 0:
            t = np.arange(math.ceil(lo * rate - 1e-9), math.floor(hi * rate + 1e-9) + 1) / rate
        else:
            t = t_ori[(t_ori >= lo) & (t_ori <= hi)]
        enu, sig_h, age = _interp_gps(t_fix, enu_fix, sig_h_fix, t, "hold" if hold else "linear")
        fresh = age <= params["max_gps_age_s"]
        t, enu, sig_h, age = t[fresh], enu[fresh], sig_h[fresh], age[fresh]

    if len(t) == 0:
        return empty_pose()
    qi, di, sigi = _interp_orientation(t_ori, q, d, sig, t)
    az, el = enu_to_azel(di)
    geo = enu_to_geodetic(enu, *origin).reshape(-1, 3)
    n = len(t)
    cols: dict[str, NDArray] = {
        "t_s": t,
        "lat_deg": geo[:, 0],
        "lon_deg": geo[:, 1],
        "alt_m": geo[:, 2],
        "e_m": enu[:, 0],
        "n_m": enu[:, 1],
        "u_m": enu[:, 2],
        "sigma_e_m": sig_h,
        "sigma_n_m": sig_h,
        "sigma_u_m": sig_h * params["vertical_sigma_factor"],
        "azimuth_deg": az,
        "elevation_deg": el,
        "sigma_azimuth_deg": sigi[:, 0],
        "sigma_elevation_deg": sigi[:, 1],
        "qw": qi[:, 0],
        "qx": qi[:, 1],
        "qy": qi[:, 2],
        "qz": qi[:, 3],
        "gps_age_s": age,
        "origin_lat_deg": np.full(n, origin[0]),
        "origin_lon_deg": np.full(n, origin[1]),
        "origin_alt_m": np.full(n, origin[2]),
    }
    return pl.DataFrame({k: np.asarray(v, dtype=np.float64) for k, v in cols.items()})
