"""What the field-test figures draw, computed from the stage artifacts: a session's scene
(:func:`scene_frame`, observer GPS clouds and intersection clouds with their statistics) and one
panel of the all-sessions overview (:func:`overview_panel`). All positions are local east /
north in metres about the target (or the session origin without one).
"""

from __future__ import annotations

import textwrap
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import polars as pl
from numpy.typing import NDArray

from sightline.field.session import in_window, origin_of, target_enu_of, target_of
from sightline.field.tables import group_rows
from sightline.geodesy import geodetic_to_enu, surveyed_position_enu

EN = tuple[float, float]


def session_title(session: str, description: str | None) -> str:
    """The session figure's title: the id, then the description shortened to one line.

    ``$`` is escaped: matplotlib would read the text between two as TeX (and fail on bad TeX).
    """
    desc = textwrap.shorten(description or "", width=110, placeholder=" ...").replace("$", r"\$")
    return f"{session}\n{desc}" if desc else session


def observer_clouds(
    gps: Mapping[str, pl.DataFrame],
    observers: Sequence[str],
    origin: tuple[float, float, float],
    ref_enu: NDArray[np.float64],
    window_s: Sequence[float] | None,
) -> dict[str, NDArray[np.float64]]:
    """Each observer's GPS fixes in the window, (M, 2) east / north m about ``ref_enu``."""
    out = {}
    for o in observers:
        fx = in_window(gps[o], window_s)
        if fx.height:
            alt = fx["alt_m"].fill_null(origin[2]).fill_nan(origin[2]).to_numpy()
            enu = geodetic_to_enu(fx["lat_deg"].to_numpy(), fx["lon_deg"].to_numpy(), alt, *origin)
            out[o] = enu.reshape(-1, 3)[:, :2] - ref_enu[:2]
        else:
            out[o] = np.zeros((0, 2))
    return out


def intersection_clouds(
    sols: pl.DataFrame, metrics: pl.DataFrame, ref_enu: NDArray[np.float64], set_id: str
) -> tuple[dict[str, NDArray[np.float64]], dict[str, dict[str, Any]]]:
    """The included GPS-position intersections of one set per method and their statistics.

    Returns
    -------
    clouds : mapping method -> ndarray (E, 2)
        East / north, m, about ``ref_enu``.
    stats : mapping method -> dict
        ``mean_e_m, mean_n_m`` (m, about ``ref_enu``), the observed ellipse, ``abs_error_m``
        and the 95 % ellipse of the mean (``ellipse95_a_m, ellipse95_b_m,
        ellipse95_azimuth_deg``) of the metrics row, and ``pred_cov_en_m2`` (2x2, m^2: the
        epochs' mean first-order covariance).
    """
    clouds, stats = {}, {}
    gsel = sols.filter(
        (pl.col("positions") == "gps") & pl.col("included") & (pl.col("set_id") == set_id)
    )
    for method in sorted(gsel["method"].unique().to_list()):
        g = gsel.filter(pl.col("method") == method)
        clouds[method] = g.select("e_m", "n_m").to_numpy() - ref_enu[:2]
        m = group_rows(metrics, set_id, "gps", method).row(0, named=True)
        stats[method] = {
            "mean_e_m": float(clouds[method][:, 0].mean()),
            "mean_n_m": float(clouds[method][:, 1].mean()),
            "ellipse_a_m": m["ellipse_a_m"],
            "ellipse_b_m": m["ellipse_b_m"],
            "ellipse_azimuth_deg": m["ellipse_azimuth_deg"],
            "abs_error_m": m["abs_error_m"],
            **{k: m.get(k) for k in ("ellipse95_a_m", "ellipse95_b_m", "ellipse95_azimuth_deg")},
            "pred_cov_en_m2": [
                [g["cov_ee_m2"].mean(), g["cov_en_m2"].mean()],
                [g["cov_en_m2"].mean(), g["cov_nn_m2"].mean()],
            ],
        }
    return clouds, stats


def scene_frame(
    poses: Mapping[str, pl.DataFrame], spec_target: Mapping[str, float] | None
) -> tuple[tuple[float, float, float], NDArray[np.float64], EN | None]:
    """The frame a session's figure is drawn in.

    Returns the session origin (lat_deg, lon_deg, alt_m), the reference point in its ENU
    frame (3,) m (the target, else the origin), and the target's (east, north) about the
    reference, (0, 0), or None without a target.
    """
    origin = origin_of(next(iter(poses.values())))
    target = target_of(spec_target)
    ref = target_enu_of(target, origin, poses)
    ref = ref if ref is not None else np.zeros(3)
    return origin, ref, (0.0, 0.0) if target else None


def _summary_row(metrics: pl.DataFrame, set_id: str) -> dict[str, Any]:
    """The metrics row an overview panel shows: GPS positions, the 2-D method (else the
    first method); empty when the set has none."""
    gps = group_rows(metrics, set_id, "gps")
    sel = gps.filter(pl.col("method") == "2d")
    if sel.height == 0:
        sel = gps
    return sel.row(0, named=True) if sel.height else {}


def _en_about(lat: float, lon: float, ref_lat: float, ref_lon: float) -> EN:
    """(east, north) of a point about a reference, m (both at 0 m altitude)."""
    v = geodetic_to_enu(lat, lon, 0.0, ref_lat, ref_lon, 0.0).reshape(3)
    return (float(v[0]), float(v[1]))


def overview_panel(
    session: str, metrics: pl.DataFrame, observers: pl.DataFrame, set_id: str
) -> dict[str, Any]:
    """One panel of ``figures.overview_figure`` from a session's metrics and observers tables.

    Positions are about the truth when the session has one, else about the mean
    intersection; the surveyed positions are drawn only with a truth.
    """
    r = _summary_row(metrics, set_id)
    t_lat, t_lon = r.get("truth_lat_deg"), r.get("truth_lon_deg")
    has_truth = t_lat is not None and np.isfinite(t_lat)
    ref_lat = t_lat if has_truth else r.get("mean_lat_deg", 0.0)
    ref_lon = t_lon if has_truth else r.get("mean_lon_deg", 0.0)
    rows = list(observers.iter_rows(named=True))
    mean = _en_about(r["mean_lat_deg"], r["mean_lon_deg"], ref_lat, ref_lon) if r else None
    gps = {
        row["observer"]: _en_about(
            row["mean_gps_lat_deg"], row["mean_gps_lon_deg"], ref_lat, ref_lon
        )
        for row in rows
        if row["mean_gps_lat_deg"] is not None and np.isfinite(row["mean_gps_lat_deg"])
    }
    surveyed = {
        row["observer"]: tuple(
            float(v)
            for v in surveyed_position_enu(row["surveyed_dist_m"], row["surveyed_bearing_deg"])
        )
        for row in rows
        if has_truth and row["surveyed_dist_m"] is not None
    }
    return {
        "session": session,
        "observers": gps,
        "surveyed": surveyed,
        "mean": mean,
        "truth": (0.0, 0.0) if has_truth else None,
        "abs_error_m": r.get("abs_error_m"),
    }
