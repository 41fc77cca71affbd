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
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sightline import geodesy
from sightline import quaternion as quat
from sightline.intersect import intersect_ls
from sightline.magnetic import earth_field
from sightline.provenance import write_json
from sightline.sessions.discovery import dump_session_yaml
from sightline.simulate import motion as mo
from sightline.simulate import sensors as se
from sightline.simulate.scenario import STREAMS, distance_m, recording_params
from sightline.simulate.sensorfusion import LogStats, Stream, render_log, write_bytes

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
    kind = rec["motion"]
    if kind in ("tripod", "flat_tripod", "hand", "walk"):
        section = p["tripod"] if kind in ("tripod", "flat_tripod") else p["handheld"]
        h = float(rec.get("height_m", section["height_m"])) - target_height_m
        aim = mo.Aim(
            _placement_enu(rec, h),
            np.zeros(3),
            np.asarray(rec.get("pointing_axis", [0, 0, -1]), float),
        )
        if kind == "walk":
            return mo.walk(rng, t, aim, _placement_enu(rec["toward"], h), p["walk"], section)
        return (mo.handheld if kind == "hand" else mo.static_aim)(rng, t, aim, section)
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


@dataclass(frozen=True)
class _Recording:
    """What the streams of one recording are drawn from."""

    rec: Mapping[str, Any]  # the recording spec
    p: Mapping[str, Any]  # resolved model parameters
    motion: mo.Motion
    origin: tuple[float, float, float]  # (lat_deg, lon_deg, alt_m) of the ENU origin
    field_enu_uT: NDArray  # (3,) the Earth's field at the origin
    g_mps2: float  # normal gravity at the origin
    biases: se.ImuBiases
    t0_ms: int  # the log's first stamp

    @property
    def duration_s(self) -> float:
        return float(self.rec["duration_s"])

    def rng(self, name: str) -> np.random.Generator:
        return rng_for(self.rec["seed"], name)


def _start_stamp_ms(rec: Mapping[str, Any], lg: Mapping[str, Any]) -> int:
    """The stamp (ms) of ``t_s = 0``: the configured UTC start, or a random time since boot."""
    if lg["time_base"] == "unix":
        return _unix_ms(lg["start_utc"])
    lo, hi = lg["boot_age_range_s"]
    return int(rng_for(rec["seed"], "boot").uniform(lo, hi) * 1000.0)


def _imu_stream(r: _Recording, tag: str) -> Stream:
    """The ``ACC``, ``GYR`` or ``MAG`` samples of the recording at jittered instants."""
    rng = r.rng(f"sensor_{tag}")
    lg, b = r.p["log"], r.biases
    sp = r.p[{"ACC": "accelerometer", "GYR": "gyroscope", "MAG": "magnetometer"}[tag]]
    t = se.sample_instants(rng, r.duration_s, sp["rate_hz"], lg["jitter_ms"], lg["drop_prob"])
    if tag == "ACC":
        v = se.accelerometer(rng, r.motion, t, r.g_mps2, b.acc_bias_mps2, sp)
    elif tag == "GYR":
        v = se.gyroscope(rng, r.motion, t, r.origin[0], b.gyr_bias_rad_s, sp)
    else:
        v = se.magnetometer(rng, r.motion, t, r.field_enu_uT, b.hard_iron_uT, b.soft_iron, sp)
    stamps = _stamps(t, r.t0_ms)
    if tag == "ACC":
        stamps = stamps + int(lg["acc_clock_offset_ms"])
    return Stream(tag, stamps, v)


def _gps_stream(r: _Recording, errors: se.GpsErrors) -> tuple[Stream, NDArray, NDArray]:
    """The ``GPS`` fixes (lat, lon, alt) and their instants (s) and ENU positions (m)."""
    rng = r.rng("sensor_GPS")
    gp = r.p["gps"]
    n = int(np.floor((r.duration_s - gp["first_fix_s"]) * gp["rate_hz"])) + 1
    t = gp["first_fix_s"] + np.arange(max(n, 0)) / gp["rate_hz"]
    t = np.clip(t + rng.normal(0.0, 0.004, t.size), 0.0, r.duration_s)
    enu = se.gps(rng, r.motion, t, errors, gp)
    llh = geodesy.enu_to_geodetic(enu, *r.origin)
    return Stream("GPS", _stamps(t, r.t0_ms), llh, double=True), t, enu


def _rounded(values: NDArray, digits: int) -> list:
    return np.round(values, digits).tolist()


def _truth_series(m: mo.Motion, origin: tuple[float, float, float]) -> dict[str, list]:
    """The true motion at :data:`TRUTH_RATE_HZ`: position (ENU, geodetic), pointing, aim."""
    step = int(round(mo.GRID_HZ / TRUTH_RATE_HZ))
    idx = np.arange(0, m.t_s.size, step)
    pos = m.pos_enu_m[idx]
    llh = geodesy.enu_to_geodetic(pos, *origin)
    az, el = _pointing(m, m.q[idx])
    aim_az, aim_el = geodesy.enu_to_azel(m.aim_enu[idx])
    aim_ok = np.isfinite(m.aim_enu[idx, 0])

    def aimed(angles: NDArray) -> list[float | None]:
        return [round(float(a), 6) if ok else None for a, ok in zip(angles, aim_ok, strict=True)]

    return {
        "t_s": _rounded(m.t_s[idx], 6),
        "e_m": _rounded(pos[:, 0], 6),
        "n_m": _rounded(pos[:, 1], 6),
        "u_m": _rounded(pos[:, 2], 6),
        "lat_deg": _rounded(llh[:, 0], 10),
        "lon_deg": _rounded(llh[:, 1], 10),
        "alt_m": _rounded(llh[:, 2], 6),
        "azimuth_deg": _rounded(az, 6),
        "elevation_deg": _rounded(el, 6),
        "aim_azimuth_deg": aimed(aim_az),
        "aim_elevation_deg": aimed(aim_el),
        **{c: _rounded(m.q[idx, i], 9) for i, c in enumerate(("qw", "qx", "qy", "qz"))},
    }


