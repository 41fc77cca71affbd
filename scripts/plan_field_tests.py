"""Plans of the bundled field tests against their results: the predicted 95 % semi-major axis
over the one the session reports, per test (docs/planning.md "Checked on the bundled tests").

For each bundled field test (``raw/<s>/session.yaml`` of kind ``field_test``) a plan is written
from what a team knows before going out, never from the logs: the target (``target``), the
observers' places (their ``surveyed`` distance and bearing, or the scenario's stated
``distance_ft`` and ``bearing_deg`` in ``data/scenarios/<s>.yaml``; all but the last fixed, the
last free on a ring at its own range), and the stated conditions: magnetometer calibrated when the
session names a calibration session, the recording length ``window_s`` (or the scenario's
duration), ``tripod`` when every observer's scenario motion is a tripod (else hand-held), the
2-D method with GPS positions. The plan is the pipeline's (:func:`sightline.plans.plan.plan`
for the search; the prediction at the observer's real place through
:func:`sightline.plans.predict.predict`), and the session's value is the ``2d`` row of
``reports/field_tests/summary.csv`` (``ellipse95_a_m``: the joint set, GPS positions). The
walking observer of ``wachusett_dynamic_user`` is planned at its mean place (start and end
averaged).

Writes ``reports/plans/field_test_check.csv`` and prints it. Needs the field summary
(``snakemake reports/field_tests/summary.csv``).

Usage: ``.venv/bin/python scripts/plan_field_tests.py``
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import polars as pl
import yaml

REPO = Path(__file__).resolve().parents[1]
FT = 0.3048


def plan_of_session(sid: str, spec: dict[str, Any], scenario: dict[str, Any]) -> dict[str, Any]:
    """The plan a team would write for session ``sid`` before going out."""
    from sightline.geodesy import enu_to_geodetic, surveyed_position_enu

    t = spec["target"]
    recs = scenario.get("recordings", {})
    places = {}
    for o in sorted(spec["observers"]):
        rec = recs.get(o, {})
        s = spec["observers"][o].get("surveyed") or {
            "distance_m": rec["distance_ft"] * FT,
            "bearing_deg": rec["bearing_deg"],
        }
        en = surveyed_position_enu(s["distance_m"], s["bearing_deg"])
        toward = rec.get("toward")
        if toward:  # a walking observer: its mean place
            end = surveyed_position_enu(toward["distance_ft"] * FT, toward["bearing_deg"])
            en = (en + end) / 2
        places[o] = en
    geo = {
        o: enu_to_geodetic(np.array([[*en, 0.0]]), t["lat"], t["lon"], t.get("alt_m", 0.0))[0]
        for o, en in places.items()
    }
    names = sorted(places)
    free = names[-1]
    r_free = float(np.hypot(*places[free]))
    window = spec.get("window_s")
    if window:
        duration = float(window[1] - window[0])
    else:
        duration = float(min(r.get("duration_s", 60.0) for r in recs.values()))
    motions = {r.get("motion") for r in recs.values()}
    return {
        "description": f"plan of {sid} from its geometry and stated conditions",
        "target": {"point": {"lat": t["lat"], "lon": t["lon"], "alt_m": t.get("alt_m", 0.0)}},
        "fixed_observers": {
            o: {"lat": float(geo[o][0]), "lon": float(geo[o][1])} for o in names[:-1]
        },
        "free_observers": {
            "count": 1,
            "names": [free],
            "region": {"ring": {"min_range_m": r_free, "max_range_m": r_free}},
            "resolution_m": 1.0,
        },
        "conditions": {
            "magnetometer_calibrated": bool((spec.get("calibration") or {}).get("magnetometer")),
            "duration_s": duration,
            "holding": "tripod" if motions <= {"tripod", "flat_tripod"} else "hand_held",
            "method": "2d",
            "positions": "gps",
        },
        "_free_en": places[free],
    }


def main() -> int:
    from sightline.plans.geometry import plan_geometry
    from sightline.plans.plan import plan, plan_conditions
    from sightline.plans.predict import predict
    from sightline.settings import Config

    config = Config.from_mapping(yaml.safe_load((REPO / "config/config.yaml").read_text()))
    summary = pl.read_csv(REPO / "reports/field_tests/summary.csv", infer_schema_length=None)
    rows = []
    for path in sorted((REPO / "raw").glob("*/session.yaml")):
        spec = yaml.safe_load(path.read_text())
        if spec.get("kind") != "field_test":
            continue
        sid = path.parent.name
        scen_path = REPO / "data" / "scenarios" / f"{sid}.yaml"
        scenario = yaml.safe_load(scen_path.read_text()) if scen_path.exists() else {}
        p = plan_of_session(sid, spec, scenario)
        free_en = p.pop("_free_en")
        unc = config.metrics.uncertainty
        planned = plan(sid, p, config.planning, unc, config.intersection)
        geom = plan_geometry(p)
        cond = plan_conditions(p, config.planning, unc, config.intersection)
        fixed = [geom.fixed[o] for o in sorted(geom.fixed)]
        obs = np.array([[*fixed, [free_en[0], free_en[1], 0.0]]])
        pred = predict(obs, np.zeros(3), cond)
        got = summary.filter((pl.col("session") == sid) & (pl.col("method") == "2d"))
        reported = float(got["ellipse95_a_m"][0]) if got.height else float("nan")
        a = float(pred["a_m"][0])
        rows.append(
            {
                "session": sid,
                "holding": cond.holding,
                "duration_s": cond.duration_s,
                "crossing_angle_deg": float(pred["angle_deg"][0]),
                "predicted_a_m": a,
                "reported_a_m": reported,
                "ratio": a / reported,
                "plan_best_a_m": planned.placements[0]["a_m"],
            }
        )
    table = pl.DataFrame(rows)
    out = REPO / "reports" / "plans" / "field_test_check.csv"
    out.parent.mkdir(parents=True, exist_ok=True)
    table.write_csv(out)
    with pl.Config(tbl_rows=50, tbl_cols=20, tbl_width_chars=200):
        print(table)
    within = table.filter((pl.col("ratio") >= 0.5) & (pl.col("ratio") <= 2.0)).height
    print(f"{within} of {table.height} within a factor 2; wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
