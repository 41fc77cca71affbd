"""Session discovery and ``session.yaml`` validation.

A folder under ``raw/`` is a session when it holds a ``session.yaml``; its id is the folder
name. Each ``session.yaml`` is validated against ``workflow/schemas/session.schema.yaml``;
a problem is reported with the file, the key and what was expected, and only stops that
session.
"""

from __future__ import annotations

import copy
import datetime
import json
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

import jsonschema
import yaml

from sightline.errors import ConfigError, SessionError
from sightline.sessions.checks import early_problems
from sightline.settings.fusion import Fusion

SCHEMA_DIR = Path(__file__).resolve().parents[2] / "schemas"
SESSION_ID = re.compile(r"^[A-Za-z0-9_-]+$")
CALIBRATION_KINDS = ("magnetometer_sweep", "gyro_stationary", "gps_static")
#: Characters a log path may not hold: Snakemake reads ``<name>`` (path variables) and
#: ``{name}`` (wildcards) in a file path, and such a name would stop the whole workflow.
PATH_PLACEHOLDER_CHARS = "<>{}"
#: Config sections a session's ``params:`` may not override (a hostile session.yaml must not
#: lift the limits it is read within).
RUN_ONLY_SECTIONS = ("limits",)


@dataclass(frozen=True)
class Found:
    """A folder found under ``raw/``: its id (the folder's name), folder, parsed spec file
    and any error (the message names the file and key)."""

    id: str
    folder: Path
    spec: dict[str, Any] = field(default_factory=dict)
    error: str | None = None

    @property
    def ok(self) -> bool:
        return self.error is None


@dataclass(frozen=True)
class Session(Found):
    """A discovered session: its id, folder, parsed ``session.yaml`` and any error."""

    @property
    def kind(self) -> str | None:
        return self.spec.get("kind")

    def observers(self) -> list[str]:
        """Observer ids (sorted) of a field test; ``["main"]`` for a calibration session."""
        if self.kind == "field_test":
            return sorted(self.spec.get("observers", {}))
        return ["main"]

    def observer_spec(self, observer: str) -> dict[str, Any]:
        """The observer's block (``log``, ``format``, ...); a calibration session's own keys."""
        if self.kind == "field_test":
            return dict(self.spec["observers"][observer])
        return {k: self.spec[k] for k in ("log", "format", "clock_offset_s") if k in self.spec}

    def log_path(self, observer: str) -> Path:
        return self.folder / self.observer_spec(observer)["log"]


#: libyaml's safe loader where PyYAML has it (about 6x faster than the pure-Python one)
YAML_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


@cache
def _schema_text(name: str) -> str:
    return (SCHEMA_DIR / name).read_text(encoding="utf-8")


def load_schema(name: str) -> dict[str, Any]:
    """A JSON schema from ``workflow/schemas`` (``*.json``, or ``*.yaml``), a fresh copy."""
    text = _schema_text(name)
    if name.endswith(".json"):
        return json.loads(text)
    return yaml.load(text, Loader=YAML_LOADER)  # noqa: S506 (a safe loader)


def _key_path(error: jsonschema.ValidationError) -> str:
    parts = [str(p) for p in error.absolute_path]
    return ".".join(parts) if parts else "<top level>"


def _describe(error: jsonschema.ValidationError) -> str:
    """One line: which key, what was expected, what was found."""
    if error.validator == "additionalProperties":
        allowed = sorted(error.schema.get("properties", {}))
        extra = sorted(set(error.instance) - set(allowed))
        return (
            f"key '{_key_path(error)}': unknown key(s) {extra}; allowed keys are {allowed}"
            if allowed
            else f"key '{_key_path(error)}': {error.message}"
        )
    if error.validator == "enum":
        return (
            f"key '{_key_path(error)}': expected one of {error.validator_value}, "
            f"got {error.instance!r}"
        )
    return f"key '{_key_path(error)}': {error.message}"


