"""The tables of the field-test reports: a session's metrics and observers
(``metrics.csv``, ``observers.csv``), the report's Figure 6-7 table (``comparison.csv``) and the
Figure 6-29 summary of all sessions (``summary.csv``), with the columns their pages show.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import polars as pl

from sightline.field import estimate as est
from sightline.field import metrics as mx
from sightline.field.session import in_window, joint_set, origin_of, paper_entry, target_of
from sightline.report.prose import prose
from sightline.settings.field import Intersection, Metrics

#: Observer columns repeated in each metrics row as ``<observer>_<column>``.
OBS_COLUMNS_IN_METRICS = (
    "gps_sigma_lat_m",
    "gps_sigma_lon_m",
    "gps_dist_m",
    "surveyed_dist_m",
    "angle_error_gps_deg",
    "angle_error_surveyed_deg",
    "mean_azimuth_deg",
    "mean_elevation_deg",
)

#: Columns of metrics.html's metrics table (the CEP columns follow ``abs_error_m``).
METRICS_HTML_COLUMNS = [
    "set_id",
    "method",
    "positions",
    "n_epochs",
    "n_behind_observer",
    "n_near_parallel",
    "sigma_lat_m",
    "sigma_lon_m",
    "pred_sigma_lat_m",
    "pred_sigma_lon_m",
    "abs_error_m",
    "error_e_m",
    "error_n_m",
    "rms_error_m",
    "angle_deg",
]

#: Columns of metrics.html's observers table.
OBSERVER_HTML_COLUMNS = [
    "observer",
    "n_fixes",
    "gps_sigma_lat_m",
    "gps_sigma_lon_m",
    "gps_dist_m",
    "surveyed_dist_m",
    "gps_offset_e_m",
    "gps_offset_n_m",
    "mean_azimuth_deg",
    "bearing_gps_deg",
    "surveyed_bearing_deg",
    "angle_error_gps_deg",
    "angle_error_surveyed_deg",
    "mean_elevation_deg",
    "sigma_azimuth_obs_deg",
    "sigma_azimuth_pred_deg",
]

#: Columns of the summary table, in order: keys, the GPS-position statistics of the joint set
#: (the CEP columns follow), excluded solutions, the surveyed-position twins, the report's.
SUMMARY_KEYS = ["session", "method", "status"]
#: The estimate (mean of the epochs) and the 95 % ellipse of the mean (``field.estimate``).
SUMMARY_ESTIMATE = [
    "est_lat_deg",
    "est_lon_deg",
    "est_alt_m",
    "ellipse95_a_m",
    "ellipse95_b_m",
    "ellipse95_azimuth_deg",
]
SUMMARY_OBSERVED = ["n_epochs", "sigma_lat_m", "sigma_lon_m", "abs_error_m"]
SUMMARY_PREDICTED = ["pred_sigma_lat_m", "pred_sigma_lon_m", "angle_deg"]
#: The statistics repeated with the surveyed observer positions (``surveyed_<column>``).
SUMMARY_SURVEYED = ["sigma_lat_m", "sigma_lon_m", "abs_error_m"]
SUMMARY_PAPER = ["paper_sigma_lat_m", "paper_sigma_lon_m", "paper_abs_error_m", "paper_ref"]
#: Why solutions were excluded (the intersection stage's counts, for ``no_solution`` rows).
SUMMARY_EXCLUDED = ["n_excluded", "n_behind_observer", "n_near_parallel", "n_degenerate"]
SUMMARY_STRINGS = {"session", "method", "status", "paper_ref", "failed_stage", "error"}
SUMMARY_INTEGERS = {"n_epochs", *SUMMARY_EXCLUDED}
#: ``status`` of a session and method: a solution, none (every epoch excluded), or a failure.
STATUS_OK, STATUS_NO_SOLUTION, STATUS_FAILED = "ok", "no_solution", "failed"


def cep_columns(metrics: pl.DataFrame) -> list[str]:
    """The CEP columns (``cep<level>_m``) of a metrics frame, in order."""
    return [c for c in metrics.columns if c.startswith("cep") and c.endswith("_m")]


def group_rows(
    metrics: pl.DataFrame, set_id: str, positions: str, method: str | None = None
) -> pl.DataFrame:
    """Metrics rows of one observer set and position source (and method, when given)."""
    sel = (pl.col("positions") == positions) & (pl.col("set_id") == set_id)
    if method is not None:
        sel &= pl.col("method") == method
    return metrics.filter(sel)


# --------------------------------------------------------------------------------------------
# one session: metrics.csv and observers.csv
# --------------------------------------------------------------------------------------------


def _used_pose_rows(pairs: pl.DataFrame, observer: str) -> np.ndarray:
    """Rows of ``observer``'s pose file that take part in any pair, sorted, unique."""
    idx = [
        row[k]
        for row, names in zip(
            pairs["pose_row"].to_list(), pairs["observers"].to_list(), strict=True
        )
        for k, name in enumerate(names)
        if name == observer
    ]
    return np.unique(np.asarray(idx, dtype=np.int64))


