#!/usr/bin/env python
"""Plans checked against simulated sessions: is the truth inside the predicted 95 % ellipse?

For each of the plans in :data:`PLANS` (a point target on the Wachusett site, observer A
fixed, observer B free on a ring of ranges; the stated conditions), the plan is planned by
the pipeline's own code (:func:`sightline.plans.plan.plan`) and sessions are simulated with
the project's simulator (:func:`sightline.simulate.simulate_session`) with B at the
recommended placement (rank 1) and at a deliberately poor one (on the ring's far edge at a
crossing angle of :data:`POOR_CROSSING_DEG`), ``--per-group`` sessions of each, every
recording with its own seed: recording ``k`` (A 0, B 1) of session ``i`` has seed
``--seed + 10 i + k``. They run through the pipeline (Snakemake in a temporary copy, with the
bundled calibration sessions); per session, the estimate of the ``2d`` method (joint set, GPS
positions, ``metrics.csv``) is compared with the *plan's* predicted 95 % ellipse at that
placement (:func:`sightline.plans.predict.predict`; the prediction knows nothing of the logs):
inside when the truth lies within the predicted ellipse about the estimate.

Reports the coverage (and its Clopper-Pearson interval), the scale that would make it exactly
95 % (the 95th percentile of the scale each ellipse needs to reach the truth: 1 is just right,
below 1 larger than needed) and the median error of the recommended and the poor sessions.

Usage::

    .venv/bin/python scripts/plan_coverage.py [--per-group 5] [--seed 22000] [--cores 2]
        [--duration-s 30] [--out reports/plan_coverage]

Writes ``<out>/sessions.csv``, ``<out>/coverage.md`` and ``<out>/coverage.png``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import polars as pl
import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "workflow"))
sys.path.insert(0, str(REPO / "scripts"))

import ellipse_coverage as ec  # noqa: E402

from sightline.field.estimate import ellipse_scale  # noqa: E402
from sightline.geodesy import enu_to_geodetic  # noqa: E402
from sightline.plans.plan import plan, plan_conditions  # noqa: E402
from sightline.plans.predict import predict  # noqa: E402
from sightline.settings import Config  # noqa: E402
from sightline.simulate import simulate_session, validate_scenario  # noqa: E402

SITE = ec.SITE
#: Columns of the session's metrics row kept beside the prediction (what its ellipse is made of).
DIAGNOSTICS = (
    "sigma_scatter_m",
    "sigma_position_bias_m",
    "sigma_heading_bias_m",
    "ellipse95_dof",
    "scatter_batches",
)
#: A poor placement: B on the ring's far edge, this crossing angle from A's line of sight.
POOR_CROSSING_DEG = 25.0
#: name -> (A's range m, A's bearing from the target deg, ring min, ring max m, motion)
PLANS = {
    "near_hand": (30.0, 0.0, 15.0, 80.0, "hand"),
    "mid_hand": (100.0, 200.0, 50.0, 200.0, "hand"),
    "far_tripod": (300.0, 110.0, 150.0, 500.0, "tripod"),
    "mid_tripod": (150.0, 300.0, 80.0, 250.0, "tripod"),
}


def en_at(range_m: float, bearing_from_target_deg: float) -> np.ndarray:
    b = np.radians(bearing_from_target_deg)
    return np.array([range_m * np.sin(b), range_m * np.cos(b)])


def plan_spec(name: str, duration_s: float) -> dict:
    r_a, b_a, lo, hi, motion = PLANS[name]
    a_geo = enu_to_geodetic(np.array([[*en_at(r_a, b_a), 0.0]]), SITE["lat"], SITE["lon"], 0.0)[0]
    return {
        "target": {"point": dict(SITE)},
        "fixed_observers": {"A": {"lat": float(a_geo[0]), "lon": float(a_geo[1])}},
        "free_observers": {
            "count": 1,
            "names": ["B"],
            "region": {"ring": {"min_range_m": lo, "max_range_m": hi}},
            "resolution_m": 2.0,
        },
        "conditions": {
            "magnetometer_calibrated": True,
            "duration_s": duration_s,
            "holding": "hand_held" if motion == "hand" else "tripod",
            "method": "2d",
            "positions": "gps",
        },
    }


def scenario(i: int, a_en, b_en, motion: str, seed: int, duration_s: float) -> dict:
    """The simulator scenario of session ``i``: A and B standing at ``a_en``, ``b_en`` (ENU m
    about the target), looking at it."""
    recs = {}
    for k, (name, en) in enumerate((("A", a_en), ("B", b_en))):
        recs[name] = {
            "seed": seed + 10 * i + k,
            "log": f"{name}.txt.gz",
            "motion": motion,
            "pointing_axis": [0, 0, -1],
            "distance_m": round(float(np.hypot(*en)), 3),
            "bearing_deg": float(np.degrees(np.arctan2(-en[0], -en[1])) % 360.0),
            "duration_s": duration_s,
        }
    return {
        "session": f"plancov_{i:03d}",
        "kind": "field_test",
        "description": f"SIMULATED plan-coverage session {i}",
        "date": "2018-08-20",
        "site": SITE,
        "target_height_m": 1.524,
        "declination": "wmm",
        "pairing": "elapsed",
        "calibration": ec.CALIBRATION,
        "window_s": [4.0, duration_s - 2.0],
        "recordings": recs,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--per-group", type=int, default=5, help="sessions per plan and placement")
    ap.add_argument("--seed", type=int, default=22000)
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--duration-s", type=float, default=30.0)
    ap.add_argument("--out", type=Path, default=REPO / "reports" / "plan_coverage")
    ap.add_argument("--keep", type=Path, default=None, help="work folder to keep (new)")
    args = ap.parse_args()
    config = Config.from_mapping(yaml.safe_load((REPO / "config" / "config.yaml").read_text()))
    unc, inter = config.metrics.uncertainty, config.intersection
    averaged_s = args.duration_s - 6.0  # the window [4, duration - 2]
    work, tmp = ec.work_folder(args.keep, "sightline_plan_coverage_")
    ec.prepare(work, 0, args.seed, args.duration_s)  # the pipeline and calibration sessions
    rows, i = [], 0
    for name in PLANS:
        spec = plan_spec(name, averaged_s)
        result = plan(name, spec, config.planning, unc, inter)
        cond = plan_conditions(spec, config.planning, unc, inter)
        a_en = result.geom.fixed["A"][:2]
        best = result.placements[0]["free"][0, :2]
        r_a, b_a, lo, hi, motion = PLANS[name]
        poor = en_at(hi, b_a + POOR_CROSSING_DEG)
        for group, b_en in (("recommended", best), ("poor", poor)):
            obs = np.array([[[*a_en, 0.0], [*b_en, 0.0]]])
            pred = predict(obs, np.zeros(3), cond)
            for _ in range(args.per_group):
                spec_i = validate_scenario(
                    scenario(i, a_en, b_en, motion, args.seed, args.duration_s)
                )
                simulate_session(
                    spec_i, work / "raw" / spec_i["session"], work / "truth" / f"{i}.json"
                )
                rows.append(
                    {
                        "session": spec_i["session"],
                        "plan": name,
                        "placement": group,
                        "b_east_m": float(b_en[0]),
                        "b_north_m": float(b_en[1]),
                        "crossing_angle_deg": float(pred["angle_deg"][0]),
                        "pred_a_m": float(pred["a_m"][0]),
                        "pred_b_m": float(pred["b_m"][0]),
                        "pred_azimuth_deg": float(pred["azimuth_deg"][0]),
                    }
                )
                i += 1
    t_run = ec.run_pipeline(work, args.cores)
    out = []
    for r in rows:
        m = pl.read_csv(work / "reports" / "field_tests" / r["session"] / "metrics.csv")
        sel = m.filter(
            (pl.col("set_id") == "A+B")
            & (pl.col("positions") == "gps")
            & (pl.col("method") == "2d")
        )
        err = np.array([sel["error_e_m"][0], sel["error_n_m"][0]], float)
        scale = ellipse_scale(err, r["pred_a_m"], r["pred_b_m"], r["pred_azimuth_deg"])
        own = [
            float(sel[c][0]) for c in ("ellipse95_a_m", "ellipse95_b_m", "ellipse95_azimuth_deg")
        ]
        out.append(
            {
                **r,
                "error_m": float(np.hypot(*err)),
                "session_a_m": own[0],
                "session_scale_to_truth": ellipse_scale(err, *own),
                **{c: float(sel[c][0]) for c in DIAGNOSTICS},
                "scale_to_truth": scale if np.isfinite(scale) else float("inf"),
                "inside": bool(scale <= 1.0),
            }
        )
    res = pl.DataFrame(out)
    args.out.mkdir(parents=True, exist_ok=True)
    res.write_csv(args.out / "sessions.csv")
    k, n = int(res["inside"].sum()), res.height
    lo_ci, hi_ci = ec.clopper_pearson(k, n)
    scale95 = ec.scale_quantile(res["scale_to_truth"].to_numpy())
    own_k = int((res["session_scale_to_truth"] <= 1.0).sum())
    med = {
        g: float(res.filter(pl.col("placement") == g)["error_m"].median())
        for g in ("recommended", "poor")
    }
    by = res.group_by("plan", "placement", maintain_order=True).agg(
        sessions=pl.len(),
        inside=pl.col("inside").sum(),
        crossing_angle_deg=pl.col("crossing_angle_deg").first(),
        pred_a_m=pl.col("pred_a_m").first(),
        median_session_a_m=pl.col("session_a_m").median(),
        median_error_m=pl.col("error_m").median(),
    )
    text = "\n".join(
        [
            f"{n} simulated sessions of {args.duration_s:g} s (seeds {args.seed} + 10 i + k), "
            f"pipeline {t_run:.0f} s on {args.cores} cores.",
            "",
            f"Truth inside the plan's predicted 95 % ellipse: {k} of {n} ({k / n:.1%}, "
            f"Clopper-Pearson 95 % {lo_ci:.1%}-{hi_ci:.1%}); scale for exactly 95 %: "
            f"{scale95:.3f}. Median error: recommended {med['recommended']:.2f} m, poor "
            f"{med['poor']:.2f} m. The sessions' own 95 % ellipses (metrics.csv) hold the "
            f"truth in {own_k} of {n}.",
            "",
            ec.markdown(by),
        ]
    )
    (args.out / "coverage.md").write_text(text + "\n")
    figure(res, args.out / "coverage.png")
    print(text)
    if tmp is not None:
        tmp.cleanup()
    return 0


def figure(res: pl.DataFrame, path: Path) -> None:
    """Error against the predicted 95 % semi-major axis, per session (recommended / poor)."""
    from sightline.report.figures import new_figure, save_figure

    fig, (ax, bx) = new_figure(10.0, 4.2, ncols=2, layout="constrained")
    for g, colour in (("recommended", "tab:green"), ("poor", "tab:red")):
        d = res.filter(pl.col("placement") == g)
        ax.scatter(d["pred_a_m"], d["error_m"], s=18, color=colour, label=g)
    top = float(max(res["pred_a_m"].max(), res["error_m"].max())) * 1.1
    ax.plot([0, top], [0, top], color="grey", lw=0.8, ls="--", label="error = predicted a")
    ax.set_xlabel("predicted 95 % semi-major axis (m)")
    ax.set_ylabel("error of the session's estimate (m)")
    ax.legend(fontsize=8)
    s = np.sort(np.clip(res["scale_to_truth"].to_numpy(), 0, 3))
    bx.step(s, np.arange(1, len(s) + 1) / len(s), where="post", color="tab:blue")
    bx.axvline(1.0, color="grey", ls="--", lw=0.8)
    bx.axhline(0.95, color="grey", ls=":", lw=0.8)
    bx.set_xlabel("scale of the predicted ellipse that reaches the truth")
    bx.set_ylabel("fraction of sessions")
    bx.set_title("coverage of the predicted 95 % ellipse", fontsize=10)
    save_figure(fig, path)


if __name__ == "__main__":
    raise SystemExit(main())
