"""Rule adapters of the fusion benchmarks -> ``reports/benchmarks/``.

* :func:`run` (rule ``broad_benchmark``): every BROAD trial of ``broad_dir`` -> ``broad.csv``
  (trial, method, total / heading / inclination RMSE, the aiming columns of the device
  ``pointing_axis``, samples_per_s; per trial and a ``mean`` row per method), ``broad.html``,
  ``broad.png`` (bar chart of the total RMSE).
* :func:`run_phone` (rule ``phone_benchmark``): every trial of the smartphone benchmark in
  ``phone_dir`` -> ``phone.csv`` (the same columns plus device, motion and disturbance; per
  trial, a mean row per motion group and ``all``), ``phone.html``, ``phone.png``.

``samples_per_s`` is a timing of this run and differs between runs; every other column is
deterministic.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import polars as pl

from sightline.adapters.common import param, stage_log
from sightline.benchmarks.broad import (
    MEAN_COLUMNS,
    available_peers,
    mean_rows,
    run_benchmark,
    warm_up,
)
from sightline.benchmarks.metrics import POINTING_COLUMNS
from sightline.errors import SightlineError
from sightline.report.figures import new_figure, save_figure
from sightline.report.tables import gt_table, write_csv, write_html_page

COLUMNS = [
    "trial",
    "method",
    "total_rmse_deg",
    "heading_rmse_deg",
    "inclination_rmse_deg",
    *POINTING_COLUMNS,
    "samples_per_s",
]
#: Columns of phone.csv.
PHONE_COLUMNS = [
    "trial",
    "device",
    "motion",
    "disturbed",
    *COLUMNS[1:-1],
    "heading_coverage_2sigma",
    "magnetic_disturbance_deg",
    "heading_prior_deg",
    COLUMNS[-1],
]

#: The columns of phone.csv that broad.csv does not have (averaged in the mean rows too).
PHONE_EXTRA = ("heading_coverage_2sigma", "magnetic_disturbance_deg", "heading_prior_deg")
#: Decimals of the HTML tables.
DECIMALS = {c: 3 for c in MEAN_COLUMNS} | {
    "samples_per_s": 0,
    "aim_fraction": 2,
    "heading_coverage_2sigma": 2,
    "magnetic_disturbance_deg": 2,
    "heading_prior_deg": 2,
}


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
            tuple(bench["pointing_axis"]),
            bench["aim_max_elevation_deg"],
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
            METRIC_NOTE,
            aim_note(bench),
            "Our methods run on the calibrate stage's output (config section calibration) as in "
            "the pipeline; report_ekf_report_filters adds the report's 0.001 Hz gyroscope "
            "high-pass. "
            "Peers run on the raw streams with default settings.",
            f"Best of our methods: {best['method']}, mean total RMSE "
            f"{best['total_rmse_deg']:.3f} deg.",
            TIMING_NOTE,
        ]
        per_trial = pl.DataFrame(rows).select(COLUMNS)
        write_html_page(
            output.html,
            "BROAD benchmark",
            [
                gt_table(
                    pl.DataFrame(means).select(COLUMNS[1:]), "Mean over the trials", None, DECIMALS
                ),
                gt_table(per_trial, "Per trial", None, DECIMALS),
            ],
            notes,
            [Path(output.png).name],
        )


METRIC_NOTE = (
    "Metric: e = q_est * conj(q_true); total 2 acos|e_w|, heading 2 atan|e_z/e_w|, "
    "inclination 2 acos sqrt(e_w^2 + e_z^2); RMS over the scored samples with finite truth, "
    "degrees, no heading offset removed."
)
TIMING_NOTE = (
    "samples_per_s: the whole fusion call, timed in this run (machine- and load-dependent; "
    "the only column that differs between runs)."
)


def aim_note(bench) -> str:
    """What the aiming columns are, for the page notes."""
    return (
        f"Aiming: the azimuth / elevation of the device axis {list(bench['pointing_axis'])} "
        f"over the samples where it is within {bench['aim_max_elevation_deg']:g} deg of "
        "horizontal under the truth (aim_fraction of them): aim_azimuth_rmse_deg, "
        "aim_azimuth_mean_deg (signed mean, estimate - truth: the recording's heading bias), "
        "aim_azimuth_std_deg (the noise about that mean), aim_elevation_rmse_deg; NaN "
        "without such samples."
    )


def run_phone(input, output, params, wildcards, log) -> None:
    """Rule ``phone_benchmark``."""
    from sightline.benchmarks.phone import OWN, available_trials, prepare_trial, run_methods

    with stage_log(log, "phone_benchmark") as logger:
        bench = dict(param(params, "benchmarks"))
        fusion = dict(param(params, "fusion"))
        calibration = dict(param(params, "calibration"))
        root = bench["phone_dir"]
        specs = available_trials(root)
        if not specs:
            raise SightlineError(f"benchmarks.phone_dir {root}: no trial with its files")
        peers = available_peers(bench["peers"])
        axis = tuple(float(v) for v in bench["pointing_axis"])
        warm_up(bench["methods"], fusion)
        rows = []
        skipped: list[str] = []
        for spec in specs:
            try:
                prepared = prepare_trial(root, spec, calibration)
                trial_rows = run_methods(
                    prepared,
                    bench["methods"],
                    fusion,
                    peers,
                    bool(bench["peers"].get("phone_own", True)),
                    axis,
                    bench["aim_max_elevation_deg"],
                    param(params, "uncertainty", None),
                )
            except SightlineError as exc:  # a bad trial is reported, the others are scored
                skipped.append(f"{spec.name}: {exc}")
                logger.warning("trial %s not scored: %s", spec.name, exc)
                continue
            for row in trial_rows:
                rows.append(row)
                logger.info(
                    "%s %s: %.3f deg total, %.3f deg aiming azimuth",
                    spec.name,
                    row["method"],
                    row["total_rmse_deg"],
                    row["aim_azimuth_rmse_deg"],
                )
        if not rows:
            raise SightlineError(f"benchmarks.phone_dir {root}: no trial could be scored")
        table = phone_table(rows)
        write_csv(table, output.csv)
        bar_chart(
            table.filter(pl.col("trial") == "mean")
            .with_columns(pl.col("motion").alias("trial"))
            .select(COLUMNS),
            output.png,
            "Smartphones: total orientation error by motion (mean over trials)",
        )
        means = table.filter((pl.col("trial") == "mean") & (pl.col("motion") == "all"))
        ours = means.filter(pl.col("method").is_in(list(bench["methods"])))
        best = ours.sort("total_rmse_deg").row(0, named=True) if ours.height else None
        notes = [
            f"{len(specs)} trial(s) from {root}: T. Michel, H. Fourati, P. Geneves, N. Layaida, "
            "'On Attitude Estimation with Smartphones', PerCom 2017 "
            "(github.com/tyrex-team/benchmarks-attitude-smartphones, CeCILL 2.1). Real phones "
            "against Qualisys optical motion capture; truth in [0, 120] s, NaN frames and the "
            "hand-marked bad intervals not scored.",
            METRIC_NOTE,
            aim_note(bench),
            "Every method gets the same input: the phone's raw streams calibrated by the "
            "project's own calibration code from the trial's calibration recordings "
            "(gyroscope bias from calib_gyr's still span, hard/soft iron from calib_mag's "
            "ellipsoid fit), then the calibrate stage (config section calibration). Our "
            "methods run through sightline.fusion.fuse with the config; peers at their "
            "defaults; both turned to true north by the WMM declination at Grenoble on "
            f"2016-05-31. {OWN}: the phone's own orientation (Android rotation vector, iOS "
            "CoreMotion attitude) as logged, turned to true north.",
            *(
                [
                    f"Best of our methods: {best['method']}, mean total RMSE "
                    f"{best['total_rmse_deg']:.3f} deg."
                ]
                if best
                else []
            ),
            "magnetic_disturbance_deg: the heading-error scale of the calibrated field's norm "
            "and dip (under that method's orientation) against the World Magnetic Model; "
            "heading_prior_deg: the heading-bias prior the project's 95 % ellipse would give "
            "that recording (config metrics.uncertainty; docs/fusion.md 'The heading prior'); "
            "heading_coverage_2sigma: the share of samples whose heading error is within twice "
            "the method's own heading sigma (methods with a covariance).",
            TIMING_NOTE,
            *[f"Not scored: {line}" for line in skipped],
        ]
        write_html_page(
            output.html,
            "Smartphone attitude benchmark",
            [
                gt_table(means.select(COLUMNS[1:]), "Mean over all trials", None, DECIMALS),
                gt_table(
                    table.filter(pl.col("trial") == "mean")
                    .select(["motion", *COLUMNS[1:]])
                    .sort("motion", "method", maintain_order=True),
                    "Mean per motion group",
                    None,
                    DECIMALS,
                ),
                gt_table(
                    table.filter(pl.col("trial") != "mean").select(PHONE_COLUMNS),
                    "Per trial",
                    None,
                    DECIMALS,
                ),
            ],
            notes,
            [Path(output.png).name],
        )


def phone_table(rows) -> pl.DataFrame:
    """phone.csv: the per-trial rows, then a mean row per motion group and method, then the
    mean over all trials (``trial = mean``, ``motion = all``)."""
    motions = list(dict.fromkeys(r["motion"] for r in rows))
    means = []
    for motion in [*motions, "all"]:
        sel = [r for r in rows if motion == "all" or r["motion"] == motion]
        for m in mean_rows(sel, columns=[*MEAN_COLUMNS, *PHONE_EXTRA]):
            means.append({**m, "device": "", "motion": motion, "disturbed": None})
    frame = pl.DataFrame(rows + means, infer_schema_length=None)
    return frame.select(PHONE_COLUMNS)


def bar_chart(table: pl.DataFrame, path, title: str = "BROAD: total orientation error") -> None:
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
    ax.set_title(title)
    ax.grid(axis="y", alpha=0.3, which="both")
    ax.legend(fontsize=8)
    save_figure(fig, path)
