"""Rule adapters of the field-test family: pose, pair, intersect, field_metrics,
field_summary and gps_static (``workflow/rules/field.smk``).

Each reads its inputs, calls the pure functions of :mod:`sightline.field.pose`,
:mod:`sightline.field.pairing`, :mod:`sightline.field.intersect`, :mod:`sightline.field.metrics` and
:mod:`sightline.field.gps_static`, and writes the artifacts with their provenance. Nothing here
reads the Snakemake config: every value arrives through ``params``.
"""

from __future__ import annotations

import json
import textwrap
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl
import yaml

from sightline.adapters.common import param, relpath, stage_log
from sightline.errors import SightlineError
from sightline.field import figures as fig
from sightline.field import gps_static as gs
from sightline.field import intersect as fi
from sightline.field import metrics as mx
from sightline.field import pairing as pr
from sightline.field import pose as ps
from sightline.geodesy import geodetic_to_enu, surveyed_position_enu
from sightline.provenance import provenance_record, write_json, write_parquet
from sightline.report.tables import gt_table, write_csv, write_html_page

#: Columns of the summary table, in order (CEP columns follow the config's levels).
SUMMARY_HEAD = ["session", "method", "status", "n_epochs", "sigma_lat_m", "sigma_lon_m"]
SUMMARY_PAPER = ["paper_sigma_lat_m", "paper_sigma_lon_m", "paper_abs_error_m", "paper_ref"]


def _origin_of(pose: pl.DataFrame) -> tuple[float, float, float]:
    return (
        float(pose["origin_lat_deg"][0]),
        float(pose["origin_lon_deg"][0]),
        float(pose["origin_alt_m"][0]),
    )


def _target(spec_target: Mapping[str, float] | None) -> tuple[float, float, float | None] | None:
    if not spec_target:
        return None
    return (float(spec_target["lat"]), float(spec_target["lon"]), spec_target.get("alt_m"))


def _provenance_note(stage: str, params: Mapping[str, Any], inputs: Sequence[str]) -> str:
    rec = provenance_record(stage, params, inputs)
    files = ", ".join(f"{p} (sha256 {h[:12]})" for p, h in rec["inputs"].items())
    return f"Produced by sightline {rec['version']}, rule {stage}, from {files}."


# --------------------------------------------------------------------------------------------
# rule-file helpers (input lists and the session.yaml values a stage reads)
# --------------------------------------------------------------------------------------------


def observer_files(inter: str, session: Any, name: str) -> list[str]:
    """``<inter>/<session>/<observer>/<name>`` for every observer of ``session``, in order."""
    return [f"{inter}/{session.id}/{o}/{name}" for o in session.observers()]


def session_info(session: Any, *keys: str) -> dict[str, Any]:
    """The session.yaml values a field stage reads (its ``params``: a change re-runs it).

    Keys: ``surveyed`` and ``clock_offset_s`` ({observer: value}), ``mode`` (``pairing``,
    default elapsed), ``tolerance_s`` (``pairing_tolerance_s``), or any top-level key.
    """
    spec = session.spec
    obs = spec.get("observers", {})
    info: dict[str, Any] = {"session": session.id, "observers": session.observers()}
    for key in keys:
        if key == "surveyed":
            info[key] = {o: obs[o].get("surveyed") for o in sorted(obs)}
        elif key == "clock_offset_s":
            info[key] = {o: obs[o].get("clock_offset_s", 0) for o in sorted(obs)}
        elif key == "mode":
            info[key] = spec.get("pairing", "elapsed")
        elif key == "tolerance_s":
            info[key] = spec.get("pairing_tolerance_s")
        else:
            info[key] = spec.get(key)
    return info


def gps_static_paper(session: Any, paper_values_path: str | Path) -> dict[str, Any] | None:
    """The report's values for a gps_static session: ``paper_ref: gps_static_on_marker.<i>``."""
    ref = session.spec.get("paper_ref") or ""
    name, _, index = ref.partition(".")
    values = yaml.safe_load(Path(paper_values_path).read_text()) or {}
    entries = (values.get("field_tests") or {}).get(name)
    if isinstance(entries, list) and index.isdigit() and int(index) < len(entries):
        return dict(entries[int(index)])
    return None


