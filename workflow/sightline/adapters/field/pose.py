"""Rule adapter of ``pose``: orientation + GPS of one observer -> ``pose.parquet``
(:mod:`sightline.field.pose`)."""

from __future__ import annotations

import polars as pl

from sightline.adapters.common import param, stage_log
from sightline.errors import SightlineError
from sightline.field import pose as ps
from sightline.provenance import write_parquet
from sightline.settings.field import Pose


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
