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
import os
import re
import stat
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

import yaml

from sightline.errors import ConfigError, SessionError, file_kind
from sightline.sessions.checks import early_problems
from sightline.settings.checks import non_finite, non_text_keys, schema_errors
from sightline.settings.fusion import Fusion
from sightline.settings.limits import Limits

SCHEMA_DIR = Path(__file__).resolve().parents[2] / "schemas"
#: A session or observer id, from its first character to its last (``\Z``: Python's ``$``
#: also matches before a final newline)
SESSION_ID = re.compile(r"\A[A-Za-z0-9_-]+\Z")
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


#: Deepest nesting of mappings and lists a ``session.yaml`` may have (the schema needs 4).
MAX_YAML_DEPTH = 32
#: Most values (scalars, mappings, lists) a ``session.yaml`` may hold; one needs about 100. It
#: bounds the work of the checks after parsing (300,000 numbers in 1 MB took 3 s to refuse).
MAX_YAML_NODES = 10_000
#: Name of the config key of the size limit, as named in messages.
SIZE_LIMIT_KEY = "limits.session_yaml_max_bytes"
OBSERVERS_LIMIT_KEY = "limits.observers_max_count"


class SessionYamlLoader(YAML_LOADER):  # type: ignore[misc,valid-type]
    """The safe loader, with timestamps kept as text and construction errors marked.

    A YAML date (``date: 2018-08-20`` unquoted) stays the string as written, so an impossible
    one (``2018-02-30``) is a schema-level problem of key ``date`` instead of a ``ValueError``;
    any other value that cannot be built (``!!float abc``) becomes a ``ConstructorError`` at
    its line and column.
    """

    def construct_object(self, node: yaml.Node, deep: bool = False) -> Any:
        try:
            return super().construct_object(node, deep=deep)
        except yaml.YAMLError:
            raise
        except Exception as exc:  # noqa: BLE001 (every error of one value names it)
            value = f" {node.value[:80]!r}" if isinstance(node, yaml.ScalarNode) else ""
            problem = f"{node.tag} value{value} cannot be read: {str(exc)[:200]}"
            raise yaml.constructor.ConstructorError(None, None, problem, node.start_mark) from exc


SessionYamlLoader.add_constructor(
    "tag:yaml.org,2002:timestamp", yaml.constructor.SafeConstructor.construct_yaml_str
)


class _NoAliasDumper(yaml.SafeDumper):
    """A safe dumper that writes a value used twice out twice (no ``&id001`` anchors)."""

    def ignore_aliases(self, data: Any) -> bool:
        return True


def dump_session_yaml(spec: Mapping[str, Any]) -> str:
    """``spec`` as ``session.yaml`` text that :func:`read_yaml` accepts (no anchors/aliases)."""
    return yaml.dump(
        dict(spec), Dumper=_NoAliasDumper, sort_keys=False, default_flow_style=None, width=100
    )


def resolved_inside(path: Path, folder: Path, what: str = "") -> Path:
    """``path`` with its symbolic links resolved; ``SessionError`` when it leaves ``folder``.

    ``folder`` is resolved too; ``what`` names the path after it in the message
    (``session folder``; empty: the path alone).
    """
    at = f"{path}: {what}" if what else f"{path}"
    try:
        real = path.resolve(strict=True)
        inside = folder.resolve(strict=True)
    except FileNotFoundError as exc:
        raise SessionError(f"{at}: does not exist") from exc
    except (OSError, RuntimeError) as exc:  # a symlink loop, a permission error
        raise SessionError(f"{at}: cannot be resolved: {exc}") from exc
    if real != inside and inside not in real.parents:
        raise SessionError(
            f"{at}: a symbolic link to {real}, outside its folder {inside}; copy it "
            "into the folder instead"
        )
    return real


