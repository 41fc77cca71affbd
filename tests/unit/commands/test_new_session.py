"""``sightline new-session``: a session folder from logs, or a refusal naming the log (exit 1)."""

from __future__ import annotations

import gzip
import hashlib
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from support import REPO_ROOT, TEST_DATA

from sightline.cli import main
from sightline.sessions.discovery import load_session

RAW = REPO_ROOT / "raw"
A_LOG = RAW / "wachusett_90_tripod" / "A.txt.gz"
B_LOG = RAW / "wachusett_90_tripod" / "B.txt.gz"
SF = TEST_DATA / "sensorfusion"
CONFIG = ["--config", str(REPO_ROOT / "config" / "config.yaml")]
#: 2018-08-20T23:59:58Z in ms: the logs' first fix is on the 20th, later ones on the 21st
UNIX_MS = 1534809598000 - 5000007


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _unix_log(path: Path, shift_ms: int = 0) -> Path:
    """``no_gyro.txt`` (boot-time stamps) moved onto Unix time: a log whose GPS gives a date."""
    lines = []
    for line in (SF / "no_gyro.txt").read_text().splitlines():
        stamp, rest = line.split("\t", 1)
        lines.append(f"{int(stamp) + UNIX_MS + shift_ms}\t{rest}")
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture
def pair(tmp_path) -> tuple[Path, Path]:
    """Two small usable logs on Unix time (fast to validate)."""
    return _unix_log(tmp_path / "p1.txt"), _unix_log(tmp_path / "p2.txt", shift_ms=20)


def _new(*args: object) -> int:
    return main(["new-session", *map(str, args), *CONFIG])


def test_bundled_logs_make_a_session_the_pipeline_accepts(tmp_path, capsys):
    before = (_digest(A_LOG), _digest(B_LOG), A_LOG.stat().st_mtime_ns)
    folder = tmp_path / "raw" / "my_test"
    code = _new(
        folder,
        A_LOG,
        B_LOG,
        "--date",
        "2018-08-20",
        "--target",
        "42.4890544777778,-71.8867415611111,612.5",
        "--window",
        5,
        65,
        "--pointing-axis",
        "back_camera",
    )
    assert code == 0, capsys.readouterr().err
    session = load_session(folder)
    assert session.ok, session.error
    spec = session.spec
    assert spec["kind"] == "field_test" and spec["date"] == "2018-08-20"
    assert spec["target"] == {"lat": 42.4890544777778, "lon": -71.8867415611111, "alt_m": 612.5}
    assert spec["window_s"] == [5.0, 65.0] and spec["pairing"] == "elapsed"
    assert spec["observers"]["A"] == {
        "log": "A.txt.gz",
        "format": "sensorfusion",
        "pointing_axis": [0.0, 0.0, -1.0],
    }
    # copied byte for byte; the originals untouched
    assert _digest(folder / "A.txt.gz") == before[0] and _digest(folder / "B.txt.gz") == before[1]
    assert (_digest(A_LOG), _digest(B_LOG), A_LOG.stat().st_mtime_ns) == before
    assert main(["validate", str(folder), *CONFIG]) == 0


def test_date_from_the_first_gps_fix_in_utc(tmp_path, capsys):
    a = _unix_log(tmp_path / "phone1.txt")
    b = _unix_log(tmp_path / "phone2.txt", shift_ms=5000)  # starts on 2018-08-21 UTC
    folder = tmp_path / "t_date"
    assert _new(folder, a, b, "--names", "north,south") == 0
    out = capsys.readouterr().out
    spec = yaml.safe_load((folder / "session.yaml").read_text())
    assert spec["date"] == "2018-08-20"
    assert "first GPS fix" in out and "phone1.txt" in out and "2018-08-21" in out
    assert sorted(spec["observers"]) == ["north", "south"]
    assert spec["observers"]["south"]["log"] == "south.txt"
    assert "pointing_axis" not in spec["observers"]["north"]  # config default applies
    assert "phone1.txt (north)" in spec["description"]
    # --date wins over the GPS time
    assert _new(tmp_path / "t_date2", a, b, "--date", "2019-01-02") == 0
    assert load_session(tmp_path / "t_date2").spec["date"] == "2019-01-02"


