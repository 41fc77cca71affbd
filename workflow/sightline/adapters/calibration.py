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
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl

from sightline.adapters.common import first_file, param, stage_log
from sightline.calibration.streams import (
    CalibrationError,
    apply_mag_calibration,
    calibrate_streams,
    detect_still_span,
    fill_nan_last_valid,
    gyro_bias,
    integrated_drift_deg,
    magnetometer_calibration,
)
from sightline.errors import LogError
from sightline.provenance import write_json, write_parquet
from sightline.report.figures import new_figure, save_figure
from sightline.report.tables import gt_table, write_csv, write_html_page

AXES = ("x", "y", "z")
COLUMNS = {
    "acc": ("ax_mps2", "ay_mps2", "az_mps2"),
    "gyr": ("gx_rad_s", "gy_rad_s", "gz_rad_s"),
    "mag": ("mx_uT", "my_uT", "mz_uT"),
}


def read_stream(path: str | Path, stream: str) -> tuple[np.ndarray, np.ndarray]:
    """``(t_s, values (N, 3))`` of a validated stream file."""
    df = pl.read_parquet(path)
    missing = [c for c in ("t_s", *COLUMNS[stream]) if c not in df.columns]
    if missing:
        raise LogError(f"{path}: columns {missing} missing (expected {list(COLUMNS[stream])})")
    return df["t_s"].to_numpy().astype(float), df.select(COLUMNS[stream]).to_numpy().astype(float)


# --------------------------------------------------------------------------- DAG helpers
CALIBRATION_SENSORS = {"magnetometer": "magnetometer_sweep", "gyroscope": "gyro_stationary"}
CALIBRATION_FILES = {"magnetometer": "mag_calibration.json", "gyroscope": "gyro_bias.json"}


def named_calibrations(sessions: Mapping[str, Any], raw_dir: str, session: str) -> dict[str, Any]:
    """The calibration sessions a field test names (``calibration:``) and any problem with them.

    Returns ``{"magnetometer": id or None, "gyroscope": id or None, "problems": [...]}``; a
    problem names the session file and key (no such session, invalid, or of the wrong kind).
    The Snakemake rule passes it through ``params`` so that a bad name fails this session's
    ``calibrate`` job alone.
    """
    named = (sessions[session].spec.get("calibration") or {}) if session in sessions else {}
    out: dict[str, Any] = {"problems": []}
    for sensor, kind in CALIBRATION_SENSORS.items():
        cal = named.get(sensor)
        out[sensor] = None
        if cal is None:
            continue
        where = f"{raw_dir}/{session}/session.yaml: key 'calibration.{sensor}'"
        if cal not in sessions:
            out["problems"].append(f"{where}: no session folder {raw_dir}/{cal}")
        elif not sessions[cal].ok:
            out["problems"].append(f"{where}: session {cal} is invalid ({sessions[cal].error})")
        elif sessions[cal].kind != kind:
            out["problems"].append(
                f"{where}: session {cal} is a {sessions[cal].kind}, expected a {kind}"
            )
        else:
            out[sensor] = cal
    return out


def calibration_input(
    sessions: Mapping[str, Any], raw_dir: str, inter_dir: str, session: str, sensor: str
) -> list[str]:
    """The calibration artifact of ``sensor`` that ``session`` uses ([] when none is usable)."""
    cal = named_calibrations(sessions, raw_dir, session)[sensor]
    return [f"{inter_dir}/{cal}/main/{CALIBRATION_FILES[sensor]}"] if cal else []


def calibration_targets(
    mag_sweeps: list[str], gyro_stills: list[str], inter_dir: str, reports_dir: str
) -> list[str]:
    """The calibration artifacts and reports of every calibration session."""
    out = []
    for cal in mag_sweeps:
        out += [
            f"{inter_dir}/{cal}/main/mag_calibration.json",
            f"{reports_dir}/{cal}/magnetometer.html",
        ]
    for cal in gyro_stills:
        out += [f"{inter_dir}/{cal}/main/gyro_bias.json", f"{reports_dir}/{cal}/gyroscope.html"]
    return out


