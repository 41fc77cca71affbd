"""Session discovery, session.yaml validation and per-session config merge."""

from __future__ import annotations

import copy
import os
from pathlib import Path

import pytest
import yaml
from support import REPO_ROOT

from sightline.errors import ConfigError, SessionError
from sightline.sessions import discovery
from sightline.sessions.checks import calibration_reference, declination_problem
from sightline.sessions.discovery import (
    MAX_YAML_DEPTH,
    deep_merge,
    discover_sessions,
    load_schema,
    load_session,
    read_bounded,
    read_yaml,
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


# ---------------------------------------------------------------- hostile session.yaml files
# Issue #20: each case below stopped or hung planning for every session before; each now
# fails its session alone, quickly, naming the file and key.
BOMB = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{n}: &{n} [*{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}]\n"
    for p, n in zip("abcdefgh", "bcdefghi", strict=True)
)


def error_of(raw: Path, name: str, text: str, **kw) -> str:
    make(raw, name, text, **kw)
    session = load_session(raw / name)
    assert not session.ok
    return session.error


def test_an_alias_bomb_is_refused_without_expanding_it(tmp_path):
    text = FIELD + BOMB.replace("a:", "zz:", 1)
    error = error_of(tmp_path, "bomb", text)
    assert str(tmp_path / "bomb" / "session.yaml") in error and "aliases" in error


def test_an_anchor_alone_is_refused(tmp_path):
    error = error_of(tmp_path, "anchor", FIELD.replace("pairing: elapsed", "pairing: &p elapsed"))
    assert "anchors and aliases" in error and "line 17, column 10" in error


@pytest.mark.parametrize("depth", [MAX_YAML_DEPTH + 1, 5000, 200_000])
def test_deep_nesting_is_refused_without_recursion(tmp_path, depth):
    text = FIELD + "description2: " + "[" * depth + "]" * depth + "\n"
    error = error_of(tmp_path, f"deep{depth}", text)
    assert f"nested deeper than {MAX_YAML_DEPTH} levels" in error or (
        "not valid YAML: exceeded maximum nesting depth" in error  # libyaml's scanner: 1000
    )


def test_nesting_within_the_bound_is_read(tmp_path):
    path = tmp_path / "ok.yaml"
    inner = MAX_YAML_DEPTH - 1  # inside the top-level mapping
    path.write_text("a: " + "[" * inner + "]" * inner + "\n")
    value = read_yaml(path)["a"]
    for _ in range(inner - 1):
        (value,) = value
    assert value == []


def test_an_impossible_date_names_the_key(tmp_path):
    error = error_of(tmp_path, "date", FIELD.replace("2018-08-20", "2018-02-30"))
    assert "key 'date'" in error and "'2018-02-30' is not a calendar date" in error


def test_a_date_stays_the_text_as_written(tmp_path):
    make_calibrations(tmp_path)
    make(tmp_path, "t90", FIELD)
    assert load_session(tmp_path / "t90").spec["date"] == "2018-08-20"


def test_a_value_that_cannot_be_built_names_its_key_and_line(tmp_path):
    text = FIELD.replace("clock_offset_s: 0", "clock_offset_s: !!float abc")
    error = error_of(tmp_path, "tag", text)
    assert "key 'observers.A.clock_offset_s'" in error and "line 12, column 21" in error
    assert "'abc'" in error


def test_integer_observer_ids_name_the_key(tmp_path):
    text = FIELD.replace("  A:\n", "  1:\n").replace("  B:\n", "  2:\n")
    error = error_of(tmp_path, "ints", text)
    assert "key 'observers.1': a key must be text, got the int 1" in error


def test_mixed_integer_and_letter_ids_do_not_break_sorting(tmp_path):
    error = error_of(tmp_path, "mixed", FIELD.replace("  A:\n", "  1:\n"))
    assert "key 'observers.1'" in error


def test_an_id_ending_in_a_newline_is_refused(tmp_path):
    error = error_of(tmp_path, "nl", FIELD.replace("  A:\n", '  "A\\n":\n'))
    assert "key 'observers.A\n'" in error and "is not an id" in error
    text = FIELD.replace("magnetometer: mag_sweep_clean", 'magnetometer: "mag_sweep_clean\\n"')
    assert "key 'calibration.magnetometer'" in error_of(tmp_path, "nl2", text)


