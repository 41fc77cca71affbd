"""Figures of the Monte Carlo studies (report Figures 5-4..5-62, plus the bound and efficiency).

Every function draws one PNG with :mod:`sightline.report.figures` (Agg, deterministic bytes).
On mean-radial-error plots the Cramer-Rao bound is drawn as the mean radial error of a Gaussian
estimator at the bound (dashed); on RMS plots as the RMSE bound itself.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import polars as pl
from matplotlib import colormaps
from numpy.typing import NDArray
from scipy import stats

from sightline.report.figures import new_figure, save_figure

BOUND_LABEL = "Cramer-Rao bound"


def _colors(n: int) -> list:
    cmap = colormaps["viridis"]
    return [cmap(i / max(n - 1, 1)) for i in range(n)]


def histogram_fit(
    values: NDArray, path: str | Path, title: str, xlabel: str, kind: str, bins: int = 80
) -> Path:
    """Histogram (density) of ``values`` with a fitted ``kind`` = normal | rayleigh pdf."""
    v = values[np.isfinite(values)]
    fig, ax = new_figure(6.5, 4.2)
    ax.hist(v, bins=bins, density=True, color="#9ecae1", edgecolor="#3182bd", linewidth=0.4)
    grid = np.linspace(v.min(), v.max(), 400)
    if kind == "normal":
        mu, sd = float(np.mean(v)), float(np.std(v, ddof=1))
        ks = stats.kstest(v, "norm", args=(mu, sd)).statistic
        ax.plot(
            grid,
            stats.norm.pdf(grid, mu, sd),
            "r-",
            lw=1.6,
            label=f"Gaussian fit: mean {mu:.3f}, sd {sd:.4f} (KS {ks:.4f})",
        )
    else:
        s = float(np.sqrt(np.mean(v**2) / 2))
        grid = np.linspace(0, v.max(), 400)
        ks = stats.kstest(v, "rayleigh", args=(0.0, s)).statistic
        ax.plot(
            grid,
            stats.rayleigh.pdf(grid, 0.0, s),
            "r-",
            lw=1.6,
            label=f"Rayleigh fit: scale {s:.3f} m (KS {ks:.4f})",
        )
    ax.set_xlabel(xlabel)
    ax.set_ylabel("probability density")
    ax.set_title(title)
    ax.legend(fontsize=8)
    return save_figure(fig, path)


def cloud_2d(
    err: NDArray, target: NDArray, path: str | Path, title: str, max_points: int = 5000
) -> Path:
    """Scatter of (a subsample of) the 2-D intersection cloud (Figure 5-4)."""
    e = err[np.isfinite(err[:, 0])][:max_points]
    fig, ax = new_figure(5.5, 5.0)
    ax.plot(target[0] + e[:, 0], target[1] + e[:, 1], ".", ms=1.5, alpha=0.5)
    ax.plot(*target, "r+", ms=12, mew=2, label="truth")
    ax.set_aspect("equal")
    ax.set_xlabel("x (east), m")
    ax.set_ylabel("y (north), m")
    ax.set_title(title)
    ax.legend(fontsize=8)
    return save_figure(fig, path)


def distance_lines(
    runs: pl.DataFrame, path: str | Path, title: str, run_ids: list[int], bound: bool = True
) -> Path:
    """Mean radial error against A's distance for the given runs (Figures 5-13/5-14)."""
    fig, ax = new_figure(7.5, 5.0)
    for run, col in zip(run_ids, _colors(len(run_ids)), strict=True):
        d = runs.filter(pl.col("run") == run).sort("distance_m")
        sp, sh = d["sigma_position_m"][0], d["sigma_heading_deg"][0]
        ax.plot(
            d["distance_m"],
            d["mean_radial_m"],
            "-",
            color=col,
            label=f"run {run}: {sp:g} m, {sh:g} deg",
        )
        if bound:
            ax.plot(d["distance_m"], d["crlb_mean_radial_m"], "--", color=col, lw=0.8)
    ax.plot([], [], "k--", lw=0.8, label=BOUND_LABEL + " (mean radial)")
    ax.set_xlabel("distance of observer A from the target, m")
    ax.set_ylabel("mean radial error, m")
    ax.set_title(title)
    ax.legend(fontsize=7, ncol=2)
    return save_figure(fig, path)


