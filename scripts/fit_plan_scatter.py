"""The expected epoch scatter of a hand-held phone's heading, for plans (``planning.scatter``).

A plan (:mod:`sightline.plans.predict`) needs the scatter of the epochs about a session's
mean that the batch means of :func:`sightline.field.estimate.scatter_of_mean` would see: the
heading noise of an aimed phone and how long it stays correlated. Both are measured here on
the smartphone benchmark's training trials (``benchmarks.phone_dir``), through the project's
benchmark code (:func:`sightline.benchmarks.phone.prepare_trial`, the default
``fusion.method``): for every trial with aiming samples (the back camera within
``benchmarks.aim_max_elevation_deg`` of horizontal), the back-camera azimuth error against the
truth, less the trial's mean (the trial's bias is the heading prior's business).

For each trial: the standard deviation ``sigma`` of that error and its correlation time
``tau``, the integrated one that gives the variance of a long mean,
``var(mean over T) = sigma^2 2 tau / T``, estimated by batch means of 20 s batches on the
contiguous aiming runs (so ``tau = T_b var(batch means) / (2 sigma^2)``). Prints the median
over trials of each (the values for ``planning.scatter.hand_held``): by default of the
undisturbed trials whose motion is a phone held still in the hand and aimed (``AR``, the
augmented-reality pose, and ``Phoning``), the field team's case; the magnetic disturbance is
the heading prior's business, not the scatter's.

Usage: ``.venv/bin/python scripts/fit_plan_scatter.py [--batch-s 20]``
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import yaml

REPO = Path(__file__).resolve().parents[1]


def main() -> int:
    from sightline.benchmarks.broad import fuse_timed
    from sightline.benchmarks.metrics import azimuth_elevation_deg
    from sightline.benchmarks.phone import available_trials, prepare_trial
    from sightline.geodesy import wrap_deg

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batch-s", type=float, default=20.0)
    ap.add_argument(
        "--motions",
        nargs="*",
        default=["AR", "Phoning"],
        help="trial motions of a phone held still in the hand (default AR, Phoning; none: all)",
    )
    ap.add_argument(
        "--all-fields", action="store_true", help="also the magnetically disturbed trials"
    )
    args = ap.parse_args()
    config = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    bench, fusion = config["benchmarks"], config["fusion"]
    root = (REPO / bench["phone_dir"]).resolve()
    axis = tuple(float(v) for v in bench["pointing_axis"])
    rows = []
    for spec in available_trials(root):
        if args.motions and spec.motion not in {m.lower() for m in args.motions}:
            continue
        if spec.disturbed and not args.all_fields:
            continue
        p = prepare_trial(root, spec, config["calibration"])
        res, _ = fuse_timed(p.x, fusion["method"], fusion, p.declination_deg)
        t = np.asarray(p.x["t_s"], float)
        ok = np.isfinite(p.q_truth).all(axis=1) & np.isfinite(res.q).all(axis=1)
        az_e, _ = azimuth_elevation_deg(res.q[ok], axis)
        az_t, el_t = azimuth_elevation_deg(p.q_truth[ok], axis)
        aim = np.abs(el_t) <= bench["aim_max_elevation_deg"]
        if aim.sum() < 100:
            continue
        d = wrap_deg(az_e[aim] - az_t[aim])
        d = d - d.mean()
        ta = t[ok][aim]
        dt = float(np.median(np.diff(ta)))
        # batch means over time bins of batch_s, only bins fully inside aiming runs
        bins = np.floor((ta - ta[0]) / args.batch_s).astype(int)
        means, counts = [], []
        for b in np.unique(bins):
            sel = bins == b
            if sel.sum() * dt >= 0.9 * args.batch_s:
                means.append(d[sel].mean())
                counts.append(sel.sum())
        sigma = float(np.std(d))
        if len(means) < 3:
            continue
        var_b = float(np.var(means, ddof=1))
        tau = args.batch_s * var_b / (2 * sigma**2)
        rows.append(
            {
                "trial": spec.name,
                "aim_s": float(aim.sum() * dt),
                "sigma_deg": sigma,
                "tau_s": tau,
                "batches": len(means),
            }
        )
        print(json.dumps(rows[-1]))
    sig = float(np.median([r["sigma_deg"] for r in rows]))
    tau = float(np.median([r["tau_s"] for r in rows]))
    print(
        json.dumps(
            {"trials": len(rows), "sigma_deg": sig, "tau_s": tau, "method": fusion["method"]}
        )
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
