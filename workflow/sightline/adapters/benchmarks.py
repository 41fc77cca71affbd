"""Rule adapter of the BROAD benchmark: every trial of ``broad_dir`` -> ``reports/benchmarks/``.

Writes ``broad.csv`` (trial, method, total_rmse_deg, heading_rmse_deg, inclination_rmse_deg,
samples_per_s; per trial and a ``mean`` row per method), ``broad.html`` and ``broad.png``
(bar chart of the total RMSE). ``samples_per_s`` is a timing of this run and differs between
runs; every other column is deterministic.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import polars as pl

from sightline.adapters.common import param, stage_log
from sightline.benchmarks.broad import available_peers, mean_rows, run_benchmark
from sightline.report.figures import new_figure, save_figure
from sightline.report.tables import gt_table, write_csv, write_html_page

COLUMNS = [
    "trial",
    "method",
    "total_rmse_deg",
    "heading_rmse_deg",
    "inclination_rmse_deg",
    "samples_per_s",
]


def run(input, output, params, wildcards, log) -> None:
    """Rule ``broad_benchmark``."""
    with stage_log(log, "broad") as logger:
        bench = dict(param(params, "benchmarks"))
        fusion = dict(param(params, "fusion"))
        calibration = dict(param(params, "calibration"))
        paths = sorted(str(p) for p in input.trials)
        peers = available_peers(bench["peers"])
        missing = sorted(set(k for k, v in bench["peers"].items() if v) - set(peers))
        if missing:
            logger.warning("peers not installed, skipped: %s", missing)
        rows = run_benchmark(
            paths,
            bench["methods"],
            fusion,
            calibration,
            peers,
            bench["report_filters_variant"],
            bench["declination_deg"],
            logger.info,
        )
        means = mean_rows(rows)
        table = pl.DataFrame(rows + means).select(COLUMNS)
        write_csv(table, output.csv)
        bar_chart(table, output.png)
        best = min(
            (r for r in means if r["method"] in bench["methods"]), key=lambda r: r["total_rmse_deg"]
        )
        notes = [
            f"{len(paths)} BROAD trial(s) from {bench['broad_dir']} (Laidig, Caruso, Cereatti, "
            "Seel, "
            "'BROAD - A Benchmark for Robust Inertial Orientation Estimation', Data 6(7):72, 2021; "
            "CC BY 4.0).",
            "Metric: e = q_est * conj(q_true); total 2 acos|e_w|, heading 2 atan|e_z/e_w|, "
            "inclination 2 acos sqrt(e_w^2 + e_z^2); RMS over the movement samples with finite "
            "truth, degrees, no heading offset removed.",
            "Our methods run on the calibrate stage's output (config section calibration) as in "
            "the pipeline; report_ekf_report_filters adds the report's 0.001 Hz gyroscope "
            "high-pass. "
            "Peers run on the raw streams with default settings.",
            f"Best of our methods: {best['method']}, mean total RMSE "
            f"{best['total_rmse_deg']:.3f} deg.",
            "samples_per_s: the fusion call alone, timed in this run (machine- and load-dependent; "
            "the only column that differs between runs).",
        ]
        per_trial = pl.DataFrame(rows).select(COLUMNS)
        write_html_page(
            output.html,
            "BROAD benchmark",
            [
                gt_table(
                    pl.DataFrame(means).select(COLUMNS[1:]),
                    "Mean over the trials",
                    decimals={
                        "samples_per_s": 0,
                        "total_rmse_deg": 3,
                        "heading_rmse_deg": 3,
                        "inclination_rmse_deg": 3,
                    },
                ),
                gt_table(
                    per_trial,
                    "Per trial",
                    decimals={
                        "samples_per_s": 0,
                        "total_rmse_deg": 3,
                        "heading_rmse_deg": 3,
                        "inclination_rmse_deg": 3,
                    },
                ),
            ],
            notes,
            [Path(output.png).name],
        )


def bar_chart(table: pl.DataFrame, path) -> None:
    """Grouped bars of the total RMSE per trial (and the mean) and method, log scale."""
    trials = list(dict.fromkeys(table["trial"].to_list()))
    methods = list(dict.fromkeys(table["method"].to_list()))
    fig, ax = new_figure(max(7.0, 1.6 * len(trials) + 2), 4.8)
    width = 0.8 / len(methods)
    x = np.arange(len(trials))
    for i, m in enumerate(methods):
        vals = []
        for tr in trials:
            sel = table.filter((pl.col("trial") == tr) & (pl.col("method") == m))
            vals.append(sel["total_rmse_deg"][0] if sel.height else np.nan)
        ax.bar(x + (i - (len(methods) - 1) / 2) * width, vals, width, label=m)
    ax.set_xticks(x, [t.replace("_", " ") for t in trials], rotation=20, ha="right", fontsize=8)
    ax.set_yscale("log")
    ax.set_ylabel("total RMSE (deg, log scale)")
    ax.set_title("BROAD: total orientation error")
    ax.grid(axis="y", alpha=0.3, which="both")
    ax.legend(fontsize=8)
    save_figure(fig, path)
