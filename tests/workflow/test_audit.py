"""``sightline audit`` on a small run, each case in its own temporary copy of it.

The run: one bundled field test (with the calibration sessions it names) to its metrics page,
and the 2-D zero-error validation (a study: config and a data file, no raw log). Then, in a
fresh copy each: nothing changed (every output ``ok``); one byte of a raw log changed with its
modification time restored (the log ``altered``, everything made from it ``stale`` and named);
a parameter changed in ``config.yaml`` (exactly the jobs that read it ``stale``, naming the
key); a function added to a package module (exactly the stages that run it ``stale``, naming
the module); a report CSV edited by hand (``altered``); an intermediate artifact deleted
(``missing``); each with its exit status, the JSON checked against the text. ``--params`` and
``--code`` print the recorded values. ``--rebuild`` of the session's metrics reports no
difference, and the difference after a parameter change.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path, PurePosixPath

import pytest
import yaml
from support import REPO_ROOT, copy_repo

from sightline.records import read_record

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("workflow_audit")]

BIN = Path(sys.executable).parent
SESSION = "wachusett_90_tripod"
METRICS = f"reports/field_tests/{SESSION}/metrics.csv"
TARGETS = (f"reports/field_tests/{SESSION}/metrics.html", "reports/validation/zero_error_2d.csv")


def _env(work: Path) -> dict[str, str]:
    # the copy's own package (the virtual environment's install points at the repository's)
    return {**os.environ, "PYTHONPATH": str(work / "workflow")}


def _run(work: Path, *cmd: str, timeout: int = 1500) -> subprocess.CompletedProcess:
    return subprocess.run(
        list(cmd), cwd=work, capture_output=True, text=True, timeout=timeout, env=_env(work)
    )


def audit(work: Path, *args: str) -> subprocess.CompletedProcess:
    return _run(work, str(BIN / "sightline"), "audit", *args)


@pytest.fixture(scope="module")
def small_run(tmp_path_factory) -> Path:
    spec = yaml.safe_load((REPO_ROOT / "raw" / SESSION / "session.yaml").read_text())
    work = tmp_path_factory.mktemp("audit") / "repo"
    copy_repo(work, [SESSION, *sorted(set(spec["calibration"].values()))])
    proc = _run(work, str(BIN / "snakemake"), "--cores", "2", *TARGETS)
    assert proc.returncode == 0, (proc.stdout + proc.stderr)[-4000:]
    return work


@pytest.fixture
def work(small_run, tmp_path) -> Path:
    """A fresh copy of the small run (modification times kept)."""
    dst = tmp_path / "repo"
    shutil.copytree(small_run, dst, symlinks=True)
    return dst


def audit_all(work: Path, status: int) -> dict:
    """``--all`` as text and as JSON: the exit status, and the same verdicts in both."""
    text = audit(work, "--all")
    assert text.returncode == status, text.stdout[-4000:] + text.stderr[-2000:]
    js = audit(work, "--all", "--json")
    assert js.returncode == status, js.stderr[-2000:]
    body = json.loads(js.stdout)
    lines = text.stdout.splitlines()
    counts = dict(re.findall(r"(\w+) (\d+)", lines[-1]))
    assert {k: int(v) for k, v in counts.items()} == body["counts"]
    shown = set(re.findall(r"^(stale|altered|missing) +(.+?)  \[", text.stdout, flags=re.M))
    bad = {(n["verdict"], n["label"]) for n in body["nodes"] if n["verdict"] != "ok"}
    assert shown == bad
    for n in body["nodes"]:  # each reason is printed under its node
        for r in n["reasons"]:  # (inputs not ok for the same reason share a line)
            shown_as = PurePosixPath(r["what"]).name if r["kind"] == "upstream" else r["text"]
            assert shown_as in text.stdout, r
    body["by_id"] = {n["id"]: n for n in body["nodes"]}
    return body


def downstream(body: dict, nid: str) -> set[str]:
    """Every node whose lineage holds ``nid``."""
    parents: dict[str, set[str]] = {}
    for n in body["nodes"]:
        for c in n["children"]:
            parents.setdefault(c, set()).add(n["id"])
    out, todo = set(), [nid]
    while todo:
        for p in parents.get(todo.pop(), ()):
            if p not in out:
                out.add(p)
                todo.append(p)
    return out


def not_ok(body: dict) -> dict[str, str]:
    return {n["id"]: n["verdict"] for n in body["nodes"] if n["verdict"] != "ok"}


def test_a_fresh_run_is_ok_and_every_report_has_its_record(work):
    body = audit_all(work, 0)
    assert body["strays"] == []
    assert body["counts"]["ok"] == len(body["nodes"]) > 100
    reports = {str(p.relative_to(work)) for p in (work / "reports").rglob("*") if p.is_file()}
    reports = {p for p in reports if not p.endswith(".provenance.json")}
    assert reports <= set(body["by_id"]), reports - set(body["by_id"])
    for p in reports:
        assert body["by_id"][p]["stage"], p  # every report file has a record
    assert all(not n["id"].startswith("/") for n in body["nodes"])
    # the study's lineage: the config section and the scenarios file it read
    children = body["by_id"]["reports/validation/zero_error_2d.csv"]["children"]
    assert "data/zero_error_scenarios.yaml" in children
    assert any(c.startswith("config:zero_error#") for c in children)


def test_a_raw_byte_changed_with_its_mtime_kept_is_found(work):
    log = work / "raw" / SESSION / "A.txt.gz"
    st = log.stat()
    data = bytearray(log.read_bytes())
    data[len(data) // 2] ^= 0x01
    log.write_bytes(bytes(data))
    os.utime(log, ns=(st.st_atime_ns, st.st_mtime_ns))
    dry = _run(work, str(BIN / "snakemake"), "-n", "--cores", "1", *TARGETS)
    assert "Nothing to be done" in dry.stdout + dry.stderr  # Snakemake does not see it
    body = audit_all(work, 1)
    rel = f"raw/{SESSION}/A.txt.gz"
    below = downstream(body, rel)
    assert not_ok(body) == {rel: "altered", **dict.fromkeys(below, "stale")}
    assert f"intermediate/{SESSION}/A/streams/acc.parquet" in below
    assert METRICS in below and f"reports/sessions/{SESSION}/validation_A.csv" in below
    assert f"intermediate/{SESSION}/B/streams/acc.parquet" not in below
    reasons = [r["text"] for r in body["by_id"][rel]["reasons"]]
    assert any("recorded by intermediate/" in t for t in reasons), reasons


def _set_config(work: Path, old: str, new: str) -> None:
    cfg = work / "config" / "config.yaml"
    text = cfg.read_text()
    assert text.count(old) == 1, old
    cfg.write_text(text.replace(old, new))


def test_a_changed_parameter_makes_exactly_the_jobs_that_read_it_stale(work):
    _set_config(work, "min_angle_deg: 10.0 ", "min_angle_deg: 12.5 ")
    body = audit_all(work, 1)
    readers = {
        n["id"]
        for n in body["nodes"]
        if n["kind"] == "artifact"
        and any(c.startswith("config:intersection@") for c in n["children"])
    }
    assert {body["by_id"][r]["stage"] for r in readers} == {"intersect", "field_metrics"}
    named = {
        n["id"]
        for n in body["nodes"]
        if n["kind"] == "artifact"
        for r in n["reasons"]
        if r["kind"] == "param"
    }
    assert named == readers
    stale = set(not_ok(body))
    assert {i for i in stale if not i.startswith("config:")} == readers | {
        d for r in readers for d in downstream(body, r)
    }
    for r in readers:
        (reason,) = [x for x in body["by_id"][r]["reasons"] if x["kind"] == "param"]
        assert (reason["what"], reason["old"], reason["new"]) == (
            "intersection.min_angle_deg",
            10.0,
            12.5,
        )
    assert set(not_ok(body).values()) == {"stale"}


def test_a_function_added_to_a_module_makes_the_stages_that_run_it_stale(work):
    module = "workflow/sightline/field/intersect.py"
    path = work / module
    path.write_text(path.read_text() + "\n\ndef _audit_test_helper() -> int:\n    return 1\n")
    body = audit_all(work, 1)
    runs_it = {
        n["id"]
        for n in body["nodes"]
        if n["kind"] == "artifact" and module in (_record(work, n["id"]).get("code") or {})
    }
    stages = {body["by_id"][i]["stage"] for i in runs_it}
    assert "intersect" in stages and not stages & {"ingest", "validate", "calibrate", "fuse"}
    named = {
        n["id"]
        for n in body["nodes"]
        for r in n["reasons"]
        if r["kind"] == "code" and r["what"] == module
    }
    assert named == runs_it
    assert all(
        r["what"] == module for n in body["nodes"] for r in n["reasons"] if r["kind"] == "code"
    )
    stale = set(not_ok(body))
    assert stale == runs_it | {d for i in runs_it for d in downstream(body, i)}


def _record(work: Path, rel: str) -> dict:
    return read_record(work / rel) or {}


def test_a_report_csv_edited_by_hand_is_altered(work):
    csv = work / METRICS
    text = csv.read_text()
    digit = re.search(r"\d\.\d", text).start()
    csv.write_text(text[:digit] + str((int(text[digit]) + 1) % 10) + text[digit + 1 :])
    body = audit_all(work, 1)
    assert not_ok(body) == {METRICS: "altered"}
    (reason,) = body["by_id"][METRICS]["reasons"]
    assert reason["kind"] == "content" and "its record" in reason["text"]
    one = audit(work, METRICS)
    assert one.returncode == 1 and one.stdout.splitlines()[0].endswith("altered")


def test_a_deleted_intermediate_artifact_is_missing(work):
    pairs = f"intermediate/{SESSION}/pairs.parquet"
    (work / pairs).unlink()
    body = audit_all(work, 1)
    assert body["by_id"][pairs]["verdict"] == "missing"
    below = downstream(body, pairs)
    assert f"intermediate/{SESSION}/intersections.parquet" in below and METRICS in below
    assert not_ok(body) == {pairs: "missing", **dict.fromkeys(below, "stale")}
    one = audit(work, METRICS, "--json")
    assert one.returncode == 1
    nodes = {n["id"]: n for n in json.loads(one.stdout)["nodes"]}
    assert nodes[pairs]["verdict"] == "missing"
    assert f"input {pairs} is missing" in [r["text"] for r in nodes[METRICS]["reasons"]]


def test_params_and_code_print_the_recorded_values(work):
    rec = _record(work, METRICS)
    proc = audit(work, METRICS, "--params", "--code", "--depth", "0")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    out = proc.stdout
    assert out.splitlines()[0].startswith(f"{METRICS}  [field_metrics]")
    params = json.dumps(rec["params"], indent=2, sort_keys=True).splitlines()
    printed = [ln.strip() for ln in out.splitlines()]
    assert all(ln.strip() in printed for ln in params)
    assert '"min_angle_deg": 10.0,' in printed
    assert f"code: {rec['adapter']}, sightline {rec['version']}" in printed
    for module, digest in rec["code"].items():
        assert f"{module}  {digest}" in printed


def test_rebuild_reports_no_difference_then_the_difference_after_a_parameter_change(work):
    same = audit(work, "--rebuild", METRICS, "--cores", "2")
    assert same.returncode == 0, same.stdout[-3000:] + same.stderr[-3000:]
    summary = r"\d+ artifacts: \d+ identical byte for byte, \d+ tables equal within tolerance, "
    assert re.search(summary + "0 differ, 0 missing", same.stdout), same.stdout[-2000:]
    assert f"identical {METRICS}  byte for byte" in same.stdout
    _set_config(work, "gps_bias_sigma_m: 2.9 ", "gps_bias_sigma_m: 4.5 ")
    changed = audit(work, "--rebuild", METRICS, "--cores", "2")
    assert changed.returncode == 1, changed.stdout[-3000:] + changed.stderr[-3000:]
    line = next(
        ln for ln in changed.stdout.splitlines() if ln.startswith("differs") and METRICS in ln
    )
    assert "rows differ" in line  # value by value, naming the columns
    # only the metrics job read the changed key: its upstream is rebuilt identical
    assert f"differs   intermediate/{SESSION}/intersections.parquet" not in changed.stdout