def observer_rows(
    pairs: pl.DataFrame,
    poses: Mapping[str, pl.DataFrame],
    gps: Mapping[str, pl.DataFrame],
    sess: Mapping[str, Any],
) -> list[dict[str, Any]]:
    """One ``observers.csv`` row per observer: its GPS in the window and its paired poses."""
    origin = origin_of(next(iter(poses.values())))
    target = target_of(sess.get("target"))
    surveyed = sess.get("surveyed") or {}
    rows = []
    for o in sess["observers"]:
        used = _used_pose_rows(pairs, o)
        pose_used = poses[o][used] if len(used) else poses[o].head(0)
        fixes = in_window(gps[o], sess.get("window_s"))
        stats = mx.observer_stats(fixes, pose_used, origin, target, surveyed.get(o))
        rows.append({"session": sess["session"], "observer": o, **stats})
    return rows


def metrics_rows(
    sols: pl.DataFrame,
    obs_rows: Sequence[Mapping[str, Any]],
    origin: tuple[float, float, float],
    cfg: Metrics,
    sess: Mapping[str, Any],
    lines_from: tuple[pl.DataFrame, Mapping[str, pl.DataFrame], float] | None = None,
) -> list[dict[str, Any]]:
    """One ``metrics.csv`` row per observer set, method and position source, in group order.

    Each row holds the group's ``solution_stats`` (CEP at ``cfg.cep_levels``), the estimate
    and its 95 % ellipse (:func:`sightline.field.estimate.group_estimate`, from ``lines_from``
    = (pairs, poses, ``intersection.surveyed_sigma_m``); NaN without it), the truth, and
    ``OBS_COLUMNS_IN_METRICS`` of each observer of the set.
    """
    target = target_of(sess.get("target"))
    levels = list(cfg.cep_levels)
    rows = []
    for key, grp in sols.group_by(["set_id", "method", "positions"], maintain_order=True):
        sid, method, positions = key
        st = mx.solution_stats(grp, origin, target, levels)
        if lines_from is not None:
            pairs, poses, surveyed_sigma_m = lines_from
            st |= est.group_estimate(grp, pairs, poses, sess, cfg.uncertainty, surveyed_sigma_m, st)
        else:
            st |= dict.fromkeys(est.ESTIMATE_COLUMNS, float("nan"))
        row = {"session": sess["session"], "set_id": sid, "method": method}
        row |= {"positions": positions, "n_obs": int(grp["n_obs"][0]), **st}
        row |= {
            "truth_lat_deg": target[0] if target else float("nan"),
            "truth_lon_deg": target[1] if target else float("nan"),
        }
        for o in sid.split("+"):
            ob = next(r for r in obs_rows if r["observer"] == o)
            for c in OBS_COLUMNS_IN_METRICS:
                row[f"{o}_{c}"] = ob[c]
        rows.append(row)
    return rows


def session_metrics(
    sols: pl.DataFrame,
    pairs: pl.DataFrame,
    poses: Mapping[str, pl.DataFrame],
    gps: Mapping[str, pl.DataFrame],
    cfg: Metrics,
    sess: Mapping[str, Any],
    intersection: Intersection | None = None,
) -> tuple[pl.DataFrame, pl.DataFrame]:
    """Metrics rows (one per set x method x positions) and observer rows of one session.

    Parameters
    ----------
    sols : polars.DataFrame
        ``intersections.parquet``.
    pairs : polars.DataFrame
        ``pairs.parquet``.
    poses, gps : mapping observer -> polars.DataFrame
        Each observer's ``pose.parquet`` and validated GPS.
    cfg : sightline.settings.field.Metrics
        The ``metrics`` config section (``cep_levels``).
    sess : mapping
        ``session``, ``observers``, ``target``, ``surveyed``, ``window_s``, ``calibration``
        (``session_info``).
    intersection : sightline.settings.field.Intersection, optional
        The ``intersection`` section (``surveyed_sigma_m``; its defaults when absent).

    Returns
    -------
    metrics : polars.DataFrame
        ``metrics.csv``, sorted by set, method, positions.
    observers : polars.DataFrame
        ``observers.csv``.
    """
    obs_rows = observer_rows(pairs, poses, gps, sess)
    origin = origin_of(next(iter(poses.values())))
    surveyed_sigma_m = (intersection or Intersection()).surveyed_sigma_m
    rows = metrics_rows(sols, obs_rows, origin, cfg, sess, (pairs, poses, surveyed_sigma_m))
    metrics = pl.DataFrame(rows) if rows else pl.DataFrame({"session": []})
    if rows:
        metrics = metrics.sort(["set_id", "method", "positions"])
    return metrics, pl.DataFrame(obs_rows)


