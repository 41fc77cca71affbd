"""Hostile inputs, in one run beside the bundled sessions (``make test-hostile``; issue #20).

One session per probe: session files that are YAML bombs, impossible values, odd ids, a FIFO
or a link to ``/dev/zero``; logs that are a FIFO, a gzip of one repeated line inflating to
200 MB, one 100 MB line, a link out of the session folder; NaN where a number belongs; a gyro
row with a NaN beside 1e308. Every bundled session still succeeds, every probe fails alone with
a message naming its file and key or line (the NaN/1e308 row is rejected with its reason and
the session succeeds), the index is built, ``sightline run`` exits 3, the run stays under 3 GB
and 10 minutes, and a second run has nothing to do.

A full disk (a small tmpfs under one session's intermediate folder; root only) fails that
session alone with a retry message, and once space is freed the next run rebuilds it.

The large inputs are generated here, at test time; nothing large is stored in the repository.
"""

from __future__ import annotations

import gzip
import math
import os
import resource
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import polars as pl
import pytest
import yaml
from support import REPO_ROOT, copy_repo

from sightline import failures
from sightline.commands.run import descendants

pytestmark = pytest.mark.hostile

BIN = Path(sys.executable).parent
SUMMARY = "reports/field_tests/summary.csv"
BASE = REPO_ROOT / "raw" / "wachusett_90_tripod"
SECRET = "SECRET-TEXT-OUTSIDE-THE-SESSION-FOLDER"
GB = 1 << 30
RUN_LIMIT_S = 600
MEMORY_LIMIT = 3 * GB


def _spec() -> dict:
    return yaml.safe_load((BASE / "session.yaml").read_text())


def _session(work: Path, name: str, spec: dict | str | None = None, logs: bool = True) -> Path:
    """``raw/<name>/`` with the base session's logs and ``spec`` as its session.yaml."""
    folder = work / "raw" / name
    folder.mkdir(parents=True)
    if logs:
        for log in ("A.txt.gz", "B.txt.gz"):
            shutil.copy(BASE / log, folder / log)
    if spec is not None:
        text = spec if isinstance(spec, str) else yaml.safe_dump(spec, sort_keys=False)
        (folder / "session.yaml").write_text(text)
    return folder


def _base_text(**replace: str) -> str:
    text = (BASE / "session.yaml").read_text()
    for old, new in replace.items():
        assert old in text, old
        text = text.replace(old, new)
    return text


ALIAS_BOMB = (
    'a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n'
    + "".join(
        f"{n}: &{n} [{','.join(['*' + p] * 9)}]\n"
        for p, n in zip("abcdefgh", "bcdefghi", strict=True)
    )
    + "kind: field_test\n"
)

#: probe -> (what its failure message must name: the file, then the key or line)
EXPECTED: dict[str, tuple[str, ...]] = {
    "probe_alias_bomb": ("session.yaml", "aliases"),
    "probe_bad_date": ("session.yaml", "date"),
    "probe_float_abc": ("session.yaml", "window_s"),
    "probe_deep_nesting": ("session.yaml", "nest"),
    "probe_integer_ids": ("session.yaml", "observers"),
    "probe_mixed_ids": ("session.yaml", "observers"),
    "probe_newline_id": ("session.yaml", "observers"),
    "probe_fifo_yaml": ("session.yaml", "FIFO"),
    "probe_devzero_yaml": ("session.yaml",),
    "probe_fifo_log": ("A.txt.gz", "FIFO"),
    "probe_repeated_gzip": ("A.txt.gz",),
    "probe_long_line": ("A.txt.gz", "line 2"),
    "probe_nan_target": ("session.yaml", "target"),
    "probe_nan_tolerance": ("session.yaml", "pairing_tolerance_s"),
    "probe_outside_link": ("A.txt.gz", "outside"),
}


