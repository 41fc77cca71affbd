"""The plan's map: the predicted 95 % error over the free region as colour with labelled
contours, the target (point or area), the fixed observers, the best placements, a north
arrow and a metre scale, on a local ENU grid in metres (east right, north up, equal scale)
about the target's centre.

:func:`sightline.report.figures.map_axes` draws the map's furniture (north arrow, metre
scale, equal axes); the field-test page's scene uses it too.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.colors import LogNorm
from matplotlib.patches import Circle, Polygon
from matplotlib.ticker import FuncFormatter

from sightline.field.figures import OBSERVER_COLOURS
from sightline.plans.plan import PlanResult
from sightline.report.figures import map_axes, new_figure, save_figure


def plan_figure(path: str | Path, result: PlanResult) -> Path:
    """Write the plan's map (PNG) and return its path."""
    g = result.geom
    fig, ax = new_figure(7.5, 6.8, layout="constrained")
    a = result.map_a
    finite = a[np.isfinite(a)]
    if finite.size:
        lo, hi = float(finite.min()), float(np.percentile(finite, 98))
        hi = max(hi, lo * 1.01)
        mesh = ax.pcolormesh(
            result.map_e,
            result.map_n,
            np.clip(a, lo, hi),
            norm=LogNorm(lo, hi),
            cmap="viridis_r",
            shading="nearest",
            zorder=1,
        )
        bar = fig.colorbar(mesh, ax=ax, shrink=0.8, label="predicted 95 % semi-major axis (m)")
        plain = FuncFormatter(lambda v, _: f"{v:g}")
        bar.ax.yaxis.set_major_formatter(plain)
        bar.ax.yaxis.set_minor_formatter(plain if hi / lo < 20 else FuncFormatter(lambda v, _: ""))
        levels = [v for v in result.levels_m if lo < v < hi]
        if levels:
            cs = ax.contour(
                result.map_e, result.map_n, a, levels=levels, colors="white", linewidths=0.9
            )
            ax.clabel(cs, fmt="%g m", fontsize=8, inline=True)
    region = g.region
    if region.kind == "ring":
        for r in {region.min_m, region.max_m}:
            ax.add_patch(Circle((0, 0), r, fill=False, ls="--", ec="black", lw=1, zorder=3))
    else:
        for ring in region.rings:
            ax.add_patch(Polygon(ring, closed=True, fill=False, ls="--", ec="black", lw=1))
    if g.target_kind == "point":
        ax.plot(0, 0, marker="*", ms=16, color="gold", mec="black", ls="none",
                label="target", zorder=6)  # fmt: skip
    else:
        for ring in g.target_rings:
            ax.add_patch(Polygon(ring, closed=True, fc="gold", alpha=0.5, ec="black", zorder=5))
        ax.plot([], [], marker="s", color="gold", ls="none", label="target area")
    for i, (name, p) in enumerate(sorted(g.fixed.items())):
        colour = OBSERVER_COLOURS[i % len(OBSERVER_COLOURS)]
        ax.plot(p[0], p[1], marker="^", ms=11, color=colour, mec="black", ls="none",
                label=f"{name} (fixed)", zorder=6)  # fmt: skip
        ax.plot([p[0], 0], [p[1], 0], color=colour, lw=0.8, ls=":", zorder=4)
    for p in result.placements:
        best = p["rank"] == 1
        for j, name in enumerate(g.free_names):
            q = p["free"][j]
            ax.plot(q[0], q[1], marker="o" if best else "o", ms=11 if best else 7,
                    color="white" if best else "lightgrey", mec="black", ls="none",
                    zorder=7)  # fmt: skip
            ax.annotate(f"{name}{'' if best else p['rank']}", (q[0], q[1]), xytext=(6, 6),
                        textcoords="offset points", fontsize=9, fontweight="bold",
                        zorder=7)  # fmt: skip
            if best:
                ax.plot([q[0], 0], [q[1], 0], color="black", lw=0.8, ls=":", zorder=4)
    ax.plot([], [], marker="o", ms=9, color="white", mec="black", ls="none",
            label="best placement")  # fmt: skip
    if len(result.placements) > 1:
        ax.plot([], [], marker="o", ms=6, color="lightgrey", mec="black", ls="none",
                label="next placements")  # fmt: skip
    best = result.placements[0]
    ax.set_title(
        f"Plan {result.name}: best 95 % ellipse {best['a_m']:.1f} x {best['b_m']:.1f} m, "
        f"crossing {best['angle_deg']:.0f} deg",
        fontsize=10,
    )
    map_axes(
        ax,
        (float(result.map_e[0]), float(result.map_e[-1])),
        (float(result.map_n[0]), float(result.map_n[-1])),
    )
    ax.legend(loc="lower right", fontsize=8, framealpha=0.85)
    return save_figure(fig, path)
