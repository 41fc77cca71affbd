"""The paper-comparison table: one row per number or finding of the reference report.

Columns: ``section, quantity, paper_value, reproduced_value, ci95_low, ci95_high, tolerance,
status (agrees | differs), note, unit, source``. A reproduced Monte Carlo value carries its
interval ``value +- z * se``. A numeric row agrees when the report's value lies within the
interval widened by the tolerance (``|paper - value| <= tolerance + z * se``); a finding (a
qualitative claim, ``paper_value`` empty) agrees when the stated criterion (in ``note``) holds.

:func:`build_comparison` is pure: it takes the study frames (any may be missing; its rows are
then left out), the report's values (``data/paper_values.yaml``) and the tolerances.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import polars as pl

from sightline.studies.common import z_of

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


@dataclass
class _Rows:
    z: float
    rows: list[dict[str, Any]]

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
        """A numeric comparison with an optional Monte Carlo interval."""
        value = float(value)
        half = self.z * float(se) if se is not None and np.isfinite(se) else None
        ok = (
            paper is not None
            and np.isfinite(value)
            and abs(float(paper) - value) <= tol + (half or 0.0)
        )
        self.rows.append(
            {
                "section": section,
                "quantity": quantity,
                "paper_value": None if paper is None else float(paper),
                "reproduced_value": value,
                "ci95_low": None if half is None else value - half,
                "ci95_high": None if half is None else value + half,
                "tolerance": float(tol),
                "status": "agrees" if ok else "differs",
                "note": note,
                "unit": unit,
                "source": source,
            }
        )

    def linear(
        self, section: str, quantity: str, x: Any, y: Any, r2min: float, source: str
    ) -> None:
        """Finding "grows linearly": the R^2 of a straight-line fit of ``y`` on ``x``."""
        v = _r2(np.asarray(x), np.asarray(y))
        self.finding(
            section, quantity, v, v >= r2min, r2min, f"criterion: R^2 >= {r2min}", source=source
        )

    def near_zero(self, section: str, quantity: str, value: float, source: str) -> None:
        """Finding "stays constant (zero)": ``value`` below 1e-6 m."""
        v = float(value)
        self.finding(section, quantity, v, v < 1e-6, 1e-6, "criterion: ~0", unit="m", source=source)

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
        half = self.z * float(se) if se is not None and np.isfinite(se) else None
        self.rows.append(
            {
                "section": section,
                "quantity": quantity,
                "paper_value": paper,
                "reproduced_value": float(value),
                "ci95_low": None if half is None else float(value) - half,
                "ci95_high": None if half is None else float(value) + half,
                "tolerance": None if tol is None else float(tol),
                "status": "agrees" if bool(ok) else "differs",
                "note": note,
                "unit": unit,
                "source": source,
            }
        )


def _crossing(x: np.ndarray, y: np.ndarray, level: float) -> float:
    """First x where y (sampled on increasing x) crosses ``level`` (linear interpolation)."""
    above = np.flatnonzero((y[:-1] - level) * (y[1:] - level) <= 0)
    if above.size == 0:
        return float("nan")
    i = above[0]
    if y[i + 1] == y[i]:
        return float(x[i])
    return float(x[i] + (level - y[i]) * (x[i + 1] - x[i]) / (y[i + 1] - y[i]))


def _r2(x: np.ndarray, y: np.ndarray) -> float:
    coef = np.polyfit(x, y, 1)
    res = y - np.polyval(coef, x)
    tot = np.sum((y - y.mean()) ** 2)
    return float(1 - np.sum(res**2) / tot) if tot > 0 else float("nan")


# --------------------------------------------------------------------------------------------
# per-section row builders
# --------------------------------------------------------------------------------------------


def _max_distance_spread(df: pl.DataFrame, variant: str) -> float:
    """Largest relative spread (max - min) / mean of the mean radial error over distances.

    Taken per intersection angle for one noise ``variant``, over angles of 30-150 deg: how far
    an error component is from being independent of distance.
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
    return float(spread.filter(pl.col("angle_deg").is_between(30, 150))["s"].max())


