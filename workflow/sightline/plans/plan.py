"""One plan, planned: the search, the best placements with their predicted ellipses, the map
of the predicted error and, for a target area, the worst and median error over it.

:func:`plan` takes a validated ``plan.yaml`` spec and the config sections as dataclasses and
returns a :class:`PlanResult` of plain arrays; :func:`placements_table` is its table. The
map, the GeoJSON and the pages are drawn from it (:mod:`sightline.plans.figures`,
:mod:`sightline.plans.geojson`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import polars as pl
from numpy.typing import NDArray

from sightline.plans.geometry import PlanGeometry, plan_geometry
from sightline.plans.predict import Conditions, conditions_of, predict
from sightline.plans.search import distinct_best, score, search
from sightline.settings.field import EstimateUncertainty, Intersection
from sightline.settings.planning import Planning

F64 = NDArray[np.float64]
#: Cells per side of the map's grid at most (the map is coarser than the search when needed).
MAP_CELLS = 160
#: Margin of the map around the region, the target and the fixed observers (fraction).
MAP_MARGIN = 0.08
#: The table's columns (one row per free observer of each recommended placement).
TABLE_COLUMNS = (
    "rank",
    "observer",
    "lat_deg",
    "lon_deg",
    "east_m",
    "north_m",
    "range_m",
    "bearing_from_target_deg",
    "crossing_angle_deg",
    "ellipse95_a_m",
    "ellipse95_b_m",
    "ellipse95_azimuth_deg",
    "area_worst_a_m",
    "area_median_a_m",
)


@dataclass
class PlanResult:
    """A planned test: geometry, conditions, the recommended placements and the error map."""

    name: str
    geom: PlanGeometry
    cond: Conditions
    resolution_m: float
    placements: list[dict[str, Any]]  # rank, free (J, 3), a_m, b_m, azimuth_deg, angle_deg, ...
    map_e: F64  # (nx,) m
    map_n: F64  # (ny,) m
    map_a: F64  # (ny, nx) predicted 95 % semi-major axis (worst over the area), NaN outside
    levels_m: tuple[float, ...]
    evaluations: int
    notes: list[str] = field(default_factory=list)


def _map_grid(geom: PlanGeometry, best: F64, resolution_m: float) -> tuple[F64, F64]:
    e0, e1, n0, n1 = geom.region.extent()
    pts = [[e0, n0], [e1, n1], [0.0, 0.0], *[p[:2] for p in geom.fixed.values()], *best[:, :2]]
    if geom.target_rings:
        pts += list(geom.target_rings[0])
    pts = np.asarray(pts, float)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = float(max(hi - lo))
    lo, hi = lo - MAP_MARGIN * span, hi + MAP_MARGIN * span
    step = max(resolution_m, float(max(hi - lo)) / MAP_CELLS)
    return np.arange(lo[0], hi[0] + step, step), np.arange(lo[1], hi[1] + step, step)


def plan_conditions(
    spec: Mapping[str, Any],
    planning: Planning,
    uncertainty: EstimateUncertainty,
    intersection: Intersection,
) -> Conditions:
    """The plan's stated conditions resolved with the config (:func:`conditions_of`); the
    declination's uncertainty is the World Magnetic Model's at the target's centre (at
    :data:`sightline.magnetic.PLANNING_EPOCH`: a plan has no date), as a session whose
    declination comes from the model has it."""
    from sightline.magnetic import declination_uncertainty_deg

    lat, lon, alt = plan_geometry(spec).origin
    return conditions_of(
        spec.get("conditions"),
        planning,
        uncertainty,
        intersection.surveyed_sigma_m,
        intersection.min_angle_deg,
        declination_uncertainty_deg(lat, lon, alt),
    )


def plan(
    name: str,
    spec: Mapping[str, Any],
    planning: Planning,
    uncertainty: EstimateUncertainty,
    intersection: Intersection,
) -> PlanResult:
    """Plan one test: search, rank placements, map the error (see the module doc)."""
    geom = plan_geometry(spec)
    cond = plan_conditions(spec, planning, uncertainty, intersection)
    res_m = float(spec["free_observers"].get("resolution_m", planning.resolution_m))
    targets = geom.target_points(planning.area_samples)
    dense = geom.target_points(planning.area_samples * 20)
    found = search(
        geom,
        targets,
        cond,
        res_m,
        planning.max_grid_points,
        planning.refine_cells,
        planning.min_range_m,
    )
    fixed = np.array([geom.fixed[o] for o in sorted(geom.fixed)]).reshape(-1, 3)
    frees = [found["free"]]
    if len(geom.free_names) == 1:  # the next distinct single placements
        grid, s = found["grid"], found["grid_score_m"]
        rng = float(np.median(np.hypot(grid[:, 0], grid[:, 1]))) if len(grid) else 0.0
        sep = max(5 * res_m, 0.25 * rng)
        for i in distinct_best(grid, s, planning.best_placements + 1, sep):
            cell = np.array([[grid[i, 0], grid[i, 1], 0.0]])
            if np.hypot(*(cell[0, :2] - frees[0][0, :2])) > sep:
                frees.append(cell)
        frees = frees[: planning.best_placements]
    placements = []
    for rank, free in enumerate(frees, start=1):
        obs = np.vstack([fixed, free])
        centre = predict(obs[None], np.zeros(3), cond)
        worst, area = score(fixed, free[None], dense, cond, planning.min_range_m)
        placements.append(
            {
                "rank": rank,
                "free": free,
                "a_m": float(centre["a_m"][0]),
                "b_m": float(centre["b_m"][0]),
                "azimuth_deg": float(centre["azimuth_deg"][0]),
                "angle_deg": float(centre["angle_deg"][0]),
                "area_worst_a_m": float(worst[0]) if geom.target_kind != "point" else np.nan,
                "area_median_a_m": float(np.nanmedian(area["a_m"]))
                if geom.target_kind != "point"
                else np.nan,
            }
        )
    map_e, map_n = _map_grid(geom, found["free"], res_m)
    ee, nn = np.meshgrid(map_e, map_n)
    cells = np.column_stack([ee.ravel(), nn.ravel(), np.zeros(ee.size)])
    others = found["free"][:-1]
    base = np.vstack([fixed, others]) if len(others) else fixed
    a, _ = score(base, cells[:, None, :], targets, cond, planning.min_range_m)
    a = np.where(np.isfinite(a), a, np.nan)
    region = geom.region
    inside = region.contains(cells[:, :2], tol_m=0.0)
    thin = region.kind == "ring" and (region.max_m - region.min_m) < 2 * (map_e[1] - map_e[0])
    if not thin:  # a region with an area: colour it alone (a thin ring: the whole map)
        a = np.where(inside, a, np.nan)
    notes = [
        f"{cond.method} method, {cond.positions} positions, {cond.holding.replace('_', '-')}, "
        f"magnetometer {'calibrated' if cond.calibrated else 'not calibrated'}, "
        f"{cond.duration_s:g} s recording: heading prior {cond.heading_prior_deg:.2f} deg, "
        f"position prior {cond.position_sigma_m:g} m per axis, heading scatter "
        f"{cond.scatter_sigma_deg:g} deg correlated over {cond.scatter_correlation_s:g} s "
        f"({cond.scatter_of_mean_deg:.2f} deg left in the mean), {cond.batches} batch means.",
        (
            f"Search: {len(found['grid'])} candidate cells at {res_m:g} m, the best "
            f"{planning.refine_cells} refined ten times finer."
            if len(frees[0]) == 1
            else f"Search: coordinate descent from the best single placements, "
            f"{found['rounds']} round(s), each sweep over {len(found['grid'])} cells with its "
            f"best {planning.refine_cells} refined ten times finer."
        ),
    ]
    if thin:
        notes.append("The free region is a thin ring: the map colours every place, the ring drawn.")
    return PlanResult(
        name,
        geom,
        cond,
        res_m,
        placements,
        map_e,
        map_n,
        a.reshape(ee.shape),
        tuple(planning.contour_levels_m),
        int(len(found["grid"])),
        notes,
    )


def placements_table(result: PlanResult) -> pl.DataFrame:
    """One row per free observer of each recommended placement (``TABLE_COLUMNS``): where it
    stands, its range and bearing from the target, the crossing angle and the predicted 95 %
    ellipse of the estimate (at the target's centre), and for an area its worst and median
    semi-major axis over the area (NaN for a point target)."""
    g = result.geom
    rows = []
    for p in result.placements:
        geo = g.to_geodetic(p["free"])
        for j, name in enumerate(g.free_names):
            e, n = float(p["free"][j, 0]), float(p["free"][j, 1])
            rows.append(
                {
                    "rank": p["rank"],
                    "observer": name,
                    "lat_deg": float(geo[j, 0]),
                    "lon_deg": float(geo[j, 1]),
                    "east_m": e,
                    "north_m": n,
                    "range_m": float(np.hypot(e, n)),
                    "bearing_from_target_deg": float(np.degrees(np.arctan2(e, n)) % 360),
                    "crossing_angle_deg": p["angle_deg"],
                    "ellipse95_a_m": p["a_m"],
                    "ellipse95_b_m": p["b_m"],
                    "ellipse95_azimuth_deg": p["azimuth_deg"],
                    "area_worst_a_m": p["area_worst_a_m"],
                    "area_median_a_m": p["area_median_a_m"],
                }
            )
    schema = {c: pl.Float64 for c in TABLE_COLUMNS} | {"rank": pl.Int64, "observer": pl.String}
    return pl.DataFrame(rows, schema=schema)


def session_prediction(
    spec: Mapping[str, Any],
    observers_en: Mapping[str, F64],
    target_en: F64,
    planning: Planning,
    uncertainty: EstimateUncertainty,
    intersection: Intersection,
) -> dict[str, float]:
    """The plan's prediction for the session recorded in its folder: the predicted 95 %
    ellipse (``a_m``, ``b_m``, ``azimuth_deg``) and crossing angle (``angle_deg``) with the
    observers where they stood (``observers_en`` {id: (east, north) m}, any frame) and the
    target at ``target_en`` (same frame), under the plan's stated conditions; and the plan's
    best placement's ellipse (``plan_a_m``, ``plan_b_m``)."""
    cond = plan_conditions(spec, planning, uncertainty, intersection)
    t = np.asarray(target_en, float)[:2]
    obs = np.array(
        [[[*(np.asarray(p, float)[:2] - t), 0.0] for _, p in sorted(observers_en.items())]]
    )
    pred = predict(obs, np.zeros(3), cond)
    best = plan("session", spec, planning, uncertainty, intersection).placements[0]
    return {
        "a_m": float(pred["a_m"][0]),
        "b_m": float(pred["b_m"][0]),
        "azimuth_deg": float(pred["azimuth_deg"][0]),
        "angle_deg": float(pred["angle_deg"][0]),
        "plan_a_m": best["a_m"],
        "plan_b_m": best["b_m"],
    }