# --------------------------------------------------------------------------- magnetometer
def run_magnetometer(input, output, params, wildcards, log) -> None:
    """Rule ``calibrate_magnetometer``."""
    with stage_log(log, "calibrate_magnetometer") as logger:
        cal = wildcards.session
        p = dict(param(params, "calibration"))
        t, m = read_stream(input.mag, "mag")
        m, n_filled = fill_nan_last_valid(m)
        if len(t) < p["magnetometer"]["min_samples"]:
            raise CalibrationError(
                f"{input.mag}: {len(t)} magnetometer samples, calibration.magnetometer.min_samples "
                f"is {p['magnetometer']['min_samples']}"
            )
        result = magnetometer_calibration(
            m, p["magnetometer"]["reference"], p["magnetometer"]["min_radius_ratio"]
        )
        result = {"session": cal, "nan_filled": n_filled, **result}
        logger.info(
            "session %s: offset %s uT, radii %s uT, rms residual %.3f uT",
            cal,
            np.round(result["offset_uT"], 3).tolist(),
            np.round(result["radii_uT"], 2).tolist(),
            result["rms_residual_uT"],
        )
        write_json(result, output.json, "calibrate_magnetometer", {"calibration": p}, [input.mag])
        table = magnetometer_table(result)
        write_csv(table, output.csv)
        full = apply_mag_calibration(m, result["offset_uT"], result["matrix"])
        point_cloud_figure(m, m - np.asarray(result["offset_uT"]), full, cal, output.png)
        write_html_page(
            output.html,
            f"Magnetometer calibration: {cal}",
            [gt_table(table, "Per-axis mean and range (uT)", f"session {cal}", decimals=4)],
            notes=[
                "Ellipsoid fit of the sweep (centre, radii, eigenvectors): hard-iron offset = "
                "centre (report Eq. 4-1), soft-iron correction W = V diag(r_ref / r) V^T with "
                "r_ref the geometric-mean radius; m_cal = W (m - offset). Rows as the report's "
                "Figures 4-2/4-4 (uncalibrated), 4-6 (offset removed) and 4-8 (fully calibrated).",
                f"Offset {np.round(result['offset_uT'], 3).tolist()} uT; radii "
                f"{np.round(result['radii_uT'], 3).tolist()} uT; RMS residual of |m_cal| "
                f"{result['rms_residual_uT']:.3f} uT over {result['n_samples']} samples.",
            ],
            images=[Path(output.png).name],
        )


def magnetometer_table(result: Mapping[str, Any]) -> pl.DataFrame:
    """One row per stage: per-axis mean and range, and the mean / std of ``|m|`` (uT)."""
    rows = []
    for stage, s in result["stages"].items():
        row: dict[str, Any] = {"stage": stage}
        for i, a in enumerate(AXES):
            row[f"mean_{a}_uT"] = s["mean_uT"][i]
        for i, a in enumerate(AXES):
            row[f"range_{a}_uT"] = s["range_uT"][i]
        row["norm_mean_uT"] = s["norm_mean_uT"]
        row["norm_std_uT"] = s["norm_std_uT"]
        rows.append(row)
    return pl.DataFrame(rows)


