"""The rows of the paper-comparison table and the helpers the section builders share.

:class:`Rows` appends finished rows (texts given); :class:`Section` is the view a section
builder writes through: it knows the section, the study (the key of its wording in
``report/prose.yaml``, ``paper_comparison.<study>.<row>``) and the source file, and picks each
row's ``quantity`` and ``note`` by key.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import polars as pl

from sightline.report.prose import prose

COLUMNS = {
    "section": pl.String,
    "quantity": pl.String,
    "paper_value": pl.Float64,
    "reproduced_value": pl.Float64,
    "ci95_low": pl.Float64,
    "ci95_high": pl.Float64,
    "tolerance": pl.Float64,
    "status": pl.String,
    "note": pl.String,
    "unit": pl.String,
    "source": pl.String,
}


def wording(key: str, **values: Any) -> Any:
    """Text under ``paper_comparison.<key>`` in ``report/prose.yaml``, filled in."""
    return prose("report", f"paper_comparison.{key}", **values)


@dataclass
class Rows:
    """The table's rows, in order; ``z`` is the normal quantile of the interval level."""

    z: float
    rows: list[dict[str, Any]]

    def _half(self, se: float | None) -> float | None:
        """Half-width ``z * se`` of the Monte Carlo interval (None without a finite SE)."""
        return self.z * float(se) if se is not None and np.isfinite(se) else None

    def _append(
        self,
        section: str,
        quantity: str,
        paper: float | None,
        value: float,
        half: float | None,
        tol: float | None,
        ok: bool,
        note: str,
        unit: str,
        source: str,
    ) -> None:
        self.rows.append(
            {
                "section": section,
                "quantity": quantity,
                "paper_value": paper,
                "reproduced_value": value,
                "ci95_low": None if half is None else value - half,
                "ci95_high": None if half is None else value + half,
                "tolerance": None if tol is None else float(tol),
                "status": "agrees" if ok else "differs",
                "note": note,
                "unit": unit,
                "source": source,
            }
        )

    def number(
        self,
        section: str,
        quantity: str,
        paper: float | None,
        value: float,
        se: float | None = None,
        tol: float = 0.0,
        note: str = "",
        unit: str = "m",
        source: str = "",
    ) -> None:
        """A numeric comparison: agrees when ``|paper - value| <= tol + z * se``."""
        value = float(value)
        half = self._half(se)
        ok = (
            paper is not None
            and np.isfinite(value)
            and abs(float(paper) - value) <= tol + (half or 0.0)
        )
        paper = None if paper is None else float(paper)
        self._append(section, quantity, paper, value, half, tol, ok, note, unit, source)

    def finding(
        self,
        section: str,
        quantity: str,
        value: float,
        ok: bool,
        tol: float | None,
        note: str,
        unit: str = "",
        source: str = "",
        paper: float | None = None,
        se: float | None = None,
    ) -> None:
        """A qualitative finding judged by an explicit criterion (stated in ``note``)."""
        value = float(value)
        self._append(
            section, quantity, paper, value, self._half(se), tol, bool(ok), note, unit, source
        )

    def section(self, section: str, study: str, source: str) -> Section:
        """The view through which one section's builder writes its rows."""
        return Section(self, section, study, source)


