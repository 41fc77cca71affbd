"""Settings of the fusion family and of the BROAD benchmark."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from sightline.settings.base import Section, setting

POS = {"exclusiveMinimum": 0}
NONNEG = {"minimum": 0}
SIGMA3 = tuple[float, float, float]
Method = Literal["report_ekf", "smoother", "vqf_offline", "vqf"]


@dataclass(frozen=True)
class ReportEkf(Section):
    """``fusion.report_ekf``: the report's EKF (Section 4.1, Eq. 4-2..4-22)."""

    noise: Literal["estimate", "given"] = setting(
        "estimate",
        "-",
        "estimate (variances over the log's still span, else the values below) | given",
    )
    sigma_acc_mps2: SIGMA3 = setting(
        (0.05, 0.05, 0.05), "m/s^2", "accelerometer noise std per axis (Eq. 4-12)", items=POS
    )
    sigma_mag_uT: SIGMA3 = setting(
        (0.5, 0.5, 0.5), "uT", "magnetometer noise std per axis (Eq. 4-12)", items=POS
    )
    sigma_gyro_rad_s: SIGMA3 = setting(
        (0.005, 0.005, 0.005), "rad/s", "gyroscope noise std per axis (Eq. 4-12)", items=POS
    )
    nogyro_attitude_walk_rad_sqrt_s: float = setting(
        0.05, "rad/sqrt(s)", "no gyroscope: attitude random-walk density", **POS
    )
    eps_reg: float = setting(
        1.0e-12,
        "-",
        "regularisation added to P^- + R before solving (it is singular along q)",
        **POS,
    )


@dataclass(frozen=True)
class Smoother(Section):
    """``fusion.smoother``: error-state Kalman filter with gyro-bias states, forward + RTS.

    The parameters of :func:`sightline.fusion.smoother.run_smoother` (its module docstring
    describes the model). Noise is given as densities, independent of the sampling rate.
    """

    node_rate_hz: float = setting(
        50.0,
        "Hz",
        "rate of the covariance and measurement updates; the gyroscope is integrated at the "
        "full rate between them (0: every sample)",
        **NONNEG,
    )
    gyro_noise_rad_s_sqrt_hz: float = setting(
        0.002, "rad/s/sqrt(Hz)", "angle random walk of the gyroscope", **POS
    )
    gyro_bias_rw_rad_s2_sqrt_hz: float = setting(
        1.0e-5, "rad/s^2/sqrt(Hz)", "gyroscope-bias random walk", **NONNEG
    )
    acc_lp_tau_s: float = setting(
        3.0,
        "s",
        "gravity: time constant of the low-pass in the gyroscope's frame that averages linear "
        "acceleration out (0: the accelerometer's own direction)",
        **NONNEG,
    )
    acc_lp_rebias_deg_s: float = setting(
        1.0,
        "deg/s",
        "gravity: smooth again without the estimated gyroscope bias (and re-run) when its "
        "mean exceeds this on an axis (an uncalibrated gyroscope); 0: never",
        **NONNEG,
    )
    acc_noise_rad_sqrt_s: float = setting(
        0.012, "rad*sqrt(s)", "gravity-direction noise density", **POS
    )
    acc_deviation_noise_rad_sqrt_s_per_mps2: float = setting(
        0.0,
        "rad*sqrt(s)/(m/s^2)",
        "extra gravity-direction noise density per m/s^2 of the moving RMS of |a| - g",
        **NONNEG,
    )
    acc_deviation_window_s: float = setting(1.0, "s", "window of the moving RMS of |a| - g", **POS)
    acc_gate_mps2: float = setting(
        20.0, "m/s^2", "skip the accelerometer where that moving RMS exceeds this", **POS
    )
    heading_noise_deg_sqrt_s: float = setting(
        2.4, "deg*sqrt(s)", "magnetometer-heading noise density", **POS
    )
    mag_gate_window_s: float = setting(
        1.0, "s", "averaging window of the magnetic-disturbance test", **POS
    )
    mag_norm_gate_uT: float = setting(
        2.5,
        "uT",
        "disturbance gate on the window mean of |m| - the recording's most common |m|",
        **POS,
    )
    mag_dip_gate_deg: float = setting(
        4.0,
        "deg",
        "... and on the window mean of the dip (against the smoothed gravity) - its most "
        "common value",
        **POS,
    )
    mag_gate_mad_factor: float = setting(
        5.0,
        "count",
        "... gates widened to this many robust sigmas of the window means (noisy sensors)",
        **NONNEG,
    )
    mag_gate_max_factor: float = setting(
        2.0, "count", "... but never beyond this many times the gates", minimum=1
    )
    mag_soft_gate: bool = setting(
        True, "bool", "inside the gates the heading noise grows with the deviations"
    )
    mag_lag: Literal["auto"] | float = setting(
        "auto",
        "s",
        "magnetometer delay behind the gyroscope: auto (estimated from the data) or a number",
        minimum=-1,
        maximum=1,
    )
    mag_max_lag_s: float = setting(
        0.05, "s", "search range of the automatic delay", exclusiveMinimum=0, maximum=1
    )
    mag_tilt_coupling: bool = setting(
        True, "bool", "full heading linearisation (the magnetometer also informs tilt)"
    )
    mag_span_offsets: bool = setting(
        True,
        "bool",
        "re-admit disturbed spans explained by a constant device-frame offset (attached magnet)",
    )
    mag_span_min_s: float = setting(3.0, "s", "... spans at least this long", **POS)
    mag_span_min_spread: float = setting(
        0.02,
        "-",
        "... with field directions spread at least this much (1 - mean resultant length)",
        minimum=0,
        maximum=1,
    )
    rest_detection: bool = setting(
        True, "bool", "at rest the moving-mean gyroscope observes its bias"
    )
    rest_window_s: float = setting(1.0, "s", "rest: moving window", **POS)
    rest_gyro_deg_s: float = setting(
        2.0, "deg/s", "rest: RMS deviation of the gyroscope from its moving mean below this", **POS
    )
    rest_acc_mps2: float = setting(
        0.5, "m/s^2", "rest: RMS deviation of the accelerometer from its moving mean below this",
        **POS,
    )  # fmt: skip
    rest_max_rate_deg_s: float = setting(
        2.0, "deg/s", "rest: every axis of the moving-mean gyroscope below this", **POS
    )
    rest_min_s: float = setting(1.5, "s", "rest: shortest span", **NONNEG)
    rest_bias_noise_deg_s_sqrt_s: float = setting(
        0.1, "deg/s*sqrt(s)", "rest: noise density of the bias observation", **POS
    )
    nogyro_attitude_walk_rad_sqrt_s: float = setting(
        0.05, "rad/sqrt(s)", "no gyroscope: attitude random-walk density", **POS
    )
    init_window_s: float = setting(
        0.5, "s", "initial attitude from the mean gravity / field of this first span", **POS
    )
    sigma_init_attitude_deg: float = setting(10.0, "deg", "initial attitude std", **POS)
    sigma_init_bias_rad_s: float = setting(0.02, "rad/s", "initial gyro-bias std", **POS)
    smooth: bool = setting(True, "bool", "run the RTS backward pass (false: forward filter only)")


