"""Writing a new field-test session: the ``session.yaml`` made from validated logs.

Pure functions behind ``sightline new-session`` (:mod:`sightline.commands.new_session`): the
observers' names, the pointing axis given by name or vector, the recording date from the logs'
GPS time, the logs' overlap on a shared clock, and the ``session.yaml`` mapping itself. Every
problem raises :class:`~sightline.errors.SessionError` with a message naming the log or option.
"""

from __future__ import annotations

import datetime as dt
import re
import string
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl

from sightline.errors import SessionError
from sightline.field.session import log_start_s
from sightline.io.canonical import UNIX_TIME_MIN_S
from sightline.sessions.discovery import SESSION_ID

#: named pointing axes (device frame, Android axes): what ``--pointing-axis`` accepts by name
NAMED_AXES: dict[str, list[float]] = {
    "back_camera": [0.0, 0.0, -1.0],
    "top_edge": [0.0, 1.0, 0.0],
}
#: calibration kinds a field test may name, and the session kind each must be
CALIBRATION_KEYS: dict[str, str] = {
    "magnetometer": "magnetometer_sweep",
    "gyroscope": "gyro_stationary",
    "gps": "gps_static",
}
_DATE = re.compile(r"^[0-9]{4}-[0-9]{2}-[0-9]{2}$")


def observer_names(n_logs: int, names: str | None) -> list[str]:
    """Observer ids for ``n_logs`` logs: ``A, B, ...`` or the comma-separated ``names``.

    Raises ``SessionError`` for a wrong count, a duplicate or a name that is not an id
    (letters, digits, ``_``, ``-``).
    """
    if names is None:
        if n_logs > len(string.ascii_uppercase):
            raise SessionError(f"--names is needed for more than 26 logs (got {n_logs})")
        return list(string.ascii_uppercase[:n_logs])
    out = [n.strip() for n in names.split(",")]
    if len(out) != n_logs:
        raise SessionError(f"--names gives {len(out)} name(s) for {n_logs} logs: {names!r}")
    bad = [n for n in out if not SESSION_ID.match(n)]
    if bad:
        raise SessionError(f"--names: {bad} are not ids (use letters, digits, _ and -)")
    if len(set(out)) != len(out):
        raise SessionError(f"--names: names must differ, got {names!r}")
    return out


def parse_axis(text: str) -> list[float]:
    """A pointing axis from ``back_camera`` | ``top_edge`` | ``X,Y,Z`` (device frame)."""
    if text in NAMED_AXES:
        return list(NAMED_AXES[text])
    try:
        axis = [float(v) for v in text.split(",")]
    except ValueError:
        axis = []
    if len(axis) != 3 or not all(np.isfinite(axis)) or not any(abs(a) > 0 for a in axis):
        raise SessionError(
            f"--pointing-axis: expected {' or '.join(NAMED_AXES)} or three numbers X,Y,Z "
            f"(not all zero), got {text!r}"
        )
    return axis


def pointing_axes(n_logs: int, given: Sequence[str] | None) -> list[list[float] | None]:
    """Each observer's axis: none given (config default), one for all, or one per log."""
    if not given:
        return [None] * n_logs
    if len(given) not in (1, n_logs):
        raise SessionError(
            f"--pointing-axis given {len(given)} times: give it once (all observers) or once "
            f"per log ({n_logs})"
        )
    axes = [parse_axis(t) for t in given]
    return axes * n_logs if len(axes) == 1 else axes


