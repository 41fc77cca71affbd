"""Rows of Chapter 6: the field-test summary against the report's values (simulated sessions)."""

from __future__ import annotations

import numpy as np
import polars as pl

from sightline.report.paper_comparison.rows import Rows, wording

#: Measures of a field-summary row compared with the report: (ours, the report's column).
MEASURES = (
    ("sigma_lat_m", "paper_sigma_lat_m"),
    ("sigma_lon_m", "paper_sigma_lon_m"),
    ("abs_error_m", "paper_abs_error_m"),
)


def field_rows(r: Rows, fs: pl.DataFrame | None, rel: float) -> None:
    """Chapter 6: sigmas and absolute error per session and method (tolerance ``rel`` of it).

    Only rows naming a report value are compared; the sessions are simulated stand-ins for
    the report's (unpublished) recordings, which every row's note says.
    """
    if fs is None or fs.height == 0:
        return
    s = r.section("6 (simulated)", "field_summary", "field_tests/summary.csv")
    num = [c for pair in MEASURES for c in pair]
    fs = fs.with_columns([pl.col(c).cast(pl.Float64, strict=False) for c in num if c in fs.columns])
    for row in fs.iter_rows(named=True):
        for q, pcol in MEASURES:
            pv, v = row.get(pcol), row.get(q)
            if pv is None or v is None or not np.isfinite(pv) or not np.isfinite(v):
                continue
            s.number(
                "measure",
                pv,
                v,
                None,
                rel * abs(pv),
                session=row["session"],
                paper_ref=row.get("paper_ref"),
                method=row.get("method"),
                measure=wording(f"field_summary.measures.{q}"),
            )