@dataclass
class Section:
    """Rows of one section of the report, worded from ``paper_comparison.<study>``."""

    rows: Rows
    section: str
    study: str
    source: str

    @property
    def z(self) -> float:
        """Normal quantile of the interval level (for tolerances of the form z * SE)."""
        return self.rows.z

    def _text(self, key: str, values: dict[str, Any]) -> tuple[str, str]:
        text = f"{self.study}.{key}"
        return wording(f"{text}.quantity", **values), wording(f"{text}.note", **values)

    def number(
        self, key: str, *row: Any, unit: str = "m", source: str | None = None, **values: Any
    ) -> None:
        """A numeric row worded by ``key`` (placeholders filled from ``values``).

        ``row`` is ``paper, value[, se[, tol]]`` as :meth:`Rows.number` takes them.
        """
        quantity, note = self._text(key, values)
        self.rows.number(
            self.section, quantity, *row, note=note, unit=unit, source=source or self.source
        )

    def finding(
        self,
        key: str,
        *row: Any,
        unit: str = "",
        source: str | None = None,
        paper: float | None = None,
        **values: Any,
    ) -> None:
        """A finding worded by ``key``; its note states the criterion ``ok`` stands for.

        ``row`` is ``value, ok, tol`` as :meth:`Rows.finding` takes them.
        """
        quantity, note = self._text(key, values)
        self.rows.finding(
            self.section,
            quantity,
            *row,
            note=note,
            unit=unit,
            source=source or self.source,
            paper=paper,
        )

    def linear(self, key: str, x: Any, y: Any, r2min: float) -> None:
        """Finding "grows linearly": the R^2 of a straight-line fit of ``y`` on ``x``."""
        v = r_squared(np.asarray(x), np.asarray(y))
        quantity = wording(f"{self.study}.{key}.quantity")
        note = wording("criteria.linear", r2min=r2min)
        self.rows.finding(self.section, quantity, v, v >= r2min, r2min, note, "", self.source)

    def near_zero(self, key: str, value: float) -> None:
        """Finding "stays constant (zero)": ``value`` below 1e-6 m."""
        v = float(value)
        quantity = wording(f"{self.study}.{key}.quantity")
        note = wording("criteria.near_zero")
        self.rows.finding(self.section, quantity, v, v < 1e-6, 1e-6, note, "m", self.source)


# --------------------------------------------------------------------------------------------
# helpers shared by the section builders
# --------------------------------------------------------------------------------------------


def crossing(x: np.ndarray, y: np.ndarray, level: float) -> float:
    """First x where y (sampled on increasing x) crosses ``level`` (linear interpolation)."""
    above = np.flatnonzero((y[:-1] - level) * (y[1:] - level) <= 0)
    if above.size == 0:
        return float("nan")
    i = above[0]
    if y[i + 1] == y[i]:
        return float(x[i])
    return float(x[i] + (level - y[i]) * (x[i + 1] - x[i]) / (y[i + 1] - y[i]))


def r_squared(x: np.ndarray, y: np.ndarray) -> float:
    """Coefficient of determination of a straight-line fit of ``y`` (N,) on ``x`` (N,)."""
    coef = np.polyfit(x, y, 1)
    res = y - np.polyval(coef, x)
    tot = np.sum((y - y.mean()) ** 2)
    return float(1 - np.sum(res**2) / tot) if tot > 0 else float("nan")


def optimum_angle_rows(s: Section, both: pl.DataFrame, by: str, paper: float, tol: float) -> None:
    """Rows "optimum angle" (smallest and largest over ``by``) of a ``both``-noise sweep.

    The optimum at one distance (or radius) ``by`` is the angle of the minimum mean radial
    error there; the rows compare the smallest and largest of these with the report's value.
    """
    arg = both.sort("mean_radial_m").group_by(by).agg(pl.col("angle_deg").first().alias("a"))
    for extreme, v in (("smallest", arg["a"].min()), ("largest", arg["a"].max())):
        s.number("optimum", paper, v, None, tol, unit="deg", extreme=extreme)


def independence_row(s: Section, df: pl.DataFrame, variant: str, tol: float) -> None:
    """Finding "error of ``variant`` independent of distance": the largest relative spread.

    The spread ``(max - min) / mean`` of the mean radial error over distances is taken per
    intersection angle, over angles of 30-150 deg; the finding holds when it is at most
    ``tol``. The distance column is whatever the frame groups by besides the angle.
    """
    spread = (
        df.filter(pl.col("variant") == variant)
        .group_by("angle_deg")
        .agg(
            (
                (pl.col("mean_radial_m").max() - pl.col("mean_radial_m").min())
                / pl.col("mean_radial_m").mean()
            ).alias("s")
        )
    )
    v = float(spread.filter(pl.col("angle_deg").is_between(30, 150))["s"].max())
    s.finding("independent", v, v <= tol, tol, unit="fraction")
