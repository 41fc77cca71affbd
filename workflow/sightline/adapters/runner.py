"""How a rule's ``run:`` block calls its adapter: lazily, with its code, failures as data.

Every rule's ``run:`` block is one call of :func:`run_stage`; the rule's param ``code``
(:func:`code_param`) names the adapter function and fingerprints the package modules it runs.
The adapter module is imported only when the job runs; the job runs in a job context
(:data:`sightline.records.CURRENT_JOB`), so every file it writes carries the job's record
(stage, the rule's params, inputs with SHA-256, outputs, the fingerprint as ``code``; being a
param, the fingerprint also reruns the job when the code changes). For the stages of one
session a failure is data: an input that is a failure record, or an exception in the adapter,
makes every output of the job a failure record (:mod:`sightline.failures`) and the job
succeeds, so the other sessions, the summary and the index are still built in the same run.
"""

from __future__ import annotations

import importlib
import inspect
import logging
import time
import traceback
from collections.abc import Callable, Sequence
from contextvars import ContextVar
from pathlib import Path
from typing import Any

from sightline import failures
from sightline.codehash import CURRENT_CODE
from sightline.errors import EnvironmentFailure, environment_cause
from sightline.records import CURRENT_JOB, files_of, is_sidecar, make_job, stamp


def adapter(target: str) -> Callable[..., Any]:
    """The adapter function named ``"package.module:function"`` (imported now)."""
    module, _, name = target.partition(":")
    return getattr(importlib.import_module(module), name)


_files = files_of


def _log(log: Sequence[str], stage: str, level: int, message: str) -> None:
    if not log:
        return
    Path(log[0]).parent.mkdir(parents=True, exist_ok=True)
    with open(log[0], "a", encoding="utf-8") as fh:
        fh.write(f"{logging.getLevelName(level)} sightline.{stage}: {message}\n")


def _provenance(stage: str, inputs: list[str]) -> dict[str, Any]:
    from sightline.provenance import provenance_record

    return provenance_record(stage, {}, sorted(p for p in inputs if Path(p).is_file()))


def record_failure(
    stage: str,
    output: Any,
    failure: dict[str, Any],
    inputs: list[str],
) -> None:
    """Write ``failure`` as every output file of the job (removing any partial result), each
    with the job's record (a sidecar is written with the file it describes)."""
    prov = _provenance(stage, inputs)
    for path in _files(output):
        if is_sidecar(path):
            continue
        p = Path(path)
        if p.is_file():
            p.unlink()
        failures.write(p, failure, prov)
        stamp(p)


def code_param(target: str) -> dict[str, Any]:
    """The rule param ``code``: the adapter ``target`` and the fingerprint of what it runs.

    Parameters
    ----------
    target : str
        ``"sightline.adapters.<family>[.<module>]:<function>"``.

    Returns
    -------
    dict
        ``{"adapter": target, "modules": {path: sha256}}``
        (:func:`sightline.codehash.code_fingerprint` of the adapter's module).
    """
    from sightline.codehash import code_fingerprint

    module, sep, name = target.partition(":")
    if not sep or not name:
        raise ValueError(f"{target!r}: expected 'package.module:function'")
    return {"adapter": target, "modules": code_fingerprint(module)}


def _takes_wildcards(fn: Callable[..., Any]) -> bool:
    return "wildcards" in inspect.signature(fn).parameters


def _unit_of(wildcards: Any) -> str | None:
    """The session (or plan: its outputs are failure records alike) a job works for."""
    if wildcards is None:
        return None
    return getattr(wildcards, "session", None) or getattr(wildcards, "plan", None)


def run_stage(
    stage: str,
    input: Any,
    output: Any,
    params: Any,
    wildcards: Any,
    log: Sequence[str],
    threads: int = 1,
) -> None:
    """Run one job: the adapter named by ``params.code`` with the rule's objects.

    Parameters
    ----------
    stage : str
        The rule's name (recorded in failure records).
    input, output, params, wildcards, log
        Snakemake's objects for the job, passed on to the adapter (``wildcards`` only when
        the adapter takes it). ``params.code`` is :func:`code_param` of the adapter; a
        ``params.timeout_min`` runs a session's job in a child process with that time limit
        (and ``params.memory_max_mb``, its memory limit: :mod:`sightline.adapters.contained`).
    threads : int
        The job's ``threads:`` (what Snakemake granted), for the adapter's parallel code
        (:func:`job_threads`).

    Notes
    -----
    A job with a ``session`` wildcard is a stage of one session (a ``plan`` wildcard: of one
    plan): an input that is a failure record, or any exception in the adapter
    (``MemoryError`` and polars' ``PanicException`` too), makes every output a failure record
    and the job succeeds; in a child process, so do a crash and going over the time limit. A
    failure of the machine (a full disk, an I/O error:
    :func:`sightline.errors.environment_cause`) is not a result: the job fails with
    :class:`sightline.errors.EnvironmentFailure` and the next run retries it. Any other job
    fails as usual.
    """
    session = _unit_of(wildcards)
    timeout_min = getattr(params, "timeout_min", None)
    if session is not None and timeout_min is not None:
        from sightline.adapters.contained import run_contained

        memory_mb = getattr(params, "memory_max_mb", None)
        run_contained(
            stage, input, output, params, wildcards, log, threads, 60.0 * timeout_min, memory_mb
        )
        return
    run_here(stage, input, output, params, wildcards, log, threads)


