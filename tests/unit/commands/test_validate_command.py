"""``sightline validate``: summary per stream and exit codes 0 / 1 / 2."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from support import REPO_ROOT, TEST_DATA

from sightline.cli import main

DATA = TEST_DATA
SF = DATA / "sensorfusion"


@pytest.fixture
def session(tmp_path):
    """A field-test folder with two copies of the no-gyroscope log."""
    folder = tmp_path / "t1"
    folder.mkdir()
    for o in ("A", "B"):
        shutil.copy(SF / "no_gyro.txt", folder / f"{o}.txt")
    (folder / "session.yaml").write_text(
        "kind: field_test\n"
        "date: '2018-08-20'\n"
        "observers:\n"
        "  A: {log: A.txt, pointing_axis: [0, 0, -1]}\n"
        "  B: {log: B.txt, format: sensorfusion, pointing_axis: [0, 0, -1]}\n"
        "window_s: [0, 2]\n"
    )
    return folder


def test_usable_log_exits_0_and_prints_streams(capsys):
    assert main(["validate", str(SF / "no_gyro.txt")]) == 0
    out = capsys.readouterr().out
    assert "no_gyro.txt (sensorfusion, field_test): USABLE" in out
    for word in ("stream", "rate_hz", "span_s", "nan_%", "acc", "mag", "gps", "no gyroscope"):
        assert word in out
    assert "rejected by reason: none" in out


def test_unusable_log_exits_1_with_reasons(capsys):
    assert main(["validate", str(SF / "pitfalls.txt")]) == 1
    out = capsys.readouterr().out
    assert "NOT USABLE" in out
    assert "dropped:unknown_tag 1" in out and "dropped:truncated_last_line 1" in out
    assert "dropped:duplicate 1" in out
    assert "lines earlier than a previous line (across streams): 3" in out
    assert "problem: " in out and "at least 50 needed" in out


def test_kind_and_window_options(capsys):
    argv = ["validate", str(SF / "gps_only_unix.txt")]
    assert main(argv) == 1
    assert main([*argv, "--kind", "gps_static"]) == 0
    assert main([*argv, "--kind", "gps_static", "--window", "10", "20"]) == 1
    assert "outside the log" in capsys.readouterr().out


def test_session_folder(session, capsys):
    assert main(["validate", str(session)]) == 0
    out = capsys.readouterr().out
    assert out.count("USABLE") == 2 and "B.txt (sensorfusion, field_test)" in out


def test_bad_session_yaml_exits_1(session, capsys):
    (session / "session.yaml").write_text("kind: field_tset\n")
    assert main(["validate", str(session)]) == 1
    assert "key 'kind': expected one of" in capsys.readouterr().out


def test_a_hostile_sibling_or_fifo_session_yaml_exits_1_at_once(session, capsys):
    """A FIFO session.yaml is refused unopened; an alias bomb beside it costs nothing."""
    bomb = session.parent / "bomb"
    bomb.mkdir()
    (bomb / "session.yaml").write_text(
        "a: &a [x, x, x]\n"
        + "".join(f"{n}: &{n} [*{p}, *{p}, *{p}]\n" for p, n in zip("ab", "bc", strict=True))
    )
    assert main(["validate", str(session)]) == 0  # its sibling does not hold it up
    assert main(["validate", str(bomb)]) == 1
    assert "anchors and aliases" in capsys.readouterr().out
    (session / "session.yaml").unlink()
    os.mkfifo(session / "session.yaml")
    assert main(["validate", str(session)]) == 1
    assert "a FIFO (named pipe), not a regular file" in capsys.readouterr().out


def test_early_checks_exit_1_naming_the_key(session, tmp_path, capsys, monkeypatch):
    """A missing calibration session, and no way to find the declination, fail before any stage."""
    monkeypatch.chdir(tmp_path)  # no config/config.yaml here: built-in defaults
    yaml_path = session / "session.yaml"
    text = yaml_path.read_text()
    yaml_path.write_text(text + "calibration: {magnetometer: nope}\n")
    assert main(["validate", "t1"]) == 1
    out = capsys.readouterr().out
    assert "t1/session.yaml: key 'calibration.magnetometer': no session 'nope' (no folder" in out
    (tmp_path / "nope").mkdir()
    (tmp_path / "nope" / "sweep.txt").write_text("1000\tMAG\t20\t0\t-40\n")
    (tmp_path / "nope" / "session.yaml").write_text("kind: magnetometer_sweep\nlog: sweep.txt\n")
    assert main(["validate", "t1"]) == 0  # a sibling session folder
    capsys.readouterr()
    yaml_path.write_text(text.replace("date: '2018-08-20'\n", ""))
    assert main(["validate", str(session)]) == 1
    out = capsys.readouterr().out
    assert "t1/session.yaml: key 'date': absent" in out and "NOT USABLE" in out
    cfg = tmp_path / "cfg.yaml"
    full = yaml.safe_load((REPO_ROOT / "config" / "config.yaml").read_text())
    full["fusion"]["declination_fallback_deg"] = -14.0
    cfg.write_text(yaml.safe_dump(full))
    assert main(["validate", "--config", str(cfg), str(session)]) == 0


def test_references_are_found_in_the_configured_raw_dir(session, tmp_path, capsys):
    """A new recording outside raw/ may name the calibration sessions already in raw/."""
    yaml_path = session / "session.yaml"
    yaml_path.write_text(yaml_path.read_text() + "calibration: {magnetometer: mag_sweep_clean}\n")
    cfg = tmp_path / "cfg.yaml"
    full = yaml.safe_load((REPO_ROOT / "config" / "config.yaml").read_text())
    full["paths"]["raw_dir"] = str(REPO_ROOT / "raw")
    cfg.write_text(yaml.safe_dump(full))
    assert main(["validate", "--config", str(cfg), str(session)]) == 0
    full["paths"]["raw_dir"] = str(tmp_path / "empty")
    cfg.write_text(yaml.safe_dump(full))
    assert main(["validate", "--config", str(cfg), str(session)]) == 1
    assert "no session 'mag_sweep_clean'" in capsys.readouterr().out


def test_binary_and_wrong_format_exit_1(tmp_path, capsys):
    blob = tmp_path / "photo.jpg"
    blob.write_bytes(b"\xff\xd8\xff\x00\x01" * 100)
    assert main(["validate", str(blob)]) == 1
    assert "binary" in capsys.readouterr().out
    assert main(["validate", "--format", "gnsslogger", str(SF / "no_gyro.txt")]) == 1
    assert "format 'gnsslogger' was given" in capsys.readouterr().out


def test_usage_errors_exit_2(tmp_path, capsys):
    assert main(["validate", str(tmp_path / "missing.txt")]) == 2
    assert "no such file" in capsys.readouterr().err
    assert main(["validate"]) == 2
    assert main(["validate", "--format", "matlab", str(SF / "no_gyro.txt")]) == 2
    bad = tmp_path / "c.yaml"
    bad.write_text("[: not yaml")
    assert main(["validate", "--config", str(bad), str(SF / "no_gyro.txt")]) == 2


def test_config_validation_section_is_used_and_checked(tmp_path, capsys):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("validation:\n  min_samples: {acc: 100000}\n")
    assert main(["validate", "--config", str(cfg), str(SF / "no_gyro.txt")]) == 1
    assert "at least 100000 needed" in capsys.readouterr().out
    cfg.write_text("validation:\n  min_sample: {acc: 1}\n")
    assert main(["validate", "--config", str(cfg), str(SF / "no_gyro.txt")]) == 2
    assert "unknown key(s) ['min_sample']" in capsys.readouterr().err
    cfg.write_text("validation:\n  gap_threshold_s: .nan\n")
    assert main(["validate", "--config", str(cfg), str(SF / "no_gyro.txt")]) == 2
    assert "key 'validation.gap_threshold_s': expected a finite number" in capsys.readouterr().err


def test_json_output(capsys):
    assert main(["validate", "--json", str(SF / "acc_offset_2p17.txt")]) == 0
    reports = json.loads(capsys.readouterr().out)
    assert reports[0]["clock"]["streams"]["acc"]["power_of_two"] == 17


def test_console_script_runs():
    exe = Path(sys.executable).with_name("sightline")
    res = subprocess.run(
        [str(exe), "validate", str(SF / "no_gyro.txt")], capture_output=True, text=True, check=False
    )
    assert res.returncode == 0 and "USABLE" in res.stdout
