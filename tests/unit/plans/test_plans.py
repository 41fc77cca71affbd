"""Plans: plan.yaml discovery and validation, the prediction (the session's error model) and
the search (known answers on a ring)."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from sightline.errors import SightlineError
from sightline.field.estimate import epoch_jacobian, mean_ellipse
from sightline.plans.geometry import Region, plan_geometry, points_in_polygon
from sightline.plans.predict import (
    conditions_of,
    expected_batches,
    expected_scatter,
    nominal_lines,
    predict,
)
from sightline.plans.search import distinct_best, search
from sightline.sessions.discovery import discover_plans
from sightline.settings.field import EstimateUncertainty
from sightline.settings.planning import Planning

LAT, LON = 42.0, -71.0
M_PER_DEG_LAT = 111_050.0


def ring_plan(range_a_m: float, range_b_m: float, count: int = 1) -> dict:
    """A point target, A fixed ``range_a_m`` south of it, the free observer(s) on a ring."""
    return {
        "target": {"point": {"lat": LAT, "lon": LON}},
        "fixed_observers": {"A": {"lat": LAT - range_a_m / M_PER_DEG_LAT, "lon": LON}},
        "free_observers": {
            "count": count,
            "region": {"ring": {"min_range_m": range_b_m, "max_range_m": range_b_m}},
        },
    }


def conditions(**kw):
    return conditions_of(kw, Planning(), EstimateUncertainty(), 0.1, 10.0)


def crossing_deg(geom, free_en) -> float:
    """Angle at the target between the bearings to A and to the free observer, [0, 180]."""
    a = geom.fixed["A"]
    d = np.degrees(np.arctan2(free_en[0], free_en[1]) - np.arctan2(a[0], a[1]))
    return float(abs((d + 180) % 360 - 180))


def brute_force_best_deg(geom, r_m: float, cond) -> float:
    """The crossing angle that minimises the predicted semi-major axis, on a 0.1 deg ring."""
    th = np.radians(np.arange(0, 360, 0.1))
    free = np.column_stack([r_m * np.sin(th), r_m * np.cos(th), np.zeros_like(th)])
    obs = np.stack([np.broadcast_to(geom.fixed["A"], free.shape), free], axis=1)
    a = predict(obs, np.zeros(3), cond)["a_m"]
    return crossing_deg(geom, free[int(np.nanargmin(a))])


@pytest.mark.parametrize(("range_a", "range_b"), [(100.0, 100.0), (30.0, 30.0), (200.0, 60.0)])
def test_ring_recommendation_is_the_error_minimising_crossing(range_a, range_b):
    geom = plan_geometry(ring_plan(range_a, range_b))
    cond = conditions()
    res = search(geom, geom.target_points(1), cond, 5.0, 10**6, 5, 2.0)
    got = crossing_deg(geom, res["free"][0])
    want = brute_force_best_deg(geom, range_b, cond)
    assert abs(got - want) <= 15.0
    if range_a == range_b:  # equal ranges: the Chapter 5 answer, a right angle
        assert abs(got - 90.0) <= 15.0
    # the recommendation's predicted error is the lowest on the grid (refinement only helps)
    assert res["score_m"] <= np.nanmin(res["grid_score_m"]) + 1e-9
    assert np.isfinite(res["score_m"])


def test_poor_crossing_is_predicted_worse():
    geom = plan_geometry(ring_plan(100.0, 100.0))
    cond = conditions()
    obs = np.array([[geom.fixed["A"], [100.0 * np.sin(np.radians(a)), -100.0 * np.cos(
        np.radians(a)), 0.0]] for a in (90.0, 30.0, 15.0)])  # fmt: skip
    a = predict(obs, np.zeros(3), cond)["a_m"]
    assert a[0] < a[1] < a[2]
    # closer to parallel than intersection.min_angle_deg: the session would drop it
    near = np.array([[geom.fixed["A"], [100 * np.sin(0.1), -100 * np.cos(0.1), 0.0]]])
    assert np.isnan(predict(near, np.zeros(3), cond)["a_m"][0])


def test_prediction_is_the_sessions_error_model():
    geom = plan_geometry(ring_plan(100.0, 100.0))
    cond = conditions()
    obs = np.array([[geom.fixed["A"], [100.0, 0.0, 0.0]]])
    pred = predict(obs, np.zeros(3), cond)
    lines = nominal_lines(obs, np.zeros(3), cond)
    jac = epoch_jacobian(lines, "2d")
    direct = mean_ellipse(jac, expected_scatter(jac, cond), cond.batches, [2.9, 2.9], [1.42, 1.42])
    np.testing.assert_allclose(pred["a_m"], direct["a_m"])
    np.testing.assert_allclose(pred["cov"], direct["cov"])
    # at 100 m and 90 deg the heading prior dominates: a ~ sqrt(chi2 quantile) * r * sigma
    assert 2.0 < pred["a_m"][0] < 15.0


def test_uncalibrated_and_longer_sessions():
    obs = np.array([[[0.0, -100.0, 0.0], [100.0, 0.0, 0.0]]])
    cal = predict(obs, np.zeros(3), conditions())["a_m"][0]
    uncal = predict(obs, np.zeros(3), conditions(magnetometer_calibrated=False))["a_m"][0]
    assert uncal > 5 * cal
    short = conditions(duration_s=10.0)
    long = conditions(duration_s=600.0)
    assert short.scatter_of_mean_deg > long.scatter_of_mean_deg
    assert expected_batches(600.0, 4.3, EstimateUncertainty()) >= expected_batches(
        60.0, 4.3, EstimateUncertainty()
    )


def test_two_free_observers_improve_on_one():
    geom1 = plan_geometry(ring_plan(100.0, 100.0, count=1))
    geom2 = plan_geometry(ring_plan(100.0, 100.0, count=2))
    cond = conditions()
    one = search(geom1, geom1.target_points(1), cond, 5.0, 10**6, 3, 2.0)
    two = search(geom2, geom2.target_points(1), cond, 5.0, 10**6, 3, 2.0)
    assert two["free"].shape == (2, 3)
    assert two["score_m"] < one["score_m"]
    assert geom2.free_names == ("B", "C")


def test_area_target_scores_the_worst_point():
    spec = ring_plan(100.0, 100.0)
    spec["target"] = {"circle": {"lat": LAT, "lon": LON, "radius_m": 20.0}}
    geom = plan_geometry(spec)
    pts = geom.target_points(9)
    assert pts.shape == (9, 3)
    assert np.all(np.hypot(pts[:, 0], pts[:, 1]) <= 20.0 + 1e-6)
    cond = conditions()
    area = search(geom, pts, cond, 5.0, 10**6, 3, 2.0)
    point = search(geom, pts[:1], cond, 5.0, 10**6, 3, 2.0)
    assert area["score_m"] > point["score_m"]


def test_box_region_grid_and_limit():
    spec = ring_plan(100.0, 100.0)
    d = 200.0 / M_PER_DEG_LAT
    spec["free_observers"]["region"] = {
        "box": {"south": LAT - d / 2, "north": LAT + d / 2, "west": LON + d, "east": LON + 2 * d}
    }
    geom = plan_geometry(spec)
    grid = geom.region.grid(10.0, 10**6)
    assert len(grid) == 21 * 15  # 200 m north, 200 m cos(42 deg) = 149 m east, at 10 m
    assert np.all(grid[:, 0] > 0)
    with pytest.raises(SightlineError, match="resolution_m"):
        geom.region.grid(0.1, 1000)
    res = search(geom, geom.target_points(1), conditions(), 10.0, 10**6, 3, 2.0)
    assert geom.region.contains(res["free"][:, :2]).all()


def test_points_in_polygon_with_hole():
    outer = np.array([[0, 0], [10, 0], [10, 10], [0, 10], [0, 0]], float)
    hole = np.array([[4, 4], [6, 4], [6, 6], [4, 6], [4, 4]], float)
    pts = np.array([[1, 1], [5, 5], [11, 5], [9, 9]], float)
    assert points_in_polygon(pts, [outer, hole]).tolist() == [True, False, False, True]
    ring = Region("ring", 10.0, 20.0)
    assert ring.contains(np.array([[0, 15.0], [0, 5.0]])).tolist() == [True, False]


def test_distinct_best_separates():
    grid = np.array([[0, 0], [1, 0], [50, 0], [100, 0]], float)
    scores = np.array([1.0, 1.1, 2.0, np.inf])
    assert distinct_best(grid, scores, 3, 10.0) == [0, 2]


def test_discover_plans_valid_and_invalid(tmp_path):
    good = tmp_path / "good"
    good.mkdir()
    (good / "plan.yaml").write_text(yaml.safe_dump(ring_plan(100.0, 100.0)))
    bad = tmp_path / "bad"
    bad.mkdir()
    spec = ring_plan(100.0, 100.0)
    spec["conditions"] = {"holding": "in_pocket"}
    (bad / "plan.yaml").write_text(yaml.safe_dump(spec))
    ring = tmp_path / "ring"
    ring.mkdir()
    spec = ring_plan(100.0, 100.0)
    spec["free_observers"]["region"]["ring"] = {"min_range_m": 50, "max_range_m": 20}
    (ring / "plan.yaml").write_text(yaml.safe_dump(spec))
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "plan.yaml").write_text("target: [\n")
    plans = discover_plans(tmp_path)
    assert sorted(plans) == ["bad", "broken", "good", "ring"]
    assert plans["good"].ok
    assert "conditions.holding" in plans["bad"].error
    assert "free_observers.region.ring" in plans["ring"].error
    assert "line" in plans["broken"].error and "plan.yaml" in plans["broken"].error


def test_a_single_observer_is_no_plan(tmp_path):
    spec = ring_plan(100.0, 100.0)
    spec.pop("fixed_observers")
    (tmp_path / "p").mkdir()
    (tmp_path / "p" / "plan.yaml").write_text(yaml.safe_dump(spec))
    assert "free_observers.count" in discover_plans(tmp_path)["p"].error


def test_plan_files_are_read_within_the_limits(tmp_path):
    big = tmp_path / "big"
    big.mkdir()
    text = yaml.safe_dump(ring_plan(100.0, 100.0))
    (big / "plan.yaml").write_text(text + "#" * 2000 + "\n")
    alias = tmp_path / "alias"
    alias.mkdir()
    (alias / "plan.yaml").write_text(
        "fixed_observers:\n  A: &a {lat: 42.0, lon: -71.0}\n  C: *a\n" + text
    )
    plans = discover_plans(tmp_path, max_bytes=1000)
    assert "over the limit" in plans["big"].error or "larger than" in plans["big"].error
    assert "anchors" in plans["alias"].error


@pytest.mark.parametrize("resolution_m", [1e-300, 1e-6])
def test_absurd_resolutions_fail_before_allocating(resolution_m):
    for region in (Region("ring", 10.0, 5000.0), plan_geometry(_box_spec()).region):
        with pytest.raises(SightlineError, match="resolution_m"):
            region.grid(resolution_m, 10**6)


def _box_spec() -> dict:
    spec = ring_plan(100.0, 100.0)
    d = 200.0 / M_PER_DEG_LAT
    spec["free_observers"]["region"] = {
        "box": {"south": LAT - d, "north": LAT + d, "west": LON + d, "east": LON + 2 * d}
    }
    return spec


def test_polygon_target_polygon_region_two_free():
    d = 60.0 / M_PER_DEG_LAT
    spec = ring_plan(100.0, 100.0, count=2)
    spec["target"] = {
        "polygon": {
            "type": "Polygon",
            "coordinates": [[[LON - d, LAT - d], [LON + d, LAT - d], [LON, LAT + d],
                             [LON - d, LAT - d]]],
        }
    }  # fmt: skip
    r = 6 * d
    spec["free_observers"]["region"] = {
        "polygon": {
            "type": "Polygon",
            "coordinates": [[[LON + r / 3, LAT - r], [LON + r, LAT - r], [LON + r, LAT + r],
                             [LON - r, LAT + r], [LON - r, LAT + r / 3], [LON + r / 3, LAT - r]]],
        }
    }  # fmt: skip
    geom = plan_geometry(spec)
    assert geom.target_kind == "polygon"
    pts = geom.target_points(9)
    assert points_in_polygon(pts[1:, :2] * 0.999, list(geom.target_rings)).all()
    res = search(geom, pts[:3], conditions(), 40.0, 10**6, 2, 2.0)
    assert res["free"].shape == (2, 3)
    assert geom.region.contains(res["free"][:, :2]).all()
    assert np.isfinite(res["score_m"])
