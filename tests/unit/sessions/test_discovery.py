"""Session discovery, session.yaml validation and per-session config merge."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml
from support import REPO_ROOT

from sightline.errors import ConfigError
from sightline.sessions.checks import calibration_reference, declination_problem
from sightline.sessions.discovery import (
    deep_merge,
    discover_sessions,
    load_schema,
    load_session,
    schema_errors,
    session_config,
)

REPO = REPO_ROOT

FIELD = """\
kind: field_test
description: 90 degree test
date: 2018-08-20
target: {lat: 42.4890544777778, lon: -71.8867415611111, alt_m: 611.0}
declination_deg: -14.3
observers:
  A:
    log: A.txt
    format: sensorfusion
    pointing_axis: [0, 0, -1]
    surveyed: {distance_m: 30.48, bearing_deg: 180}
    clock_offset_s: 0
  B:
    log: B.txt
    pointing_axis: [0, 0, -1]
    surveyed: {distance_m: 29.8704, bearing_deg: 270}
pairing: elapsed
window_s: [5, 65]
calibration: {magnetometer: mag_sweep_clean, gyroscope: gyro_stationary}
params:
  validation: {gap_threshold_s: 1.0}
"""


def make(raw: Path, name: str, text: str, logs=("A.txt", "B.txt")) -> Path:
    folder = raw / name
    folder.mkdir(parents=True)
    (folder / "session.yaml").write_text(text)
    for log in logs:
        (folder / log).write_text("1000\tACC\t0\t0\t9.8\n")
    return folder


def make_calibrations(raw: Path) -> None:
    """The two calibration sessions FIELD names."""
    make(raw, "mag_sweep_clean", "kind: magnetometer_sweep\nlog: sweep.txt\n", ["sweep.txt"])
    make(raw, "gyro_stationary", "kind: gyro_stationary\nlog: still.txt\n", ["still.txt"])


@pytest.fixture
def config():
    return yaml.safe_load((REPO / "config" / "config.yaml").read_text())


def test_every_folder_with_session_yaml_is_a_session(tmp_path):
    make(tmp_path, "t90", FIELD)
    make_calibrations(tmp_path)
    (tmp_path / "not_a_session").mkdir()
    found = discover_sessions(tmp_path)
    assert list(found) == ["gyro_stationary", "mag_sweep_clean", "t90"]
    assert all(s.ok for s in found.values())
    t90 = found["t90"]
    assert t90.kind == "field_test" and t90.observers() == ["A", "B"]
    assert t90.spec["date"] == "2018-08-20"  # unquoted YAML date read as the ISO string
    assert t90.log_path("B") == tmp_path / "t90" / "B.txt"
    cal = found["mag_sweep_clean"]
    assert cal.observers() == ["main"]
    assert cal.observer_spec("main") == {"log": "sweep.txt"}


def test_missing_raw_dir_has_no_sessions(tmp_path):
    assert discover_sessions(tmp_path / "nope") == {}


@pytest.mark.parametrize(
    ("edit", "expected"),
    [
        (
            lambda s: s.replace("kind: field_test", "kind: field_tset"),
            "key 'kind': expected one of",
        ),
        (lambda s: s + "colour: red\n", "unknown key(s) ['colour']"),
        (lambda s: s.replace("pairing: elapsed", "pairing: gps"), "key 'pairing'"),
        (lambda s: s.replace("lat: 42.4890544777778", "lat: 142.0"), "key 'target.lat'"),
        (lambda s: s.replace("distance_m: 30.48", "distance_m: -3"), "observers.A.surveyed"),
        (lambda s: s.replace("format: sensorfusion", "format: matlab"), "observers.A.format"),
        (lambda s: s.replace("log: B.txt", "log: C.txt"), "key 'observers.B.log': log file"),
        (lambda s: s.replace("window_s: [5, 65]", "window_s: [65, 5]"), "start < end"),
        (lambda s: s.replace("date: 2018-08-20", "date: 20 Aug"), "key 'date'"),
        (lambda s: s.replace("log: A.txt", "log: ../A.txt"), "observers.A.log"),
        (
            lambda s: s.replace(
                "[0, 0, -1]\n    surveyed: {distance_m: 30",
                "[0, 0, 0]\n    surveyed: {distance_m: 30",
            ),
            "non-zero",
        ),
        (lambda s: s + "  : bad: yaml: [\n", "not valid YAML"),
        (lambda s: "- just\n- a list\n", "expected a mapping"),
    ],
)
def test_session_yaml_errors_name_file_key_and_expectation(tmp_path, edit, expected):
    make(tmp_path, "t90", edit(FIELD))
    session = discover_sessions(tmp_path)["t90"]
    assert not session.ok
    assert str(tmp_path / "t90" / "session.yaml") in session.error
    assert expected in session.error


def test_calibration_kinds_need_their_keys(tmp_path):
    make(tmp_path, "g", "kind: gps_static\nlog: m.txt\n", ["m.txt"])
    make(tmp_path, "m", "kind: magnetometer_sweep\n", [])
    found = discover_sessions(tmp_path)
    assert "truth" in found["g"].error
    assert "log" in found["m"].error


def test_bad_folder_name(tmp_path):
    folder = make(tmp_path, "bad name", FIELD)
    assert "must use only letters" in load_session(folder).error


@pytest.mark.parametrize("name", ["<script>A.txt", "A{x}.txt"])
def test_log_names_snakemake_reads_as_placeholders_fail_that_session(tmp_path, name):
    make(tmp_path, "t", FIELD.replace("log: A.txt", f"log: '{name}'"), [name, "B.txt"])
    make(tmp_path, "ok", FIELD)
    make_calibrations(tmp_path)
    found = discover_sessions(tmp_path)
    assert found["ok"].ok, found["ok"].error
    assert "key 'observers.A.log'" in found["t"].error
    assert "placeholders" in found["t"].error and repr(name) in found["t"].error


def test_non_utf8_session_yaml(tmp_path):
    folder = make(tmp_path, "t", FIELD)
    (folder / "session.yaml").write_bytes(b"kind: \xff\xfe\n")
    assert "UTF-8" in load_session(folder).error


def test_csv_folder_log_is_allowed(tmp_path):
    text = FIELD.replace("log: A.txt\n    format: sensorfusion", "log: A_csv\n    format: csv")
    folder = make(tmp_path, "t", text)
    (folder / "A_csv").mkdir()
    assert load_session(folder).ok
    folder2 = make(tmp_path, "t2", text.replace("format: csv", "format: gnsslogger"))
    (folder2 / "A_csv").mkdir()
    assert "only the csv format" in load_session(folder2).error


def test_session_params_merge_and_errors(tmp_path, config):
    make(tmp_path, "t90", FIELD)
    schema = load_schema("config.schema.json")
    session = discover_sessions(tmp_path)["t90"]
    merged = session_config(config, session, schema)
    assert merged["validation"]["gap_threshold_s"] == 1.0
    assert merged["validation"]["mag_max_uT"] == config["validation"]["mag_max_uT"]
    assert config["validation"]["gap_threshold_s"] == 0.5  # the config itself is untouched
    bad = copy.deepcopy(session)
    bad.spec["params"] = {"validation": {"gap_threshold_s": -1}}
    with pytest.raises(ConfigError, match="gap_threshold_s"):
        session_config(config, bad, schema)
    bad.spec["params"] = {"nonsense": {}}
    with pytest.raises(ConfigError, match="unknown config section"):
        session_config(config, bad, schema)
    bad.spec["params"] = {"limits": {"session_yaml_max_bytes": 10**12}}
    with pytest.raises(ConfigError, match="'params.limits': a session cannot change"):
        session_config(config, bad, schema)


def test_bad_params_fail_that_session_only_at_discovery(tmp_path, config):
    make(tmp_path, "good", FIELD)
    make_calibrations(tmp_path)
    make(tmp_path, "bad", FIELD.replace("gap_threshold_s: 1.0", "gap_threshold_s: -1"))
    found = discover_sessions(tmp_path, config, load_schema("config.schema.json"))
    assert found["good"].ok
    assert not found["bad"].ok and "params" in found["bad"].error


def test_schema_helpers():
    assert deep_merge({"a": {"b": 1, "c": 2}}, {"a": {"b": 3}}) == {"a": {"b": 3, "c": 2}}
    problems = schema_errors({"kind": "nope"}, load_schema("session.schema.yaml"))
    assert problems and "expected one of" in problems[0]


def test_the_config_file_passes_its_schema(config):
    assert schema_errors(config, load_schema("config.schema.json")) == []


# ----------------------------------------------------------------- early checks
SCHEMA = load_schema("config.schema.json")
NO_DECLINATION = FIELD.replace("declination_deg: -14.3\n", "")


def test_a_missing_calibration_session_fails_the_field_test_only(tmp_path, config):
    make_calibrations(tmp_path)
    make(tmp_path, "good", FIELD)
    make(tmp_path, "x", FIELD.replace("magnetometer: mag_sweep_clean", "magnetometer: nope"))
    found = discover_sessions(tmp_path, config, SCHEMA)
    assert found["good"].ok and found["mag_sweep_clean"].ok
    assert found["x"].error == (
        f"{tmp_path}/x/session.yaml: key 'calibration.magnetometer': no session 'nope' "
        f"(no folder {tmp_path}/nope with a session.yaml)"
    )


@pytest.mark.parametrize(
    ("calibration", "expected"),
    [
        ("{magnetometer: gyro_stationary}", "session gyro_stationary is a gyro_stationary, "),
        ("{gyroscope: mag_sweep_clean}", "expected a gyro_stationary"),
        ("{gps: nope}", "key 'calibration.gps': no session 'nope'"),
        ("{magnetometer: broken}", "session broken is invalid ("),
    ],
)
def test_wrong_or_invalid_calibration_references(tmp_path, calibration, expected):
    make_calibrations(tmp_path)
    make(tmp_path, "broken", "kind: magnetometer_sweep\n", [])
    text = FIELD.replace(
        "calibration: {magnetometer: mag_sweep_clean, gyroscope: gyro_stationary}",
        f"calibration: {calibration}",
    )
    make(tmp_path, "t", text)
    found = discover_sessions(tmp_path)
    assert not found["t"].ok and expected in found["t"].error
    assert f"{tmp_path}/t/session.yaml" in found["t"].error


def test_no_date_no_declination_no_fallback_fails(tmp_path, config):
    make_calibrations(tmp_path)
    make(tmp_path, "nodate", NO_DECLINATION.replace("date: 2018-08-20\n", ""))
    make(tmp_path, "dated", NO_DECLINATION)  # WMM at the GPS fixes on that date
    make(tmp_path, "given", FIELD.replace("date: 2018-08-20\n", ""))  # declination_deg given
    found = discover_sessions(tmp_path, config, SCHEMA)
    assert found["dated"].ok and found["given"].ok
    err = found["nodate"].error
    assert err.startswith(f"{tmp_path}/nodate/session.yaml: key 'date': absent")
    assert "declination_deg" in err and "fusion.declination_fallback_deg" in err


def test_a_fallback_in_the_config_or_params_is_enough(tmp_path, config):
    make_calibrations(tmp_path)
    text = NO_DECLINATION.replace("date: 2018-08-20\n", "")
    make(
        tmp_path,
        "own",
        text.replace("params:\n", "params:\n  fusion: {declination_fallback_deg: -14.0}\n"),
    )
    make(tmp_path, "plain", text)
    found = discover_sessions(tmp_path, config, SCHEMA)
    assert found["own"].ok and not found["plain"].ok
    config["fusion"]["declination_fallback_deg"] = -14.0
    assert discover_sessions(tmp_path, config, SCHEMA)["plain"].ok


def test_a_date_outside_the_model_fails_even_with_a_fallback():
    spec = {"kind": "field_test", "date": "2031-05-01"}
    problem = declination_problem(spec, "raw/t/session.yaml", fallback_deg=-14.0)
    assert problem.startswith("raw/t/session.yaml: key 'date': date 2031-05-01: outside")
    bad_day = declination_problem({"kind": "field_test", "date": "2018-02-30"}, "s.yaml", None)
    assert bad_day.startswith("s.yaml: key 'date': day is out of range")
    assert declination_problem({"kind": "gps_static"}, "s.yaml", None) is None
    assert declination_problem({"kind": "field_test", "declination_deg": 0.0}, "s", None) is None


def test_calibration_reference_returns_the_usable_id(tmp_path):
    make_calibrations(tmp_path)
    make(tmp_path, "t", FIELD)
    found = discover_sessions(tmp_path)
    assert calibration_reference(found, "raw", "t", "magnetometer") == ("mag_sweep_clean", None)
    assert calibration_reference(found, "raw", "t", "gps") == (None, None)
