"""Where the free observers should stand: a vectorised grid search with refinement.

The score of a placement is the predicted 95 % semi-major axis (:func:`sightline.plans.predict.
predict`); for a target area, its worst over the area's sample points. One free observer: every
cell of the region's grid (:meth:`sightline.plans.geometry.Region.grid`) at once, then each of
the best ``refine_cells`` cells again on a grid ten times finer over its neighbours. Two free
observers: coordinate descent from the best single placements: the first at the best cell
with the fixed observers alone (or, without fixed observers, at the best of a few starts), the
second at its best given the first, then each in turn at its best given the other, until
neither moves; never the exhaustive product of the two grids. Each sweep of the descent covers
the region on at most ``SWEEP_CELLS`` cells (a coarser spacing than the plan's when needed),
its best cells refined ten times finer.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sightline.plans.geometry import PlanGeometry, Region
from sightline.plans.predict import Conditions, predict

F64 = NDArray[np.float64]
#: Most rounds of coordinate descent (each moves both free observers once).
MAX_ROUNDS = 6
#: Cells of each sweep of the descent at most: a finer grid is swept at a coarser spacing
#: (its best cells are refined ten times finer, below the plan's resolution when at most
#: ten times coarser).
SWEEP_CELLS = 4_000


def score(
    fixed: F64, free: F64, targets: F64, cond: Conditions, min_range_m: float
) -> tuple[F64, dict[str, Any]]:
    """The score (N,) of N placements of the free observers (``free`` (N, J, 3) with the
    ``fixed`` (F, 3) ones) on ``targets`` (T, 3): the worst predicted 95 % semi-major axis
    over the targets (inf where not finite or a free observer is within ``min_range_m`` of
    a target), and the prediction (leading shape (N, T))."""
    n = free.shape[0]
    obs = np.concatenate([np.broadcast_to(fixed, (n, *fixed.shape)), free], axis=1)
    both = np.broadcast_to(obs[:, None], (n, len(targets), *obs.shape[1:]))
    tgt = np.broadcast_to(targets[None], (n, len(targets), 3))
    pred = predict(both, tgt, cond)
    a = np.where(np.isfinite(pred["a_m"]), pred["a_m"], np.inf)
    close = np.linalg.norm(free[:, None, :, :2] - targets[None, :, None, :2], axis=-1)
    a = np.where(close.min(axis=-1) < min_range_m, np.inf, a)
    return a.max(axis=1), pred


@dataclass
class Placement:
    """One recommended placement: the free observers' ENU positions (J, 3) and its score."""

    free: F64
    score_m: float


def _lift(en: F64) -> F64:
    return np.column_stack([en, np.zeros(len(en))])


def best_single(
    geom: PlanGeometry,
    fixed: F64,
    others: F64,
    targets: F64,
    cond: Conditions,
    resolution_m: float,
    max_points: int,
    refine: int,
    min_range_m: float,
) -> tuple[F64, F64, F64]:
    """The best place (3,) of one free observer given the ``fixed`` (F, 3) and the other
    free ones already placed (``others`` (J-1, 3)); with the grid (N, 2) and its scores (N,).
    """
    region: Region = geom.region
    grid = region.grid(resolution_m, max_points)
    base = np.vstack([fixed, others]) if len(others) else fixed
    s, _ = score(base, _lift(grid)[:, None, :], targets, cond, min_range_m)
    order = np.argsort(s, kind="stable")[:refine]
    cands = [grid[order]]
    for i in order:
        cands.append(region.near(grid[i], resolution_m))
    fine = np.vstack(cands)
    fs, _ = score(base, _lift(fine)[:, None, :], targets, cond, min_range_m)
    best = fine[int(np.argmin(fs))]
    return np.array([best[0], best[1], 0.0]), grid, s


def search(
    geom: PlanGeometry,
    targets: F64,
    cond: Conditions,
    resolution_m: float,
    max_points: int,
    refine: int,
    min_range_m: float,
) -> dict[str, Any]:
    """The best placement of the plan's free observers.

    Returns
    -------
    dict
        ``free`` (J, 3) ENU m of the free observers in ``geom.free_names`` order, ``score_m``,
        ``grid`` (N, 2) and ``grid_score_m`` (N,) (the single observer's map; for two, the
        last sweep's) and ``rounds`` of coordinate descent.
    """
    fixed = np.array([geom.fixed[o] for o in sorted(geom.fixed)]).reshape(-1, 3)
    j = len(geom.free_names)
    args = (targets, cond, resolution_m, max_points, refine, min_range_m)
    if j > 1:  # the sweeps of the descent on at most SWEEP_CELLS cells; refined below res
        cells = len(geom.region.grid(resolution_m, max_points))
        coarse = resolution_m * max(1.0, float(np.sqrt(cells / SWEEP_CELLS)))
        args = (targets, cond, coarse, max_points, refine, min_range_m)
    if j == 1:
        best, grid, s = best_single(geom, fixed, np.zeros((0, 3)), *args)
        sc, _ = score(fixed, best[None, None, :], targets, cond, min_range_m)
        return {"free": best[None], "score_m": float(sc[0]), "grid": grid, "grid_score_m": s,
                "rounds": 0}  # fmt: skip
    if len(fixed):
        starts = [best_single(geom, fixed[:, :], np.zeros((0, 3)), *args)[0]]
    else:  # no fixed observer: start the first where the second can best complete it
        grid = geom.region.grid(resolution_m, max_points)
        pick = np.linspace(0, len(grid) - 1, 4).astype(int)
        starts = [_lift(grid[pick])[i] for i in range(len(pick))]
    best: tuple[float, F64, Any] | None = None
    for first in starts:
        free = np.vstack([first, best_single(geom, fixed, first[None], *args)[0]])
        sc = score(fixed, free[None], targets, cond, min_range_m)[0][0]
        rounds = 0
        while rounds < MAX_ROUNDS:
            rounds += 1
            moved = False
            for i in range(j):
                others = np.delete(free, i, axis=0)
                cand, grid, s = best_single(geom, fixed, others, *args)
                trial = free.copy()
                trial[i] = cand
                ts = score(fixed, trial[None], targets, cond, min_range_m)[0][0]
                if ts < sc - 1e-9:
                    free, sc, moved = trial, ts, True
            if not moved:
                break
        if best is None or sc < best[0]:
            best = (float(sc), free, rounds)
    assert best is not None
    sc, free, rounds = best
    return {"free": free, "score_m": sc, "grid": grid, "grid_score_m": s, "rounds": rounds}


def distinct_best(grid: F64, scores: F64, count: int, separation_m: float) -> list[int]:
    """Indices of up to ``count`` good cells of ``grid`` (N, 2), best first, each farther
    than ``separation_m`` from the ones before (the next distinct placements); finite only."""
    out: list[int] = []
    for i in np.argsort(scores, kind="stable"):
        if not np.isfinite(scores[i]):
            break
        if all(np.hypot(*(grid[i] - grid[k])) > separation_m for k in out):
            out.append(int(i))
        if len(out) == count:
            break
    return out
