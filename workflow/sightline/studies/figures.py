"""The figure set of each Monte Carlo study (report Figures 5-4..5-62), titled from
``studies/prose.yaml``.

Each function draws one study's figures with :mod:`sightline.studies.plots` into the paths it
is given (a mapping from the figure's role to its file) and returns the paths in the order the
study page shows them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import polars as pl
from numpy.typing import NDArray

from sightline.settings.studies import Mc2dStatic
from sightline.studies import plots
from sightline.studies.pages import say

Paths = Mapping[str, str | Path]

#: Axis label of the radial-error histograms.
RADIAL_LABEL = "radial error (Eq. 5-1), m"


def mc2d_static(samples: Mapping[str, NDArray], cfg: Mc2dStatic, paths: Paths) -> list[str | Path]:
    """Figures 5-4..5-9: the cloud, the x / y histograms and three radial histograms.

    Parameters
    ----------
    samples : mapping
        ``{variant: err (N, 2)}`` of :func:`sightline.studies.mc2d.mc2d_static`, m.
    cfg : Mc2dStatic
        The study's config section (``target_m``, ``histogram_bins``).
    paths : mapping
        Files of the roles ``cloud, x_hist, y_hist, radial_hist, radial_zero_orientation,
        radial_zero_orientation_90deg``.
    """
    title = {k: say(f"mc2d_static.figures.{k}") for k in paths}
    target = np.asarray(cfg.target_m, float)
    bins = cfg.histogram_bins
    st = samples["static"]
    plots.cloud_2d(st, target, paths["cloud"], title["cloud"])
    for i, (role, label) in enumerate((("x_hist", "x, m"), ("y_hist", "y, m"))):
        plots.histogram_fit(st[:, i] + target[i], paths[role], title[role], label, "normal", bins)
    radial = {
        "static": "radial_hist",
        "zero_orientation": "radial_zero_orientation",
        "zero_orientation_90deg": "radial_zero_orientation_90deg",
    }
    for variant, role in radial.items():
        err = np.linalg.norm(samples[variant], axis=1)
        plots.histogram_fit(err, paths[role], title[role], RADIAL_LABEL, "rayleigh", bins)
    return [paths[k] for k in ("cloud", "x_hist", "y_hist", *radial.values())]


def mc2d_distance(
    runs: pl.DataFrame, bias: pl.DataFrame, first_run: int, paths: Paths
) -> list[str | Path]:
    """Figures 5-13..5-16: one run and all runs against distance, the bias and its share.

    ``paths`` holds the roles ``first, all, bias, share``.
    """
    title = {k: say(f"mc2d_distance.figures.{k}") for k in paths}
    plots.distance_lines(runs, paths["first"], title["first"], [first_run])
    plots.distance_lines(runs, paths["all"], title["all"], sorted(set(runs["run"].to_list())))
    plots.bias_lines(bias, "bias_m", paths["bias"], title["bias"], "bias, m")
    plots.bias_lines(bias, "share", paths["share"], title["share"], "share of the total")
    return [paths[k] for k in ("first", "all", "bias", "share")]


def variant_sweeps(
    study: str,
    df: pl.DataFrame,
    distance: str,
    compare: tuple[str, str],
    paths: Paths,
) -> list[str | Path]:
    """Figures 5-19..5-22 (``angle_sweep_2d``) or 5-59..5-62 (``mc3d_moving``).

    One figure per noise variant (the roles of ``paths`` other than ``compare``) and the
    comparison figure (role ``compare``): the ``compare[0]`` variant with the ``compare[1]``
    variant at the smallest distance in bold. ``distance`` names the distance column.
    """
    text = f"{study}.figures"
    variants = [v for v in paths if v != "compare"]
    plots.variant_sweep_figures(
        df,
        distance,
        [(v, paths[v], say(f"{text}.{v}")) for v in variants],
        (*compare, paths["compare"], say(f"{text}.compare"), say(f"{text}.overlay")),
        say(f"{text}.angle_axis"),
    )
    return [paths[v] for v in (*variants, "compare")]


def covariance_mapping(cm: pl.DataFrame, cm3: pl.DataFrame, paths: Paths) -> list[str | Path]:
    """Figures 5-23 / 5-24 (2-D maps) and the 3-D moving-observer relative difference.

    ``paths`` holds the roles ``predicted, diff, three_d``.
    """
    title = {k: say(f"covariance_mapping.figures.{k}") for k in paths}
    plots.heatmap(cm, "sigma_predicted_m", paths["predicted"], title["predicted"], "sigma, m")
    plots.heatmap(cm, "diff_m", paths["diff"], title["diff"], "sigma difference, m", diverging=True)
    plots.sweep_lines(
        cm3.filter(pl.col("study") == "mc3d_moving"),
        "angle_deg",
        "radius_m",
        "rel_diff",
        paths["three_d"],
        title["three_d"],
        "angle between observers, deg",
        "relative difference",
        bound=None,
    )
    return [paths[k] for k in ("predicted", "diff", "three_d")]


def mc3d_static(
    samples: Mapping[str, NDArray], names: Sequence[str], paths: Sequence[str | Path]
) -> list[str | Path]:
    """Error PDFs of each 3-D static scenario (cf. Figures 5-29/5-30), in ``names`` order."""
    for name, path in zip(names, paths, strict=True):
        plots.axis_pdfs(samples[name], path, say("mc3d_static.figure", name=name))
    return list(paths)


def mc3d_noise_sweep(
    df: pl.DataFrame, sweeps: Sequence[str], paths: Sequence[str | Path]
) -> list[str | Path]:
    """Per-axis RMS against the noise level of each sweep (Figures 5-48..5-54)."""
    for sweep, path in zip(sweeps, paths, strict=True):
        text = f"mc3d_noise_sweep.figures.{sweep}"
        plots.noise_sweep(df, sweep, path, say(f"{text}.title"), say(f"{text}.axis"))
    return list(paths)


def efficiency(df: pl.DataFrame, path: str | Path) -> list[str | Path]:
    """RMSE / bound of the unweighted and weighted estimators against the angle."""
    plots.efficiency_plot(df, path)
    return [path]
