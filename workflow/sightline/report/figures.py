"""Deterministic matplotlib figures (Agg canvas, no timestamps in the PNG).

Figures are built on ``matplotlib.figure.Figure`` directly, never through ``pyplot``'s global
state, so jobs that run in threads of one Snakemake process cannot interfere.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from sightline.records import stamp

FIGURE_KEYWORDS = ("layout", "dpi", "facecolor")


def new_figure(
    width_in: float = 7.0, height_in: float = 5.0, **subplots_kw: Any
) -> tuple[Figure, Any]:
    """A new figure and its axes.

    ``Figure.subplots`` keywords (nrows, ncols, sharex, subplot_kw, ...) pass through;
    ``layout`` and ``dpi`` go to the ``Figure``.
    """
    fig_kw = {k: subplots_kw.pop(k) for k in FIGURE_KEYWORDS if k in subplots_kw}
    fig = Figure(figsize=(width_in, height_in), **fig_kw)
    FigureCanvasAgg(fig)
    return fig, fig.subplots(**subplots_kw)


def save_figure(fig: Figure, path: str | Path, dpi: int = 110) -> Path:
    """Save a PNG with fixed metadata (byte-identical for identical figures); in a job, with
    the job's provenance record in a text chunk (:func:`sightline.records.stamp`)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi, metadata={"Software": None}, bbox_inches="tight")
    return stamp(path)


#: Scale-bar lengths (m) the map chooses from (about a fifth of its width).
NICE_M = (1, 2, 5, 10, 20, 25, 50, 100, 200, 250, 500, 1000, 2000, 2500, 5000, 10000)


def nice_length(width_m: float) -> float:
    """The scale bar's length: the longest of ``NICE_M`` within a fifth of ``width_m``."""
    fits = [v for v in NICE_M if v <= width_m / 5]
    return float(fits[-1] if fits else NICE_M[0])


def map_axes(ax, xlim: Sequence[float], ylim: Sequence[float]) -> None:
    """Equal axes in metres with a north arrow (top left) and a metre scale (bottom left)."""
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    w, h = xlim[1] - xlim[0], ylim[1] - ylim[0]
    x0, y0 = xlim[0] + 0.06 * w, ylim[1] - 0.16 * h
    ax.annotate(
        "N",
        xy=(x0, y0 + 0.1 * h),
        xytext=(x0, y0),
        ha="center",
        va="top",
        fontsize=12,
        fontweight="bold",
        arrowprops={"arrowstyle": "-|>", "color": "black", "lw": 2},
        zorder=8,
    )
    bar = nice_length(w)
    bx, by = xlim[0] + 0.05 * w, ylim[0] + 0.05 * h
    ax.plot([bx, bx + bar], [by, by], color="black", lw=4, solid_capstyle="butt", zorder=8)
    ax.text(bx + bar / 2, by + 0.015 * h, f"{bar:g} m", ha="center", va="bottom", zorder=8)