def metrics_html_columns(metrics: pl.DataFrame) -> list[str]:
    """The columns metrics.html shows of ``metrics``: ``METRICS_HTML_COLUMNS`` with the CEP
    columns after ``abs_error_m``."""
    shown = [c for c in METRICS_HTML_COLUMNS if c in metrics.columns]
    return shown[:11] + cep_columns(metrics) + shown[11:]


def observer_html_columns(observers: pl.DataFrame) -> list[str]:
    """The columns metrics.html shows of ``observers``."""
    return [c for c in OBSERVER_HTML_COLUMNS if c in observers.columns]


# --------------------------------------------------------------------------------------------
# one session: the report's table (comparison.csv)
# --------------------------------------------------------------------------------------------


def _fmt(x: Any, nd: int) -> str:
    """``x`` with ``nd`` decimals; ``-`` for a missing or non-finite value."""
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return "-"
    return f"{x:.{nd}f}"


def _cell(values: Sequence[Any] | None, digits: Sequence[int], sep: str = ", ") -> str:
    """Values with their decimals, joined by ``sep``; ``-`` when there are none."""
    if not values:
        return "-"
    return sep.join(_fmt(v, nd) for v, nd in zip(values, digits, strict=True))


def _quantity(key: str, **values: Any) -> str:
    return prose("field", f"comparison.{key}", **values)


def _per_observer(
    observers: pl.DataFrame,
    key: str,
    ours: Callable[[Mapping[str, Any]], Sequence[Any]],
    theirs: Callable[[str], Sequence[Any] | None],
    digits: Sequence[int],
    sep: str = ", ",
) -> list[tuple[str, str, str]]:
    """One comparison row per observer: the quantity, sightline's values, the report's."""
    return [
        (
            _quantity(key, observer=ob["observer"]),
            _cell(ours(ob), digits, sep),
            _cell(theirs(ob["observer"]), digits, sep),
        )
        for ob in observers.iter_rows(named=True)
    ]


def _abs_angle(err: float) -> float:
    return abs(err) if np.isfinite(err) else err


def comparison_table(
    metrics: pl.DataFrame, observers: pl.DataFrame, paper: Mapping[str, Any] | None, set_id: str
) -> pl.DataFrame:
    """The report's metrics table (Figure 6-7 layout): 2-D method, GPS positions, and the report.

    Rows are the report's quantities; columns ``quantity``, ``sightline``, ``report``.
    """
    sel = group_rows(metrics, set_id, "gps", "2d")
    m = sel.row(0, named=True) if sel.height else {}
    paper = paper or {}
    rows = [
        (_quantity("mean_lat"), _fmt(m.get("mean_lat_deg"), 9), _fmt(paper.get("mean_lat"), 9)),
        (_quantity("mean_lon"), _fmt(m.get("mean_lon_deg"), 9), _fmt(paper.get("mean_lon"), 9)),
        (
            _quantity("sigma"),
            _cell([m.get("sigma_lat_m"), m.get("sigma_lon_m")], (3, 3)),
            _cell(paper.get("sigma"), (3, 3)),
        ),
        *_per_observer(
            observers,
            "observer_sigma",
            lambda ob: (ob["gps_sigma_lat_m"], ob["gps_sigma_lon_m"]),
            lambda o: paper.get(f"sigma_{o}"),
            (3, 3),
        ),
        *_per_observer(
            observers,
            "observer_distance",
            lambda ob: (ob["gps_dist_m"], ob["surveyed_dist_m"]),
            lambda o: paper.get(f"obs_dist_{o}"),
            (1, 4),
            " vs ",
        ),
        (
            _quantity("haversine"),
            _fmt(m.get("abs_error_m"), 1),
            _fmt(paper.get("haversine_error_m"), 1),
        ),
        *_per_observer(
            observers,
            "angle_error",
            lambda ob: (_abs_angle(ob["angle_error_gps_deg"]),),
            lambda o: (paper.get(f"angle_error_{o}_deg"),),
            (3,),
        ),
    ]
    return pl.DataFrame(rows, schema=["quantity", "sightline", "report"], orient="row")


