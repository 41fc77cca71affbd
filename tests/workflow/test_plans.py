"""End to end: a plan file dropped into its folder is planned by one run of the pipeline.

In a copy of the repository without sessions (the rule files of sessions, studies at test
size, field, plans and report): a valid ``raw/<p>/plan.yaml`` yields its map, a valid
``plan.geojson``, the table and an entry in the index; an invalid one is a failed plan whose
outputs are failure records naming the key, listed on the index, and the rest of the run
completes; a field test whose folder holds a plan shows the plan's prediction beside its
result; a second run has nothing to do.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import polars as pl
import pytest
import yaml
from shapely.geometry import shape
from support import REPO_ROOT, copy_repo, tiny_studies

from sightline import failures

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("workflow_plans")]

#: Every rule file but the benchmarks' (they read ../shared and take minutes).
INCLUDES = tuple(
    p.name for p in sorted((REPO_ROOT / "workflow" / "rules").glob("*.smk"))
    if p.name != "benchmarks.smk"
)  # fmt: skip
#: A bundled field test (and its calibration sessions) that receives a plan in its folder.
FIELD = "wachusett_90_user"
CALIBRATIONS = ("mag_sweep_clean", "gyro_stationary")
PLANS = "reports/plans"
RUN = ("-s", "Snakefile.plans", "--cores", "2", "--configfile", "config/mini.yaml")


def snakemake(workdir: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "snakemake", *args],
        cwd=workdir,
        capture_output=True,
        text=True,
        timeout=2400,
    )


@pytest.fixture(scope="module")
def workdir(tmp_path_factory) -> Path:
    dst = tmp_path_factory.mktemp("plans") / "repo"
    copy_repo(dst, [])
    lines = (dst / "Snakefile").read_text().splitlines(keepends=True)
    keep = [ln for ln in lines if not ln.startswith("include:") or any(n in ln for n in INCLUDES)]
    (dst / "Snakefile.plans").write_text("".join(keep))
    raw = dst / "raw_plans"
    spec = yaml.safe_load((REPO_ROOT / "raw" / "wachusett_plan" / "plan.yaml").read_text())
    spec["free_observers"]["resolution_m"] = 4.0
    (raw / "site").mkdir(parents=True)
    (raw / "site" / "plan.yaml").write_text(yaml.safe_dump(spec))
    spec["conditions"]["holding"] = "in_pocket"
    (raw / "bad").mkdir()
    (raw / "bad" / "plan.yaml").write_text(yaml.safe_dump(spec))
    for sid in (FIELD, *CALIBRATIONS):
        shutil.copytree(REPO_ROOT / "raw" / sid, raw / sid)
    # the plan of the 90 degree test: A where it stood, B free on a ring at its range
    plan = yaml.safe_load((REPO_ROOT / "raw" / "wachusett_plan" / "plan.yaml").read_text())
    plan["free_observers"]["region"]["ring"] = {"min_range_m": 29.87, "max_range_m": 29.87}
    (raw / FIELD / "plan.yaml").write_text(yaml.safe_dump(plan))
    mini = {"studies": tiny_studies(), "paths": {"raw_dir": "raw_plans"}}
    (dst / "config" / "mini.yaml").write_text(yaml.safe_dump(mini))
    return dst


@pytest.fixture(scope="module")
def built(workdir: Path) -> str:
    run = snakemake(workdir, *RUN)
    out = run.stdout + run.stderr
    assert run.returncode == 0, out[-4000:]
    return out


def test_a_dropped_plan_yields_map_geojson_table(workdir, built):
    site = workdir / PLANS / "site"
    assert (site / "map.png").read_bytes()[:4] == b"\x89PNG"
    geo = json.loads((site / "plan.geojson").read_text())
    assert geo["type"] == "FeatureCollection"
    for f in geo["features"]:
        assert shape(f["geometry"]).is_valid
    roles = {f["properties"]["role"] for f in geo["features"]}
    assert {"contour", "placement", "predicted_ellipse95", "target", "fixed_observer"} <= roles
    table = pl.read_csv(site / "placements.csv")
    assert table["rank"][0] == 1 and table["observer"][0] == "B"
    assert abs(table["crossing_angle_deg"][0] - 90.0) < 15.0
    assert "Plan site" in (site / "placements.html").read_text()
    assert (site / "placements.csv.provenance.json").is_file()


def test_the_index_lists_the_plan_and_the_failed_one(workdir, built):
    index = (workdir / "reports" / "index.html").read_text()
    assert "plans/site/map.png" in index and "plans/site/placements.html" in index
    assert "Plans that could not be used" in index
    assert "conditions.holding" in index


def test_an_invalid_plan_fails_alone(workdir, built):
    bad = workdir / PLANS / "bad"
    for name in ("map.png", "plan.geojson", "placements.csv", "placements.html"):
        failure = failures.read(bad / name)
        assert failure is not None, name
        assert failure["failed_stage"] == "plan"
        assert "key 'conditions.holding'" in failure["error"]
        assert "raw_plans/bad/plan.yaml" in failure["error"]


def test_a_field_test_with_a_plan_shows_the_prediction(workdir, built):
    page = (workdir / "reports" / "field_tests" / FIELD / "metrics.html").read_text()
    assert "Planned (plan.yaml in this folder)" in page
    assert "this session reports" in page
    assert (workdir / PLANS / FIELD / "map.png").is_file()
    geo = json.loads((workdir / PLANS / FIELD / "plan.geojson").read_text())
    ring = next(f for f in geo["features"] if f["properties"]["role"] == "free_region")
    assert ring["geometry"]["type"] == "LineString"  # a ring without width


def test_second_run_has_nothing_to_do(workdir, built):
    run = snakemake(workdir, *RUN)
    assert run.returncode == 0
    assert "Nothing to be done" in run.stdout + run.stderr