def bias_lines(bias: pl.DataFrame, column: str, path: str | Path, title: str, ylabel: str) -> Path:
    """Position-error bias (or its share) against distance, one line per heading sigma."""
    fig, ax = new_figure(7.5, 4.8)
    sigmas = sorted(set(bias["sigma_heading_deg"].to_list()))
    for sh, col in zip(sigmas, _colors(len(sigmas)), strict=True):
        d = bias.filter(pl.col("sigma_heading_deg") == sh).sort("distance_m")
        ax.plot(d["distance_m"], d[column], "-", color=col, label=f"heading sigma {sh:g} deg")
    ax.set_xlabel("distance of observer A from the target, m")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(fontsize=8)
    return save_figure(fig, path)


def sweep_lines(
    df: pl.DataFrame,
    x: str,
    group: str,
    y: str,
    path: str | Path,
    title: str,
    xlabel: str,
    ylabel: str,
    bound: str | None = "crlb_mean_radial_m",
    extra: pl.DataFrame | None = None,
    extra_label: str = "",
) -> Path:
    """One line per ``group`` value of ``y`` against ``x``; optional bound and overlay line."""
    fig, ax = new_figure(7.5, 5.0)
    groups = sorted(set(df[group].to_list()))
    for g, col in zip(groups, _colors(len(groups)), strict=True):
        d = df.filter(pl.col(group) == g).sort(x)
        ax.plot(d[x], d[y], "-", color=col, lw=1.2, label=f"{group.replace('_m', '')} {g:g} m")
        if bound:
            ax.plot(d[x], d[bound], "--", color=col, lw=0.7)
    if extra is not None:
        e = extra.sort(x)
        ax.plot(e[x], e[y], "k-", lw=2.5, label=extra_label)
    if bound:
        ax.plot([], [], "k--", lw=0.7, label=BOUND_LABEL)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(fontsize=7, ncol=2)
    return save_figure(fig, path)


def variant_sweep_figures(
    df: pl.DataFrame,
    distance: str,
    variants: Sequence[tuple[str, str | Path, str]],
    compare: tuple[str, str, str | Path, str, str],
    xlabel: str,
) -> None:
    """Mean radial error vs intersection angle, one figure per noise variant, plus a comparison.

    The figure family of Figures 5-19..5-22 (2-D sweep) and 5-59..5-62 (3-D moving observers).

    Parameters
    ----------
    df : DataFrame
        Columns ``variant``, ``angle_deg``, ``distance`` (m), ``mean_radial_m`` and
        ``crlb_mean_radial_m``.
    distance : str
        Name of the distance column (``distance_m`` or ``radius_m``).
    variants : sequence of (variant, path, title)
        One figure each: a line per distance.
    compare : (base_variant, overlay_variant, path, title, overlay_label)
        The base variant's lines with the overlay variant at the smallest distance in bold.
    xlabel : str
        Label of the angle axis.
    """
    d = df.rename({distance: "distance_m"}) if distance != "distance_m" else df
    labels = (xlabel, "mean radial error, m")
    for variant, path, title in variants:
        sweep_lines(
            d.filter(pl.col("variant") == variant),
            "angle_deg",
            "distance_m",
            "mean_radial_m",
            path,
            title,
            *labels,
        )
    base, overlay, path, title, overlay_label = compare
    d0 = float(d["distance_m"].min())
    sweep_lines(
        d.filter(pl.col("variant") == base),
        "angle_deg",
        "distance_m",
        "mean_radial_m",
        path,
        title,
        *labels,
        extra=d.filter((pl.col("variant") == overlay) & (pl.col("distance_m") == d0)),
        extra_label=f"{overlay_label} ({d0:g} m)",
    )