def read_bounded(path: Path, max_bytes: int, folder: Path | None = None) -> bytes:
    """The bytes of a regular file of at most ``max_bytes``; ``SessionError`` otherwise.

    Checked before anything is opened: a symbolic link must resolve inside ``folder`` (when
    given), and the file must be a regular file (a FIFO or a device is never opened, so it
    cannot block or stream without end) no larger than ``max_bytes``. At most
    ``max_bytes + 1`` bytes are read, so a file that grows meanwhile is still refused.
    """
    try:
        st = os.lstat(path)
    except FileNotFoundError as exc:
        raise SessionError(f"{path}: does not exist") from exc
    except OSError as exc:
        raise SessionError(f"{path}: cannot be read: {exc}") from exc
    real = path
    if stat.S_ISLNK(st.st_mode):
        real = resolved_inside(path, folder if folder is not None else path.parent)
        st = os.stat(real)
    if not stat.S_ISREG(st.st_mode):
        raise SessionError(f"{path}: {file_kind(st.st_mode)}, not a regular file; not read")
    too_big = (
        f"{path}: larger than the limit of {max_bytes} bytes ({SIZE_LIMIT_KEY} in "
        "config/config.yaml); not read"
    )
    if st.st_size > max_bytes:
        raise SessionError(too_big.replace("larger than", f"{st.st_size} bytes, over"))
    flags = os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOFOLLOW", 0)
    try:
        fd = os.open(real, flags)
    except OSError as exc:
        raise SessionError(f"{path}: cannot be read: {exc}") from exc
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):  # replaced between the checks
            raise SessionError(f"{path}: not a regular file; not read")
        chunks, left = [], max_bytes + 1
        while left > 0:
            chunk = os.read(fd, min(left, 1 << 16))
            if not chunk:
                break
            chunks.append(chunk)
            left -= len(chunk)
    except OSError as exc:
        raise SessionError(f"{path}: cannot be read: {exc}") from exc
    finally:
        os.close(fd)
    data = b"".join(chunks)
    if len(data) > max_bytes:
        raise SessionError(too_big)
    return data


def _yaml_problem(path: Path, exc: yaml.YAMLError) -> SessionError:
    mark = getattr(exc, "problem_mark", None)
    where = f" line {mark.line + 1}, column {mark.column + 1}:" if mark else ""
    problem = getattr(exc, "problem", None) or str(exc)
    return SessionError(f"{path}:{where} not valid YAML: {problem}")


def check_yaml_events(
    path: Path, text: str, max_depth: int = MAX_YAML_DEPTH, max_nodes: int | None = None
) -> None:
    """Refuse anchors and aliases, nesting deeper than ``max_depth`` and (when given) more
    than ``max_nodes`` values (scalars, mappings, lists), before composing.

    The event stream is read without building anything, so a "billion laughs" document
    (aliases of aliases) or a file of ten thousand ``[`` costs its own size and nothing more.
    """
    depth = nodes = 0
    for event in yaml.parse(text, Loader=YAML_LOADER):
        mark = event.start_mark
        at = f"{path}: line {mark.line + 1}, column {mark.column + 1}"
        if isinstance(event, yaml.ScalarEvent | yaml.CollectionStartEvent):
            nodes += 1
            if max_nodes is not None and nodes > max_nodes:
                raise SessionError(
                    f"{at}: more than {max_nodes} values (scalars, mappings and lists); a "
                    "session.yaml holds about a hundred"
                )
        if isinstance(event, yaml.AliasEvent) or getattr(event, "anchor", None):
            raise SessionError(
                f"{at}: YAML anchors and aliases (&name, *name) are not accepted in a "
                "session.yaml; write the values out"
            )
        if isinstance(event, yaml.CollectionStartEvent):
            depth += 1
            if depth > max_depth:
                raise SessionError(
                    f"{at}: nested deeper than {max_depth} levels of mappings and lists; "
                    "a session.yaml needs 4"
                )
        elif isinstance(event, yaml.CollectionEndEvent):
            depth -= 1


