"""End to end: the zero-error rules and the index page through snakemake, in a copy of the repo.

* the real Snakefile builds the zero-error reports with the values stated in the issue;
* a second run right after has nothing to do;
* the index page is built (with a copy of the Snakefile that includes only the studies, field
  and report rule files, on a small configuration: tiny studies and no sessions, so the test
  does not run the whole pipeline) and is up to date after;
* ``snakemake --lint`` of the whole workflow (every rule file) has no findings;
* Snakemake's report of that run (``make report``) holds the registered outputs with captions.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import polars as pl
import pytest
import yaml
from support import tiny_studies

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("workflow")]

COPIED = ("Snakefile", "workflow", "config", "data", "raw")
MINI_INCLUDES = ("common.smk", "studies.smk", "field.smk", "report.smk")
VALIDATION = "reports/validation"
ZERO_ERROR_TARGETS = [
    f"{VALIDATION}/zero_error_2d.csv",
    f"{VALIDATION}/zero_error_2d.html",
    f"{VALIDATION}/zero_error_2d.png",
    f"{VALIDATION}/zero_error_2d_errors.png",
    f"{VALIDATION}/zero_error_3d.csv",
    f"{VALIDATION}/zero_error_3d.html",
] + [f"{VALIDATION}/zero_error_3d_fig4-{n}.png" for n in (20, 21, 22, 23)]
NOTHING = "Nothing to be done"


@pytest.fixture(scope="module")
def workdir(tmp_path_factory, repo_root: Path) -> Path:
    dst = tmp_path_factory.mktemp("workflow")
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    for name in COPIED:
        src = repo_root / name
        if src.is_dir():
            shutil.copytree(src, dst / name, ignore=ignore)
        elif src.is_file():
            shutil.copy2(src, dst / name)
    (dst / "raw").mkdir(exist_ok=True)
    # the same Snakefile, but including only the rule files this test exercises
    lines = (dst / "Snakefile").read_text().splitlines(keepends=True)
    keep = [
        ln
        for ln in lines
        if not ln.startswith("include:") or any(name in ln for name in MINI_INCLUDES)
    ]
    (dst / "Snakefile.zero_error").write_text("".join(keep))
    # the small configuration: tiny studies, and a raw folder without sessions
    (dst / "raw_none").mkdir()
    mini = {"studies": tiny_studies(), "paths": {"raw_dir": "raw_none"}}
    (dst / "config" / "mini.yaml").write_text(yaml.safe_dump(mini))
    return dst


def snakemake(workdir: Path, *args: str, timeout: int = 600) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "snakemake", *args],
        cwd=workdir,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def check(proc: subprocess.CompletedProcess) -> str:
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-4000:]
    return out


MINI = ("-s", "Snakefile.zero_error", "--cores", "1", "--configfile", "config/mini.yaml")


@pytest.fixture(scope="module")
def built(workdir: Path) -> str:
    """Build the zero-error reports and the index (the reduced Snakefile's `rule all`)."""
    return check(snakemake(workdir, *MINI))


def test_zero_error_values(workdir, built):
    assert "zero_error_2d" in built and "zero_error_3d" in built and "index" in built
    for t in ZERO_ERROR_TARGETS:
        assert (workdir / t).stat().st_size > 0, t
    d2 = pl.read_csv(workdir / VALIDATION / "zero_error_2d.csv")
    assert d2.columns[:4] == ["scenario", "x_m", "y_m", "error_m"]
    assert d2.height == 10
    assert d2["error_m"].max() <= 1e-9
    assert d2["forms_diff_m"].max() <= 1e-9
    assert d2.filter(pl.col("scenario") == 5)["status_printed_angles"].item() == "behind observer B"
    d3 = pl.read_csv(workdir / VALIDATION / "zero_error_3d.csv")
    assert d3.columns[:10] == [
        "scenario", "x_m", "y_m", "z_m", "paper_x_m", "paper_y_m", "paper_z_m", "diff_m",
        "dist_to_A_m", "dist_to_B_m",
    ]  # fmt: skip
    assert d3.height == 16 and d3["matches_paper"].all()
    assert d3["max_abs_diff_m"].max() < 5e-4
    assert (workdir / "intermediate/logs/validation/zero_error_2d.log").exists()


def test_index_lists_the_reports(workdir, built):
    index = (workdir / "reports" / "index.html").read_text()
    for t in ZERO_ERROR_TARGETS:
        assert f'"{t.removeprefix("reports/")}"' in index, t


def test_second_run_has_nothing_to_do(workdir, built):
    assert NOTHING in check(snakemake(workdir, *MINI))
    # the real Snakefile (every rule file) sees the same zero-error outputs as up to date
    assert NOTHING in check(snakemake(workdir, "--cores", "1", "--dry-run", *ZERO_ERROR_TARGETS))


def test_whole_workflow_lint(workdir):
    lint = snakemake(workdir, "--lint")
    out = lint.stdout + lint.stderr
    assert lint.returncode == 0 and "Lints for" not in out, out[-6000:]


def test_snakemake_report(workdir, built):
    """``snakemake --report`` of the small run: the studies' figures, the zero-error figures,
    the paper comparison and the field summary, each with its caption and category."""
    check(snakemake(workdir, *MINI, "--report", "reports/report.zip"))
    with zipfile.ZipFile(workdir / "reports" / "report.zip") as z:
        names = {Path(n).name for n in z.namelist()}
        page = z.read(next(n for n in z.namelist() if n.endswith("report.html"))).decode()
    figures = sorted(p.name for p in (workdir / "reports" / "simulations").glob("*.png"))
    assert len(figures) > 20
    expected = [
        *figures,  # every figure of every study
        *(Path(t).name for t in ZERO_ERROR_TARGETS if t.endswith(".png")),
        "paper_comparison.csv",
        "paper_comparison.html",
        "summary.csv",
        "overview.png",
    ]
    assert not [n for n in expected if n not in names], sorted(names)
    for text in ("Studies", "Zero-error validation", "Paper comparison", "Field tests"):
        assert text in page, text
    # a caption rendered with the run's config (tiny studies: 400 draws)
    assert "400 draws per configuration" in page