# --------------------------------------------------------------------------------------------
# pose
# --------------------------------------------------------------------------------------------


def run_pose(input, output, params, wildcards, log) -> None:
    """Rule ``pose``: orientation + GPS of one observer -> ``pose.parquet``.

    Inputs: ``orientation`` (this observer), ``gps`` (this observer's validated GPS),
    ``gps_all`` (every observer's validated GPS, for the session origin).
    Params: ``pose`` (config section as seen by the session).
    """
    with stage_log(log, "pose") as logger:
        cfg = dict(param(params, "pose"))
        gps_all = [pl.read_parquet(f) for f in param(input, "gps_all")]
        origin = ps.session_origin(gps_all)
        ori = pl.read_parquet(param(input, "orientation"))
        gps = pl.read_parquet(param(input, "gps"))
        where = f"session {wildcards.session}, observer {wildcards.observer}"
        try:
            pose = ps.build_pose(ori, gps, origin, cfg)
        except SightlineError as exc:
            raise SightlineError(f"{where}: {exc}") from exc
        if pose.height == 0:
            raise SightlineError(
                f"{where}: the orientation ({ori.height} samples) and GPS ({gps.height} fixes) "
                "streams do not overlap in time: no pose"
            )
        logger.info(
            "%s: %d pose epochs (%s) from %d orientation samples and %d GPS fixes; origin %s",
            where,
            pose.height,
            cfg["interpolation"],
            ori.height,
            gps.height,
            origin,
        )
        inputs = [param(input, "orientation"), *param(input, "gps_all")]
        write_parquet(pose, output[0], "pose", {**cfg, "origin": list(origin)}, inputs)


# --------------------------------------------------------------------------------------------
# pair
# --------------------------------------------------------------------------------------------


def log_start_clock_s(validation_json: str | Path) -> float | None:
    """The log's start on its own clock, s: ``time.t0_s`` (or ``t0_raw * unit_s``) of
    ``validation.json``.

    None when the report does not give it.
    """
    try:
        t = json.loads(Path(validation_json).read_text())["time"]
        if isinstance(t.get("t0_s"), (int, float)):
            return float(t["t0_s"])
        return float(t["t0_raw"]) * float(t["unit_s"])
    except (OSError, ValueError, KeyError, TypeError):
        return None


def run_pair(input, output, params, wildcards, log) -> None:
    """Rule ``pair``: every observer's poses -> ``pairs.parquet`` + ``pairing.json``.

    Params: ``pairing`` (config section), ``session`` (``observers``, ``mode``,
    ``tolerance_s`` or None, ``window_s`` or None, ``clock_offset_s`` {observer: s}).
    """
    with stage_log(log, "pair") as logger:
        cfg = dict(param(params, "pairing"))
        sess = dict(param(params, "session"))
        observers = list(sess["observers"])
        poses = [pl.read_parquet(f) for f in param(input, "poses")]
        validations = list(param(input, "validation"))
        mode = sess["mode"]
        tol = sess["tolerance_s"] if sess.get("tolerance_s") is not None else cfg["tolerance_s"]
        shifts = {}
        for k, o in enumerate(observers):
            start = log_start_clock_s(validations[k]) if validations else None
            offset = float(sess["clock_offset_s"].get(o) or 0.0)
            try:
                shifts[o] = pr.clock_shift_s(mode, offset, start, o)
            except ValueError as exc:
                raise SightlineError(f"session {wildcards.session}: {exc}") from exc
        times = {o: p["t_s"].to_numpy() for o, p in zip(observers, poses, strict=True)}
        pairs, report = pr.pair_epochs(times, shifts, float(tol), sess.get("window_s"))
        report |= {"mode": mode, "session": wildcards.session}
        for sid, rep in report["sets"].items():
            logger.info(
                "%s: %d of %d reference epochs paired; not paired: %s",
                sid,
                rep["paired"],
                rep["reference_epochs_in_window"],
                rep["not_paired"] or "none",
            )
        if pairs.height == 0:
            raise SightlineError(
                f"session {wildcards.session}: no epoch could be paired ({mode} pairing, "
                f"tolerance {tol} s, window {sess.get('window_s')}): {report['sets']}"
            )
        rec_params = {**cfg, **sess, "tolerance_s": tol, "shift_s": shifts}
        inputs = [*param(input, "poses"), *validations]
        write_parquet(pairs, output.pairs, "pair", rec_params, inputs)
        write_json(report, output.report, "pair", rec_params, inputs)