def _rows_511(r: _Rows, df: pl.DataFrame, paper: Mapping, tol: Mapping) -> None:
    sec, src = "5.1.1", "simulations/mc2d_static.csv"
    st = df.filter(pl.col("variant") == "static").row(0, named=True)
    res = paper["result"]
    for key, label in (("sigma_x_m", "x"), ("sigma_y_m", "y"), ("sigma_m", "overall")):
        se = st[key.replace("_m", "_se_m")]
        pred = st[key.replace("_m", "_predicted_m")]
        r.number(
            sec,
            f"standard deviation of the intersection cloud, {label}",
            res[key],
            st[key],
            se,
            0.0,
            f"agrees when the report's value lies in the Monte Carlo 95% interval; first-order "
            f"prediction {pred:.4f} m",
            source=src,
        )
    target = paper["target"]
    for i, c in enumerate("xy"):
        r.number(
            sec,
            f"intersection cloud centred on the truth ({c} mean)",
            target[i],
            target[i] + st[f"mean_{c}_err_m"],
            st[f"mean_{c}_err_se_m"],
            tol["mean_offset_tolerance_m"],
            "the report: 'both distributions were centred on the truth value'",
            source=src,
        )
    ks = tol["ks_fit_max"]
    for c in "xy":
        v = st[f"ks_normal_{c}"]
        r.finding(
            sec,
            f"{c} of the cloud is Gaussian (KS distance to the fitted normal)",
            v,
            v <= ks,
            ks,
            f"criterion: KS distance <= {ks}",
            source=src,
        )
    ks_by = {row["variant"]: row["ks_rayleigh"] for row in df.iter_rows(named=True)}
    v0, v1, v2 = ks_by["static"], ks_by["zero_orientation"], ks_by["zero_orientation_90deg"]
    r.finding(
        sec,
        "radial error of the static scenario does not follow a Rayleigh distribution (Fig. 5-7)",
        v0,
        v0 > ks,
        ks,
        f"criterion: KS distance to the Rayleigh fit > {ks}",
        source=src,
    )
    r.finding(
        sec,
        "Rayleigh fit closer without orientation error (Fig. 5-8)",
        v1,
        v1 < v0,
        None,
        f"criterion: KS distance {v1:.4f} below the static scenario's {v0:.4f}",
        source=src,
    )
    r.finding(
        sec,
        "Rayleigh fits at 90 deg without orientation error (Fig. 5-9)",
        v2,
        v2 <= ks,
        ks,
        f"criterion: KS distance <= {ks}",
        source=src,
    )


