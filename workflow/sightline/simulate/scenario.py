"""Scenario files of the simulator: loading, defaults, validation.

A scenario (``data/scenarios/<session>.yaml``) describes one session folder to write:

.. code-block:: yaml

    session: wachusett_90_tripod        # folder name under the output directory
    kind: field_test                    # or magnetometer_sweep | gyro_stationary | gps_static
    description: SIMULATED ...          # copied into session.yaml
    date: "2018-08-20"
    paper_ref: deg90_tripod             # optional, copied into session.yaml
    site: {lat: 42.48905, lon: -71.88674, alt_m: 611.0}   # the target's ground point
    target_height_m: 1.524              # the aimed point above the ground (5-ft tripod)
    declination: wmm                    # wmm: no declination_deg in session.yaml; or a number
    pairing: elapsed                    # optional keys copied into session.yaml
    window_s: [5, 65]
    calibration: {magnetometer: mag_sweep_clean, gyroscope: gyro_stationary}
    model: {}                           # overrides of the simulator defaults for every recording
    recordings:                         # observer id -> recording (calibration kinds: one, "main")
      A:
        seed: 9011                      # the recording's random seed
        log: A.txt.gz
        motion: tripod                  # tripod | flat_tripod | hand | walk | sweep | lying
        pointing_axis: [0, 0, -1]
        distance_ft: 100                # where the observer stands (or distance_m)
        bearing_deg: 180                # direction observer -> target, true north
        duration_s: 70
        model: {}                       # overrides for this recording only

Every error magnitude has a default in ``sightline/simulate/defaults.yaml`` (with its source
in the report); ``model:`` blocks override them by the same names.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from sightline.errors import ConfigError
from sightline.sessions.discovery import deep_merge

DEFAULTS_PATH = Path(__file__).with_name("defaults.yaml")
FEET = 0.3048  # metres per international foot

KINDS = ("field_test", "magnetometer_sweep", "gyro_stationary", "gps_static")
MOTIONS = ("tripod", "flat_tripod", "hand", "walk", "sweep", "lying")
STREAMS = ("ACC", "GYR", "MAG", "GPS")

SESSION_KEYS = {
    "session": str,
    "kind": str,
    "description": str,
    "date": str,
    "paper_ref": str,
    "site": dict,
    "target_height_m": (int, float),
    "declination": (str, int, float),
    "pairing": str,
    "window_s": list,
    "calibration": dict,
    "model": dict,
    "recordings": dict,
}
REQUIRED_SESSION = ("session", "kind", "description", "date", "site", "recordings")

RECORDING_KEYS = {
    "seed": int,
    "log": str,
    "motion": str,
    "pointing_axis": list,
    "distance_ft": (int, float),
    "distance_m": (int, float),
    "bearing_deg": (int, float),
    "toward": dict,  # walk: {distance_ft | distance_m, bearing_deg} of the point walked toward
    "height_m": (int, float),
    "heading_deg": (int, float),  # lying: azimuth of the top edge
    "offset_enu_m": list,  # position of a calibration recording relative to the site, m
    "duration_s": (int, float),
    "streams": list,
    "surveyed": bool,  # write a surveyed: block for this observer (default: when placed)
    "model": dict,
}
REQUIRED_RECORDING = ("seed", "log", "motion", "duration_s")


def load_defaults() -> dict[str, Any]:
    """The simulator's default parameters (``defaults.yaml``)."""
    return yaml.safe_load(DEFAULTS_PATH.read_text())


def _check_overrides(where: str, override: Mapping[str, Any], base: Mapping[str, Any]) -> None:
    """Every key of a ``model:`` override must exist in the defaults (recursively)."""
    for key, value in override.items():
        if key not in base:
            raise ConfigError(f"{where}: unknown key '{key}'; expected one of {sorted(base)}")
        if isinstance(base[key], Mapping) and key != "latency_ms":
            if not isinstance(value, Mapping):
                raise ConfigError(f"{where}.{key}: expected a mapping of {sorted(base[key])}")
            _check_overrides(f"{where}.{key}", value, base[key])


