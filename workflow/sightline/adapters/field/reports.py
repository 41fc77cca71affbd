"""Rule adapters of the field-test reports ``field_metrics``, ``field_summary`` and
``gps_static``.

Each reads its inputs, calls :mod:`sightline.field.tables`, :mod:`sightline.field.scene`,
:mod:`sightline.field.gps_static` and :mod:`sightline.field.pages`, and writes the CSV tables,
the figures and the HTML page.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import polars as pl
import yaml

from sightline import failures
from sightline.adapters.common import param, read_by_observer, relpath, stage_log
from sightline.field import figures as fig
from sightline.field import geojson as gj
from sightline.field import gps_static as gs
from sightline.field import pages
from sightline.field import scene as sc
from sightline.field import session as fs
from sightline.field import tables as tb
from sightline.records import stamp
from sightline.report.tables import read_csv, write_csv, write_html_page
from sightline.settings.field import Intersection, Metrics


def _paper_values(path: str | Path) -> dict[str, Any]:
    """The report's numbers (``paths.paper_values``)."""
    return yaml.safe_load(Path(path).read_text()) or {}


def _write_page(path: str, page: pages.Page, image: str) -> None:
    write_html_page(path, page.title, page.tables, page.notes, [relpath(image, path)])


def fusion_priors(observers: Sequence[str], files: Sequence[str]) -> tuple[dict, float]:
    """From each observer's ``fusion.json``: ``{observer: magnetic disturbance (deg) or None}``
    (:func:`sightline.adapters.fusion.magnetic_disturbance`) and the session's declination
    sigma (deg; the largest of the observers', 0 where none is recorded); none and 0 without
    the files."""
    out: dict[str, float | None] = {}
    decl_sigma = 0.0
    for o, f in zip(observers, files, strict=False):
        info = json.loads(Path(f).read_text())
        out[o] = (info.get("magnetic_disturbance") or {}).get("disturbance_deg")
        decl_sigma = max(decl_sigma, float(info.get("declination_sigma_deg") or 0.0))
    return out, decl_sigma


def run_metrics(input, output, params, wildcards, log) -> None:
    """Rule ``field_metrics``: intersections -> metrics / observers / comparison tables, figure.

    Params: ``metrics`` (config section, as :class:`~sightline.settings.field.Metrics`),
    ``intersection`` (for ``surveyed_sigma_m``), ``session`` (``session``, ``observers``,
    ``target``, ``surveyed``, ``window_s``, ``paper_ref``, ``description``, ``calibration``).
    Writes ``target.geojson`` (:mod:`sightline.field.geojson`) beside the tables.
    """
    with stage_log(log, "field_metrics") as logger:
        cfg = Metrics.from_mapping(param(params, "metrics"), "metrics")
        isect = Intersection.from_mapping(param(params, "intersection", {}), "intersection")
        sess = dict(param(params, "session"))
        observers = list(sess["observers"])
        sess["magnetic_disturbance_deg"], sess["declination_sigma_deg"] = fusion_priors(
            observers, param(input, "fusion", [])
        )
        poses = read_by_observer(observers, param(input, "poses"))
        gps = read_by_observer(observers, param(input, "gps"))
        sols = pl.read_parquet(param(input, "intersections"))
        pairs = pl.read_parquet(param(input, "pairs"))
        metrics, obs = tb.session_metrics(sols, pairs, poses, gps, cfg, sess, isect)
        paper = fs.paper_entry(_paper_values(param(input, "paper_values")), sess.get("paper_ref"))
        jset = fs.joint_set(observers)
        comp = tb.comparison_table(metrics, obs, paper, jset)
        write_csv(metrics, output.metrics_csv)
        write_csv(obs, output.observers_csv)
        write_csv(comp, output.comparison_csv)
        geo = gj.target_geojson(
            wildcards.session, metrics, obs, jset, fs.target_of(sess.get("target"))
        )
        Path(output.geojson).write_text(json.dumps(geo, indent=1, allow_nan=False) + "\n")
        stamp(output.geojson)  # the record as the member "provenance"

        origin, ref, truth = sc.scene_frame(poses, sess.get("target"))
        obs_xy = sc.observer_clouds(gps, jset.split("+"), origin, ref, sess.get("window_s"))
        clouds, stats = sc.intersection_clouds(sols, metrics, ref, jset)
        title = sc.session_title(wildcards.session, sess.get("description"))
        confidence = float(cfg.ellipse_confidence)
        planned = _planned(params, obs_xy, clouds, stats, truth, cfg, isect)
        fig.session_figure(
            output.figure, title, obs_xy, clouds, stats, truth, confidence, planned=planned
        )
        page = pages.metrics_page(wildcards.session, sess.get("description"), comp, metrics, obs)
        if planned is not None:
            page.notes.append(_planned_note(planned, stats.get("2d")))
        _write_page(output.metrics_html, page, output.figure)
        logger.info("wrote metrics for %d solution groups", metrics.height)