def _rows_512(
    r: _Rows, runs: pl.DataFrame, bias: pl.DataFrame, paper: Mapping, tol: Mapping
) -> None:
    sec, src = "5.1.2", "simulations/mc2d_distance_bias.csv"
    f = paper["findings"]
    b0 = bias.filter(pl.col("sigma_heading_deg") == 0.0).sort("distance_m")
    if b0.height:
        rms_bias = float(
            runs.filter(pl.col("run") == b0["run_full"][0])["rms_m"].mean()
            - runs.filter(pl.col("run") == b0["run_no_position"][0])["rms_m"].mean()
        )
        r.number(
            sec,
            "position-error bias without orientation error ('around 5 m'), mean over distances",
            f["position_bias_no_orientation_error_m"],
            b0["bias_m"].mean(),
            float(b0["bias_se_m"].mean()),
            tol["bias_tolerance_m"],
            "bias of the mean radial error (Eq. 5-1); measured on the RMS radial error "
            f"instead it is {rms_bias:.3f} m",
            source=src,
        )
        spread = float(b0["bias_m"].max() - b0["bias_m"].min())
        r.finding(
            sec,
            "position-error bias without orientation error constant over distance (max - min)",
            spread,
            spread <= tol["bias_tolerance_m"],
            tol["bias_tolerance_m"],
            "criterion: spread <= tolerance",
            unit="m",
            source=src,
        )
    b1 = bias.filter(pl.col("sigma_heading_deg") == 1.0).sort("distance_m")
    if b1.height:
        first, last = b1.row(0, named=True), b1.row(b1.height - 1, named=True)
        start, end = f["position_bias_sigma_heading_1deg_m"]
        for row, pv, where in ((first, start, "start"), (last, end, "end")):
            se_rep = _independent_diff_se(runs, row)
            r.number(
                sec,
                f"position-error bias, heading sigma 1 deg, at the {where} of the sweep "
                f"({row['distance_m']:g} m)",
                pv,
                row["bias_m"],
                row["bias_se_m"],
                r.z * se_rep,
                "our value: paired difference of mean radial errors (common random numbers); "
                "the report's "
                f"is a difference of two independent runs, whose Monte Carlo SE ({se_rep:.3f} "
                "m) sets the "
                "tolerance (z * SE)",
                source=src,
            )
        shares = f["position_share_of_total_sigma_heading_1deg"]
        for key, dist in (("at_100_m", 100.0), ("at_880_m", 880.0)):
            sel = b1.filter(pl.col("distance_m") == dist)
            if sel.height:
                row = sel.row(0, named=True)
                r.number(
                    sec,
                    "position-error share of the mean radial error, heading sigma 1 deg, at "
                    f"{dist:g} m",
                    shares[key],
                    row["share"],
                    row["share_se"],
                    tol["fraction_tolerance"],
                    "",
                    unit="fraction",
                    source=src,
                )
    pos = bias.filter(pl.col("sigma_heading_deg") > 0)
    if pos.height:
        wide = pos.pivot(on="sigma_heading_deg", index="distance_m", values="bias_m").sort(
            "distance_m"
        )
        cols = sorted([c for c in wide.columns if c != "distance_m"], key=float)
        m = wide.select(cols).to_numpy()
        frac = float(np.mean(np.all(np.diff(m, axis=1) < 0, axis=1)))
        r.finding(
            sec,
            "the larger the heading sigma, the smaller the position-error bias (share of "
            "distances where it holds)",
            frac,
            frac >= 0.9,
            0.9,
            "criterion: ordering holds at >= 90% of the distances",
            unit="fraction",
            source=src,
        )
        sh = (
            pos.pivot(on="sigma_heading_deg", index="distance_m", values="share")
            .sort("distance_m")
            .select(cols)
            .to_numpy()
        )
        ratio = float((sh[-1].max() - sh[-1].min()) / (sh[0].max() - sh[0].min()))
        r.finding(
            sec,
            "differences of the bias share between heading sigmas shrink with distance (spread "
            "at the end / start)",
            ratio,
            ratio < 1.0,
            1.0,
            "criterion: ratio < 1",
            unit="ratio",
            source=src,
        )
    grow = (
        runs.filter(pl.col("sigma_heading_deg") > 0)
        .sort("distance_m")
        .group_by("run")
        .agg((pl.col("mean_radial_m").last() / pl.col("mean_radial_m").first()).alias("g"))
    )
    if grow.height:
        g = float(grow["g"].min())
        r.finding(
            sec,
            "mean radial error grows with distance when there is orientation error (min over "
            "runs of end / start)",
            g,
            g > 1.0,
            1.0,
            "criterion: > 1",
            unit="ratio",
            source="simulations/mc2d_distance.csv",
        )


def _independent_diff_se(runs: pl.DataFrame, bias_row: Mapping[str, Any]) -> float:
    """SE of a difference of two independent runs' mean radial errors (the report's bias)."""
    se = []
    for run in (bias_row["run_full"], bias_row["run_no_position"]):
        sel = runs.filter((pl.col("run") == run) & (pl.col("distance_m") == bias_row["distance_m"]))
        se.append(float(sel["mean_radial_se_m"][0]) if sel.height else float("nan"))
    return float(np.hypot(*se))


