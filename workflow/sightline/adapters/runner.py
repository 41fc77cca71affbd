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
        the adapter takes it). ``params.code`` is :func:`code_param` of the adapter.
    threads : int
        The job's ``threads:`` (what Snakemake granted), for the adapter's parallel code
        (:func:`job_threads`).

    Notes
    -----
    A job with a ``session`` wildcard is a stage of one session (a ``plan`` wildcard: of one
    plan): an input that is a failure record, or an exception in the adapter, makes every
    output a failure record and the job succeeds. Any other job fails as usual.
    """
    code = getattr(params, "code", None) or {}
    session = _unit_of(wildcards)
    inputs = _files(input)
    token = CURRENT_CODE.set(tuple(sorted(dict(code.get("modules") or {}).items())))
    # every file the job writes carries its record (sightline.records)
    job = CURRENT_JOB.set(make_job(stage, input, output, params, wildcards))
    granted = JOB_THREADS.set(max(1, int(threads)))
    started = time.perf_counter()
    try:
        if session is not None:
            upstream = failures.first_failure(inputs)
            if upstream is not None:
                path, failure = upstream
                failure = {**failure, "session": session, "upstream": path}
                _log(log, stage, logging.WARNING, f"not run: {path} is a failure record "
                     f"({failure['failed_stage']}: {failure['error']})")  # fmt: skip
                record_failure(stage, output, failure, inputs)
                return
        fn = adapter(code["adapter"])
        args = (input, output, params, wildcards, log) if _takes_wildcards(fn) else (
            input, output, params, log)  # fmt: skip
        if session is None:
            fn(*args)
            return
        try:
            fn(*args)
        except Exception as exc:  # any failure of one session is that session's result
            detail = "" if isinstance(exc, _user_errors()) else f" ({type(exc).__name__})"
            failure = failures.record(stage, f"{exc}{detail}", session)
            _log(log, stage, logging.ERROR, f"failed: {failure['error']}")
            if not isinstance(exc, _user_errors()):
                _log(log, stage, logging.ERROR, traceback.format_exc())
            record_failure(stage, output, failure, inputs)
    finally:
        CURRENT_CODE.reset(token)
        CURRENT_JOB.reset(job)
        JOB_THREADS.reset(granted)
        _log(log, stage, logging.INFO, usage_line(time.perf_counter() - started))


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
