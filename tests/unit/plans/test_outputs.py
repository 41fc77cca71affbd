"""A plan's outputs: the table, plan.geojson (RFC 7946, checked with shapely) and the map."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml
from shapely.geometry import shape
from support import REPO_ROOT

from sightline.plans.figures import plan_figure
from sightline.plans.geojson import level_polygons, plan_geojson, signed_area
from sightline.plans.plan import TABLE_COLUMNS, placements_table, plan
from sightline.report.figures import nice_length
from sightline.settings.field import EstimateUncertainty, Intersection
from sightline.settings.planning import Planning

EXAMPLE = REPO_ROOT / "raw" / "wachusett_plan" / "plan.yaml"


def example(**changes) -> dict:
    spec = yaml.safe_load(EXAMPLE.read_text())
    spec["free_observers"]["resolution_m"] = 4.0
    spec.update(changes)
    return spec


def planned(spec: dict):
    return plan("p", spec, Planning(), EstimateUncertainty(), Intersection())


@pytest.fixture(scope="module")
def point_plan():
    return planned(example())


@pytest.fixture(scope="module")
def area_plan():
    spec = example()
    t = spec["target"]["point"]
    spec["target"] = {"circle": {"lat": t["lat"], "lon": t["lon"], "radius_m": 10.0}}
    return planned(spec)


def test_table_of_the_best_placements(point_plan):
    table = placements_table(point_plan)
    assert tuple(table.columns) == TABLE_COLUMNS
    assert table["rank"].to_list() == list(range(1, table.height + 1))
    assert table.height == Planning().best_placements
    best = table.row(0, named=True)
    assert abs(best["crossing_angle_deg"] - 90.0) < 15.0
    assert 15.0 - 1e-6 <= best["range_m"] <= 80.0 + 1e-6
    assert best["ellipse95_a_m"] >= best["ellipse95_b_m"] > 0
    assert np.isnan(best["area_worst_a_m"])  # a point target has no area
    assert (table["ellipse95_a_m"].to_numpy() >= best["ellipse95_a_m"] - 1e-9).all()


def test_area_target_worst_and_median(area_plan):
    best = placements_table(area_plan).row(0, named=True)
    assert best["area_worst_a_m"] >= best["area_median_a_m"] > 0
    assert best["area_worst_a_m"] >= best["ellipse95_a_m"] - 1e-9


@pytest.mark.parametrize("fixture", ["point_plan", "area_plan"])
def test_geojson_is_valid_rfc7946(fixture, request):
    result = request.getfixturevalue(fixture)
    geo = json.loads(json.dumps(plan_geojson(result), allow_nan=False))
    assert geo["type"] == "FeatureCollection"
    roles = [f["properties"]["role"] for f in geo["features"]]
    for role in ("contour", "free_region", "target", "fixed_observer", "placement"):
        assert role in roles, role
    lat0, lon0, _ = result.geom.origin
    for f in geo["features"]:
        g = shape(f["geometry"])
        assert g.is_valid, (f["properties"], g)
        # [longitude, latitude] order, within a few hundred metres of the target
        x, y = g.centroid.x, g.centroid.y
        assert abs(x - lon0) < 0.01 and abs(y - lat0) < 0.01
        if f["geometry"]["type"] == "Polygon":
            ext = np.array(f["geometry"]["coordinates"][0])
            assert (ext[0] == ext[-1]).all()
            assert signed_area(ext) > 0  # exterior counterclockwise (RFC 7946 3.1.6)
    contours = [f for f in geo["features"] if f["properties"]["role"] == "contour"]
    levels = [f["properties"]["error95_max_m"] for f in contours]
    assert levels == sorted(levels)
    # a lower level's region lies inside a higher one's
    lo, hi = shape(contours[0]["geometry"]), shape(contours[-1]["geometry"])
    assert lo.buffer(0).difference(hi.buffer(1e-7)).area < 1e-3 * lo.area
    best = next(f for f in geo["features"] if f["properties"]["role"] == "placement")
    assert best["properties"]["rank"] == 1
    assert best["properties"]["ellipse95_a_m"] > 0


def test_level_polygons_with_hole():
    e = n = np.linspace(-10, 10, 41)
    ee, nn = np.meshgrid(e, n)
    r = np.hypot(ee, nn)
    a = np.abs(r - 5.0)  # low on a circle of radius 5: an annulus below 1
    polys = level_polygons(e, n, a, 1.0)
    assert len(polys) == 1 and len(polys[0]) == 2  # exterior and its hole
    assert signed_area(polys[0][0]) > 0 > signed_area(polys[0][1])


def test_map_figure(point_plan, tmp_path):
    path = plan_figure(tmp_path / "map.png", point_plan)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert nice_length(160.0) == 25.0
