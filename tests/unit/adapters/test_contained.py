"""Contained stages: a panic, MemoryError, an abort, a hang or a full disk in a session's job
(issue #20). The jobs run in a child process of a forkserver, as ingest and validate do."""

from __future__ import annotations

import os
import time
from pathlib import Path
from types import SimpleNamespace

import pytest

from sightline import failures
from sightline.adapters.runner import run_stage
from sightline.errors import EnvironmentFailure, environment_cause


def _params(
    name: str, timeout_min: float | None = 1.0, memory_max_mb: float | None = None
) -> SimpleNamespace:
    code = {"adapter": f"contained_adapters:{name}", "modules": {"workflow/x.py": "0" * 64}}
    return SimpleNamespace(code=code, timeout_min=timeout_min, memory_max_mb=memory_max_mb)


def _job(tmp_path: Path, name: str, **kw):
    outs = [str(tmp_path / "out.json"), str(tmp_path / "out.parquet")]
    log = [str(tmp_path / "job.log")]
    w = SimpleNamespace(session="s", observer="A")
    run_stage("ingest", [], outs, _params(name, **kw), w, log)
    return outs, Path(log[0]).read_text()


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # retry notes go to ./.snakemake/


def test_a_contained_job_runs_in_a_child_process(tmp_path):
    outs, log = _job(tmp_path, "ok")
    assert failures.read(outs[0]) is None
    import json

    assert json.loads(Path(outs[0]).read_text())["pid"] != os.getpid()
    assert "usage:" in log  # the child's own usage line


@pytest.mark.parametrize("timeout_min", [1.0, None])  # contained, and in this process
def test_a_panic_or_memory_error_is_the_sessions_failure(tmp_path, timeout_min):
    for name, text in (("panic", "Option::unwrap"), ("no_memory", "MemoryError")):
        outs, _ = _job(tmp_path, name, timeout_min=timeout_min)
        for path in outs:
            rec = failures.read(path)
            assert rec is not None and rec["failed_stage"] == "ingest", (name, path)
            assert text in rec["error"]


def test_an_abort_fails_the_session_alone_and_its_last_words_are_logged(tmp_path):
    outs, log = _job(tmp_path, "abort")
    rec = failures.read(outs[0])
    assert "was killed by SIGABRT" in rec["error"] and "job.log" in rec["error"]
    assert "panicked at polars" in log


def test_a_hang_is_stopped_at_the_time_limit(tmp_path):
    started = time.monotonic()
    outs, _ = _job(tmp_path, "hang", timeout_min=0.02)  # 1.2 s
    assert time.monotonic() - started < 30
    rec = failures.read(outs[1])
    assert "limits.stage_timeout_min" in rec["error"]


def test_a_process_over_the_memory_limit_is_stopped_and_fails_the_session(tmp_path):
    started = time.monotonic()
    outs, _ = _job(tmp_path, "hog", timeout_min=1.0, memory_max_mb=250.0)
    assert time.monotonic() - started < 30  # stopped at the limit, not at the time limit
    for path in outs:
        rec = failures.read(path)
        assert rec is not None and "limits.stage_memory_max_mb = 250 MB" in rec["error"]


def test_a_job_within_the_memory_limit_runs_as_usual(tmp_path):
    outs, _ = _job(tmp_path, "ok", memory_max_mb=4000.0)
    assert failures.read(outs[0]) is None


@pytest.mark.parametrize("timeout_min", [1.0, None])
def test_a_full_disk_is_not_cached_but_retried(tmp_path, timeout_min):
    with pytest.raises(EnvironmentFailure, match="next run retries it"):
        _job(tmp_path, "disk_full", timeout_min=timeout_min)
    assert not (tmp_path / "out.json").exists()  # no record: Snakemake will run it again
    notes = failures.retry_notes(tmp_path)
    assert list(notes) == ["s"] and "No space left on device" in notes["s"]
    failures.clear_retry_notes(tmp_path)
    assert failures.retry_notes(tmp_path) == {}


def test_environment_cause_reads_errno_messages_and_chains():
    assert environment_cause(OSError(28, "No space left on device")) is not None
    assert environment_cause(PermissionError(13, "Permission denied")) is None
    try:
        try:
            raise OSError("failed to write: No space left on device (os error 28)")
        except OSError as inner:
            raise RuntimeError("parquet write failed") from inner
    except RuntimeError as outer:
        assert environment_cause(outer) is not None
    assert environment_cause(ValueError("bad number")) is None


def test_a_fifo_or_device_among_the_inputs_is_never_opened(tmp_path):
    import signal

    fifo = tmp_path / "session.yaml"
    os.mkfifo(fifo)
    signal.alarm(10)  # a blocking open fails the test instead of hanging it
    try:
        assert failures.read(fifo) is None and failures.read("/dev/zero") is None
        assert failures.first_failure([str(fifo), "/dev/zero"]) is None
    finally:
        signal.alarm(0)
