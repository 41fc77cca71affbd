# Shared helpers for every stage family (paths, session discovery, per-session parameters).
# Every rule's run: block is run_stage(...) and its params include code=code_of(adapter):
# the adapter is imported when the job runs, its code fingerprint is a param (code edits rerun
# exactly the stages that run the edited module) and per-session failures become records.
import os
from pathlib import Path

# Planning is light: at parse time the rule files import only these modules (session
# discovery, paths, params, code fingerprints), never numba, polars, matplotlib or
# great-tables; the adapters are imported inside the job (tests/unit/dag/).
from sightline import dag
from sightline.adapters.runner import code_param as code_of
from sightline.adapters.runner import run_stage
from sightline.records import register_sessions, sidecar_path, tag_config, tagged
from sightline.sessions.discovery import (
    SESSION_ID,
    discover_plans,
    discover_sessions,
    load_schema,
    session_config,
)

RAW = config["paths"]["raw_dir"]
INTER = config["paths"]["intermediate_dir"]
REPORTS = config["paths"]["reports_dir"]
CONFIG_SCHEMA = load_schema("config.schema.json")
# a bad session.yaml or bad params: that session fails alone; each session.yaml is read
# within the config's limits (a regular file inside its folder, no aliases, bounded nesting,
# a bounded number of observers)
SESSIONS = discover_sessions(
    RAW,
    config,
    CONFIG_SCHEMA,
    max_bytes=config["limits"]["session_yaml_max_bytes"],
    max_observers=config["limits"]["observers_max_count"],
)
# A job that failed for a reason of the machine (a full disk, an I/O error) left a retry note
# and failed in Snakemake's terms; `sightline run` then finishes the run in a second pass
# (environment variable SIGHTLINE_RETRY_PASS) without those sessions, which the summary and
# the index list as retried; the next run tries them again (docs/reliability.md).
RETRIED = dag.retried_sessions(SESSIONS) if os.environ.get(dag.RETRY_PASS) else {}
SESSIONS = {**SESSIONS, **RETRIED}
# Provenance (sightline.records): config sections passed as params know which section they
# are, and each session's jobs record its session.yaml, so that `sightline audit` can compare
# a record with today's config and session files.
tag_config(config)
register_sessions(SESSIONS)
# Plans (raw/<p>/plan.yaml, workflow/rules/plans.smk): a field test whose folder holds a valid
# plan shows the plan's prediction beside its result (field_metrics).
PLANS = discover_plans(RAW, config)


def plan_of(session):
    """The valid plan.yaml spec in a session's folder, or None."""
    found = PLANS.get(session)
    return found.spec if found is not None and found.ok else None


# Job sizes (docs/cluster.md, "Sizing jobs"): each stage declares `threads:` and
# `resources:` (mem_mb in MB, runtime in minutes) measured with scripts/size_jobs.py; the
# size-dependent ones grow with the job's input (dag.mem_mb, dag.runtime_min). On a cluster
# the stages of one session run as one job: they share the group SESSION_GROUP.
SESSION_GROUP = "session_{session}"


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


_SESSION_CONFIGS = {}


def session_params(session, section):
    """Config section `section` as seen by `session` (config.yaml + session `params:`)."""
    if session not in _SESSION_CONFIGS:  # merged and validated once per session
        _SESSION_CONFIGS[session] = session_config(
            config, SESSIONS[session], CONFIG_SCHEMA
        )
    return tagged(_SESSION_CONFIGS[session][section], section, session)


def with_record(**outputs):
    """Named outputs, each with its provenance sidecar `<name>_record` (`<path>.provenance.json`):
    the record of a file whose format has no place for one (CSV), written by the same job.
    """
    out = {}
    for name, path in outputs.items():
        out[name] = path
        out[f"{name}_record"] = str(sidecar_path(path))
    return out


def report_failed_sessions():
    """Print one line per failed session of the field summary; exit 3 when there is one."""
    from sightline.failures import failure_lines

    lines = failure_lines(f"{REPORTS}/field_tests/summary.csv")
    for line in lines:
        print(line)
    if lines:
        raise SystemExit(3)


# Snakemake's report (`make report` = `snakemake --report reports/report.zip`): caption name
# (workflow/report/<name>.rst) -> (category, subcategory) of the outputs registered with
# `reported(path, name)`. Categories follow the stages; captions hold no session free text.
REPORT_SECTIONS = {
    "field_summary": ("Field tests", "Summary"),
    "field_session": ("Field tests", "{session}"),
    "gps_static": ("GPS on a marker", "{session}"),
    "calibration_magnetometer": ("Calibration", "{session}"),
    "calibration_gyroscope": ("Calibration", "{session}"),
    "zero_error_2d": ("Zero-error validation", "2-D (4.2)"),
    "zero_error_3d": ("Zero-error validation", "3-D (4.3)"),
    "mc2d_static": ("Studies", "2-D static (5.1.1)"),
    "mc2d_distance": ("Studies", "2-D distance (5.1.2)"),
    "angle_sweep_2d": ("Studies", "2-D angle sweep (5.1.3)"),
    "covariance_mapping": ("Studies", "Covariance mapping (5.1.4)"),
    "mc3d_static": ("Studies", "3-D static (5.2.1)"),
    "mc3d_noise_sweep": ("Studies", "3-D noise sweep (5.2.2)"),
    "mc3d_moving": ("Studies", "3-D moving observers (5.2.3)"),
    "efficiency": ("Studies", "Estimator efficiency"),
    "paper_comparison": ("Paper comparison", None),
}


def reported(path, name):
    """`path` (or a list of paths) in the report, captioned by workflow/report/<name>.rst."""
    category, subcategory = REPORT_SECTIONS[name]
    return report(
        path,
        caption=f"../report/{name}.rst",
        category=category,
        subcategory=subcategory,
    )
