"""Integration: the field-test workflow in a temporary copy of the repository.

One bundled field test (and the calibration sessions it names) runs end to end to the summary;
then a simulated session dropped into raw/ appears in the summary with no other edit; a fusion
parameter in that session's ``params:`` re-runs only its fuse stage and what follows; config
changes re-run exactly the affected stages (asserted from ``snakemake --dry-run`` job counts
and ``--list-changes params``). Snakemake's report of the first run holds its registered outputs.
"""

from __future__ import annotations

import re
import subprocess
import zipfile
from collections import Counter
from pathlib import Path

import polars as pl
import pytest
import yaml
from support import REPO_ROOT, planned_jobs
from support import copy_repo as _copy_repo

REPO = REPO_ROOT
SNAKEMAKE = REPO / ".venv" / "bin" / "snakemake"
SIGHTLINE = REPO / ".venv" / "bin" / "sightline"
BUNDLED = "wachusett_90_tripod"
NEW = "dropped_in_test"
BROKEN = "broken_test"
SUMMARY = "reports/field_tests/summary.csv"
FUSION_SECTIONS = ("ekf", "fusion", "fuse")

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("workflow_field")]


def _smk(work: Path, *args: str) -> str:
    proc = subprocess.run(
        [str(SNAKEMAKE), "--cores", "2", *args],
        cwd=work,
        capture_output=True,
        text=True,
        timeout=1500,
    )
    out = proc.stdout + proc.stderr
    # 3: the run completed and some sessions failed (the deliberately broken ones, whose
    # summary rows are asserted on below)
    assert proc.returncode in (0, 3), out[-5000:]
    return out


def _planned(work: Path, *targets: str) -> Counter:
    """Jobs per rule that a dry run plans (the 'Job stats' table)."""
    out = _smk(work, "--dry-run", *targets)
    if "Nothing to be done" in out:
        return Counter()
    table = out.split("Job stats:", 1)[1]
    rows = re.findall(r"^(\w+)\s+(\d+)$", table, flags=re.M)
    return Counter({rule: int(n) for rule, n in rows if rule != "total"})


def _planned_jobs(work: Path, *targets: str) -> list[tuple[str, str]]:
    """(rule, wildcards text) of every planned job of a dry run."""
    return planned_jobs(_smk(work, "--dry-run", *targets))


def _fusion_key(config: dict) -> tuple[list[str], float]:
    """A numeric, non-seed key of the fusion section (the active method's first): path, value."""
    for section in FUSION_SECTIONS:
        block = config.get(section) or {}
        method = block.get("method")
        candidates = [([section], block)]
        if isinstance(block.get(method), dict):
            candidates.insert(0, ([section, method], block[method]))
        for path, sub in candidates:
            for key, value in sub.items():
                is_num = isinstance(value, (int, float)) and not isinstance(value, bool)
                if is_num and value > 0 and "seed" not in key:
                    return [*path, key], float(value)
    raise AssertionError(f"no numeric key in any of the config sections {FUSION_SECTIONS}")


def _nested(keys: list[str], value: float) -> dict:
    out: dict = {keys[-1]: value}
    for k in reversed(keys[:-1]):
        out = {k: out}
    return out


def _summary(work: Path) -> pl.DataFrame:
    return pl.read_csv(work / SUMMARY)


