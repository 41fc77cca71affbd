"""Reliability through snakemake, in temporary copies of the repository.

* Code-aware reruns: adding a function to a module the intersection stage runs (and ingest,
  validate, calibrate and fuse do not) makes a dry run list the intersection jobs and what
  follows them, and nothing before; reverting the edit after a run reruns them again.
* A killed run recovers with plain ``sightline run`` (what ``make`` runs): after ``kill -9`` of
  a cold run, the next run completes with no extra flags and gives the same reports as an
  uninterrupted run; a second run started while one is running is refused with a message.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from support import REPO_ROOT, TEST_DATA, copy_repo, planned_jobs

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("workflow_reliability")]

BIN = Path(sys.executable).parent
FIELD_INCLUDES = ("common", "sessions", "io", "validation", "calibration", "fusion", "field")
SUMMARY = "reports/field_tests/summary.csv"
BUNDLED = REPO_ROOT / "raw" / "wachusett_90_tripod"
SMALL = TEST_DATA / "sensorfusion" / "no_gyro.txt"
FIELD = (
    "kind: field_test\ndate: '2018-08-20'\n"
    "observers:\n  A: {{log: {a}, pointing_axis: [0, 0, -1]}}\n"
    "  B: {{log: {b}, pointing_axis: [0, 0, -1]}}\n"
    # the log is sampled at 50 Hz: the default 25 Hz low-pass needs more
    "params: {{calibration: {{lowpass: {{cutoff_hz: 10.0}}}}}}\n"
)


def _copy(work: Path, includes: tuple[str, ...]) -> Path:
    """A copy of the repository whose ``Snakefile.part`` includes only ``includes``."""
    copy_repo(work, [])
    lines = (work / "Snakefile").read_text().splitlines(keepends=True)
    keep = [
        ln
        for ln in lines
        if not ln.startswith("include:") or any(f"/{n}.smk" in ln for n in includes)
    ]
    (work / "Snakefile.part").write_text("".join(keep))
    (work / "raw").mkdir()
    return work


def _env(work: Path) -> dict[str, str]:
    """The environment of a run in ``work``: its own copy of the package comes first (the
    virtual environment's editable install points at the repository's)."""
    return {**os.environ, "PYTHONPATH": str(work / "workflow")}


def _run(work: Path, *args: str, timeout: int = 900) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(BIN / "snakemake"), "-s", "Snakefile.part", "--cores", "2", *args],
        cwd=work,
        capture_output=True,
        text=True,
        timeout=timeout,
        env=_env(work),
    )


def _planned(work: Path, *targets: str) -> set[str]:
    proc = _run(work, "--dry-run", *targets)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-3000:]
    return {rule for rule, _ in planned_jobs(out)}


def test_code_edits_rerun_exactly_the_stages_that_run_them(tmp_path):
    work = _copy(tmp_path / "repo", FIELD_INCLUDES)
    (work / "raw" / "small").mkdir()
    (work / "raw" / "small" / "session.yaml").write_text(FIELD.format(a="A.txt", b="B.txt"))
    for name in ("A.txt", "B.txt"):
        shutil.copy(SMALL, work / "raw" / "small" / name)
    first = _run(work, SUMMARY)
    assert first.returncode == 0, (first.stdout + first.stderr)[-3000:]
    # (the run used the copy's package: its provenance names the copy's files)
    from sightline.provenance import read_provenance

    code = read_provenance(work / "intermediate" / "small" / "intersections.parquet")["code"]
    assert "workflow/sightline/field/intersect.py" in code
    assert _planned(work, SUMMARY) == set()

    module = work / "workflow" / "sightline" / "field" / "intersect.py"
    original = module.read_text()
    module.write_text(original + "\n\ndef _unused_helper() -> int:\n    return 1\n")
    planned = _planned(work, SUMMARY)
    assert "intersect" in planned, planned
    assert planned <= {"intersect", "field_metrics", "field_summary"}, planned
    # the provenance names the code: after the run, the artifact's record has the new hash
    rerun = _run(work, SUMMARY)
    assert rerun.returncode == 0, (rerun.stdout + rerun.stderr)[-3000:]
    assert _planned(work, SUMMARY) == set()
    module.write_text(original)  # reverting is a change too
    assert "intersect" in _planned(work, SUMMARY)
    # an edit of the fusion package reruns fuse and what follows, and no ingest or validate
    fusion = work / "workflow" / "sightline" / "fusion" / "pointing.py"
    fusion.write_text(fusion.read_text() + "\n\n_UNUSED = 1\n")
    planned = _planned(work, SUMMARY)
    assert "fuse" in planned and not planned & {"ingest", "validate", "calibrate"}, planned


def _wait_for(path: Path, seconds: float, pattern: str | None = None) -> None:
    """Until ``path`` exists (or, with ``pattern``, any file under ``path`` matching it)."""
    end = time.monotonic() + seconds
    while not (any(path.glob(pattern)) if pattern else path.exists()):
        assert time.monotonic() < end, f"{path} {pattern or ''} did not appear in {seconds} s"
        time.sleep(0.05)


def _sightline_run(work: Path, *args: str, **kw) -> subprocess.Popen:
    log = open(work / "run-output.txt", "a")  # (a file: a pipe nobody reads would fill up)
    return subprocess.Popen(
        [str(BIN / "sightline"), "run", "-s", "Snakefile.part", "--cores", "1", *args],
        cwd=work,
        stdout=log,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
        **kw,
    )


def _reports(work: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(work)): p.read_bytes() for p in sorted((work / "reports").rglob("*.csv"))
    }


def test_a_killed_run_recovers_by_itself(tmp_path):
    includes = ("common", "sessions", "io", "validation", "calibration", "fusion")
    spec = "".join(
        line
        for line in (BUNDLED / "session.yaml").read_text().splitlines(keepends=True)
        if not line.startswith("calibration:")  # (no calibration sessions in this copy)
    )
    runs = {}
    for name in ("killed", "clean"):
        work = _copy(tmp_path / name, includes)
        for k in range(2):  # 16 jobs, one at a time, fusion the longest
            shutil.copytree(BUNDLED, work / "raw" / f"bundled{k}")
            (work / "raw" / f"bundled{k}" / "session.yaml").write_text(spec)
        runs[name] = work
    work = runs["killed"]
    first = _sightline_run(work)
    # once the first fusion job has started, the run is paused (so that it is still running
    # however slow this machine is): a second run is refused; then the first is killed (-9)
    _wait_for(work / "intermediate", 900, "*/*/logs/fuse.log")  # whichever comes first
    os.killpg(first.pid, signal.SIGSTOP)
    second = subprocess.run(
        [str(BIN / "sightline"), "run", "-s", "Snakefile.part", "--cores", "1"],
        cwd=work,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert second.returncode == 2, second.stdout + second.stderr
    assert "another Sightline run is in progress" in second.stderr
    assert first.poll() is None, "the first run ended before it could be paused"
    os.killpg(first.pid, signal.SIGKILL)
    first.wait(timeout=60)
    done = list((work / "intermediate").rglob("orientation.parquet"))
    assert len(done) < 4, "the run was not cut off"
    # plain `sightline run` (what `make` runs) completes: stale lock removed, cut-off jobs rerun
    again = _sightline_run(work)
    again.wait(timeout=1800)
    assert again.returncode == 0, (work / "run-output.txt").read_text()[-4000:]
    assert len(list((work / "intermediate").rglob("orientation.parquet"))) == 4
    clean = _sightline_run(runs["clean"])
    clean.wait(timeout=1800)
    assert clean.returncode == 0, (runs["clean"] / "run-output.txt").read_text()[-4000:]
    recovered, expected = _reports(work), _reports(runs["clean"])
    assert expected and recovered.keys() == expected.keys()
    assert recovered == expected  # the same machine: byte-identical


def _running(pid: int) -> bool:
    """True for a live process (not a zombie waiting to be reaped)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state not in ("Z", "X")


def test_stopping_sightline_run_stops_snakemake_and_its_jobs(tmp_path):
    from sightline.commands.run import descendants, other_snakemake_pids

    work = _copy(tmp_path / "repo", ("common", "sessions", "io", "validation"))
    for k in range(3):
        shutil.copytree(BUNDLED, work / "raw" / f"bundled{k}")
    spec = (BUNDLED / "session.yaml").read_text().replace("calibration:", "# calibration:")
    for k in range(3):
        (work / "raw" / f"bundled{k}" / "session.yaml").write_text(spec)
    # the wrapper alone is signalled (not its group, as a service manager or `kill PID` does)
    run = subprocess.Popen(
        [str(BIN / "sightline"), "run", "-s", "Snakefile.part", "--cores", "1"],
        cwd=work,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=_env(work),
    )
    _wait_for(work / "intermediate", 600, "*/*/logs/ingest.log")
    under = descendants(run.pid)
    assert under, "snakemake is not running under the wrapper"
    run.send_signal(signal.SIGTERM)
    assert run.wait(timeout=120) == 128 + signal.SIGTERM
    time.sleep(1)
    alive = [pid for pid in under if _running(pid)]
    assert not alive, f"left running: {alive}"
    assert other_snakemake_pids(work) == []
