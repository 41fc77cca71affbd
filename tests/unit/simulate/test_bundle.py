"""The bundled simulated sessions in raw/: complete, labelled, valid, and regenerable."""

from __future__ import annotations

import argparse
import gzip
import json
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from support import REPO_ROOT

from sightline.commands import simulate_bundle
from sightline.sessions.discovery import discover_sessions
from sightline.simulate import load_scenario

REPO = REPO_ROOT
RAW = REPO / "raw"
PAPER = yaml.safe_load((REPO / "data" / "paper_values.yaml").read_text())

FIELD = {
    "wachusett_90_tripod": ("deg90_tripod", "deg90"),
    "wachusett_90_user": ("deg90_user", "deg90"),
    "wachusett_90_flat": ("deg90_flat", "deg90"),
    "wachusett_90_portrait": ("deg90_portrait", "deg90"),
    "wachusett_60_tripod": ("deg60_tripod", "deg60"),
    "wachusett_60_user": ("deg60_user", "deg60"),
    "wachusett_135_tripod": ("deg135_tripod", "deg135"),
    "wachusett_135_user": ("deg135_user", "deg135"),
    "wachusett_dynamic_user": ("dynamic_user", None),
}
CALIBRATION = {
    "mag_sweep_clean": "magnetometer_sweep",
    "mag_sweep_speaker": "magnetometer_sweep",
    "gyro_stationary": "gyro_stationary",
    "gps_static_marker_1": "gps_static",
    "gps_static_marker_2": "gps_static",
}


@pytest.fixture(scope="module")
def sessions():
    return discover_sessions(RAW)


def test_every_bundled_session_is_present_valid_and_labelled(sessions):
    bundled = {**{k: "field_test" for k in FIELD}, **CALIBRATION}
    for sid, kind in bundled.items():
        s = sessions[sid]
        assert s.ok, s.error
        assert s.kind == kind
        assert s.spec["simulated"] is True
        assert "SIMULATED" in s.spec["description"]
        assert (REPO / "data" / "truth" / f"{sid}.json").is_file()
        assert not list(s.folder.glob("*.json"))  # truth stays outside the session folder
        scen = load_scenario(REPO / "data" / "scenarios" / f"{sid}.yaml")
        assert scen["session"] == sid
    for sid, (ref, _) in FIELD.items():
        assert sessions[sid].spec["paper_ref"] == ref
        assert ref in PAPER["field_tests"]["results"]
        assert sessions[sid].spec["calibration"]["magnetometer"] == "mag_sweep_clean"


def test_field_geometry_is_the_reports(sessions):
    target = PAPER["field_tests"]["target"]
    for sid, (_, geom) in FIELD.items():
        spec = sessions[sid].spec
        assert spec["target"]["lat"] == target["lat"] and spec["target"]["lon"] == target["lon"]
        if geom is None:
            assert "surveyed" not in spec["observers"]["A"]  # the walker has no standing point
            continue
        for obs, g in PAPER["field_tests"]["geometry"][geom].items():
            surveyed = spec["observers"][obs]["surveyed"]
            assert surveyed["distance_m"] == pytest.approx(g["distance_ft"] * 0.3048, abs=1e-9)
            assert surveyed["bearing_deg"] == g["bearing_deg"]
    assert sessions["wachusett_90_flat"].spec["observers"]["A"]["pointing_axis"] == [0, 1, 0]
    # the report reused B's recordings (identical B statistics across its tests) and the
    # portrait test is its tripod test; the bundle does the same, byte for byte
    b = {sid: (RAW / sid / "B.txt.gz").read_bytes() for sid in FIELD}
    assert b["wachusett_90_tripod"] == b["wachusett_60_tripod"] == b["wachusett_135_tripod"]
    assert b["wachusett_90_user"] == b["wachusett_60_user"] == b["wachusett_135_user"]
    a = RAW / "wachusett_90_portrait" / "A.txt.gz"
    assert a.read_bytes() == (RAW / "wachusett_90_tripod" / "A.txt.gz").read_bytes()


def test_truth_oracle_hits_the_target():
    for sid in FIELD:
        truth = json.loads((REPO / "data" / "truth" / f"{sid}.json").read_text())
        assert truth["oracle"]["error_m"] < 1e-6
        assert truth["declination_deg"] == pytest.approx(-14.2, abs=0.1)


def _mag(path: Path) -> np.ndarray:
    rows = []
    with gzip.open(path, "rt") as fh:
        for line in fh:
            f = line.split("\t")
            if f[1] == "MAG":
                rows.append([float(x) for x in f[2:5]])
    m = np.array(rows)
    return m[np.isfinite(m).all(axis=1)]