# --------------------------------------------------------------------------------------------
# all sessions: summary.csv
# --------------------------------------------------------------------------------------------


def summary_schema(cep_cols: Sequence[str]) -> dict[str, Any]:
    """Column types of the summary table, in order."""
    columns = [
        *SUMMARY_KEYS,
        *SUMMARY_ESTIMATE,
        *SUMMARY_OBSERVED,
        *cep_cols,
        *SUMMARY_PREDICTED,
        *SUMMARY_EXCLUDED,
        *(f"surveyed_{c}" for c in SUMMARY_SURVEYED),
        *SUMMARY_PAPER,
        "failed_stage",
        "error",
    ]
    return {
        c: pl.String if c in SUMMARY_STRINGS else pl.Int64 if c in SUMMARY_INTEGERS else pl.Float64
        for c in columns
    }


def _summary_row(
    session: str,
    gps_row: Mapping[str, Any],
    surveyed_row: Mapping[str, Any],
    paper: Mapping[str, Any],
    paper_ref: str | None,
    cep_cols: Sequence[str],
) -> dict[str, Any]:
    """The summary row of one session and method (GPS positions) beside its surveyed twin."""
    r = gps_row
    sigma = paper.get("sigma") or [None, None]
    status = STATUS_OK if (r["n_epochs"] or 0) > 0 else STATUS_NO_SOLUTION
    row = {"session": session, "method": r["method"], "status": status}
    for c in (*SUMMARY_ESTIMATE, *SUMMARY_OBSERVED, *cep_cols, *SUMMARY_PREDICTED):
        row[c] = r.get(c)
    row["n_excluded"] = r["n_solutions"] - r["n_epochs"]
    for c in SUMMARY_EXCLUDED[1:]:
        row[c] = r.get(c)
    for c in SUMMARY_SURVEYED:
        row[f"surveyed_{c}"] = surveyed_row.get(c)
    row |= {"paper_sigma_lat_m": sigma[0], "paper_sigma_lon_m": sigma[1]}
    row |= {"paper_abs_error_m": paper.get("haversine_error_m"), "paper_ref": paper_ref}
    return row | {"failed_stage": None, "error": None}


def summary_table(
    metrics_by_session: Mapping[str, pl.DataFrame],
    observers_of: Mapping[str, Sequence[str]],
    paper_refs: Mapping[str, str | None],
    paper_values: Mapping[str, Any],
    failed: Mapping[str, Mapping[str, str]],
) -> pl.DataFrame:
    """One row per field session and method (GPS positions, joint observer set), sorted.

    ``status`` is ``ok``, or ``no_solution`` when every epoch was excluded (the
    ``n_behind_observer``, ``n_near_parallel`` and ``n_degenerate`` columns say why). Failed
    sessions (``failed``: {session: {"failed_stage": rule, "error": message}}, any kind: an
    unusable folder or ``session.yaml``, or a stage that failed) get one row with
    ``status = failed``. The report's values (``paper_*``) stand beside each bundled test. A
    value that does not exist (the errors of a session without a target, the altitude of a
    2-D estimate) is null (an empty CSV cell), not NaN.
    """
    rows: list[dict[str, Any]] = []
    cep_cols: list[str] = []
    for s, m in metrics_by_session.items():
        jset = joint_set(observers_of[s])
        paper = paper_entry(paper_values, paper_refs.get(s)) or {}
        cep_cols = cep_cols or cep_columns(m)
        for r in group_rows(m, jset, "gps").iter_rows(named=True):
            sv = group_rows(m, jset, "surveyed", r["method"])
            srow = sv.row(0, named=True) if sv.height else {}
            rows.append(_summary_row(s, r, srow, paper, paper_refs.get(s), cep_cols))
    for s, why in failed.items():
        rows.append({"session": s, "method": None, "status": STATUS_FAILED, **why})
    schema = summary_schema(cep_cols)
    full = [{k: r.get(k) for k in schema} for r in rows]
    df = pl.DataFrame(full, schema=schema, orient="row")
    df = df.with_columns(pl.col(c).fill_nan(None) for c, t in schema.items() if t == pl.Float64)
    return df.sort(["session", "method"], nulls_last=True)
