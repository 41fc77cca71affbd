"""Rows of the 2-D sections: the zero-error check (4.2) and the Monte Carlo studies 5.1.1-5.1.4."""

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


def zero_error_2d_rows(r: Rows, z2: pl.DataFrame | None, paper: Mapping, tol_m: float) -> None:
    """Section 4.2: one finding per scenario, its intersection error (m) against ``tol_m``."""
    if z2 is None or not z2.height:
        return
    s = r.section("4.2", "zero_error_2d", "validation/zero_error_2d.csv")
    rep = float(paper["zero_error_2d"]["reported_max_error_m"])
    for row in z2.iter_rows(named=True):
        v = float(row["error_m"])
        s.finding(
            "error",
            v,
            v <= tol_m,
            tol_m,
            unit="m",
            paper=rep,
            scenario=row["scenario"],
            reported=rep,
        )


# --------------------------------------------------------------------------------------------
# 5.1.1 static scenario
# --------------------------------------------------------------------------------------------


def mc2d_static_rows(r: Rows, df: pl.DataFrame, paper: Mapping, tol: PaperComparison) -> None:
    """Section 5.1.1: the cloud's sigmas and centre, and the Gaussian / Rayleigh fits."""
    s = r.section("5.1.1", "mc2d_static", "simulations/mc2d_static.csv")
    st = df.filter(pl.col("variant") == "static").row(0, named=True)
    res = paper["result"]
    for key, label in (("sigma_x_m", "x"), ("sigma_y_m", "y"), ("sigma_m", "overall")):
        se = st[key.replace("_m", "_se_m")]
        pred = st[key.replace("_m", "_predicted_m")]
        s.number("sigma", res[key], st[key], se, 0.0, label=label, pred=pred)
    target = paper["target"]
    for i, c in enumerate("xy"):
        s.number(
            "centred",
            target[i],
            target[i] + st[f"mean_{c}_err_m"],
            st[f"mean_{c}_err_se_m"],
            tol.mean_offset_tolerance_m,
            axis=c,
        )
    ks = tol.ks_fit_max
    for c in "xy":
        v = st[f"ks_normal_{c}"]
        s.finding("gaussian", v, v <= ks, ks, axis=c, ks=ks)
    ks_by = {row["variant"]: row["ks_rayleigh"] for row in df.iter_rows(named=True)}
    v0, v1, v2 = ks_by["static"], ks_by["zero_orientation"], ks_by["zero_orientation_90deg"]
    s.finding("not_rayleigh", v0, v0 > ks, ks, ks=ks)
    s.finding("rayleigh_closer", v1, v1 < v0, None, v0=v0, v1=v1)
    s.finding("rayleigh_90deg", v2, v2 <= ks, ks, ks=ks)


# --------------------------------------------------------------------------------------------
# 5.1.2 varying distance
# --------------------------------------------------------------------------------------------


def mc2d_distance_rows(
    r: Rows, runs: pl.DataFrame, bias: pl.DataFrame, paper: Mapping, tol: PaperComparison
) -> None:
    """Section 5.1.2: the position-error bias, its share and the growth with distance."""
    s = r.section("5.1.2", "mc2d_distance", "simulations/mc2d_distance_bias.csv")
    f = paper["findings"]
    b0, b1 = (
        bias.filter(pl.col("sigma_heading_deg") == sigma).sort("distance_m") for sigma in (0.0, 1.0)
    )
    if b0.height:
        _bias_without_orientation(
            s, runs, b0, f["position_bias_no_orientation_error_m"], tol.bias_tolerance_m
        )
    if b1.height:
        _bias_at_1deg(s, runs, b1, f, tol.fraction_tolerance)
    _bias_by_heading_sigma(s, bias)
    _growth_with_distance(s, runs)


def _bias_without_orientation(
    s: Section, runs: pl.DataFrame, b0: pl.DataFrame, paper_m: float, tol_m: float
) -> None:
    """The bias without orientation error ('around 5 m') and its constancy over distance.

    ``b0`` holds the bias rows of heading sigma 0, by distance.
    """
    rms_bias = float(
        runs.filter(pl.col("run") == b0["run_full"][0])["rms_m"].mean()
        - runs.filter(pl.col("run") == b0["run_no_position"][0])["rms_m"].mean()
    )
    s.number(
        "bias_no_orientation",
        paper_m,
        b0["bias_m"].mean(),
        float(b0["bias_se_m"].mean()),
        tol_m,
        rms_bias=rms_bias,
    )
    spread = float(b0["bias_m"].max() - b0["bias_m"].min())
    s.finding("bias_constant", spread, spread <= tol_m, tol_m, unit="m")


