"""The session values a field stage reads: files per observer, session.yaml keys, the ENU
origin, the target, the analysis window, the observer set of the summary and the report's
values for the session.

Everything here takes plain values (a discovered session, frames, mappings) and reads no file.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import polars as pl

from sightline.dag import gps_static_entry, observer_files, session_info
from sightline.field.pairing import set_id
from sightline.geodesy import geodetic_to_enu

__all__ = ["gps_static_entry", "observer_files", "session_info"]

#: A target: latitude, longitude (deg) and altitude (m, or None when not surveyed).
Target = tuple[float, float, float | None]


def origin_of(pose: pl.DataFrame) -> tuple[float, float, float]:
    """The session ENU origin a pose frame was built about: (lat_deg, lon_deg, alt_m)."""
    return (
        float(pose["origin_lat_deg"][0]),
        float(pose["origin_lon_deg"][0]),
        float(pose["origin_alt_m"][0]),
    )


def target_of(spec_target: Mapping[str, float] | None) -> Target | None:
    """session.yaml's ``target`` (``lat``, ``lon``, optional ``alt_m``) as a tuple, or None."""
    if not spec_target:
        return None
    return (float(spec_target["lat"]), float(spec_target["lon"]), spec_target.get("alt_m"))


def target_enu_of(
    target: Target | None,
    origin: tuple[float, float, float],
    poses: Mapping[str, pl.DataFrame],
) -> np.ndarray | None:
    """The target in the session ENU frame (3,), m; without its altitude, at the observers'
    mean up."""
    if target is None:
        return None
    if target[2] is not None:
        return geodetic_to_enu(target[0], target[1], target[2], *origin).reshape(3)
    enu = geodetic_to_enu(target[0], target[1], origin[2], *origin).reshape(3)
    enu[2] = float(np.mean([p["u_m"].mean() for p in poses.values()]))
    return enu


def in_window(df: pl.DataFrame, window_s: Sequence[float] | None) -> pl.DataFrame:
    """The rows with ``window_s[0] <= t_s <= window_s[1]`` (all rows without a window)."""
    if window_s is None or df.height == 0:
        return df
    return df.filter((pl.col("t_s") >= window_s[0]) & (pl.col("t_s") <= window_s[1]))


def joint_set(observers: Sequence[str]) -> str:
    """Id of the set used for the summary: all observers (the only pair when there are two)."""
    return set_id(observers)


def paper_entry(paper_values: Mapping[str, Any], ref: str | None) -> dict[str, Any] | None:
    """The report's results for ``ref`` (``field_tests.results``), following ``same_as``."""
    if not ref:
        return None
    results = (paper_values.get("field_tests") or {}).get("results") or {}
    seen = set()
    entry = results.get(ref)
    while isinstance(entry, Mapping) and "same_as" in entry and entry["same_as"] not in seen:
        seen.add(entry["same_as"])
        entry = results.get(entry["same_as"])
    return dict(entry) if isinstance(entry, Mapping) else None


def log_start_s(validation: Mapping[str, Any]) -> float | None:
    """The log's start on its own clock, s, from a ``validation.json`` report.

    ``time.t0_s``, or ``time.t0_raw * time.unit_s``; None when the report does not give it.
    """
    try:
        t = validation["time"]
        if isinstance(t.get("t0_s"), (int, float)):
            return float(t["t0_s"])
        return float(t["t0_raw"]) * float(t["unit_s"])
    except (ValueError, KeyError, TypeError):
        return None
