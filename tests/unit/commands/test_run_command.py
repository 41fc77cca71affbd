"""``sightline run``: the pass that finishes a run after a failure of the machine (issue #20).

Snakemake itself is replaced by a stand-in that records its calls; the workflow's side of the
retry pass (sessions with a retry note left out and reported as retried) is checked on its
functions.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from sightline import dag, failures
from sightline.adapters.field.reports import failed_stages
from sightline.commands import run as run_cmd
from sightline.sessions.discovery import Session


@pytest.fixture
def folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(run_cmd, "other_snakemake_pids", lambda folder: [])
    return tmp_path


def _fake_snakemake(monkeypatch, results):
    calls = []

    def fake(*args, env=None):
        calls.append((args, dict(env or {}).get(dag.RETRY_PASS)))
        rc, note = results[len(calls) - 1]
        if note:
            failures.write_retry("s1", "ingest", "failed for a reason of the machine", ["x"])
        return rc

    monkeypatch.setattr(run_cmd, "_snakemake", fake)
    return calls


def test_a_failure_of_the_machine_is_finished_in_a_second_pass(folder, monkeypatch):
    failures.write_retry("old", "ingest", "a note of an earlier run", ["y"])
    calls = _fake_snakemake(monkeypatch, [(1, True), (3, False)])
    rc = run_cmd.run(argparse.Namespace(passthrough=["--cores", "2"]))
    assert rc == 3
    assert [env for _, env in calls] == [None, "1"]  # the second pass leaves s1 out
    assert list(failures.retry_notes()) == ["s1"]  # the earlier run's note was cleared


def test_a_failure_without_a_retry_note_is_not_retried(folder, monkeypatch):
    calls = _fake_snakemake(monkeypatch, [(1, False)])
    assert run_cmd.run(argparse.Namespace(passthrough=[])) == 1
    assert len(calls) == 1


def test_retried_sessions_are_failed_with_their_stage(tmp_path):
    sessions = {s: Session(s, Path("raw") / s, {"kind": "field_test"}) for s in ("s1", "s2")}
    failures.write_retry(
        "s1", "ingest", "failed for a reason of the machine (ENOSPC)", [], tmp_path
    )
    retried = dag.retried_sessions(sessions, tmp_path)
    assert list(retried) == ["s1"] and not retried["s1"].ok
    got = failed_stages({"s1": retried["s1"].error}, [])
    assert got["s1"]["failed_stage"] == "ingest"
    assert "retried by the next run" in got["s1"]["error"] and "ENOSPC" in got["s1"]["error"]
