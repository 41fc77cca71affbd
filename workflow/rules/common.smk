# Shared helpers for all rule files: paths, session discovery, per-session parameters.
from pathlib import Path

from sightline.sessions import discover_sessions, load_schema, session_config

RAW = config["paths"]["raw_dir"]
INTER = config["paths"]["intermediate_dir"]
REPORTS = config["paths"]["reports_dir"]
CONFIG_SCHEMA = load_schema("config.schema.yaml")
SESSIONS = discover_sessions(RAW)

# Each rule file appends the final targets it contributes; `rule all` and the index page
# collect them. Entries are strings or callables returning lists of strings.
TARGETS = []


wildcard_constraints:
    session=r"[A-Za-z0-9_-]+",
    observer=r"[A-Za-z0-9_-]+",


def all_targets():
    """Every final target registered by the rule files (index page last)."""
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


def session_params(session, section):
    """Config section `section` as seen by `session` (config.yaml + session `params:`)."""
    return session_config(config, SESSIONS[session], CONFIG_SCHEMA)[section]