def _rows_513(r: _Rows, sw: pl.DataFrame, paper: Mapping, tol: Mapping) -> None:
    sec, src = "5.1.3", "simulations/angle_sweep_2d.csv"
    f = paper["findings"]
    both = sw.filter(pl.col("variant") == "both")
    arg = (
        both.sort("mean_radial_m")
        .group_by("distance_m")
        .agg(pl.col("angle_deg").first().alias("a"))
        .sort("distance_m")
    )
    for lab, v in (("smallest", arg["a"].min()), ("largest", arg["a"].max())):
        r.number(
            sec,
            f"optimum angle between observers ({lab} over distances)",
            f["optimum_angle_deg"],
            v,
            None,
            tol["angle_tolerance_deg"],
            "angle of the minimum mean radial error per distance",
            unit="deg",
            source=src,
        )
    base = both.filter(pl.col("angle_deg") == 90.0).select(
        "distance_m", pl.col("mean_radial_m").alias("m90")
    )
    for pair, key in (
        ((75.0, 105.0), "increase_at_75_and_105_deg"),
        ((60.0, 120.0), "increase_at_60_and_120_deg"),
    ):
        inc = (
            both.filter(pl.col("angle_deg").is_in(list(pair)))
            .join(base, on="distance_m")
            .with_columns((pl.col("mean_radial_m") / pl.col("m90") - 1).alias("inc"))
        )
        if inc.height == 0:
            continue
        lo_p, hi_p = f[key]
        r.number(
            sec,
            f"increase of the mean radial error at {pair[0]:g}/{pair[1]:g} deg over 90 deg "
            "(lowest line)",
            lo_p,
            inc["inc"].min(),
            None,
            tol["fraction_tolerance"],
            "over all distances and both angles",
            unit="fraction",
            source=src,
        )
        r.number(
            sec,
            f"increase of the mean radial error at {pair[0]:g}/{pair[1]:g} deg over 90 deg "
            "(highest line)",
            hi_p,
            inc["inc"].max(),
            None,
            tol["fraction_tolerance"],
            "over all distances and both angles",
            unit="fraction",
            source=src,
        )
    po = sw.filter(pl.col("variant") == "position_only")
    s = _max_distance_spread(sw, "position_only")
    t = tol["independence_rel_tolerance"]
    r.finding(
        sec,
        "mean radial error with only position error independent of distance (max relative "
        "spread, 30-150 deg)",
        s,
        s <= t,
        t,
        "criterion: spread <= tolerance",
        unit="fraction",
        source=src,
    )
    d0 = float(po["distance_m"].min())
    p90 = po.filter((pl.col("angle_deg") == 90.0) & (pl.col("distance_m") == d0))["mean_radial_m"]
    if p90.len():
        p90v = float(p90[0])
        b90 = both.filter(pl.col("angle_deg") == 90.0).sort("distance_m")
        o90 = sw.filter(
            (pl.col("variant") == "orientation_only") & (pl.col("angle_deg") == 90.0)
        ).sort("distance_m")
        x2 = _crossing(b90["distance_m"].to_numpy(), b90["mean_radial_m"].to_numpy() / p90v, 2.0)
        r.number(
            sec,
            "distance at which the total mean radial error is double the position-only one (90 "
            "deg)",
            f["total_is_double_position_only_at_m"],
            x2,
            None,
            tol["distance_tolerance_m"],
            "linear interpolation between swept distances",
            unit="m",
            source=src,
        )
        x1 = _crossing(o90["distance_m"].to_numpy(), o90["mean_radial_m"].to_numpy() / p90v, 1.0)
        r.number(
            sec,
            "distance at which the orientation-only mean radial error equals the position-only "
            "one (90 deg)",
            f["orientation_equals_position_contribution_at_m"],
            x1,
            None,
            tol["distance_tolerance_m"],
            "the report's Discussion says 250 m; that is where the total doubles (row above), the "
            "orientation-only and position-only errors are equal much closer",
            unit="m",
            source=src,
        )
    oo = sw.filter(
        (pl.col("variant") == "orientation_only")
        & (pl.col("angle_deg") == float(sw["angle_deg"].min()))
    )
    oo = oo.sort("distance_m")
    if oo.height >= 2:
        ratio = float(oo["mean_radial_m"][0] / oo["mean_radial_m"][1])
        r.finding(
            sec,
            f"orientation-only error spikes at acute angles at the smallest distance "
            f"({oo['distance_m'][0]:g} m vs {oo['distance_m'][1]:g} m, {oo['angle_deg'][0]:g} deg)",
            ratio,
            ratio > 1.0,
            1.0,
            "criterion: ratio > 1 (a spike makes the nearest line exceed the next); "
            "orientation-only errors scale with distance here",
            unit="ratio",
            source=src,
        )
    u = both.group_by("distance_m").agg(
        (
            pl.min_horizontal(pl.col("mean_radial_m").first(), pl.col("mean_radial_m").last())
            / pl.col("mean_radial_m").min()
        ).alias("u")
    )
    uv = float(u["u"].min())
    r.finding(
        sec,
        "U-shaped error against the angle: the extremes exceed the minimum (smallest ratio "
        "over distances)",
        uv,
        uv > 1.0,
        1.0,
        "criterion: > 1",
        unit="ratio",
        source=src,
    )