@dataclass(frozen=True)
class Vqf(Section):
    """``fusion.vqf``: VQF (Laidig & Seel 2023) through the ``vqf`` package (its defaults)."""

    tau_acc_s: float = setting(3.0, "s", "time constant of the inclination correction", **POS)
    tau_mag_s: float = setting(9.0, "s", "time constant of the heading correction", **POS)
    mag_dist_rejection: bool = setting(True, "bool", "magnetic disturbance rejection")
    rest_bias_estimation: bool = setting(True, "bool", "gyroscope bias estimation at rest")
    motion_bias_estimation: bool = setting(True, "bool", "gyroscope bias estimation in motion")


@dataclass(frozen=True)
class Fusion(Section):
    """``fusion``: orientation per sample (device -> ENU, true north) and pointing angles."""

    DESCRIPTION = (
        "Fuse stage: orientation per sample (quaternion device->ENU, true north) and pointing "
        "angles."
    )
    method: Method = setting(
        "smoother",
        "-",
        "report_ekf (report Section 4.1, Eq. 4-2..4-22) | smoother (error-state KF + RTS) | "
        "vqf_offline | vqf (VQF's offline / real-time estimator, no covariance: the pointing "
        "sigmas are pose.default_sigma_*)",
    )
    default_pointing_axis: SIGMA3 = setting(
        (0.0, 0.0, -1.0), "unit vector", "device-frame pointing axis when session.yaml gives none"
    )
    declination_fallback_deg: float | None = setting(
        None,
        "deg east",
        "declination when session.yaml has none and WMM cannot be used (no GPS or no date); "
        "null = error",
        minimum=-180,
        maximum=180,
    )
    report_ekf: ReportEkf = setting(ReportEkf, "", "the report's EKF")
    smoother: Smoother = setting(
        Smoother, "", "error-state Kalman filter with gyro-bias states, forward + RTS backward"
    )
    vqf: Vqf = setting(Vqf, "", "VQF (vqf package), for methods vqf_offline and vqf")


@dataclass(frozen=True)
class Peers(Section):
    """``benchmarks.peers``: peer libraries scored on the raw streams when installed."""

    vqf_offline: bool = setting(True, "bool", "score VQF's offline filter")
    vqf_online: bool = setting(True, "bool", "score VQF's online filter")
    imufusion: bool = setting(True, "bool", "score imufusion's AHRS")
    phone_own: bool = setting(
        True, "bool", "smartphone benchmark: score the phone's own orientation (as logged)"
    )


@dataclass(frozen=True)
class Benchmarks(Section):
    """``benchmarks``: reports/benchmarks/broad.{csv,html,png}."""

    DESCRIPTION = (
        "The fusion benchmarks (BROAD, real smartphones with optical truth): reports/benchmarks/."
    )
    broad_dir: str = setting(
        "tests/data/broad", "path", "folder whose *.mat BROAD trials are scored", minLength=1
    )
    phone_dir: str = setting(
        "../shared/data/phone_attitude",
        "path",
        "smartphone attitude benchmark in the upstream layout (Michel et al. 2017): every "
        "listed trial with its files is scored; no such folder: no phone benchmark",
        minLength=1,
    )
    pointing_axis: SIGMA3 = setting(
        (0.0, 0.0, -1.0), "unit vector", "device axis of the aiming columns (back camera)"
    )
    aim_max_elevation_deg: float = setting(
        60.0,
        "deg",
        "aiming columns: samples whose true axis is within this of horizontal",
        exclusiveMinimum=0,
        maximum=90,
    )
    methods: tuple[Method, ...] = setting(
        ("report_ekf", "smoother"),
        "-",
        "our methods scored, on the calibrate stage's output",
        minItems=1,
        uniqueItems=True,
    )
    report_filters_variant: bool = setting(
        True, "bool", "also score report_ekf on the report's full pre-filtering (gyro high-pass on)"
    )
    declination_deg: float = setting(
        0.0,
        "deg",
        "BROAD's ENU frame is aligned with the local magnetic field",
        minimum=-180,
        maximum=180,
    )
    peers: Peers = setting(Peers, "", "peer libraries scored on the raw streams when installed")