def test_a_folder_name_ending_in_a_newline_is_refused(tmp_path):
    make(tmp_path, "bad\n", FIELD)
    assert "must use only letters" in load_session(tmp_path / "bad\n").error


def test_a_fifo_session_yaml_is_never_opened(tmp_path):
    folder = tmp_path / "fifo"
    folder.mkdir()
    os.mkfifo(folder / "session.yaml")
    found = discover_sessions(tmp_path)
    assert "a FIFO (named pipe), not a regular file" in found["fifo"].error


def test_a_link_to_a_device_or_outside_the_folder_is_refused(tmp_path):
    folder = tmp_path / "zero"
    folder.mkdir()
    (folder / "session.yaml").symlink_to("/dev/zero")
    error = discover_sessions(tmp_path)["zero"].error
    assert error.startswith(f"{folder / 'session.yaml'}: a symbolic link to /dev/zero, outside")
    with pytest.raises(SessionError, match="a character device, not a regular file"):
        read_bounded(Path("/dev/zero"), 100)


def test_a_link_inside_the_folder_is_followed(tmp_path):
    make_calibrations(tmp_path)
    folder = make(tmp_path, "t90", "")
    (folder / "real.yaml").write_text(FIELD)
    (folder / "session.yaml").unlink()
    (folder / "session.yaml").symlink_to("real.yaml")
    assert load_session(folder).ok


def test_a_session_folder_linked_from_outside_raw_is_refused(tmp_path):
    outside = make(tmp_path / "elsewhere", "t90", FIELD)
    raw = tmp_path / "raw"
    make_calibrations(raw)
    (raw / "t90").symlink_to(outside)
    error = discover_sessions(raw)["t90"].error
    assert "session folder: a symbolic link to" in error and "outside its folder" in error
    assert discover_sessions(raw)["mag_sweep_clean"].ok


def test_a_session_yaml_over_the_size_limit_is_refused(tmp_path, config):
    make_calibrations(tmp_path)
    make(tmp_path, "big", FIELD + "#" * 2000 + "\n")
    error = load_session(tmp_path / "big", max_bytes=1000).error
    assert "over the limit of 1000 bytes (limits.session_yaml_max_bytes" in error
    config["limits"]["session_yaml_max_bytes"] = 1000
    found = discover_sessions(tmp_path, config, load_schema("config.schema.json"))
    assert "limits.session_yaml_max_bytes" in found["big"].error
    assert found["mag_sweep_clean"].ok
    assert discover_sessions(tmp_path)["big"].ok  # the default limit: 1 MB


def test_a_file_growing_past_the_limit_is_cut_off(tmp_path, monkeypatch):
    path = tmp_path / "grows.yaml"
    path.write_text("a: 1\n" * 100)
    real_lstat = os.lstat
    monkeypatch.setattr(
        discovery.os,
        "lstat",
        lambda p: os.stat_result((*real_lstat(p)[:6], 10, *real_lstat(p)[7:])),
    )
    with pytest.raises(SessionError, match="larger than the limit of 100 bytes"):
        read_bounded(path, 100)


@pytest.mark.parametrize(
    ("edit", "key"),
    [
        (("lat: 42.4890544777778, lon: -71.8867415611111", "lat: .nan, lon: .nan"), "target.lat"),
        (("pairing: elapsed", "pairing_tolerance_s: .nan"), "pairing_tolerance_s"),
        (("gap_threshold_s: 1.0", "gap_threshold_s: .inf"), "params.validation.gap_threshold_s"),
        (("window_s: [5, 65]", "window_s: [5, .inf]"), "window_s[1]"),
    ],
)
def test_nan_and_infinities_name_the_key(tmp_path, edit, key):
    error = error_of(tmp_path, "nan", FIELD.replace(*edit))
    assert f"key '{key}': expected a finite number" in error


