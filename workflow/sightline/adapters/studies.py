"""Adapters of the Monte Carlo study rules (report Chapter 5): run an engine of
:mod:`sightline.studies` with the rule's parameters, write the Parquet twin with provenance,
the CSV + HTML tables and the figures under ``reports/simulations/``.

Every ``run_*`` takes Snakemake's ``(input, output, params, log)``; outputs are addressed by
name (see ``workflow/rules/studies.smk``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl
import yaml

from sightline.adapters.common import param, relpath, stage_log
from sightline.errors import ConfigError
from sightline.provenance import write_parquet
from sightline.report.tables import gt_table, write_csv, write_html_page
from sightline.studies import efficiency as eff
from sightline.studies import mc2d, mc3d, plots

#: Columns shown in the HTML twins (the CSVs carry every column).
_RADIAL = ["n", "n_excluded", "mean_radial_m", "rms_m", "median_radial_m", "cep95_m"]


def _inputs(input_: Any) -> list[str]:
    return [str(p) for p in (list(input_) if input_ else [])]


def _page(
    html: str,
    title: str,
    tables: Sequence[tuple[pl.DataFrame, str]],
    notes: Sequence[str],
    images: Sequence[str],
) -> None:
    gts = [gt_table(df, t, decimals=4) for df, t in tables]
    write_html_page(html, title, gts, notes, [relpath(p, html) for p in images])


# --------------------------------------------------------------------------------------------
# 2-D studies
# --------------------------------------------------------------------------------------------


def run_mc2d_static(input, output, params, log) -> None:  # noqa: A002
    """Section 5.1.1: ``mc2d_static`` table, cloud and histograms (Figures 5-4..5-9)."""
    p = dict(param(params, "study"))
    with stage_log(log, "mc2d_static") as logger:
        df, samples = mc2d.mc2d_static(p)
        df = df.with_columns((pl.col("n_behind") + pl.col("n_parallel")).alias("n_excluded"))
        write_parquet(df, output.parquet, "mc2d_static", p, _inputs(input))
        write_csv(df, output.csv)
        target = np.asarray(p["target_m"], float)
        st = samples["static"]
        plots.cloud_2d(st, target, output.cloud, "Static scenario: intersection cloud (Fig. 5-4)")
        plots.histogram_fit(
            st[:, 0] + target[0],
            output.x_hist,
            "Intersection x (Fig. 5-5)",
            "x, m",
            "normal",
            p["histogram_bins"],
        )
        plots.histogram_fit(
            st[:, 1] + target[1],
            output.y_hist,
            "Intersection y (Fig. 5-6)",
            "y, m",
            "normal",
            p["histogram_bins"],
        )
        labels = {
            "static": (output.radial_hist, "Radial error, static scenario (Fig. 5-7)"),
            "zero_orientation": (
                output.radial_zero_orientation,
                "Radial error, no orientation error (Fig. 5-8)",
            ),
            "zero_orientation_90deg": (
                output.radial_zero_orientation_90deg,
                "Radial error, no orientation error, 90 deg between observers (Fig. 5-9)",
            ),
        }
        for name, (path, title) in labels.items():
            plots.histogram_fit(
                np.linalg.norm(samples[name], axis=1),
                path,
                title,
                "radial error (Eq. 5-1), m",
                "rayleigh",
                p["histogram_bins"],
            )
        show = df.select(
            "variant",
            "sigma_heading_deg",
            "n",
            "n_excluded",
            "sigma_x_m",
            "sigma_x_se_m",
            "sigma_y_m",
            "sigma_y_se_m",
            "sigma_m",
            "sigma_predicted_m",
            "crlb_rmse_m",
            "mean_radial_m",
            "median_radial_m",
            "cep95_m",
            "ks_normal_x",
            "ks_normal_y",
            "ks_rayleigh",
        )
        _page(
            output.html,
            "2-D static scenario Monte Carlo (report Section 5.1.1)",
            [(show, "Intersection cloud statistics")],
            [
                f"{p['iterations']} draws, seed {p['seed']}; position noise "
                f"{p['sigma_position_m']} m "
                f"per axis, heading noise {p['sigma_heading_deg']} deg (0 in the zero-orientation "
                "variants). sigma: standard deviation about the cloud mean (report's definition); "
                "sigma_m = sqrt(sigma_x^2 + sigma_y^2); mean_radial_m: the report's 'RMS error' "
                "d of Eq. 5-1, averaged. *_se_m: Monte Carlo standard errors. ks_*: Kolmogorov-"
                "Smirnov distance to the fitted Gaussian / Rayleigh distribution.",
                "sigma_predicted_m: first-order (Jacobian) propagation; crlb_rmse_m: Cramer-Rao "
                "bound (identical for two observers in 2-D: the intersection is efficient to "
                "first order).",
            ],
            [
                output.cloud,
                output.x_hist,
                output.y_hist,
                output.radial_hist,
                output.radial_zero_orientation,
                output.radial_zero_orientation_90deg,
            ],
        )
        logger.info("mc2d_static: %d variants, %d draws", df.height, p["iterations"])


def run_mc2d_distance(input, output, params, log) -> None:  # noqa: A002
    """Section 5.1.2: the twelve runs, the position-error bias and its share (Figs 5-13..5-16)."""
    p = dict(param(params, "study"))
    with stage_log(log, "mc2d_distance") as logger:
        runs, bias = mc2d.mc2d_distance(p)
        runs = runs.with_columns((pl.col("n_behind") + pl.col("n_parallel")).alias("n_excluded"))
        write_parquet(runs, output.parquet, "mc2d_distance", p, _inputs(input))
        write_parquet(bias, output.bias_parquet, "mc2d_distance", p, _inputs(input))
        write_csv(runs, output.csv)
        write_csv(bias, output.bias_csv)
        first = [int(p["figure_5_13_run"])]
        plots.distance_lines(
            runs, output.fig_first, "Distance vs mean radial error (Fig. 5-13)", first
        )
        plots.distance_lines(
            runs,
            output.fig_all,
            "Distance vs mean radial error, all runs (Fig. 5-14)",
            sorted(set(runs["run"].to_list())),
        )
        plots.bias_lines(
            bias,
            "bias_m",
            output.fig_bias,
            "Mean radial error position bias (Fig. 5-15)",
            "bias, m",
        )
        plots.bias_lines(
            bias,
            "share",
            output.fig_share,
            "Position bias share of the mean radial error (Fig. 5-16)",
            "share of the total",
        )
        at = sorted({float(runs["distance_m"].min()), 500.0, float(runs["distance_m"].max())})
        show = runs.filter(pl.col("distance_m").is_in(at)).select(
            "run", "sigma_position_m", "sigma_heading_deg", "distance_m", *_RADIAL, "crlb_rmse_m"
        )
        _page(
            output.html,
            "2-D varying distance Monte Carlo (report Section 5.1.2)",
            [
                (show, "Runs of Figure 5-12 (selected distances; all in mc2d_distance.csv)"),
                (
                    bias.filter(pl.col("distance_m").is_in(at)),
                    "Position-error bias (all in mc2d_distance_bias.csv)",
                ),
            ],
            [
                "bias_m = mean radial error of a run with position noise minus that of the run "
                "with "
                "~0 position noise and the same heading noise; the two runs share their draws "
                "(common random numbers), so bias_se_m is the SE of a paired difference.",
            ],
            [output.fig_first, output.fig_all, output.fig_bias, output.fig_share],
        )
        logger.info("mc2d_distance: %d rows", runs.height)


def run_angle_sweep_2d(input, output, params, log) -> None:  # noqa: A002
    """Section 5.1.3: ``angle_sweep_2d`` and Figures 5-19..5-22."""
    p = dict(param(params, "study"))
    with stage_log(log, "angle_sweep_2d") as logger:
        df = mc2d.angle_sweep_2d(p)
        write_parquet(df, output.parquet, "angle_sweep_2d", p, _inputs(input))
        write_csv(df, output.csv)
        plots.variant_sweep_figures(
            df,
            "distance_m",
            [
                (v, path, f"Mean radial error, {v.replace('_', ' ')} (Fig. {fig})")
                for v, path, fig in (
                    ("both", output.fig_both, "5-19"),
                    ("position_only", output.fig_position, "5-20"),
                    ("orientation_only", output.fig_orientation, "5-21"),
                )
            ],
            (
                "orientation_only",
                "position_only",
                output.fig_compare,
                "Only position error (bold) and only orientation error (Fig. 5-22)",
                "position error only",
            ),
            "angle between observers, deg",
        )
        show = df.filter(
            pl.col("angle_deg").is_in([30.0, 60.0, 90.0, 120.0, 150.0])
            & pl.col("distance_m").is_in([25.0, 100.0, 250.0, 350.0])
        ).select(
            "variant", "distance_m", "angle_deg", *_RADIAL, "crlb_mean_radial_m", "crlb_rmse_m"
        )
        _page(
            output.html,
            "2-D distance and angle sweep (report Section 5.1.3, Appendix C)",
            [(show, "Selected rows (all in angle_sweep_2d.csv)")],
            [
                "mean_radial_m is the report's 'mean RMS error' (mean of Eq. 5-1). Dashed "
                "lines: the "
                "mean radial error of a Gaussian estimator at the Cramer-Rao bound. n_excluded: "
                "solutions behind an observer or from parallel lines, left out of the statistics.",
            ],
            [output.fig_both, output.fig_position, output.fig_orientation, output.fig_compare],
        )
        logger.info(
            "angle_sweep_2d: %d rows, %d excluded draws", df.height, int(df["n_excluded"].sum())
        )


def run_covariance_mapping(input, output, params, log) -> None:  # noqa: A002
    """Section 5.1.4 and its 3-D form: Monte Carlo vs first-order covariance."""
    p = dict(param(params, "study"))
    with stage_log(log, "covariance_mapping") as logger:
        sweep = pl.read_parquet(input.sweep)
        cm = mc2d.covariance_mapping_2d(sweep, p["exclude_distances_m"])
        cm3 = mc3d.covariance_mapping_3d(
            pl.read_parquet(input.static3d), pl.read_parquet(input.moving)
        )
        write_parquet(cm, output.parquet, "covariance_mapping", p, _inputs(input))
        write_parquet(cm3, output.parquet_3d, "covariance_mapping", p, _inputs(input))
        write_csv(cm, output.csv)
        write_csv(cm3, output.csv_3d)
        plots.heatmap(
            cm,
            "sigma_predicted_m",
            output.fig_predicted,
            "Expected (first-order) sigma (Fig. 5-23)",
            "sigma, m",
        )
        plots.heatmap(
            cm,
            "diff_m",
            output.fig_diff,
            "Actual - expected sigma (Fig. 5-24)",
            "sigma difference, m",
            diverging=True,
        )
        mv = cm3.filter(pl.col("study") == "mc3d_moving")
        plots.sweep_lines(
            mv,
            "angle_deg",
            "radius_m",
            "rel_diff",
            output.fig_3d,
            "3-D: (Monte Carlo - first-order) / first-order sigma",
            "angle between observers, deg",
            "relative difference",
            bound=None,
        )
        inr = cm.filter(pl.col("in_paper_range"))
        notes = [
            f"2-D: diff_m = sigma_mc - sigma_predicted ranges from {inr['diff_m'].min():.4f} to "
            f"{inr['diff_m'].max():.4f} m over the distances the report quotes "
            f"(excluding {p['exclude_distances_m']} m); over all: {cm['diff_m'].min():.4f} .. "
            f"{cm['diff_m'].max():.4f} m.",
            "sigma = sqrt(sigma_x^2 + sigma_y^2 [+ sigma_z^2]) of the cloud; the prediction is "
            "J S J^T "
            "with the analytic Jacobian (sightline.uncertainty).",
        ]
        show = cm.filter(
            pl.col("angle_deg").is_in([20.0, 45.0, 90.0, 135.0, 160.0])
            & pl.col("distance_m").is_in([25.0, 50.0, 200.0, 350.0])
        )
        _page(
            output.html,
            "Covariance mapping (report Section 5.1.4)",
            [
                (show, "2-D, selected rows (all in covariance_mapping.csv)"),
                (
                    cm3.filter(pl.col("study") == "mc3d_static"),
                    "3-D static scenarios (moving grid in covariance_mapping_3d.csv)",
                ),
            ],
            notes,
            [output.fig_predicted, output.fig_diff, output.fig_3d],
        )
        logger.info("covariance_mapping: %d 2-D rows, %d 3-D rows", cm.height, cm3.height)


# --------------------------------------------------------------------------------------------
# 3-D studies
# --------------------------------------------------------------------------------------------


def _paper_rms(paper_file: str) -> dict[str, list[float]]:
    try:
        data = yaml.safe_load(Path(paper_file).read_text())
        return {str(k): v["rms"] for k, v in data["mc_3d_static"]["scenarios"].items()}
    except (OSError, KeyError, TypeError, yaml.YAMLError) as exc:
        raise ConfigError(
            f"{paper_file}: cannot read mc_3d_static.scenarios.*.rms ({exc})"
        ) from exc


def run_mc3d_static(input, output, params, log) -> None:  # noqa: A002
    """Section 5.2.1: ``mc3d_static`` with the report's RMS values side by side."""
    p = dict(param(params, "study"))
    with stage_log(log, "mc3d_static") as logger:
        df, samples = mc3d.mc3d_static(p)
        paper = _paper_rms(input.paper)
        df = df.with_columns(
            *[
                pl.col("scenario")
                .replace_strict(
                    {k: v[i] for k, v in paper.items()}, default=None, return_dtype=pl.Float64
                )
                .alias(f"paper_rms_{c}_m")
                for i, c in enumerate("xyz")
            ]
        ).with_columns(
            *[
                (pl.col(f"rms_{c}_m") / pl.col(f"paper_rms_{c}_m") - 1).alias(f"rel_diff_{c}")
                for c in "xyz"
            ]
        )
        write_parquet(df, output.parquet, "mc3d_static", p, _inputs(input))
        lead = [
            "scenario",
            "rms_x_m",
            "rms_y_m",
            "rms_z_m",
            "paper_rms_x_m",
            "paper_rms_y_m",
            "paper_rms_z_m",
        ]
        df = df.select(lead + [c for c in df.columns if c not in lead])
        write_csv(df, output.csv)
        for name, path in zip([s["name"] for s in p["scenarios"]], output.figs, strict=True):
            plots.axis_pdfs(
                samples[name], path, f"3-D static scenario {name}: error PDFs (cf. Figs 5-29/5-30)"
            )
        show = df.select(
            lead
            + [
                "rms_x_se_m",
                "rms_y_se_m",
                "rms_z_se_m",
                "rel_diff_x",
                "rel_diff_y",
                "rel_diff_z",
                "sigma_x_predicted_m",
                "sigma_y_predicted_m",
                "sigma_z_predicted_m",
                "crlb_rmse_m",
                "mean_radial_m",
                "cep95_m",
                "n_excluded",
            ]
        )
        _page(
            output.html,
            "3-D static scenarios (report Section 5.2.1)",
            [(show, "Per-axis RMS about the zero-error point")],
            [
                f"{p['iterations']} draws, seed {p['seed']}; position noise "
                f"{p['sigma_position_m']} m, yaw and pitch noise "
                f"{p['sigma_yaw_deg']} / {p['sigma_pitch_deg']} deg on both observers, as the "
                "report states. "
                "rel_diff_*: reproduced / report - 1. The first-order prediction "
                "(sigma_*_predicted_m) agrees "
                "with the Monte Carlo within ~3 %, so the differences to the report in "
                "scenarios 2 and 3 are not "
                "Monte Carlo noise (see the README results section)."
            ],
            list(output.figs),
        )
        logger.info("mc3d_static: %d scenarios", df.height)