def test_clock_pairing_needs_overlapping_logs(tmp_path, capsys):
    a = _unix_log(tmp_path / "a.txt")
    b = _unix_log(tmp_path / "b.txt", shift_ms=1000)
    assert _new(tmp_path / "ok", a, b, "--pairing", "clock") == 0
    assert load_session(tmp_path / "ok").spec["pairing"] == "clock"
    late = _unix_log(tmp_path / "late.txt", shift_ms=3_600_000)
    capsys.readouterr()
    assert _new(tmp_path / "no", a, late, "--pairing", "clock") == 1
    err = capsys.readouterr().err
    assert "do not overlap in time" in err and "late.txt" in err and "observer B" in err
    assert not (tmp_path / "no").exists()
    # elapsed pairing aligns each log on its own start: the same logs are fine
    assert _new(tmp_path / "elapsed", a, late) == 0


@pytest.mark.parametrize(
    ("logs", "message"),
    [
        (["p1"], "two or more logs"),
        (["p1", Path("/nonexistent/B.txt")], "observer B: log /nonexistent/B.txt does not exist"),
        (["p1", "p1"], "the same log is given twice"),
        (["p1", SF / "gps_only_unix.txt"], "gps_only_unix.txt cannot serve a field test"),
        ([SF / "pitfalls.txt", "p1"], "observer A: "),
    ],
)
def test_logs_that_cannot_make_a_field_test_exit_1(tmp_path, capsys, pair, logs, message):
    folder = tmp_path / "bad"
    logs = [pair[0] if log == "p1" else log for log in logs]
    assert _new(folder, *logs, "--date", "2018-08-20") == 1
    err = capsys.readouterr().err
    assert message in err and "nothing was written" in err
    assert not folder.exists()


def test_unknown_format_names_the_log(tmp_path, capsys, pair):
    blob = tmp_path / "photo.jpg"
    blob.write_bytes(b"\xff\xd8\xff\x00\x01" * 100)
    text = tmp_path / "notes.txt"
    text.write_text("went to the hill\nphones were cold\n")
    for bad in (blob, text):
        assert _new(tmp_path / "x", pair[0], bad) == 1
        err = capsys.readouterr().err
        assert f"observer B: {bad}" in err
    assert not (tmp_path / "x").exists()


def test_missing_stream_is_named(tmp_path, capsys, pair):
    no_mag = tmp_path / "no_mag.txt"
    no_mag.write_text(
        "".join(
            line + "\n"
            for line in (SF / "no_gyro.txt").read_text().splitlines()
            if "\tMAG\t" not in line
        )
    )
    assert _new(tmp_path / "x", pair[0], no_mag, "--date", "2018-08-20") == 1
    err = capsys.readouterr().err
    assert "no_mag.txt" in err and "no magnetometer (MAG) stream" in err


def test_boot_time_logs_need_a_date(tmp_path, capsys):
    assert _new(tmp_path / "x", A_LOG, B_LOG) == 1
    assert "give --date" in capsys.readouterr().err
    cfg = tmp_path / "config.yaml"
    cfg.write_text("fusion: {declination_fallback_deg: -14.0}\n")
    assert (
        main(["new-session", str(tmp_path / "y"), str(A_LOG), str(B_LOG), "--config", str(cfg)])
        == 0
    )
    assert "date" not in load_session(tmp_path / "y").spec


def test_existing_folder_refused_unless_force_and_nothing_deleted(tmp_path, capsys, pair):
    folder = tmp_path / "t"
    folder.mkdir()
    (folder / "notes.md").write_text("keep me\n")
    args = (folder, *pair)
    assert _new(*args) == 1
    assert "already holds notes.md" in capsys.readouterr().err
    assert sorted(p.name for p in folder.iterdir()) == ["notes.md"]
    assert _new(*args, "--force") == 0
    assert (folder / "notes.md").read_text() == "keep me\n"
    assert load_session(folder).ok
    assert _new(*args) == 1  # now it holds a session.yaml
    assert _new(*args, "--force", "--target", "42.5,-71.9") == 0
    assert load_session(folder).spec["target"] == {"lat": 42.5, "lon": -71.9}


