"""Settings of the planning family (``planning``): plans of field tests (docs/planning.md)."""

from __future__ import annotations

from dataclasses import dataclass

from sightline.settings.base import Section, setting

POS = {"exclusiveMinimum": 0}


@dataclass(frozen=True)
class HeadingScatter(Section):
    """The expected epoch scatter of one way of holding the phone: the heading noise about
    the session's mean and how long it stays correlated."""

    DESCRIPTION = "Expected heading scatter of the epochs about a session's mean."
    sigma_deg: float = setting(0.69, "deg", "standard deviation of the heading noise", **POS)
    correlation_s: float = setting(
        4.3,
        "s",
        "integrated correlation time: var(mean over T) = sigma^2 2 tau / T",
        **POS,
    )


@dataclass(frozen=True)
class TripodScatter(HeadingScatter):
    """The same for a phone on a tripod: assumed, not measured (no tripod trial)."""

    sigma_deg: float = setting(0.23, "deg", "standard deviation of the heading noise", **POS)


@dataclass(frozen=True)
class Scatter(Section):
    """``planning.scatter``: the expected epoch scatter per way of holding the phone."""

    DESCRIPTION = "Expected epoch scatter per way of holding the phone (plan conditions.holding)."
    hand_held: HeadingScatter = setting(
        HeadingScatter, "", "a phone held up by hand and aimed (measured, phone benchmark)"
    )
    tripod: TripodScatter = setting(TripodScatter, "", "a phone on a tripod (assumed)")


@dataclass(frozen=True)
class Planning(Section):
    """``planning``: where the observers of a field test should stand (docs/planning.md)."""

    DESCRIPTION = "Plans of field tests: the predicted 95 % ellipse over candidate placements."
    scatter: Scatter = setting(Scatter, "", "expected epoch scatter per way of holding the phone")
    resolution_m: float = setting(
        10.0, "m", "grid spacing of the search when the plan gives none", **POS
    )
    refine_cells: int = setting(
        5,
        "count",
        "the best cells of the grid refined, each on a grid 10 times finer over its neighbours",
        minimum=1,
    )
    best_placements: int = setting(
        3,
        "count",
        "placements listed in the table (the best, then the next distinct ones)",
        minimum=1,
    )
    max_grid_points: int = setting(
        1000000,
        "count",
        "largest search grid (a plan asking for more fails, naming resolution_m)",
        minimum=100,
    )
    min_range_m: float = setting(
        2.0, "m", "candidate placements closer to the target than this are left out", **POS
    )
    area_samples: int = setting(
        9,
        "count",
        "target points of an area the search scores each placement on (its worst); the table "
        "reports the worst and median over 20 times as many",
        minimum=1,
    )
    duration_s: float = setting(
        60.0, "s", "recording length when the plan's conditions give none", **POS
    )
    contour_levels_m: tuple[float, ...] = setting(
        (2.0, 3.0, 5.0, 7.5, 10.0, 15.0, 20.0, 30.0, 50.0, 75.0, 100.0, 150.0, 200.0),
        "m",
        "predicted 95 % semi-major axes drawn as contours (those inside the map's range)",
        minItems=2,
        uniqueItems=True,
        items=POS,
    )
