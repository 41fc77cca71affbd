"""Settings of the calibration family (report Section 4.1)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from sightline.settings.base import Section, setting

POS = {"exclusiveMinimum": 0}


@dataclass(frozen=True)
class Butterworth(Section):
    """A Butterworth filter: on or off, its order and cut-off."""

    enabled: bool = setting(True, "bool", "apply it")
    order: int = setting(4, "count", "Butterworth order", minimum=1, maximum=10)
    cutoff_hz: float = setting(
        25.0, "Hz", "cut-off frequency (must be below half the grid rate)", **POS
    )


@dataclass(frozen=True)
class MagnetometerFit(Section):
    """``calibration.magnetometer``: the ellipsoid fit of magnetometer_sweep sessions."""

    reference: Literal["mean_radius", "unit"] = setting(
        "mean_radius",
        "-",
        "corrected field strength: mean_radius (geometric mean of the radii) | unit",
    )
    min_samples: int = setting(100, "count", "fewest sweep samples accepted", minimum=9)
    min_radius_ratio: float = setting(
        0.2, "fraction", "smallest / largest ellipsoid radius accepted (sweep coverage)",
        minimum=0, maximum=1,
    )  # fmt: skip


@dataclass(frozen=True)
class GyroBias(Section):
    """``calibration.gyro_bias``: the gyroscope bias subtracted before fusion."""

    source: Literal["auto", "calibration", "still", "none"] = setting(
        "auto",
        "-",
        "auto (gyro_stationary session named in session.yaml, else a still span of the log) | "
        "calibration | still | none",
    )
    still_window_s: float = setting(1.0, "s", "moving window of the still-span detector", **POS)
    still_min_s: float = setting(2.0, "s", "shortest still span used", minimum=0)
    still_gyro_std_rad_s: float = setting(
        0.02, "rad/s", "still: every gyroscope axis' moving std below this", **POS
    )
    still_acc_std_mps2: float = setting(0.1, "m/s^2", "still: moving std of |a| below this", **POS)


@dataclass(frozen=True)
class Calibration(Section):
    """``calibration``: per observer of every field test, and the calibration sessions."""

    DESCRIPTION = (
        "Calibrate stage (report Section 4.1): per observer of every field test, and the "
        "calibration sessions."
    )
    resample_hz: float | None = setting(
        None,
        "Hz",
        "rate of the common acc/gyr/mag time grid; null = the accelerometer's median rate",
        **POS,
    )
    zero_phase: bool = setting(
        True, "bool", "Butterworth filters forward-backward (true, zero phase) or causal (false)"
    )
    lowpass: Butterworth = setting(
        Butterworth, "", "accelerometer + magnetometer low-pass (report: 4th order, 25 Hz)"
    )
    highpass_gyro: Butterworth = setting(
        Butterworth(enabled=False, order=4, cutoff_hz=0.001),
        "",
        "gyroscope high-pass (report: 4th order, 0.001 Hz); off: it removes real slow rotation",
    )
    magnetometer: MagnetometerFit = setting(
        MagnetometerFit, "", "hard/soft-iron calibration of magnetometer_sweep sessions"
    )
    gyro_bias: GyroBias = setting(GyroBias, "", "gyroscope bias subtracted before fusion")
