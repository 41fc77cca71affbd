"""Settings of the limits on what one input may cost: bytes read, line length, stage time."""

from __future__ import annotations

from dataclasses import dataclass

from sightline.settings.base import Section, setting


@dataclass(frozen=True)
class Limits(Section):
    """``limits``: bounds that keep one hostile or broken input from taking down the run."""

    DESCRIPTION = (
        "Bounds on what one session's input may cost (docs/reliability.md, 'Limits'): an input "
        "over a limit fails its session alone, with a message naming the file."
    )
    log_max_bytes: int = setting(
        2_000_000_000,
        "bytes",
        "largest content of one log file, after gzip decompression (checked while streaming)",
        minimum=1,
    )
    line_max_bytes: int = setting(
        4096,
        "bytes",
        "longest line of a log (checked while streaming, before the reader sees the line)",
        minimum=16,
    )
    stage_timeout_min: float = setting(
        15.0,
        "min",
        "wall-clock limit of a stage that reads a session's raw input (ingest, validate), run "
        "in a child process; a stage over it fails its session",
        exclusiveMinimum=0,
    )
    stage_memory_max_mb: float = setting(
        8000.0,
        "MB",
        "resident memory limit of a stage that reads a session's raw input (ingest, validate), "
        "watched in its child process; a stage over it is stopped and fails its session (a "
        "valid 2 GB log needs about 6 GB in ingest)",
        exclusiveMinimum=0,
    )
    session_yaml_max_bytes: int = setting(
        1_000_000,
        "bytes",
        "largest session.yaml read (when the workflow is planned); a larger one fails "
        "check_session",
        minimum=1,
    )
    observers_max_count: int = setting(
        16,
        "count",
        "most observers of one field test (each is a chain of jobs to plan); more fail "
        "check_session",
        minimum=2,
    )