def _truth_aim(m: mo.Motion) -> dict[str, Any]:
    """``aim`` (the oracle line of sight) and ``pointing_mean`` of an aimed recording, or {}."""
    aimed = np.isfinite(m.aim_enu[:, 0])
    if not aimed.any():
        return {}
    u_nom = -m.nominal_pos_enu_m / np.linalg.norm(m.nominal_pos_enu_m)
    naz, nel = geodesy.enu_to_azel(u_nom)
    mean_dir = quat.rotate(m.q[aimed], np.broadcast_to(m.pointing_axis, (int(aimed.sum()), 3)))
    maz, mel = geodesy.enu_to_azel(mean_dir.mean(axis=0))
    return {
        "aim": {
            "azimuth_deg": float(naz),
            "elevation_deg": float(nel),
            "note": "direction from position to the target: the oracle line of sight",
        },
        "pointing_mean": {
            "azimuth_deg": float(maz),
            "elevation_deg": float(mel),
            "aimed_from_s": float(m.t_s[aimed][0]),
            "aimed_to_s": float(m.t_s[aimed][-1]),
            "note": "mean direction of the pointing axis while aimed (realised, with jitter)",
        },
    }


def _log_stats(lg: Mapping[str, Any], t0_ms: int, stats: LogStats) -> dict[str, Any]:
    """What the log writer did (truth file ``log_stats``)."""
    return {
        "time_base": lg["time_base"],
        "t0_stamp_ms": t0_ms,
        "lines": stats.lines,
        "nan_samples": stats.nan_samples,
        "repeated_stamps": stats.repeated_stamps,
        "duplicate_lines": stats.duplicate_lines,
        "out_of_order_lines": stats.out_of_order_lines,
        "truncated_last_line": stats.truncated_last_line,
        "note": "truth t_s = (stamp_ms - t0_stamp_ms) / 1000",
    }


def _truth(
    r: _Recording,
    stats: LogStats,
    gps_err: se.GpsErrors,
    fixes: tuple[NDArray, NDArray] | None,
) -> dict[str, Any]:
    """The recording's truth record: placement, realised errors, the true motion series."""
    m, b = r.motion, r.biases
    nominal_llh = geodesy.enu_to_geodetic(m.nominal_pos_enu_m, *r.origin)
    gps: dict[str, Any] = {
        "bias_enu_m": gps_err.bias_enu_m.tolist(),
        "sigma_enu_m": gps_err.sigma_enu_m.tolist(),
    }
    if fixes is not None:
        t, enu = fixes
        err = enu - se._interp(m.t_s, m.pos_enu_m, t)
        gps["realised_mean_error_enu_m"] = err.mean(axis=0).tolist()
        gps["realised_std_enu_m"] = err.std(axis=0).tolist()
        gps["n_fixes"] = int(t.size)
    return {
        "log": r.rec["log"],
        "motion": r.rec["motion"],
        "seed": r.rec["seed"],
        "duration_s": r.duration_s,
        "pointing_axis": m.pointing_axis.tolist(),
        "position": {
            "lat_deg": float(nominal_llh[0]),
            "lon_deg": float(nominal_llh[1]),
            "alt_m": float(nominal_llh[2]),
            "enu_m": m.nominal_pos_enu_m.tolist(),
            "note": "where the phone is held or mounted (for a walk: its starting point)",
        },
        "gravity_mps2": r.g_mps2,
        "biases": {
            "accelerometer_mps2": b.acc_bias_mps2.tolist(),
            "gyroscope_rad_s": b.gyr_bias_rad_s.tolist(),
            "magnetometer_hard_iron_uT": b.hard_iron_uT.tolist(),
            "magnetometer_soft_iron": b.soft_iron.tolist(),
        },
        "gps": gps,
        "log_stats": _log_stats(r.p["log"], r.t0_ms, stats),
        "series": _truth_series(m, r.origin),
        **_truth_aim(m),
    }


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
    r = _Recording(
        rec,
        p,
        build_motion(rec, p, target_height_m),
        origin,
        earth_field(lat0, lon0, alt0, date).enu_uT,
        se.normal_gravity(lat0, alt0),
        se.draw_biases(rng_for(p["phone"]["seed"], "phone"), rng_for(rec["seed"], "biases"), p),
        _start_stamp_ms(rec, p["log"]),
    )
    gps_err = se.draw_gps_errors(r.rng("gps_errors"), p["gps"])
    wanted = rec.get("streams", list(STREAMS))
    streams: list[Stream] = []
    fixes = None
    for tag in (s for s in STREAMS if s in wanted):
        if tag == "GPS":
            stream, t, enu = _gps_stream(r, gps_err)
            fixes = (t, enu)
        else:
            stream = _imu_stream(r, tag)
        streams.append(stream)
    data, stats = render_log(r.rng("log"), streams, p["log"])
    return data, _truth(r, stats, gps_err, fixes), r.motion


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
    text = header + dump_session_yaml(spec)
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
