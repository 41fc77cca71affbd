"""Rule adapter of the fuse stage: ``calibrated.parquet`` -> ``orientation.parquet``.

Reads one observer's calibrated streams, resolves the magnetic declination (``session.yaml``
``declination_deg``, else the World Magnetic Model at the observer's mean GPS position and the
session date), fuses with ``fusion.method`` and writes the per-sample orientation, yaw / pitch /
roll and the pointing azimuth / elevation of the observer's ``pointing_axis`` with their
standard deviations, plus ``fusion.json`` (what the method did).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import polars as pl

from sightline.adapters.common import param, stage_log
from sightline.calibration.streams import COLUMNS
from sightline.errors import LogError
from sightline.fusion import fuse
from sightline.fusion.pointing import (
    declination_sigma_deg,
    mean_position,
    orientation_columns,
    resolve_declination,
)
from sightline.provenance import write_json, write_parquet


def _circular_mean_deg(a: np.ndarray) -> float:
    r = np.radians(a)
    return float(np.degrees(np.arctan2(np.mean(np.sin(r)), np.mean(np.cos(r)))) % 360.0)


def magnetic_disturbance(
    t: np.ndarray,
    q: np.ndarray,
    mag: np.ndarray,
    position: tuple[float, float, float] | None,
    date: str | None,
) -> dict:
    """The field's norm and dip against the World Magnetic Model at the observer's mean GPS
    position on the session date (:func:`sightline.fusion.disturbance.field_disturbance`);
    ``disturbance_deg`` None, with a note, when the model cannot be evaluated."""
    from sightline.fusion.disturbance import field_disturbance
    from sightline.magnetic import earth_field

    if position is None or date is None or not np.isfinite(mag).any():
        missing = "no GPS fix" if position is None else ("no 'date'" if date is None else "")
        return {
            "disturbance_deg": None,
            "note": f"not measured: {missing or 'no magnetometer'} (heading prior not grown)",
        }
    lat, lon, alt = position
    try:
        model = earth_field(lat, lon, alt if np.isfinite(alt) else 0.0, date)
    except ValueError as exc:
        return {"disturbance_deg": None, "note": f"not measured: date {date!r}: {exc}"}
    out = field_disturbance(t, q, mag, model.intensity_uT, model.inclination_deg)
    value = out["disturbance_deg"]
    return {
        **out,
        "disturbance_deg": float(value) if np.isfinite(value) else None,
        "model": f"World Magnetic Model at {lat:.5f}, {lon:.5f} on {date}",
    }


def run(input, output, params, wildcards, log) -> None:
    """Rule ``fuse``."""
    with stage_log(log, "fuse") as logger:
        fusion = dict(param(params, "fusion"))
        where = param(params, "session_file", f"raw/{wildcards.session}/session.yaml")
        axis = param(params, "pointing_axis") or fusion["default_pointing_axis"]
        df = pl.read_parquet(input.calibrated)
        if df.height < 2:
            raise LogError(f"{input.calibrated}: {df.height} samples, need at least 2 to fuse")
        t = df["t_s"].to_numpy()
        acc = df.select(COLUMNS["acc"]).to_numpy()
        gyr = df.select(COLUMNS["gyr"]).to_numpy()
        mag = df.select(COLUMNS["mag"]).to_numpy()
        applied = json.loads(Path(input.applied).read_text())
        gps = pl.read_parquet(input.gps)
        pos = (
            mean_position(
                gps["lat_deg"].to_numpy(), gps["lon_deg"].to_numpy(), gps["alt_m"].to_numpy()
            )
            if gps.height
            else None
        )
        decl, decl_source = resolve_declination(
            param(params, "declination_deg"),
            pos,
            param(params, "date"),
            fusion.get("declination_fallback_deg"),
            where,
        )
        decl_sigma = declination_sigma_deg(decl_source, pos, param(params, "date"))
        has_gyro = bool(np.isfinite(gyr).any())
        still = applied.get("still_span_s")
        t0 = time.perf_counter()
        res = fuse(
            t, gyr if has_gyro else None, acc, mag, fusion, decl, tuple(still) if still else None
        )
        elapsed = time.perf_counter() - t0
        disturbance = magnetic_disturbance(t, res.q, mag, pos, param(params, "date"))
        cols = orientation_columns(t, res.q, res.cov, axis)
        frame = pl.DataFrame(
            {
                **cols,
                "acc_used": res.acc_used.astype(bool),
                "mag_used": res.mag_used.astype(bool),
                "gyro_used": np.full(len(t), has_gyro),
            }
        )
        prov = {
            "fusion": fusion,
            "pointing_axis": list(map(float, axis)),
            "declination_deg": decl,
            "declination_source": decl_source,
            "gyro_used": has_gyro,
        }
        inputs = [input.calibrated, input.applied, input.gps]
        write_parquet(frame, output.orientation, "fuse", prov, inputs)
        info = {
            "session": wildcards.session,
            "observer": wildcards.observer,
            "method": fusion["method"],
            "declination_deg": decl,
            "declination_source": decl_source,
            "declination_sigma_deg": decl_sigma,
            "pointing_axis": list(map(float, axis)),
            "gyro_used": has_gyro,
            "note": None if has_gyro else "no gyroscope: accelerometer + magnetometer only",
            "n_samples": int(len(t)),
            "summary": {
                "azimuth_circular_mean_deg": _circular_mean_deg(cols["azimuth_deg"]),
                "elevation_median_deg": float(np.median(cols["elevation_deg"])),
                "sigma_azimuth_median_deg": float(np.median(cols["sigma_azimuth_deg"])),
                "sigma_elevation_median_deg": float(np.median(cols["sigma_elevation_deg"])),
                "acc_used_fraction": float(np.mean(res.acc_used)),
                "mag_used_fraction": float(np.mean(res.mag_used)),
            },
            "magnetic_disturbance": disturbance,
            "method_info": res.info,
        }
        write_json(info, output.info, "fuse", prov, inputs)
        logger.info(
            "%s/%s: %s over %d samples in %.3f s (gyroscope %s); declination %.2f deg (%s); "
            "mean azimuth %.2f, median sigma %.2f deg",
            wildcards.session,
            wildcards.observer,
            fusion["method"],
            len(t),
            elapsed,
            "used" if has_gyro else "absent",
            decl,
            decl_source,
            info["summary"]["azimuth_circular_mean_deg"],
            info["summary"]["sigma_azimuth_median_deg"],
        )
