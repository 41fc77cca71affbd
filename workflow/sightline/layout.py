"""File layout names shared by the rule files and the package: the canonical streams and the
per-stream files of a CSV log folder.

Light on purpose (standard library only): the rule files import it when the workflow is
parsed, which every cluster job does again (docs/performance.md, "Planning").
"""

from __future__ import annotations

from pathlib import Path

#: canonical streams, in a fixed order
STREAMS: tuple[str, ...] = ("acc", "gyr", "mag", "gps", "ori")

#: inertial streams (recorded on the IMU clock; used to fix the log's time base and start)
IMU_STREAMS: tuple[str, ...] = ("acc", "gyr", "mag", "ori")

#: calibrated sensor -> the artifact of its calibration session (intermediate/<cal>/main/)
CALIBRATION_FILES: dict[str, str] = {
    "magnetometer": "mag_calibration.json",
    "gyroscope": "gyro_bias.json",
}


def stream_files(folder: str | Path) -> dict[str, Path]:
    """``{stream: path}`` of the per-stream files present in a CSV log ``folder``.

    A stream ``s`` is ``<folder>/s.csv`` or ``<folder>/s.csv.gz`` (the first that exists).
    """
    folder = Path(folder)
    out = {}
    for s in STREAMS:
        for name in (f"{s}.csv", f"{s}.csv.gz"):
            if (folder / name).is_file():
                out[s] = folder / name
                break
    return out


def log_files(path: str | Path) -> list[Path]:
    """The files a log consists of (a per-stream CSV folder: its stream files), sorted."""
    path = Path(path)
    return sorted(stream_files(path).values()) if path.is_dir() else [path]
