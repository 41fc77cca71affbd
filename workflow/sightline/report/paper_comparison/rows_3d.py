"""Rows of the 3-D sections: the zero-error check (4.3) and the Monte Carlo studies 5.2.1-5.2.3."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import polars as pl

from sightline.report.paper_comparison.rows import (
    Rows,
    Section,
    crossing,
    independence_row,
    optimum_angle_rows,
)
from sightline.settings.studies import PaperComparison


def zero_error_3d_rows(r: Rows, z3: pl.DataFrame | None, tol_m: float) -> None:
    """Section 4.3: per scenario, the distance (m) of the LS point to the report's point."""
    if z3 is None or not z3.height:
        return
    s = r.section("4.3", "zero_error_3d", "validation/zero_error_3d.csv")
    for row in z3.iter_rows(named=True):
        s.number(
            "point",
            0.0,
            float(row["diff_m"]),
            None,
            tol_m,
            scenario=row["scenario"],
            paper_x=row["paper_x_m"],
            paper_y=row["paper_y_m"],
            paper_z=row["paper_z_m"],
            x=row["x_m"],
            y=row["y_m"],
            z=row["z_m"],
        )


# --------------------------------------------------------------------------------------------
# 5.2.1 static scenarios
# --------------------------------------------------------------------------------------------


def mc3d_static_rows(r: Rows, df: pl.DataFrame, paper: Mapping, tol: PaperComparison) -> None:
    """Section 5.2.1: the per-axis RMS of each scenario, and how the scenarios compare."""
    s = r.section("5.2.1", "mc3d_static", "simulations/mc3d_static.csv")
    rel = tol.rms_rel_tolerance
    _rms_rows(s, df, paper["scenarios"], rel)
    _scenario_findings(s, {row["scenario"]: row for row in df.iter_rows(named=True)}, rel)


def _rms_rows(s: Section, df: pl.DataFrame, scenarios: Mapping, rel: float) -> None:
    """The report's RMS per scenario and axis against ours (tolerance ``rel`` of the value)."""
    for name, sc in scenarios.items():
        sel = df.filter(pl.col("scenario") == str(name))
        if not sel.height:
            continue
        row = sel.row(0, named=True)
        key = "rms_below_report" if str(name) in ("2", "3") else "rms"
        for i, c in enumerate("xyz"):
            pv = float(sc["rms"][i])
            s.number(
                key,
                pv,
                row[f"rms_{c}_m"],
                row[f"rms_{c}_se_m"],
                rel * pv,
                name=name,
                axis=c,
                ratio=row[f"rms_{c}_m"] / pv,
                pred=row[f"sigma_{c}_predicted_m"],
            )


def _scenario_findings(s: Section, by: Mapping[str, Mapping[str, Any]], rel: float) -> None:
    """Scenario 1 is isotropic, 4 is like 1, 2 spreads along y, 3 less so than 2."""
    if "1" in by:
        v = [by["1"][f"rms_{c}_m"] for c in "xyz"]
        q = max(v) / min(v)
        s.finding("similar_axes", q, q < 1.1, 1.1, unit="ratio")
    if "1" in by and "4" in by:
        q = max(abs(by["4"][f"rms_{c}_m"] / by["1"][f"rms_{c}_m"] - 1) for c in "xyz")
        s.finding("scenario_4_like_1", q, q < rel * 2, rel * 2, unit="fraction")
    if "2" in by and "3" in by:
        y2 = by["2"]["rms_y_m"] / max(by["2"]["rms_x_m"], by["2"]["rms_z_m"])
        s.finding("scenario_2_y", y2, y2 > 2.0, 2.0, unit="ratio")
        y3 = by["3"]["rms_y_m"] / by["2"]["rms_y_m"]
        s.finding("scenario_3_y", y3, y3 < 1.0, 1.0, unit="ratio")


# --------------------------------------------------------------------------------------------
# 5.2.2 noise-input sweeps
# --------------------------------------------------------------------------------------------


def mc3d_noise_sweep_rows(r: Rows, df: pl.DataFrame, tol: PaperComparison) -> None:
    """Section 5.2.2: which axis errors grow (linearly) with which input's noise."""
    s = r.section("5.2.2", "mc3d_noise_sweep", "simulations/mc3d_noise_sweep.csv")
    r2min = tol.linearity_r2_min
    xy, zz, yaw, pitch = (
        df.filter(pl.col("sweep") == name).sort("level")
        for name in ("xy_position_m", "z_position_m", "yaw_deg", "pitch_deg")
    )
    if xy.height:
        s.linear("xy_linear", xy["level"], xy["rms_x_m"], r2min)
        s.near_zero("xy_z_constant", float(xy["rms_z_m"].max()))
    if zz.height and xy.height:
        _z_sweep_rows(s, zz, xy, r2min)
    if yaw.height:
        s.linear("yaw_linear", yaw["level"], yaw["rms_x_m"], r2min)
        s.near_zero("yaw_z_constant", float(yaw["rms_z_m"].max()))
    if pitch.height:
        _pitch_sweep_rows(s, pitch, r2min, tol.exponent_tolerance)


