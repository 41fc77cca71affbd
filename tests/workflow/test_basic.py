"""End to end: the zero-error rules and the index page through snakemake, in a copy of the repo.

* the real Snakefile builds the zero-error reports with the values stated in the issue;
* a second run right after has nothing to do;
* the index page is built (with a copy of the Snakefile that includes only the studies, field
  and report rule files, on a small configuration: tiny studies and no sessions, so the test
  does not run the whole pipeline) and is up to date after;
* sessions that fail at every kind of stage (and folders that are not sessions) are results:
  the same run builds the summary, the overview and the index, lists each failed session with
  its stage and error, prints one line per failed session and exits with status 3; a field
  test whose every epoch is excluded is ``no_solution`` with the counts of why;
* ``snakemake --lint`` of the whole workflow (every rule file) has no findings;
* Snakemake's report of that run (``make report``) holds the registered outputs with captions.
"""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import polars as pl
import pytest
import yaml
from support import TEST_DATA, copy_repo, planned_jobs, tiny_studies

from sightline import failures

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("workflow_basic")]

MINI_INCLUDES = (
    "common.smk",
    "sessions.smk",
    "io.smk",
    "validation.smk",
    "calibration.smk",
    "fusion.smk",
    "studies.smk",
    "field.smk",
    "report.smk",
)
LOG = TEST_DATA / "sensorfusion" / "no_gyro.txt"  # 1.3 s of ACC, MAG, GPS: cheap to run
FIELD = (
    "kind: field_test\ndate: '2018-08-20'\n"
    "observers:\n  A: {{log: {a}, pointing_axis: [0, 0, -1]}}\n"
    "  B: {{log: {b}, pointing_axis: [0, 0, -1]}}\n"
    # the log is sampled at 50 Hz: the default 25 Hz low-pass needs more
    "params: {{calibration: {{lowpass: {{cutoff_hz: 10.0}}}}}}\n"
)
#: session -> (session.yaml, {file: bytes}, expected failed_stage or None, text in the error)
DAMAGED = {
    "same_log": (FIELD.format(a="A.txt", b="A.txt"), {"A.txt": "log"}, None, ""),
    "badyaml": ("kind: field_tset\nlog: x.txt\n", {"x.txt": "log"}, "check_session", "kind"),
    "my.test": (FIELD.format(a="A.txt", b="B.txt"), {"A.txt": "log", "B.txt": "log"},
                "check_session", "letters, digits"),
    "empty_log": (FIELD.format(a="A.txt", b="B.txt"), {"A.txt": b"", "B.txt": "log"},
                  "ingest", "A.txt"),
    "random_bytes": (FIELD.format(a="A.txt", b="B.txt"),
                     {"A.txt": "log", "B.txt": bytes(range(256)) * 20}, "ingest", "B.txt"),
    "cut_gz": (FIELD.format(a="A.txt.gz", b="B.txt"), {"A.txt.gz": "cut", "B.txt": "log"},
               "ingest", "A.txt.gz: cannot be read"),
    "window_out": (FIELD.format(a="A.txt", b="B.txt") + "window_s: [5000, 6000]\n",
                   {"A.txt": "log", "B.txt": "log"}, "validate", "window_s"),
    "missing_cal": (FIELD.format(a="A.txt", b="B.txt") + "calibration: {magnetometer: nope}\n",
                    {"A.txt": "log", "B.txt": "log"}, "check_session", "nope"),
}  # fmt: skip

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
    # the repository without sessions, with its workflow profile (jobs in threads of one
    # process: without it every job pays a new interpreter and a parse of the workflow)
    dst = tmp_path_factory.mktemp("workflow") / "repo"
    copy_repo(dst, [])
    (dst / "raw").mkdir(exist_ok=True)
    # the same Snakefile, but including only the rule files this test exercises
    lines = (dst / "Snakefile").read_text().splitlines(keepends=True)
    keep = [
        ln
        for ln in lines
        if not ln.startswith("include:") or any(name in ln for name in MINI_INCLUDES)
    ]
    (dst / "Snakefile.zero_error").write_text("".join(keep))
    # the small configuration: tiny studies, and a raw folder of damaged sessions
    _damaged_sessions(dst / "raw_mini")
    mini = {"studies": tiny_studies(), "paths": {"raw_dir": "raw_mini"}}
    (dst / "config" / "mini.yaml").write_text(yaml.safe_dump(mini))
    return dst


def _damaged_sessions(raw: Path) -> None:
    """The sessions of :data:`DAMAGED` under ``raw``."""
    import gzip

    text = LOG.read_bytes()
    content = {"log": text, "cut": gzip.compress(text, mtime=0)[:300]}
    for name, (spec, files, _, _) in DAMAGED.items():
        (raw / name).mkdir(parents=True)
        (raw / name / "session.yaml").write_text(spec)
        for fname, data in files.items():
            (raw / name / fname).write_bytes(content[data] if isinstance(data, str) else data)


def snakemake(workdir: Path, *args: str, timeout: int = 2400) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "snakemake", *args],
        cwd=workdir,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def check(proc: subprocess.CompletedProcess, status: int = 3) -> str:
    """The output of a run that completed; ``status`` 3: some sessions failed (as planned)."""
    out = proc.stdout + proc.stderr
    assert proc.returncode == status, out[-4000:]
    return out


MINI = ("-s", "Snakefile.zero_error", "--cores", "2", "--configfile", "config/mini.yaml")