def test_a_fifo_log_or_a_log_linked_outside_fails_the_check(tmp_path):
    folder = make(tmp_path, "fifo", FIELD, logs=("B.txt",))
    os.mkfifo(folder / "A.txt")
    error = load_session(folder).error
    assert "key 'observers.A.log'" in error and "a FIFO (named pipe)" in error
    secret = tmp_path / "secret.txt"
    secret.write_text("private\n")
    folder = make(tmp_path, "link", FIELD, logs=("B.txt",))
    (folder / "A.txt").symlink_to(secret)
    error = load_session(folder).error
    assert error.startswith(f"{folder / 'session.yaml'}: key 'observers.A.log': ")
    assert f"a symbolic link to {secret}, outside its folder" in error


def test_an_unforeseen_exception_fails_that_session_alone(tmp_path, config, monkeypatch):
    make_calibrations(tmp_path)
    make(tmp_path, "t90", FIELD)
    make(tmp_path, "t91", FIELD)

    def boom(sessions, raw_dir, session, fallback):
        if session == "t91":
            raise TypeError("unforeseen")
        return []

    monkeypatch.setattr(discovery, "early_problems", boom)
    found = discover_sessions(tmp_path, config, load_schema("config.schema.json"))
    assert found["t90"].ok
    assert found["t91"].error.endswith("session.yaml: cannot be checked: TypeError: unforeseen")


def test_not_valid_yaml_names_line_and_column(tmp_path):
    error = error_of(tmp_path, "syntax", "kind: [field_test\n")
    assert "line 2, column 1: not valid YAML" in error


def test_not_utf8_is_named(tmp_path):
    folder = tmp_path / "latin"
    folder.mkdir()
    (folder / "session.yaml").write_bytes(b"kind: caf\xe9\n")
    assert "cannot be read as UTF-8" in load_session(folder).error


def test_python_tags_are_refused(tmp_path):
    error = error_of(tmp_path, "py", FIELD + "x: !!python/name:os.system\n")
    assert "key 'x'" in error and "could not determine a constructor" in error


def test_written_session_yaml_has_no_aliases_and_reads_back(tmp_path):
    axis = [0, 0, -1]  # the same list twice: a plain dumper would write &id001 / *id001
    spec = {
        "kind": "field_test",
        "observers": {"A": {"pointing_axis": axis}, "B": {"pointing_axis": axis}},
    }
    text = discovery.dump_session_yaml(spec)
    assert "&" not in text and "*" not in text
    (tmp_path / "s.yaml").write_text(text)
    assert read_yaml(tmp_path / "s.yaml") == spec


def test_too_many_observers_fail_before_the_schema(tmp_path, config):
    """2000 observers in a 43 KB session.yaml kept planning busy for more than 5 minutes."""
    make_calibrations(tmp_path)
    many = "".join(f"  o{i}: {{log: A.txt}}\n" for i in range(2000))
    make(tmp_path, "many", FIELD.split("observers:")[0] + "observers:\n" + many, logs=("A.txt",))
    found = discover_sessions(tmp_path, config, load_schema("config.schema.json"))
    assert "key 'observers': 2000 observers, over the limit of 16" in found["many"].error
    assert "limits.observers_max_count" in found["many"].error
    assert found["mag_sweep_clean"].ok
    make(tmp_path, "three", FIELD.replace("  B:\n", "  C: {log: A.txt}\n  B:\n"))
    assert load_session(tmp_path / "three").ok
    error = load_session(tmp_path / "three", max_observers=2).error
    assert "3 observers, over the limit of 2" in error


def test_a_file_of_too_many_values_is_refused_while_parsing(tmp_path):
    """300,000 numbers fit in 1 MB; the schema checks would take seconds to refuse them."""
    numbers = ", ".join(["1"] * (discovery.MAX_YAML_NODES + 10))
    error = error_of(
        tmp_path, "many_values", FIELD.replace("window_s: [5, 65]", f"window_s: [{numbers}]")
    )
    assert f"more than {discovery.MAX_YAML_NODES} values" in error and "line 18" in error


def test_a_long_value_is_quoted_short_in_a_schema_message():
    problems = schema_errors(
        {"kind": "gps_static", "window_s": [1] * 5000}, load_schema("session.schema.yaml")
    )
    (too_long,) = [p for p in problems if "window_s" in p]
    assert too_long.endswith("more characters) is too long") and len(too_long) < 400
