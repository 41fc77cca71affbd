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
4. ends with one line per failed session (from ``reports/field_tests/summary.csv``).

Exit status: 0 when every session succeeded, 3 when the run completed but some sessions failed
(their failure is in the summary and the index; every other result was built), otherwise the
status of ``snakemake`` (1: a job of the pipeline itself failed), 2 for a refused start.
"""

from __future__ import annotations

import argparse
import fcntl
import os
import subprocess
import sys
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


def _snakemake(*args: str) -> int:
    exe = Path(sys.executable).with_name("snakemake")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "snakemake"]
    return subprocess.call([*cmd, *args])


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
    from sightline.failures import failure_lines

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
        rc = _snakemake("--rerun-incomplete", *args.passthrough)
    if rc == SESSIONS_FAILED:
        return rc  # the workflow's onsuccess handler has printed the failed sessions
    if rc != 0:
        return rc
    lines = failure_lines(SUMMARY)
    for line in lines:
        print(line)
    return SESSIONS_FAILED if lines else 0
