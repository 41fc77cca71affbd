"""target.geojson (sightline.field.geojson): RFC 7946 FeatureCollection of the estimate."""

from __future__ import annotations

import json

import numpy as np
import polars as pl
import pytest
import shapely
from shapely.geometry import Point, shape

from sightline.field import geojson as gj
from sightline.geodesy import geodetic_to_enu

TARGET = (42.4890544777778, -71.8867415611111, 612.5)


def _metrics(a=12.0, b=5.0, az=30.0):
    rows = []
    for method in ("2d", "ls3d"):
        for positions in ("gps", "surveyed"):
            rows.append(
                {
                    "set_id": "A+B",
                    "method": method,
                    "positions": positions,
                    "n_epochs": 141,
                    "est_lat_deg": TARGET[0] + 2e-5,
                    "est_lon_deg": TARGET[1] - 3e-5,
                    "est_alt_m": float("nan") if method == "2d" else 612.0,
                    "ellipse95_a_m": a,
                    "ellipse95_b_m": b,
                    "ellipse95_azimuth_deg": az,
                    "sigma_lat_m": 0.3,
                    "abs_error_m": float("nan"),
                }
            )
    return pl.DataFrame(rows)


def _observers():
    return pl.DataFrame(
        {
            "observer": ["A", "B"],
            "n_fixes": [20, 20],
            "mean_gps_lat_deg": [TARGET[0] - 2.7e-4, TARGET[0]],
            "mean_gps_lon_deg": [TARGET[1], TARGET[1] + 3.7e-4],
            "mean_azimuth_deg": [0.5, 269.0],
        }
    )


@pytest.mark.parametrize("truth", [TARGET, None])
def test_feature_collection_is_valid_rfc7946(truth):
    fc = gj.target_geojson("s1", _metrics(), _observers(), "A+B", truth)
    text = json.dumps(fc, allow_nan=False)  # no NaN: strict JSON
    fc = json.loads(text)
    assert fc["type"] == "FeatureCollection"
    roles = [f["properties"]["role"] for f in fc["features"]]
    assert roles.count("estimate") == 2 and roles.count("ellipse95") == 2  # GPS rows only
    assert roles.count("observer") == 2 and roles.count("line_of_sight") == 2
    assert roles.count("truth") == (1 if truth else 0)
    for f in fc["features"]:
        lon, lat = np.asarray(f["geometry"]["coordinates"], float).reshape(-1, 2)[0]
        assert -72 < lon < -71 and 42 < lat < 43  # [lon, lat] order
        assert shape(f["geometry"]).is_valid
    ests = [f for f in fc["features"] if f["properties"]["role"] == "estimate"]
    ells = [f for f in fc["features"] if f["properties"]["role"] == "ellipse95"]
    for e, p in zip(ests, ells, strict=True):
        assert e["properties"]["method"] == p["properties"]["method"]
        assert e["properties"]["status"] == "ok" and e["properties"]["n_epochs"] == 141
        assert e["properties"]["abs_error_m"] is None  # NaN -> null
        poly = shape(p["geometry"])
        ring = p["geometry"]["coordinates"][0]
        assert ring[0] == ring[-1] and len(ring) == gj.ELLIPSE_VERTICES + 1
        assert shapely.LinearRing(ring).is_ccw  # RFC 7946: counterclockwise exterior
        assert poly.contains(Point(e["geometry"]["coordinates"]))
    assert ests[0]["properties"]["est_alt_m"] is None  # 2-D: no altitude


def test_ellipse_ring_axes_in_metres():
    a, b, az = 40.0, 10.0, 90.0  # major axis east
    ring = np.asarray(gj.ellipse_ring(TARGET[0], TARGET[1], a, b, az))
    enu = geodetic_to_enu(ring[:, 1], ring[:, 0], 0.0, TARGET[0], TARGET[1], 0.0).reshape(-1, 3)
    assert np.abs(enu[:, 0]).max() == pytest.approx(a, rel=1e-4)
    assert np.abs(enu[:, 1]).max() == pytest.approx(b, rel=1e-3)


def test_lines_of_sight_point_along_the_mean_azimuth():
    fc = gj.target_geojson("s1", _metrics(), _observers(), "A+B", None)
    los = [f for f in fc["features"] if f["properties"]["role"] == "line_of_sight"]
    (lon0, lat0), (lon1, lat1) = los[0]["geometry"]["coordinates"]
    assert lat1 > lat0 and abs(lon1 - lon0) < 1e-5  # A looks north
    (lon0, lat0), (lon1, lat1) = los[1]["geometry"]["coordinates"]
    assert lon1 < lon0  # B looks west


def test_no_estimate_still_lists_observers():
    empty = _metrics().with_columns(pl.lit(float("nan")).alias("est_lat_deg"))
    fc = gj.target_geojson("s1", empty, _observers(), "A+B", None)
    roles = {f["properties"]["role"] for f in fc["features"]}
    assert roles == {"observer", "line_of_sight"}
    json.dumps(fc, allow_nan=False)