def _rows_514(r: _Rows, cm: pl.DataFrame, paper: Mapping, tol: Mapping) -> None:
    sec, src = "5.1.4", "simulations/covariance_mapping.csv"
    inr = cm.filter(pl.col("in_paper_range"))
    lo_p, hi_p = paper["reported_difference_actual_minus_expected_m"]
    a = inr["diff_m"].to_numpy()
    small, large = a[np.argmin(np.abs(a))], a[np.argmax(np.abs(a))]
    note = "actual (Monte Carlo) minus expected (first-order) sigma, distances the report quotes"
    r.number(
        sec,
        "covariance mapping: smallest difference actual - expected",
        lo_p,
        small,
        None,
        tol["covariance_diff_tolerance_m"],
        note,
        source=src,
    )
    r.number(
        sec,
        "covariance mapping: largest difference actual - expected",
        hi_p,
        large,
        None,
        tol["covariance_diff_tolerance_m"],
        note + "; the report's MC fell below its closed form, ours lies "
        "above the first-order value (nonlinearity), and far less",
        source=src,
    )
    rel = float(np.max(np.abs(inr["rel_diff"].to_numpy())))
    t = tol["covariance_rel_tolerance"]
    r.finding(
        sec,
        "closed-form (first-order) covariance fairly accurate: max |actual - expected| / expected",
        rel,
        rel <= t,
        t,
        "criterion: <= tolerance",
        unit="fraction",
        source=src,
    )
    ang = float(inr.sort(pl.col("diff_m").abs(), descending=True)["angle_deg"][0])
    r.finding(
        sec,
        "largest differences at very obtuse angles (angle of the largest |difference|)",
        ang,
        ang >= 120.0,
        120.0,
        "criterion: >= 120 deg",
        unit="deg",
        source=src,
    )


def _rows_521(r: _Rows, df: pl.DataFrame, paper: Mapping, tol: Mapping) -> None:
    sec, src = "5.2.1", "simulations/mc3d_static.csv"
    rel = tol["rms_rel_tolerance"]
    for name, sc in paper["scenarios"].items():
        sel = df.filter(pl.col("scenario") == str(name))
        if not sel.height:
            continue
        row = sel.row(0, named=True)
        for i, c in enumerate("xyz"):
            pv = float(sc["rms"][i])
            ratio, pred = row[f"rms_{c}_m"] / pv, row[f"sigma_{c}_predicted_m"]
            note = f"reproduced / report = {ratio:.3f}; first-order {pred:.4f} m"
            if str(name) in ("2", "3"):
                note += (
                    "; computed as stated the Monte Carlo falls 5-10% below the report; see "
                    "the README "
                    "results section for the likely reason"
                )
            r.number(
                sec,
                f"scenario {name}: RMS error along {c}",
                pv,
                row[f"rms_{c}_m"],
                row[f"rms_{c}_se_m"],
                rel * pv,
                note,
                source=src,
            )
    by = {row["scenario"]: row for row in df.iter_rows(named=True)}
    if "1" in by:
        v = [by["1"][f"rms_{c}_m"] for c in "xyz"]
        q = max(v) / min(v)
        r.finding(
            sec,
            "scenario 1: similar RMS along x, y and z (max / min)",
            q,
            q < 1.1,
            1.1,
            "criterion: < 1.1",
            unit="ratio",
            source=src,
        )
    if "1" in by and "4" in by:
        q = max(abs(by["4"][f"rms_{c}_m"] / by["1"][f"rms_{c}_m"] - 1) for c in "xyz")
        r.finding(
            sec,
            "scenario 4 almost identical to scenario 1 (max relative difference of the axis RMS)",
            q,
            q < rel * 2,
            rel * 2,
            "criterion: < tolerance",
            unit="fraction",
            source=src,
        )
    if "2" in by and "3" in by:
        y2 = by["2"]["rms_y_m"] / max(by["2"]["rms_x_m"], by["2"]["rms_z_m"])
        r.finding(
            sec,
            "scenario 2: much larger spread along y than x and z (y / max(x, z))",
            y2,
            y2 > 2.0,
            2.0,
            "criterion: > 2",
            unit="ratio",
            source=src,
        )
        y3 = by["3"]["rms_y_m"] / by["2"]["rms_y_m"]
        r.finding(
            sec,
            "scenario 3 (60 deg): y spread smaller than scenario 2 (30 deg) (ratio)",
            y3,
            y3 < 1.0,
            1.0,
            "criterion: < 1",
            unit="ratio",
            source=src,
        )