def parse_target(text: str) -> dict[str, float]:
    """``LAT,LON[,ALT]`` (degrees, degrees, metres) as the ``target:`` mapping."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) not in (2, 3) or not all(np.isfinite(values)):
        raise SessionError(f"--target: expected LAT,LON or LAT,LON,ALT_M, got {text!r}")
    if not (-90 <= values[0] <= 90 and -180 <= values[1] <= 180):
        raise SessionError(
            f"--target: latitude in [-90, 90] and longitude in [-180, 180], got {text!r}"
        )
    return dict(zip(("lat", "lon", "alt_m"), values, strict=False))


def parse_date(text: str) -> str:
    """A ``YYYY-MM-DD`` date that exists."""
    try:
        if not _DATE.match(text):
            raise ValueError
        dt.date.fromisoformat(text)
    except ValueError:
        raise SessionError(f"--date: expected YYYY-MM-DD, got {text!r}") from None
    return text


def parse_calibration(items: Sequence[str] | None, raw_dir: Path) -> dict[str, str]:
    """``KEY=SESSION`` items (``magnetometer=mag_sweep_clean``) checked against ``raw_dir``.

    The named session must exist beside the new one with the matching ``kind``.
    """
    from sightline.sessions.discovery import load_session

    out: dict[str, str] = {}
    for item in items or []:
        key, _, sid = item.partition("=")
        if key not in CALIBRATION_KEYS or not sid:
            raise SessionError(
                f"--calibration: expected KEY=SESSION with KEY one of {list(CALIBRATION_KEYS)}, "
                f"got {item!r}"
            )
        folder = raw_dir / sid
        if not (folder / "session.yaml").is_file():
            raise SessionError(f"--calibration {item}: no session {folder}/session.yaml")
        session = load_session(folder)
        if session.ok and session.kind != CALIBRATION_KEYS[key]:
            raise SessionError(
                f"--calibration {item}: {folder} is a {session.kind} session, "
                f"a {key} calibration needs kind {CALIBRATION_KEYS[key]}"
            )
        out[key] = sid
    return out


def first_fix_utc(gps: pl.DataFrame, unit_s: float) -> dt.datetime | None:
    """UTC time of the earliest GPS fix stamped in Unix time; None when no fix is.

    Parameters
    ----------
    gps : DataFrame
        A validated ``gps`` stream (``t_raw`` in the log's unit).
    unit_s : float
        Seconds per ``t_raw`` unit (0.001 for milliseconds).
    """
    if gps.height == 0:
        return None
    t = gps["t_raw"].cast(pl.Float64) * unit_s
    unix = t.filter(t > UNIX_TIME_MIN_S)
    if unix.len() == 0:
        return None
    return dt.datetime.fromtimestamp(float(unix.min()), tz=dt.UTC)


def clock_span_s(
    report: Mapping[str, Any], window_s: Sequence[float] | None
) -> tuple[float, float]:
    """A log's span (s) on its own clock from its validation report, within ``window_s``."""
    start = log_start_s(report)
    if start is None:
        raise SessionError(f"{report.get('source')}: the validation report gives no log start")
    lo, hi = report["time"]["log_span_s"]
    if window_s is not None:
        lo, hi = max(lo, window_s[0]), min(hi, window_s[1])
    return start + lo, start + hi


def check_overlap(spans: Mapping[str, tuple[float, float]], logs: Mapping[str, str]) -> None:
    """Raise unless every pair of logs overlaps on the shared clock (``pairing: clock``)."""
    names = list(spans)
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            lo = max(spans[a][0], spans[b][0])
            hi = min(spans[a][1], spans[b][1])
            if hi <= lo:
                raise SessionError(
                    f"pairing clock: {logs[a]} (observer {a}, clock {spans[a][0]:.3f}.."
                    f"{spans[a][1]:.3f} s) and {logs[b]} (observer {b}, "
                    f"{spans[b][0]:.3f}..{spans[b][1]:.3f} s) do not overlap in time; "
                    "use --pairing elapsed for logs recorded one after the other"
                )


def copied_name(observer: str, log: Path) -> str:
    """The file name a log gets in the session folder: ``<observer>`` + its extension.

    ``sensorLog_20180820.txt.gz`` of observer A -> ``A.txt.gz``; a folder (per-stream CSV)
    -> ``A``.
    """
    if log.is_dir():
        return observer
    suffixes = log.suffixes[-2:] if log.suffix == ".gz" else log.suffixes[-1:]
    ext = "".join(s for s in suffixes if re.fullmatch(r"\.[A-Za-z0-9]{1,8}", s))
    return observer + ext


def session_spec(
    observers: Mapping[str, Mapping[str, Any]],
    *,
    description: str,
    date: str | None,
    target: Mapping[str, float] | None,
    pairing: str,
    window_s: Sequence[float] | None,
    calibration: Mapping[str, str],
) -> dict[str, Any]:
    """The ``session.yaml`` mapping of a field test (keys in the documented order)."""
    spec: dict[str, Any] = {"kind": "field_test", "description": description}
    if date is not None:
        spec["date"] = date
    if target is not None:
        spec["target"] = dict(target)
    spec["observers"] = {o: dict(b) for o, b in observers.items()}
    spec["pairing"] = pairing
    if window_s is not None:
        spec["window_s"] = [float(w) for w in window_s]
    if calibration:
        spec["calibration"] = dict(calibration)
    return spec