def schema_errors(instance: Any, schema: Mapping[str, Any]) -> list[str]:
    """All schema violations of ``instance``, each as 'key ...: expected ...'."""
    validator = jsonschema.Draft202012Validator(schema)
    errors = sorted(validator.iter_errors(instance), key=lambda e: list(map(str, e.path)))
    return [_describe(e) for e in errors]


def _plain(value: Any) -> Any:
    """YAML dates (``date: 2018-08-20`` unquoted) as ISO strings, recursively."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_plain(v) for v in value]
    if isinstance(value, (datetime.date, datetime.datetime)):
        return value.isoformat()
    return value


def read_yaml(path: Path) -> Any:
    """Parse a YAML file; a syntax error names the file, line and column."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise SessionError(f"{path}: cannot be read as UTF-8 text: {exc}") from exc
    try:
        return _plain(yaml.load(text, Loader=YAML_LOADER))  # noqa: S506 (a safe loader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise SessionError(f"{path}:{where}: not valid YAML: {problem}") from exc


def validate_session_spec(path: Path, spec: Any, schema: Mapping[str, Any]) -> dict[str, Any]:
    """Validate a parsed ``session.yaml`` and the files it names; raise ``SessionError``."""
    if not isinstance(spec, dict):
        raise SessionError(f"{path}: expected a mapping of keys (kind, observers, ...)")
    problems = schema_errors(spec, schema)
    if problems:
        raise SessionError(f"{path}: " + "; ".join(problems))
    folder = path.parent
    logs = (
        [(f"observers.{o}.log", b["log"]) for o, b in sorted(spec["observers"].items())]
        if spec["kind"] == "field_test"
        else [("log", spec["log"])]
    )
    for key, rel in logs:
        bad = sorted({c for c in rel if c in PATH_PLACEHOLDER_CHARS})
        if bad:
            raise SessionError(
                f"{path}: key '{key}': log file name {rel!r} holds {' '.join(bad)}, which "
                "Snakemake reads as placeholders in a path; rename the file"
            )
        target = folder / rel
        if not target.exists():
            raise SessionError(f"{path}: key '{key}': log file {target} does not exist")
        if target.is_dir() and spec_format(spec, key) not in (None, "csv"):
            raise SessionError(
                f"{path}: key '{key}': {target} is a folder; only the csv format has one file "
                "per stream in a folder"
            )
    window = spec.get("window_s")
    if window is not None and not window[0] < window[1]:
        raise SessionError(
            f"{path}: key 'window_s': expected [start, end] with start < end, got {window}"
        )
    for o, block in sorted(spec.get("observers", {}).items()):
        axis = block.get("pointing_axis")
        if axis is not None and not any(abs(a) > 0 for a in axis):
            raise SessionError(
                f"{path}: key 'observers.{o}.pointing_axis': expected a non-zero vector, got {axis}"
            )
    return spec


def spec_format(spec: Mapping[str, Any], log_key: str) -> str | None:
    """The ``format:`` beside the ``log:`` named by ``log_key`` (``observers.A.log`` | ``log``)."""
    if log_key == "log":
        return spec.get("format")
    observer = log_key.split(".")[1]
    return spec["observers"][observer].get("format")


def load_session(folder: Path, schema: Mapping[str, Any] | None = None) -> Session:
    """Load one session folder; never raises, the error is kept on the ``Session``."""
    folder = Path(folder)
    path = folder / "session.yaml"
    if not SESSION_ID.match(folder.name):
        return Session(
            folder.name,
            folder,
            error=f"{folder}: session id '{folder.name}' must use only letters, digits, _ and -",
        )
    try:
        spec = validate_session_spec(
            path, read_yaml(path), schema or load_schema("session.schema.yaml")
        )
    except SessionError as exc:
        return Session(folder.name, folder, error=str(exc))
    return Session(folder.name, folder, spec=spec)


