"""Simulate a whole session: every recording's log, the ``session.yaml``, the truth file.

The ENU frame of the simulation (and of the truth file) has its origin at the target, the
aimed point ``target_height_m`` above the site's ground point (``site``); the ground is taken
as level at the site's height. Each recording is a pure function of its own spec, the
resolved model parameters, the site and the date, so the same recording spec in two
scenarios (the report reused observer B's recordings across tests) gives identical bytes.
"""

from __future__ import annotations

import datetime as dt
import zlib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray

from sightline import geodesy
from sightline import quaternion as quat
from sightline.intersect import intersect_ls
from sightline.magnetic import earth_field
from sightline.provenance import write_json
from sightline.simulate import motion as mo
from sightline.simulate import sensors as se
from sightline.simulate.scenario import STREAMS, distance_m, recording_params
from sightline.simulate.sensorfusion import Stream, render_log, write_bytes

#: Rate of the time series stored in the truth file, Hz.
TRUTH_RATE_HZ = 5.0


def rng_for(seed: int, name: str) -> np.random.Generator:
    """An independent, named random stream of a seed (stable when components are added)."""
    return np.random.default_rng([int(seed), zlib.crc32(name.encode())])


def _placement_enu(spec: Mapping[str, Any], height_above_target_m: float) -> NDArray:
    en = geodesy.surveyed_position_enu(distance_m(spec), float(spec["bearing_deg"]))
    return np.array([en[0], en[1], height_above_target_m])


def build_motion(rec: Mapping[str, Any], p: Mapping[str, Any], target_height_m: float) -> mo.Motion:
    """True motion of one recording (see :mod:`sightline.simulate.motion`)."""
    rng = rng_for(rec["seed"], "motion")
    t = mo.grid(float(rec["duration_s"]))
    axis = np.asarray(rec.get("pointing_axis", [0, 0, -1]), float)
    target = np.zeros(3)
    kind = rec["motion"]
    if kind in ("tripod", "flat_tripod"):
        h = float(rec.get("height_m", p["tripod"]["height_m"]))
        pos = _placement_enu(rec, h - target_height_m)
        return mo.static_aim(rng, t, pos, target, axis, p["tripod"])
    if kind == "hand":
        h = float(rec.get("height_m", p["handheld"]["height_m"]))
        return mo.handheld(
            rng, t, _placement_enu(rec, h - target_height_m), target, axis, p["handheld"]
        )
    if kind == "walk":
        h = float(rec.get("height_m", p["handheld"]["height_m"]))
        start = _placement_enu(rec, h - target_height_m)
        toward = _placement_enu(rec["toward"], h - target_height_m)
        return mo.walk(rng, t, start, toward, target, axis, p["walk"], p["handheld"])
    offset = np.asarray(rec.get("offset_enu_m", [0.0, 0.0, 0.0]), float)
    if kind == "sweep":
        h = float(rec.get("height_m", 1.2))
        return mo.sweep(rng, t, offset + np.array([0.0, 0.0, h - target_height_m]))
    h = float(rec.get("height_m", 0.01))
    heading = float(rec.get("heading_deg", rng.uniform(0.0, 360.0)))
    return mo.lying(rng, t, offset + np.array([0.0, 0.0, h - target_height_m]), heading)


def _stamps(t_s: NDArray, t0_ms: int) -> NDArray[np.int64]:
    return t0_ms + np.floor(t_s * 1000.0).astype(np.int64)


def _unix_ms(utc: str) -> int:
    when = dt.datetime.fromisoformat(utc.replace("Z", "+00:00"))
    return int(round(when.timestamp() * 1000.0))


def _pointing(m: mo.Motion, q: NDArray) -> tuple[NDArray, NDArray]:
    return geodesy.enu_to_azel(
        quat.rotate(q, np.broadcast_to(m.pointing_axis, q.shape[:-1] + (3,)))
    )


