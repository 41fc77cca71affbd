"""Early checks of a field test against the other sessions and the config.

A ``session.yaml`` can be valid on its own and still unusable: it names a calibration session
that does not exist (or is of the wrong kind), or it gives no way to find the magnetic
declination. Without these checks such a session would pass ``check_session`` and
``sightline validate`` and fail only at ``calibrate`` or ``fuse``. Every message names the
session file and the key.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from sightline.magnetic import model_file

#: ``calibration:`` key -> the session kind it must name
CALIBRATION_REFERENCES = {
    "magnetometer": "magnetometer_sweep",
    "gyroscope": "gyro_stationary",
    "gps": "gps_static",
}


def calibration_reference(
    sessions: Mapping[str, Any], raw_dir: str | Path, session: str, key: str
) -> tuple[str | None, str | None]:
    """The calibration session that field test ``session`` names under ``calibration.<key>``.

    Parameters
    ----------
    sessions : mapping str -> Session
        Every discovered session (``sightline.sessions.discovery.Session``).
    raw_dir : str or Path
        The folder of the session folders, as named in messages.
    session : str
        The field test (a key of ``sessions``).
    key : str
        ``magnetometer``, ``gyroscope`` or ``gps`` (:data:`CALIBRATION_REFERENCES`).

    Returns
    -------
    (id or None, problem or None)
        The named id when it is a valid session of the right kind; otherwise None and, when
        something is named, why it cannot be used (no such session, an invalid session, the
        wrong kind), naming the file and key. Nothing named: ``(None, None)``.
    """
    named = sessions[session].spec.get("calibration") or {}
    cal = named.get(key)
    if cal is None:
        return None, None
    kind = CALIBRATION_REFERENCES[key]
    where = f"{raw_dir}/{session}/session.yaml: key 'calibration.{key}'"
    if cal not in sessions:
        return None, f"{where}: no session '{cal}' (no folder {raw_dir}/{cal} with a session.yaml)"
    if not sessions[cal].ok:
        return None, f"{where}: session {cal} is invalid ({sessions[cal].error})"
    if sessions[cal].kind != kind:
        return None, f"{where}: session {cal} is a {sessions[cal].kind}, expected a {kind}"
    return cal, None


def declination_problem(
    spec: Mapping[str, Any], path: str | Path, fallback_deg: float | None
) -> str | None:
    """Why the fuse stage could not find a field test's magnetic declination, or None.

    The fuse stage (``sightline.fusion.pointing.resolve_declination``) takes
    ``declination_deg``, else the World Magnetic Model at the mean GPS fix on ``date``, else
    ``fusion.declination_fallback_deg``. This finds, before any stage runs, a field test with
    neither ``declination_deg`` nor ``date`` and no fallback, and a ``date`` the model does not
    cover (outside 2010..2030, or not a calendar date), which fails even with a fallback.

    Parameters
    ----------
    spec : mapping
        The parsed ``session.yaml``.
    path : str or Path
        The ``session.yaml``, as named in the message.
    fallback_deg : float or None
        The session's ``fusion.declination_fallback_deg`` (config with its ``params:``).
    """
    if spec.get("kind") != "field_test" or spec.get("declination_deg") is not None:
        return None
    date = spec.get("date")
    if date is None:
        if fallback_deg is not None:
            return None
        return (
            f"{path}: key 'date': absent, and so are 'declination_deg' and "
            "fusion.declination_fallback_deg: the magnetic declination cannot be found; add "
            "date (YYYY-MM-DD) or declination_deg to session.yaml, or set "
            "fusion.declination_fallback_deg"
        )
    try:
        model_file(date)
    except ValueError as exc:
        return (
            f"{path}: key 'date': {exc}: the World Magnetic Model cannot give the magnetic "
            "declination; give declination_deg in session.yaml"
        )
    return None


def early_problems(
    sessions: Mapping[str, Any],
    raw_dir: str | Path,
    session: str,
    fallback_deg: float | None,
) -> list[str]:
    """Every early problem of ``session`` (a valid one): its references and its declination.

    ``sessions``, ``raw_dir``: as :func:`calibration_reference`; ``fallback_deg``: as
    :func:`declination_problem`. A calibration session has no such problems.
    """
    s = sessions[session]
    if s.kind != "field_test":
        return []
    problems = [
        calibration_reference(sessions, raw_dir, session, k)[1] for k in CALIBRATION_REFERENCES
    ]
    problems.append(declination_problem(s.spec, f"{raw_dir}/{session}/session.yaml", fallback_deg))
    return [p for p in problems if p]
