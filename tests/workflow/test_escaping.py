"""Integration: session text with markup is inert in every report, and shows as written.

A small simulated field test, its two calibration sessions, a GPS-on-a-marker session and two
invalid sessions get markup (a script, an ``onerror=`` attribute, an unclosed tag, a Markdown
link with a ``javascript:`` URL) in every free-text field: ``description``, ``paper_ref``, a
log file name, an unknown key and an unknown ``params:`` section (which the error messages
quote). The pipeline builds the field, calibration, validation and GPS pages and the summary,
then the index; no HTML file under ``reports/`` may contain that markup live, every page must
show the text as written, and no CSV text cell may start a spreadsheet formula.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import polars as pl
import pytest
import yaml
from support import HOSTILE_TEXT, REPO_ROOT, copy_repo, live_markup, page_text

from sightline.report.index import write_index
from sightline.report.safe import FORMULA_START
from sightline.report.tables import read_csv
from sightline.sessions.discovery import discover_sessions, load_schema

SNAKEMAKE = REPO_ROOT / ".venv" / "bin" / "snakemake"
SIGHTLINE = REPO_ROOT / ".venv" / "bin" / "sightline"
BUNDLED = "wachusett_90_tripod"
CALIBRATION = ("mag_sweep_clean", "gyro_stationary")
GPS = "gps_static_marker_1"
FIELD = "markup_test"
#: A log file name with the same markup (a file name cannot hold "/"): discovery refuses it
#: (Snakemake would read <...> as a path variable), with an error that quotes it.
BAD_LOG_NAME = HOSTILE_TEXT.replace("/", "") + ".txt"
#: A log file name that is accepted: attribute breakers, an entity, a javascript: link.
LOG_NAME = 'x" onerror="alert(2)" &amp; [click](javascript:alert(3)).txt.gz'
#: A paper_ref that a spreadsheet would run as a formula, with markup inside.
PAPER_REF = '=HYPERLINK("javascript:alert(4)","<script>alert(5)</script>")'

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("workflow_escaping")]


def _edit(path: Path, **changes) -> None:
    spec = yaml.safe_load(path.read_text())
    spec.update(changes)
    path.write_text(yaml.safe_dump(spec, sort_keys=False))


def _simulate_field_test(tmp_path: Path, work: Path) -> None:
    """A 20 s simulated copy of the bundled field test with markup in its free text."""
    scenario = yaml.safe_load((REPO_ROOT / "data" / "scenarios" / f"{BUNDLED}.yaml").read_text())
    scenario["session"] = FIELD
    for i, rec in enumerate(scenario["recordings"].values()):
        rec["duration_s"] = 20
        rec["seed"] = 9200 + i
    scenario["window_s"] = [3, 17]
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(scenario, sort_keys=False))
    folder = work / "raw" / FIELD
    subprocess.run(
        [str(SIGHTLINE), "simulate", str(path), str(folder), "--truth", str(tmp_path / "t.json")],
        check=True,
        capture_output=True,
        cwd=work,
    )
    spec = yaml.safe_load((folder / "session.yaml").read_text())
    (folder / spec["observers"]["A"]["log"]).rename(folder / LOG_NAME)
    spec["observers"]["A"]["log"] = LOG_NAME
    spec.update(description=HOSTILE_TEXT, paper_ref=PAPER_REF)
    (folder / "session.yaml").write_text(yaml.safe_dump(spec, sort_keys=False))


def _smk(work: Path, *args: str) -> str:
    proc = subprocess.run(
        [str(SNAKEMAKE), "--cores", "2", *args],
        cwd=work,
        capture_output=True,
        text=True,
        timeout=900,
    )
    out = proc.stdout + proc.stderr
    # 3: the run completed and some sessions failed (the deliberately broken ones, whose
    # summary rows are asserted on below)
    assert proc.returncode in (0, 3), out[-5000:]
    return out


def test_markup_in_session_text_is_escaped_everywhere(tmp_path):
    work = tmp_path / "repo"
    copy_repo(work, [*CALIBRATION, GPS])
    for s in (*CALIBRATION, GPS):
        _edit(work / "raw" / s / "session.yaml", description=HOSTILE_TEXT)
    _edit(work / "raw" / GPS / "session.yaml", paper_ref=PAPER_REF)
    _simulate_field_test(tmp_path, work)
    gps_spec = {"kind": "gps_static", "log": "x.txt", "truth": {"lat": 0, "lon": 0}}
    for name, spec in {
        "bad_key": {"kind": "field_test", HOSTILE_TEXT: 1},
        "bad_params": {**gps_spec, "params": {HOSTILE_TEXT: {"a": 1}}},
        "bad_log": {**gps_spec, "log": BAD_LOG_NAME},
    }.items():
        (work / "raw" / name).mkdir()
        (work / "raw" / name / spec.get("log", "x.txt")).write_text("")
        (work / "raw" / name / "session.yaml").write_text(yaml.safe_dump(spec))

    reports = work / "reports"
    _smk(
        work,
        "reports/field_tests/summary.html",
        f"reports/field_tests/{FIELD}/metrics.html",
        f"reports/gps_static/{GPS}/gps_static.html",
        "reports/calibration/mag_sweep_clean/magnetometer.html",
        "reports/calibration/gyro_stationary/gyroscope.html",
    )
    # the index as rule `index` writes it (its input, every target, is the whole pipeline)
    config = yaml.safe_load((work / "config" / "config.yaml").read_text())
    sessions = discover_sessions(work / "raw", config, load_schema("config.schema.json"))
    failed = {s.id: s.error for s in sessions.values() if not s.ok}
    assert sorted(failed) == ["bad_key", "bad_log", "bad_params"], failed
    write_index(reports, reports / "index.html", failed, [FIELD])

    pages = {p.relative_to(reports).as_posix(): p.read_text() for p in reports.rglob("*.html")}
    expected = {
        "index.html",
        "field_tests/summary.html",
        f"field_tests/{FIELD}/metrics.html",
        f"gps_static/{GPS}/gps_static.html",
        "calibration/mag_sweep_clean/magnetometer.html",
        "calibration/gyro_stationary/gyroscope.html",
        f"sessions/{FIELD}/validation_A.html",
        f"sessions/{FIELD}/validation_B.html",
        f"sessions/{GPS}/validation_main.html",
    }
    assert expected <= set(pages), sorted(pages)
    for name, text in pages.items():
        assert live_markup(text) == [], name
        assert "<script" not in text.lower() and "<marquee" not in text.lower(), name
    # ... and the reader sees the text as it was written
    shown = {name: page_text(text) for name, text in pages.items()}
    assert HOSTILE_TEXT in shown[f"field_tests/{FIELD}/metrics.html"]  # description
    assert HOSTILE_TEXT in shown[f"gps_static/{GPS}/gps_static.html"]
    assert LOG_NAME in shown[f"sessions/{FIELD}/validation_A.html"]  # log file name
    summary = shown["field_tests/summary.html"]
    assert PAPER_REF in summary  # paper_ref in the table
    for where in (summary, shown["index.html"]):
        assert where.count(HOSTILE_TEXT) >= 2  # the two errors quoting a key
        assert BAD_LOG_NAME in where  # the error quoting a refused log name

    # CSV: the formula-like paper_ref is text for a spreadsheet, and reads back as written
    raw = pl.read_csv(reports / "field_tests" / "summary.csv", infer_schema_length=None)
    assert set(raw.filter(pl.col("session") == FIELD)["paper_ref"]) == {"'" + PAPER_REF}
    back = read_csv(reports / "field_tests" / "summary.csv", infer_schema_length=None)
    assert set(back.filter(pl.col("session") == FIELD)["paper_ref"]) == {PAPER_REF}
    for path in reports.rglob("*.csv"):
        df = pl.read_csv(path, infer_schema_length=None)
        for col, dtype in df.schema.items():
            if dtype == pl.String:
                cells = df[col].drop_nulls().to_list()
                bad = [c for c in cells if c.startswith(FORMULA_START) and len(c) > 1]
                assert all(_is_number(c) for c in bad), (path, col, bad)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