def _bias_at_1deg(s: Section, runs: pl.DataFrame, b1: pl.DataFrame, f: Mapping, tol: float) -> None:
    """The bias at heading sigma 1 deg at both ends of the sweep, and its share at two points.

    ``b1`` holds the bias rows of heading sigma 1 deg, by distance; ``tol`` is the share's
    tolerance (a fraction).
    """
    first, last = b1.row(0, named=True), b1.row(b1.height - 1, named=True)
    start, end = f["position_bias_sigma_heading_1deg_m"]
    for row, pv, where in ((first, start, "start"), (last, end, "end")):
        se_rep = _independent_diff_se(runs, row)
        s.number(
            "bias_1deg",
            pv,
            row["bias_m"],
            row["bias_se_m"],
            s.z * se_rep,
            where=where,
            distance=row["distance_m"],
            se_rep=se_rep,
        )
    shares = f["position_share_of_total_sigma_heading_1deg"]
    for key, dist in (("at_100_m", 100.0), ("at_880_m", 880.0)):
        sel = b1.filter(pl.col("distance_m") == dist)
        if sel.height:
            row = sel.row(0, named=True)
            s.number(
                "share_1deg",
                shares[key],
                row["share"],
                row["share_se"],
                tol,
                unit="fraction",
                distance=dist,
            )


def _independent_diff_se(runs: pl.DataFrame, bias_row: Mapping[str, Any]) -> float:
    """SE of a difference of two independent runs' mean radial errors (the report's bias)."""
    se = []
    for run in (bias_row["run_full"], bias_row["run_no_position"]):
        sel = runs.filter((pl.col("run") == run) & (pl.col("distance_m") == bias_row["distance_m"]))
        se.append(float(sel["mean_radial_se_m"][0]) if sel.height else float("nan"))
    return float(np.hypot(*se))


def _bias_by_heading_sigma(s: Section, bias: pl.DataFrame) -> None:
    """The bias falls with the heading sigma; the shares' differences shrink with distance."""
    pos = bias.filter(pl.col("sigma_heading_deg") > 0)
    if not pos.height:
        return
    wide = pos.pivot(on="sigma_heading_deg", index="distance_m", values="bias_m").sort("distance_m")
    cols = sorted([c for c in wide.columns if c != "distance_m"], key=float)
    m = wide.select(cols).to_numpy()
    frac = float(np.mean(np.all(np.diff(m, axis=1) < 0, axis=1)))
    s.finding("bias_ordering", frac, frac >= 0.9, 0.9, unit="fraction")
    sh = (
        pos.pivot(on="sigma_heading_deg", index="distance_m", values="share")
        .sort("distance_m")
        .select(cols)
        .to_numpy()
    )
    ratio = float((sh[-1].max() - sh[-1].min()) / (sh[0].max() - sh[0].min()))
    s.finding("share_converges", ratio, ratio < 1.0, 1.0, unit="ratio")


def _growth_with_distance(s: Section, runs: pl.DataFrame) -> None:
    """With orientation error the mean radial error grows with distance (every run)."""
    grow = (
        runs.filter(pl.col("sigma_heading_deg") > 0)
        .sort("distance_m")
        .group_by("run")
        .agg((pl.col("mean_radial_m").last() / pl.col("mean_radial_m").first()).alias("g"))
    )
    if grow.height:
        g = float(grow["g"].min())
        s.finding("grows", g, g > 1.0, 1.0, unit="ratio", source="simulations/mc2d_distance.csv")


# --------------------------------------------------------------------------------------------
# 5.1.3 distance x angle sweep
# --------------------------------------------------------------------------------------------


def angle_sweep_2d_rows(r: Rows, sw: pl.DataFrame, paper: Mapping, tol: PaperComparison) -> None:
    """Section 5.1.3: optimum angle, cost of other angles, error components, curve shapes."""
    s = r.section("5.1.3", "angle_sweep_2d", "simulations/angle_sweep_2d.csv")
    f = paper["findings"]
    both = sw.filter(pl.col("variant") == "both")
    optimum_angle_rows(s, both, "distance_m", f["optimum_angle_deg"], tol.angle_tolerance_deg)
    _increase_over_90(s, both, f, tol.fraction_tolerance)
    independence_row(s, sw, "position_only", tol.independence_rel_tolerance)
    _crossings_at_90(s, sw, both, f, tol.distance_tolerance_m)
    _acute_spike(s, sw)
    _u_shape(s, both)


