"""Settings of the studies family: zero-error validation and the Chapter 5 Monte Carlo studies."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from sightline.settings.base import Section, setting

XY = tuple[float, float]
XYZ = tuple[float, float, float]
#: An observer of the 3-D studies: x_m, y_m, z_m, yaw_deg (clockwise from +y), pitch_deg.
POSE5 = tuple[float, float, float, float, float]
NONNEG = {"minimum": 0}
POS = {"exclusiveMinimum": 0}
OPEN_ANGLE = {"exclusiveMinimum": 0, "exclusiveMaximum": 180}


def seed(value: int, doc: str = "numpy Generator seed") -> int:
    return setting(value, "-", doc, minimum=0)


def iterations(value: int, doc: str) -> int:
    return setting(value, "count", doc, minimum=10)


def block_draws(value: int = 1000) -> int:
    return setting(
        value,
        "count",
        "draws per random block (block b: SeedSequence(seed).spawn(n_blocks)[b]); part of the "
        "random stream like the seed: changing it changes the draws",
        minimum=1,
    )


@dataclass(frozen=True)
class ZeroError(Section):
    """``zero_error``: the zero-error validation of the intersection geometry."""

    DESCRIPTION = "Zero-error validation (report Sections 4.2, 4.3, Appendices A, B)."
    scenarios_file: str = setting(
        "data/zero_error_scenarios.yaml",
        "path",
        "2-D (Appendix A) and 3-D (Fig. 4-20..4-23) scenario tables",
        minLength=1,
    )
    max_error_2d_m: float = setting(
        1.0e-9, "m", "acceptance bound on the 2-D zero-error intersection error", **POS
    )
    max_forms_diff_m: float = setting(
        1.0e-9, "m", "acceptance bound on |law-of-sines - linear-solve| 2-D solution", **POS
    )


@dataclass(frozen=True)
class Mc2dStatic(Section):
    """``studies.mc2d_static``: Section 5.1.1, Figures 5-1..5-9."""

    seed: int = seed(5011, "numpy Generator seed (fixed before any result was seen)")
    iterations: int = iterations(25000, "Monte Carlo draws per scenario")
    block_draws: int = block_draws()
    target_m: XY = setting((200.0, 200.0), "m", "true target (east, north)")
    observer_a_m: XY = setting((100.0, 200.0), "m", "observer A position")
    heading_a_deg: float = setting(90.0, "deg", "A's heading, clockwise from +y (north)")
    observer_b_m: XY = setting((450.0, 450.0), "m", "observer B position")
    heading_b_deg: float = setting(-135.0, "deg", "B's heading, clockwise from +y")
    observer_b_90deg_m: XY = setting(
        (200.0, 450.0), "m", "B's position in the 90-degree variant (Fig. 5-9)"
    )
    heading_b_90deg_deg: float = setting(
        180.0, "deg", "B's heading in the 90-degree variant, clockwise from +y"
    )
    sigma_position_m: float = setting(2.5, "m", "observer position noise per axis", **NONNEG)
    sigma_heading_deg: float = setting(1.0, "deg", "heading noise", **NONNEG)
    histogram_bins: int = setting(80, "count", "bins of the histograms", minimum=5, maximum=1000)


@dataclass(frozen=True)
class Mc2dDistance(Section):
    """``studies.mc2d_distance``: Section 5.1.2, Figures 5-10..5-16."""

    seed: int = seed(5012)
    iterations: int = iterations(25000, "draws per (run, distance)")
    block_draws: int = block_draws()
    target_m: XY = setting((200.0, 200.0), "m", "true target")
    observer_b_m: XY = setting((450.0, 450.0), "m", "observer B (fixed)")
    heading_a_deg: float = setting(90.0, "deg", "A's heading, clockwise from +y")
    heading_b_deg: float = setting(225.0, "deg", "B's heading, clockwise from +y")
    distance_start_m: float = setting(100.0, "m", "first x-distance of A from the target", **POS)
    distance_stop_m: float = setting(900.0, "m", "last x-distance (inclusive)", **POS)
    distance_step_m: float = setting(20.0, "m", "step", **POS)
    runs: tuple[XY, ...] = setting(
        (
            (2.5, 0.0),
            (2.5, 0.5),
            (2.5, 0.7),
            (2.5, 1.0),
            (2.5, 1.2),
            (2.5, 1.5),
            (2.5, 2.0),
            (0.001, 0.0),
            (0.001, 1.0),
            (0.001, 1.2),
            (0.001, 1.5),
            (0.001, 2.0),
        ),
        "m, deg",
        "Figure 5-12 runs: [sigma_position_m, sigma_heading_deg]",
        minItems=1,
        items={"items": NONNEG},
    )
    figure_5_13_run: int = setting(
        4, "-", "run drawn alone in Figure 5-13 (2.5 m, 1 deg), 1-based", minimum=1
    )


@dataclass(frozen=True)
class AngleSweep2d(Section):
    """``studies.angle_sweep_2d``: Section 5.1.3, Appendix C, Figures 5-17..5-22."""

    seed: int = seed(5013)
    iterations: int = iterations(25000, "draws per (distance, angle, variant)")
    block_draws: int = block_draws()
    target_m: XY = setting((200.0, 200.0), "m", "true target")
    observer_a_bearing_deg: float = setting(
        270.0, "deg", "direction of A seen from the target (B is rotated by the angle)"
    )
    angle_start_deg: float = setting(20.0, "deg", "first angle between observers", **OPEN_ANGLE)
    angle_stop_deg: float = setting(160.0, "deg", "last angle (inclusive)", **OPEN_ANGLE)
    angle_step_deg: float = setting(5.0, "deg", "step", **POS)
    distance_start_m: float = setting(25.0, "m", "first observer-target distance", **POS)
    distance_stop_m: float = setting(350.0, "m", "last distance (inclusive)", **POS)
    distance_step_m: float = setting(25.0, "m", "step", **POS)
    sigma_position_m: float = setting(2.5, "m", "position noise per axis", **NONNEG)
    sigma_heading_deg: float = setting(1.0, "deg", "heading noise", **NONNEG)


@dataclass(frozen=True)
class CovarianceMapping(Section):
    """``studies.covariance_mapping``: Section 5.1.4, Figures 5-23/5-24."""

    exclude_distances_m: tuple[float, ...] = setting(
        (25.0,), "m", "distances the report leaves out of its quoted range"
    )


@dataclass(frozen=True)
class Scenario3d(Section):
    """One scenario of ``studies.mc3d_static``: two observers as [x, y, z, yaw, pitch]."""

    name: str = setting("1", "-", "scenario name", minLength=1)
    A: POSE5 = setting((0.0, 0.0, 0.0, 45.0, 0.0), "m, deg", "observer A: x, y, z, yaw, pitch")
    B: POSE5 = setting((100.0, 0.0, 0.0, -45.0, 0.0), "m, deg", "observer B: x, y, z, yaw, pitch")


def _scenario(name: str, a: POSE5, b: POSE5) -> Scenario3d:
    return Scenario3d(name=name, A=a, B=b)


@dataclass(frozen=True)
class Mc3dStatic(Section):
    """``studies.mc3d_static``: Section 5.2.1, Figure 5-25."""

    seed: int = seed(5021)
    iterations: int = iterations(25000, "draws per scenario")
    block_draws: int = block_draws()
    sigma_position_m: XYZ = setting((2.5, 2.5, 5.0), "m", "position noise (x, y, z)", items=NONNEG)
    sigma_yaw_deg: float = setting(2.5, "deg", "yaw (azimuth) noise", **NONNEG)
    sigma_pitch_deg: float = setting(2.5, "deg", "pitch (elevation) noise", **NONNEG)
    scenarios: tuple[Scenario3d, ...] = setting(
        (
            _scenario("1", (0.0, 0.0, 0.0, 45.0, 0.0), (100.0, 0.0, 0.0, -45.0, 0.0)),
            _scenario("2", (10.0, 10.0, 10.0, 30.0, 0.0), (100.0, 10.0, 10.0, 0.0, 0.0)),
            _scenario("3", (10.0, 10.0, 10.0, 60.0, 0.0), (100.0, 10.0, 10.0, 0.0, 0.0)),
            _scenario("4", (0.0, 0.0, 0.0, 45.0, 0.0), (100.0, 0.0, 20.0, -45.0, 0.0)),
        ),
        "-",
        "scenarios: A, B as [x_m, y_m, z_m, yaw_deg (clockwise from +y), pitch_deg]",
        minItems=1,
    )


@dataclass(frozen=True)
class Mc3dNoiseSweep(Section):
    """``studies.mc3d_noise_sweep``: Section 5.2.2, Figures 5-43..5-54 (only A noisy)."""

    seed: int = seed(5022)
    iterations: int = iterations(25000, "draws per noise level")
    block_draws: int = block_draws()
    observer_a: POSE5 = setting((0.0, 0.0, 0.0, 45.0, 0.0), "m, deg", "[x, y, z, yaw, pitch]")
    observer_b: POSE5 = setting((100.0, 0.0, 0.0, -45.0, 0.0), "m, deg", "[x, y, z, yaw, pitch]")
    level_start: float = setting(
        0.0, "m or deg", "first noise level (m for positions, deg for angles)", **NONNEG
    )
    level_stop: float = setting(10.0, "m or deg", "last noise level (inclusive)", **NONNEG)
    level_step: float = setting(0.1, "m or deg", "step", **POS)
    sweeps: tuple[Literal["xy_position_m", "z_position_m", "yaw_deg", "pitch_deg"], ...] = setting(
        ("xy_position_m", "z_position_m", "yaw_deg", "pitch_deg"),
        "-",
        "inputs of A swept one at a time",
        minItems=1,
        uniqueItems=True,
    )


@dataclass(frozen=True)
class Mc3dMoving(Section):
    """``studies.mc3d_moving``: Section 5.2.3, Figures 5-55..5-62."""

    seed: int = seed(5023)
    iterations: int = iterations(25000, "draws per (radius, angle, variant)")
    block_draws: int = block_draws()
    target_m: XYZ = setting((200.0, 200.0, 0.0), "m", "true target")
    centre_bearing_deg: float = setting(
        270.0, "deg", "observers sit symmetric about this direction from the target"
    )
    radius_start_m: float = setting(50.0, "m", "first circle radius", **POS)
    radius_stop_m: float = setting(350.0, "m", "last radius (inclusive)", **POS)
    radius_step_m: float = setting(50.0, "m", "step", **POS)
    angle_start_deg: float = setting(20.0, "deg", "first angle between observers", **OPEN_ANGLE)
    angle_stop_deg: float = setting(160.0, "deg", "last angle (inclusive)", **OPEN_ANGLE)
    angle_step_deg: float = setting(1.0, "deg", "step", **POS)
    sigma_position_m: XYZ = setting((2.5, 2.5, 5.0), "m", "position noise (x, y, z)", items=NONNEG)
    sigma_yaw_deg: float = setting(1.0, "deg", "yaw noise", **NONNEG)
    sigma_pitch_deg: float = setting(1.0, "deg", "pitch noise", **NONNEG)


@dataclass(frozen=True)
class Layout(Section):
    """One observer layout of ``studies.efficiency``."""

    name: str = setting("2d_two_equal", "-", "layout name", pattern="^[A-Za-z0-9_]+$")
    dims: Literal[2, 3] = setting(2, "-", "2 (east, north) or 3 (with height)")
    ranges_m: tuple[float, ...] = setting(
        (200.0, 200.0), "m", "range of each observer from the target",
        minItems=2, items={"exclusiveMinimum": 0},
    )  # fmt: skip
    bearing_factors: tuple[float, ...] = setting(
        (0.0, 1.0), "-", "observer j's bearing = factor_j * angle + offset_j", minItems=2
    )
    bearing_offsets_deg: tuple[float, ...] = setting(
        (0.0, 0.0), "deg", "offset_j of observer j's bearing", minItems=2
    )


def _layout(name: str, dims: int, ranges, factors, offsets) -> Layout:
    return Layout(name, dims, ranges, factors, offsets)


@dataclass(frozen=True)
class Efficiency(Section):
    """``studies.efficiency``: weighted least squares against the Cramer-Rao bound."""

    seed: int = seed(5031)
    iterations: int = iterations(25000, "draws per configuration")
    block_draws: int = block_draws()
    target_m: XYZ = setting(
        (0.0, 0.0, 30.0), "m", "true target (3-D layouts; 2-D layouts use east/north)"
    )
    sigma_position_m: float = setting(2.5, "m", "position noise per axis", **NONNEG)
    sigma_angle_deg: float = setting(1.0, "deg", "bearing (and elevation) noise", **NONNEG)
    angles_deg: tuple[float, ...] = setting(
        (20.0, 30.0, 45.0, 60.0, 75.0, 90.0, 105.0, 120.0, 135.0, 150.0, 160.0),
        "deg",
        "angle between observers A and B",
        minItems=1,
        items=OPEN_ANGLE,
    )
    layouts: tuple[Layout, ...] = setting(
        (
            _layout("2d_two_equal", 2, (200.0, 200.0), (0.0, 1.0), (0.0, 0.0)),
            _layout(
                "2d_three_unequal", 2, (100.0, 400.0, 250.0), (0.0, 1.0, 0.5), (0.0, 0.0, 180.0)
            ),
            _layout("3d_two_unequal", 3, (100.0, 400.0), (0.0, 1.0), (0.0, 0.0)),
            _layout(
                "3d_three_unequal", 3, (100.0, 400.0, 250.0), (0.0, 1.0, 0.5), (0.0, 0.0, 180.0)
            ),
        ),
        "-",
        "observer j sits at ranges_m[j] from the target, bearing factor_j * angle + offset_j",
        minItems=1,
    )
    efficient_angle_range_deg: XY = setting(
        (30.0, 150.0), "deg", "angles over which the weighted RMSE must be within max_ratio"
    )
    max_ratio: float = setting(1.03, "-", "acceptance: rmse_weighted / crlb", minimum=1)


@dataclass(frozen=True)
class PaperComparison(Section):
    """``studies.paper_comparison``: tolerances of ``reports/paper_comparison.*``."""

    ci_level: float = setting(
        0.95, "probability", "Monte Carlo interval level", exclusiveMinimum=0, exclusiveMaximum=1
    )
    ks_fit_max: float = setting(
        0.01, "-", "KS distance below which a fitted distribution 'fits'", **POS
    )
    mean_offset_tolerance_m: float = setting(
        0.5, "m", "'centred on the truth': |mean - truth|", **NONNEG
    )
    bias_tolerance_m: float = setting(0.5, "m", "position-error bias values", **NONNEG)
    fraction_tolerance: float = setting(
        0.01, "fraction", "shares and relative increases (absolute)", **NONNEG
    )
    angle_tolerance_deg: float = setting(5.0, "deg", "optimum angles", **NONNEG)
    distance_tolerance_m: float = setting(25.0, "m", "crossing distances", **NONNEG)
    rms_rel_tolerance: float = setting(
        0.02, "fraction", "3-D RMS values (beyond the Monte Carlo interval)", **NONNEG
    )
    independence_rel_tolerance: float = setting(
        0.02,
        "fraction",
        "'independent of distance': max relative spread over distances",
        **NONNEG,
    )
    covariance_rel_tolerance: float = setting(
        0.05,
        "fraction",
        "'closed form fairly accurate': max |MC - first order| / first order",
        **NONNEG,
    )
    linearity_r2_min: float = setting(
        0.999, "-", "'grows linearly': minimum R^2 of a straight-line fit", minimum=0, maximum=1
    )
    exponent_tolerance: float = setting(
        0.3, "-", "power-law exponent of 'linear' growth (1 +- this)", **NONNEG
    )
    covariance_diff_tolerance_m: float = setting(
        0.5, "m", "covariance mapping differences", **NONNEG
    )
    zero_error_3d_tolerance_m: float = setting(
        0.01, "m", "3-D zero-error points vs the printed (4-decimal) values", **NONNEG
    )
    field_tolerance_rel: float = setting(
        0.5, "fraction", "Chapter 6 values (simulated stand-in recordings)", **NONNEG
    )


@dataclass(frozen=True)
class Studies(Section):
    """``studies``: every Monte Carlo study of report Chapter 5 (+ CRLB / efficiency)."""

    DESCRIPTION = "Monte Carlo studies of report Chapter 5 (+ CRLB / efficiency)."
    chunks: int = setting(
        1,
        "count",
        "jobs each Monte Carlo study's blocks are split into (results identical for any count)",
        minimum=1,
    )
    mc2d_static: Mc2dStatic = setting(Mc2dStatic, "", "Section 5.1.1, Figures 5-1..5-9")
    mc2d_distance: Mc2dDistance = setting(Mc2dDistance, "", "Section 5.1.2, Figures 5-10..5-16")
    angle_sweep_2d: AngleSweep2d = setting(
        AngleSweep2d, "", "Section 5.1.3, Appendix C, Figures 5-17..5-22"
    )
    covariance_mapping: CovarianceMapping = setting(
        CovarianceMapping, "", "Section 5.1.4, Figures 5-23/5-24 (uses the angle sweep's cloud)"
    )
    mc3d_static: Mc3dStatic = setting(Mc3dStatic, "", "Section 5.2.1, Figure 5-25")
    mc3d_noise_sweep: Mc3dNoiseSweep = setting(
        Mc3dNoiseSweep, "", "Section 5.2.2, Figures 5-43..5-54 (only A noisy)"
    )
    mc3d_moving: Mc3dMoving = setting(Mc3dMoving, "", "Section 5.2.3, Figures 5-55..5-62")
    efficiency: Efficiency = setting(
        Efficiency, "", "beyond the report: weighted LS against the Cramer-Rao bound"
    )
    paper_comparison: PaperComparison = setting(
        PaperComparison, "", "reports/paper_comparison.{csv,html}"
    )