# --------------------------------------------------------------------------------------------
# intersect
# --------------------------------------------------------------------------------------------


def target_enu_of(
    target: tuple[float, float, float | None] | None,
    origin: tuple[float, float, float],
    poses: Mapping[str, pl.DataFrame],
) -> np.ndarray | None:
    """The target in the session ENU frame; without its altitude, at the observers' mean up."""
    if target is None:
        return None
    if target[2] is not None:
        return geodetic_to_enu(target[0], target[1], target[2], *origin).reshape(3)
    enu = geodetic_to_enu(target[0], target[1], origin[2], *origin).reshape(3)
    enu[2] = float(np.mean([p["u_m"].mean() for p in poses.values()]))
    return enu


def run_intersect(input, output, params, wildcards, log) -> None:
    """Rule ``intersect``: pairs + poses -> ``intersections.parquet`` (+ counts JSON).

    Params: ``intersection`` (config section), ``session`` (``observers``, ``target``,
    ``surveyed``).
    """
    with stage_log(log, "intersect") as logger:
        cfg = dict(param(params, "intersection"))
        sess = dict(param(params, "session"))
        observers = list(sess["observers"])
        pose_files = list(param(input, "poses"))
        poses = {o: pl.read_parquet(f) for o, f in zip(observers, pose_files, strict=True)}
        pairs = pl.read_parquet(param(input, "pairs"))
        origin = _origin_of(next(iter(poses.values())))
        target = _target(sess.get("target"))
        t_enu = target_enu_of(target, origin, poses)
        sols, counts = fi.intersect_session(
            pairs, poses, origin, cfg, t_enu, sess.get("surveyed") or {}
        )
        for key, c in counts["groups"].items():
            logger.info(
                "%s: %d solutions, %d included (%d behind an observer, %d near-parallel, "
                "%d degenerate)",
                key,
                c["solutions"],
                c["included"],
                c["behind_observer"],
                c["near_parallel"],
                c["degenerate"],
            )
        for key, why in counts["skipped"].items():
            logger.info("%s skipped: %s", key, why)
        rec = {**cfg, **sess, "origin": list(origin)}
        inputs = [param(input, "pairs"), *pose_files]
        write_parquet(sols, output.intersections, "intersect", rec, inputs)
        write_json(counts, output.counts, "intersect", rec, inputs)


# --------------------------------------------------------------------------------------------
# metrics (one session)
# --------------------------------------------------------------------------------------------


def paper_entry(paper_values: Mapping[str, Any], ref: str | None) -> dict[str, Any] | None:
    """The report's results for ``ref`` (``field_tests.results``), following ``same_as``."""
    if not ref:
        return None
    results = (paper_values.get("field_tests") or {}).get("results") or {}
    seen = set()
    entry = results.get(ref)
    while isinstance(entry, Mapping) and "same_as" in entry and entry["same_as"] not in seen:
        seen.add(entry["same_as"])
        entry = results.get(entry["same_as"])
    return dict(entry) if isinstance(entry, Mapping) else None


def _window(df: pl.DataFrame, window_s: Sequence[float] | None) -> pl.DataFrame:
    if window_s is None or df.height == 0:
        return df
    return df.filter((pl.col("t_s") >= window_s[0]) & (pl.col("t_s") <= window_s[1]))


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