def discover_sessions(
    raw_dir: str | Path,
    config: Mapping[str, Any] | None = None,
    config_schema: Mapping[str, Any] | None = None,
    early_checks: bool = True,
) -> dict[str, Session]:
    """All sessions under ``raw_dir`` (folders holding ``session.yaml``), keyed by id, sorted.

    With ``config`` and ``config_schema``, a session whose ``params:`` override makes the
    config invalid is returned with that error too (so that it fails alone, like a malformed
    ``session.yaml``, instead of stopping the DAG when its parameters are first needed).
    Then a field test that names a calibration session that does not exist (or is invalid,
    or of the wrong kind), or whose magnetic declination cannot be found, gets that error
    (:func:`sightline.sessions.checks.early_problems`; the declination fallback is the
    config's ``fusion.declination_fallback_deg`` with the session's ``params:``, or the
    built-in default without ``config``), unless ``early_checks`` is false.
    """
    raw_dir = Path(raw_dir)
    if not raw_dir.is_dir():
        return {}
    schema = load_schema("session.schema.yaml")
    found = sorted(p.parent for p in raw_dir.glob("*/session.yaml"))
    sessions = {folder.name: load_session(folder, schema) for folder in found}
    if config is not None and config_schema is not None:
        for sid, session in sessions.items():
            if not session.ok:
                continue
            try:
                session_config(config, session, config_schema)
            except ConfigError as exc:
                sessions[sid] = Session(session.id, session.folder, session.spec, str(exc))
    if not early_checks:
        return sessions
    return with_early_problems(sessions, raw_dir, config, config_schema)


def declination_fallback(
    session: Session,
    config: Mapping[str, Any] | None,
    config_schema: Mapping[str, Any] | None,
) -> float | None:
    """``fusion.declination_fallback_deg`` as ``session`` sees it (built-in default: None)."""
    if config is None or config_schema is None:
        return Fusion().declination_fallback_deg
    return session_config(config, session, config_schema)["fusion"].get("declination_fallback_deg")


def with_early_problems(
    sessions: Mapping[str, Session],
    raw_dir: str | Path,
    config: Mapping[str, Any] | None = None,
    config_schema: Mapping[str, Any] | None = None,
    only: str | None = None,
) -> dict[str, Session]:
    """``sessions`` with the early problems of each valid field test (or of ``only``) set.

    References are looked up in ``sessions`` (named in messages as under ``raw_dir``); see
    :func:`sightline.sessions.checks.early_problems`.
    """
    out = dict(sessions)
    for sid, session in sessions.items():
        if not session.ok or (only is not None and sid != only):
            continue
        fallback = declination_fallback(session, config, config_schema)
        problems = early_problems(sessions, raw_dir, sid, fallback)
        if problems:
            out[sid] = Session(session.id, session.folder, session.spec, "; ".join(problems))
    return out


def deep_merge(base: Mapping[str, Any], override: Mapping[str, Any]) -> dict[str, Any]:
    """Return ``base`` with ``override`` merged in, recursively for nested mappings."""
    out = copy.deepcopy(dict(base))
    for key, value in override.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def session_config(
    config: Mapping[str, Any], session: Session, config_schema: Mapping[str, Any]
) -> dict[str, Any]:
    """The config as seen by one session: ``config.yaml`` with the session's ``params:``.

    Raises ``ConfigError`` naming the session file and key when the override is invalid.
    """
    override = session.spec.get("params") or {}
    if not override:  # config.yaml itself (validated when the DAG is built); do not mutate
        return config  # type: ignore[return-value]
    unknown = sorted(set(override) - set(config))
    if unknown:
        raise ConfigError(
            f"{session.folder / 'session.yaml'}: key 'params': unknown config section(s) "
            f"{unknown}; expected some of {sorted(config)}"
        )
    fixed = sorted(set(override) & set(RUN_ONLY_SECTIONS))
    if fixed:
        raise ConfigError(
            f"{session.folder / 'session.yaml'}: key 'params.{fixed[0]}': a session cannot "
            "change the run's input limits; set them in config/config.yaml"
        )
    merged = deep_merge(config, override)
    problems = schema_errors(merged, config_schema)
    if problems:
        raise ConfigError(
            f"{session.folder / 'session.yaml'}: key 'params' makes the config invalid: "
            + "; ".join(problems)
        )
    return merged


