#!/usr/bin/env python
"""Coverage of the 95 % ellipse of the mean estimate on simulated sessions.

Writes ``--sessions`` short field tests with the project's simulator
(:func:`sightline.simulate.simulate_session`), of varied geometry: observer distances 30 m to
1 km, intersection angles 60-150 degrees, tripod, hand-held and walking observers, two and
three observers, each recording with its own seed (none of the bundled sessions' seeds). They
run through the pipeline (Snakemake, in a temporary copy of the repository, with the bundled
calibration sessions) to ``reports/field_tests/summary.csv``; then, per session and method
(joint observer set, GPS positions), the script checks whether the simulated target lies
inside the 95 % ellipse of ``metrics.csv``.

The priors of ``metrics.uncertainty`` are the config's: nothing here is fitted to these
sessions.

Usage::

    .venv/bin/python scripts/ellipse_coverage.py [--sessions 40] [--cores 2]
        [--duration-s 20] [--seed 70000] [--out reports/ellipse_coverage] [--keep DIR]
    .venv/bin/python scripts/ellipse_coverage.py --from-sessions OUT/sessions.csv --out OUT

Writes ``<out>/sessions.csv`` (one row per session and method) and ``<out>/coverage.md`` (the
table: coverage with its Clopper-Pearson 95 % interval (a session without an ellipse is a
miss), median semi-axes, and the factor the
ellipses would need for exactly 95 % coverage); prints the table.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl
from scipy import stats

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "workflow"))

from sightline.field.estimate import ELLIPSE_PROB, ellipse_scale  # noqa: E402
from sightline.simulate import simulate_session, validate_scenario  # noqa: E402

COPY_ITEMS = ("Snakefile", "config", "profiles", "workflow", "data", "pyproject.toml")
CALIBRATION = {"magnetometer": "mag_sweep_clean", "gyroscope": "gyro_stationary"}
SITE = {"lat": 42.4890544777778, "lon": -71.8867415611111, "alt_m": 611.0}
DISTANCES_M = (30.0, 100.0, 300.0, 1000.0)
ANGLES_DEG = (60.0, 90.0, 120.0, 150.0)
MOTIONS = ("tripod", "hand", "walk")


def design(i: int) -> dict:
    """Geometry of session ``i``: every distance x angle pair once in 16, motions in turn."""
    return {
        "distance_m": DISTANCES_M[i % 4],
        "angle_deg": ANGLES_DEG[(i // 4) % 4],
        "motion": MOTIONS[i % 3],
        "n_obs": 2 if (i // 2) % 2 == 0 else 3,
        "base_bearing_deg": float((37 * i) % 360),
    }


def scenario(i: int, d: dict, seed: int, duration_s: float) -> dict:
    """The simulator scenario of session ``i`` (observer A walks in the walking sessions)."""
    names = "ABC"[: d["n_obs"]]
    bearings = [d["base_bearing_deg"], d["base_bearing_deg"] + d["angle_deg"]]
    bearings.append(d["base_bearing_deg"] + 0.5 * d["angle_deg"])  # C between A and B
    scale = [1.0, 0.9, 1.1]
    recs = {}
    for k, name in enumerate(names):
        motion = d["motion"] if d["motion"] != "walk" else ("walk" if k == 0 else "hand")
        rec = {
            "seed": seed + 10 * i + k,
            "log": f"{name}.txt.gz",
            "motion": motion,
            "pointing_axis": [0, 0, -1],
            "distance_m": round(d["distance_m"] * scale[k], 3),
            "bearing_deg": bearings[k] % 360.0,
            "duration_s": duration_s,
        }
        if motion == "walk":
            rec["toward"] = {"distance_m": rec["distance_m"], "bearing_deg": bearings[1] % 360.0}
        recs[name] = rec
    return {
        "session": f"cov_{i:03d}",
        "kind": "field_test",
        "description": f"SIMULATED coverage session {i}: {d}",
        "date": "2018-08-20",
        "site": SITE,
        "target_height_m": 1.524,
        "declination": "wmm",
        "pairing": "elapsed",
        "calibration": CALIBRATION,
        "window_s": [4.0, duration_s - 2.0],
        "recordings": recs,
    }


def prepare(work: Path, n: int, seed: int, duration_s: float) -> pl.DataFrame:
    """Copy the pipeline, the calibration sessions and ``n`` simulated sessions into ``work``."""
    for item in COPY_ITEMS:
        src = REPO / item
        if src.is_dir():
            shutil.copytree(src, work / item, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy2(src, work / item)
    for cal in CALIBRATION.values():
        shutil.copytree(REPO / "raw" / cal, work / "raw" / cal)
    rows = []
    for i in range(n):
        d = design(i)
        spec = validate_scenario(scenario(i, d, seed, duration_s))
        simulate_session(spec, work / "raw" / spec["session"], work / "truth" / f"{i}.json")
        rows.append({"session": spec["session"], **d})
    return pl.DataFrame(rows)


def run_pipeline(work: Path, cores: int) -> float:
    """Snakemake to the field summary in ``work``; wall seconds."""
    cmd = [str(REPO / ".venv" / "bin" / "snakemake"), "--cores", str(cores)]
    cmd.append("reports/field_tests/summary.csv")
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=work, capture_output=True, text=True)
    if proc.returncode != 0:
        sys.stderr.write((proc.stdout + proc.stderr)[-6000:])
        raise SystemExit(f"snakemake failed with exit code {proc.returncode}")
    return time.perf_counter() - t0


def outcomes(work: Path, sessions: pl.DataFrame) -> pl.DataFrame:
    """One row per session and method: the error, the ellipse and whether it holds the truth."""
    rows = []
    for s in sessions.iter_rows(named=True):
        m = pl.read_csv(work / "reports" / "field_tests" / s["session"] / "metrics.csv")
        jset = "+".join("ABC"[: s["n_obs"]])
        sel = m.filter((pl.col("set_id") == jset) & (pl.col("positions") == "gps"))
        for r in sel.iter_rows(named=True):
            err = (r["error_e_m"], r["error_n_m"])
            a, b, az = r["ellipse95_a_m"], r["ellipse95_b_m"], r["ellipse95_azimuth_deg"]
            e = np.asarray(err, float)
            scale = ellipse_scale(e, a, b, az)  # the growth this ellipse needs to reach the truth
            has_ellipse = bool(np.isfinite(scale))
            if not has_ellipse:  # no estimate, or under 3 included epochs: no ellipse to hold it
                scale = float("inf")
            rows.append(
                {
                    **s,
                    "method": r["method"],
                    "n_epochs": r["n_epochs"],
                    "error_m": float(np.hypot(*e)),
                    "ellipse95_a_m": a,
                    "ellipse95_b_m": b,
                    "ellipse95_azimuth_deg": az,
                    "sigma_scatter_m": r["sigma_scatter_m"],
                    "sigma_position_bias_m": r["sigma_position_bias_m"],
                    "sigma_heading_bias_m": r["sigma_heading_bias_m"],
                    "ellipse95_dof": r["ellipse95_dof"],
                    "scatter_batches": r["scatter_batches"],
                    "scale_to_truth": scale,
                    "ellipse": has_ellipse,
                    "inside": scale <= 1.0,
                }
            )
    return pl.DataFrame(rows)


def clopper_pearson(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """Exact binomial interval of a proportion ``k / n``."""
    lo = stats.beta.ppf((1 - level) / 2, k, n - k + 1) if k > 0 else 0.0
    hi = stats.beta.ppf(1 - (1 - level) / 2, k + 1, n - k) if k < n else 1.0
    return float(lo), float(hi)


def scale_quantile(scale: np.ndarray, level: float = ELLIPSE_PROB) -> float:
    """The ``level`` quantile (linear) of the scales to the truth; infinite when it interpolates
    towards a session without an ellipse (infinite scale)."""
    with np.errstate(invalid="ignore"):
        q = float(np.quantile(scale, level))
    return float("inf") if np.isnan(q) else q


def table(res: pl.DataFrame, by: str) -> pl.DataFrame:
    """Coverage per value of ``by``: sessions, inside, fraction, interval, medians."""
    rows = []
    for key, g in res.group_by(by, maintain_order=True):
        k, n = int(g["inside"].sum()), g.height
        est = g.filter(pl.col("ellipse"))  # the medians: of the sessions with an ellipse
        lo, hi = clopper_pearson(k, n)
        rows.append(
            {
                by: key[0],
                "sessions": n,
                "no_ellipse": int((~g["ellipse"]).sum()),
                "inside": k,
                "coverage": k / n,
                "ci95_low": lo,
                "ci95_high": hi,
                "median_a_m": float(est["ellipse95_a_m"].median()),
                "median_b_m": float(est["ellipse95_b_m"].median()),
                "median_error_m": float(est["error_m"].median()),
                "scale_for_95": scale_quantile(g["scale_to_truth"].to_numpy()),
            }
        )
    return pl.DataFrame(rows).sort(by)


def markdown(df: pl.DataFrame) -> str:
    head = "| " + " | ".join(df.columns) + " |"
    sep = "|" + "---|" * len(df.columns)
    body = [
        "| " + " | ".join(f"{v:.3g}" if isinstance(v, float) else str(v) for v in row) + " |"
        for row in df.iter_rows()
    ]
    return "\n".join([head, sep, *body])


def report(res: pl.DataFrame, run: str) -> str:
    """The coverage tables (markdown) of the outcomes ``res``; ``run`` says where they come from."""
    parts = [
        f"Coverage of the {ELLIPSE_PROB:.0%} ellipse of the mean estimate, joint observer set, "
        f"GPS positions: {run}. A session without an ellipse (`no_ellipse`: no estimate, or "
        "fewer than 3 included epochs) counts as a miss. `scale_for_95`: the factor the "
        "ellipses would need for exactly 95 % coverage (1 = just right, below 1 = larger "
        "than needed).",
        "",
        markdown(table(res, "method")),
    ]
    first = res.filter(pl.col("method") == res["method"][0])
    for by in ("motion", "distance_m", "angle_deg", "n_obs"):
        parts += ["", f"By {by} (method {res['method'][0]}):", "", markdown(table(first, by))]
    return "\n".join(parts) + "\n"


def work_folder(keep: Path | None, prefix: str) -> tuple[Path, Any]:
    """The folder to work in: ``keep`` (made new, kept afterwards) or a temporary one; and the
    ``TemporaryDirectory`` to clean up (None when kept)."""
    if keep:
        keep.mkdir(parents=True, exist_ok=False)
        return keep, None
    tmp = tempfile.TemporaryDirectory(prefix=prefix)
    return Path(tmp.name), tmp


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sessions", type=int, default=40)
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--duration-s", type=float, default=20.0)
    ap.add_argument("--seed", type=int, default=70000, help="first recording seed")
    ap.add_argument("--out", type=Path, default=REPO / "reports" / "ellipse_coverage")
    ap.add_argument("--keep", type=Path, default=None, help="work folder to keep")
    ap.add_argument(
        "--from-sessions",
        type=Path,
        default=None,
        help="rebuild the tables from a sessions.csv of an earlier run (no simulation)",
    )
    args = ap.parse_args()
    if args.from_sessions:
        res = pl.read_csv(args.from_sessions)
        if "ellipse" not in res.columns:  # written before the column existed
            ok = res["scale_to_truth"].is_finite()
            res = res.with_columns(
                ellipse=ok, scale_to_truth=pl.when(ok).then("scale_to_truth").otherwise(np.inf)
            )
        text = report(res, f"from {args.from_sessions}")
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "coverage.md").write_text(text)
        print(text)
        return 0
    work, tmp = work_folder(args.keep, "sightline_coverage_")
    t0 = time.perf_counter()
    sessions = prepare(work, args.sessions, args.seed, args.duration_s)
    t_sim = time.perf_counter() - t0
    t_run = run_pipeline(work, args.cores)
    res = outcomes(work, sessions)
    args.out.mkdir(parents=True, exist_ok=True)
    res.write_csv(args.out / "sessions.csv")
    run = (
        f"{args.sessions} simulated sessions of {args.duration_s:g} s (seeds from {args.seed}); "
        f"simulation {t_sim:.0f} s, pipeline {t_run:.0f} s on {args.cores} cores"
    )
    text = report(res, run)
    (args.out / "coverage.md").write_text(text)
    print(text)
    if tmp is not None:
        tmp.cleanup()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