def _planned(params, obs_xy, clouds, stats, truth, cfg, isect) -> dict | None:
    """The prediction of the plan in the session's folder (``params.plan``: its valid
    ``plan.yaml``, else None) at the observers' mean GPS places, about the target (the
    estimate of the 2-D method without one); None without a plan or an estimate."""
    spec = param(params, "plan", None)
    if not spec or "2d" not in clouds or not all(len(xy) for xy in obs_xy.values()):
        return None
    from sightline.plans.plan import session_prediction
    from sightline.settings.planning import Planning

    places = {o: xy.mean(axis=0) for o, xy in obs_xy.items()}
    m = stats["2d"]
    target = truth if truth is not None else (m["mean_e_m"], m["mean_n_m"])
    planning = Planning.from_mapping(dict(param(params, "planning")), "planning")
    return session_prediction(spec, places, target, planning, cfg.uncertainty, isect)


def _planned_note(planned: Mapping[str, float], result: Mapping[str, float] | None) -> str:
    got = ""
    if result is not None and result.get("ellipse95_a_m") is not None:
        got = (
            f"; this session reports {result['ellipse95_a_m']:.1f} x "
            f"{result['ellipse95_b_m']:.1f} m (2d)"
        )
    return (
        f"Planned (plan.yaml in this folder): at the observers' places and crossing angle "
        f"{planned['angle_deg']:.0f} deg the plan predicted a 95 % ellipse of "
        f"{planned['a_m']:.1f} x {planned['b_m']:.1f} m{got}; the plan's best placement "
        f"would give {planned['plan_a_m']:.1f} x {planned['plan_b_m']:.1f} m."
    )


def failed_stages(
    discovery_errors: Mapping[str, str], results: Sequence[tuple[str, str]]
) -> dict[str, dict[str, str]]:
    """{session: {"failed_stage", "error"}}: sessions unusable at discovery (their folder name
    or ``session.yaml``, reported as stage ``check_session``) and every ``(session, artifact)``
    of ``results`` that is a failure record (the first one of a session counts)."""
    failed = {s: {"failed_stage": "check_session", "error": e} for s, e in discovery_errors.items()}
    for s, e in discovery_errors.items():  # a session left out of this run, to be retried
        retried = failures.retried_stage(e)
        if retried is not None:
            failed[s] = {"failed_stage": retried[0], "error": retried[1]}
    for session, path in results:
        record = failures.read(path)
        if record is not None and session not in failed:
            failed[session] = {"failed_stage": record["failed_stage"], "error": record["error"]}
    return failed


def run_summary(input, output, params, log) -> None:
    """Rule ``field_summary``: every session's metrics -> summary table + overview figure.

    Inputs: ``metrics``, ``observers`` (one per field session), ``others`` (an artifact of
    every other per-session report: calibration, GPS on a marker), ``paper_values``.
    Params: ``sessions`` (ids, in the order of ``input.metrics``), ``observers``
    {session: [observers]}, ``paper_refs`` {session: key}, ``others`` (the session of each
    ``input.others``), ``failed`` {session: error} (sessions unusable at discovery).
    """
    with stage_log(log, "field_summary") as logger:
        sessions = list(param(params, "sessions"))
        observers_of = dict(param(params, "observers"))
        metric_files = list(param(input, "metrics"))
        results = [*zip(sessions, metric_files, strict=True)]
        results += zip(param(params, "others", []), param(input, "others", []), strict=True)
        failed = failed_stages(dict(param(params, "failed") or {}), results)
        healthy = [s for s in sessions if s not in failed]
        pairs = zip(metric_files, param(input, "observers"), strict=True)
        files = dict(zip(sessions, pairs, strict=True))
        metrics = {s: read_csv(files[s][0]) for s in healthy}
        obs = {s: read_csv(files[s][1]) for s in healthy}
        paper_values = _paper_values(param(input, "paper_values"))
        df = tb.summary_table(
            metrics, observers_of, dict(param(params, "paper_refs")), paper_values, failed
        )
        write_csv(df, output.csv)
        panels = [
            sc.overview_panel(s, metrics[s], obs[s], fs.joint_set(observers_of[s])) for s in healthy
        ]
        fig.overview_figure(output.overview, panels)
        _write_page(output.html, pages.summary_page(df, failed), output.overview)
        for s, why in sorted(failed.items()):
            logger.warning("session %s failed in %s: %s", s, why["failed_stage"], why["error"])
        logger.info("summary of %d sessions (%d failed)", len(sessions), len(failed))


def run_gps_static(input, output, params, wildcards, log) -> None:
    """Rule ``gps_static``: a phone on a surveyed marker -> precision/bias table and figure.

    Params: ``metrics`` (config section, as :class:`~sightline.settings.field.Metrics`),
    ``session`` (``truth``, ``paper``: the report's values or None, ``description``).
    """
    with stage_log(log, "gps_static") as logger:
        cfg = Metrics.from_mapping(param(params, "metrics"), "metrics")
        sess = dict(param(params, "session"))
        gps = pl.read_parquet(param(input, "gps"))
        truth = sess["truth"]
        stats = gs.gps_static_stats(gps, truth["lat"], truth["lon"], cfg.cep_levels)
        df = pl.DataFrame([gs.gps_static_row(wildcards.session, stats, sess.get("paper"))])
        write_csv(df, output.csv)
        fig.gps_static_figure(
            output.figure,
            gs.figure_title(wildcards.session, stats),
            gs.fixes_en(gps, truth["lat"], truth["lon"]),
            stats,
            float(cfg.ellipse_confidence),
        )
        page = pages.gps_static_page(wildcards.session, sess.get("description"), df)
        _write_page(output.html, page, output.figure)
        logger.info("%s: %d fixes", wildcards.session, stats["n_fixes"])
