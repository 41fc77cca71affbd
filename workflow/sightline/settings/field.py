"""Settings of the field-test family: pose, pairing, intersection and metrics."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from sightline.settings.base import Section, setting

POS = {"exclusiveMinimum": 0}
PROBABILITY = {"exclusiveMinimum": 0, "exclusiveMaximum": 1}


@dataclass(frozen=True)
class Pose(Section):
    """``pose``: per observer, the GPS track joined with the orientation stream."""

    DESCRIPTION = "Per observer: GPS track joined with the orientation stream."
    interpolation: Literal["gps_at_orientation", "orientation_at_gps"] = setting(
        "gps_at_orientation",
        "-",
        "epochs: gps_at_orientation (orientation time line, GPS interpolated) | "
        "orientation_at_gps (one per GPS fix, orientation slerped)",
    )
    output_rate_hz: float = setting(
        10.0,
        "Hz",
        "gps_at_orientation: epoch rate (0 = every orientation sample)",
        minimum=0,
        maximum=1000,
    )
    gps_interpolation: Literal["linear", "hold"] = setting(
        "linear", "-", "gps_at_orientation: linear (between fixes, in ENU) | hold (latest fix)"
    )
    max_gps_age_s: float = setting(
        5.0, "s", "epochs farther than this from a GPS fix are dropped", **POS
    )
    default_gps_sigma_m: float = setting(
        2.5, "m", "horizontal GPS sigma per axis for fixes without an accuracy", **POS
    )
    accuracy_confidence: float = setting(
        0.68, "fraction", "probability of a fix's accuracy circle (Android: 68 %)", **PROBABILITY
    )
    vertical_sigma_factor: float = setting(
        1.5, "-", "vertical GPS sigma / horizontal GPS sigma", **POS
    )
    default_sigma_azimuth_deg: float = setting(
        2.2,
        "deg",
        "pointing azimuth sigma where the fusion gives none (vqf methods; hand-held, measured "
        "on the phone benchmark)",
        exclusiveMinimum=0,
        maximum=180,
    )
    default_sigma_elevation_deg: float = setting(
        1.7,
        "deg",
        "pointing elevation sigma where the fusion gives none (measured on the phone benchmark)",
        exclusiveMinimum=0,
        maximum=90,
    )


@dataclass(frozen=True)
class Pairing(Section):
    """``pairing``: which epochs of the observers belong together."""

    DESCRIPTION = "Per session: which epochs of the observers belong together."
    tolerance_s: float = setting(
        0.1,
        "s",
        "largest gap between matched epochs (session.yaml pairing_tolerance_s overrides)",
        **POS,
    )


@dataclass(frozen=True)
class Intersection(Section):
    """``intersection``: lines of sight -> target estimates."""

    DESCRIPTION = "Per session: lines of sight -> target estimates."
    methods: tuple[Literal["2d", "ls3d", "ls3d_weighted"], ...] = setting(
        ("2d", "ls3d", "ls3d_weighted"),
        "-",
        "2d (report's law of sines), ls3d (3-D least squares), ls3d_weighted (inverse-variance "
        "weights)",
        minItems=1,
        uniqueItems=True,
    )
    positions: tuple[Literal["gps", "surveyed"], ...] = setting(
        ("gps", "surveyed"),
        "-",
        "observer positions: gps (poses) and/or surveyed (tape measure, needs target + surveyed)",
        minItems=1,
        uniqueItems=True,
    )
    min_angle_deg: float = setting(
        10.0,
        "deg",
        "lines closer to parallel than this are flagged near_parallel and excluded",
        minimum=0,
        exclusiveMaximum=90,
    )
    surveyed_sigma_m: float = setting(
        0.1, "m", "standard deviation of a surveyed (tape-measure) position per axis", **POS
    )


@dataclass(frozen=True)
class EstimateUncertainty(Section):
    """``metrics.uncertainty``: the errors that do not average out over a session, for the
    95 % ellipse of the mean estimate (docs/field_tests.md "The estimate and its ellipse")."""

    DESCRIPTION = "Errors that do not average out over a session (95 % ellipse of the mean)."
    gps_bias_sigma_m: float = setting(
        2.9,
        "m",
        "slow GPS offset of each observer per horizontal axis, not divided by the fixes "
        "(report Figs. 6-2/6-3: mean offset 3.6 m = sigma sqrt(pi/2))",
        **POS,
    )
    heading_bias_sigma_deg: float = setting(
        1.42,
        "deg",
        "heading bias of a hand-held phone left after magnetometer calibration (fitted on the "
        "phone training trials, scripts/fit_heading_prior.py)",
        exclusiveMinimum=0,
        maximum=90,
    )
    heading_bias_per_disturbance: float = setting(
        0.070,
        "deg/deg",
        "growth of that prior with the recording's magnetic disturbance: sqrt(sigma^2 + (this "
        "s)^2), s the heading-error scale of the field's norm and dip against the model",
        minimum=0,
    )
    heading_bias_uncalibrated_sigma_deg: float = setting(
        20.0,
        "deg",
        "the same without a magnetometer calibration session (hard iron of tens of uT)",
        exclusiveMinimum=0,
        maximum=90,
    )
    max_batches: int = setting(
        20,
        "count",
        "batches of epochs the scatter of the mean (batch means) starts from; halved while "
        "the batch means are serially correlated",
        minimum=3,
    )
    min_batches: int = setting(
        5,
        "count",
        "fewest batches the halving stops at (k = 4 would need the 2-D quantile 57 instead of 6.0)",
        minimum=3,
    )
    batch_test_level: float = setting(
        0.10,
        "fraction",
        "one-sided level of the test for positive lag-1 correlation of the batch means (a "
        "missed correlation costs coverage, a needless merge only width)",
        **PROBABILITY,
    )


@dataclass(frozen=True)
class Metrics(Section):
    """``metrics``: error statistics and figures, per session and in the summary."""

    DESCRIPTION = "Per session and summary: error statistics and figures."
    uncertainty: EstimateUncertainty = setting(
        EstimateUncertainty, "", "errors that do not average out (95 % ellipse of the mean)"
    )
    cep_levels: tuple[float, ...] = setting(
        (0.5, 0.95),
        "fraction",
        "CEP probabilities (columns cep50_m, cep95_m)",
        minItems=1,
        uniqueItems=True,
        items=PROBABILITY,
    )
    ellipse_confidence: float = setting(
        0.95,
        "fraction",
        "probability inside the error ellipses drawn in the figures",
        **PROBABILITY,
    )