def _rows_522(r: _Rows, df: pl.DataFrame, tol: Mapping) -> None:
    sec, src = "5.2.2", "simulations/mc3d_noise_sweep.csv"
    r2min, et = tol["linearity_r2_min"], tol["exponent_tolerance"]

    def sweep(name: str) -> pl.DataFrame:
        return df.filter(pl.col("sweep") == name).sort("level")

    xy, zz, yaw, pitch = (
        sweep(s) for s in ("xy_position_m", "z_position_m", "yaw_deg", "pitch_deg")
    )
    if xy.height:
        r.linear(
            sec,
            "xy position noise: x and y RMS grow linearly (R^2 of a line)",
            xy["level"],
            xy["rms_x_m"],
            r2min,
            src,
        )
        r.near_zero(
            sec, "xy position noise: z RMS constant (max z RMS)", float(xy["rms_z_m"].max()), src
        )
    if zz.height and xy.height:
        sz = np.polyfit(zz["level"], zz["rms_z_m"], 1)[0]
        sxy = np.polyfit(xy["level"], xy["rms_x_m"], 1)[0]
        r.linear(
            sec,
            "z position noise: z RMS grows linearly (R^2)",
            zz["level"],
            zz["rms_z_m"],
            r2min,
            src,
        )
        r.finding(
            sec,
            "z position noise: slope of z RMS smaller than the xy test's (slope ratio)",
            sz / sxy,
            sz < sxy,
            1.0,
            f"criterion: < 1 (z slope {sz:.3f}, xy slope {sxy:.3f}; the LS point takes the "
            "midpoint in z)",
            unit="ratio",
            source=src,
        )
        r.near_zero(
            sec,
            "z position noise: x and y RMS constant (max)",
            float(max(zz["rms_x_m"].max(), zz["rms_y_m"].max())),
            src,
        )
    if yaw.height:
        r.linear(
            sec,
            "yaw noise: x and y RMS grow linearly (R^2)",
            yaw["level"],
            yaw["rms_x_m"],
            r2min,
            src,
        )
        r.near_zero(sec, "yaw noise: z RMS constant (max z RMS)", float(yaw["rms_z_m"].max()), src)
    if pitch.height:
        r.linear(
            sec,
            "pitch noise: z RMS grows linearly (R^2)",
            pitch["level"],
            pitch["rms_z_m"],
            r2min,
            src,
        )
        top = pitch.row(pitch.height - 1, named=True)
        q = top["rms_x_m"] / top["rms_z_m"]
        r.finding(
            sec,
            "pitch noise: x and y RMS grow more slowly than z (x / z at the largest level)",
            q,
            q < 1.0,
            1.0,
            "criterion: < 1",
            unit="ratio",
            source=src,
        )
        sel = pitch.filter(pl.col("level") >= 4.0)
        expo = float(np.polyfit(np.log(sel["level"]), np.log(sel["rms_x_m"]), 1)[0])
        r.finding(
            sec,
            "pitch noise: x and y RMS grow linearly past ~4 deg (power-law exponent, 4-10 deg)",
            expo,
            abs(expo - 1) <= et,
            et,
            "criterion: exponent within 1 +- tolerance; the horizontal error under "
            "pitch noise is a second-order effect (grows about quadratically)",
            unit="exponent",
            source=src,
        )


