"""Which calibration sessions a field test names (``session.yaml`` key ``calibration:``)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

#: calibrated sensor -> the session kind that calibrates it
CALIBRATION_SENSORS = {"magnetometer": "magnetometer_sweep", "gyroscope": "gyro_stationary"}


def named_calibrations(sessions: Mapping[str, Any], raw_dir: str, session: str) -> dict[str, Any]:
    """The calibration sessions a field test names (``calibration:``) and any problem with them.

    Parameters
    ----------
    sessions : mapping str -> Session
        Every discovered session (``sightline.sessions.discovery.Session``).
    raw_dir : str
        The folder of the session folders, as named in messages.
    session : str
        The field test.

    Returns
    -------
    dict
        ``{"magnetometer": id or None, "gyroscope": id or None, "problems": [...]}``; a
        problem names the session file and key (no such session, invalid, or of the wrong
        kind).
    """
    named = (sessions[session].spec.get("calibration") or {}) if session in sessions else {}
    out: dict[str, Any] = {"problems": []}
    for sensor, kind in CALIBRATION_SENSORS.items():
        cal = named.get(sensor)
        out[sensor] = None
        if cal is None:
            continue
        where = f"{raw_dir}/{session}/session.yaml: key 'calibration.{sensor}'"
        if cal not in sessions:
            out["problems"].append(f"{where}: no session folder {raw_dir}/{cal}")
        elif not sessions[cal].ok:
            out["problems"].append(f"{where}: session {cal} is invalid ({sessions[cal].error})")
        elif sessions[cal].kind != kind:
            out["problems"].append(
                f"{where}: session {cal} is a {sessions[cal].kind}, expected a {kind}"
            )
        else:
            out[sensor] = cal
    return out
