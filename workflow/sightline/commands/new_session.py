"""``sightline new-session raw/<name> LOG LOG [LOG ...]``: a field-test session in one command.

Each LOG (one per observer, in order A, B, ... or ``--names``) is read with its format detected
from the content and validated as a field-test log (``sightline validate``); the session's
``date`` is the UTC date of the earliest GPS fix stamped in Unix time unless ``--date`` gives it;
with ``--pairing clock`` the logs must overlap on their clocks. Only then is the folder made,
each log *copied* into it as ``<observer><extension>`` (the originals are never moved or
changed; a log already inside the folder is used where it is), and ``session.yaml`` written
and checked as the pipeline will check it.

The folder may not exist yet, or hold only the logs given; anything else in it (an existing
``session.yaml``, other files) is refused unless ``--force``, which overwrites ``session.yaml``
and the copies of the same names and never deletes a file.

Exit status: 0 the session was written; 1 the logs cannot make a field test, or an option is
wrong (the message names the log or option; nothing is written); 2 usage error.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from sightline.errors import ConfigError, SessionError, SightlineError
from sightline.io import read_log
from sightline.sessions import create
from sightline.sessions.discovery import (
    SESSION_ID,
    dump_session_yaml,
    load_schema,
    load_session,
    schema_errors,
)
from sightline.settings.validation import Validation
from sightline.validation.observer import validate_observer

DEFAULT_CONFIG = Path("config/config.yaml")
HEADER = (
    "# Written by `sightline new-session` (docs/sessions.md); edit it freely, then check it with\n"
    "# `sightline validate <this folder>`.\n"
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("folder", type=Path, help="session folder to create, e.g. raw/my_test")
    parser.add_argument("logs", nargs="+", type=Path, metavar="LOG", help="one log per observer")
    parser.add_argument(
        "--names",
        default=None,
        help="observer ids, comma-separated, in log order (default A,B,...)",
    )
    parser.add_argument(
        "--pointing-axis",
        action="append",
        default=None,
        metavar="AXIS",
        help="device-frame axis aimed at the target: back_camera, top_edge or X,Y,Z (write "
        "--pointing-axis=-1,0,0 for a leading minus); once for all observers or once per log "
        "in log order (default: config fusion.default_pointing_axis)",
    )
    parser.add_argument(
        "--date", default=None, help="recording date YYYY-MM-DD (default: from GPS time)"
    )
    parser.add_argument(
        "--target",
        default=None,
        metavar="LAT,LON[,ALT_M]",
        help="the target's true position (degrees, metres); omit for an unknown target",
    )
    parser.add_argument(
        "--pairing",
        choices=("elapsed", "clock"),
        default="elapsed",
        help="elapsed: logs recorded one after the other (default); clock: simultaneous logs "
        "on a shared clock, which must overlap",
    )
    parser.add_argument(
        "--window",
        nargs=2,
        type=float,
        default=None,
        metavar=("START_S", "END_S"),
        help="analyse only this span of each log, seconds from its start",
    )
    parser.add_argument(
        "--calibration",
        action="append",
        default=None,
        metavar="KEY=SESSION",
        help="a calibration session beside the new one: magnetometer=ID, gyroscope=ID (repeatable)",
    )
    parser.add_argument("--description", default=None, help="free text (default: the logs' names)")
    parser.add_argument(
        "--config",
        type=Path,
        default=None,
        help=f"config whose 'validation' and 'fusion' sections apply (default {DEFAULT_CONFIG} "
        "when it exists, else built-in defaults)",
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="write into a folder that holds other files (overwrites session.yaml and "
        "same-named copies; deletes nothing)",
    )


@dataclass
class Observer:
    """One observer of the new session: its source log and what validation found."""

    name: str
    source: Path
    dest: str
    in_place: bool
    fmt: str
    report: dict[str, Any]
    first_fix: Any = None
    block: dict[str, Any] = field(default_factory=dict)


def _load_config(path: Path | None) -> dict[str, Any]:
    if path is None:
        if not DEFAULT_CONFIG.is_file():
            return {}
        path = DEFAULT_CONFIG
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise SessionError(f"--config {path}: cannot be read: {exc}") from exc
    if not isinstance(data, dict):
        raise SessionError(f"--config {path}: expected a mapping of config sections")
    return data


def _inside(path: Path, folder: Path) -> bool:
    return folder.resolve() in path.resolve().parents


def _check_folder(folder: Path, logs: list[Path], force: bool) -> None:
    if not SESSION_ID.match(folder.name):
        raise SessionError(
            f"{folder}: the session id '{folder.name}' must use only letters, digits, _ and -"
        )
    if folder.exists() and not folder.is_dir():
        raise SessionError(f"{folder}: exists and is not a folder")
    if not folder.is_dir() or force:
        return
    given = {p.resolve() for p in logs}
    others = sorted(p.name for p in folder.iterdir() if p.resolve() not in given)
    if others:
        raise SessionError(
            f"{folder}: already holds {', '.join(others[:5])}{' ...' if len(others) > 5 else ''}; "
            "choose a new folder, or --force to write into it (nothing is deleted)"
        )


def _read(name: str, log: Path, limits: Validation, window: Any) -> tuple[str, dict, Any]:
    """Detect, read and validate one log; raise ``SessionError`` naming it when it cannot serve."""
    if not log.exists():
        raise SessionError(f"observer {name}: log {log} does not exist")
    try:
        parsed = read_log(log)
        result = validate_observer(
            parsed.streams, parsed.unread, parsed.info, log, limits, "field_test", window, str(log)
        )
    except SightlineError as exc:
        raise SessionError(f"observer {name}: {exc}") from exc
    if result.problems:
        raise SessionError(
            f"observer {name}: {log} cannot serve a field test: " + "; ".join(result.problems)
        )
    fix = create.first_fix_utc(result.streams["gps"], float(parsed.info["time_unit_s"]))
    return parsed.format, result.report, fix


def plan(args: argparse.Namespace) -> tuple[list[Observer], dict[str, Any], list[str]]:
    """Check everything and build the session; nothing is written. Returns (observers, spec,
    notes)."""
    logs: list[Path] = list(args.logs)
    folder: Path = args.folder
    if len(logs) < 2:
        raise SessionError(
            f"a field test needs two or more logs (one per observer), got {len(logs)}: "
            + ", ".join(map(str, logs))
        )
    seen: dict[Path, Path] = {}
    for log in logs:
        if log.exists() and log.resolve() in seen:
            raise SessionError(
                f"{log}: the same log is given twice (also as {seen[log.resolve()]})"
            )
        seen[log.resolve()] = log
    _check_folder(folder, logs, args.force)
    names = create.observer_names(len(logs), args.names)
    axes = create.pointing_axes(len(logs), args.pointing_axis)
    target = create.parse_target(args.target) if args.target else None
    date = create.parse_date(args.date) if args.date else None
    window = list(args.window) if args.window else None
    if window is not None and not (0 <= window[0] < window[1]):
        raise SessionError(f"--window: expected 0 <= START_S < END_S, got {window}")
    calibration = create.parse_calibration(args.calibration, folder.parent)
    config = _load_config(args.config)
    try:
        limits = Validation.from_mapping(config.get("validation"), "validation")
    except (ConfigError, KeyError) as exc:
        raise SessionError(f"config section 'validation': {exc}") from exc
    observers = []
    for name, log in zip(names, logs, strict=True):
        fmt, report, fix = _read(name, log, limits, window)
        in_place = _inside(log, folder)
        dest = str(log.resolve().relative_to(folder.resolve())) if in_place else None
        observers.append(
            Observer(name, log, dest or create.copied_name(name, log), in_place, fmt, report, fix)
        )
    dests = [o.dest for o in observers]
    if len(set(dests)) != len(dests):
        raise SessionError(f"two logs would have the same name in {folder}: {dests}")
    notes = []
    fixes = [(o.first_fix, o) for o in observers if o.first_fix is not None]
    if date is None and fixes:
        first, who = min(fixes, key=lambda f: f[0])
        date = first.date().isoformat()
        notes.append(
            f"date {date}: UTC date of the first GPS fix ({who.source}, {first:%H:%M:%S} UTC)"
        )
        other = sorted({f.date().isoformat() for f, _ in fixes} - {date})
        if other:
            notes.append(f"warning: other logs start on {', '.join(other)} (UTC)")
    elif date is None:
        fallback = (config.get("fusion") or {}).get("declination_fallback_deg")
        if fallback is None:
            raise SessionError(
                "no date: no log has GPS fixes stamped in Unix time (their clocks count from "
                "the phone's boot), and the magnetic declination needs the date; give --date "
                "YYYY-MM-DD"
            )
        notes.append(f"no date: the declination is the config fallback, {fallback} deg")
    if args.pairing == "clock":
        create.check_overlap(
            {o.name: create.clock_span_s(o.report, window) for o in observers},
            {o.name: str(o.source) for o in observers},
        )
    for o, axis in zip(observers, axes, strict=True):
        o.block = {"log": o.dest, "format": o.fmt}
        if axis is not None:
            o.block["pointing_axis"] = axis
    description = args.description or (
        "Field test made by sightline new-session from "
        + ", ".join(f"{o.source.name} ({o.name})" for o in observers)
    )
    spec = create.session_spec(
        {o.name: o.block for o in observers},
        description=description,
        date=date,
        target=target,
        pairing=args.pairing,
        window_s=window,
        calibration=calibration,
    )
    problems = schema_errors(spec, load_schema("session.schema.yaml"))
    if problems:
        raise SessionError(f"{folder / 'session.yaml'}: " + "; ".join(problems))
    return observers, spec, notes


def write(folder: Path, observers: list[Observer], spec: dict[str, Any]) -> list[Path]:
    """Make the folder, copy the logs, write ``session.yaml``; return the paths written."""
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for o in observers:
        if o.in_place:
            continue
        dest = folder / o.dest
        if o.source.is_dir():
            shutil.copytree(o.source, dest, dirs_exist_ok=True)
        else:
            shutil.copy2(o.source, dest)
        written.append(dest)
    path = folder / "session.yaml"
    path.write_text(HEADER + dump_session_yaml(spec))
    written.append(path)
    return written


def _summary(o: Observer) -> str:
    streams = o.report["streams"]
    counts = ", ".join(
        f"{s} {streams[s]['rows_validated']}" for s in ("acc", "gyr", "mag", "gps") if s in streams
    )
    span = o.report["time"]["log_span_s"]
    where = "in place" if o.in_place else f"copied from {o.source}"
    return f"  {o.name}: {o.dest} ({where}; {o.fmt}; {counts}; {span[1] - span[0]:.1f} s)"


def run(args: argparse.Namespace) -> int:
    folder: Path = args.folder
    existed = folder.exists()
    try:
        observers, spec, notes = plan(args)
    except SessionError as exc:
        print(f"sightline new-session: {exc}", file=sys.stderr)
        print("nothing was written", file=sys.stderr)
        return 1
    write(folder, observers, spec)
    session = load_session(folder)
    if not session.ok:  # the checks above mirror the pipeline's; this should not happen
        if not existed:
            shutil.rmtree(folder, ignore_errors=True)
        print(f"sightline new-session: {session.error}", file=sys.stderr)
        return 1
    print(f"wrote {folder / 'session.yaml'} (session {session.id}, {len(observers)} observers)")
    for o in observers:
        print(_summary(o))
    for n in notes:
        print(f"  {n}")
    print(f"next: check {folder / 'session.yaml'}, then run `make`")
    return 0