def session_metrics(
    sols: pl.DataFrame,
    pairs: pl.DataFrame,
    poses: Mapping[str, pl.DataFrame],
    gps: Mapping[str, pl.DataFrame],
    cfg: Mapping[str, Any],
    sess: Mapping[str, Any],
) -> tuple[pl.DataFrame, pl.DataFrame]:
    """Metrics rows (one per set x method x positions) and observer rows of one session."""
    origin = _origin_of(next(iter(poses.values())))
    target = _target(sess.get("target"))
    surveyed = sess.get("surveyed") or {}
    obs_rows = []
    for o in sess["observers"]:
        idx = [
            row[k]
            for row, names in zip(
                pairs["pose_row"].to_list(), pairs["observers"].to_list(), strict=True
            )
            for k, name in enumerate(names)
            if name == o
        ]
        used = np.unique(np.asarray(idx, dtype=np.int64))
        pose_used = poses[o][used] if len(used) else poses[o].head(0)
        fixes = _window(gps[o], sess.get("window_s"))
        stats = mx.observer_stats(fixes, pose_used, origin, target, surveyed.get(o))
        obs_rows.append({"session": sess["session"], "observer": o, **stats})
    observers = pl.DataFrame(obs_rows)
    rows = []
    levels = list(cfg["cep_levels"])
    for key, grp in sols.group_by(["set_id", "method", "positions"], maintain_order=True):
        sid, method, positions = key
        st = mx.solution_stats(grp, origin, target, levels)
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
    metrics = pl.DataFrame(rows) if rows else pl.DataFrame({"session": []})
    if rows:
        metrics = metrics.sort(["set_id", "method", "positions"])
    return metrics, observers


def _fmt(x: Any, nd: int) -> str:
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return "-"
    return f"{x:.{nd}f}"


def comparison_table(
    metrics: pl.DataFrame, observers: pl.DataFrame, paper: Mapping[str, Any] | None, set_id: str
) -> pl.DataFrame:
    """The report's metrics table (Figure 6-7 layout): 2-D method, GPS positions, and the report.

    Rows are the report's quantities; columns ``quantity``, ``sightline``, ``report``.
    """
    sel = metrics.filter(
        (pl.col("method") == "2d") & (pl.col("positions") == "gps") & (pl.col("set_id") == set_id)
    )
    m = sel.row(0, named=True) if sel.height else {}
    paper = paper or {}
    rows = [
        (
            "Mean latitude of intersections (deg)",
            _fmt(m.get("mean_lat_deg"), 9),
            _fmt(paper.get("mean_lat"), 9),
        ),
        (
            "Mean longitude of intersections (deg)",
            _fmt(m.get("mean_lon_deg"), 9),
            _fmt(paper.get("mean_lon"), 9),
        ),
        (
            "Standard deviation of intersection: latitude, longitude (m)",
            f"{_fmt(m.get('sigma_lat_m'), 3)}, {_fmt(m.get('sigma_lon_m'), 3)}",
            ", ".join(_fmt(v, 3) for v in paper["sigma"]) if "sigma" in paper else "-",
        ),
    ]
    for ob in observers.iter_rows(named=True):
        o = ob["observer"]
        ps_ = paper.get(f"sigma_{o}")
        rows.append(
            (
                f"Standard deviation of observer {o}: latitude, longitude (m)",
                f"{_fmt(ob['gps_sigma_lat_m'], 3)}, {_fmt(ob['gps_sigma_lon_m'], 3)}",
                ", ".join(_fmt(v, 3) for v in ps_) if ps_ else "-",
            )
        )
    for ob in observers.iter_rows(named=True):
        o = ob["observer"]
        pd_ = paper.get(f"obs_dist_{o}")
        rows.append(
            (
                f"Mean observer {o} GPS location distance to truth versus actual distance (m)",
                f"{_fmt(ob['gps_dist_m'], 1)} vs {_fmt(ob['surveyed_dist_m'], 4)}",
                f"{_fmt(pd_[0], 1)} vs {_fmt(pd_[1], 4)}" if pd_ else "-",
            )
        )
    rows.append(
        (
            "Haversine distance from mean intersection to truth (m)",
            _fmt(m.get("abs_error_m"), 1),
            _fmt(paper.get("haversine_error_m"), 1),
        )
    )
    for ob in observers.iter_rows(named=True):
        o = ob["observer"]
        err = ob["angle_error_gps_deg"]
        rows.append(
            (
                f"Observer {o} angle error using mean GPS location (deg)",
                _fmt(abs(err) if np.isfinite(err) else err, 3),
                _fmt(paper.get(f"angle_error_{o}_deg"), 3),
            )
        )
    return pl.DataFrame(rows, schema=["quantity", "sightline", "report"], orient="row")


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


