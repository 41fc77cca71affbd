# Shared helpers for every stage family (paths, session discovery, per-session parameters).
# Every rule's run: block is run_stage(...) and its params include code=code_of(adapter):
# the adapter is imported when the job runs, its code fingerprint is a param (code edits rerun
# exactly the stages that run the edited module) and per-session failures become records.
from pathlib import Path

from sightline.adapters.runner import code_param as code_of
from sightline.adapters.runner import run_stage
from sightline.sessions.discovery import discover_sessions, load_schema, session_config

RAW = config["paths"]["raw_dir"]
INTER = config["paths"]["intermediate_dir"]
REPORTS = config["paths"]["reports_dir"]
CONFIG_SCHEMA = load_schema("config.schema.yaml")
SESSIONS = discover_sessions(
    RAW, config, CONFIG_SCHEMA
)  # bad params: that session fails alone

# Each stage family appends the final targets it contributes; the default target and the
# index page collect them. Entries are strings or callables returning lists of strings.
TARGETS = []


def all_targets():
    """Every final target registered by the stage families (index page last)."""
    out = []
    for item in TARGETS:
        out.extend(item() if callable(item) else [item])
    return out


def sessions_of_kind(*kinds):
    """Ids of valid sessions of the given kinds, sorted."""
    return [s.id for s in SESSIONS.values() if s.ok and s.kind in kinds]


def failed_sessions():
    """{session id: error message} for sessions whose session.yaml cannot be used."""
    return {s.id: s.error for s in SESSIONS.values() if not s.ok}


def simulated_sessions():
    """Ids of sessions whose session.yaml marks them `simulated: true`, sorted."""
    return sorted(s.id for s in SESSIONS.values() if s.ok and s.spec.get("simulated"))


def session_params(session, section):
    """Config section `section` as seen by `session` (config.yaml + session `params:`)."""
    return session_config(config, SESSIONS[session], CONFIG_SCHEMA)[section]


def report_failed_sessions():
    """Print one line per failed session of the field summary; exit 3 when there is one."""
    from sightline.failures import failure_lines

    lines = failure_lines(f"{REPORTS}/field_tests/summary.csv")
    for line in lines:
        print(line)
    if lines:
        raise SystemExit(3)
