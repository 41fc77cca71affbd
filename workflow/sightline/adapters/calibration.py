"""Rule adapters of the calibrate family.

* ``calibrate_magnetometer``: a ``magnetometer_sweep`` session's validated magnetometer ->
  ``intermediate/<cal>/main/mag_calibration.json`` and ``reports/calibration/<cal>/``
  (before / offset-removed / fully-calibrated mean and range table, as the report's
  Figures 4-2, 4-4, 4-6, 4-8, and the point clouds of Figures 4-1, 4-3, 4-5, 4-7).
* ``calibrate_gyroscope``: a ``gyro_stationary`` session's validated gyroscope ->
  ``intermediate/<cal>/main/gyro_bias.json`` and ``reports/calibration/<cal>/`` (bias table,
  rate and integrated-drift figures before and after, as Figures 4-9..4-12).
* ``calibrate``: one observer of a field test -> ``calibrated.parquet`` (one time grid) and
  ``calibration_applied.json`` (what was applied, from which calibration session).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl

from sightline.adapters.common import first_file, param, stage_log
from sightline.calibration import CalibrationError
from sightline.calibration.gyroscope import stationary_calibration
from sightline.calibration.magnetometer import sweep_calibration
from sightline.calibration.reports import (
    Page,
    gyro_figure,
    gyroscope_page,
    gyroscope_table,
    magnetometer_page,
    magnetometer_table,
    point_cloud_figure,
)
from sightline.calibration.streams import (
    COLUMNS,
    applied_record,
    calibrate_streams,
    calibrated_frame,
)
from sightline.errors import LogError
from sightline.provenance import write_json, write_parquet
from sightline.report.tables import write_csv, write_html_page
from sightline.settings.calibration import Calibration

__all__ = ["read_stream"]


def read_stream(path: str | Path, stream: str) -> tuple[np.ndarray, np.ndarray]:
    """``(t_s, values (N, 3))`` of a validated stream file."""
    df = pl.read_parquet(path)
    missing = [c for c in ("t_s", *COLUMNS[stream]) if c not in df.columns]
    if missing:
        raise LogError(f"{path}: columns {missing} missing (expected {list(COLUMNS[stream])})")
    return df["t_s"].to_numpy().astype(float), df.select(COLUMNS[stream]).to_numpy().astype(float)


def _section(params) -> tuple[Calibration, dict[str, Any]]:
    """The rule's ``calibration`` section, typed, and as the plain mapping for provenance."""
    cfg = Calibration.from_mapping(param(params, "calibration"), "calibration")
    return cfg, {"calibration": cfg.to_dict()}


def _write_page(page: Page, html: str | Path, png: str | Path) -> None:
    write_html_page(html, page.title, page.tables, page.notes, images=[Path(png).name])


# --------------------------------------------------------------------------- DAG helpers
# --------------------------------------------------------------------------- magnetometer
def run_magnetometer(input, output, params, wildcards, log) -> None:
    """Rule ``calibrate_magnetometer``."""
    with stage_log(log, "calibrate_magnetometer") as logger:
        cal = wildcards.session
        cfg, prov = _section(params)
        _, m = read_stream(input.mag, "mag")
        m, result = sweep_calibration(m, cfg.magnetometer, str(input.mag))
        result = {"session": cal, **result}
        logger.info(
            "session %s: offset %s uT, radii %s uT, rms residual %.3f uT",
            cal,
            np.round(result["offset_uT"], 3).tolist(),
            np.round(result["radii_uT"], 2).tolist(),
            result["rms_residual_uT"],
        )
        write_json(result, output.json, "calibrate_magnetometer", prov, [input.mag])
        table = magnetometer_table(result)
        write_csv(table, output.csv)
        point_cloud_figure(m, result, cal, output.png)
        _write_page(magnetometer_page(result, table, cal), output.html, output.png)


# --------------------------------------------------------------------------- gyroscope
def run_gyroscope(input, output, params, wildcards, log) -> None:
    """Rule ``calibrate_gyroscope``."""
    with stage_log(log, "calibrate_gyroscope") as logger:
        cal = wildcards.session
        cfg, prov = _section(params)
        t, g = read_stream(input.gyr, "gyr")
        ta, a = read_stream(input.acc, "acc")
        if len(t) < 2 or not np.isfinite(g).any():
            raise LogError(f"{input.gyr}: no gyroscope samples in the gyro_stationary session")
        gyro = stationary_calibration(t, g, ta, a, cfg.gyro_bias)
        result = {"session": cal, **gyro.result}
        if not gyro.still_found:
            logger.warning("session %s: %s", cal, result["span_note"])
        logger.info(
            "session %s: bias %s rad/s over %s",
            cal,
            np.round(result["bias_rad_s"], 6).tolist(),
            tuple(result["span_s"]),
        )
        write_json(result, output.json, "calibrate_gyroscope", prov, [input.gyr, input.acc])
        table = gyroscope_table(result)
        write_csv(table, output.csv)
        gyro_figure(gyro, cal, output.png)
        _write_page(gyroscope_page(result, table, cal), output.html, output.png)


# --------------------------------------------------------------------------- field observers
def _calibration_files(input) -> tuple[dict | None, dict | None, list[str]]:
    """The named magnetometer and gyroscope calibrations (JSON) and their paths."""
    loaded = []
    paths = []
    for name in ("mag_cal", "gyro_cal"):
        path = first_file(input, name)
        loaded.append(json.loads(Path(path).read_text()) if path else None)
        paths += [path] if path else []
    return loaded[0], loaded[1], paths


def run_calibrate(input, output, params, wildcards, log) -> None:
    """Rule ``calibrate``: one field observer's streams -> ``calibrated.parquet``."""
    with stage_log(log, "calibrate") as logger:
        cfg, prov = _section(params)
        named = dict(param(params, "named") or {})
        problems = named.pop("problems", [])
        if problems:
            raise CalibrationError("; ".join(problems))
        acc = read_stream(input.acc, "acc")
        mag = read_stream(input.mag, "mag")
        gyr = read_stream(input.gyr, "gyr")
        validation = json.loads(Path(input.validation).read_text())
        if validation.get("gyroscope_present") is False or len(gyr[0]) < 2:
            gyr = None
        if len(mag[0]) < 2:
            raise LogError(f"{input.mag}: no magnetometer samples; the pipeline needs a heading")
        mag_cal, gyro_cal, cal_paths = _calibration_files(input)
        inputs = [input.acc, input.gyr, input.mag, input.validation, *cal_paths]
        cols, applied = calibrate_streams(acc, gyr, mag, cfg, mag_cal, gyro_cal)
        applied = applied_record(applied, wildcards.session, wildcards.observer, named)
        frame = calibrated_frame(cols)
        prov |= {"calibration_sessions": named}
        write_parquet(frame, output.calibrated, "calibrate", prov, inputs)
        write_json(applied, output.applied, "calibrate", prov, inputs)
        logger.info(
            "%s/%s: %d samples at %.1f Hz; gyroscope %s; magnetometer calibration %s; gyro bias %s",
            wildcards.session,
            wildcards.observer,
            frame.height,
            applied["grid"]["rate_hz"],
            "present" if applied["gyro_present"] else "absent",
            applied["magnetometer"]["source"],
            applied["gyroscope"]["source"],
        )
