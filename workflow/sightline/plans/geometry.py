"""A plan's geometry in the local ENU frame of its target: target points, fixed observers and
the free region (a ring of ranges, a box or a polygon), with the grids the search samples.

The frame's origin is the target's centre (the point, the circle's centre, the polygon's
vertex mean) at its altitude (0 when none is given); east / north / up in metres.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sightline.errors import SightlineError
from sightline.geodesy import enu_to_geodetic, geodetic_to_enu

F64 = NDArray[np.float64]


def points_in_polygon(en: F64, rings: list[F64]) -> NDArray[np.bool_]:
    """Whether each point (..., 2) lies inside a polygon (exterior ring then holes, each
    (V, 2) closed or not): even-odd ray casting over every ring, vectorised over points."""
    pts = np.asarray(en, float)
    x, y = pts[..., 0], pts[..., 1]
    inside = np.zeros(pts.shape[:-1], bool)
    for ring in rings:
        r = np.asarray(ring, float)
        x1, y1 = r[:, 0], r[:, 1]
        x2, y2 = np.roll(x1, -1), np.roll(y1, -1)
        for a, b, c, d in zip(x1, y1, x2, y2, strict=True):
            crosses = (b > y) != (d > y)
            with np.errstate(divide="ignore", invalid="ignore"):
                xi = a + (y - b) * (c - a) / (d - b)
            inside ^= crosses & (x < xi)
    return inside


@dataclass(frozen=True)
class Region:
    """Where a free observer may stand, in ENU metres about the target's centre.

    ``kind`` ``ring`` (``min_m``, ``max_m`` ranges about the centre) or ``polygon``
    (``rings``: exterior then holes, (V, 2) each; a box is a four-cornered polygon).
    """

    kind: str
    min_m: float = 0.0
    max_m: float = 0.0
    rings: tuple[F64, ...] = ()

    def extent(self) -> tuple[float, float, float, float]:
        """(east min, east max, north min, north max), m."""
        if self.kind == "ring":
            return (-self.max_m, self.max_m, -self.max_m, self.max_m)
        ext = self.rings[0]
        return (ext[:, 0].min(), ext[:, 0].max(), ext[:, 1].min(), ext[:, 1].max())

    def contains(self, en: F64, tol_m: float = 0.0) -> NDArray[np.bool_]:
        """Whether points (..., 2) lie in the region (a ring's ranges widened by ``tol_m``)."""
        en = np.asarray(en, float)
        if self.kind == "ring":
            r = np.hypot(en[..., 0], en[..., 1])
            return (r >= self.min_m - tol_m) & (r <= self.max_m + tol_m)
        return points_in_polygon(en, list(self.rings))

    def grid(self, resolution_m: float, max_points: int) -> F64:
        """Candidate placements (N, 2) covering the region at ``resolution_m``: a polar grid
        for a ring (ranges every ``resolution_m``, arcs every ``resolution_m``), a square grid
        for a polygon. Raises naming ``resolution_m`` when more than ``max_points``."""
        if self.kind == "ring":
            with np.errstate(over="ignore"):
                rings = np.floor((self.max_m - self.min_m) / resolution_m) + 1
                arc = 2 * np.pi * self.max_m / resolution_m
                self._check(float(rings * max(arc, 8.0)), resolution_m, max_points)  # a bound
            n_r = max(1, int(rings))
            ranges = np.linspace(self.min_m, self.max_m, n_r) if n_r > 1 else [self.min_m]
            count = sum(max(8, int(np.ceil(2 * np.pi * r / resolution_m))) for r in ranges)
            self._check(count, resolution_m, max_points)
            return np.concatenate([_circle(r, resolution_m) for r in ranges])
        e0, e1, n0, n1 = self.extent()
        with np.errstate(over="ignore"):
            span_e = np.floor((e1 - e0) / resolution_m) + 1
            span_n = np.floor((n1 - n0) / resolution_m) + 1
            self._check(float(span_e * span_n), resolution_m, max_points)
        ne, nn = int(span_e), int(span_n)
        e = e0 + (e1 - e0 - (ne - 1) * resolution_m) / 2 + resolution_m * np.arange(ne)
        n = n0 + (n1 - n0 - (nn - 1) * resolution_m) / 2 + resolution_m * np.arange(nn)
        ee, nn_ = np.meshgrid(e, n)
        pts = np.column_stack([ee.ravel(), nn_.ravel()])
        return pts[self.contains(pts)]

    def near(self, centre: F64, resolution_m: float, steps: int = 10) -> F64:
        """Candidates (M, 2) about one cell ``centre`` (2,): the neighbouring cells of the
        grid sampled ``steps`` times finer, inside the region (along the ring for a ring)."""
        c = np.asarray(centre, float)
        fine = resolution_m / steps
        if self.kind == "ring":
            r0, th0 = np.hypot(*c), np.arctan2(c[1], c[0])
            r = np.clip(r0 + fine * np.arange(-steps, steps + 1), self.min_m, self.max_m)
            dth = fine / max(r0, fine) * np.arange(-steps, steps + 1)
            rr, tt = np.meshgrid(np.unique(r), th0 + dth)
            return np.column_stack([(rr * np.cos(tt)).ravel(), (rr * np.sin(tt)).ravel()])
        d = fine * np.arange(-steps, steps + 1)
        de, dn = np.meshgrid(d, d)
        pts = c + np.column_stack([de.ravel(), dn.ravel()])
        return pts[self.contains(pts)]

    @staticmethod
    def _check(count: float, resolution_m: float, max_points: int) -> None:
        if not count <= max_points:
            raise SightlineError(
                f"key 'free_observers.resolution_m': {resolution_m} m makes {count:.3g} candidate "
                f"placements, above planning.max_grid_points {max_points}; choose a coarser one"
            )


def _circle(r: float, resolution_m: float) -> F64:
    n = max(8, int(np.ceil(2 * np.pi * r / resolution_m)))
    th = 2 * np.pi * np.arange(n) / n
    return np.column_stack([r * np.sin(th), r * np.cos(th)])


@dataclass(frozen=True)
class PlanGeometry:
    """A plan in ENU metres about its target's centre ``origin`` (lat, lon, alt).

    ``target_kind`` point | circle | polygon; ``target_rings`` the area's outline (V, 2)
    (a circle's as a 72-gon); ``fixed`` {id: (3,)}; ``free_names``; ``region``.
    """

    origin: tuple[float, float, float]
    target_kind: str
    target_rings: tuple[F64, ...]
    radius_m: float
    fixed: dict[str, F64]
    free_names: tuple[str, ...]
    region: Region

    def to_enu(self, lat: Any, lon: Any, alt: Any = 0.0) -> F64:
        return geodetic_to_enu(lat, lon, alt, *self.origin)

    def to_geodetic(self, en: F64) -> F64:
        """(N, 2) or (N, 3) ENU -> (N, 3) lat, lon, alt."""
        en = np.atleast_2d(np.asarray(en, float))
        enu = en if en.shape[-1] == 3 else np.column_stack([en, np.zeros(len(en))])
        return enu_to_geodetic(enu, *self.origin).reshape(-1, 3)

    def target_points(self, count: int) -> F64:
        """``count`` target points (T, 3) spread over the target (the centre first): the
        centre alone for a point target."""
        if self.target_kind == "point" or count <= 1:
            return np.zeros((1, 3))
        e0, e1 = self.target_rings[0][:, 0].min(), self.target_rings[0][:, 0].max()
        n0, n1 = self.target_rings[0][:, 1].min(), self.target_rings[0][:, 1].max()
        side = int(np.ceil(np.sqrt(count * 1.5))) + 1
        ee, nn = np.meshgrid(np.linspace(e0, e1, side), np.linspace(n0, n1, side))
        pts = np.column_stack([ee.ravel(), nn.ravel()])
        pts = pts[points_in_polygon(pts, list(self.target_rings))]
        boundary = self.target_rings[0][:-1]
        pick = np.linspace(0, len(boundary), max(count // 2, 1), endpoint=False).astype(int)
        inner = pts[np.linspace(0, len(pts) - 1, max(count - len(pick) - 1, 0)).astype(int)]
        out = np.vstack([np.zeros((1, 2)), boundary[pick], inner])[:count]
        return np.column_stack([out, np.zeros(len(out))])


def plan_geometry(spec: Mapping[str, Any]) -> PlanGeometry:
    """The :class:`PlanGeometry` of a validated ``plan.yaml`` spec."""
    target = spec["target"]
    kind = next(iter(target))
    t = target[kind]
    if kind == "polygon":
        ext = np.asarray(t["coordinates"][0], float)[:-1]
        lat0, lon0, alt0 = float(ext[:, 1].mean()), float(ext[:, 0].mean()), 0.0
    else:
        lat0, lon0, alt0 = float(t["lat"]), float(t["lon"]), float(t.get("alt_m", 0.0))
    origin = (lat0, lon0, alt0)

    def en_ring(coords: Any) -> F64:
        c = np.asarray(coords, float)
        return geodetic_to_enu(c[:, 1], c[:, 0], 0.0, *origin)[:, :2]

    rings: tuple[F64, ...] = ()
    radius = 0.0
    if kind == "circle":
        radius = float(t["radius_m"])
        rings = (np.vstack([_circle(radius, 2 * np.pi * radius / 72), [[0.0, radius]]]),)
    elif kind == "polygon":
        rings = tuple(en_ring(r) for r in t["coordinates"])
    fixed = {
        o: geodetic_to_enu(p["lat"], p["lon"], p.get("alt_m", alt0), *origin).reshape(3)
        for o, p in sorted((spec.get("fixed_observers") or {}).items())
    }
    free = spec["free_observers"]
    names = free.get("names") or _free_names(list(fixed), free["count"])
    reg = free["region"]
    if "ring" in reg:
        region = Region(
            "ring", float(reg["ring"]["min_range_m"]), float(reg["ring"]["max_range_m"])
        )
    elif "box" in reg:
        b = reg["box"]
        corners = [
            [b["west"], b["south"]],
            [b["east"], b["south"]],
            [b["east"], b["north"]],
            [b["west"], b["north"]],
            [b["west"], b["south"]],
        ]
        region = Region("polygon", rings=(en_ring(corners),))
    else:
        region = Region("polygon", rings=tuple(en_ring(r) for r in reg["polygon"]["coordinates"]))
    return PlanGeometry(origin, kind, rings, radius, fixed, tuple(names), region)


def _free_names(fixed: list[str], count: int) -> list[str]:
    """B, C, ... (letters not taken by a fixed observer)."""
    out = []
    for c in "ABCDEFGHIJKLMNOPQRSTUVWXYZ":
        if c not in fixed:
            out.append(c)
        if len(out) == count:
            break
    return out