def _check_keys(where: str, spec: Any, allowed: Mapping[str, Any], required: tuple) -> None:
    if not isinstance(spec, Mapping):
        raise ConfigError(f"{where}: expected a mapping")
    for key in required:
        if key not in spec:
            raise ConfigError(f"{where}: missing required key '{key}'")
    for key, value in spec.items():
        if key not in allowed:
            raise ConfigError(f"{where}: unknown key '{key}'; expected one of {sorted(allowed)}")
        if not isinstance(value, allowed[key]) or isinstance(value, bool) != (allowed[key] is bool):
            raise ConfigError(f"{where}.{key}: expected {allowed[key]}, got {value!r}")


def validate_scenario(spec: Any, where: str = "scenario") -> dict[str, Any]:
    """Check a parsed scenario; raise ``ConfigError`` naming the key at fault."""
    _check_keys(where, spec, SESSION_KEYS, REQUIRED_SESSION)
    if spec["kind"] not in KINDS:
        raise ConfigError(f"{where}.kind: expected one of {list(KINDS)}, got {spec['kind']!r}")
    defaults = load_defaults()
    _check_overrides(f"{where}.model", spec.get("model", {}), defaults)
    for key in ("lat", "lon"):
        if key not in spec["site"]:
            raise ConfigError(f"{where}.site: missing required key '{key}'")
    decl = spec.get("declination", "wmm")
    if isinstance(decl, str) and decl != "wmm":
        raise ConfigError(f"{where}.declination: expected 'wmm' or a number, got {decl!r}")
    recs = spec["recordings"]
    if spec["kind"] == "field_test" and len(recs) < 2:
        raise ConfigError(f"{where}.recordings: a field test needs two or more observers")
    if spec["kind"] != "field_test" and list(recs) != ["main"]:
        raise ConfigError(f"{where}.recordings: a {spec['kind']} session has one recording, 'main'")
    for name, rec in recs.items():
        rwhere = f"{where}.recordings.{name}"
        _check_keys(rwhere, rec, RECORDING_KEYS, REQUIRED_RECORDING)
        if rec["motion"] not in MOTIONS:
            raise ConfigError(
                f"{rwhere}.motion: expected one of {list(MOTIONS)}, got {rec['motion']!r}"
            )
        bad = sorted(set(rec.get("streams", STREAMS)) - set(STREAMS))
        if bad:
            raise ConfigError(f"{rwhere}.streams: unknown {bad}; expected some of {list(STREAMS)}")
        if rec["motion"] in ("tripod", "flat_tripod", "hand", "walk") and "bearing_deg" not in rec:
            raise ConfigError(
                f"{rwhere}: motion {rec['motion']} needs distance_ft/distance_m and bearing_deg"
            )
        if rec["motion"] == "walk" and "toward" not in rec:
            raise ConfigError(f"{rwhere}: motion walk needs toward: {{distance_ft, bearing_deg}}")
        if rec["duration_s"] <= 0:
            raise ConfigError(f"{rwhere}.duration_s: expected > 0, got {rec['duration_s']}")
        _check_overrides(f"{rwhere}.model", rec.get("model", {}), defaults)
    return dict(spec)


def load_scenario(path: str | Path) -> dict[str, Any]:
    """Read and validate a scenario file; errors name the file and the key."""
    path = Path(path)
    try:
        spec = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError(f"{path}: cannot read scenario: {exc}") from exc
    if isinstance(spec, Mapping) and not isinstance(spec.get("date", ""), str):
        raise ConfigError(f"{path}: key 'date': expected a quoted string \"YYYY-MM-DD\"")
    return validate_scenario(spec, where=str(path))


def recording_params(scenario: Mapping[str, Any], name: str) -> dict[str, Any]:
    """Resolved model parameters of one recording: defaults <- scenario model <- recording model."""
    p = deep_merge(load_defaults(), scenario.get("model", {}))
    return deep_merge(p, scenario["recordings"][name].get("model", {}))


def distance_m(spec: Mapping[str, Any]) -> float:
    """A placement's horizontal distance in metres (``distance_m`` or ``distance_ft``)."""
    if "distance_m" in spec:
        return float(spec["distance_m"])
    return float(spec["distance_ft"]) * FEET


def copy_spec(spec: Mapping[str, Any]) -> dict[str, Any]:
    return copy.deepcopy(dict(spec))