def _scene_inputs(
    sols: pl.DataFrame,
    metrics: pl.DataFrame,
    gps: Mapping[str, pl.DataFrame],
    origin: tuple[float, float, float],
    ref_enu: np.ndarray,
    window_s: Sequence[float] | None,
    set_id: str,
):
    """Observer GPS clouds, intersection clouds and stats relative to ``ref_enu`` (EN, m)."""
    observers = {}
    for o in set_id.split("+"):
        fx = _window(gps[o], window_s)
        if fx.height:
            alt = fx["alt_m"].fill_null(origin[2]).fill_nan(origin[2]).to_numpy()
            enu = geodetic_to_enu(fx["lat_deg"].to_numpy(), fx["lon_deg"].to_numpy(), alt, *origin)
            observers[o] = enu.reshape(-1, 3)[:, :2] - ref_enu[:2]
        else:
            observers[o] = np.zeros((0, 2))
    clouds, stats = {}, {}
    gsel = sols.filter(
        (pl.col("positions") == "gps") & pl.col("included") & (pl.col("set_id") == set_id)
    )
    for method in sorted(gsel["method"].unique().to_list()):
        g = gsel.filter(pl.col("method") == method)
        clouds[method] = g.select("e_m", "n_m").to_numpy() - ref_enu[:2]
        m = metrics.filter(
            (pl.col("method") == method)
            & (pl.col("positions") == "gps")
            & (pl.col("set_id") == set_id)
        ).row(0, named=True)
        stats[method] = {
            "mean_e_m": float(clouds[method][:, 0].mean()),
            "mean_n_m": float(clouds[method][:, 1].mean()),
            "ellipse_a_m": m["ellipse_a_m"],
            "ellipse_b_m": m["ellipse_b_m"],
            "ellipse_azimuth_deg": m["ellipse_azimuth_deg"],
            "abs_error_m": m["abs_error_m"],
            "pred_cov_en_m2": [
                [g["cov_ee_m2"].mean(), g["cov_en_m2"].mean()],
                [g["cov_en_m2"].mean(), g["cov_nn_m2"].mean()],
            ],
        }
    return observers, clouds, stats


def joint_set(observers: Sequence[str]) -> str:
    """Id of the set used for the summary: all observers (the only pair when there are two)."""
    return pr.set_id(observers)


