"""A session's stage in a child process: a hang, a crash or an abort fails that session alone.

The stages that read a session's raw input (``ingest``, ``validate``: their rules have the
param ``timeout_min``, ``limits.stage_timeout_min``) do not run in the Snakemake process,
where every job is a thread and one abort (polars, a segfault, the out-of-memory killer) or
one hang would take every job down. :func:`run_contained` runs the job
(:func:`sightline.adapters.runner.run_here`) in a process forked from a *forkserver*: a clean
process started once per run that has already imported the readers and polars, so a job's
process starts in a few tens of milliseconds instead of the ~0.5 s of a new interpreter
(docs/performance.md, "Contained stages").

What can happen to the child, and what the parent makes of it:

* it ends normally: its outputs are results or failure records (written by the child);
* a failure of the machine (:class:`sightline.errors.EnvironmentFailure`): the job fails in
  Snakemake's terms and the next run retries it;
* it runs past the time limit, or its resident memory grows past the memory limit (looked at
  every 0.1 s): it is killed, and the job's outputs become failure records naming the limit;
* it dies (a signal, an abort, a non-zero exit): the job's outputs become failure records
  naming the signal; what the child printed last (a Rust panic, say) is in the job's log;
  a child stopped with the run (SIGTERM, SIGINT, SIGHUP) is not a result: it is retried.

Only this module's plain values cross to the child (:class:`Named` lists of strings and the
rule's params), never Snakemake's objects, so the child does not import Snakemake.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Mapping, Sequence
from typing import Any

from sightline.adapters.runner import environment_failure, fail_job, run_here
from sightline.errors import EnvironmentFailure

#: what the forkserver imports before it forks any job (``__main__``: so that a child does not
#: import the Snakemake script again; see multiprocessing's forkserver)
PRELOAD = (
    "__main__",
    "sightline.adapters.runner",
    "sightline.adapters.io",
    "sightline.adapters.validation",
)

#: a child that dies of these was stopped with the run, not by its input
STOPPED = frozenset({signal.SIGTERM, signal.SIGINT, signal.SIGHUP, signal.SIGQUIT})

_LOCK = threading.Lock()
_CONTEXT: list[Any] = []


def _context() -> Any:
    with _LOCK:
        if not _CONTEXT:
            ctx = multiprocessing.get_context("forkserver")
            ctx.set_forkserver_preload(list(PRELOAD))
            _CONTEXT.append(ctx)
        return _CONTEXT[0]


class Named(list):
    """A plain stand-in for Snakemake's ``Namedlist``: the items, and the names as attributes
    (what :func:`sightline.adapters.common.param` and the job records use)."""

    def __init__(self, values: Sequence[Any] = (), names: dict[str, Any] | None = None):
        super().__init__(values)
        self._names = dict(names or {})

    def __getattr__(self, name: str) -> Any:
        try:
            return self.__dict__["_names"][name]
        except KeyError:
            raise AttributeError(name) from None

    def keys(self):
        return self._names.keys()

    def items(self):
        return self._names.items()


def _text(value: Any) -> Any:
    """File names as ``str`` (Snakemake's are ``str`` subclasses), lists of them as lists."""
    if isinstance(value, str | os.PathLike):
        return str(os.fspath(value))
    return [_text(v) for v in value]


def plain(named: Any, files: bool = True) -> Named:
    """``named`` (a Snakemake ``Namedlist`` or a mapping) as a :class:`Named`; ``files``:
    its values are file names (inputs, outputs, wildcards), else any picklable values."""
    if named is None:
        return Named()
    if isinstance(named, Mapping):
        values, items = [], dict(named)
    elif hasattr(named, "items") and callable(named.items):  # a Namedlist
        values, items = list(named), dict(named.items())
    elif hasattr(named, "__dict__") and not isinstance(named, list):  # a namespace
        values, items = [], dict(vars(named))
    else:
        values, items = list(named), {}
    convert = _text if files else (lambda v: v)
    values = [convert(v) for v in values]
    return Named(values, {k: convert(v) for k, v in items.items()})


def _child(payload: tuple, conn: Any) -> None:
    """The job in the child process: ``run_here``; the outcome goes back through ``conn``."""
    stage, input, output, params, wildcards, log, threads = payload
    if log:  # what the child prints (a Rust panic, a warning) goes to the job's log
        os.makedirs(os.path.dirname(log[0]) or ".", exist_ok=True)
        fd = os.open(log[0], os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
        os.dup2(fd, 1)
        os.dup2(fd, 2)
        os.close(fd)
    try:
        run_here(stage, input, output, params, wildcards, log, threads)
        outcome = ("ok", "")
    except EnvironmentFailure as exc:
        outcome = ("retry", str(exc))
    except BaseException as exc:  # noqa: BLE001  (reported to the parent, which raises it)
        outcome = ("error", f"{type(exc).__name__}: {exc}")
    conn.send(outcome)
    conn.close()


def _death(exitcode: int | None) -> str:
    if exitcode is not None and exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = f"signal {-exitcode}"
        hint = " (the kernel's out-of-memory killer sends it)" if name == "SIGKILL" else ""
        return f"was killed by {name}{hint}"
    return f"exited with status {exitcode}"


#: how often the parent looks at the child's memory, s
WATCH_S = 0.1


def resident_mb(pid: int) -> float:
    """Resident memory (MB) of process ``pid`` (``/proc/<pid>/statm``); 0 when unknown."""
    try:
        with open(f"/proc/{pid}/statm") as fh:
            pages = int(fh.read().split()[1])
    except (OSError, ValueError, IndexError):
        return 0.0
    return pages * os.sysconf("SC_PAGE_SIZE") / 1e6


def _watch(proc: Any, timeout_s: float, memory_max_mb: float | None) -> str | None:
    """Wait for ``proc``: ``"time"`` when it runs past ``timeout_s``, ``"memory"`` when its
    resident memory exceeds ``memory_max_mb`` (looked at every :data:`WATCH_S`), None when
    it ended by itself."""
    deadline = time.monotonic() + timeout_s
    while True:
        left = deadline - time.monotonic()
        if left <= 0:
            return "time" if proc.is_alive() else None
        proc.join(min(WATCH_S, left) if memory_max_mb else left)
        if not proc.is_alive():
            return None
        if memory_max_mb and resident_mb(proc.pid) > memory_max_mb:
            return "memory"


def run_contained(
    stage: str,
    input: Any,
    output: Any,
    params: Any,
    wildcards: Any,
    log: Sequence[str],
    threads: int,
    timeout_s: float,
    memory_max_mb: float | None = None,
) -> None:
    """Run a session's job in a child process, at most ``timeout_s`` seconds and, when
    ``memory_max_mb`` is given, at most that resident memory (MB, :func:`_watch`).

    Raises
    ------
    EnvironmentFailure
        The job failed for a reason of the machine (retried by the next run).
    RuntimeError
        The job itself failed outside its session's stage (as it would in the process).
    """
    payload = (
        stage,
        plain(input),
        plain(output),
        plain(params, files=False),
        plain(wildcards),
        [str(p) for p in log],
        threads,
    )
    ctx = _context()
    receive, send = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(payload, send), name=f"sightline-{stage}")
    proc.start()
    send.close()
    over = _watch(proc, timeout_s, memory_max_mb)
    if over is not None:
        proc.kill()
        proc.join()
        if over == "time":
            message = (
                f"the stage ran longer than limits.stage_timeout_min = {timeout_s / 60:g} min "
                "and was stopped (an input that makes a reader hang, or a machine far too busy)"
            )
        else:
            message = (
                f"the stage's process used more than limits.stage_memory_max_mb = "
                f"{memory_max_mb:g} MB of memory and was stopped (an input far larger than it "
                "looks, or a limit too low for this log)"
            )
        fail_job(stage, input, output, params, wildcards, log, message)
        return
    try:
        outcome = receive.recv() if receive.poll() else None
    except (EOFError, OSError):  # the child died before it could answer
        outcome = None
    receive.close()
    if outcome is None and proc.exitcode is not None and -proc.exitcode in STOPPED:
        # the run is being stopped (the group got the signal): not a result of the input
        session = str(getattr(wildcards, "session", ""))
        error = EnvironmentFailure(f"the stage was stopped ({_death(proc.exitcode)})")
        raise environment_failure(stage, output, session, error, log)
    if outcome is None:
        where = f"; its last words are in {log[0]}" if log else ""
        message = f"the stage's process {_death(proc.exitcode)}{where}"
        fail_job(stage, input, output, params, wildcards, log, message)
        return
    kind, message = outcome
    if kind == "retry":
        raise EnvironmentFailure(message)
    if kind == "error":
        raise RuntimeError(f"{stage}: {message}")