def simulate_recording(
    rec: Mapping[str, Any],
    p: Mapping[str, Any],
    origin: tuple[float, float, float],
    date: str,
    target_height_m: float,
) -> tuple[bytes, dict[str, Any], mo.Motion]:
    """One recording: the log's bytes (uncompressed), its truth record and its true motion.

    Parameters
    ----------
    rec : the recording spec (scenario ``recordings.<name>``)
    p : resolved model parameters (defaults <- scenario model <- recording model)
    origin : (lat_deg, lon_deg, alt_m) of the ENU origin (the target)
    date : ISO date, for the World Magnetic Model
    target_height_m : height of the target above the ground, m
    """
    lat0, lon0, alt0 = origin
    field = earth_field(lat0, lon0, alt0, date)
    g = se.normal_gravity(lat0, alt0)
    m = build_motion(rec, p, target_height_m)
    duration = float(rec["duration_s"])
    lg = p["log"]
    streams_wanted = rec.get("streams", list(STREAMS))

    biases = se.draw_biases(rng_for(p["phone"]["seed"], "phone"), rng_for(rec["seed"], "biases"), p)
    gps_err = se.draw_gps_errors(rng_for(rec["seed"], "gps_errors"), p["gps"])
    if lg["time_base"] == "unix":
        t0_ms = _unix_ms(lg["start_utc"])
    else:
        lo, hi = lg["boot_age_range_s"]
        t0_ms = int(rng_for(rec["seed"], "boot").uniform(lo, hi) * 1000.0)

    streams: list[Stream] = []
    gps_fixes = None
    for tag in STREAMS:
        if tag not in streams_wanted:
            continue
        rng = rng_for(rec["seed"], f"sensor_{tag}")
        if tag == "GPS":
            gp = p["gps"]
            n = int(np.floor((duration - gp["first_fix_s"]) * gp["rate_hz"])) + 1
            t = gp["first_fix_s"] + np.arange(max(n, 0)) / gp["rate_hz"]
            t = np.clip(t + rng.normal(0.0, 0.004, t.size), 0.0, duration)
            enu = se.gps(rng, m, t, gps_err, gp)
            gps_fixes = (t, enu)
            llh = geodesy.enu_to_geodetic(enu, lat0, lon0, alt0)
            streams.append(Stream("GPS", _stamps(t, t0_ms), llh, double=True))
            continue
        sec = {"ACC": "accelerometer", "GYR": "gyroscope", "MAG": "magnetometer"}[tag]
        t = se.sample_instants(rng, duration, p[sec]["rate_hz"], lg["jitter_ms"], lg["drop_prob"])
        if tag == "ACC":
            v = se.accelerometer(rng, m, t, g, biases.acc_bias_mps2, p[sec])
        elif tag == "GYR":
            v = se.gyroscope(rng, m, t, lat0, biases.gyr_bias_rad_s, p[sec])
        else:
            v = se.magnetometer(
                rng, m, t, field.enu_uT, biases.hard_iron_uT, biases.soft_iron, p[sec]
            )
        stamps = _stamps(t, t0_ms)
        if tag == "ACC":
            stamps = stamps + int(lg["acc_clock_offset_ms"])
        streams.append(Stream(tag, stamps, v))
    data, stats = render_log(rng_for(rec["seed"], "log"), streams, lg)

    # Truth: the true motion at TRUTH_RATE_HZ, realised errors.
    step = int(round(mo.GRID_HZ / TRUTH_RATE_HZ))
    idx = np.arange(0, m.t_s.size, step)
    pos = m.pos_enu_m[idx]
    llh = geodesy.enu_to_geodetic(pos, lat0, lon0, alt0)
    az, el = _pointing(m, m.q[idx])
    aim_az, aim_el = geodesy.enu_to_azel(m.aim_enu[idx])
    aim_ok = np.isfinite(m.aim_enu[idx, 0])
    nominal_llh = geodesy.enu_to_geodetic(m.nominal_pos_enu_m, lat0, lon0, alt0)
    truth: dict[str, Any] = {
        "log": rec["log"],
        "motion": rec["motion"],
        "seed": rec["seed"],
        "duration_s": duration,
        "pointing_axis": m.pointing_axis.tolist(),
        "position": {
            "lat_deg": float(nominal_llh[0]),
            "lon_deg": float(nominal_llh[1]),
            "alt_m": float(nominal_llh[2]),
            "enu_m": m.nominal_pos_enu_m.tolist(),
            "note": "where the phone is held or mounted (for a walk: its starting point)",
        },
        "gravity_mps2": g,
        "biases": {
            "accelerometer_mps2": biases.acc_bias_mps2.tolist(),
            "gyroscope_rad_s": biases.gyr_bias_rad_s.tolist(),
            "magnetometer_hard_iron_uT": biases.hard_iron_uT.tolist(),
            "magnetometer_soft_iron": biases.soft_iron.tolist(),
        },
        "gps": {
            "bias_enu_m": gps_err.bias_enu_m.tolist(),
            "sigma_enu_m": gps_err.sigma_enu_m.tolist(),
        },
        "log_stats": {
            "time_base": lg["time_base"],
            "t0_stamp_ms": t0_ms,
            "lines": stats.lines,
            "nan_samples": stats.nan_samples,
            "repeated_stamps": stats.repeated_stamps,
            "duplicate_lines": stats.duplicate_lines,
            "out_of_order_lines": stats.out_of_order_lines,
            "truncated_last_line": stats.truncated_last_line,
            "note": "truth t_s = (stamp_ms - t0_stamp_ms) / 1000",
        },
        "series": {
            "t_s": np.round(m.t_s[idx], 6).tolist(),
            "e_m": np.round(pos[:, 0], 6).tolist(),
            "n_m": np.round(pos[:, 1], 6).tolist(),
            "u_m": np.round(pos[:, 2], 6).tolist(),
            "lat_deg": np.round(llh[:, 0], 10).tolist(),
            "lon_deg": np.round(llh[:, 1], 10).tolist(),
            "alt_m": np.round(llh[:, 2], 6).tolist(),
            "azimuth_deg": np.round(az, 6).tolist(),
            "elevation_deg": np.round(el, 6).tolist(),
            "aim_azimuth_deg": [
                round(float(a), 6) if ok else None for a, ok in zip(aim_az, aim_ok, strict=True)
            ],
            "aim_elevation_deg": [
                round(float(a), 6) if ok else None for a, ok in zip(aim_el, aim_ok, strict=True)
            ],
            "qw": np.round(m.q[idx, 0], 9).tolist(),
            "qx": np.round(m.q[idx, 1], 9).tolist(),
            "qy": np.round(m.q[idx, 2], 9).tolist(),
            "qz": np.round(m.q[idx, 3], 9).tolist(),
        },
    }
    if gps_fixes is not None:
        t, enu = gps_fixes
        err = enu - se._interp(m.t_s, m.pos_enu_m, t)
        truth["gps"]["realised_mean_error_enu_m"] = err.mean(axis=0).tolist()
        truth["gps"]["realised_std_enu_m"] = err.std(axis=0).tolist()
        truth["gps"]["n_fixes"] = int(t.size)
    aimed = np.isfinite(m.aim_enu[:, 0])
    if aimed.any():
        u_nom = -m.nominal_pos_enu_m / np.linalg.norm(m.nominal_pos_enu_m)
        naz, nel = geodesy.enu_to_azel(u_nom)
        mean_dir = quat.rotate(m.q[aimed], np.broadcast_to(m.pointing_axis, (int(aimed.sum()), 3)))
        maz, mel = geodesy.enu_to_azel(mean_dir.mean(axis=0))
        truth["aim"] = {
            "azimuth_deg": float(naz),
            "elevation_deg": float(nel),
            "note": "direction from position to the target: the oracle line of sight",
        }
        truth["pointing_mean"] = {
            "azimuth_deg": float(maz),
            "elevation_deg": float(mel),
            "aimed_from_s": float(m.t_s[aimed][0]),
            "aimed_to_s": float(m.t_s[aimed][-1]),
            "note": "mean direction of the pointing axis while aimed (realised, with jitter)",
        }
    return data, truth, m