def run_metrics(input, output, params, wildcards, log) -> None:
    """Rule ``field_metrics``: intersections -> metrics / observers / comparison tables, figure.

    Params: ``metrics`` (config section), ``session`` (``session``, ``observers``, ``target``,
    ``surveyed``, ``window_s``, ``paper_ref``, ``description``).
    """
    with stage_log(log, "field_metrics") as logger:
        cfg = dict(param(params, "metrics"))
        sess = dict(param(params, "session"))
        observers = list(sess["observers"])
        poses = {
            o: pl.read_parquet(f) for o, f in zip(observers, param(input, "poses"), strict=True)
        }
        gps = {o: pl.read_parquet(f) for o, f in zip(observers, param(input, "gps"), strict=True)}
        sols = pl.read_parquet(param(input, "intersections"))
        pairs = pl.read_parquet(param(input, "pairs"))
        metrics, obs = session_metrics(sols, pairs, poses, gps, cfg, sess)
        paper_values = yaml.safe_load(Path(param(input, "paper_values")).read_text()) or {}
        paper = paper_entry(paper_values, sess.get("paper_ref"))
        jset = joint_set(observers)
        comp = comparison_table(metrics, obs, paper, jset)
        write_csv(metrics, output.metrics_csv)
        write_csv(obs, output.observers_csv)
        write_csv(comp, output.comparison_csv)

        origin = _origin_of(next(iter(poses.values())))
        target = _target(sess.get("target"))
        ref = target_enu_of(target, origin, poses)
        ref = ref if ref is not None else np.zeros(3)
        obs_xy, clouds, stats = _scene_inputs(
            sols, metrics, gps, origin, ref, sess.get("window_s"), jset
        )
        desc = textwrap.shorten(sess.get("description") or "", width=110, placeholder=" ...")
        title = f"{wildcards.session}\n{desc}" if desc else wildcards.session
        fig.session_figure(
            output.figure,
            title,
            obs_xy,
            clouds,
            stats,
            (0.0, 0.0) if target else None,
            float(cfg["ellipse_confidence"]),
        )
        inputs = [
            param(input, "intersections"),
            param(input, "pairs"),
            *param(input, "poses"),
            *param(input, "gps"),
        ]
        note = _provenance_note("field_metrics", {**cfg, **sess}, inputs)
        notes = [
            f"Field test <b>{wildcards.session}</b>. {sess.get('description') or ''}",
            "Standard deviations are the sample standard deviations of the included solutions "
            "north (lat) and east (lon) in metres; abs_error_m is the Haversine distance from "
            "the mean intersection to the truth. Predicted sigmas are the first-order "
            "(covariance) ones. Rows with positions = surveyed use the tape-measure observer "
            "positions instead of GPS: they isolate the orientation error.",
            note,
        ]
        shown = [c for c in METRICS_HTML_COLUMNS if c in metrics.columns]
        cep_cols = [c for c in metrics.columns if c.startswith("cep") and c.endswith("_m")]
        tables = [
            gt_table(comp, "The report's table (2-D method, GPS positions)"),
            gt_table(
                metrics.select(shown[:11] + cep_cols + shown[11:]),
                "Intersection metrics",
                subtitle="one row per observer set, method and observer positions",
                decimals=3,
            ),
            gt_table(
                obs.select([c for c in OBSERVER_HTML_COLUMNS if c in obs.columns]),
                "Observers",
                decimals=3,
            ),
        ]
        write_html_page(
            output.metrics_html,
            f"Field test {wildcards.session}",
            tables,
            notes,
            [relpath(output.figure, output.metrics_html)],
        )
        logger.info("wrote metrics for %d solution groups", metrics.height)


# --------------------------------------------------------------------------------------------
# summary (all sessions)
# --------------------------------------------------------------------------------------------


def summary_table(
    metrics_by_session: Mapping[str, pl.DataFrame],
    observers_of: Mapping[str, Sequence[str]],
    paper_refs: Mapping[str, str | None],
    paper_values: Mapping[str, Any],
    failed: Mapping[str, str],
) -> pl.DataFrame:
    """One row per field session and method (GPS positions, joint observer set), sorted.

    Failed sessions (unusable ``session.yaml``) get one row with ``status = failed`` and the
    error. The report's values (``paper_*``) stand beside each bundled test.
    """
    rows: list[dict[str, Any]] = []
    cep_cols: list[str] = []
    for s, m in metrics_by_session.items():
        jset = joint_set(observers_of[s])
        paper = paper_entry(paper_values, paper_refs.get(s)) or {}
        cep_cols = cep_cols or [c for c in m.columns if c.startswith("cep") and c.endswith("_m")]
        gsel = m.filter((pl.col("positions") == "gps") & (pl.col("set_id") == jset))
        for r in gsel.iter_rows(named=True):
            sv = m.filter(
                (pl.col("positions") == "surveyed")
                & (pl.col("set_id") == jset)
                & (pl.col("method") == r["method"])
            )
            srow = sv.row(0, named=True) if sv.height else {}
            sigma = paper.get("sigma") or [None, None]
            rows.append(
                {
                    "session": s,
                    "method": r["method"],
                    "status": "ok",
                    "n_epochs": r["n_epochs"],
                    "sigma_lat_m": r["sigma_lat_m"],
                    "sigma_lon_m": r["sigma_lon_m"],
                    "abs_error_m": r["abs_error_m"],
                    **{c: r[c] for c in cep_cols},
                    "pred_sigma_lat_m": r["pred_sigma_lat_m"],
                    "pred_sigma_lon_m": r["pred_sigma_lon_m"],
                    "angle_deg": r["angle_deg"],
                    "n_excluded": r["n_solutions"] - r["n_epochs"],
                    "surveyed_sigma_lat_m": srow.get("sigma_lat_m"),
                    "surveyed_sigma_lon_m": srow.get("sigma_lon_m"),
                    "surveyed_abs_error_m": srow.get("abs_error_m"),
                    "paper_sigma_lat_m": sigma[0],
                    "paper_sigma_lon_m": sigma[1],
                    "paper_abs_error_m": paper.get("haversine_error_m"),
                    "paper_ref": paper_refs.get(s),
                    "error": None,
                }
            )
    for s, err in failed.items():
        rows.append({"session": s, "method": None, "status": "failed", "error": err})
    schema = {
        "session": pl.String,
        "method": pl.String,
        "status": pl.String,
        "n_epochs": pl.Int64,
        "sigma_lat_m": pl.Float64,
        "sigma_lon_m": pl.Float64,
        "abs_error_m": pl.Float64,
        **{c: pl.Float64 for c in cep_cols},
        "pred_sigma_lat_m": pl.Float64,
        "pred_sigma_lon_m": pl.Float64,
        "angle_deg": pl.Float64,
        "n_excluded": pl.Int64,
        "surveyed_sigma_lat_m": pl.Float64,
        "surveyed_sigma_lon_m": pl.Float64,
        "surveyed_abs_error_m": pl.Float64,
        "paper_sigma_lat_m": pl.Float64,
        "paper_sigma_lon_m": pl.Float64,
        "paper_abs_error_m": pl.Float64,
        "paper_ref": pl.String,
        "error": pl.String,
    }
    full = [{k: r.get(k) for k in schema} for r in rows]
    df = pl.DataFrame(full, schema=schema, orient="row")
    return df.sort(["session", "method"], nulls_last=True)