def _key_of_mark(root: yaml.Node | None, mark: Any) -> str | None:
    """The key path of the node that starts at ``mark`` in the composed ``root``, or None."""
    stack: list[tuple[str, yaml.Node]] = [("", root)] if root is not None else []
    while stack:
        where, node = stack.pop()
        if node.start_mark.index == mark.index and where:
            return where
        if isinstance(node, yaml.MappingNode):
            for k, v in node.value:
                name = k.value if isinstance(k, yaml.ScalarNode) else "?"
                stack.append((f"{where}.{name}" if where else str(name), v))
        elif isinstance(node, yaml.SequenceNode):
            stack.extend((f"{where}[{i}]", v) for i, v in enumerate(node.value))
    return None


def read_yaml(
    path: Path,
    max_bytes: int | None = None,
    folder: Path | None = None,
    max_nodes: int | None = None,
) -> Any:
    """Parse a ``session.yaml`` safely; every problem is a ``SessionError`` naming the file.

    Read with :func:`read_bounded` (a regular file of at most ``max_bytes``, default the
    ``limits.session_yaml_max_bytes`` default; a symbolic link must stay inside ``folder``),
    checked by :func:`check_yaml_events` (no anchors or aliases, bounded nesting, at most
    ``max_nodes`` values when given), and built
    by :class:`SessionYamlLoader` (dates as text). A syntax error names the line and column;
    a value that cannot be built names its key, line and column.
    """
    limit = Limits().session_yaml_max_bytes if max_bytes is None else int(max_bytes)
    data = read_bounded(path, limit, folder)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SessionError(f"{path}: cannot be read as UTF-8 text: {exc}") from exc
    root = None
    try:
        check_yaml_events(path, text, max_nodes=max_nodes)
        loader = SessionYamlLoader(text)
        try:
            root = loader.get_single_node()
            return loader.construct_document(root) if root is not None else None
        finally:
            loader.dispose()
    except yaml.constructor.ConstructorError as exc:
        mark = exc.problem_mark
        key = _key_of_mark(root, mark) if mark is not None else None
        named = f" key '{key}':" if key else ""
        where = f" line {mark.line + 1}, column {mark.column + 1}:" if mark else ""
        raise SessionError(f"{path}:{where}{named} {exc.problem}") from exc
    except yaml.YAMLError as exc:
        raise _yaml_problem(path, exc) from exc


def validate_session_spec(
    path: Path, spec: Any, schema: Mapping[str, Any], max_observers: int | None = None
) -> dict[str, Any]:
    """Validate a parsed ``session.yaml`` and the files it names; raise ``SessionError``.

    ``max_observers``: the most observers a field test may name (default: the
    ``limits.observers_max_count`` default), checked first: each is a chain of jobs to plan.
    """
    if not isinstance(spec, dict):
        raise SessionError(f"{path}: expected a mapping of keys (kind, observers, ...)")
    limit = Limits().observers_max_count if max_observers is None else int(max_observers)
    observers = spec.get("observers")
    if isinstance(observers, dict) and len(observers) > limit:
        raise SessionError(
            f"{path}: key 'observers': {len(observers)} observers, over the limit of {limit} "
            f"({OBSERVERS_LIMIT_KEY} in config/config.yaml)"
        )
    problems = non_text_keys(spec) or non_finite(spec)  # a schema lets both through
    problems = problems or schema_errors(spec, schema) or id_problems(spec)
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
        if not os.path.lexists(target):
            raise SessionError(f"{path}: key '{key}': log file {target} does not exist")
        try:
            mode = os.stat(resolved_inside(target, folder)).st_mode
        except SessionError as exc:
            raise SessionError(f"{path}: key '{key}': {exc}") from exc
        if not (stat.S_ISREG(mode) or stat.S_ISDIR(mode)):
            raise SessionError(
                f"{path}: key '{key}': log file {target} is {file_kind(mode)}, not a regular "
                "file or a folder of stream files; not read"
            )
        if stat.S_ISDIR(mode) and spec_format(spec, key) not in (None, "csv"):
            raise SessionError(
                f"{path}: key '{key}': {target} is a folder; only the csv format has one file "
                "per stream in a folder"
            )
    date = spec.get("date")
    if date is not None and not _calendar_date(date):
        raise SessionError(f"{path}: key 'date': {date!r} is not a calendar date (YYYY-MM-DD)")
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


