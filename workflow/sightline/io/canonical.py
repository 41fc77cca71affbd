"""The canonical stream tables every reader produces (``docs/artifacts.md``).

Every stream has ``line`` (int64, 1-based source line), ``t_raw`` (float64, the stamp as
logged, in the log's own unit) and ``t_s`` (float64, seconds from the log's start) first,
then its values in SI units. A stream the log lacks is an empty frame with the same columns,
so nothing after ingestion needs to know which app wrote the file.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import polars as pl

from sightline.layout import IMU_STREAMS, STREAMS  # noqa: F401  (defined with the file layout)

TIME_COLUMNS: dict[str, pl.DataType] = {"line": pl.Int64, "t_raw": pl.Float64, "t_s": pl.Float64}

#: value columns of each stream, with dtypes
VALUE_COLUMNS: dict[str, dict[str, pl.DataType]] = {
    "acc": {"ax_mps2": pl.Float64, "ay_mps2": pl.Float64, "az_mps2": pl.Float64},
    "gyr": {"gx_rad_s": pl.Float64, "gy_rad_s": pl.Float64, "gz_rad_s": pl.Float64},
    "mag": {"mx_uT": pl.Float64, "my_uT": pl.Float64, "mz_uT": pl.Float64},
    "gps": {
        "lat_deg": pl.Float64,
        "lon_deg": pl.Float64,
        "alt_m": pl.Float64,
        "accuracy_m": pl.Float64,
        "provider": pl.String,
    },
    "ori": {"qw": pl.Float64, "qx": pl.Float64, "qy": pl.Float64, "qz": pl.Float64},
}

#: the numeric value columns a row must carry (NaN allowed, null not): the rest is optional
REQUIRED_VALUES: dict[str, tuple[str, ...]] = {
    "acc": ("ax_mps2", "ay_mps2", "az_mps2"),
    "gyr": ("gx_rad_s", "gy_rad_s", "gz_rad_s"),
    "mag": ("mx_uT", "my_uT", "mz_uT"),
    "gps": ("lat_deg", "lon_deg"),
    "ori": ("qw", "qx", "qy", "qz"),
}

#: human names used in messages
STREAM_NAMES: dict[str, str] = {
    "acc": "accelerometer (ACC)",
    "gyr": "gyroscope (GYR)",
    "mag": "magnetometer (MAG)",
    "gps": "GPS",
    "ori": "rotation-vector orientation (ORI)",
}

REJECTED_SCHEMA: dict[str, pl.DataType] = {
    "stream": pl.String,
    "line": pl.Int64,
    "reason": pl.String,
    "action": pl.String,
    "text": pl.String,
}

#: a stamp later than this (in seconds) is Unix time; earlier, time since boot (3.2 years)
UNIX_TIME_MIN_S = 1.0e8


def schema(stream: str) -> dict[str, pl.DataType]:
    """Column -> dtype of a canonical stream (time columns first)."""
    return {**TIME_COLUMNS, **VALUE_COLUMNS[stream]}


def empty_stream(stream: str) -> pl.DataFrame:
    """An empty frame with the canonical columns of ``stream``."""
    return pl.DataFrame(schema=schema(stream))


def empty_rejected() -> pl.DataFrame:
    """An empty ``stream, line, reason, action, text`` frame."""
    return pl.DataFrame(schema=REJECTED_SCHEMA)


def conform(stream: str, df: pl.DataFrame) -> pl.DataFrame:
    """Select and cast ``df`` to the canonical columns of ``stream`` (missing optional -> null)."""
    cols = []
    for name, dtype in schema(stream).items():
        if name in df.columns:
            cols.append(pl.col(name).cast(dtype))
        else:
            cols.append(pl.lit(None, dtype=dtype).alias(name))
    return df.select(cols)


def time_base_of(t_raw_s: float) -> str:
    """``"unix"`` or ``"boot"`` for a stamp in seconds."""
    return "unix" if t_raw_s > UNIX_TIME_MIN_S else "boot"


@dataclass
class ParsedLog:
    """What a reader returns.

    Attributes
    ----------
    path : Path
        The log read (never modified).
    format : str
        ``sensorfusion`` | ``gnsslogger`` | ``csv``.
    streams : dict of str -> DataFrame
        One canonical frame per stream of ``STREAMS`` (empty when the log lacks it).
    unread : DataFrame
        Lines the reader could not put in a canonical stream (``stream, line, reason, action,
        text``): garbage, wrong field counts, unparsable numbers, unknown tags, a truncated
        last line. ``stream`` is the tag / record type as written, or ``""``.
    info : dict
        Counts and facts about the file: lines, tags, time unit and base, start stamp, sources.
    """

    path: Path
    format: str
    streams: dict[str, pl.DataFrame]
    unread: pl.DataFrame
    info: dict[str, Any] = field(default_factory=dict)


def add_time(
    streams: Mapping[str, pl.DataFrame], unit_s: float
) -> tuple[dict[str, pl.DataFrame], dict[str, Any]]:
    """Fill ``t_s`` = (``t_raw`` - start) * ``unit_s`` and describe the log's time base.

    The log's time base (Unix or since-boot) is the majority base of the inertial streams'
    rows (of all streams when the log has no inertial stream); the log's start is the earliest
    stamp on that base of any canonical stream. Rows on the other base keep a ``t_s`` far from
    the rest; validation detects them.

    Returns
    -------
    streams, info
        Frames with ``t_s`` set; ``{"time_unit_s", "time_base", "t0_raw", "time_bases"}`` where
        ``time_bases`` counts rows per stream and base.
    """
    bases: dict[str, dict[str, int]] = {}
    for name, df in streams.items():
        unix = int((df["t_raw"] * unit_s > UNIX_TIME_MIN_S).sum()) if df.height else 0
        bases[name] = {"unix": unix, "boot": df.height - unix}
    ref = [s for s in IMU_STREAMS if streams[s].height] or [s for s in STREAMS if streams[s].height]
    n_unix = sum(bases[s]["unix"] for s in ref)
    n_boot = sum(bases[s]["boot"] for s in ref)
    base = "unix" if n_unix > n_boot else "boot"
    t0 = None
    for df in streams.values():
        t = df["t_raw"]
        on_base = t.filter((t * unit_s > UNIX_TIME_MIN_S) == (base == "unix"))
        if on_base.len():
            m = float(on_base.min())
            t0 = m if t0 is None else min(t0, m)
    t0 = 0.0 if t0 is None else t0
    out = {
        name: df.with_columns(((pl.col("t_raw") - t0) * unit_s).alias("t_s"))
        for name, df in streams.items()
    }
    info = {"time_unit_s": unit_s, "time_base": base, "t0_raw": t0, "time_bases": bases}
    return out, info


def rejected_frame(df: pl.DataFrame, stream_col: str = "stream") -> pl.DataFrame:
    """Conform reader rejects to ``REJECTED_SCHEMA`` (action ``dropped``)."""
    return df.select(
        pl.col(stream_col).cast(pl.String).fill_null("").alias("stream"),
        pl.col("line").cast(pl.Int64),
        pl.col("reason").cast(pl.String),
        pl.lit("dropped").alias("action"),
        pl.col("text").cast(pl.String).fill_null(""),
    )


def path_str(path: str | Path) -> str:
    return str(Path(path))