# --------------------------------------------------------------------------------- plans
#: The file that makes a folder under ``raw/`` a plan (:mod:`sightline.plans`).
PLAN_FILE = "plan.yaml"


@dataclass(frozen=True)
class PlanFile(Found):
    """A discovered plan (``raw/<id>/plan.yaml``); with an error, a failed plan."""


def validate_plan_spec(path: Path, spec: Any, schema: Mapping[str, Any]) -> dict[str, Any]:
    """Validate a parsed ``plan.yaml`` (schema ``plan.schema.yaml`` and the checks a schema
    cannot state); raise ``SessionError`` naming the file and key."""
    if not isinstance(spec, dict):
        raise SessionError(f"{path}: expected a mapping of keys (target, free_observers, ...)")
    problems = schema_errors(spec, schema)
    if problems:
        raise SessionError(f"{path}: " + "; ".join(problems))
    free = spec["free_observers"]
    fixed = sorted(spec.get("fixed_observers") or {})
    if len(fixed) + free["count"] < 2:
        raise SessionError(
            f"{path}: key 'free_observers.count': {free['count']} free and {len(fixed)} fixed "
            "observer(s); a fix needs at least two observers"
        )
    names = free.get("names")
    if names is not None and len(names) != free["count"]:
        raise SessionError(
            f"{path}: key 'free_observers.names': {len(names)} name(s) for count {free['count']}"
        )
    if names is not None and set(names) & set(fixed):
        raise SessionError(
            f"{path}: key 'free_observers.names': {sorted(set(names) & set(fixed))} "
            "also name fixed observers"
        )
    region = free["region"]
    ring = region.get("ring")
    if ring is not None and ring["min_range_m"] > ring["max_range_m"]:
        raise SessionError(
            f"{path}: key 'free_observers.region.ring': min_range_m {ring['min_range_m']} is "
            f"above max_range_m {ring['max_range_m']}"
        )
    box = region.get("box")
    if box is not None and not (box["south"] < box["north"] and box["west"] < box["east"]):
        raise SessionError(
            f"{path}: key 'free_observers.region.box': expected south < north and west < east"
        )
    for key, poly in (
        ("target.polygon", spec["target"].get("polygon")),
        ("free_observers.region.polygon", region.get("polygon")),
    ):
        if poly is None:
            continue
        for i, ring_ in enumerate(poly["coordinates"]):
            if list(ring_[0][:2]) != list(ring_[-1][:2]):
                raise SessionError(
                    f"{path}: key '{key}.coordinates.{i}': a linear ring must end where it "
                    "starts (RFC 7946 3.1.6)"
                )
    return spec


def load_plan(folder: Path, schema: Mapping[str, Any] | None = None) -> PlanFile:
    """Load one plan folder's ``plan.yaml``; never raises, the error is kept on the plan."""
    folder = Path(folder)
    if not SESSION_ID.match(folder.name):
        return PlanFile(
            folder.name,
            folder,
            error=f"{folder}: plan id '{folder.name}' must use only letters, digits, _ and -",
        )
    path = folder / PLAN_FILE
    try:
        spec = validate_plan_spec(path, read_yaml(path), schema or load_schema("plan.schema.yaml"))
    except SessionError as exc:
        return PlanFile(folder.name, folder, error=str(exc))
    return PlanFile(folder.name, folder, spec=spec)


def discover_plans(raw_dir: str | Path) -> dict[str, PlanFile]:
    """Every plan under ``raw_dir`` (folders holding ``plan.yaml``), keyed by id, sorted; read
    as session files are (:func:`read_yaml`) and validated at parse time, light."""
    raw_dir = Path(raw_dir)
    if not raw_dir.is_dir():
        return {}
    schema = load_schema("plan.schema.yaml")
    found = sorted(p.parent for p in raw_dir.glob(f"*/{PLAN_FILE}"))
    return {folder.name: load_plan(folder, schema) for folder in found}