def _calendar_date(text: str) -> bool:
    if not re.fullmatch(r"[0-9]{4}-[0-9]{2}-[0-9]{2}", text):
        return False
    try:
        datetime.date.fromisoformat(text)
    except ValueError:
        return False
    return True


def id_problems(spec: Mapping[str, Any]) -> list[str]:
    """Observer and session ids of a schema-valid spec that are not ids (matched whole).

    The schema's patterns are matched by ``re.search``, where ``$`` also matches before a
    final newline; an id must match :data:`SESSION_ID` from its first character to its last.
    """
    named = [(f"observers.{o}", o) for o in spec.get("observers") or {}]
    named += [(f"calibration.{k}", v) for k, v in (spec.get("calibration") or {}).items()]
    return [
        f"key '{key}': {value!r} is not an id (only letters, digits, _ and -)"
        for key, value in named
        if not SESSION_ID.fullmatch(value)
    ]


def spec_format(spec: Mapping[str, Any], log_key: str) -> str | None:
    """The ``format:`` beside the ``log:`` named by ``log_key`` (``observers.A.log`` | ``log``)."""
    if log_key == "log":
        return spec.get("format")
    observer = log_key.split(".")[1]
    return spec["observers"][observer].get("format")


def load_session(
    folder: Path,
    schema: Mapping[str, Any] | None = None,
    max_bytes: int | None = None,
    within: Path | None = None,
    max_observers: int | None = None,
) -> Session:
    """Load one session folder; never raises, the error is kept on the ``Session``.

    ``max_bytes``: the size limit of its ``session.yaml`` (:func:`read_yaml`); ``within``:
    the folder (``raw/``) a symbolic link of the session folder must resolve inside;
    ``max_observers``: the most observers of a field test (:func:`validate_session_spec`). Any
    exception while reading or checking the file becomes the session's error, naming it.
    """
    folder = Path(folder)
    path = folder / "session.yaml"
    if not SESSION_ID.fullmatch(folder.name):
        return Session(
            folder.name,
            folder,
            error=f"{folder}: session id {folder.name!r} must use only letters, digits, _ and -",
        )
    try:
        if within is not None and folder.is_symlink():
            resolved_inside(folder, within, "session folder")
        spec = validate_session_spec(
            path,
            read_yaml(path, max_bytes, folder, MAX_YAML_NODES),
            schema or load_schema("session.schema.yaml"),
            max_observers,
        )
    except SessionError as exc:
        return Session(folder.name, folder, error=str(exc))
    except Exception as exc:  # noqa: BLE001 (one session's file must never stop the others)
        return Session(folder.name, folder, error=unexpected(path, exc))
    return Session(folder.name, folder, spec=spec)


def unexpected(path: Path, exc: BaseException) -> str:
    """The message of an exception none of the checks foresaw, naming the file."""
    return f"{path}: cannot be checked: {type(exc).__name__}: {exc}"


def session_folders(raw_dir: Path) -> list[Path]:
    """Folders of ``raw_dir`` holding a ``session.yaml`` entry (of any file type), sorted.

    The entry is not opened here (a FIFO or a link to a device is refused by :func:`read_yaml`).
    """
    return sorted(
        p for p in raw_dir.iterdir() if p.is_dir() and os.path.lexists(p / "session.yaml")
    )


