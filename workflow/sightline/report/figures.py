"""Deterministic matplotlib figures (Agg canvas, no timestamps in the PNG).

Figures are built on ``matplotlib.figure.Figure`` directly, never through ``pyplot``'s global
state, so jobs that run in threads of one Snakemake process cannot interfere.
"""

from __future__ import annotations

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
