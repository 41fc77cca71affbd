"""What the rule files need to build the DAG: per-session inputs, values and targets.

The rule files (``workflow/rules/*.smk``) import this module, :mod:`sightline.layout`,
:mod:`sightline.sessions.discovery` and :mod:`sightline.adapters.runner` when the workflow is
parsed, and nothing else of the package: every job on a cluster parses the workflow again, so
planning must not pay for numba, polars, matplotlib or great-tables (a test fails if it does:
``tests/unit/test_planning_imports.py``). The adapters, which do import them, are imported only
inside the job (:func:`sightline.adapters.runner.run_stage`).

Every function takes plain values (discovered sessions, paths, config mappings) and returns
paths or plain values; the values a stage reads from ``session.yaml`` reach it as ``params``
(so that editing them re-runs it).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from functools import cache
from pathlib import Path
from typing import Any

from sightline.calibration.sessions import named_calibrations
from sightline.layout import CALIBRATION_FILES, log_files
from sightline.settings.studies import Studies
from sightline.studies.scenarios import group_ids, load_scenarios

__all__ = [
    "calibration_input",
    "calibration_targets",
    "gps_static_entry",
    "gps_static_paper",
    "log_inputs",
    "mem_mb",
    "named_calibrations",
    "per_draws",
    "plan_targets",
    "observer_files",
    "runtime_min",
    "session_info",
    "session_targets",
    "study_chunk",
    "study_chunks",
    "study_outputs",
    "validation_info",
    "zero_error_groups",
]


# ---------------------------------------------------------------------------- job sizes
def mem_mb(base_mb: float, per_input_mb: float = 0.0) -> Callable[..., int]:
    """``resources: mem_mb`` of a rule: ``base_mb`` plus ``per_input_mb`` MB per MB of input.

    Returns a Snakemake resource function of ``(wildcards, input)``.
    """

    def size(wildcards: Any, input: Any) -> int:
        return int(base_mb + per_input_mb * input.size_mb)

    return size


def runtime_min(base_min: float, per_input_mb: float = 0.0) -> Callable[..., int]:
    """``resources: runtime`` (minutes): ``base_min`` plus ``per_input_mb`` min per MB of input."""

    def size(wildcards: Any, input: Any) -> int:
        return int(base_min + per_input_mb * input.size_mb)

    return size


# ------------------------------------------------------------------------------ sessions
def session_targets(sessions: Mapping[str, Any], inter: str, session_id: Any) -> list[str]:
    """``session.json`` of every session with a valid folder name (the others are listed as
    failed sessions by the field summary); ``validation.json`` of every observer of valid ones.

    ``session_id`` is the compiled pattern of a valid session id.
    """
    out = [f"{inter}/{sid}/session.json" for sid in sorted(sessions) if session_id.match(sid)]
    for sid, session in sorted(sessions.items()):
        if session.ok:
            out += [f"{inter}/{sid}/{o}/validation.json" for o in session.observers()]
    return out


# ------------------------------------------------------------------------------- plans
#: The outputs of one plan under ``reports/plans/<plan>/`` (rule ``plan``).
PLAN_FILES = ("map.png", "plan.geojson", "placements.csv", "placements.html")


def plan_targets(plans: Mapping[str, Any], plan_reports: str, plan_id: Any) -> list[str]:
    """The outputs of every discovered plan whose folder name is a valid id (an invalid
    ``plan.yaml`` too: its outputs are failure records)."""
    return [
        f"{plan_reports}/{p}/{name}"
        for p in sorted(plans)
        if plan_id.match(p)
        for name in PLAN_FILES
    ]


# ------------------------------------------------------------------------------- io
def log_inputs(path: str | Path) -> list[str]:
    """Extra inputs of ``ingest``: the stream files of a per-stream CSV folder, else none."""
    path = Path(path)
    return [str(p) for p in log_files(path)] if path.is_dir() else []


# ------------------------------------------------------------------------------- retries
#: set by ``sightline run`` for the pass that finishes a run after a failure of the machine
RETRY_PASS = "SIGHTLINE_RETRY_PASS"


def retried_sessions(sessions: Mapping[str, Any], folder: str | Path = ".") -> dict[str, Any]:
    """``{id: session}`` of the sessions with a retry note (a job of theirs failed for a reason
    of the machine: :func:`sightline.failures.write_retry`), each marked failed with the note's
    message, so that the pass that finishes the run (``sightline run``) leaves them out and
    the summary and index say they are retried; the next run tries them again."""
    import dataclasses

    from sightline.failures import RETRY_PREFIX, retry_notes

    notes = retry_notes(folder)
    return {
        sid: dataclasses.replace(sessions[sid], error=RETRY_PREFIX + message)
        for sid, message in notes.items()
        if sid in sessions and sessions[sid].ok
    }


# ----------------------------------------------------------------------------- validation
def validation_info(session: Any) -> dict[str, Any]:
    """The ``session.yaml`` values validation reads: kind and window."""
    return {"kind": session.spec["kind"], "window_s": session.spec.get("window_s")}


# ---------------------------------------------------------------------------- calibration
def calibration_input(
    sessions: Mapping[str, Any], raw_dir: str, inter_dir: str, session: str, sensor: str
) -> list[str]:
    """The calibration artifact of ``sensor`` that ``session`` uses ([] when none is usable)."""
    cal = named_calibrations(sessions, raw_dir, session)[sensor]
    return [f"{inter_dir}/{cal}/main/{CALIBRATION_FILES[sensor]}"] if cal else []


def calibration_targets(
    mag_sweeps: list[str], gyro_stills: list[str], inter_dir: str, reports_dir: str
) -> list[str]:
    """The calibration artifacts and reports of every calibration session."""
    out = []
    for cal in mag_sweeps:
        out += [
            f"{inter_dir}/{cal}/main/mag_calibration.json",
            f"{reports_dir}/{cal}/magnetometer.html",
        ]
    for cal in gyro_stills:
        out += [f"{inter_dir}/{cal}/main/gyro_bias.json", f"{reports_dir}/{cal}/gyroscope.html"]
    return out


# --------------------------------------------------------------------------------- field
def observer_files(inter: str, session: Any, name: str) -> list[str]:
    """``<inter>/<session>/<observer>/<name>`` for every observer of ``session``, in order."""
    return [f"{inter}/{session.id}/{o}/{name}" for o in session.observers()]


def session_info(session: Any, *keys: str) -> dict[str, Any]:
    """The session.yaml values a field stage reads (its ``params``: a change re-runs it).

    Keys: ``surveyed`` and ``clock_offset_s`` ({observer: value}), ``mode`` (``pairing``,
    default elapsed), ``tolerance_s`` (``pairing_tolerance_s``), or any top-level key.
    """
    spec = session.spec
    obs = spec.get("observers", {})
    info: dict[str, Any] = {"session": session.id, "observers": session.observers()}
    for key in keys:
        if key == "surveyed":
            info[key] = {o: obs[o].get("surveyed") for o in sorted(obs)}
        elif key == "clock_offset_s":
            info[key] = {o: obs[o].get("clock_offset_s", 0) for o in sorted(obs)}
        elif key == "mode":
            info[key] = spec.get("pairing", "elapsed")
        elif key == "tolerance_s":
            info[key] = spec.get("pairing_tolerance_s")
        else:
            info[key] = spec.get(key)
    return info


def gps_static_entry(paper_values: Mapping[str, Any], ref: str | None) -> dict[str, Any] | None:
    """The report's values for a gps_static session: ``paper_ref: gps_static_on_marker.<i>``
    names entry ``i`` of the list ``field_tests.gps_static_on_marker``; None otherwise."""
    name, _, index = (ref or "").partition(".")
    entries = (paper_values.get("field_tests") or {}).get(name)
    if isinstance(entries, list) and index.isdigit() and int(index) < len(entries):
        return dict(entries[int(index)])
    return None


@cache
def _paper_values(path: str) -> dict[str, Any]:
    import yaml

    from sightline.sessions.discovery import YAML_LOADER

    return yaml.load(Path(path).read_text(encoding="utf-8"), Loader=YAML_LOADER) or {}  # noqa: S506


def gps_static_paper(session: Any, paper_values_path: str | Path) -> dict[str, Any] | None:
    """The report's values for a gps_static session (its ``paper_ref``), or None."""
    return gps_static_entry(_paper_values(str(paper_values_path)), session.spec.get("paper_ref"))