def point_cloud_figure(raw, offset_only, full, title: str, path) -> None:
    """Three 3-D scatter plots: uncalibrated, offset removed, fully calibrated (uT)."""
    fig, _ = new_figure(13.5, 4.6)
    fig.clf()
    step = max(1, len(raw) // 3000)
    lim = float(np.nanmax(np.abs(np.concatenate([raw, full])))) * 1.05
    for i, (pts, name) in enumerate(
        ((raw, "uncalibrated"), (offset_only, "offset removed"), (full, "fully calibrated"))
    ):
        ax = fig.add_subplot(1, 3, i + 1, projection="3d")
        ax.scatter(*pts[::step].T, s=1.5, c=pts[::step, 2], cmap="viridis")
        ax.scatter([0], [0], [0], c="red", s=20, marker="+")
        ax.set(xlim=(-lim, lim), ylim=(-lim, lim), zlim=(-lim, lim), title=name)
        ax.set_xlabel("x (uT)")
        ax.set_ylabel("y (uT)")
        ax.set_zlabel("z (uT)")
        ax.set_box_aspect((1, 1, 1))
    fig.suptitle(f"Magnetometer sweep {title}")
    save_figure(fig, path)


# --------------------------------------------------------------------------- gyroscope
def run_gyroscope(input, output, params, wildcards, log) -> None:
    """Rule ``calibrate_gyroscope``."""
    with stage_log(log, "calibrate_gyroscope") as logger:
        cal = wildcards.session
        p = dict(param(params, "calibration"))
        gp = p["gyro_bias"]
        t, g = read_stream(input.gyr, "gyr")
        ta, a = read_stream(input.acc, "acc")
        if len(t) < 2 or not np.isfinite(g).any():
            raise LogError(f"{input.gyr}: no gyroscope samples in the gyro_stationary session")
        g, n_filled = fill_nan_last_valid(g)
        a, _ = fill_nan_last_valid(a)
        a_on_g = np.stack([np.interp(t, ta, a[:, j]) for j in range(3)], 1)
        span = detect_still_span(
            t,
            a_on_g,
            g,
            gp["still_window_s"],
            gp["still_min_s"],
            gp["still_gyro_std_rad_s"],
            gp["still_acc_std_mps2"],
        )
        if span is None:
            span = (float(t[0]), float(t[-1]))
            note = "no still span passed the thresholds; the whole log is used"
            logger.warning("session %s: %s", cal, note)
        else:
            note = "longest still span of the log"
        sel = (t >= span[0]) & (t <= span[1])
        est = gyro_bias(g[sel])
        duration = float(t[-1] - t[0])
        drift_before = integrated_drift_deg(t, g)
        drift_after = integrated_drift_deg(t, g - np.asarray(est["bias_rad_s"]))
        result = {
            "session": cal,
            **est,
            "span_s": list(span),
            "span_note": note,
            "n_samples": int(sel.sum()),
            "nan_filled": n_filled,
            "duration_s": duration,
            "drift_deg_before": drift_before[-1].tolist(),
            "drift_deg_after": drift_after[-1].tolist(),
        }
        logger.info(
            "session %s: bias %s rad/s over %s", cal, np.round(est["bias_rad_s"], 6).tolist(), span
        )
        write_json(
            result, output.json, "calibrate_gyroscope", {"calibration": p}, [input.gyr, input.acc]
        )
        table = pl.DataFrame(
            {
                "axis": list(AXES),
                "bias_rad_s": est["bias_rad_s"],
                "bias_deg_s": np.degrees(est["bias_rad_s"]).tolist(),
                "noise_std_rad_s": est["noise_std_rad_s"],
                "drift_before_deg": drift_before[-1].tolist(),
                "drift_after_deg": drift_after[-1].tolist(),
            }
        )
        write_csv(table, output.csv)
        gyro_figure(t, g, np.asarray(est["bias_rad_s"]), drift_before, drift_after, cal, output.png)
        write_html_page(
            output.html,
            f"Gyroscope calibration: {cal}",
            [gt_table(table, "Gyroscope bias", f"session {cal}", decimals=6)],
            notes=[
                f"Bias = mean rate over {span[0]:.2f}-{span[1]:.2f} s ({note}); drift = integral "
                f"of the rate over the whole {duration:.1f} s log, before and after removing the "
                "bias "
                "(report Figures 4-9..4-12).",
            ],
            images=[Path(output.png).name],
        )


def gyro_figure(t, g, bias, drift_before, drift_after, title, path) -> None:
    """Rates before/after the bias and their integrated drift (Figs 4-9..4-12)."""
    fig, axes = new_figure(11, 7, nrows=2, ncols=2, sharex=True)
    for j, a in enumerate(AXES):
        axes[0, 0].plot(t, np.degrees(g[:, j]), lw=0.6, label=a)
        axes[0, 1].plot(t, np.degrees(g[:, j] - bias[j]), lw=0.6, label=a)
        axes[1, 0].plot(t, drift_before[:, j], label=a)
        axes[1, 1].plot(t, drift_after[:, j], label=a)
    axes[0, 0].set(title="rate (bias present)", ylabel="deg/s")
    axes[0, 1].set(title="rate (bias removed)")
    axes[1, 0].set(title="integrated drift", ylabel="deg", xlabel="t (s)")
    axes[1, 1].set(title="integrated drift, bias removed", xlabel="t (s)")
    for ax in axes.flat:
        ax.legend(loc="upper left", fontsize=8)
        ax.grid(alpha=0.3)
    fig.suptitle(f"Stationary gyroscope {title}")
    save_figure(fig, path)


# --------------------------------------------------------------------------- field observers
def run_calibrate(input, output, params, wildcards, log) -> None:
    """Rule ``calibrate``: one field observer's streams -> ``calibrated.parquet``."""
    with stage_log(log, "calibrate") as logger:
        p = dict(param(params, "calibration"))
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
        mag_cal = gyro_cal = None
        inputs = [input.acc, input.gyr, input.mag, input.validation]
        mag_path, gyro_path = first_file(input, "mag_cal"), first_file(input, "gyro_cal")
        if mag_path:
            mag_cal = json.loads(Path(mag_path).read_text())
            inputs.append(mag_path)
        if gyro_path:
            gyro_cal = json.loads(Path(gyro_path).read_text())
            inputs.append(gyro_path)
        cols, applied = calibrate_streams(acc, gyr, mag, p, mag_cal, gyro_cal)
        applied = {
            "session": wildcards.session,
            "observer": wildcards.observer,
            "calibration_sessions": named,
            **applied,
        }
        if not named.get("magnetometer"):
            applied["magnetometer"]["note"] = (
                "session.yaml names no magnetometer calibration: the magnetometer is used as logged"
            )
        frame = pl.DataFrame(
            {
                "t_s": cols["t_s"],
                **{c: cols["acc"][:, i] for i, c in enumerate(COLUMNS["acc"])},
                **{c: cols["gyr"][:, i] for i, c in enumerate(COLUMNS["gyr"])},
                **{c: cols["mag"][:, i] for i, c in enumerate(COLUMNS["mag"])},
            }
        )
        prov = {"calibration": p, "calibration_sessions": named}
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
