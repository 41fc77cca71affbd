"""Deterministic matplotlib figures (Agg backend, no timestamps in the PNG)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402


def new_figure(width_in: float = 7.0, height_in: float = 5.0, **subplots_kw) -> tuple[Figure, object]:
    """A new figure and its axes (``plt.subplots`` keywords pass through)."""
    return plt.subplots(figsize=(width_in, height_in), **subplots_kw)


def save_figure(fig: Figure, path: str | Path, dpi: int = 110) -> Path:
    """Save a PNG with fixed metadata (byte-identical for identical figures) and close it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi, metadata={"Software": None}, bbox_inches="tight")
    plt.close(fig)
    return path