def run_summary(input, output, params, log) -> None:
    """Rule ``field_summary``: every session's metrics -> summary table + overview figure.

    Params: ``sessions`` (ids, in the order of ``input.metrics``), ``observers``
    {session: [observers]}, ``paper_refs`` {session: key}, ``failed`` {session: error}.
    """
    with stage_log(log, "field_summary") as logger:
        sessions = list(param(params, "sessions"))
        observers_of = dict(param(params, "observers"))
        metrics = {
            s: pl.read_csv(f) for s, f in zip(sessions, param(input, "metrics"), strict=True)
        }
        obs = {s: pl.read_csv(f) for s, f in zip(sessions, param(input, "observers"), strict=True)}
        paper_values = yaml.safe_load(Path(param(input, "paper_values")).read_text()) or {}
        failed = dict(param(params, "failed") or {})
        df = summary_table(
            metrics, observers_of, dict(param(params, "paper_refs")), paper_values, failed
        )
        write_csv(df, output.csv)
        panels = []
        for s in sessions:
            m = metrics[s]
            jset = joint_set(observers_of[s])
            sel = m.filter(
                (pl.col("positions") == "gps")
                & (pl.col("set_id") == jset)
                & (pl.col("method") == "2d")
            )
            if sel.height == 0:
                sel = m.filter((pl.col("positions") == "gps") & (pl.col("set_id") == jset))
            r = sel.row(0, named=True) if sel.height else {}
            t_lat, t_lon = r.get("truth_lat_deg"), r.get("truth_lon_deg")
            has_truth = t_lat is not None and np.isfinite(t_lat)
            ref_lat = t_lat if has_truth else r.get("mean_lat_deg", 0.0)
            ref_lon = t_lon if has_truth else r.get("mean_lon_deg", 0.0)

            def en(lat, lon, ref_lat=ref_lat, ref_lon=ref_lon):
                v = geodetic_to_enu(lat, lon, 0.0, ref_lat, ref_lon, 0.0).reshape(3)
                return (float(v[0]), float(v[1]))

            mean = en(r["mean_lat_deg"], r["mean_lon_deg"]) if r else None
            ob = {
                row["observer"]: en(row["mean_gps_lat_deg"], row["mean_gps_lon_deg"])
                for row in obs[s].iter_rows(named=True)
                if row["mean_gps_lat_deg"] is not None and np.isfinite(row["mean_gps_lat_deg"])
            }
            surveyed = {
                row["observer"]: tuple(
                    float(v)
                    for v in surveyed_position_enu(
                        row["surveyed_dist_m"], row["surveyed_bearing_deg"]
                    )
                )
                for row in obs[s].iter_rows(named=True)
                if has_truth and row["surveyed_dist_m"] is not None
            }
            panels.append(
                {
                    "session": s,
                    "observers": ob,
                    "surveyed": surveyed,
                    "mean": mean,
                    "truth": (0.0, 0.0) if has_truth else None,
                    "abs_error_m": r.get("abs_error_m"),
                }
            )
        fig.overview_figure(output.overview, panels)
        notes = [
            "One row per field session and intersection method, with the GPS observer "
            "positions and the joint observer set. sigma_lat_m / sigma_lon_m: sample standard "
            "deviation of the included intersections north / east (m); abs_error_m: Haversine "
            "distance from the mean intersection to the truth (m). surveyed_*: the same with "
            "the tape-measure observer positions. paper_*: the report's Figure 6-29 values "
            "(its 2-D field method) for the bundled tests (session.yaml paper_ref).",
            "The bundled sessions are simulated from the report's geometry and error figures; "
            "agreement in size, not in value, is what to expect.",
        ]
        if failed:
            notes.append(
                "Sessions that could not run: "
                + "; ".join(f"<b>{s}</b>: {e}" for s, e in sorted(failed.items()))
            )
        decimals = {c: 3 for c, t in df.schema.items() if t.is_float()}
        write_html_page(
            output.html,
            "Field tests: summary (Figure 6-29)",
            [gt_table(df, "Field-test summary", decimals=decimals)],
            notes,
            [relpath(output.overview, output.html)],
        )
        logger.info("summary of %d sessions (%d failed)", len(sessions), len(failed))


