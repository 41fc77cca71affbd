"""sightline.geodesy: ENU <-> geodetic, ground distances, az/el <-> ENU, angle helpers."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from sightline import geodesy as g

# The report's field-test target (USGS marker on Wachusett Mountain), used as an ENU origin.
LAT0, LON0, ALT0 = 42.4890544777778, -71.8867415611111, 611.0


def test_enu_origin_and_up():
    np.testing.assert_allclose(g.geodetic_to_enu(LAT0, LON0, ALT0, LAT0, LON0, ALT0), 0, atol=1e-9)
    up = g.geodetic_to_enu(LAT0, LON0, ALT0 + 100.0, LAT0, LON0, ALT0)
    np.testing.assert_allclose(up, [0.0, 0.0, 100.0], atol=1e-6)


def test_enu_axes_point_east_and_north():
    east = g.geodetic_to_enu(LAT0, LON0 + 1e-4, ALT0, LAT0, LON0, ALT0)
    north = g.geodetic_to_enu(LAT0 + 1e-4, LON0, ALT0, LAT0, LON0, ALT0)
    assert east[0] > 8.0 and abs(east[1]) < 1e-3
    assert north[1] > 11.0 and abs(north[0]) < 1e-9


def test_enu_round_trip(rng):
    enu = rng.uniform([-5000, -5000, -200], [5000, 5000, 800], size=(200, 3))
    lla = g.enu_to_geodetic(enu, LAT0, LON0, ALT0)
    assert lla.shape == (200, 3)
    back = g.geodetic_to_enu(lla[:, 0], lla[:, 1], lla[:, 2], LAT0, LON0, ALT0)
    assert back.shape == (200, 3)
    np.testing.assert_allclose(back, enu, atol=1e-6)


def test_enu_horizontal_distance_matches_geodesic(rng):
    enu = np.column_stack([rng.uniform(-300, 300, 20), rng.uniform(-300, 300, 20), np.zeros(20)])
    # on the ellipsoid (alt 0): within 300 m the tangent plane and the ellipsoid differ by far
    # less than a millimetre (at a height h, horizontal ENU distances are (R + h) / R longer)
    lla = g.enu_to_geodetic(enu, LAT0, LON0, 0.0)
    s = g.geodesic_m(LAT0, LON0, lla[:, 0], lla[:, 1])
    np.testing.assert_allclose(np.hypot(enu[:, 0], enu[:, 1]), s, atol=1e-3)


def test_haversine_known_values():
    one_deg = g.EARTH_MEAN_RADIUS_M * np.pi / 180.0
    np.testing.assert_allclose(g.haversine_m(0.0, 0.0, 0.0, 1.0), one_deg, rtol=1e-12)
    np.testing.assert_allclose(g.haversine_m(0.0, 10.0, 1.0, 10.0), one_deg, rtol=1e-12)
    np.testing.assert_allclose(
        g.haversine_m(0.0, 0.0, 90.0, 0.0), g.EARTH_MEAN_RADIUS_M * np.pi / 2, rtol=1e-12
    )
    assert g.haversine_m(LAT0, LON0, LAT0, LON0) == 0.0
    np.testing.assert_allclose(
        g.haversine_m([0, 10], [0, 20], [1, 11], [1, 21]),
        g.haversine_m([1, 11], [1, 21], [0, 10], [0, 20]),
    )


def test_geodesic_known_values():
    # GeographicLib's documented example: Wellington (41.32S, 174.81E) to Salamanca
    # (40.96N, 5.50W) is 19959679.267 m on WGS-84.
    np.testing.assert_allclose(g.geodesic_m(-41.32, 174.81, 40.96, -5.50), 19959679.267, atol=1e-3)
    # WGS-84 quarter meridian (equator to pole): 10 001 965.729 m.
    np.testing.assert_allclose(g.geodesic_m(0.0, 0.0, 90.0, 0.0), 10001965.729, atol=1e-3)
    out = g.geodesic_m([0.0, 10.0], [0.0, 0.0], [[1.0, 1.0], [2.0, 2.0]], 0.0)
    assert out.shape == (2, 2)


def test_haversine_close_to_geodesic():
    # sphere vs ellipsoid: a few tenths of a percent, at continental and at field-test scale
    for lat2, lon2 in ((40.96, -5.50), (LAT0 + 2.7e-4, LON0 + 1.8e-4)):
        lat1, lon1 = (-41.32, 174.81) if lat2 == 40.96 else (LAT0, LON0)
        h, s = g.haversine_m(lat1, lon1, lat2, lon2), g.geodesic_m(lat1, lon1, lat2, lon2)
        assert abs(h - s) / s < 5e-3


def test_azel_known_vectors():
    np.testing.assert_allclose(g.azel_to_enu(0.0, 0.0), [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(g.azel_to_enu(90.0, 0.0), [1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(g.azel_to_enu(180.0, 0.0), [0, -1, 0], atol=1e-15)
    np.testing.assert_allclose(g.azel_to_enu(-90.0, 0.0), [-1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(g.azel_to_enu(123.0, 90.0), [0, 0, 1], atol=1e-15)
    h = np.sqrt(0.5)
    np.testing.assert_allclose(g.azel_to_enu(45.0, 0.0), [h, h, 0], atol=1e-15)
    c, s = np.cos(np.radians(20)), np.sin(np.radians(20))
    np.testing.assert_allclose(g.azel_to_enu(45.0, 20.0), [c * h, c * h, s], atol=1e-15)
    assert g.azel_to_enu(np.zeros((4, 5)), 0.0).shape == (4, 5, 3)


@given(
    st.floats(0.0, 359.999, allow_nan=False),
    st.floats(-89.0, 89.0, allow_nan=False),
)
def test_azel_round_trip(az, el):
    v = g.azel_to_enu(az, el)
    np.testing.assert_allclose(np.linalg.norm(v), 1.0, rtol=1e-14)
    az2, el2 = g.enu_to_azel(v)
    assert 0.0 <= az2 < 360.0
    assert abs(g.wrap_deg(az2 - az)) < 1e-9
    assert abs(el2 - el) < 1e-9


def test_enu_to_azel_ignores_length():
    az, el = g.enu_to_azel(np.array([[3.0, 0.0, 0.0], [0.0, -2.0, 2.0]]))
    np.testing.assert_allclose(az, [90.0, 180.0])
    np.testing.assert_allclose(el, [0.0, 45.0])


def test_wrap_deg():
    np.testing.assert_allclose(
        g.wrap_deg([0.0, 180.0, -180.0, 540.0, 190.0, -190.0, 359.0, 720.0]),
        [0.0, 180.0, 180.0, 180.0, -170.0, 170.0, -1.0, 0.0],
    )


def test_azimuth_to_theta_deg():
    # compass azimuth (clockwise from north) -> the report's 2-D theta (counter-clockwise from +x)
    np.testing.assert_allclose(g.azimuth_to_theta_deg([0.0, 90.0, 180.0, 45.0]), [90, 0, -90, 45])
    for az in (10.0, 135.0, 300.0):
        th = np.radians(g.azimuth_to_theta_deg(az))
        np.testing.assert_allclose([np.cos(th), np.sin(th)], g.azel_to_enu(az, 0.0)[:2], atol=1e-15)


def test_surveyed_position_enu():
    np.testing.assert_allclose(g.surveyed_position_enu(10.0, 0.0), [0.0, -10.0], atol=1e-12)
    np.testing.assert_allclose(g.surveyed_position_enu(10.0, 90.0), [-10.0, 0.0], atol=1e-12)
    # report Chapter 6, 90-degree test: A looks south (180) from 100 ft, B west (270) from 98 ft
    ft = 0.3048
    pos = g.surveyed_position_enu([100 * ft, 98 * ft], [180.0, 270.0])
    np.testing.assert_allclose(pos, [[0.0, 30.48], [29.8704, 0.0]], atol=1e-9)


@given(st.floats(0.5, 500.0), st.floats(-360.0, 360.0))
def test_surveyed_position_looks_at_target(distance, bearing):
    pos = g.surveyed_position_enu(distance, bearing)
    np.testing.assert_allclose(np.hypot(*pos), distance, rtol=1e-12)
    az, _ = g.enu_to_azel(np.array([-pos[0], -pos[1], 0.0]))  # observer -> target (origin)
    assert abs(g.wrap_deg(az - bearing)) < 1e-8


@pytest.mark.parametrize("shape", [(), (7,), (2, 3)])
def test_surveyed_position_shapes(shape):
    assert g.surveyed_position_enu(np.ones(shape), np.zeros(shape)).shape == shape + (2,)
