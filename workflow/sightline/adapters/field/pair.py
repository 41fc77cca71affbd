"""Rule adapter of ``pair``: every observer's poses -> paired epochs
(:mod:`sightline.field.pairing`)."""

from __future__ import annotations

import json
from pathlib import Path

import polars as pl

from sightline.adapters.common import param, stage_log
from sightline.errors import SightlineError
from sightline.field import pairing as pr
from sightline.field import session as fs
from sightline.provenance import write_json, write_parquet
from sightline.settings.field import Pairing


def log_start_clock_s(validation_json: str | Path) -> float | None:
    """The log's start on its own clock, s, from ``validation.json``
    (:func:`sightline.field.session.log_start_s`); None when the file or the value is missing.
    """
    try:
        report = json.loads(Path(validation_json).read_text())
    except (OSError, ValueError):
        return None
    return fs.log_start_s(report)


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
