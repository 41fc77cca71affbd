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
from collections.abc import Sequence
from typing import get_args, get_type_hints

import numpy as np
import polars as pl
from numpy.typing import NDArray

from sightline import quaternion as quat
from sightline.errors import LogError
from sightline.geodesy import azel_to_enu, enu_to_azel, enu_to_geodetic, geodetic_to_enu
from sightline.settings.field import Pose

#: Position of the observer in the session ENU frame, m, and its standard deviations.
ENU_COLUMNS = ("e_m", "n_m", "u_m")
ENU_SIGMA_COLUMNS = ("sigma_e_m", "sigma_n_m", "sigma_u_m")
#: Pointing azimuth / elevation (deg, true north) and their standard deviations (deg).
POINTING_COLUMNS = ("azimuth_deg", "elevation_deg")
POINTING_SIGMA_COLUMNS = ("sigma_azimuth_deg", "sigma_elevation_deg")
QUATERNION_COLUMNS = ("qw", "qx", "qy", "qz")
GEODETIC_COLUMNS = ("lat_deg", "lon_deg", "alt_m")
ORIGIN_COLUMNS = ("origin_lat_deg", "origin_lon_deg", "origin_alt_m")

#: Columns of ``pose.parquet`` (docs/artifacts.md).
POSE_COLUMNS = (
    "t_s",
    *GEODETIC_COLUMNS,
    *ENU_COLUMNS,
    *ENU_SIGMA_COLUMNS,
    *POINTING_COLUMNS,
    *POINTING_SIGMA_COLUMNS,
    *QUATERNION_COLUMNS,
    "gps_age_s",
    *ORIGIN_COLUMNS,
)

#: The ``pose.interpolation`` modes (declared once, in :class:`~sightline.settings.field.Pose`).
INTERPOLATION_MODES = get_args(get_type_hints(Pose)["interpolation"])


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


def _usable_orientation(
    orientation: pl.DataFrame, cfg: Pose
) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """The orientation samples a pose can use, as arrays.

    Samples are sorted by time, one per time, without NaN quaternion or pointing angles.

    Returns
    -------
    t_ori : ndarray (M,)
        Sample times, s.
    q : ndarray (M, 4)
        Unit quaternions (w, x, y, z).
    d : ndarray (M, 3)
        Pointing unit vectors, ENU.
    sig : ndarray (M, 2)
        Azimuth and elevation standard deviations, deg (the configured defaults where missing).

    Raises
    ------
    LogError
        When fewer than two samples are usable.
    """
    ori = orientation.sort("t_s").unique("t_s", keep="first", maintain_order=True)
    ori = ori.filter(
        pl.all_horizontal(pl.col(c).is_not_nan() for c in ("qw", "azimuth_deg", "elevation_deg"))
    )
    if ori.height < 2:
        raise LogError(f"orientation stream has {ori.height} usable samples; need at least 2")
    t_ori = ori["t_s"].to_numpy().astype(float)
    q = quat.normalize(ori.select(*QUATERNION_COLUMNS).to_numpy().astype(float))
    d = azel_to_enu(ori["azimuth_deg"].to_numpy(), ori["elevation_deg"].to_numpy())
    sig = np.column_stack(
        [ori[c].fill_null(np.nan).to_numpy().astype(float) for c in POINTING_SIGMA_COLUMNS]
    )
    sig[:, 0] = np.where(np.isfinite(sig[:, 0]), sig[:, 0], cfg.default_sigma_azimuth_deg)
    sig[:, 1] = np.where(np.isfinite(sig[:, 1]), sig[:, 1], cfg.default_sigma_elevation_deg)
    return t_ori, q, d, sig


def _usable_fixes(
    gps: pl.DataFrame, origin: tuple[float, float, float], cfg: Pose
) -> tuple[NDArray, NDArray, NDArray]:
    """The GPS fixes a pose can use: times (N,) s, ENU (N, 3) m, horizontal sigma (N,) m.

    Fixes are sorted by time, one per time, with a latitude and longitude; a missing altitude
    is the origin's.

    Raises
    ------
    LogError
        When there is no fix.
    """
    fixes = gps.filter(pl.col("lat_deg").is_not_null() & pl.col("lon_deg").is_not_null())
    fixes = fixes.sort("t_s").unique("t_s", keep="first", maintain_order=True)
    if fixes.height == 0:
        raise LogError("GPS stream has no fix: the observer has no position")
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
    sig_h_fix = accuracy_to_sigma_m(acc, cfg.default_gps_sigma_m, cfg.accuracy_confidence)
    return t_fix, enu_fix, sig_h_fix


