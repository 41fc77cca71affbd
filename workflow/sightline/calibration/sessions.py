"""Which calibration sessions a field test names (``session.yaml`` key ``calibration:``)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from sightline.sessions.checks import CALIBRATION_REFERENCES, calibration_reference

#: calibrated sensor -> the session kind that calibrates it
CALIBRATION_SENSORS = {k: CALIBRATION_REFERENCES[k] for k in ("magnetometer", "gyroscope")}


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
    out: dict[str, Any] = {"problems": []}
    for sensor in CALIBRATION_SENSORS:
        out[sensor] = None
        if session in sessions:
            out[sensor], problem = calibration_reference(sessions, raw_dir, session, sensor)
            out["problems"] += [problem] if problem else []
    return out
