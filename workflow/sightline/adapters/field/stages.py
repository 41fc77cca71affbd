"""Rule adapters of the field-test stages ``pose``, ``pair`` and ``intersect``.

Each reads its inputs, calls :mod:`sightline.field.pose`, :mod:`sightline.field.pairing` or
:mod:`sightline.field.intersect`, and writes the artifacts with their provenance.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import polars as pl

from sightline.adapters.common import param, stage_log
from sightline.errors import SightlineError
from sightline.field import intersect as fi
from sightline.field import pairing as pr
from sightline.field import pose as ps
from sightline.field import session as fs
from sightline.provenance import write_json, write_parquet
from sightline.settings.field import Intersection, Pairing, Pose


def read_by_observer(observers: Sequence[str], files: Sequence[str]) -> dict[str, pl.DataFrame]:
    """One Parquet file per observer, in the same order, read into ``{observer: frame}``."""
    return {o: pl.read_parquet(f) for o, f in zip(observers, files, strict=True)}


def log_start_clock_s(validation_json: str | Path) -> float | None:
    """The log's start on its own clock, s, from ``validation.json``
    (:func:`sightline.field.session.log_start_s`); None when the file or the value is missing.
    """
    try:
        report = json.loads(Path(validation_json).read_text())
    except (OSError, ValueError):
        return None
    return fs.log_start_s(report)


def run_pose(input, output, params, wildcards, log) -> None:
    """Rule ``pose``: orientation + GPS of one observer -> ``pose.parquet``.

    Inputs: ``orientation`` (this observer), ``gps`` (this observer's validated GPS),
    ``gps_all`` (every observer's validated GPS, for the session origin).
    Params: ``pose`` (config section as seen by the session, built as
    :class:`~sightline.settings.field.Pose`).
    """
    with stage_log(log, "pose") as logger:
        cfg = Pose.from_mapping(param(params, "pose"), "pose")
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
            cfg.interpolation,
            ori.height,
            gps.height,
            origin,
        )
        inputs = [param(input, "orientation"), *param(input, "gps_all")]
        write_parquet(pose, output[0], "pose", {**cfg.to_dict(), "origin": list(origin)}, inputs)


def run_pair(input, output, params, wildcards, log) -> None:
    """Rule ``pair``: every observer's poses -> ``pairs.parquet`` + ``pairing.json``.

    Params: ``pairing`` (config section, as :class:`~sightline.settings.field.Pairing`),
    ``session`` (``observers``, ``mode``, ``tolerance_s`` or None, ``window_s`` or None,
    ``clock_offset_s`` {observer: s}).
    """
    with stage_log(log, "pair") as logger:
        cfg = Pairing.from_mapping(param(params, "pairing"), "pairing")
        sess = dict(param(params, "session"))
        observers = list(sess["observers"])
        poses = [pl.read_parquet(f) for f in param(input, "poses")]
        validations = list(param(input, "validation"))
        mode = sess["mode"]
        tol = pr.tolerance_s(cfg, sess.get("tolerance_s"))
        starts = [log_start_clock_s(v) for v in validations]
        try:
            shifts = pr.clock_shifts(mode, observers, sess["clock_offset_s"], starts)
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
        rec_params = {**cfg.to_dict(), **sess, "tolerance_s": tol, "shift_s": shifts}
        inputs = [*param(input, "poses"), *validations]
        write_parquet(pairs, output.pairs, "pair", rec_params, inputs)
        write_json(report, output.report, "pair", rec_params, inputs)


def run_intersect(input, output, params, wildcards, log) -> None:
    """Rule ``intersect``: pairs + poses -> ``intersections.parquet`` (+ counts JSON).

    Params: ``intersection`` (config section, as
    :class:`~sightline.settings.field.Intersection`), ``session`` (``observers``, ``target``,
    ``surveyed``).
    """
    with stage_log(log, "intersect") as logger:
        cfg = Intersection.from_mapping(param(params, "intersection"), "intersection")
        sess = dict(param(params, "session"))
        pose_files = list(param(input, "poses"))
        poses = read_by_observer(sess["observers"], pose_files)
        pairs = pl.read_parquet(param(input, "pairs"))
        origin = fs.origin_of(next(iter(poses.values())))
        t_enu = fs.target_enu_of(fs.target_of(sess.get("target")), origin, poses)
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
        rec = {**cfg.to_dict(), **sess, "origin": list(origin)}
        inputs = [param(input, "pairs"), *pose_files]
        write_parquet(sols, output.intersections, "intersect", rec, inputs)
        write_json(counts, output.counts, "intersect", rec, inputs)
