"""Adapter of the planning family: rule ``plan`` (reports/plans/<plan>/)."""

from __future__ import annotations

import json
from pathlib import Path

from sightline.adapters.common import param, stage_log
from sightline.errors import SightlineError
from sightline.records import stamp


def run_plan(input, output, params, wildcards, log) -> None:  # noqa: A002
    """``map.png``, ``plan.geojson``, ``placements.{csv,html}`` of one plan; an invalid plan
    (``params.error``, from discovery) raises, so that its outputs are failure records."""
    from sightline.plans.figures import plan_figure
    from sightline.plans.geojson import plan_geojson
    from sightline.plans.plan import placements_table, plan
    from sightline.report.tables import write_table
    from sightline.settings.field import EstimateUncertainty, Intersection
    from sightline.settings.planning import Planning

    with stage_log(log, "plan") as logger:
        error = param(params, "error", None)
        if error:
            raise SightlineError(error)
        planning = Planning.from_mapping(dict(param(params, "planning")), "planning")
        metrics = dict(param(params, "metrics"))
        uncertainty = EstimateUncertainty.from_mapping(
            dict(metrics["uncertainty"]), "metrics.uncertainty"
        )
        intersection = Intersection.from_mapping(
            dict(param(params, "intersection")), "intersection"
        )
        name = wildcards.plan
        try:
            result = plan(name, param(params, "spec"), planning, uncertainty, intersection)
        except SightlineError as exc:
            raise SightlineError(f"{input[0]}: {exc}") from exc
        plan_figure(output.map, result)
        geo = plan_geojson(result)
        Path(output.geojson).write_text(json.dumps(geo, indent=1, allow_nan=False) + "\n")
        stamp(output.geojson)  # the record as the member "provenance"
        table = placements_table(result)
        best = result.placements[0]
        description = (param(params, "spec").get("description") or "").strip()
        notes = [description] if description else []
        notes += result.notes
        if result.geom.target_kind != "point":
            notes.append(
                f"Target area: the predicted 95 % semi-major axis over it is at worst "
                f"{best['area_worst_a_m']:.1f} m, median {best['area_median_a_m']:.1f} m "
                "(best placement)."
            )
        write_table(
            table,
            output.csv,
            output.html,
            f"Plan {name}: where the observers should stand",
            "Best placements with the predicted 95 % ellipse of the estimate (the session's "
            "error model, field/estimate.py) and the crossing angle",
            decimals={"lat_deg": 7, "lon_deg": 7},
            notes=notes,
            images=[Path(output.map).name],
        )
        logger.info(
            "plan %s: best %.1f x %.1f m at %.0f deg crossing (%d cells)",
            name,
            best["a_m"],
            best["b_m"],
            best["angle_deg"],
            result.evaluations,
        )