def _pose_epochs(
    mode: str,
    t_ori: NDArray,
    t_fix: NDArray,
    enu_fix: NDArray,
    sig_h_fix: NDArray,
    cfg: Pose,
) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Epoch times (N,) s and the GPS ENU (N, 3) m, horizontal sigma (N,) m, age (N,) s there.

    ``orientation_at_gps``: the fixes inside the orientation's span (age 0).
    ``gps_at_orientation``: the orientation time line (resampled at ``output_rate_hz`` when it
    is > 0) where the GPS covers it, with fixes no older than ``max_gps_age_s``.
    """
    if mode == "orientation_at_gps":
        t = t_fix[(t_fix >= t_ori[0]) & (t_fix <= t_ori[-1])]
        keep = np.isin(t_fix, t)
        return t, enu_fix[keep], sig_h_fix[keep], np.zeros(len(t))
    rate = float(cfg.output_rate_hz)
    hold = cfg.gps_interpolation == "hold" or len(t_fix) == 1
    lo = max(t_ori[0], t_fix[0])
    hi = t_ori[-1] if hold else min(t_ori[-1], t_fix[-1])
    if rate > 0:
        t = np.arange(math.ceil(lo * rate - 1e-9), math.floor(hi * rate + 1e-9) + 1) / rate
    else:
        t = t_ori[(t_ori >= lo) & (t_ori <= hi)]
    enu, sig_h, age = _interp_gps(t_fix, enu_fix, sig_h_fix, t, "hold" if hold else "linear")
    fresh = age <= cfg.max_gps_age_s
    return t[fresh], enu[fresh], sig_h[fresh], age[fresh]


def _named(names: Sequence[str], values: NDArray) -> dict[str, NDArray]:
    """The columns of ``values`` (N, len(names)) by name."""
    return dict(zip(names, np.asarray(values).T, strict=True))


def build_pose(
    orientation: pl.DataFrame,
    gps: pl.DataFrame,
    origin: tuple[float, float, float],
    cfg: Pose,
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
    cfg : sightline.settings.field.Pose
        The ``pose`` config section (``interpolation``, ``output_rate_hz``,
        ``gps_interpolation``, ``max_gps_age_s``, the GPS and pointing sigmas).

    Returns
    -------
    polars.DataFrame
        Columns ``POSE_COLUMNS``, sorted by ``t_s``; epochs only where both streams cover.
    """
    mode = cfg.interpolation
    if mode not in INTERPOLATION_MODES:
        raise ValueError(f"pose.interpolation: expected one of {INTERPOLATION_MODES}, got {mode!r}")
    t_ori, q, d, sig = _usable_orientation(orientation, cfg)
    t_fix, enu_fix, sig_h_fix = _usable_fixes(gps, origin, cfg)
    t, enu, sig_h, age = _pose_epochs(mode, t_ori, t_fix, enu_fix, sig_h_fix, cfg)
    if len(t) == 0:
        return empty_pose()
    qi, di, sigi = _interp_orientation(t_ori, q, d, sig, t)
    az, el = enu_to_azel(di)
    geo = enu_to_geodetic(enu, *origin).reshape(-1, 3)
    sig_enu = np.column_stack([sig_h, sig_h, sig_h * cfg.vertical_sigma_factor])
    cols: dict[str, NDArray] = {
        "t_s": t,
        **_named(GEODETIC_COLUMNS, geo),
        **_named(ENU_COLUMNS, enu),
        **_named(ENU_SIGMA_COLUMNS, sig_enu),
        **_named(POINTING_COLUMNS, np.column_stack([az, el])),
        **_named(POINTING_SIGMA_COLUMNS, sigi),
        **_named(QUATERNION_COLUMNS, qi),
        "gps_age_s": age,
        **_named(ORIGIN_COLUMNS, np.tile(np.asarray(origin, float), (len(t), 1))),
    }
    return pl.DataFrame({k: np.asarray(v, dtype=np.float64) for k, v in cols.items()})
