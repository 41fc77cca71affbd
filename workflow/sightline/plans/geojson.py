"""``plan.geojson`` of a plan (RFC 7946): WGS-84, ``[longitude, latitude]`` positions.

Each feature's ``properties.role`` says what it is:

* ``contour``: a MultiPolygon per contour level, the places where the predicted 95 %
  semi-major axis is at most ``error95_max_m`` (exteriors counterclockwise, holes clockwise);
* ``free_region``: where the free observers may stand (a Polygon; a ring of ranges as a
  Polygon with its inner hole, or a LineString circle when it has no width);
* ``target``: the target point (Point) or area (Polygon);
* ``fixed_observer``: a Point per fixed observer;
* ``placement``: a Point per free observer of each recommended placement (``rank`` 1 the
  best), with the predicted ellipse of the estimate and the crossing angle;
* ``predicted_ellipse95``: that ellipse as a Polygon about the target's centre, per rank.
"""

from __future__ import annotations

from typing import Any

import contourpy
import numpy as np
from numpy.typing import NDArray

from sightline.field.geojson import ellipse_ring, feature
from sightline.plans.plan import PlanResult

F64 = NDArray[np.float64]
COORD_DIGITS = 9
#: Vertices of a ring of ranges drawn as a circle.
CIRCLE_VERTICES = 144


def signed_area(ring: F64) -> float:
    """Shoelace area (m^2) of a ring (V, 2), positive counterclockwise."""
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _oriented(ring: F64, ccw: bool) -> F64:
    r = np.asarray(ring, float)
    if not np.allclose(r[0], r[-1]):
        r = np.vstack([r, r[:1]])
    return r if (signed_area(r) > 0) == ccw else r[::-1]


def level_polygons(e: F64, n: F64, a: F64, level: float) -> list[list[F64]]:
    """The polygons (each [exterior, holes...] in ENU (V, 2)) where ``a`` (ny, nx) on the
    grid ``e`` (nx,), ``n`` (ny,) is at most ``level`` (NaN cells left out)."""
    z = np.ma.masked_invalid(a)
    gen = contourpy.contour_generator(e, n, z, fill_type=contourpy.FillType.OuterOffset)
    points, offsets = gen.filled(-np.inf, level)
    out = []
    for pts, offs in zip(points, offsets, strict=True):
        rings = [pts[offs[i] : offs[i + 1]] for i in range(len(offs) - 1)]
        rings = [r for r in rings if len(r) >= 3 and abs(signed_area(r)) > 0]
        if rings:
            out.append([_oriented(rings[0], True), *(_oriented(r, False) for r in rings[1:])])
    return out


def plan_geojson(result: PlanResult) -> dict[str, Any]:
    """The plan's FeatureCollection (see the module doc)."""
    g = result.geom
    lat0, lon0, _ = g.origin

    def pos(en: F64) -> list[list[float]]:
        geo = g.to_geodetic(en)
        return [[round(float(p[1]), COORD_DIGITS), round(float(p[0]), COORD_DIGITS)] for p in geo]

    def polygon(rings: list[F64]) -> list[list[list[float]]]:
        return [pos(r) for r in rings]

    features = []
    finite = result.map_a[np.isfinite(result.map_a)]
    if finite.size:
        for level in result.levels_m:
            if not finite.min() < level:
                continue
            polys = level_polygons(result.map_e, result.map_n, result.map_a, level)
            if polys:
                features.append(
                    feature(
                        {"type": "MultiPolygon", "coordinates": [polygon(p) for p in polys]},
                        {"role": "contour", "error95_max_m": level},
                    )
                )
    region = g.region
    if region.kind == "ring":
        th = np.linspace(0, 2 * np.pi, CIRCLE_VERTICES, endpoint=False)

        def circle(r: float) -> F64:
            return np.column_stack([r * np.sin(th), r * np.cos(th)])

        if region.max_m > region.min_m:
            rings = [_oriented(circle(region.max_m), True), _oriented(circle(region.min_m), False)]
            geometry = {"type": "Polygon", "coordinates": polygon(rings)}
        else:
            line = circle(region.max_m)
            geometry = {"type": "LineString", "coordinates": pos(np.vstack([line, line[:1]]))}
        props = {"role": "free_region", "min_range_m": region.min_m, "max_range_m": region.max_m}
        features.append(feature(geometry, props))
    else:
        rings = [_oriented(region.rings[0], True), *(_oriented(r, False) for r in region.rings[1:])]
        features.append(
            feature({"type": "Polygon", "coordinates": polygon(rings)}, {"role": "free_region"})
        )
    if g.target_kind == "point":
        geometry = {
            "type": "Point",
            "coordinates": [round(lon0, COORD_DIGITS), round(lat0, COORD_DIGITS)],
        }
    else:
        rings = [
            _oriented(g.target_rings[0], True),
            *(_oriented(r, False) for r in g.target_rings[1:]),
        ]
        geometry = {"type": "Polygon", "coordinates": polygon(rings)}
    features.append(feature(geometry, {"role": "target", "kind": g.target_kind}))
    for name, p in sorted(g.fixed.items()):
        features.append(
            feature(
                {"type": "Point", "coordinates": pos(p[None, :2])[0]},
                {"role": "fixed_observer", "observer": name},
            )  # fmt: skip
        )
    for p in result.placements:
        ellipse = {
            "ellipse95_a_m": p["a_m"],
            "ellipse95_b_m": p["b_m"],
            "ellipse95_azimuth_deg": p["azimuth_deg"],
            "crossing_angle_deg": p["angle_deg"],
            "area_worst_a_m": p["area_worst_a_m"],
            "area_median_a_m": p["area_median_a_m"],
        }
        for j, name in enumerate(g.free_names):
            features.append(
                feature(
                    {"type": "Point", "coordinates": pos(p["free"][j : j + 1, :2])[0]},
                    {"role": "placement", "rank": p["rank"], "observer": name, **ellipse},
                )
            )
        if all(np.isfinite([p["a_m"], p["b_m"], p["azimuth_deg"]])):
            ring = ellipse_ring(lat0, lon0, p["a_m"], p["b_m"], p["azimuth_deg"])
            features.append(
                feature(
                    {"type": "Polygon", "coordinates": [ring]},
                    {"role": "predicted_ellipse95", "rank": p["rank"], **ellipse},
                )
            )
    return {"type": "FeatureCollection", "name": result.name, "features": features}
