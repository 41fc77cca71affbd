"""Leave-one-trial-out tuning of the smoother on both training sets (BROAD and the phones).

Only the training splits are used: the 12 BROAD trials of ``--broad-dir`` and the 16 phone
trials of ``--phone-dir`` (the held-out trials of both benchmarks are not on this machine and
nothing here rests on them). Every trial is prepared once as the benchmarks prepare it
(:mod:`sightline.benchmarks.broad`, :mod:`sightline.benchmarks.phone`).

The candidates are fixed before any score is seen: the config's ``fusion.smoother`` (the
centre) and ``--candidates`` random settings (seeded): half near the centre (log-normal
perturbations), half over the whole ranges of :data:`SPACE` (log-uniform). Every candidate
is scored on every trial once. Then, for each trial, the candidate with the best training
objective over the **other** 27 trials is chosen and scored on the held-out trial: that is
the leave-one-trial-out (LOTO) figure of the tuning procedure. The objective of a set of
trials is the mean total RMSE of its BROAD trials over that of the centre plus the same ratio
for its phone trials (each benchmark weighs the same). The candidate best over all 28 trials
is the in-sample choice (what the config ships).
VQF offline runs at its defaults on the same prepared input as the yardstick.

Writes under ``--out`` (default ``reports/benchmarks/tuning``):

* ``candidates.csv``: candidate id and its parameters;
* ``scores.csv``: candidate, trial, benchmark, motion, total / heading / aiming errors, seconds;
* ``folds.csv``: per held-out trial, the chosen candidate, its parameters, its training
  objective and the held-out errors beside VQF offline's;
* ``summary.json``: LOTO and in-sample mean and worst per benchmark, the chosen settings.

Usage (heavy: run niced): ``nice -n 10 .venv/bin/python scripts/tune_fusion.py
[--candidates 160] [--seed 18] [--phone-dir ../shared/data/phone_attitude]
[--broad-dir ../shared/data/broad]``
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import os
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import polars as pl  # noqa: E402
import yaml  # noqa: E402

REPO = Path(__file__).resolve().parents[1]

#: The search space: key -> (low, high, kind); "log" log-uniform, "lin" uniform, "bool".
SPACE: dict[str, tuple[float, float, str]] = {
    "gyro_noise_rad_s_sqrt_hz": (0.0007, 0.006, "log"),
    "gyro_bias_rw_rad_s2_sqrt_hz": (1e-6, 1e-4, "log"),
    "acc_lp_tau_s": (1.0, 6.0, "log"),
    "acc_noise_rad_sqrt_s": (0.004, 0.06, "log"),
    "acc_deviation_noise_rad_sqrt_s_per_mps2": (0.001, 0.05, "log0"),
    "heading_noise_deg_sqrt_s": (0.8, 8.0, "log"),
    "mag_gate_window_s": (0.3, 2.0, "log"),
    "mag_norm_gate_uT": (1.0, 6.0, "log"),
    "mag_dip_gate_deg": (1.5, 10.0, "log"),
    "mag_gate_max_factor": (1.0, 3.0, "lin"),
    "mag_soft_gate": (0, 1, "bool"),
    "rest_gyro_deg_s": (0.5, 3.0, "log"),
    "rest_bias_noise_deg_s_sqrt_s": (0.02, 1.0, "log"),
}


def draw(rng: np.random.Generator, centre: dict, local: bool) -> dict:
    """One random setting: every key of SPACE drawn, the rest as the centre.

    ``local``: the centre's value times ``exp(N(0, 0.4))`` (booleans flipped with
    probability 0.2), clipped to the range; else drawn over the whole range."""
    out = dict(centre)
    for key, (lo, hi, kind) in SPACE.items():
        c = centre[key]
        if kind == "bool":
            flip = rng.uniform() < (0.2 if local else 0.5)
            out[key] = (not c) if flip else bool(c)
        elif local:
            if kind == "log0" and c == 0:
                v = 0.0 if rng.uniform() < 0.5 else float(lo * math.exp(rng.uniform(0, 1.5)))
            elif kind == "lin":
                v = float(c + rng.normal(0.0, 0.15 * (hi - lo)))
            else:
                v = float(c * math.exp(rng.normal(0.0, 0.4)))
            out[key] = float(min(max(v, lo if not (kind == "log0" and v == 0) else 0.0), hi))
        elif kind == "lin":
            out[key] = float(rng.uniform(lo, hi))
        elif kind == "log0" and rng.uniform() < 0.3:
            out[key] = 0.0
        else:
            out[key] = float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
    return out


def prepare(phone_dir: Path, broad_dir: Path, calibration: dict) -> list[dict]:
    """Every training trial prepared once: name, benchmark, motion, input, truth."""
    from sightline.benchmarks import broad, phone

    trials = []
    for spec in phone.available_trials(phone_dir):
        if spec.split not in ("", "train", "training"):
            continue
        p = phone.prepare_trial(phone_dir, spec, calibration)
        trials.append(
            {
                "trial": spec.name,
                "benchmark": "phone",
                "motion": spec.motion,
                "x": p.x,
                "truth": p.q_truth,
                "scored": np.isfinite(p.q_truth).all(axis=1),
                "declination_deg": p.declination_deg,
            }
        )
    for path in sorted(broad_dir.glob("*.mat")):
        tr = broad.load_trial(path)
        trials.append(
            {
                "trial": tr.name,
                "benchmark": "broad",
                "motion": "",
                "x": broad.prepare_input(tr, calibration),
                "truth": tr.q_true,
                "scored": tr.movement,
                "declination_deg": 0.0,
            }
        )
    return trials


def score(trial: dict, method: str, fusion: dict, axis, max_el) -> dict:
    """Fuse one prepared trial with ``method`` and score it."""
    from sightline.benchmarks.broad import fuse_timed
    from sightline.benchmarks.metrics import orientation_errors, pointing_errors

    res, sec = fuse_timed(trial["x"], method, fusion, trial["declination_deg"])
    e = orientation_errors(res.q, trial["truth"], trial["scored"])
    a = pointing_errors(res.q, trial["truth"], trial["scored"], axis, max_el)
    return {
        "total_rmse_deg": e["total_rmse_deg"],
        "heading_rmse_deg": e["heading_rmse_deg"],
        "aim_azimuth_rmse_deg": a["aim_azimuth_rmse_deg"],
        "aim_azimuth_mean_deg": a["aim_azimuth_mean_deg"],
        "seconds": sec,
    }


def objective(scores: pl.DataFrame, centre: pl.DataFrame) -> pl.DataFrame:
    """Per candidate: mean total RMSE per benchmark over the centre's, summed."""
    mean = scores.group_by("candidate", "benchmark").agg(pl.col("total_rmse_deg").mean())
    ref = centre.group_by("benchmark").agg(pl.col("total_rmse_deg").mean().alias("ref"))
    return (
        mean.join(ref, on="benchmark")
        .with_columns((pl.col("total_rmse_deg") / pl.col("ref")).alias("ratio"))
        .group_by("candidate")
        .agg(pl.col("ratio").sum().alias("objective"), pl.len().alias("benchmarks"))
        .filter(pl.col("benchmarks") == centre["benchmark"].n_unique())
        .sort("objective", "candidate")
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--phone-dir", type=Path, default=REPO.parent / "shared/data/phone_attitude")
    ap.add_argument("--broad-dir", type=Path, default=REPO.parent / "shared/data/broad")
    ap.add_argument(
        "--candidates", type=int, default=160, help="random settings besides the centre"
    )
    ap.add_argument("--seed", type=int, default=18)
    ap.add_argument("--out", type=Path, default=REPO / "reports" / "benchmarks" / "tuning")
    args = ap.parse_args()
    config = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    fusion = copy.deepcopy(config["fusion"])
    bench = config["benchmarks"]
    axis, max_el = tuple(bench["pointing_axis"]), bench["aim_max_elevation_deg"]
    t0 = time.time()
    trials = prepare(args.phone_dir, args.broad_dir, config["calibration"])
    print(f"{len(trials)} trials prepared in {time.time() - t0:.0f} s", flush=True)

    from sightline.benchmarks.broad import warm_up

    warm_up(["smoother", "vqf_offline"], fusion)
    centre = dict(fusion["smoother"])
    rng = np.random.default_rng(args.seed)
    candidates = [centre] + [
        draw(rng, centre, i < args.candidates // 2) for i in range(args.candidates)
    ]
    rows = []
    vqf = {}
    for tr in trials:
        vqf[tr["trial"]] = score(tr, "vqf_offline", fusion, axis, max_el)
    for cid, cand in enumerate(candidates):
        cfg = {**fusion, "smoother": cand}
        for tr in trials:
            s = score(tr, "smoother", cfg, axis, max_el)
            rows.append(
                {
                    "candidate": cid,
                    "trial": tr["trial"],
                    "benchmark": tr["benchmark"],
                    "motion": tr["motion"],
                    **s,
                }
            )
        if cid % 10 == 0:
            print(f"candidate {cid}/{len(candidates) - 1} ({time.time() - t0:.0f} s)", flush=True)
    scores = pl.DataFrame(rows)
    args.out.mkdir(parents=True, exist_ok=True)
    keys = list(SPACE)
    pl.DataFrame(
        [{"candidate": i, **{k: c[k] for k in keys}} for i, c in enumerate(candidates)]
    ).write_csv(args.out / "candidates.csv")
    scores.write_csv(args.out / "scores.csv")

    folds = []
    for tr in trials:
        train = scores.filter(pl.col("trial") != tr["trial"])
        obj = objective(train, train.filter(pl.col("candidate") == 0))
        best = int(obj["candidate"][0])
        held = scores.filter((pl.col("trial") == tr["trial"]) & (pl.col("candidate") == best))
        row = held.row(0, named=True)
        folds.append(
            {
                "held_out_trial": tr["trial"],
                "benchmark": tr["benchmark"],
                "motion": tr["motion"],
                "candidate": best,
                "train_objective": float(obj["objective"][0]),
                "total_rmse_deg": row["total_rmse_deg"],
                "aim_azimuth_rmse_deg": row["aim_azimuth_rmse_deg"],
                "vqf_offline_total_rmse_deg": vqf[tr["trial"]]["total_rmse_deg"],
                "vqf_offline_aim_azimuth_rmse_deg": vqf[tr["trial"]]["aim_azimuth_rmse_deg"],
                **{k: candidates[best][k] for k in keys},
            }
        )
    folds_df = pl.DataFrame(folds)
    folds_df.write_csv(args.out / "folds.csv")
    overall = objective(scores, scores.filter(pl.col("candidate") == 0))
    chosen = int(overall["candidate"][0])

    def stats(df: pl.DataFrame, col: str = "total_rmse_deg") -> dict:
        out = {}
        for b in ("phone", "broad"):
            sel = df.filter(pl.col("benchmark") == b)
            ar = sel.filter(pl.col("motion") == "ar")
            out[b] = {
                "mean": float(sel[col].mean()),
                "worst": float(sel[col].max()),
                "ar_aim_azimuth_rmse": float(ar["aim_azimuth_rmse_deg"].mean())
                if ar.height
                else None,
            }
        return out

    vqf_df = pl.DataFrame(
        [
            {
                "trial": t["trial"],
                "benchmark": t["benchmark"],
                "motion": t["motion"],
                **vqf[t["trial"]],
            }
            for t in trials
        ]
    )
    summary = {
        "trials": len(trials),
        "candidates": len(candidates),
        "seed": args.seed,
        "loto": stats(folds_df),
        "in_sample_chosen": stats(scores.filter(pl.col("candidate") == chosen)),
        "centre": stats(scores.filter(pl.col("candidate") == 0)),
        "vqf_offline": stats(vqf_df),
        "chosen_candidate": chosen,
        "chosen": {k: candidates[chosen][k] for k in keys},
        "fold_choices": folds_df["candidate"]
        .value_counts()
        .sort("count", descending=True)
        .to_dicts(),
        "seconds_per_sample": {
            "smoother_chosen": float(
                scores.filter(pl.col("candidate") == chosen)["seconds"].sum()
                / sum(len(t["x"]["t_s"]) for t in trials)
            ),
            "vqf_offline": float(vqf_df["seconds"].sum() / sum(len(t["x"]["t_s"]) for t in trials)),
        },
    }
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2))
    print(json.dumps(summary, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
