"""Rule adapter of the sessions family: ``check_session``.

A session whose ``session.yaml`` is invalid fails here, alone, with the message naming the
file, the key and what was expected; a valid one gets ``intermediate/<s>/session.json`` (the
parsed spec).
"""

from __future__ import annotations

from sightline.adapters.common import param, stage_log
from sightline.errors import SessionError
from sightline.provenance import write_json


def run_check_session(input, output, params, wildcards, log) -> None:
    """Rule ``check_session``: fail with the session's error, or write its parsed spec."""
    with stage_log(log, "check_session") as logger:
        error = param(params, "error")
        if error:
            raise SessionError(error)
        spec = dict(param(params, "spec") or {})
        logger.info("session %s: session.yaml is valid (kind %s)", wildcards.session, spec["kind"])
        write_json(
            {"session": wildcards.session, "spec": spec},
            output[0],
            "check_session",
            {},
            [input[0]],
        )