_SWEEP_LABELS = {
    "xy_position_m": ("observer A x and y position noise sigma, m", "X Y noise (Fig. 5-48)"),
    "z_position_m": ("observer A z position noise sigma, m", "Z noise (Fig. 5-50)"),
    "yaw_deg": ("observer A yaw noise sigma, deg", "Yaw noise (Fig. 5-52)"),
    "pitch_deg": ("observer A pitch noise sigma, deg", "Pitch noise (Fig. 5-54)"),
}


def run_mc3d_noise_sweep(input, output, params, log) -> None:  # noqa: A002
    """Section 5.2.2: the four noise sweeps with the per-axis bound."""
    p = dict(param(params, "study"))
    with stage_log(log, "mc3d_noise_sweep") as logger:
        df = mc3d.mc3d_noise_sweep(p)
        write_parquet(df, output.parquet, "mc3d_noise_sweep", p, _inputs(input))
        write_csv(df, output.csv)
        for sweep, path in zip(p["sweeps"], output.figs, strict=True):
            xl, title = _SWEEP_LABELS[sweep]
            plots.noise_sweep(df, sweep, path, f"Monte Carlo RMS, {title}", xl)
        show = df.filter(pl.col("level").is_in([1.0, 2.0, 4.0, 6.0, 8.0, 10.0])).select(
            "sweep",
            "level",
            "rms_x_m",
            "rms_y_m",
            "rms_z_m",
            "crlb_x_m",
            "crlb_y_m",
            "crlb_z_m",
            "n_excluded",
        )
        _page(
            output.html,
            "3-D noise-input sweeps (report Section 5.2.2)",
            [(show, "Selected levels (all in mc3d_noise_sweep.csv)")],
            [
                "Only observer A is noisy; B is exact. The bound then credits B with infinite "
                "precision "
                "(an estimator that trusts B completely is exact along B's perpendicular "
                "plane), so it sits "
                "far below the unweighted least squares wherever B alone fixes an axis."
            ],
            list(output.figs),
        )
        logger.info("mc3d_noise_sweep: %d rows", df.height)


