"""``sightline validate PATH...``: check recordings before adding them to ``raw/``.

Each PATH is a log file (Sensor Fusion, GnssLogger, CSV; plain or gzip), a folder of
per-stream CSV files, or a session folder (holding ``session.yaml``: its ``session.yaml`` is
validated too, with the workflow's early checks: calibration sessions it names must exist and
its magnetic declination must be findable; each observer's log is read with the session's
kind, format and window).
Prints per stream: rows read and kept, sampling rate, time span, NaN %, gaps, samples in the
window, and the dropped / repaired rows by reason. Exit status: 0 every log is usable, 1 some
log (or ``session.yaml``) is not usable, 2 usage error (a PATH that does not exist, a bad
``--config``).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TextIO

import yaml

from sightline.errors import ConfigError, SightlineError
from sightline.io import FORMATS, ReadLimits, read_log
from sightline.sessions.discovery import (
    Session,
    discover_sessions,
    load_schema,
    session_config,
    with_early_problems,
)
from sightline.settings.checks import non_finite
from sightline.settings.validation import Validation
from sightline.validation.observer import validate_observer
from sightline.validation.report import summary_tables
from sightline.validation.streams import KINDS

DEFAULT_CONFIG = Path("config/config.yaml")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("paths", nargs="+", metavar="PATH", help="log files or session folders")
    parser.add_argument(
        "--format", choices=FORMATS, default=None, help="format of log files (default: detect)"
    )
    parser.add_argument(
        "--kind",
        choices=KINDS,
        default="field_test",
        help="session kind a log file is checked for (default field_test; session folders "
        "use their own)",
    )
    parser.add_argument(
        "--window",
        nargs=2,
        type=float,
        metavar=("START_S", "END_S"),
        default=None,
        help="analysis window of log files, seconds from the log's start",
    )
    parser.add_argument(
        "--config",
        type=Path,
        default=None,
        help=f"config file whose 'validation' section is used (default {DEFAULT_CONFIG} when "
        "it exists, else built-in defaults)",
    )
    parser.add_argument("--json", action="store_true", help="print the full reports as JSON")


def _load_config(path: Path | None) -> dict[str, Any] | None:
    if path is None:
        path = DEFAULT_CONFIG if DEFAULT_CONFIG.is_file() else None
        if path is None:
            return None
    data = yaml.safe_load(path.read_text())
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected a mapping")
    problems = non_finite(data)
    if problems:
        raise ConfigError(f"{path}: " + "; ".join(problems))
    return data


def _fmt(value: Any, digits: int = 2) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}f}" if abs(value) >= 0.05 or value == 0 else f"{value:.3g}"
    return str(value)


def print_report(report: Mapping[str, Any], out: TextIO) -> None:
    """The human-readable summary of one log."""
    verdict = "USABLE" if report["usable"] else "NOT USABLE"
    print(f"{report['source']} ({report['format']}, {report['kind']}): {verdict}", file=out)
    table = summary_tables(report)["streams"]
    cols = [
        ("stream", "stream", 0),
        ("rows", "rows_read", 0),
        ("kept", "rows_validated", 0),
        ("rate_hz", "rate_hz", 1),
        ("span_s", "span_s", 2),
        ("nan_%", "nan_rows_pct", 2),
        ("gaps", "gaps", 0),
        ("in_window", "samples_in_window", 0),
        ("dropped", "dropped", 0),
        ("repaired", "repaired", 0),
        ("source", "source", 0),
    ]
    rows = [[h for h, _, _ in cols]]
    for r in table.iter_rows(named=True):
        rows.append([_fmt(r[c], d) for _, c, d in cols])
    widths = [max(len(row[i]) for row in rows) for i in range(len(cols))]
    for row in rows:
        print("  " + "  ".join(v.ljust(w) for v, w in zip(row, widths, strict=True)), file=out)
    reasons = report["rejected_by_reason"]
    if reasons:
        print(
            "  rejected by reason: " + ", ".join(f"{k} {v}" for k, v in sorted(reasons.items())),
            file=out,
        )
    else:
        print("  rejected by reason: none", file=out)
    gps = report["gps"]
    print(f"  GPS fixes: {gps['fixes']} ({gps['fixes_in_window']} in window)", file=out)
    print(
        f"  lines earlier than a previous line (across streams): "
        f"{report['out_of_order_across_streams']}",
        file=out,
    )
    for w in report["warnings"]:
        print(f"  warning: {w}", file=out)
    for p in report["problems"]:
        print(f"  problem: {p}", file=out)


def check_log(
    path: Path,
    fmt: str | None,
    kind: str,
    window: Any,
    limits: Validation,
    read_limits: ReadLimits | None = None,
    root: Path | None = None,
) -> dict[str, Any]:
    """Read and validate one log; a ``SightlineError`` becomes an unusable report.

    ``limits`` is the config section ``validation`` (:class:`Validation`); ``read_limits``
    the bounds of the section ``limits`` (:class:`ReadLimits`); ``root`` the session folder
    the log must lie in (links resolved).
    """
    try:
        parsed = read_log(path, fmt, read_limits, root)
        result = validate_observer(
            parsed.streams,
            parsed.unread,
            parsed.info,
            path,
            limits,
            kind,
            window,
            str(path),
            read_limits,
        )
    except SightlineError as exc:
        return {"source": str(path), "usable": False, "problems": [str(exc)], "error": True}
    return result.report


def _session_limits(session: Session, config: Mapping[str, Any] | None) -> Validation:
    """The ``validation`` section a session folder is checked with.

    With a config file: its section with the session's ``params:`` (as the pipeline merges
    them); without one: the built-in defaults updated with the session's ``params.validation``.
    Raises ``SightlineError`` (or ``KeyError``) naming the problem for an invalid override.
    """
    if config is not None:
        merged = session_config(config, session, load_schema("config.schema.json"))
        return Validation.from_mapping(merged["validation"], "validation")
    override = (session.spec.get("params") or {}).get("validation")
    return Validation.from_mapping(override, "validation")


def checked_session(path: Path, config: Mapping[str, Any] | None) -> Session:
    """A session folder as the workflow sees it: ``session.yaml``, ``params:``, early checks.

    Its calibration references are looked up among its sibling folders (the ``raw/`` it sits
    in) and the sessions of the config's ``paths.raw_dir`` (so a new recording can be checked
    before it is moved into ``raw/``); see :func:`sightline.sessions.checks.early_problems`.
    """
    folder = path if path.name else path.resolve()
    schema = load_schema("config.schema.json") if config is not None else None
    known: dict[str, Session] = {}
    raw_dir = ((config or {}).get("paths") or {}).get("raw_dir")
    if raw_dir and Path(raw_dir).is_dir():
        known.update(discover_sessions(raw_dir, early_checks=False))
    known.update(discover_sessions(folder.parent, config, schema, early_checks=False))
    return with_early_problems(known, folder.parent, config, schema, only=folder.name)[folder.name]


def _targets(
    path: Path, args: argparse.Namespace, config: dict[str, Any] | None, base: Validation
) -> list[tuple[str, Any]]:
    """``[(label, report or error message)]`` for one PATH (``base``: the config's limits)."""
    bounds = ReadLimits.from_config((config or {}).get("limits"))
    if os.path.lexists(path / "session.yaml"):  # a FIFO or a link too: refused, never opened
        session = checked_session(path, config)
        if not session.ok:
            return [(str(path / "session.yaml"), session.error)]
        try:
            limits = _session_limits(session, config)
        except (SightlineError, KeyError) as exc:
            return [(str(path / "session.yaml"), str(exc))]
        out = []
        for o in session.observers():
            spec = session.observer_spec(o)
            report = check_log(
                session.log_path(o),
                spec.get("format"),
                session.kind,
                session.spec.get("window_s"),
                limits,
                bounds,
                session.folder,
            )
            out.append((f"{session.id}/{o}", report))
        return out
    return [(str(path), check_log(path, args.format, args.kind, args.window, base, bounds))]


def run(args: argparse.Namespace) -> int:
    out = sys.stdout
    missing = [p for p in args.paths if not Path(p).exists()]
    if missing:
        print(f"sightline validate: no such file or folder: {', '.join(missing)}", file=sys.stderr)
        return 2
    try:
        config = _load_config(args.config)
        base = Validation.from_mapping((config or {}).get("validation"), "validation")
    except (OSError, ValueError, yaml.YAMLError, ConfigError) as exc:
        print(f"sightline validate: cannot read --config: {exc}", file=sys.stderr)
        return 2
    usable = True
    reports = []
    for p in args.paths:
        for label, report in _targets(Path(p), args, config, base):
            if isinstance(report, str):  # session.yaml error
                usable = False
                reports.append({"source": label, "usable": False, "problems": [report]})
                if not args.json:
                    print(f"{label}: NOT USABLE\n  problem: {report}", file=out)
                continue
            usable &= bool(report["usable"])
            reports.append(report)
            if args.json:
                continue
            if report.get("error"):
                print(
                    f"{report['source']}: NOT USABLE\n  problem: {report['problems'][0]}", file=out
                )
            else:
                print_report(report, out)
    if args.json:
        json.dump(reports, out, indent=2, sort_keys=True, default=str)
        out.write("\n")
    return 0 if usable else 1
