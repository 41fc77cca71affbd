"""Settings of the validation family: what a usable log is."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from sightline.settings.base import Section, setting

POS = {"exclusiveMinimum": 0}
NONNEG = {"minimum": 0}
FRACTION = {"minimum": 0, "maximum": 1}
Stream = Literal["acc", "gyr", "mag", "gps", "ori"]


def _streams(default: tuple[str, ...], kind: str) -> tuple[Stream, ...]:
    return setting(default, "-", f"streams a {kind} session needs", uniqueItems=True)


@dataclass(frozen=True)
class RequiredStreams(Section):
    """``validation.required_streams``: the streams each session kind needs."""

    field_test: tuple[Stream, ...] = _streams(("acc", "mag", "gps"), "field_test")
    magnetometer_sweep: tuple[Stream, ...] = _streams(("mag",), "magnetometer_sweep")
    gyro_stationary: tuple[Stream, ...] = _streams(("gyr",), "gyro_stationary")
    gps_static: tuple[Stream, ...] = _streams(("gps",), "gps_static")


def _count(default: int, stream: str) -> int:
    return setting(default, "count", f"fewest finite {stream} samples inside window_s", minimum=1)


@dataclass(frozen=True)
class MinSamples(Section):
    """``validation.min_samples``: fewest finite samples of a required stream."""

    acc: int = _count(50, "accelerometer")
    gyr: int = _count(50, "gyroscope")
    mag: int = _count(50, "magnetometer")
    gps: int = _count(1, "GPS")
    ori: int = _count(1, "rotation-vector")


@dataclass(frozen=True)
class KindOverride(Section):
    """Limits replacing the general ones for one session kind (every key optional)."""

    acc_norm_min_mps2: float | None = setting(
        None, "m/s^2", "accelerometer |a| below this is rejected", required=False, **NONNEG
    )
    acc_norm_max_mps2: float | None = setting(
        None, "m/s^2", "|a| above this is rejected", required=False, **POS
    )
    gyro_max_rad_s: float | None = setting(
        None, "rad/s", "gyroscope |w| above this is rejected", required=False, **POS
    )
    mag_min_uT: float | None = setting(
        None, "uT", "magnetometer |m| below this is rejected", required=False, **NONNEG
    )
    mag_max_uT: float | None = setting(
        None, "uT", "|m| above this is rejected", required=False, **POS
    )
    max_nan_fraction: float | None = setting(
        None, "fraction", "largest NaN fraction of a required stream", required=False, **FRACTION
    )
    clock_disagreement_s: float | None = setting(
        None, "s", "streams whose first/last stamps differ more disagree", required=False, **POS
    )
    gps_outlier_floor_m: float | None = setting(
        None, "m", "a GPS fix this far from the robust centre is always kept", required=False, **POS
    )
    gps_max_speed_mps: float | None = setting(
        None, "m/s", "fastest credible observer speed between fixes", required=False, **NONNEG
    )


def _override(doc: str) -> KindOverride | None:
    return setting(None, "", doc, required=False)


@dataclass(frozen=True)
class KindOverrides(Section):
    """``validation.kind_overrides``: per session kind, limits replacing the general ones."""

    field_test: KindOverride | None = _override("limits for field tests")
    magnetometer_sweep: KindOverride | None = setting(
        KindOverride(mag_min_uT=1.0),
        "",
        "raw sweep readings include the hard-iron offset, which can nearly cancel the Earth's "
        "field, so only near-zero readings (a dead sensor) are rejected",
        required=False,
    )
    gyro_stationary: KindOverride | None = _override("limits for stationary gyroscope logs")
    gps_static: KindOverride | None = setting(
        KindOverride(gps_max_speed_mps=0.5),
        "",
        "the phone lies still on the marker: a move faster than a slow drift (beyond the "
        "jitter allowance) is an outlier",
        required=False,
    )


@dataclass(frozen=True)
class Validation(Section):
    """``validation``: the ingest + validate stages' idea of a usable log."""

    DESCRIPTION = "Ingest + validate stages: what a usable log is."
    required_streams: RequiredStreams = setting(
        RequiredStreams, "", "streams each session kind needs; gyr optional for field tests"
    )
    min_samples: MinSamples = setting(
        MinSamples, "", "fewest finite samples of a required stream inside window_s"
    )
    acc_norm_min_mps2: float = setting(
        1.0, "m/s^2", "accelerometer |a| below this is rejected (free fall / dead sensor)", **NONNEG
    )
    acc_norm_max_mps2: float = setting(
        80.0, "m/s^2", "|a| above this (beyond an 8 g full scale) is rejected", **POS
    )
    gyro_max_rad_s: float = setting(
        35.0, "rad/s", "gyroscope |w| above this (2000 deg/s full scale) is rejected", **POS
    )
    mag_min_uT: float = setting(10.0, "uT", "magnetometer |m| below this is rejected", **NONNEG)
    mag_max_uT: float = setting(
        200.0, "uT", "|m| above this is rejected (Earth 25..65 uT plus hard iron)", **POS
    )
    lat_range_deg: tuple[float, float] = setting(
        (-90.0, 90.0), "deg", "accepted GPS latitudes", items={"minimum": -90, "maximum": 90}
    )
    lon_range_deg: tuple[float, float] = setting(
        (-180.0, 180.0), "deg", "accepted GPS longitudes", items={"minimum": -180, "maximum": 180}
    )
    alt_range_m: tuple[float, float] = setting(
        (-500.0, 9000.0), "m", "accepted GPS altitudes (NaN altitude is kept)"
    )
    reject_null_island: bool = setting(
        True, "bool", "drop fixes at exactly lat = lon = 0 (a receiver's 'no fix')"
    )
    reject_gps_outliers: bool = setting(
        True, "bool", "drop GPS fixes far from the others or implying an impossible speed"
    )
    gps_outlier_spread_k: float = setting(
        5.0,
        "-",
        "a fix farther from the median position than k robust spreads (MAD) is an outlier",
        **POS,
    )
    gps_outlier_floor_m: float = setting(
        50.0, "m", "... unless it is within this distance of the median position", **POS
    )
    gps_max_speed_mps: float = setting(
        3.0,
        "m/s",
        "a fix implying a faster move from the previous accepted fix is an outlier (a brisk "
        "walk; the GPS jitter allowance comes on top)",
        **NONNEG,
    )
    gps_jitter_factor: float = setting(
        3.0,
        "-",
        "jitter allowance of the speed check: this many times the two fixes' accuracy radii "
        "combined in quadrature",
        **NONNEG,
    )
    gps_default_accuracy_m: float = setting(
        7.5, "m", "accuracy radius (68 %) assumed for fixes that report none", **POS
    )
    ori_norm_tolerance: float = setting(
        0.05,
        "-",
        "rotation-vector quaternion rejected when | |q| - 1 | exceeds this",
        exclusiveMinimum=0,
        maximum=1,
    )
    max_nan_fraction: float = setting(
        0.5,
        "fraction",
        "a required stream with a larger fraction of NaN rows is not usable",
        **FRACTION,
    )
    gap_threshold_s: float = setting(
        0.5, "s", "inertial streams: a step between samples longer than this is a gap", **POS
    )
    gps_gap_threshold_s: float = setting(
        5.0, "s", "GPS: a step between fixes longer than this is a gap", **POS
    )
    clock_disagreement_s: float = setting(
        2.0, "s", "streams whose first/last stamps differ by more than this disagree", **POS
    )
    correct_power_of_two_offsets: bool = setting(
        True, "bool", "shift a stream offset by exactly 2^k s (within the above) back"
    )
    power_of_two_min_exponent: int = setting(
        10,
        "exponent",
        "smallest k of an offset 2^k s that is corrected (2^10 s = 17 min)",
        minimum=1,
        maximum=40,
    )
    foreign_time_base: Literal["fail", "align_start"] = setting(
        "fail", "-", "a stream on Unix time in a boot-time log (or reverse): fail | align_start"
    )
    max_gaps_listed: int = setting(
        20, "count", "longest gaps listed per stream in validation.json", minimum=0
    )
    kind_overrides: KindOverrides = setting(
        KindOverrides, "", "per session kind, limits replacing the ones above (same keys, units)"
    )