def _z_sweep_rows(s: Section, zz: pl.DataFrame, xy: pl.DataFrame, r2min: float) -> None:
    """z noise: z grows linearly, more slowly than x under xy noise; x and y stay put."""
    sz = np.polyfit(zz["level"], zz["rms_z_m"], 1)[0]
    sxy = np.polyfit(xy["level"], xy["rms_x_m"], 1)[0]
    s.linear("z_linear", zz["level"], zz["rms_z_m"], r2min)
    s.finding("z_slope", sz / sxy, sz < sxy, 1.0, unit="ratio", z_slope=sz, xy_slope=sxy)
    s.near_zero("z_xy_constant", float(max(zz["rms_x_m"].max(), zz["rms_y_m"].max())))


def _pitch_sweep_rows(s: Section, pitch: pl.DataFrame, r2min: float, tol_exponent: float) -> None:
    """Pitch noise: z grows linearly; x and y more slowly, and (the report says) linearly."""
    s.linear("pitch_linear", pitch["level"], pitch["rms_z_m"], r2min)
    top = pitch.row(pitch.height - 1, named=True)
    q = top["rms_x_m"] / top["rms_z_m"]
    s.finding("pitch_slower", q, q < 1.0, 1.0, unit="ratio")
    sel = pitch.filter(pl.col("level") >= 4.0)
    expo = float(np.polyfit(np.log(sel["level"]), np.log(sel["rms_x_m"]), 1)[0])
    s.finding("pitch_exponent", expo, abs(expo - 1) <= tol_exponent, tol_exponent, unit="exponent")


# --------------------------------------------------------------------------------------------
# 5.2.3 moving observers
# --------------------------------------------------------------------------------------------


def mc3d_moving_rows(r: Rows, df: pl.DataFrame, paper: Mapping, tol: PaperComparison) -> None:
    """Section 5.2.3: optimum angle, location vs orientation error over the radii."""
    s = r.section("5.2.3", "mc3d_moving", "simulations/mc3d_moving.csv")
    f = paper["findings"]
    both = df.filter(pl.col("variant") == "both")
    optimum_angle_rows(s, both, "radius_m", f["optimum_angle_deg"], tol.angle_tolerance_deg)
    independence_row(s, df, "location_only", tol.independence_rel_tolerance)
    _orientation_dominance(
        s, df, both, f["orientation_dominates_beyond_m"], tol.distance_tolerance_m
    )
    _orientation_only_rows(s, df, both)


def _orientation_dominance(
    s: Section, df: pl.DataFrame, both: pl.DataFrame, paper_m: float, tol_m: float
) -> None:
    """Radius (90 deg) beyond which the location-only error is less than half the total."""
    loc = df.filter(pl.col("variant") == "location_only")
    r0 = float(loc["radius_m"].min())
    l90 = loc.filter((pl.col("radius_m") == r0) & (pl.col("angle_deg") == 90.0))["mean_radial_m"]
    b90 = both.filter(pl.col("angle_deg") == 90.0).sort("radius_m")
    if l90.len() and b90.height >= 2:
        x = crossing(
            b90["radius_m"].to_numpy(), float(l90[0]) / b90["mean_radial_m"].to_numpy(), 0.5
        )
        s.number("orientation_dominates", paper_m, x, None, tol_m)


def _orientation_only_rows(s: Section, df: pl.DataFrame, both: pl.DataFrame) -> None:
    """The orientation-only error grows with the radius and stays below the full error."""
    oo = df.filter((pl.col("variant") == "orientation_only") & (pl.col("angle_deg") == 90.0)).sort(
        "radius_m"
    )
    if oo.height >= 2:
        g = float(oo["mean_radial_m"][-1] / oo["mean_radial_m"][0])
        s.finding("orientation_grows", g, g > 1.0, 1.0, unit="ratio")
    j = both.join(
        df.filter(pl.col("variant") == "orientation_only"),
        on=["radius_m", "angle_deg"],
        suffix="_o",
    )
    v = float((j["mean_radial_m"] - j["mean_radial_m_o"]).min())
    s.finding("orientation_below", v, v > 0, 0.0, unit="m")
