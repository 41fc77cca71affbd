"""Readers of phone logs into the canonical streams (``sightline.io.canonical``).

``read_log(path, fmt=None)`` reads a Sensor Fusion text log, an Android GnssLogger log
(either plain or gzip-compressed) or a Sightline CSV log (one long file, or a folder with one
file per stream); the format is detected from the content when ``fmt`` is None, and a
``fmt`` that contradicts the content is an error. Raw files are only ever read.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from sightline.errors import LogError
from sightline.io.canonical import STREAMS, ParsedLog
from sightline.io.csvlog import read_csv_log
from sightline.io.detect import FORMATS, detect_format
from sightline.io.gnsslogger import read_gnsslogger
from sightline.io.lines import ReadLimits, check_text, inside, regular_file
from sightline.io.sensorfusion import read_sensorfusion
from sightline.layout import stream_files

READERS: dict[str, Callable[[Path, ReadLimits | None], ParsedLog]] = {
    "sensorfusion": read_sensorfusion,
    "gnsslogger": read_gnsslogger,
    "csv": read_csv_log,
}

__all__ = ["FORMATS", "READERS", "ParsedLog", "ReadLimits", "detect_format", "read_log"]


def read_log(
    path: str | Path,
    fmt: str | None = None,
    limits: ReadLimits | None = None,
    root: str | Path | None = None,
) -> ParsedLog:
    """Read one log into canonical streams.

    Parameters
    ----------
    path : path
        Log file (plain or gzip) or, for the per-stream CSV layout, a folder.
    fmt : {"sensorfusion", "gnsslogger", "csv"}, optional
        The format stated in ``session.yaml``; detected from the content when None.
    limits : ReadLimits, optional
        Bounds on reading each file (content size, line length); default the defaults.
    root : path, optional
        The session folder: a log (or a stream file) that, its links resolved, lies outside
        it is refused before it is opened.

    Returns
    -------
    ParsedLog

    Raises
    ------
    LogError
        Missing, empty, binary or unrecognised file; not a regular file (a FIFO, a device),
        outside ``root``, over a limit; a given format the content contradicts; a log from
        which no sample at all could be read. The message names the file (and the line).
    """
    path = Path(path)
    if fmt is not None and fmt not in FORMATS:
        raise LogError(f"{path}: unknown format {fmt!r}; expected one of {list(FORMATS)}")
    if root is not None and not inside(path, root):
        regular_file(path, root)  # raises: outside the session folder
    if not path.exists():
        raise LogError(f"{path}: log file does not exist")
    if path.is_dir():
        for file in stream_files(path).values():
            regular_file(file, root)
    else:
        check_text(path, root)
    try:
        detected, evidence = detect_format(path)
    except LogError:
        if fmt is None:
            raise
        detected, evidence = None, "content not recognised"
    if fmt is not None and detected is not None and detected != fmt:
        raise LogError(
            f"{path}: format '{fmt}' was given, but the content is {detected} ({evidence}); "
            f"fix 'format:' in session.yaml or remove it to detect the format"
        )
    use = fmt or detected
    parsed = READERS[use](path, limits)
    parsed.info["format_given"] = fmt
    parsed.info["format_detected"] = detected
    parsed.info["detection_evidence"] = evidence
    if not any(parsed.streams[s].height for s in STREAMS):
        reasons = parsed.info.get("unread_by_reason", {})
        raise LogError(
            f"{path}: no sample could be read as {use} "
            f"({parsed.info.get('lines', 0)} lines; rejected by reason: {reasons or 'none'})"
        )
    return parsed