def discover_sessions(
    raw_dir: str | Path,
    config: Mapping[str, Any] | None = None,
    config_schema: Mapping[str, Any] | None = None,
    early_checks: bool = True,
    max_bytes: int | None = None,
    max_observers: int | None = None,
) -> dict[str, Session]:
    """All sessions under ``raw_dir`` (folders holding ``session.yaml``), keyed by id, sorted.

    Each ``session.yaml`` is read within ``max_bytes`` and may name at most
    ``max_observers`` observers (defaults: the config's ``limits.session_yaml_max_bytes`` and
    ``limits.observers_max_count``, else their built-in defaults), and a session folder that
    is a symbolic link must resolve inside ``raw_dir``.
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
    limits = (config or {}).get("limits") or {}
    if max_bytes is None:
        max_bytes = limits.get("session_yaml_max_bytes")
    if max_observers is None:
        max_observers = limits.get("observers_max_count")
    schema = load_schema("session.schema.yaml")
    sessions = {
        folder.name: load_session(folder, schema, max_bytes, raw_dir, max_observers)
        for folder in session_folders(raw_dir)
    }
    if config is not None and config_schema is not None:
        for sid, session in sessions.items():
            if not session.ok:
                continue
            try:
                session_config(config, session, config_schema)
            except ConfigError as exc:
                sessions[sid] = Session(session.id, session.folder, session.spec, str(exc))
            except Exception as exc:  # noqa: BLE001 (that session fails alone)
                error = unexpected(session.folder / "session.yaml", exc)
                sessions[sid] = Session(session.id, session.folder, session.spec, error)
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
        try:
            fallback = declination_fallback(session, config, config_schema)
            problems = early_problems(sessions, raw_dir, sid, fallback)
        except Exception as exc:  # noqa: BLE001 (that session fails alone)
            problems = [unexpected(session.folder / "session.yaml", exc)]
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
    problems = non_finite(override, "params") or schema_errors(merged, config_schema)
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


def load_plan(
    folder: Path,
    schema: Mapping[str, Any] | None = None,
    max_bytes: int | None = None,
    within: Path | None = None,
) -> PlanFile:
    """Load one plan folder's ``plan.yaml``; never raises, the error is kept on the plan.

    Read as a ``session.yaml`` is (:func:`load_session`): within ``max_bytes``, a regular
    file, no anchors, a symbolic link of the folder resolving inside ``within``.
    """
    folder = Path(folder)
    if not SESSION_ID.fullmatch(folder.name):
        return PlanFile(
            folder.name,
            folder,
            error=f"{folder}: plan id {folder.name!r} must use only letters, digits, _ and -",
        )
    path = folder / PLAN_FILE
    try:
        if within is not None and folder.is_symlink():
            resolved_inside(folder, within, "plan folder")
        spec = validate_plan_spec(
            path, read_yaml(path, max_bytes, folder), schema or load_schema("plan.schema.yaml")
        )
    except SessionError as exc:
        return PlanFile(folder.name, folder, error=str(exc))
    except Exception as exc:  # noqa: BLE001 (one plan's file must never stop the others)
        return PlanFile(folder.name, folder, error=unexpected(path, exc))
    return PlanFile(folder.name, folder, spec=spec)


def discover_plans(
    raw_dir: str | Path, config: Mapping[str, Any] | None = None, max_bytes: int | None = None
) -> dict[str, PlanFile]:
    """Every plan under ``raw_dir`` (folders holding ``plan.yaml``), keyed by id, sorted; read
    as session files are (:func:`load_plan`; ``max_bytes`` default the config's
    ``limits.session_yaml_max_bytes``) and validated at parse time, light."""
    raw_dir = Path(raw_dir)
    if not raw_dir.is_dir():
        return {}
    if max_bytes is None:
        max_bytes = ((config or {}).get("limits") or {}).get("session_yaml_max_bytes")
    schema = load_schema("plan.schema.yaml")
    found = sorted(p for p in raw_dir.iterdir() if p.is_dir() and os.path.lexists(p / PLAN_FILE))
    return {folder.name: load_plan(folder, schema, max_bytes, raw_dir) for folder in found}