def test_field_workflow_drop_in_and_reruns(tmp_path):
    spec = yaml.safe_load((REPO / "raw" / BUNDLED / "session.yaml").read_text())
    calib = sorted(set((spec.get("calibration") or {}).values()))
    work = tmp_path / "repo"
    _copy_repo(work, [BUNDLED, *calib])  # one field test and its calibration sessions
    cfg_path = work / "config" / "config.yaml"
    config = yaml.safe_load(cfg_path.read_text())
    methods = sorted(config["intersection"]["methods"])

    # 1. the bundled test end to end: one summary row per method, the report's values beside
    _smk(work, SUMMARY)
    summary = _summary(work)
    assert summary.select("session", "method").rows() == [(BUNDLED, m) for m in methods]
    assert summary["paper_abs_error_m"].to_list() == [3.8] * len(methods)
    assert (summary["n_epochs"] > 100).all()
    assert _planned(work, SUMMARY) == Counter()  # nothing left to do
    # Snakemake's report of that run holds the session's and the calibration sessions' outputs
    _smk(work, "--report", "report.zip", SUMMARY)
    with zipfile.ZipFile(work / "report.zip") as z:
        names = {Path(n).name for n in z.namelist()}
    for name in ("intersections.png", "metrics.csv", "magnetometer_points.png"):
        assert name in names, sorted(names)
    assert {"gyroscope_drift.png", "summary.csv", "overview.png"} <= names, sorted(names)

    # 2. drop a simulated session into raw/: it appears in the summary, nothing else re-runs
    scenario = yaml.safe_load((REPO / "data" / "scenarios" / f"{BUNDLED}.yaml").read_text())
    scenario["session"] = NEW
    scenario.pop("paper_ref", None)
    for i, rec in enumerate(scenario["recordings"].values()):
        rec["duration_s"] = 20
        rec["seed"] = 9100 + i
    scenario["window_s"] = [3, 17]
    scen_path = tmp_path / "scenario.yaml"
    scen_path.write_text(yaml.safe_dump(scenario, sort_keys=False))
    subprocess.run(
        [
            str(SIGHTLINE),
            "simulate",
            str(scen_path),
            str(work / "raw" / NEW),
            "--truth",
            str(tmp_path / "truth.json"),
        ],
        check=True,
        capture_output=True,
        cwd=work,
    )
    # ... and a folder whose session.yaml is invalid is listed with its error, not run
    (work / "raw" / BROKEN).mkdir()
    (work / "raw" / BROKEN / "session.yaml").write_text("kind: field_test\ncolour: blue\n")
    jobs = _planned_jobs(work, SUMMARY)
    assert any(r == "field_summary" for r, _ in jobs)
    assert all(NEW in w for r, w in jobs if r != "field_summary"), jobs
    _smk(work, SUMMARY)
    summary = _summary(work)
    assert sorted(set(summary["session"])) == sorted([BUNDLED, NEW, BROKEN])
    broken = summary.filter(pl.col("session") == BROKEN).row(0, named=True)
    assert broken["status"] == "failed" and "colour" in broken["error"], broken
    assert summary.filter(pl.col("session") == NEW)["method"].to_list() == methods
    assert summary.filter(pl.col("session") == NEW)["paper_ref"].is_null().all()

    # 3. a fusion parameter in the new session's params: only its fuse and what follows
    keys, value = _fusion_key(config)
    sess_yaml = work / "raw" / NEW / "session.yaml"
    original_sess = sess_yaml.read_text()
    sess = yaml.safe_load(original_sess)
    sess["params"] = _nested(keys, value * 2.0)
    sess_yaml.write_text(yaml.safe_dump(sess, sort_keys=False))
    # (`--list-changes params` of Snakemake 9 lists one output of every job, changed or not;
    # the status column of --summary is reliable)
    status = {
        row.split("\t")[0]: row.split("\t")[4]
        for row in _smk(work, "--summary", SUMMARY).splitlines()
        if row.count("\t") >= 5
    }
    assert status[f"intermediate/{NEW}/A/orientation.parquet"] == "params changed"
    assert not [f for f, st in status.items() if BUNDLED in f and st != "ok"], status
    jobs = _planned_jobs(work, SUMMARY)
    assert all(NEW in w for r, w in jobs if r != "field_summary"), jobs
    assert Counter(r for r, _ in jobs) == Counter(
        {"fuse": 2, "pose": 2, "pair": 1, "intersect": 1, "field_metrics": 1, "field_summary": 1}
    ), "a session.yaml params: edit must re-run only that session's fuse and what follows"
    # restoring the value restores the recorded parameters: nothing to do again
    sess_yaml.write_text(original_sess)
    assert _planned(work, SUMMARY) == Counter()

    # 4. config changes re-run exactly the affected stages, for every session
    original_cfg = cfg_path.read_text()

    def planned_after(section: str, key: str, value) -> Counter:
        changed = yaml.safe_load(original_cfg)
        changed[section][key] = value
        cfg_path.write_text(yaml.safe_dump(changed, sort_keys=False))
        plan = _planned(work, SUMMARY)
        cfg_path.write_text(original_cfg)
        return plan

    min_angle = config["intersection"]["min_angle_deg"] + 5.0
    assert planned_after("intersection", "min_angle_deg", min_angle) == Counter(
        {"intersect": 2, "field_metrics": 2, "field_summary": 1}
    )
    assert planned_after("metrics", "cep_levels", [0.5, 0.9, 0.95]) == Counter(
        {"field_metrics": 2, "field_summary": 1}
    )
    assert planned_after("pose", "output_rate_hz", 5.0) == Counter(
        {"pose": 4, "pair": 2, "intersect": 2, "field_metrics": 2, "field_summary": 1}
    )


def test_unknown_target_end_to_end(tmp_path):
    """A bundled field test with its target: (and surveyed:) removed runs to the summary: it
    has an estimate and a 95 % ellipse, empty error columns, and a target.geojson without a
    truth whose ellipse polygon is valid and holds the estimate."""
    import json

    from shapely.geometry import Point, shape

    spec = yaml.safe_load((REPO / "raw" / BUNDLED / "session.yaml").read_text())
    calib = sorted(set((spec.get("calibration") or {}).values()))
    work = tmp_path / "repo"
    _copy_repo(work, [BUNDLED, *calib])
    spec.pop("target")
    spec.pop("paper_ref", None)
    for obs in spec["observers"].values():
        obs.pop("surveyed", None)
    (work / "raw" / BUNDLED / "session.yaml").write_text(yaml.safe_dump(spec, sort_keys=False))
    _smk(work, SUMMARY)
    summary = _summary(work)
    assert summary["status"].to_list() == ["ok"] * summary.height
    assert summary["abs_error_m"].is_null().all()
    for c in ("est_lat_deg", "est_lon_deg", "ellipse95_a_m", "ellipse95_b_m"):
        assert summary[c].is_not_null().all(), c
    fc = json.loads((work / "reports/field_tests" / BUNDLED / "target.geojson").read_text())
    roles = [f["properties"]["role"] for f in fc["features"]]
    assert "truth" not in roles and roles.count("observer") == 2
    ests = [f for f in fc["features"] if f["properties"]["role"] == "estimate"]
    ells = [f for f in fc["features"] if f["properties"]["role"] == "ellipse95"]
    for e, p in zip(ests, ells, strict=True):
        poly = shape(p["geometry"])
        assert poly.is_valid and poly.contains(Point(e["geometry"]["coordinates"]))