def session_yaml(scenario: Mapping[str, Any], origin: tuple[float, float, float]) -> dict[str, Any]:
    """The ``session.yaml`` content of a scenario (schema: workflow/schemas/session.schema.yaml)."""
    lat0, lon0, alt0 = origin
    kind = scenario["kind"]
    out: dict[str, Any] = {"kind": kind, "description": scenario["description"].strip()}
    out["date"] = scenario["date"]
    if kind == "field_test":
        out["target"] = {"lat": lat0, "lon": lon0, "alt_m": round(alt0, 4)}
    decl = scenario.get("declination", "wmm")
    if not isinstance(decl, str):
        out["declination_deg"] = float(decl)
    if kind == "field_test":
        observers = {}
        for name, rec in scenario["recordings"].items():
            obs: dict[str, Any] = {"log": rec["log"], "format": "sensorfusion"}
            obs["pointing_axis"] = list(rec.get("pointing_axis", [0, 0, -1]))
            placed = rec["motion"] in ("tripod", "flat_tripod", "hand")
            if rec.get("surveyed", placed):
                obs["surveyed"] = {
                    "distance_m": round(distance_m(rec), 6),
                    "bearing_deg": float(rec["bearing_deg"]),
                }
            observers[name] = obs
        out["observers"] = observers
    else:
        rec = scenario["recordings"]["main"]
        out["log"] = rec["log"]
        out["format"] = "sensorfusion"
        if kind == "gps_static":
            site = scenario["site"]
            out["truth"] = {"lat": float(site["lat"]), "lon": float(site["lon"])}
    for key in ("pairing", "window_s", "calibration"):
        if key in scenario:
            out[key] = scenario[key]
    out["simulated"] = True
    if "paper_ref" in scenario:
        out["paper_ref"] = scenario["paper_ref"]
    return out