def _increase_over_90(s: Section, both: pl.DataFrame, f: Mapping, tol_fraction: float) -> None:
    """Relative increase of the mean radial error at 75/105 and 60/120 deg over 90 deg."""
    base = both.filter(pl.col("angle_deg") == 90.0).select(
        "distance_m", pl.col("mean_radial_m").alias("m90")
    )
    for (low, high), key in (
        ((75.0, 105.0), "increase_at_75_and_105_deg"),
        ((60.0, 120.0), "increase_at_60_and_120_deg"),
    ):
        inc = (
            both.filter(pl.col("angle_deg").is_in([low, high]))
            .join(base, on="distance_m")
            .with_columns((pl.col("mean_radial_m") / pl.col("m90") - 1).alias("inc"))
        )
        if inc.height == 0:
            continue
        lo_p, hi_p = f[key]
        for row, pv, v in (
            ("increase_lowest", lo_p, inc["inc"].min()),
            ("increase_highest", hi_p, inc["inc"].max()),
        ):
            s.number(row, pv, v, None, tol_fraction, unit="fraction", low=low, high=high)


def _crossings_at_90(
    s: Section, sw: pl.DataFrame, both: pl.DataFrame, f: Mapping, tol_m: float
) -> None:
    """Distances (90 deg) where the total doubles and where orientation equals position."""
    po = sw.filter(pl.col("variant") == "position_only")
    d0 = float(po["distance_m"].min())
    p90 = po.filter((pl.col("angle_deg") == 90.0) & (pl.col("distance_m") == d0))["mean_radial_m"]
    if not p90.len():
        return
    p90v = float(p90[0])
    b90 = both.filter(pl.col("angle_deg") == 90.0).sort("distance_m")
    o90 = sw.filter((pl.col("variant") == "orientation_only") & (pl.col("angle_deg") == 90.0)).sort(
        "distance_m"
    )
    x2 = crossing(b90["distance_m"].to_numpy(), b90["mean_radial_m"].to_numpy() / p90v, 2.0)
    s.number("total_doubles", f["total_is_double_position_only_at_m"], x2, None, tol_m)
    x1 = crossing(o90["distance_m"].to_numpy(), o90["mean_radial_m"].to_numpy() / p90v, 1.0)
    s.number(
        "orientation_equals_position",
        f["orientation_equals_position_contribution_at_m"],
        x1,
        None,
        tol_m,
    )


def _acute_spike(s: Section, sw: pl.DataFrame) -> None:
    """At the most acute angle the orientation-only error spikes at the smallest distance."""
    oo = sw.filter(
        (pl.col("variant") == "orientation_only")
        & (pl.col("angle_deg") == float(sw["angle_deg"].min()))
    ).sort("distance_m")
    if oo.height >= 2:
        ratio = float(oo["mean_radial_m"][0] / oo["mean_radial_m"][1])
        s.finding(
            "acute_spike",
            ratio,
            ratio > 1.0,
            1.0,
            unit="ratio",
            nearest=oo["distance_m"][0],
            next=oo["distance_m"][1],
            angle=oo["angle_deg"][0],
        )


def _u_shape(s: Section, both: pl.DataFrame) -> None:
    """The error against the angle is U-shaped: both extremes exceed the minimum."""
    u = both.group_by("distance_m").agg(
        (
            pl.min_horizontal(pl.col("mean_radial_m").first(), pl.col("mean_radial_m").last())
            / pl.col("mean_radial_m").min()
        ).alias("u")
    )
    uv = float(u["u"].min())
    s.finding("u_shape", uv, uv > 1.0, 1.0, unit="ratio")


# --------------------------------------------------------------------------------------------
# 5.1.4 covariance mapping
# --------------------------------------------------------------------------------------------


def covariance_mapping_rows(
    r: Rows, cm: pl.DataFrame, paper: Mapping, tol: PaperComparison
) -> None:
    """Section 5.1.4: Monte Carlo minus first-order sigma over the distances the report quotes."""
    s = r.section("5.1.4", "covariance_mapping", "simulations/covariance_mapping.csv")
    inr = cm.filter(pl.col("in_paper_range"))
    lo_p, hi_p = paper["reported_difference_actual_minus_expected_m"]
    a = inr["diff_m"].to_numpy()
    small, large = a[np.argmin(np.abs(a))], a[np.argmax(np.abs(a))]
    t_m = tol.covariance_diff_tolerance_m
    s.number("smallest", lo_p, small, None, t_m)
    s.number("largest", hi_p, large, None, t_m)
    rel = float(np.max(np.abs(inr["rel_diff"].to_numpy())))
    t = tol.covariance_rel_tolerance
    s.finding("first_order_accurate", rel, rel <= t, t, unit="fraction")
    ang = float(inr.sort(pl.col("diff_m").abs(), descending=True)["angle_deg"][0])
    s.finding("obtuse", ang, ang >= 120.0, 120.0, unit="deg")
