"""``sightline run [SNAKEMAKE ARGS...]``: the whole pipeline, safely, in this folder.

What ``make`` runs. It

1. refuses to start while another run is in progress in the same folder (it holds an exclusive
   lock on ``.snakemake/sightline-run.lock`` for the whole run, and also looks for a
   ``snakemake`` process started by hand in this folder), with a message saying so;
2. recovers from a run that was killed (``kill -9``, power loss): Snakemake's own lock is left
   behind then, so it is removed (``snakemake --unlock``, safe because no run is alive) and the
   jobs that were cut off are re-run (``--rerun-incomplete``);
3. runs ``snakemake`` with the arguments given (the workflow profile adds all cores and
   ``--keep-going``);
4. when a job failed for a reason of the machine (a full disk, an I/O error: such failures
   are not cached, the job left a retry note, ``sightline.failures.write_retry``), finishes
   the run in a second ``snakemake`` pass without those sessions (environment variable
   ``SIGHTLINE_RETRY_PASS``), so that the summary and the index are built and list them as
   retried; the next run clears the notes and tries them again;
5. ends with one line per failed session (from ``reports/field_tests/summary.csv``).

Stopping this command (SIGTERM, SIGINT, SIGHUP) stops Snakemake with it: the signal is passed
on, and after a grace period Snakemake and every process under it (the jobs' child processes)
are killed; should this command be killed outright (SIGKILL), Snakemake gets SIGTERM from the
kernel (``PR_SET_PDEATHSIG``). No job is left running.

Exit status: 0 when every session succeeded, 3 when the run completed but some sessions failed
(their failure is in the summary and the index; every other result was built), otherwise the
status of ``snakemake`` (1: a job of the pipeline itself failed), 2 for a refused start, 128 +
the signal when it was stopped.
"""

from __future__ import annotations

import argparse
import fcntl
import os
import signal
import subprocess
import sys
from collections.abc import Mapping
from pathlib import Path

SESSIONS_FAILED = 3
LOCK_FILE = Path(".snakemake") / "sightline-run.lock"
SUMMARY = Path("reports") / "field_tests" / "summary.csv"


#: every argument this command does not know goes to snakemake
PASSTHROUGH = True


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.epilog = "Every other argument is passed to snakemake (e.g. --cores 2, -n, a target)."


def other_snakemake_pids(folder: Path) -> list[int]:
    """Pids of ``snakemake`` processes (other than this one's children) working in ``folder``."""
    here = folder.resolve()
    found = []
    for proc in Path("/proc").glob("[0-9]*"):
        try:
            if int(proc.name) == os.getpid() or Path(os.readlink(proc / "cwd")) != here:
                continue
            cmd = (proc / "cmdline").read_bytes().split(b"\0")
        except (OSError, ValueError):
            continue
        if any(part.endswith(b"snakemake") for part in cmd[:3]):
            found.append(int(proc.name))
    return sorted(found)


def _refuse(message: str) -> int:
    print(f"sightline run: {message}", file=sys.stderr)
    return 2


#: seconds Snakemake is given to stop after the signal is passed on, before SIGKILL
GRACE_S = 20.0
FORWARDED = (signal.SIGTERM, signal.SIGINT, signal.SIGHUP)


class Stopped(Exception):
    """This command was stopped by a signal (its number in ``signum``)."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def descendants(pid: int) -> list[int]:
    """Pids of every process under ``pid`` (children, their children, ...), from /proc."""
    children: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            children.setdefault(int(fields[1]), []).append(int(stat.parent.name))
        except (OSError, ValueError, IndexError):
            continue
    out, todo = [], [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            out.append(child)
            todo.append(child)
    return out


def _stop(proc: subprocess.Popen, signum: int) -> None:
    """Pass ``signum`` to Snakemake; after :data:`GRACE_S`, kill it and all under it."""
    under = descendants(proc.pid)
    try:
        proc.send_signal(signum)
        proc.wait(GRACE_S)
    except subprocess.TimeoutExpired:
        pass
    for pid in [proc.pid, *under, *descendants(proc.pid)]:
        try:
            os.kill(pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
    proc.wait()


def _die_with_parent() -> None:  # (in the child, before exec)
    import ctypes

    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGTERM))  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def _snakemake(*args: str, env: Mapping[str, str] | None = None) -> int:
    """Run snakemake; a signal that stops this command stops it (and its jobs) too."""
    exe = Path(sys.executable).with_name("snakemake")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "snakemake"]
    proc = subprocess.Popen([*cmd, *args], env=env, preexec_fn=_die_with_parent)

    def _forward(signum, _frame):
        raise Stopped(signum)

    previous = {s: signal.signal(s, _forward) for s in FORWARDED}
    try:
        return proc.wait()
    except Stopped as stop:
        for s in FORWARDED:  # a second signal while stopping is ignored
            signal.signal(s, signal.SIG_IGN)
        print(f"sightline run: stopped by {signal.Signals(stop.signum).name}; stopping "
              "snakemake and its jobs", file=sys.stderr)  # fmt: skip
        _stop(proc, stop.signum)
        return 128 + stop.signum
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


#: snakemake options that choose the workflow (passed on to ``--unlock`` as well)
WORKFLOW_OPTIONS = ("-s", "--snakefile", "--configfile", "--configfiles", "-d", "--directory")


def workflow_options(passthrough: list[str]) -> list[str]:
    """The options of ``passthrough`` that select the workflow, with their values."""
    out: list[str] = []
    for k, arg in enumerate(passthrough):
        name = arg.split("=", 1)[0]
        if name in WORKFLOW_OPTIONS:
            out.append(arg)
            if "=" not in arg and k + 1 < len(passthrough):
                out.append(passthrough[k + 1])
    return out


def run(args: argparse.Namespace) -> int:
    from sightline.dag import RETRY_PASS
    from sightline.failures import clear_retry_notes, failure_lines, retry_notes

    folder = Path.cwd()
    LOCK_FILE.parent.mkdir(exist_ok=True)
    with open(LOCK_FILE, "a+") as lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return _refuse(
                f"another Sightline run is in progress in {folder}; wait for it to finish "
                "(or stop it) and run again"
            )
        others = other_snakemake_pids(folder)
        if others:
            return _refuse(
                f"snakemake is already running in {folder} (pid {', '.join(map(str, others))}); "
                "wait for it to finish (or stop it) and run again"
            )
        locks = Path(".snakemake") / "locks"
        if locks.is_dir() and any(locks.iterdir()):
            print(
                "sightline run: a previous run did not finish (it was killed); removing its "
                "lock and re-running the jobs it cut off",
                file=sys.stderr,
            )
            _snakemake("--unlock", "--quiet", *workflow_options(list(args.passthrough)))
        clear_retry_notes()  # every job that failed for a reason of the machine is tried again
        rc = _snakemake("--rerun-incomplete", *args.passthrough)
        retried = retry_notes()
        if rc not in (0, SESSIONS_FAILED) and rc < 128 and retried:
            print(
                f"sightline run: {len(retried)} session(s) failed for a reason of the machine "
                f"({', '.join(sorted(retried))}); nothing of theirs is cached and the next run "
                "retries them; finishing the summary and the index without them",
                file=sys.stderr,
            )
            env = {**os.environ, RETRY_PASS: "1"}
            rc = _snakemake("--rerun-incomplete", *args.passthrough, env=env)
    if rc == SESSIONS_FAILED:
        return rc  # the workflow's onsuccess handler has printed the failed sessions
    if rc != 0:
        return rc
    lines = failure_lines(SUMMARY)
    for line in lines:
        print(line)
    return SESSIONS_FAILED if lines else 0