def run_mc3d_moving(input, output, params, log) -> None:  # noqa: A002
    """Section 5.2.3: moving observers (Figures 5-59..5-62)."""
    p = dict(param(params, "study"))
    with stage_log(log, "mc3d_moving") as logger:
        df = mc3d.mc3d_moving(p)
        write_parquet(df, output.parquet, "mc3d_moving", p, _inputs(input))
        write_csv(df, output.csv)
        plots.variant_sweep_figures(
            df,
            "radius_m",
            [
                (v, path, f"3-D moving observers, {v.replace('_', ' ')} (Fig. {fig})")
                for v, path, fig in (
                    ("both", output.fig_both, "5-59"),
                    ("location_only", output.fig_location, "5-60"),
                    ("orientation_only", output.fig_orientation, "5-61"),
                )
            ],
            (
                "both",
                "location_only",
                output.fig_bounds,
                "Location-error lower bound (bold) on the full error (Fig. 5-62)",
                "location error only",
            ),
            "angle between observers (intersection angle), deg",
        )
        show = df.filter(pl.col("angle_deg").is_in([30.0, 60.0, 90.0, 120.0, 150.0])).select(
            "variant", "radius_m", "angle_deg", *_RADIAL, "crlb_mean_radial_m", "crlb_rmse_m"
        )
        _page(
            output.html,
            "3-D moving observers (report Section 5.2.3)",
            [(show, "Selected angles (all in mc3d_moving.csv)")],
            [
                "Observers on circles of radius "
                f"{p['radius_start_m']:g}..{p['radius_stop_m']:g} m about the target, symmetric "
                f"about bearing {p['centre_bearing_deg']:g} deg, angle between them "
                f"{p['angle_start_deg']:g}..{p['angle_stop_deg']:g} "
                f"deg in {p['angle_step_deg']:g} deg steps; {p['iterations']} draws each."
            ],
            [output.fig_both, output.fig_location, output.fig_orientation, output.fig_bounds],
        )
        logger.info("mc3d_moving: %d rows", df.height)