def _rows_523(r: _Rows, df: pl.DataFrame, paper: Mapping, tol: Mapping) -> None:
    sec, src = "5.2.3", "simulations/mc3d_moving.csv"
    f = paper["findings"]
    both = df.filter(pl.col("variant") == "both")
    arg = (
        both.sort("mean_radial_m").group_by("radius_m").agg(pl.col("angle_deg").first().alias("a"))
    )
    for lab, v in (("smallest", arg["a"].min()), ("largest", arg["a"].max())):
        r.number(
            sec,
            f"optimum intersection angle ({lab} over radii)",
            f["optimum_angle_deg"],
            v,
            None,
            tol["angle_tolerance_deg"],
            "angle of the minimum mean radial error per radius",
            unit="deg",
            source=src,
        )
    loc = df.filter(pl.col("variant") == "location_only")
    s = _max_distance_spread(df, "location_only")
    t = tol["independence_rel_tolerance"]
    r.finding(
        sec,
        "location-only error independent of distance (max relative spread, 30-150 deg)",
        s,
        s <= t,
        t,
        "criterion: spread <= tolerance",
        unit="fraction",
        source=src,
    )
    r0 = float(loc["radius_m"].min())
    l90 = loc.filter((pl.col("radius_m") == r0) & (pl.col("angle_deg") == 90.0))["mean_radial_m"]
    b90 = both.filter(pl.col("angle_deg") == 90.0).sort("radius_m")
    if l90.len() and b90.height >= 2:
        x = _crossing(
            b90["radius_m"].to_numpy(), float(l90[0]) / b90["mean_radial_m"].to_numpy(), 0.5
        )
        r.number(
            sec,
            "distance beyond which orientation error dominates (location-only share of the "
            "total = 50%, 90 deg)",
            f["orientation_dominates_beyond_m"],
            x,
            None,
            tol["distance_tolerance_m"],
            "linear interpolation between radii; NaN: no crossing inside the swept radii",
            unit="m",
            source=src,
        )
    oo = df.filter((pl.col("variant") == "orientation_only") & (pl.col("angle_deg") == 90.0)).sort(
        "radius_m"
    )
    if oo.height >= 2:
        g = float(oo["mean_radial_m"][-1] / oo["mean_radial_m"][0])
        r.finding(
            sec,
            "orientation-only error grows with distance (largest / smallest radius, 90 deg)",
            g,
            g > 1.0,
            1.0,
            "criterion: > 1",
            unit="ratio",
            source=src,
        )
    j = both.join(
        df.filter(pl.col("variant") == "orientation_only"),
        on=["radius_m", "angle_deg"],
        suffix="_o",
    )
    v = float((j["mean_radial_m"] - j["mean_radial_m_o"]).min())
    r.finding(
        sec,
        "orientation-only curves lie below the full-error curves (min difference)",
        v,
        v > 0,
        0.0,
        "criterion: > 0",
        unit="m",
        source=src,
    )


def _rows_zero_error(
    r: _Rows,
    z2: pl.DataFrame | None,
    z3: pl.DataFrame | None,
    paper: Mapping,
    tol2: float,
    tol3: float,
) -> None:
    if z2 is not None and z2.height:
        rep = float(paper["zero_error_2d"]["reported_max_error_m"])
        for row in z2.iter_rows(named=True):
            v = float(row["error_m"])
            r.finding(
                "4.2",
                f"2-D zero-error intersection error, scenario {row['scenario']}",
                v,
                v <= tol2,
                tol2,
                f"report: at most {rep:g} m over all scenarios; criterion: <= tolerance",
                unit="m",
                source="validation/zero_error_2d.csv",
                paper=rep,
            )
    if z3 is not None and z3.height:
        for row in z3.iter_rows(named=True):
            v = float(row["diff_m"])
            r.number(
                "4.3",
                f"3-D zero-error LS point, scenario {row['scenario']}: distance to the "
                "report's printed point",
                0.0,
                v,
                None,
                tol3,
                f"report ({row['paper_x_m']}, {row['paper_y_m']}, {row['paper_z_m']}); reproduced "
                f"({row['x_m']:.4f}, {row['y_m']:.4f}, {row['z_m']:.4f})",
                source="validation/zero_error_3d.csv",
            )


