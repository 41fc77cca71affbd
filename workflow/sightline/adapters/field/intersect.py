"""Rule adapter of ``intersect``: paired epochs + poses -> intersections
(:mod:`sightline.field.intersect`)."""

from __future__ import annotations

import polars as pl

from sightline.adapters.common import param, read_by_observer, stage_log
from sightline.field import intersect as fi
from sightline.field import session as fs
from sightline.provenance import write_json, write_parquet
from sightline.settings.field import Intersection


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