# --------------------------------------------------------------------------------------------
# gps_static
# --------------------------------------------------------------------------------------------


def run_gps_static(input, output, params, wildcards, log) -> None:
    """Rule ``gps_static``: a phone on a surveyed marker -> precision/bias table and figure.

    Params: ``metrics`` (config section), ``session`` (``truth``, ``paper``: the report's
    values or None, ``description``).
    """
    with stage_log(log, "gps_static") as logger:
        cfg = dict(param(params, "metrics"))
        sess = dict(param(params, "session"))
        gps = pl.read_parquet(param(input, "gps"))
        truth = sess["truth"]
        stats = gs.gps_static_stats(gps, truth["lat"], truth["lon"], cfg["cep_levels"])
        paper = sess.get("paper") or {}
        row = {"session": wildcards.session, **stats}
        row |= {
            "paper_sigma_lat_m": paper.get("sigma_lat_m"),
            "paper_sigma_lon_m": paper.get("sigma_lon_m"),
            "paper_mean_offset_m": paper.get("mean_offset_m"),
            "paper_direction": paper.get("direction"),
        }
        df = pl.DataFrame([row])
        write_csv(df, output.csv)
        fixes = gps.filter(pl.col("lat_deg").is_not_null())
        enu = gs.static_fix_enu(fixes, truth["lat"], truth["lon"]) if fixes.height else None
        title = (
            f"{wildcards.session}: sigma {stats.get('sigma_lat_m', float('nan')):.3f} m lat, "
            f"{stats.get('sigma_lon_m', float('nan')):.3f} m lon; mean "
            f"{stats.get('mean_offset_m', float('nan')):.1f} m {stats.get('direction', '')}"
        )
        fig.gps_static_figure(
            output.figure,
            title,
            enu[:, :2] if enu is not None else np.zeros((0, 2)),
            stats,
            float(cfg["ellipse_confidence"]),
        )
        note = _provenance_note("gps_static", {**cfg, **sess}, [param(input, "gps")])
        write_html_page(
            output.html,
            f"GPS on a surveyed marker: {wildcards.session}",
            [gt_table(df, "GPS precision and bias (Figures 6-2/6-3)", decimals=3)],
            [
                sess.get("description") or "",
                "sigma: sample standard deviation of the fixes north (lat) / east (lon), m; "
                "mean_offset_m: Haversine distance from the mean fix to the marker, in the "
                "compass direction given.",
                note,
            ],
            [relpath(output.figure, output.html)],
        )
        logger.info("%s: %d fixes", wildcards.session, stats["n_fixes"])
