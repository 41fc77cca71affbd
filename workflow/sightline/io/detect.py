"""Format detection from a log's content (the first 64 KiB), never from its name."""

from __future__ import annotations

import re
from pathlib import Path

from sightline.errors import LogError
from sightline.io.lines import SNIFF_BYTES, check_text

FORMATS: tuple[str, ...] = ("sensorfusion", "gnsslogger", "csv")

_SF_LINE = re.compile(r"^\s*[-+]?[0-9][0-9.eE+-]*\t[A-Za-z][A-Za-z0-9_]*(\t|$)")
_GL_TYPES = (
    "Fix|Raw|Status|Agc|Nav|Accel|UncalAccel|Gyro|UncalGyro|Mag|UncalMag|OrientationDeg|"
    "GameRotationVector|RotationVector|Pressure"
)
_GL_LINE = re.compile(rf"^({_GL_TYPES}),")
_GL_HEADER = re.compile(rf"^#\s*({_GL_TYPES}),|^#\s*Header Description|^#\s*Version: v\d")
_CSV_TIME = {"t_s", "t_ms", "t_us", "t_ns"}


def sniff(text: str) -> tuple[str | None, str]:
    """Guess the format of the first lines of a log.

    Returns
    -------
    format, evidence
        The format (None when no supported format matches) and a short reason naming the
        line that decided it.
    """
    lines = text.splitlines()
    sf = gl = 0
    first_sf = first_gl = None
    header_seen = False
    for i, line in enumerate(lines[:400], start=1):
        if not line.strip():
            continue
        if line.startswith("#"):
            if _GL_HEADER.match(line):
                gl += 1
                first_gl = first_gl or i
            continue
        if not header_seen:
            header_seen = True
            names = {c.strip() for c in line.split(",")}
            if "," in line and names & _CSV_TIME:
                return "csv", f"line {i} is a CSV header with a time column: {line[:80]!r}"
        if _SF_LINE.match(line):
            sf += 1
            first_sf = first_sf or i
        elif _GL_LINE.match(line):
            gl += 1
            first_gl = first_gl or i
    if gl and gl >= sf:
        return "gnsslogger", f"line {first_gl} is a GnssLogger record or header"
    if sf:
        return "sensorfusion", f"line {first_sf} is a Sensor Fusion '<ms> TAB <TAG>' line"
    return None, "no line looks like Sensor Fusion, GnssLogger or Sightline CSV"


def detect_format(path: str | Path) -> tuple[str, str]:
    """Detect the format of ``path`` (file or per-stream CSV folder) from its content.

    Returns
    -------
    format, evidence

    Raises
    ------
    LogError
        Missing, empty, binary or unrecognised content.
    """
    path = Path(path)
    if path.is_dir():
        from sightline.io.csvlog import STREAM_FILES, stream_files

        if stream_files(path):
            return "csv", "folder of per-stream CSV files"
        raise LogError(
            f"{path}: a folder is read as per-stream CSV files, but it holds none of "
            f"{', '.join(STREAM_FILES)}"
        )
    head = check_text(path)
    text = head.decode("utf-8", errors="replace")
    if len(head) == SNIFF_BYTES:  # drop a partial last line
        text = text[: text.rfind("\n") + 1] or text
    fmt, evidence = sniff(text)
    if fmt is None:
        raise LogError(f"{path}: not a supported log format ({evidence})")
    return fmt, evidence