def run_here(
    stage: str,
    input: Any,
    output: Any,
    params: Any,
    wildcards: Any,
    log: Sequence[str],
    threads: int = 1,
) -> None:
    """:func:`run_stage` in this process (what a child process runs for a contained job)."""
    code = getattr(params, "code", None) or {}
    session = _unit_of(wildcards)
    token = CURRENT_CODE.set(tuple(sorted(dict(code.get("modules") or {}).items())))
    # every file the job writes carries its record (sightline.records)
    job = CURRENT_JOB.set(make_job(stage, input, output, params, wildcards))
    granted = JOB_THREADS.set(max(1, int(threads)))
    started = time.perf_counter()
    try:
        if session is None:
            fn = adapter(code["adapter"])
            fn(*_adapter_args(fn, input, output, params, wildcards, log))
            return
        try:
            _run_session_stage(stage, code, input, output, params, wildcards, log, session)
        except (KeyboardInterrupt, SystemExit):
            raise
        except BaseException as exc:
            if environment_cause(exc) is None:
                raise
            raise environment_failure(stage, output, session, exc, log) from exc
    finally:
        CURRENT_CODE.reset(token)
        CURRENT_JOB.reset(job)
        JOB_THREADS.reset(granted)
        _log_quietly(log, stage, logging.INFO, usage_line(time.perf_counter() - started))


def _adapter_args(fn: Callable[..., Any], input, output, params, wildcards, log) -> tuple:
    if _takes_wildcards(fn):
        return (input, output, params, wildcards, log)
    return (input, output, params, log)


def _run_session_stage(stage, code, input, output, params, wildcards, log, session) -> None:
    """One session's stage: an upstream failure passed on, an exception made a record."""
    inputs = _files(input)
    upstream = failures.first_failure(inputs)
    if upstream is not None:
        path, failure = upstream
        failure = {**failure, "session": session, "upstream": path}
        _log(log, stage, logging.WARNING, f"not run: {path} is a failure record "
             f"({failure['failed_stage']}: {failure['error']})")  # fmt: skip
        record_failure(stage, output, failure, inputs)
        return
    fn = adapter(code["adapter"])
    try:
        fn(*_adapter_args(fn, input, output, params, wildcards, log))
    except (KeyboardInterrupt, SystemExit):
        raise
    # any failure of one session is that session's result: MemoryError, and polars'
    # PanicException (a BaseException) too; a failure of the machine is not (run_here)
    except BaseException as exc:
        if environment_cause(exc) is not None:
            raise
        user = isinstance(exc, _user_errors())
        detail = "" if user else f" ({type(exc).__name__})"
        failure = failures.record(stage, f"{exc}{detail}", session)
        _log(log, stage, logging.ERROR, f"failed: {failure['error']}")
        if not user:
            _log(log, stage, logging.ERROR, traceback.format_exc())
        record_failure(stage, output, failure, inputs)


def environment_failure(
    stage: str, output: Any, session: str, exc: BaseException, log: Sequence[str]
) -> EnvironmentFailure:
    """The error that fails a job for a reason of the machine, its outputs removed and a
    retry note left (:func:`sightline.failures.write_retry`)."""
    cause = environment_cause(exc) or exc
    if isinstance(cause, EnvironmentFailure):
        message = str(cause)
    else:
        message = (
            f"failed for a reason of the machine, not of its input ({type(cause).__name__}: "
            f"{cause})"
        )
    outputs = _files(output)
    for path in outputs:
        try:
            Path(path).unlink(missing_ok=True)
        except OSError:
            pass
    failures.write_retry(str(session), stage, message, outputs)
    _log_quietly(log, stage, logging.ERROR, f"session {session}: {message}")
    return EnvironmentFailure(
        f"{stage} of session {session}: {message}; nothing is cached: the next run retries it"
    )


def _log_quietly(log: Sequence[str], stage: str, level: int, message: str) -> None:
    try:
        _log(log, stage, level, message)
    except OSError:  # the disk that failed may hold the log too
        pass


def fail_job(
    stage: str,
    input: Any,
    output: Any,
    params: Any,
    wildcards: Any,
    log: Sequence[str],
    message: str,
) -> None:
    """Make every output of a session's job a failure record with ``message`` (for a job
    whose process crashed or ran out of time: :mod:`sightline.adapters.contained`)."""
    session = str(_unit_of(wildcards))
    job = CURRENT_JOB.set(make_job(stage, input, output, params, wildcards))
    try:
        failure = failures.record(stage, message, session)
        _log(log, stage, logging.ERROR, f"failed: {message}")
        record_failure(stage, output, failure, _files(input))
    except (KeyboardInterrupt, SystemExit):
        raise
    except BaseException as exc:
        if environment_cause(exc) is None:
            raise
        raise environment_failure(stage, output, session, exc, log) from exc
    finally:
        CURRENT_JOB.reset(job)


def usage_line(elapsed_s: float) -> str:
    """What a job used, for sizing ``threads:`` and ``resources:`` (docs/cluster.md).

    The peak RSS is the process's: the job's own where the job is a process of its own, the
    whole Snakemake process's (a local run, a cluster group job) where jobs share one.
    """
    import resource

    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return f"usage: {elapsed_s:.2f} s in the stage, peak RSS {peak_mb:.0f} MB of its process"


#: The ``threads:`` of the job running in this thread (set by :func:`run_stage`).
JOB_THREADS: ContextVar[int] = ContextVar("sightline_job_threads", default=1)


def job_threads() -> int:
    """The threads the running job may use (its rule's ``threads:``, as Snakemake granted)."""
    return JOB_THREADS.get()


def _user_errors() -> tuple[type[Exception], ...]:
    from sightline.errors import SightlineError

    return (SightlineError,)
