"""Planning-speed benchmark: a 2 km x 2 km free region at 10 m resolution, planned.

A point target on the Wachusett site, observer A fixed 300 m south of it, observer B free in a
2 km x 2 km box around the target (a 201 x 201 grid, 40,401 candidate placements at 10 m):
the whole plan (:func:`sightline.plans.plan.plan`: the grid search, the refinement of the
best cells, the next placements, the area statistics and the map's grid) is timed ``--repeat``
times after one warm-up call, and the median and best wall times are printed, with a second
case of two free observers (coordinate descent) in the same box. ``--plot`` writes the
figure of docs/performance.md (time against the grid's resolution, 1 and 2 free observers).

    .venv/bin/python scripts/bench_plan.py [--repeat 5] [--plot docs/images/bench_plan.png]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "workflow"))

from sightline.plans.plan import plan  # noqa: E402
from sightline.settings.field import EstimateUncertainty, Intersection  # noqa: E402
from sightline.settings.planning import Planning  # noqa: E402

LAT, LON = 42.4890544777778, -71.8867415611111
M_PER_DEG_LAT = 111_034.0
TARGET_S = 5.0


def box_plan(side_m: float, resolution_m: float, free: int) -> dict:
    import math

    dlat = side_m / 2 / M_PER_DEG_LAT
    dlon = dlat / math.cos(math.radians(LAT))
    return {
        "target": {"point": {"lat": LAT, "lon": LON}},
        "fixed_observers": {"A": {"lat": LAT - 300.0 / M_PER_DEG_LAT, "lon": LON}},
        "free_observers": {
            "count": free,
            "region": {
                "box": {
                    "south": LAT - dlat,
                    "north": LAT + dlat,
                    "west": LON - dlon,
                    "east": LON + dlon,
                }  # fmt: skip
            },
            "resolution_m": resolution_m,
        },
    }


def timed(spec: dict, repeat: int) -> tuple[list[float], int]:
    args = (Planning(), EstimateUncertainty(), Intersection())
    result = plan("bench", spec, *args)  # warm-up (imports, first calls)
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = plan("bench", spec, *args)
        times.append(time.perf_counter() - t0)
    return times, result.evaluations


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--plot", type=Path, default=None)
    args = ap.parse_args()
    out = {}
    for free in (1, 2):
        times, cells = timed(box_plan(2000.0, 10.0, free), args.repeat)
        out[f"free_{free}"] = {
            "cells": cells,
            "median_s": statistics.median(times),
            "best_s": min(times),
        }
    print(json.dumps(out, indent=2))
    ok = out["free_1"]["median_s"] < TARGET_S
    print(f"2 km x 2 km at 10 m, one free observer: {out['free_1']['median_s']:.2f} s median "
          f"({'under' if ok else 'OVER'} the {TARGET_S:g} s target)")  # fmt: skip
    if args.plot:
        from sightline.report.figures import new_figure, save_figure

        fig, ax = new_figure(6.0, 4.0, layout="constrained")
        for free, marker in ((1, "o"), (2, "s")):
            xs, ys = [], []
            for res in (40.0, 20.0, 10.0, 5.0):
                times, _ = timed(box_plan(2000.0, res, free), max(1, args.repeat // 2))
                xs.append(res)
                ys.append(statistics.median(times))
            ax.plot(xs, ys, marker=marker, label=f"{free} free observer{'s' * (free > 1)}")
        ax.axhline(TARGET_S, color="grey", ls="--", lw=0.8, label=f"target {TARGET_S:g} s")
        ax.axvline(10.0, color="grey", ls=":", lw=0.8, label="10 m (40,401 cells)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.invert_xaxis()
        ax.set_xlabel("grid resolution of a 2 km x 2 km free region (m)")
        ax.set_ylabel("plan wall time (s)")
        ax.legend(fontsize=8)
        save_figure(fig, args.plot)
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