# ------------------------------------------------------------------------------- studies
def study_outputs(reports_dir: str, studies: Mapping[str, Any]) -> dict[str, list[str]]:
    """Figure file names of the studies whose count depends on the config (for the rules).

    ``studies`` is the config's ``studies`` mapping (read as :class:`Studies`).
    """
    cfg = Studies.from_mapping(studies, "studies")
    sim = f"{reports_dir}/simulations"
    return {
        "mc3d_static": [
            f"{sim}/mc3d_static_scenario{s.name}.png" for s in cfg.mc3d_static.scenarios
        ],
        "mc3d_noise_sweep": [f"{sim}/mc3d_noise_{s}.png" for s in cfg.mc3d_noise_sweep.sweeps],
    }


def study_chunk(study_data: str, study: str, table: str, chunks: int) -> str:
    """One chunk's ``table`` file of a Monte Carlo ``study`` (with the ``{chunk}`` wildcard).

    ``chunks`` (``studies.chunks``) is part of the name, so that changing it makes new chunk
    files and reruns the gather (whose results stay the same bytes).
    """
    return f"{study_data}/chunks/{study}/{{chunk}}of{chunks}.{table}.parquet"


def study_chunks(study_data: str, study: str, table: str, chunks: int) -> list[str]:
    """The ``table`` files of every chunk of ``study`` (its gather rule's input)."""
    return [study_chunk(study_data, study, table, chunks).format(chunk=k) for k in range(chunks)]


def per_draws(base: float, per_million: float, iterations: int, chunks: int = 1) -> int:
    """A Monte Carlo job's size (``mem_mb`` in MB or ``runtime`` in minutes): ``base`` plus
    ``per_million`` per million draws the job handles (``iterations / chunks``)."""
    return int(base + per_million * int(iterations) / int(chunks) / 1e6)


def zero_error_groups(scenarios_file: str | Path) -> list[str]:
    """Ids of the 3-D zero-error scenario groups (one figure output each)."""
    return group_ids(load_scenarios(scenarios_file))
