"""The heading-bias prior of the 95 % ellipse, measured on the phone training trials.

Reads ``reports/benchmarks/phone.csv`` (the smartphone benchmark on the training split: the
rule ``phone_benchmark``) and takes, for the default method (``fusion.method``), every trial
with aiming samples: its mean back-camera azimuth error ``e`` (the bias of that recording;
``aim_azimuth_mean_deg``) and its magnetic disturbance ``s`` against the World Magnetic Model
(``magnetic_disturbance_deg``, :mod:`sightline.fusion.disturbance`).

The prior is ``sigma(s) = sqrt(sigma0^2 + (k s)^2)``
(:func:`sightline.field.estimate.heading_prior_deg`). ``sigma0`` and ``k`` are the maximum
likelihood fit of ``e ~ N(0, sigma(s)^2)``, widened for the few trials it rests on as a
predictive interval is: by ``t_{0.975, n-2} / z_{0.975} * sqrt(1 + 1/n)`` (``n`` trials, two
parameters), so that a 95 % interval of a new recording is ``1.96 sigma``.

Leave-one-trial-out: each trial's prior comes from the fit on the others; it covers the
trial when ``|e| <= 1.96 sigma``. Writes ``heading_prior.csv`` (one row per trial: the fold's
``sigma0``, ``k``, the trial's prior and whether it covers) and ``heading_prior.json`` (the
fit on all trials, for ``metrics.uncertainty.heading_bias_sigma_deg`` and
``heading_bias_per_disturbance``, and the LOTO coverage) beside it.

Usage: ``.venv/bin/python scripts/fit_heading_prior.py [--phone-csv reports/benchmarks/phone.csv]
[--method smoother]``
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
import polars as pl
import yaml
from scipy import optimize, stats

REPO = Path(__file__).resolve().parents[1]
Z95 = float(stats.norm.ppf(0.975))


def fit(e: np.ndarray, s: np.ndarray) -> tuple[float, float]:
    """Maximum-likelihood ``(sigma0, k)`` of ``e ~ N(0, sigma0^2 + (k s)^2)``, widened by
    :func:`widening`."""

    def nll(p: np.ndarray) -> float:
        v = math.exp(2 * p[0]) + (math.exp(p[1]) * s) ** 2
        return float(0.5 * np.sum(np.log(v) + e**2 / v))

    best = min(
        (optimize.minimize(nll, x0, method="Nelder-Mead") for x0 in ([0.0, -3.0], [0.5, -1.0])),
        key=lambda r: r.fun,
    )
    c = widening(len(e))
    return c * math.exp(best.x[0]), c * math.exp(best.x[1])


def widening(n: int, params: int = 2) -> float:
    """``t_{0.975, n - params} / z_{0.975} * sqrt(1 + 1/n)``: the 95 % predictive interval of
    a new recording from ``n`` fitted ones, as a multiple of the fitted sigma."""
    return float(stats.t.ppf(0.975, n - params) / Z95 * math.sqrt(1.0 + 1.0 / n))


def prior(sigma0: float, k: float, s: float) -> float:
    """``sqrt(sigma0^2 + (k s)^2)`` (deg)."""
    return math.hypot(sigma0, k * s)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--phone-csv", type=Path, default=REPO / "reports/benchmarks/phone.csv")
    ap.add_argument("--method", default=None, help="default: the config's fusion.method")
    args = ap.parse_args()
    config = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    method = args.method or config["fusion"]["method"]
    df = pl.read_csv(args.phone_csv).filter(
        (pl.col("trial") != "mean")
        & (pl.col("method") == method)
        & (pl.col("aim_fraction") > 0)
        & pl.col("aim_azimuth_mean_deg").is_not_nan()
        & pl.col("magnetic_disturbance_deg").is_not_nan()
    )
    e = df["aim_azimuth_mean_deg"].to_numpy()
    s = df["magnetic_disturbance_deg"].to_numpy()
    n = len(e)
    if n < 4:
        raise SystemExit(f"{args.phone_csv}: {n} trials with aiming samples, need at least 4")
    rows = []
    for i in range(n):
        keep = np.arange(n) != i
        s0, k = fit(e[keep], s[keep])
        sig = prior(s0, k, s[i])
        rows.append(
            {
                "trial": df["trial"][i],
                "motion": df["motion"][i],
                "disturbed": df["disturbed"][i],
                "aim_azimuth_mean_deg": float(e[i]),
                "magnetic_disturbance_deg": float(s[i]),
                "fold_sigma0_deg": s0,
                "fold_k": k,
                "heading_prior_deg": sig,
                "covered_95": bool(abs(e[i]) <= Z95 * sig),
            }
        )
    folds = pl.DataFrame(rows)
    out_csv = args.phone_csv.parent / "heading_prior.csv"
    folds.write_csv(out_csv)
    s0, k = fit(e, s)
    in_sample = np.abs(e) <= Z95 * np.hypot(s0, k * s)
    summary = {
        "method": method,
        "trials": n,
        "sigma0_deg": s0,
        "k_deg_per_deg": k,
        "widening": widening(n),
        "loto_coverage_95": float(folds["covered_95"].mean()),
        "loto_misses": folds.filter(~pl.col("covered_95"))["trial"].to_list(),
        "in_sample_coverage_95": float(np.mean(in_sample)),
        "rms_bias_deg": float(np.sqrt(np.mean(e**2))),
        "rms_bias_undisturbed_deg": float(np.sqrt(np.mean(e[~df["disturbed"].to_numpy()] ** 2))),
        "aim_azimuth_std_median_deg": float(df["aim_azimuth_std_deg"].median()),
        "source": str(args.phone_csv),
    }
    (args.phone_csv.parent / "heading_prior.json").write_text(json.dumps(summary, indent=2))
    print(folds)
    print(json.dumps(summary, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