def heatmap(
    df: pl.DataFrame, value: str, path: str | Path, title: str, label: str, diverging: bool = False
) -> Path:
    """Distance x angle map of ``value`` (Figures 5-23 / 5-24)."""
    dist = sorted(set(df["distance_m"].to_list()))
    ang = sorted(set(df["angle_deg"].to_list()))
    piv = df.pivot(on="angle_deg", index="distance_m", values=value).sort("distance_m")
    mat = piv.select([str(a) if str(a) in piv.columns else f"{a}" for a in ang]).to_numpy()
    fig, ax = new_figure(8.0, 4.8)
    if diverging:
        lim = float(np.nanmax(np.abs(mat)))
        im = ax.pcolormesh(ang, dist, mat, cmap="RdBu_r", vmin=-lim, vmax=lim, shading="nearest")
    else:
        im = ax.pcolormesh(ang, dist, mat, cmap="viridis", shading="nearest")
    fig.colorbar(im, ax=ax, label=label)
    ax.set_xlabel("angle between observers, deg")
    ax.set_ylabel("distance of the observers from the target, m")
    ax.set_title(title)
    return save_figure(fig, path)


def axis_pdfs(err: NDArray, path: str | Path, title: str) -> Path:
    """Per-axis and absolute error PDFs of a 3-D cloud (Figures 5-29/5-30 and analogues)."""
    e = err[np.isfinite(err[:, 0])]
    fig, (ax1, ax2) = new_figure(10.0, 4.0, ncols=2)
    for i, c in enumerate("xyz"):
        s = float(np.sqrt(np.mean(e[:, i] ** 2)))
        g = np.linspace(-4 * s, 4 * s, 300)
        ax1.hist(e[:, i], bins=80, density=True, histtype="step", label=f"{c}: RMS {s:.3f} m")
        ax1.plot(g, stats.norm.pdf(g, 0, s), lw=0.8, color="0.3")
    ax1.set_xlabel("error, m")
    ax1.set_ylabel("probability density")
    ax1.legend(fontsize=8)
    r = np.linalg.norm(e, axis=1)
    ax2.hist(r, bins=80, density=True, color="#9ecae1")
    ax2.set_xlabel("absolute (radial) error, m")
    ax2.set_title(f"mean {np.mean(r):.3f} m, median {np.median(r):.3f} m")
    fig.suptitle(title)
    return save_figure(fig, path)


def noise_sweep(df: pl.DataFrame, sweep: str, path: str | Path, title: str, xlabel: str) -> Path:
    """Per-axis RMS against A's noise level with the per-axis bound (Figures 5-48..5-54)."""
    d = df.filter(pl.col("sweep") == sweep).sort("level")
    fig, ax = new_figure(7.0, 4.6)
    for c, col in zip("xyz", ("tab:blue", "tab:orange", "tab:green"), strict=True):
        ls = "-" if c != "x" else (0, (4, 2))
        ax.plot(
            d["level"], d[f"rms_{c}_m"], linestyle=ls, color=col, label=f"{c} RMS (Monte Carlo)"
        )
        ax.plot(d["level"], d[f"crlb_{c}_m"], ":", color=col, lw=1.0, label=f"{c} {BOUND_LABEL}")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("RMS error about the target, m")
    ax.set_title(title)
    ax.legend(fontsize=7, ncol=2)
    return save_figure(fig, path)


def efficiency_plot(df: pl.DataFrame, path: str | Path) -> Path:
    """RMSE / bound of the unweighted and weighted estimators against the angle."""
    fig, ax = new_figure(7.5, 4.8)
    layouts = sorted(set(df["layout"].to_list()))
    for lay, col in zip(layouts, _colors(len(layouts)), strict=True):
        d = df.filter(pl.col("layout") == lay).sort("angle_deg")
        for kind, style, marker in (("unweighted", ":", "o"), ("weighted", "-", "s")):
            ax.plot(
                d["angle_deg"],
                d[f"ratio_{kind}"],
                style,
                marker=marker,
                ms=3,
                color=col,
                label=f"{lay} {kind}",
            )
    ax.axhline(1.0, color="k", lw=0.8)
    ax.axhline(1.03, color="r", lw=0.8, ls="--", label="bound + 3 %")
    ax.set_xlabel("angle between observers A and B, deg")
    ax.set_ylabel("RMSE / Cramer-Rao bound")
    ax.set_title("Efficiency of the least-squares intersections")
    ax.legend(fontsize=7, ncol=2)
    return save_figure(fig, path)
