"""Field-test figures: per-session scenes like the report's Figures 6-6/6-8, an overview of all
sessions, and the GPS-on-a-marker scatter of Figures 6-2/6-3.

Every figure is drawn on a local ENU grid in metres (east right, north up, equal scale) about
the target when it is known, else about the session origin.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.patches import Ellipse
from numpy.typing import NDArray

from sightline.report.figures import map_axes, new_figure, save_figure

#: Observer colours in the report's order (A red, B green, then others).
OBSERVER_COLOURS = ("tab:red", "tab:green", "tab:purple", "tab:orange", "tab:brown", "tab:pink")
METHOD_COLOURS = {"2d": "tab:blue", "ls3d": "tab:cyan", "ls3d_weighted": "tab:olive"}


def ellipse_scale(confidence: float) -> float:
    """Factor from 1-sigma semi-axes to the ``confidence`` ellipse of a 2-D Gaussian."""
    return math.sqrt(-2.0 * math.log(1.0 - confidence))


def _ellipse_patch(
    centre: Sequence[float], a: float, b: float, azimuth_deg: float, k: float, colour: str
) -> Ellipse | None:
    if not all(np.isfinite([a, b, azimuth_deg])):
        return None
    # matplotlib's angle is counter-clockwise from +x (east); azimuth is clockwise from north
    return Ellipse(
        tuple(centre),
        width=2 * k * a,
        height=2 * k * b,
        angle=90.0 - azimuth_deg,
        fill=False,
        edgecolor=colour,
        linewidth=1.5,
    )


def _marker_truth(ax, xy: Sequence[float] | None) -> None:
    if xy is not None:
        ax.plot(
            *xy, marker="*", ms=16, color="gold", mec="black", ls="none", label="truth", zorder=5
        )


def _scene_panel(
    ax,
    observers: Mapping[str, NDArray[np.float64]],
    clouds: Mapping[str, NDArray[np.float64]],
    stats: Mapping[str, Mapping[str, float]],
    main: str | None,
    truth_en: Sequence[float] | None,
    planned: Mapping[str, float] | None = None,
) -> None:
    """The scene, in the map style of a plan (:mod:`sightline.plans.figures`): observer GPS
    clouds, lines to the mean, the main method's intersections and the answer, the estimate
    with its 95 % ellipse of the mean (and, with ``planned``, the plan's predicted one, dashed;
    ``a_m, b_m, azimuth_deg``), a north arrow and a metre scale."""
    for i, (o, xy) in enumerate(sorted(observers.items())):
        c = OBSERVER_COLOURS[i % len(OBSERVER_COLOURS)]
        if len(xy):
            ax.plot(xy[:, 0], xy[:, 1], ".", color=c, ms=4, label=f"observer {o} GPS")
            if main is not None and main in stats:
                m = stats[main]
                mx, my = xy[:, 0].mean(), xy[:, 1].mean()
                ax.plot([mx, m["mean_e_m"]], [my, m["mean_n_m"]], "-", color=c, lw=0.8, alpha=0.6)
    if main is not None:
        xy = clouds[main]
        ax.plot(
            xy[:, 0],
            xy[:, 1],
            ".",
            color="tab:blue",
            ms=2,
            alpha=0.5,
            label=f"{main} intersections",
        )
        m = stats[main]
        ax.plot(
            m["mean_e_m"], m["mean_n_m"], "o", color="white", mec="black", ms=8, label="estimate"
        )
        centre = (m["mean_e_m"], m["mean_n_m"])
        ell = [m.get(k) for k in ("ellipse95_a_m", "ellipse95_b_m", "ellipse95_azimuth_deg")]
        patch = (
            _ellipse_patch(centre, *ell, 1.0, "black") if all(v is not None for v in ell) else None
        )
        if patch is not None:
            patch.set_linewidth(2.0)
            patch.set_label("95 % ellipse of the estimate")
            ax.add_patch(patch)
        if planned is not None:
            pp = _ellipse_patch(
                centre, planned["a_m"], planned["b_m"], planned["azimuth_deg"], 1.0, "tab:orange"
            )
            if pp is not None:
                pp.set_linestyle("--")
                pp.set_label("planned 95 % ellipse (plan.yaml)")
                ax.add_patch(pp)
    _marker_truth(ax, truth_en)
    ax.set_title("scene: the answer and its 95 % ellipse of the mean")
    _square_map(ax)


def _square_map(ax) -> None:
    """Equal, square limits about everything drawn (with a margin), with the map furniture."""
    ax.autoscale_view()
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    for p in ax.patches:
        ext = p.get_extents().transformed(ax.transData.inverted())
        x0, x1, y0, y1 = min(x0, ext.x0), max(x1, ext.x1), min(y0, ext.y0), max(y1, ext.y1)
    half = 0.55 * max(x1 - x0, y1 - y0, 1.0)
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    map_axes(ax, (cx - half, cx + half), (cy - half, cy + half))


def _predicted_patch(
    centre: Sequence[float], pred_cov_en: Any, k: float, colour: str
) -> Ellipse | None:
    """The predicted (covariance, 2x2 m^2) ellipse, dashed; None when it is not finite."""
    if pred_cov_en is None or not np.all(np.isfinite(pred_cov_en)):
        return None
    w, v = np.linalg.eigh(np.asarray(pred_cov_en, float))
    a_p, b_p = np.sqrt(np.clip(w[::-1], 0.0, None))
    az_p = float(np.degrees(np.arctan2(v[0, 1], v[1, 1])) % 180.0)
    patch = _ellipse_patch(centre, a_p, b_p, az_p, k, colour)
    if patch is not None:
        patch.set_linestyle("--")
    return patch


def _zoom_panel(
    ax,
    clouds: Mapping[str, NDArray[np.float64]],
    stats: Mapping[str, Mapping[str, float]],
    main: str | None,
    truth_en: Sequence[float] | None,
    confidence: float,
) -> None:
    """The zoom: every method's intersections with observed (and, for the main, predicted)
    ``confidence`` ellipses."""
    k = ellipse_scale(confidence)
    for method, xy in clouds.items():
        c = METHOD_COLOURS.get(method, "tab:gray")
        ax.plot(xy[:, 0], xy[:, 1], ".", color=c, ms=2, alpha=0.4, label=method)
        m = stats[method]
        centre = (m["mean_e_m"], m["mean_n_m"])
        ax.plot(*centre, "o", color="white", mec=c, ms=8, mew=2)
        patch = _ellipse_patch(
            centre, m["ellipse_a_m"], m["ellipse_b_m"], m["ellipse_azimuth_deg"], k, c
        )
        if patch is not None:
            ax.add_patch(patch)
        pp = _predicted_patch(centre, m.get("pred_cov_en_m2"), k, c) if method == main else None
        if pp is not None:
            pp.set_label(f"{method} predicted (covariance)")
            ax.add_patch(pp)
    _marker_truth(ax, truth_en)
    ax.set_title(
        f"intersections: {confidence:.0%} ellipses, observed (solid), predicted (dashed)",
        fontsize=10,
    )


def session_figure(
    path: str | Path,
    title: str,
    observers: Mapping[str, NDArray[np.float64]],
    clouds: Mapping[str, NDArray[np.float64]],
    stats: Mapping[str, Mapping[str, float]],
    truth_en: Sequence[float] | None,
    confidence: float,
    primary: str = "2d",
    planned: Mapping[str, float] | None = None,
) -> Path:
    """Scene and zoom of one field test.

    Parameters
    ----------
    path : path
        PNG to write.
    title : str
        Figure title.
    observers : mapping observer -> ndarray (M, 2)
        GPS fixes (east, north), m, in the analysis window.
    clouds : mapping method -> ndarray (E, 2)
        Included intersections (east, north), m, GPS positions.
    stats : mapping method -> {mean_e_m, mean_n_m, ellipse_a_m, ellipse_b_m,
            ellipse_azimuth_deg, abs_error_m}
        Observed statistics per method.
    truth_en : (east, north), optional
        The target, m.
    confidence : float
        Probability of the drawn ellipses.
    primary : str
        Method shown in the scene panel (the report's field method by default).
    planned : mapping, optional
        The plan's predicted 95 % ellipse (``a_m, b_m, azimuth_deg``) at the session's
        places, drawn dashed about the estimate (:func:`sightline.plans.plan.session_prediction`).
    """
    fig, (ax0, ax1) = new_figure(12.0, 5.6, ncols=2, layout="constrained")
    main = primary if primary in clouds else next(iter(clouds), None)
    _scene_panel(ax0, observers, clouds, stats, main, truth_en, planned)
    _zoom_panel(ax1, clouds, stats, main, truth_en, confidence)
    ax1.set_aspect("equal", adjustable="datalim")
    ax1.set_xlabel("east (m)")
    ax1.set_ylabel("north (m)")
    for ax in (ax0, ax1):
        ax.grid(True, lw=0.3)
        ax.legend(fontsize=7, loc="best")
    fig.suptitle(title)
    return save_figure(fig, path)


def overview_figure(path: str | Path, sessions: Sequence[Mapping[str, Any]]) -> Path:
    """Map-like overview: one panel per session, same scale, ENU about each target.

    Each entry: ``session``, ``observers`` {o: (east, north)} mean GPS positions,
    ``surveyed`` {o: (east, north)} tape-measure positions (hollow markers) or absent,
    ``mean`` (east, north) of the 2-D intersections, ``truth`` (east, north) or None,
    ``abs_error_m``.
    """
    n = max(len(sessions), 1)
    ncols = min(3, n)
    nrows = math.ceil(n / ncols)
    fig, axes = new_figure(
        4.2 * ncols, 4.0 * nrows, nrows=nrows, ncols=ncols, squeeze=False, layout="constrained"
    )
    extent = 5.0
    for s in sessions:
        pts = [np.asarray(v) for v in s["observers"].values()]
        pts += [np.asarray(s["mean"])] if s.get("mean") is not None else []
        for p in pts:
            if np.all(np.isfinite(p)):
                extent = max(extent, float(np.max(np.abs(p))) * 1.15)
    for ax, s in zip(axes.ravel(), sessions, strict=False):
        mean = s.get("mean")
        for i, (o, xy) in enumerate(sorted(s["observers"].items())):
            c = OBSERVER_COLOURS[i % len(OBSERVER_COLOURS)]
            ax.plot(*xy, "o", color=c, ms=7)
            ax.annotate(o, xy, textcoords="offset points", xytext=(4, 4), fontsize=8)
            sv = (s.get("surveyed") or {}).get(o)
            if sv is not None and np.all(np.isfinite(sv)):
                ax.plot(*sv, "o", mfc="none", mec=c, ms=9, mew=1.5)
                ax.plot([sv[0], xy[0]], [sv[1], xy[1]], ":", color=c, lw=1.0)
            if mean is not None and np.all(np.isfinite(mean)):
                ax.plot([xy[0], mean[0]], [xy[1], mean[1]], "-", color=c, lw=0.8)
        if mean is not None and np.all(np.isfinite(mean)):
            ax.plot(*mean, "o", color="white", mec="black", ms=7)
        _marker_truth(ax, s.get("truth"))
        err = s.get("abs_error_m")
        sub = f"error {err:.1f} m" if err is not None and np.isfinite(err) else "no truth"
        ax.set_title(f"{s['session']}\n{sub}", fontsize=9)
        ax.set_xlim(-extent, extent)
        ax.set_ylim(-extent, extent)
        ax.set_aspect("equal")
        ax.grid(True, lw=0.3)
        ax.tick_params(labelsize=7)
    for ax in axes.ravel()[len(sessions) :]:
        ax.set_visible(False)
    fig.supxlabel("east of the target (m)")
    fig.supylabel("north of the target (m)")
    fig.suptitle(
        "Field tests: observers' mean GPS (filled) and surveyed (hollow) positions, "
        "mean 2-D intersection (white), truth (star)",
        fontsize=10,
    )
    return save_figure(fig, path)


def gps_static_figure(
    path: str | Path,
    title: str,
    fixes_en: NDArray[np.float64],
    stats: Mapping[str, float],
    confidence: float,
) -> Path:
    """GPS fixes on a surveyed marker (Figures 6-2/6-3): ENU about the marker, metres."""
    fig, ax = new_figure(6.0, 5.6, layout="constrained")
    ax.plot(fixes_en[:, 0], fixes_en[:, 1], ".", color="tab:blue", ms=5, label="GPS fixes")
    m = (stats.get("offset_e_m", np.nan), stats.get("offset_n_m", np.nan))
    ax.plot(*m, "o", color="white", mec="black", ms=8, label="mean fix")
    patch = _ellipse_patch(
        m,
        stats.get("ellipse_a_m", np.nan),
        stats.get("ellipse_b_m", np.nan),
        stats.get("ellipse_azimuth_deg", np.nan),
        ellipse_scale(confidence),
        "tab:blue",
    )
    if patch is not None:
        ax.add_patch(patch)
    _marker_truth(ax, (0.0, 0.0))
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("east of the marker (m)")
    ax.set_ylabel("north of the marker (m)")
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title, fontsize=10)
    return save_figure(fig, path)
