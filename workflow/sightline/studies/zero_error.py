"""Zero-error validation of the intersection geometry (report Sections 4.2, 4.3; Appendices A, B).

Pure functions: the scenario tables come in as plain data (``data/zero_error_scenarios.yaml``),
results go out as polars frames and matplotlib figures. Nothing here reads the config.

2-D (Appendix A): every scenario's two observers look at the target (200 m, 200 m). As in the
report's own method (Section 4.2), each observer's angle is *derived* from its position and the
target (Eq. 4-23, evaluated with ``atan2`` so the quadrant is right; Eq. 4-24 for the heading from
+y), then intersected with the report's law-of-sines closed form (Eq. 2-1..2-15) and, as a check,
with a direct linear solve. The angles printed in Appendix A (4 decimals) are intersected too, to
show what their rounding costs.

3-D (Figures 4-20..4-23): two lines of sight from yaw (clockwise from +y) and pitch (up), the
least-squares closest point (Eq. 2-16..2-32), compared with the MATLAB point the report prints,
to the decimals printed.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl

from sightline import intersect
from sightline.geodesy import azel_to_enu, wrap_deg
from sightline.studies.scenarios import SCENARIOS_SCHEMA, group_ids, load_scenarios

__all__ = ["SCENARIOS_SCHEMA", "group_ids", "load_scenarios"]


def theta_to_target_deg(observer_m: Sequence[float], target_m: Sequence[float]) -> float:
    """Angle of the line from an observer to the target, degrees counter-clockwise from +x.

    Eq. 4-23, ``theta_x = tan^-1(dy / dx)``, evaluated as ``atan2(dy, dx)`` so that the angle is
    in the right quadrant (the single-argument arctangent cannot tell dx < 0 from dx > 0).
    """
    dx = float(target_m[0]) - float(observer_m[0])
    dy = float(target_m[1]) - float(observer_m[1])
    return float(np.degrees(np.arctan2(dy, dx)))


def heading_from_theta_deg(theta_deg: float) -> float:
    """Eq. 4-24: the angle from +y (clockwise), ``90 - theta_x``, wrapped to (-180, 180]."""
    return float(wrap_deg(90.0 - theta_deg))


def _unit_2d(theta_deg: float) -> np.ndarray:
    t = np.radians(theta_deg)
    return np.array([np.cos(t), np.sin(t)])


def zero_error_2d(
    two_d: Mapping[str, Any], max_error_m: float, max_forms_diff_m: float
) -> pl.DataFrame:
    """The ten 2-D zero-error scenarios of Appendix A, intersected.

    Parameters
    ----------
    two_d : mapping
        The ``two_d`` block of the scenario file (target and scenarios).
    max_error_m : float
        Acceptance bound on ``error_m`` (distance of the solution to the target), m.
    max_forms_diff_m : float
        Acceptance bound on the distance between the law-of-sines and linear solutions, m.

    Returns
    -------
    polars.DataFrame
        One row per scenario: ``scenario, x_m, y_m, error_m`` (law of sines, derived angles),
        the linear solve and its distance to the law-of-sines point (``forms_diff_m``), the
        error with the printed angles (``error_printed_angles_m``), the observers, derived and
        printed angles, headings from +y, signed ranges, ``status`` and
        ``status_printed_angles`` (``intersect.status_reason``), ``within_bound`` and ``note``.
    """
    target = np.asarray(two_d["target_m"], float)
    rows = []
    for sc in two_d["scenarios"]:
        a, b = np.asarray(sc["a_m"], float), np.asarray(sc["b_m"], float)
        th_a, th_b = theta_to_target_deg(a, target), theta_to_target_deg(b, target)  # Eq. 4-23
        los = intersect.intersect_2d_law_of_sines(a[0], a[1], th_a, b[0], b[1], th_b)
        lin = intersect.intersect_2d_linear(a, _unit_2d(th_a), b, _unit_2d(th_b))
        pr_a, pr_b = float(sc["theta_a_printed_deg"]), float(sc["theta_b_printed_deg"])
        printed = intersect.intersect_2d_law_of_sines(a[0], a[1], pr_a, b[0], b[1], pr_b)
        x, y = float(los.x_m), float(los.y_m)
        error = float(np.hypot(x - target[0], y - target[1]))
        forms_diff = float(np.hypot(x - float(lin.x_m), y - float(lin.y_m)))
        status = int(los.status)
        note = sc.get("note", "")
        for label, th, pr in (("A", th_a, pr_a), ("B", th_b, pr_b)):
            if abs(float(wrap_deg(th - pr))) > 1.0:  # more than rounding: a wrong angle
                note = note or f"printed theta_{label} differs from the derived angle"
        rows.append(
            {
                "scenario": int(sc["id"]),
                "x_m": x,
                "y_m": y,
                "error_m": error,
                "x_linear_m": float(lin.x_m),
                "y_linear_m": float(lin.y_m),
                "error_linear_m": float(
                    np.hypot(float(lin.x_m) - target[0], float(lin.y_m) - target[1])
                ),
                "forms_diff_m": forms_diff,
                "error_printed_angles_m": float(
                    np.hypot(float(printed.x_m) - target[0], float(printed.y_m) - target[1])
                ),
                "x_a_m": float(a[0]),
                "y_a_m": float(a[1]),
                "theta_a_deg": th_a,
                "theta_a_printed_deg": pr_a,
                "heading_a_deg": heading_from_theta_deg(th_a),  # Eq. 4-24
                "x_b_m": float(b[0]),
                "y_b_m": float(b[1]),
                "theta_b_deg": th_b,
                "theta_b_printed_deg": pr_b,
                "heading_b_deg": heading_from_theta_deg(th_b),
                "range_a_m": float(los.range_a_m),
                "range_b_m": float(los.range_b_m),
                "status": intersect.status_reason(status),
                "status_printed_angles": intersect.status_reason(int(printed.status)),
                "within_bound": bool(
                    status == intersect.OK
                    and error <= max_error_m
                    and forms_diff <= max_forms_diff_m
                ),
                "note": " ".join(note.split()),
            }
        )
    return pl.DataFrame(rows).sort("scenario")


def printed_decimals(value: str) -> int:
    """Number of decimals of a number as printed (``"25.7366"`` -> 4, ``"50"`` -> 0)."""
    return len(value.split(".")[1]) if "." in value else 0


def zero_error_3d(three_d: Mapping[str, Any]) -> pl.DataFrame:
    """The sixteen 3-D zero-error scenarios of Figures 4-20..4-23, least-squares intersected.

    Line of sight ``u = (cos p sin yaw, cos p cos yaw, sin p)`` (yaw clockwise from +y, pitch
    up; ``geodesy.azel_to_enu``), all scenarios in one batched ``intersect.intersect_ls`` call.

    Returns
    -------
    polars.DataFrame
        One row per scenario: ``scenario, x_m, y_m, z_m, paper_x_m, paper_y_m, paper_z_m,
        diff_m`` (Euclidean distance to the printed point), ``dist_to_A_m, dist_to_B_m``
        (perpendicular distance of the point to each line), ``group`` (figure), ``max_abs_diff_m``,
        ``paper_decimals`` (fewest decimals printed), ``matches_paper`` (every coordinate equals
        the printed one to the decimals printed), ``condition_r`` (of R, Eq. 2-25), the signed
        ranges along each line and the inputs.
    """
    scenarios = sorted(three_d["scenarios"], key=lambda s: s["id"])
    group_of = {sid: g["id"] for g in three_d["groups"] for sid in g["scenarios"]}
    points = np.array([[s["a_m"], s["b_m"]] for s in scenarios], float)  # (E, 2, 3)
    az = np.array([[s["yaw_a_deg"], s["yaw_b_deg"]] for s in scenarios], float)
    el = np.array([[s["pitch_a_deg"], s["pitch_b_deg"]] for s in scenarios], float)
    ls = intersect.intersect_ls(points, azel_to_enu(az, el))  # Eq. 2-16..2-32
    rows = []
    for i, s in enumerate(scenarios):
        p = ls.point_m[i]
        printed = [str(v) for v in s["matlab_printed"]]
        paper = np.array([float(v) for v in printed])
        decimals = [printed_decimals(v) for v in printed]
        half_ulp = 0.5 * 10.0 ** -np.array(decimals, float)  # rounding to the printed decimals
        abs_diff = np.abs(p - paper)
        rows.append(
            {
                "scenario": int(s["id"]),
                "x_m": float(p[0]),
                "y_m": float(p[1]),
                "z_m": float(p[2]),
                "paper_x_m": float(paper[0]),
                "paper_y_m": float(paper[1]),
                "paper_z_m": float(paper[2]),
                "diff_m": float(np.linalg.norm(p - paper)),
                "dist_to_A_m": float(ls.distance_m[i, 0]),
                "dist_to_B_m": float(ls.distance_m[i, 1]),
                "group": group_of.get(s["id"], ""),
                "max_abs_diff_m": float(abs_diff.max()),
                "paper_decimals": int(min(decimals)),
                "matches_paper": bool(np.all(abs_diff <= half_ulp * (1 + 1e-9))),
                "condition_r": float(ls.condition[i]),
                "range_a_m": float(ls.range_m[i, 0]),
                "range_b_m": float(ls.range_m[i, 1]),
                "x_a_m": float(points[i, 0, 0]),
                "y_a_m": float(points[i, 0, 1]),
                "z_a_m": float(points[i, 0, 2]),
                "yaw_a_deg": float(az[i, 0]),
                "pitch_a_deg": float(el[i, 0]),
                "x_b_m": float(points[i, 1, 0]),
                "y_b_m": float(points[i, 1, 1]),
                "z_b_m": float(points[i, 1, 2]),
                "yaw_b_deg": float(az[i, 1]),
                "pitch_b_deg": float(el[i, 1]),
                "printed_in": s.get("printed_in", ""),
            }
        )
    return pl.DataFrame(rows)


# --------------------------------------------------------------------------- figures
# (matplotlib is imported inside the figure functions: the rule files import this module when
# snakemake parses the workflow, which should stay fast)


def figure_2d(df: pl.DataFrame, target_m: Sequence[float], path: str | Path) -> Path:
    """Figure 4-18: all ten scenarios, observers labelled ``A: i`` / ``B: i``, lines of sight."""
    from sightline.report.figures import new_figure, save_figure  # lazy: matplotlib

    fig, ax = new_figure(8.0, 7.0)
    cmap = _colors(df.height)
    tx, ty = float(target_m[0]), float(target_m[1])
    for k, r in enumerate(df.iter_rows(named=True)):
        c = cmap[k]
        for label in ("a", "b"):
            ox, oy = r[f"x_{label}_m"], r[f"y_{label}_m"]
            th = np.radians(r[f"theta_{label}_deg"])
            rng = r[f"range_{label}_m"]
            end = (ox + 1.1 * rng * np.cos(th), oy + 1.1 * rng * np.sin(th))
            ax.plot([ox, end[0]], [oy, end[1]], color=c, lw=1.0)
            ax.plot(ox, oy, "o", color=c, ms=5)
            ax.annotate(
                f"{label.upper()}: {r['scenario']}",
                (ox, oy),
                textcoords="offset points",
                xytext=(4, 4),
                fontsize=8,
                color=c,
            )
    ax.plot(tx, ty, "k*", ms=14, label=f"target ({tx:g} m, {ty:g} m)", zorder=5)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, lw=0.3)
    ax.legend(loc="lower right")
    ax.set_title("Zero-error model, ten scenarios (cf. report Figure 4-18)")
    return save_figure(fig, path)


def figure_2d_errors(
    df: pl.DataFrame, max_error_m: float, reported_max_m: float | None, path: str | Path
) -> Path:
    """Figure 4-19 counterpart: intersection error per scenario, derived vs printed angles (log)."""
    from sightline.report.figures import new_figure, save_figure  # lazy: matplotlib

    fig, ax = new_figure(8.0, 4.5)
    floor = 1e-16  # exact zeros are drawn at this floor (log axis)
    ids = df["scenario"].to_numpy()
    w = 0.4
    for off, col, label, color in (
        (-w / 2, "error_m", "angles derived (Eq. 4-23/4-24)", "tab:blue"),
        (w / 2, "error_printed_angles_m", "angles as printed (4 decimals)", "tab:orange"),
    ):
        ax.bar(ids + off, np.maximum(df[col].to_numpy(), floor), width=w, label=label, color=color)
    ax.axhline(max_error_m, color="tab:red", ls="--", lw=1, label=f"bound {max_error_m:g} m")
    if reported_max_m is not None:
        ax.axhline(
            reported_max_m, color="k", ls=":", lw=1, label=f"report's max {reported_max_m:g} m"
        )
    ax.set_yscale("log")
    ax.set_ylim(floor / 2, 1.0)
    ax.set_xticks(ids)
    ax.set_xlabel("scenario")
    ax.set_ylabel("distance to target (m); 0 drawn at 1e-16")
    ax.grid(True, axis="y", lw=0.3)
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title("2-D zero-error intersection error (cf. report Figure 4-19)")
    return save_figure(fig, path)


def figure_3d_group(df: pl.DataFrame, group: Mapping[str, Any], path: str | Path) -> Path:
    """3-D view of one scenario group: lines of sight, least-squares point, printed point."""
    from sightline.report.figures import new_figure, save_figure  # lazy: matplotlib

    sub = df.filter(pl.col("scenario").is_in(list(group["scenarios"]))).sort("scenario")
    n = max(sub.height, 1)
    cols = 2 if n > 1 else 1
    rows = int(np.ceil(n / cols))
    fig, axes = new_figure(
        5.0 * cols, 4.5 * rows, nrows=rows, ncols=cols, subplot_kw={"projection": "3d"}
    )
    axes = np.atleast_1d(axes).ravel()
    for ax, r in zip(axes, sub.iter_rows(named=True), strict=False):
        p = np.array([r["x_m"], r["y_m"], r["z_m"]])
        for label, color in (("a", "tab:blue"), ("b", "tab:orange")):
            o = np.array([r[f"x_{label}_m"], r[f"y_{label}_m"], r[f"z_{label}_m"]])
            u = azel_to_enu(r[f"yaw_{label}_deg"], r[f"pitch_{label}_deg"])
            t = max(r[f"range_{label}_m"], 1.0) * 1.3
            seg = np.stack([o, o + t * u])
            ax.plot(seg[:, 0], seg[:, 1], seg[:, 2], color=color, lw=1.2, label=label.upper())
            ax.scatter(*o, color=color, s=20)
            foot = o + r[f"range_{label}_m"] * u
            ax.plot(*np.stack([p, foot]).T, color=color, ls=":", lw=1.0)
        ax.scatter(*p, color="k", marker="o", s=30, label="least squares")
        ax.scatter(
            r["paper_x_m"],
            r["paper_y_m"],
            r["paper_z_m"],
            color="tab:red",
            marker="x",
            s=50,
            label="report (MATLAB)",
        )
        ax.set_title(
            f"Scenario {r['scenario']}: ({r['x_m']:.4f}, {r['y_m']:.4f}, {r['z_m']:.4f}) m",
            fontsize=9,
        )
        ax.set_xlabel("x (m)", fontsize=8)
        ax.set_ylabel("y (m)", fontsize=8)
        ax.set_zlabel("z (m)", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.view_init(elev=25, azim=-60)
    for ax in axes[sub.height :]:
        ax.set_axis_off()
    axes[0].legend(fontsize=7, loc="upper left")
    fig.suptitle(f"3-D zero-error model, {group['title']}")
    return save_figure(fig, path)


def _colors(n: int) -> list:
    import matplotlib

    cmap = matplotlib.colormaps["tab10"]
    return [cmap(k % 10) for k in range(n)]