def run_efficiency(input, output, params, log) -> None:  # noqa: A002
    """Beyond the report: weighted vs unweighted least squares against the bound."""
    p = dict(param(params, "study"))
    with stage_log(log, "efficiency") as logger:
        df = eff.efficiency(p)
        write_parquet(df, output.parquet, "efficiency", p, _inputs(input))
        write_csv(df, output.csv)
        plots.efficiency_plot(df, output.fig)
        inr = df.filter(pl.col("in_angle_range"))
        lo, hi = p["efficient_angle_range_deg"]
        notes = [
            f"Weighted RMSE / bound over {lo:g}-{hi:g} deg: {inr['ratio_weighted'].min():.4f} .. "
            f"{inr['ratio_weighted'].max():.4f} (acceptance <= {p['max_ratio']}); unweighted: "
            f"{inr['ratio_unweighted'].min():.4f} .. {inr['ratio_unweighted'].max():.4f}. "
            f"{int(inr['meets_bound'].sum())} of {inr.height} configurations meet the acceptance.",
            "Two observers in 2-D: the intersection is exactly determined, weights change "
            "nothing, and "
            "it is already efficient. Ratios slightly below 1 are Monte Carlo noise (see "
            "*_se_m) and "
            "second-order effects; the bound holds for unbiased estimators.",
            f"Layouts: {', '.join(str(lay['name']) for lay in p['layouts'])}; position noise "
            f"{p['sigma_position_m']} m per axis, "
            f"angle noise {p['sigma_angle_deg']} deg (azimuth and elevation); "
            f"{p['iterations']} draws, seed {p['seed']}.",
        ]
        _page(
            output.html,
            "Efficiency: weighted least squares against the Cramer-Rao bound",
            [(df.drop("n_total"), "Efficiency per configuration")],
            notes,
            [output.fig],
        )
        logger.info(
            "efficiency: %d configurations, %d meet the bound",
            df.height,
            int(df["meets_bound"].sum()),
        )


def study_outputs(reports_dir: str, studies: Mapping[str, Any]) -> dict[str, list[str]]:
    """Figure file names of the studies whose count depends on the config (for the rules)."""
    sim = f"{reports_dir}/simulations"
    return {
        "mc3d_static": [
            f"{sim}/mc3d_static_scenario{s['name']}.png"
            for s in studies["mc3d_static"]["scenarios"]
        ],
        "mc3d_noise_sweep": [
            f"{sim}/mc3d_noise_{s}.png" for s in studies["mc3d_noise_sweep"]["sweeps"]
        ],
    }


# --------------------------------------------------------------------------------------------
# paper comparison
# --------------------------------------------------------------------------------------------
