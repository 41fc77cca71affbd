"""Settings of the input limits: how much of one input a run may read (issue #20).

A single input (a ``session.yaml``, a log) fails alone when it is over one of these limits;
the limits keep planning and each stage within bounded time and memory
(docs/reliability.md, "Input limits").
"""

from __future__ import annotations

from dataclasses import dataclass

from sightline.settings.base import Section, setting


@dataclass(frozen=True)
class Limits(Section):
    """``limits``: the largest input a run reads."""

    DESCRIPTION = "The largest inputs a run reads; an input over a limit fails its session alone."
    session_yaml_bytes: int = setting(
        1_000_000,
        "bytes",
        "largest session.yaml read; a larger one fails check_session (read at planning time)",
        minimum=1,
    )