def test_logs_already_in_the_folder_are_used_in_place(tmp_path):
    folder = tmp_path / "field_day"
    folder.mkdir()
    for name, src in (("sensorLog_1.txt.gz", A_LOG), ("sensorLog_2.txt.gz", B_LOG)):
        shutil.copy(src, folder / name)
    logs = [folder / "sensorLog_1.txt.gz", folder / "sensorLog_2.txt.gz"]
    assert _new(folder, *logs, "--date", "2018-08-20") == 0
    spec = load_session(folder).spec
    assert spec["observers"]["A"]["log"] == "sensorLog_1.txt.gz"
    assert sorted(p.name for p in folder.iterdir()) == [
        "sensorLog_1.txt.gz",
        "sensorLog_2.txt.gz",
        "session.yaml",
    ]


def test_options_per_observer_and_calibration(tmp_path, capsys, pair):
    raw = tmp_path / "raw"
    shutil.copytree(RAW / "mag_sweep_clean", raw / "mag_sweep_clean")
    folder = raw / "t"
    base = (folder, *pair)
    axes = ("--pointing-axis", "top_edge", "--pointing-axis=-1,0,0")
    assert _new(*base, *axes, "--calibration", "magnetometer=mag_sweep_clean") == 0
    spec = load_session(folder).spec
    assert spec["observers"]["A"]["pointing_axis"] == [0.0, 1.0, 0.0]
    assert spec["observers"]["B"]["pointing_axis"] == [-1.0, 0.0, 0.0]
    assert spec["calibration"] == {"magnetometer": "mag_sweep_clean"}
    shutil.rmtree(folder)
    capsys.readouterr()
    for bad, message in (
        (("--calibration", "gyroscope=mag_sweep_clean"), "needs kind gyro_stationary"),
        (("--calibration", "magnetometer=nope"), "no session"),
        (("--pointing-axis", "0,0,0"), "--pointing-axis"),
        (
            (
                "--pointing-axis",
                "top_edge",
                "--pointing-axis",
                "top_edge",
                "--pointing-axis",
                "top_edge",
            ),
            "once per log",
        ),
        (("--names", "A,A"), "must differ"),
        (("--names", "A,B C"), "are not ids"),
        (("--target", "42.5"), "LAT,LON"),
        (("--date", "2018-02-30"), "YYYY-MM-DD"),
        (("--window", "10", "5"), "--window"),
    ):
        assert _new(*base, *bad) == 1, bad
        assert message in capsys.readouterr().err, bad
        assert not folder.exists()


def test_bad_session_id_is_refused(tmp_path, capsys, pair):
    assert _new(tmp_path / "my test", *pair) == 1
    assert "session id 'my test'" in capsys.readouterr().err


def test_gzip_and_per_stream_csv_logs(tmp_path):
    """Any supported layout: a gzip log and a folder of per-stream CSV files."""
    gz = tmp_path / "u.txt.gz"
    gz.write_bytes(gzip.compress(_unix_log(tmp_path / "u.txt").read_bytes()))
    csv_dir = tmp_path / "csvlog"
    csv_dir.mkdir()
    rows = [line.split("\t") for line in (SF / "no_gyro.txt").read_text().splitlines()]
    heads = {
        "ACC": "t_ms,ax_mps2,ay_mps2,az_mps2",
        "MAG": "t_ms,mx_uT,my_uT,mz_uT",
        "GPS": "t_ms,lat_deg,lon_deg,alt_m",
    }
    for tag, head in heads.items():
        body = [",".join([str(int(r[0]) + UNIX_MS), *r[2:]]) for r in rows if r[1] == tag]
        (csv_dir / f"{tag.lower()}.csv").write_text(head + "\n" + "\n".join(body) + "\n")
    folder = tmp_path / "mixed"
    assert _new(folder, gz, csv_dir) == 0
    spec = load_session(folder).spec
    assert spec["observers"]["A"] == {"log": "A.txt.gz", "format": "sensorfusion"}
    assert spec["observers"]["B"] == {"log": "B", "format": "csv"}
    assert (folder / "B" / "gps.csv").is_file()


def test_help_lists_the_command(capsys):
    assert main(["--help"]) == 0
    assert "new-session" in capsys.readouterr().out
    assert main(["new-session", "--help"]) == 0
    assert "--pointing-axis" in capsys.readouterr().out


def test_console_script(tmp_path, pair):
    exe = Path(sys.executable).with_name("sightline")
    res = subprocess.run(
        [str(exe), "new-session", str(tmp_path / "two"), *map(str, pair), *CONFIG],
        capture_output=True,
        text=True,
        check=False,
    )
    assert res.returncode == 0, res.stderr
    assert "wrote" in res.stdout and load_session(tmp_path / "two").ok