def test_magnetometer_sweeps_look_like_figures_4_2_and_4_4():
    cal = PAPER["magnetometer_calibration"]
    clean = np.ptp(_mag(RAW / "mag_sweep_clean" / "sweep.txt.gz"), axis=0)
    speaker = np.ptp(_mag(RAW / "mag_sweep_speaker" / "sweep.txt.gz"), axis=0)
    assert clean == pytest.approx(cal["clean_sweep"]["range_uT"], rel=0.06)
    assert speaker == pytest.approx(cal["sweep_with_speaker"]["range_uT"], rel=0.06)


def test_bundle_is_small():
    size = sum(p.stat().st_size for p in RAW.rglob("*") if p.is_file())
    assert size < 30e6


def _text(path: Path) -> str:
    data = path.read_bytes()
    return (gzip.decompress(data) if path.suffix == ".gz" else data).decode("utf-8")


def _same_number(a: str, b: str) -> bool:
    """Equal text, or two decimal numbers that differ by at most one unit in the last digit."""
    if a == b:
        return True
    try:
        x, y = float(a), float(b)
    except ValueError:
        return False
    digits = max(len(s.partition(".")[2].partition("e")[0]) for s in (a, b))
    return abs(x - y) <= 1.01 * 10.0**-digits + 1e-12 * max(abs(x), abs(y))


def _assert_same_log(fresh: Path, committed: Path) -> None:
    """Same lines and fields; numbers may differ in the last printed digit (floating point
    differs in the last bit between x86-64 machines: vectorised sin/cos, FMA), nothing else."""
    if fresh.read_bytes() == committed.read_bytes():
        return  # the usual case on any machine
    a, b = _text(fresh).splitlines(), _text(committed).splitlines()
    assert len(a) == len(b), fresh.name
    for n, (la, lb) in enumerate(zip(a, b, strict=True), 1):
        fa, fb = re.split(r"[\t,]", la), re.split(r"[\t,]", lb)
        assert len(fa) == len(fb) and all(map(_same_number, fa, fb)), f"{fresh.name}:{n}"


def _assert_close_json(fresh, committed, where="") -> None:
    if isinstance(committed, dict):
        assert isinstance(fresh, dict) and sorted(fresh) == sorted(committed), where
        for k in committed:
            _assert_close_json(fresh[k], committed[k], f"{where}.{k}")
    elif isinstance(committed, list):
        assert isinstance(fresh, list) and len(fresh) == len(committed), where
        for i, (x, y) in enumerate(zip(fresh, committed, strict=True)):
            _assert_close_json(x, y, f"{where}[{i}]")
    elif isinstance(committed, float):
        assert fresh == pytest.approx(committed, rel=1e-9, abs=1e-9), where
    else:
        assert fresh == committed, where


@pytest.mark.parametrize("sid", ["gps_static_marker_2", "wachusett_90_user"])
def test_regeneration_reproduces_the_committed_bundle(tmp_path, monkeypatch, sid):
    """Regeneration gives the committed bundle: byte for byte on the machine that made it; on
    any other x86-64 machine, the same files up to the last printed digit (truth: 1e-9)."""
    monkeypatch.chdir(REPO)
    parser = argparse.ArgumentParser()
    simulate_bundle.add_arguments(parser)
    args = parser.parse_args(
        [str(tmp_path / "raw"), "--truth-dir", str(tmp_path / "truth"), "--only", sid]
    )
    assert simulate_bundle.run(args) == 0
    fresh = sorted(p.name for p in (tmp_path / "raw" / sid).iterdir())
    assert fresh == sorted(p.name for p in (RAW / sid).iterdir())
    for name in fresh:
        _assert_same_log(tmp_path / "raw" / sid / name, RAW / sid / name)
    committed = json.loads((REPO / "data" / "truth" / f"{sid}.json").read_text())
    regenerated = json.loads((tmp_path / "truth" / f"{sid}.json").read_text())
    # the code fingerprint names the simulator's sources: it changes with any edit to them
    for truth in (committed, regenerated):
        truth["provenance"].pop("code", None)
    _assert_close_json(regenerated, committed)


def test_regeneration_is_byte_identical_on_one_machine(tmp_path, monkeypatch):
    """Two regenerations on the same machine give the same bytes (logs and truth)."""
    monkeypatch.chdir(REPO)
    sid = "gps_static_marker_2"
    outs = []
    for k in range(2):
        parser = argparse.ArgumentParser()
        simulate_bundle.add_arguments(parser)
        out = tmp_path / f"run{k}"
        args = parser.parse_args(
            [str(out / "raw"), "--truth-dir", str(out / "truth"), "--only", sid]
        )
        assert simulate_bundle.run(args) == 0
        outs.append(out)
    for p in sorted(outs[0].rglob("*")):
        if p.is_file():
            assert p.read_bytes() == (outs[1] / p.relative_to(outs[0])).read_bytes(), p.name