@pytest.fixture(scope="module")
def built(workdir: Path) -> str:
    """Build the zero-error reports, the damaged sessions' results and the index (the reduced
    Snakefile's `rule all`)."""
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
    assert NOTHING in check(snakemake(workdir, *MINI), status=0)  # no job: no onsuccess
    # the real Snakefile (every rule file) sees the same zero-error outputs as up to date
    dry = snakemake(workdir, "--cores", "1", "--dry-run", *ZERO_ERROR_TARGETS)
    assert NOTHING in check(dry, status=0)


def test_whole_workflow_lint(workdir):
    lint = snakemake(workdir, "--lint")
    out = lint.stdout + lint.stderr
    assert lint.returncode == 0 and "Lints for" not in out, out[-6000:]


def test_failed_sessions_are_results(workdir, built):
    """Every damaged session is a row of the summary (stage, error) and a line of the run's
    output; the summary, the overview and the index were built in the same run."""
    summary = pl.read_csv(workdir / "reports/field_tests/summary.csv", infer_schema_length=None)
    for name, (_, _, stage, text) in DAMAGED.items():
        rows = summary.filter(pl.col("session") == name)
        assert rows.height >= 1, name
        if stage is None:
            continue
        row = rows.row(0, named=True)
        assert (row["status"], row["failed_stage"]) == ("failed", stage), row
        assert text in row["error"], row
        assert f"FAILED session {name} at stage {stage}:" in built, name
    assert (workdir / "reports/field_tests/overview.png").stat().st_size > 0
    index = (workdir / "reports/index.html").read_text()
    assert "Sessions that could not be used" in index
    for name, (_, _, stage, _) in DAMAGED.items():
        assert stage is None or f"<code>{name}</code>: {stage}:" in index, name
    # the failed stage's outputs are failure records: the next run retries them only when
    # their inputs, parameters or code change
    record = failures.read(workdir / "intermediate/cut_gz/A/streams/acc.parquet")
    assert record["failed_stage"] == "ingest" and record["session"] == "cut_gz"


def test_no_solution_is_not_ok(workdir, built):
    """Both observers naming the same log: every epoch is degenerate; the status says so."""
    summary = pl.read_csv(workdir / "reports/field_tests/summary.csv", infer_schema_length=None)
    rows = summary.filter(pl.col("session") == "same_log")
    assert rows.height >= 1 and set(rows["status"]) == {"no_solution"}, rows
    excluded = rows["n_behind_observer"] + rows["n_near_parallel"] + rows["n_degenerate"]
    assert (rows["n_epochs"] == 0).all() and (excluded > 0).all(), rows
    assert "no_solution" in (workdir / "reports/index.html").read_text()


def test_snakemake_report(workdir, built):
    """``snakemake --report`` of the small run: the studies' figures, the zero-error figures,
    the paper comparison and the field summary, each with its caption and category."""
    check(snakemake(workdir, *MINI, "--report", "reports/report.zip"), status=0)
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


BOMB = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{n}: &{n} [*{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}]\n"
    for p, n in zip("abcdefgh", "bcdefghi", strict=True)
)


def test_the_index_and_summary_are_the_run_s_sessions(workdir, built, tmp_path):
    """In a copy of the built tree: a session removed from ``raw/`` leaves the summary and the
    index on the next run (its report folders are named as orphaned, not linked), and so do the
    old results of a session whose ``session.yaml`` broke; an alias bomb and a FIFO
    ``session.yaml`` added meanwhile fail alone at ``check_session``."""
    import os
    import shutil

    work = tmp_path / "copy"
    shutil.copytree(workdir, work, symlinks=True)
    raw = work / "raw_mini"
    assert (work / "reports/field_tests/same_log/metrics.html").is_file()
    shutil.rmtree(raw / "same_log")
    (raw / "bomb").mkdir()
    (raw / "bomb" / "session.yaml").write_text(FIELD.format(a="A.txt", b="B.txt") + BOMB)
    (raw / "fifo").mkdir()
    os.mkfifo(raw / "fifo" / "session.yaml")
    assert (work / "reports/sessions/window_out/validation_A.html").is_file()
    (raw / "window_out" / "session.yaml").write_text("kind: nope\n")  # no longer usable
    dry = check(snakemake(work, *MINI, "--dry-run"), status=0)
    assert {"field_summary", "index"} <= {rule for rule, _ in planned_jobs(dry)}
    out = check(snakemake(work, *MINI, timeout=600))
    summary = pl.read_csv(work / "reports/field_tests/summary.csv", infer_schema_length=None)
    assert "same_log" not in set(summary["session"])
    rows = {r["session"]: r for r in summary.iter_rows(named=True)}
    assert rows["bomb"]["failed_stage"] == "check_session" and "aliases" in rows["bomb"]["error"]
    assert "raw_mini/bomb/session.yaml" in rows["bomb"]["error"]
    assert "a FIFO (named pipe), not a regular file" in rows["fifo"]["error"]
    assert "FAILED session fifo at stage check_session" in out
    index = (work / "reports/index.html").read_text()
    assert "Orphaned outputs" in index and "<code>field_tests/same_log/</code>" in index
    assert 'href="field_tests/same_log/' not in index and "sessions/same_log/" in index
    assert 'href="sessions/same_log/' not in index
    assert 'href="sessions/cut_gz/' in index  # a failed session of the run is still listed
    assert rows["window_out"]["failed_stage"] == "check_session"
    assert "<code>sessions/window_out/</code>" in index  # its old results are not shown
    assert 'href="sessions/window_out/' not in index
    assert NOTHING in check(snakemake(work, *MINI), status=0)
