"""Tables, figures and page content of the calibration reports (``reports/calibration/<cal>/``).

The magnetometer page has the per-stage mean and range table (report Figures 4-2, 4-4, 4-6,
4-8) and the point clouds (Figures 4-1, 4-3, 4-5, 4-7); the gyroscope page the bias table and
the rates and integrated drift before and after the bias (Figures 4-9..4-12). Titles, captions
and notes are worded in ``calibration/prose.yaml``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl
from great_tables import GT
from numpy.typing import NDArray

from sightline.calibration.gyroscope import StationaryGyro
from sightline.calibration.magnetometer import apply_mag_calibration
from sightline.report.figures import new_figure, save_figure
from sightline.report.prose import prose
from sightline.report.tables import gt_table

AXES = ("x", "y", "z")
F64 = NDArray[np.float64]


@dataclass(frozen=True)
class Page:
    """The content of one report page: title, great-tables tables, notes (text, escaped)."""

    title: str
    tables: list[GT] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


# --------------------------------------------------------------------------- magnetometer
def magnetometer_table(result: Mapping[str, Any]) -> pl.DataFrame:
    """One row per stage: per-axis mean and range, and the mean / std of ``|m|`` (uT)."""
    rows = []
    for stage, s in result["stages"].items():
        row: dict[str, Any] = {"stage": stage}
        for i, a in enumerate(AXES):
            row[f"mean_{a}_uT"] = s["mean_uT"][i]
        for i, a in enumerate(AXES):
            row[f"range_{a}_uT"] = s["range_uT"][i]
        row["norm_mean_uT"] = s["norm_mean_uT"]
        row["norm_std_uT"] = s["norm_std_uT"]
        rows.append(row)
    return pl.DataFrame(rows)


def magnetometer_page(result: Mapping[str, Any], table: pl.DataFrame, session: str) -> Page:
    """Title, table and notes of ``magnetometer.html`` (``result``: ``mag_calibration.json``)."""
    key = "magnetometer.page"
    notes = [
        prose("calibration", f"{key}.method"),
        prose(
            "calibration",
            f"{key}.fit",
            offset=np.round(result["offset_uT"], 3).tolist(),
            radii=np.round(result["radii_uT"], 3).tolist(),
            **result,
        ),
    ]
    caption = prose("calibration", f"{key}.table")
    subtitle = prose("calibration", "session", session=session)
    return Page(
        prose("calibration", f"{key}.title", session=session),
        [gt_table(table, caption, subtitle, decimals=4)],
        notes,
    )


def point_cloud_figure(raw: F64, result: Mapping[str, Any], title: str, path: str | Path) -> None:
    """Three 3-D scatter plots (uT): uncalibrated, offset removed, fully calibrated.

    ``raw`` (N, 3) is the sweep as read (NaN filled); ``result`` its calibration.
    """
    offset_only = raw - np.asarray(result["offset_uT"])
    full = apply_mag_calibration(raw, result["offset_uT"], result["matrix"])
    fig, _ = new_figure(13.5, 4.6)
    fig.clf()
    step = max(1, len(raw) // 3000)
    lim = float(np.nanmax(np.abs(np.concatenate([raw, full])))) * 1.05
    for i, (pts, name) in enumerate(
        ((raw, "uncalibrated"), (offset_only, "offset removed"), (full, "fully calibrated"))
    ):
        ax = fig.add_subplot(1, 3, i + 1, projection="3d")
        ax.scatter(*pts[::step].T, s=1.5, c=pts[::step, 2], cmap="viridis")
        ax.scatter([0], [0], [0], c="red", s=20, marker="+")
        ax.set(xlim=(-lim, lim), ylim=(-lim, lim), zlim=(-lim, lim), title=name)
        ax.set_xlabel("x (uT)")
        ax.set_ylabel("y (uT)")
        ax.set_zlabel("z (uT)")
        ax.set_box_aspect((1, 1, 1))
    fig.suptitle(f"Magnetometer sweep {title}")
    save_figure(fig, path)


# --------------------------------------------------------------------------- gyroscope
def gyroscope_table(result: Mapping[str, Any]) -> pl.DataFrame:
    """One row per axis: bias (rad/s, deg/s), noise std (rad/s), drift before / after (deg)."""
    return pl.DataFrame(
        {
            "axis": list(AXES),
            "bias_rad_s": result["bias_rad_s"],
            "bias_deg_s": np.degrees(result["bias_rad_s"]).tolist(),
            "noise_std_rad_s": result["noise_std_rad_s"],
            "drift_before_deg": result["drift_deg_before"],
            "drift_after_deg": result["drift_deg_after"],
        }
    )


def gyroscope_page(result: Mapping[str, Any], table: pl.DataFrame, session: str) -> Page:
    """Title, table and note of ``gyroscope.html`` (``result``: ``gyro_bias.json``)."""
    key = "gyroscope.page"
    start, end = result["span_s"]
    note = prose("calibration", f"{key}.note", start=start, end=end, **result)
    caption = prose("calibration", f"{key}.table")
    subtitle = prose("calibration", "session", session=session)
    return Page(
        prose("calibration", f"{key}.title", session=session),
        [gt_table(table, caption, subtitle, decimals=6)],
        [note],
    )


def gyro_figure(gyro: StationaryGyro, title: str, path: str | Path) -> None:
    """Rates before/after the bias and their integrated drift (Figs 4-9..4-12)."""
    t, g, bias = gyro.t_s, gyro.rate_rad_s, gyro.bias_rad_s
    fig, axes = new_figure(11, 7, nrows=2, ncols=2, sharex=True)
    for j, a in enumerate(AXES):
        axes[0, 0].plot(t, np.degrees(g[:, j]), lw=0.6, label=a)
        axes[0, 1].plot(t, np.degrees(g[:, j] - bias[j]), lw=0.6, label=a)
        axes[1, 0].plot(t, gyro.drift_before_deg[:, j], label=a)
        axes[1, 1].plot(t, gyro.drift_after_deg[:, j], label=a)
    axes[0, 0].set(title="rate (bias present)", ylabel="deg/s")
    axes[0, 1].set(title="rate (bias removed)")
    axes[1, 0].set(title="integrated drift", ylabel="deg", xlabel="t (s)")
    axes[1, 1].set(title="integrated drift, bias removed", xlabel="t (s)")
    for ax in axes.flat:
        ax.legend(loc="upper left", fontsize=8)
        ax.grid(alpha=0.3)
    fig.suptitle(f"Stationary gyroscope {title}")
    save_figure(fig, path)