def _repeated_gzip(path: Path, inflated: int = 200_000_000) -> None:
    line = b"60129048\tGYR\t-0.0026632\t0.0079896\t0.01012016\n"
    block = line * 100_000
    with gzip.open(path, "wb", compresslevel=6) as fh:
        for _ in range(inflated // len(block)):
            fh.write(block)


def _long_line(path: Path, size: int = 100_000_000) -> None:
    with gzip.open(path, "wb", compresslevel=6) as fh:
        fh.write(b"60129048\tGYR\t1\t2\t3\n")
        chunk = b"7" * (1 << 20)
        for _ in range(size // len(chunk)):
            fh.write(chunk)  # no newline: one line of 100 MB


def _nan_gyro_row(src: Path, dst: Path) -> int:
    """``src`` with one gyro row ``NaN, 1e308, 0`` in the middle; its line number."""
    lines = gzip.decompress(src.read_bytes()).split(b"\n")
    at = len(lines) // 2
    stamp = lines[at].split(b"\t")[0]
    lines.insert(at, stamp + b"\tGYR\tNaN\t1e308\t0.0")
    dst.write_bytes(gzip.compress(b"\n".join(lines)))
    return at + 1


def make_probes(work: Path, outside: Path) -> dict[str, int]:
    """Every probe session under ``work/raw``; returns facts the checks need."""
    spec = _spec()
    _session(work, "probe_alias_bomb", ALIAS_BOMB)
    _session(work, "probe_bad_date", _base_text(**{"date: '2018-08-20'": "date: 2018-02-30"}))
    _session(
        work, "probe_float_abc", _base_text(**{"window_s: [5, 65]": "window_s: [!!float abc, 65]"})
    )
    deep = "[" * 5000 + "]" * 5000
    _session(
        work,
        "probe_deep_nesting",
        _base_text(**{"pairing: elapsed": f"pairing: elapsed\nextra: {deep}"}),
    )
    a, b = spec["observers"]["A"], spec["observers"]["B"]
    _session(work, "probe_integer_ids", {**spec, "observers": {1: a, 2: b}})
    _session(work, "probe_mixed_ids", {**spec, "observers": {1: a, "B": b}})
    _session(work, "probe_newline_id", {**spec, "observers": {"A\n": a, "B": b}})
    os.mkfifo(_session(work, "probe_fifo_yaml") / "session.yaml")
    (_session(work, "probe_devzero_yaml") / "session.yaml").symlink_to("/dev/zero")
    fifo = _session(work, "probe_fifo_log", spec)
    (fifo / "A.txt.gz").unlink()
    os.mkfifo(fifo / "A.txt.gz")
    rep = _session(work, "probe_repeated_gzip", spec)
    _repeated_gzip(rep / "A.txt.gz")
    long = _session(work, "probe_long_line", spec)
    _long_line(long / "A.txt.gz")
    nan = math.nan
    _session(work, "probe_nan_target", {**spec, "target": {"lat": nan, "lon": nan, "alt_m": 612.0}})
    _session(work, "probe_nan_tolerance", {**spec, "pairing_tolerance_s": nan})
    gyro = _session(work, "probe_nan_gyro", spec)
    gyro_line = _nan_gyro_row(BASE / "A.txt.gz", gyro / "A.txt.gz")
    link = _session(work, "probe_outside_link", spec)
    secret = gzip.decompress((BASE / "A.txt.gz").read_bytes()) + f"{SECRET}\n".encode()
    (outside / "A.txt.gz").write_bytes(gzip.compress(secret))
    (link / "A.txt.gz").unlink()
    (link / "A.txt.gz").symlink_to(outside / "A.txt.gz")
    return {"gyro_line": gyro_line}


class PeakMemory:
    """The largest total memory of a process and everything under it, sampled every 0.2 s.

    Each process counts its proportional set size (``Pss`` of ``/proc/<pid>/smaps_rollup``):
    pages shared by several processes (the forkserver's, which its children share) are
    divided among them, so the sum is the memory the run holds, not more.
    """

    def __init__(self, pid: int):
        self.pid, self.peak, self._stop = pid, 0, threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _rss(self, pid: int) -> int:
        try:
            with open(f"/proc/{pid}/smaps_rollup") as fh:
                for line in fh:
                    if line.startswith("Pss:"):
                        return int(line.split()[1]) * 1024
        except (OSError, ValueError, IndexError):
            pass
        return 0

    def _run(self) -> None:
        while not self._stop.wait(0.2):
            total = sum(self._rss(p) for p in [self.pid, *descendants(self.pid)])
            self.peak = max(self.peak, total)

    def stop(self) -> int:
        self._stop.set()
        self._thread.join()
        return self.peak


def sightline_run(work: Path, timeout: float = RUN_LIMIT_S) -> tuple[int, str, float, int]:
    """``sightline run`` in ``work``: exit status, output, seconds, peak total memory (bytes,
    :class:`PeakMemory`)."""
    started = time.monotonic()
    with open(work / "run-output.txt", "w") as out:
        proc = subprocess.Popen(
            [str(BIN / "sightline"), "run", "--cores", "2"],
            cwd=work,
            stdout=out,
            stderr=subprocess.STDOUT,
            env={**os.environ, "PYTHONPATH": str(work / "workflow")},
        )
        memory = PeakMemory(proc.pid)
        try:
            rc = proc.wait(timeout)
        finally:
            peak = memory.stop()
            if proc.poll() is None:
                proc.terminate()
                proc.wait(60)
    return rc, (work / "run-output.txt").read_text(), time.monotonic() - started, peak


def summary_failures(work: Path) -> dict[str, dict[str, str]]:
    return {f["session"]: f for f in failures.failed_sessions(work / SUMMARY)}


def test_hostile_inputs_fail_alone_within_bounds(tmp_path):
    work = tmp_path / "work"
    bundled = sorted(p.name for p in (REPO_ROOT / "raw").iterdir() if p.is_dir())
    copy_repo(work, bundled)
    outside = tmp_path / "outside"
    outside.mkdir()
    facts = make_probes(work, outside)

    rc, out, seconds, peak = sightline_run(work)
    children_max = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024
    print(
        f"hostile run: {seconds:.0f} s, peak memory of the run {peak / GB:.2f} GB (PSS summed "
        f"over its processes; largest process reaped {children_max / GB:.2f} GB RSS)"
    )
    assert rc == 3, out[-5000:]
    assert seconds < RUN_LIMIT_S
    assert peak < MEMORY_LIMIT, f"peak memory of the run {peak / GB:.2f} GB"
    assert (work / "reports" / "index.html").is_file()
    failed = summary_failures(work)
    for session in bundled:
        assert session not in failed, f"{session}: {failed.get(session)}"
    problems = []
    for probe, words in EXPECTED.items():
        if probe not in failed:
            problems.append(f"{probe}: not a failed row")
            continue
        error = failed[probe]["error"]
        missing = [w for w in words if w.lower() not in error.lower()]
        if missing:
            problems.append(f"{probe}: message {error!r} does not name {missing}")
    assert not problems, "\n".join(problems)
    # the NaN/1e308 gyro row is rejected with its reason; the session succeeds
    assert "probe_nan_gyro" not in failed, failed.get("probe_nan_gyro")
    rejected = pl.read_parquet(work / "intermediate" / "probe_nan_gyro" / "A" / "rejected.parquet")
    row = rejected.filter(pl.col("line") == facts["gyro_line"])
    assert row["reason"].to_list() == ["gyr_axis_out_of_range"], rejected
    # the text of the file outside the session folder was never read
    for path in (work / "intermediate").rglob("*.parquet"):
        frame = pl.read_parquet(path)
        if "text" in frame.columns:
            assert not frame["text"].str.contains(SECRET).any(), path
    for path in (work / "reports").rglob("*"):
        if path.is_file() and path.suffix in (".html", ".csv", ".json"):
            assert SECRET not in path.read_text(errors="replace"), path

    rc2, out2, _, _ = sightline_run(work)
    assert rc2 == 3, out2[-3000:]
    assert "Nothing to be done" in out2, out2[-3000:]


FULL_DISK_SESSIONS = ["wachusett_90_tripod", "mag_sweep_clean", "gyro_stationary"]


@pytest.mark.skipif(os.geteuid() != 0, reason="mounting a tmpfs needs root (CI runs as root)")
def test_a_full_disk_fails_the_session_alone_and_the_next_run_rebuilds_it(tmp_path):
    work = tmp_path / "work"
    copy_repo(work, FULL_DISK_SESSIONS)
    disk = work / "intermediate" / "wachusett_90_tripod"
    disk.mkdir(parents=True)
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=16m", "tmpfs", str(disk)])
    if mounted.returncode != 0:
        pytest.skip("cannot mount a tmpfs here (a container without CAP_SYS_ADMIN?)")
    try:
        fill = disk / "fill"
        with open(fill, "wb") as fh:  # fill the disk to the last byte
            try:
                while True:
                    fh.write(b"\0" * (1 << 20))
            except OSError:
                pass
        rc, out, _, _ = sightline_run(work)
        assert rc == 3, out[-5000:]
        assert "retries them" in out
        failed = summary_failures(work)
        assert list(failed) == ["wachusett_90_tripod"], failed
        assert "retried by the next run" in failed["wachusett_90_tripod"]["error"]
        assert "No space left on device" in failed["wachusett_90_tripod"]["error"]
        assert (work / "reports" / "index.html").is_file()
        fill.unlink()  # space freed: the next plain run rebuilds the session
        rc, out, _, _ = sightline_run(work)
        assert rc == 0, out[-5000:]
        assert summary_failures(work) == {}
        assert (disk / "A" / "orientation.parquet").is_file()
    finally:
        subprocess.run(["umount", "-l", str(disk)])
