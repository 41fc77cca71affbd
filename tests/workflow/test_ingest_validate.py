"""The ingest rules through snakemake: good sessions complete, bad ones fail alone, clearly.

Runs a copy of the repository whose Snakefile includes only ``common.smk``, ``sessions.smk``,
``io.smk`` and ``validation.smk``, on a temporary ``raw/`` with: a good field test, a
calibration session, a session whose ``session.yaml`` is invalid, a field test whose
observer B has no MAG, and two field tests failing the early checks (a calibration session
that does not exist; no date, no declination and no fallback).
"""

from __future__ import annotations

import hashlib
import json
import shutil
import subprocess
import sys
from pathlib import Path

import polars as pl
import pytest
from support import TEST_DATA

from sightline import failures
from sightline.provenance import read_provenance

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("workflow_ingest_validate")]

SF = TEST_DATA / "sensorfusion"
FIELD = (
    "kind: field_test\n"
    "date: '2018-08-20'\n"
    "observers:\n"
    "  A: {{log: {a}, pointing_axis: [0, 0, -1]}}\n"
    "  B: {{log: {b}, pointing_axis: [0, 0, -1]}}\n"
)


def _session(raw: Path, name: str, yaml_text: str, logs: dict[str, Path]) -> None:
    folder = raw / name
    folder.mkdir(parents=True)
    (folder / "session.yaml").write_text(yaml_text)
    for dst, src in logs.items():
        shutil.copy(src, folder / dst)


def _digest(folder: Path) -> dict[str, str]:
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


@pytest.fixture(scope="module")
def run(tmp_path_factory, repo_root: Path):
    dst = tmp_path_factory.mktemp("ingest_wf")
    for name in ("Snakefile", "workflow", "config", "data"):
        src = repo_root / name
        if src.is_dir():
            shutil.copytree(src, dst / name, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy2(src, dst / name)
    lines = (dst / "Snakefile").read_text().splitlines(keepends=True)
    keep = [
        ln
        for ln in lines
        if not ln.startswith("include:")
        or any(f"{name}.smk" in ln for name in ("common", "sessions", "io", "validation"))
    ]
    (dst / "Snakefile.ingest").write_text("".join(keep))
    raw = dst / "raw"
    nogyro = SF / "no_gyro.txt"
    _session(raw, "good", FIELD.format(a="A.txt", b="B.txt"), {"A.txt": nogyro, "B.txt": nogyro})
    _session(
        raw,
        "cal",
        "kind: magnetometer_sweep\nlog: sweep.txt\n",
        {"sweep.txt": SF / "acc_offset_2p17.txt"},
    )
    _session(raw, "badyaml", "kind: field_tset\nlog: x.txt\n", {"x.txt": nogyro})
    _session(
        raw,
        "nomag",
        FIELD.format(a="A.txt", b="B.txt"),
        {"A.txt": nogyro, "B.txt": SF / "gps_only_unix.txt"},
    )
    _session(
        raw,
        "nocal",
        FIELD.format(a="A.txt", b="B.txt") + "calibration: {magnetometer: nope}\n",
        {"A.txt": nogyro, "B.txt": nogyro},
    )
    _session(
        raw,
        "nodate",
        FIELD.format(a="A.txt", b="B.txt").replace("date: '2018-08-20'\n", ""),
        {"A.txt": nogyro, "B.txt": nogyro},
    )
    before = _digest(raw)
    proc = subprocess.run(
        # --force-use-threads: run jobs in threads of one process (no interpreter per job)
        [
            sys.executable,
            "-m",
            "snakemake",
            "-s",
            "Snakefile.ingest",
            "--cores",
            "1",
            "-k",
            "--force-use-threads",
        ],
        cwd=dst,
        capture_output=True,
        text=True,
        timeout=900,
    )
    return dst, proc, before


def test_failures_are_reported_and_others_complete(run):
    """A failing session's outputs are failure records (stage, message); the run succeeds."""
    dst, proc, _ = run
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-4000:]
    inter = dst / "intermediate"
    for path in (
        "good/A/validation.json",
        "good/B/validation.json",
        "cal/main/validation.json",
        "nomag/A/validation.json",
        "good/session.json",
    ):
        assert (inter / path).is_file(), path
        assert failures.read(inter / path) is None, path
    nomag = failures.read(inter / "nomag/B/validation.json")
    assert nomag["failed_stage"] == "validate" and nomag["session"] == "nomag"
    assert "raw/nomag/B.txt: no magnetometer (MAG) stream" in nomag["error"]
    bad = failures.read(inter / "badyaml/session.json")
    assert bad["failed_stage"] == "check_session"
    assert "key 'kind': expected one of" in bad["error"] and "badyaml/session.yaml" in bad["error"]
    # every output of the failed job is a record, none is a half-written result
    html = dst / "reports/sessions/nomag/validation_B.html"
    assert failures.read(html)["failed_stage"] == "validate"
    assert "no magnetometer (MAG) stream" in (inter / "nomag/B/logs/validate.log").read_text()
    for early, text in (
        ("nocal", "raw/nocal/session.yaml: key 'calibration.magnetometer': no session 'nope'"),
        ("nodate", "raw/nodate/session.yaml: key 'date': absent"),
    ):  # failed at check_session: no stage job ran
        record = failures.read(inter / early / "session.json")
        assert record["failed_stage"] == "check_session" and text in record["error"], record
        assert not (inter / early / "A").exists()


def test_artifacts_follow_the_contract(run):
    dst, _, _ = run
    obs = dst / "intermediate" / "good" / "A"
    report = json.loads((obs / "validation.json").read_text())
    assert report["usable"] and report["gyroscope_present"] is False
    assert report["provenance"]["stage"] == "validate"
    # the code that made it: the modules the validate stage runs, by SHA-256, and no others
    code = report["provenance"]["code"]
    assert "workflow/sightline/adapters/validation.py" in code
    assert "workflow/sightline/validation/streams.py" in code
    assert all(len(digest) == 64 for digest in code.values())
    assert not any(k.startswith("workflow/sightline/field/") for k in code), sorted(code)
    for s in ("acc", "gyr", "mag", "gps", "ori"):
        streams = pl.read_parquet(obs / "streams" / f"{s}.parquet")
        validated = pl.read_parquet(obs / "validated" / f"{s}.parquet")
        assert streams.columns[:3] == ["line", "t_raw", "t_s"] == validated.columns[:3]
        assert read_provenance(obs / "validated" / f"{s}.parquet")["stage"] == "validate"
    assert pl.read_parquet(obs / "validated" / "gyr.parquet").height == 0
    rejected = pl.read_parquet(obs / "rejected.parquet")
    assert rejected.columns == ["stream", "line", "reason", "action", "text"]
    assert (dst / "reports/sessions/good/validation_A.html").is_file()
    assert (dst / "reports/sessions/good/validation_A.csv").is_file()
    cal = json.loads((dst / "intermediate/cal/main/validation.json").read_text())
    assert cal["clock"]["streams"]["acc"]["status"] == "corrected"
    cal_rej = pl.read_parquet(dst / "intermediate/cal/main/rejected.parquet")
    texts = cal_rej.filter(pl.col("reason") == "clock_offset_corrected")["text"]
    assert texts.str.contains("\tACC\t").all()  # source text of each repaired line


def test_raw_files_are_never_modified(run):
    dst, _, before = run
    assert _digest(dst / "raw") == before