def _rows_field(r: _Rows, fs: pl.DataFrame | None, rel: float) -> None:
    if fs is None or fs.height == 0:
        return
    label = (
        "comparison against SIMULATED stand-in recordings (the report's recordings are not public)"
    )
    num = [
        "sigma_lat_m",
        "sigma_lon_m",
        "abs_error_m",
        "paper_sigma_lat_m",
        "paper_sigma_lon_m",
        "paper_abs_error_m",
    ]
    fs = fs.with_columns([pl.col(c).cast(pl.Float64, strict=False) for c in num if c in fs.columns])
    for row in fs.iter_rows(named=True):
        for q, pcol, name in (
            ("sigma_lat_m", "paper_sigma_lat_m", "sigma latitude"),
            ("sigma_lon_m", "paper_sigma_lon_m", "sigma longitude"),
            ("abs_error_m", "paper_abs_error_m", "absolute (Haversine) error"),
        ):
            pv, v = row.get(pcol), row.get(q)
            if pv is None or v is None or not np.isfinite(pv) or not np.isfinite(v):
                continue
            r.number(
                "6 (simulated)",
                f"{row['session']} ({row.get('paper_ref')}), method {row.get('method')}: {name}",
                pv,
                v,
                None,
                rel * abs(pv),
                label,
                source="field_tests/summary.csv",
            )


def build_comparison(
    frames: Mapping[str, pl.DataFrame | None],
    paper: Mapping[str, Any],
    tolerances: Mapping[str, Any],
    zero_error_2d_tolerance_m: float,
) -> pl.DataFrame:
    """Assemble the paper-comparison table.

    Parameters
    ----------
    frames : mapping
        Any of ``mc2d_static, mc2d_distance, mc2d_distance_bias, angle_sweep_2d,
        covariance_mapping, mc3d_static, mc3d_noise_sweep, mc3d_moving, zero_error_2d,
        zero_error_3d, field_summary``; a missing or None frame leaves its rows out.
    paper : mapping
        ``data/paper_values.yaml``.
    tolerances : mapping
        The ``studies.paper_comparison`` config section.
    zero_error_2d_tolerance_m : float
        Acceptance bound of the 2-D zero-error errors (config ``zero_error.max_error_2d_m``).

    Returns
    -------
    polars.DataFrame
        Columns :data:`COLUMNS`, in section order.
    """
    r = _Rows(z_of(float(tolerances["ci_level"])), [])

    def get(name: str) -> pl.DataFrame | None:
        df = frames.get(name)
        return df if df is not None and df.height else None

    _rows_zero_error(
        r,
        get("zero_error_2d"),
        get("zero_error_3d"),
        paper,
        zero_error_2d_tolerance_m,
        tolerances["zero_error_3d_tolerance_m"],
    )
    if (df := get("mc2d_static")) is not None:
        _rows_511(r, df, paper["mc_2d_static"], tolerances)
    if (runs := get("mc2d_distance")) is not None and (
        bias := get("mc2d_distance_bias")
    ) is not None:
        _rows_512(r, runs, bias, paper["mc_2d_distance"], tolerances)
    if (df := get("angle_sweep_2d")) is not None:
        _rows_513(r, df, paper["mc_2d_angle_distance"], tolerances)
    if (df := get("covariance_mapping")) is not None:
        _rows_514(r, df, paper["covariance_mapping_2d"], tolerances)
    if (df := get("mc3d_static")) is not None:
        _rows_521(r, df, paper["mc_3d_static"], tolerances)
    if (df := get("mc3d_noise_sweep")) is not None:
        _rows_522(r, df, tolerances)
    if (df := get("mc3d_moving")) is not None:
        _rows_523(r, df, paper["mc_3d_moving_observers"], tolerances)
    _rows_field(r, get("field_summary"), float(tolerances["field_tolerance_rel"]))
    return (
        pl.DataFrame(r.rows, schema=COLUMNS, orient="row")
        if r.rows
        else pl.DataFrame(schema=COLUMNS)
    )