def oracle(truths: Mapping[str, Mapping[str, Any]]) -> dict[str, Any] | None:
    """Least-squares intersection of the observers' true lines (true position, true aim)."""
    lines = [(t["position"]["enu_m"], t["aim"]) for t in truths.values() if "aim" in t]
    if len(lines) < 2:
        return None
    pts = np.array([p for p, _ in lines], float)
    dirs = geodesy.azel_to_enu(
        np.array([a["azimuth_deg"] for _, a in lines]),
        np.array([a["elevation_deg"] for _, a in lines]),
    )
    sol = intersect_ls(pts, dirs)
    return {
        "method": "sightline.intersect.intersect_ls of the true positions and true aims",
        "point_enu_m": sol.point_m.tolist(),
        "error_m": float(np.linalg.norm(sol.point_m)),
    }


HEADER = (
    "# SIMULATED session written by `sightline simulate` from {scenario}.\n"
    "# Not a real recording: see the README section 'The bundled data'.\n"
)


def simulate_session(
    scenario: Mapping[str, Any],
    outdir: str | Path,
    truth_path: str | Path,
    scenario_path: str | Path | None = None,
) -> dict[str, Any]:
    """Write the session folder ``outdir`` (logs + session.yaml) and the truth file.

    Returns the truth payload (without provenance).
    """
    outdir = Path(outdir)
    site = scenario["site"]
    target_height = float(scenario.get("target_height_m", 0.0))
    origin = (float(site["lat"]), float(site["lon"]), float(site.get("alt_m", 0.0)) + target_height)
    field = earth_field(*origin, scenario["date"])
    truths: dict[str, Any] = {}
    resolved: dict[str, Any] = {}
    for name, rec in scenario["recordings"].items():
        p = recording_params(scenario, name)
        resolved[name] = p
        data, truth, _ = simulate_recording(rec, p, origin, scenario["date"], target_height)
        write_bytes(outdir / rec["log"], data)
        truths[name] = truth
    spec = session_yaml(scenario, origin)
    header = HEADER.format(
        scenario=Path(scenario_path).as_posix() if scenario_path else "a scenario"
    )
    text = header + yaml.safe_dump(spec, sort_keys=False, default_flow_style=None, width=100)
    (outdir / "session.yaml").write_text(text)
    payload = {
        "session": scenario["session"],
        "simulated": True,
        "kind": scenario["kind"],
        "date": scenario["date"],
        "target": {
            "lat_deg": origin[0],
            "lon_deg": origin[1],
            "alt_m": origin[2],
            "enu_m": [0.0, 0.0, 0.0],
            "height_above_ground_m": target_height,
        },
        "enu_origin": {"lat_deg": origin[0], "lon_deg": origin[1], "alt_m": origin[2]},
        "declination_deg": field.declination_deg,
        "declination_source": "WMM (sightline.magnetic.earth_field) at the target and date",
        "earth_field": {
            "enu_uT": field.enu_uT.tolist(),
            "inclination_deg": field.inclination_deg,
            "intensity_uT": field.intensity_uT,
        },
        "observers" if scenario["kind"] == "field_test" else "recordings": truths,
        "oracle": oracle(truths) if scenario["kind"] == "field_test" else None,
        "params": resolved,
    }
    inputs = [scenario_path] if scenario_path else []
    write_json(
        payload, truth_path, stage="simulate", params={"scenario": dict(scenario)}, inputs=inputs
    )
    return payload
