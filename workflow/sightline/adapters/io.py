"""Rule adapter of the io family: ``ingest``.

Raw log -> ``intermediate/<s>/<o>/streams/{acc,gyr,mag,gps,ori}.parquet``,
``streams/unread.parquet`` (lines the reader rejected) and ``streams/ingest.json``.
"""

from __future__ import annotations

from pathlib import Path

from sightline.adapters.common import param, stage_log
from sightline.io import ReadLimits, read_log
from sightline.layout import STREAMS, log_files
from sightline.provenance import write_json, write_parquet


def run_ingest(input, output, params, wildcards, log) -> None:
    """Rule ``ingest``: read the observer's raw log into canonical stream tables.

    ``params.limits`` (the config section ``limits``) bounds the reading; ``params.root`` is
    the session folder, out of which no log is read.
    """
    with stage_log(log, "ingest") as logger:
        raw = Path(param(input, "log"))
        fmt = param(params, "format")
        limits = ReadLimits.from_config(param(params, "limits", None))
        parsed = read_log(raw, fmt, limits, root=param(params, "root", None))
        inputs = log_files(raw)
        rec = {"format": fmt}
        for s in STREAMS:
            write_parquet(parsed.streams[s], param(output, s), "ingest", rec, inputs)
            logger.info(
                "%s: %d rows (%s)",
                s,
                parsed.streams[s].height,
                parsed.info["sources"].get(s, "absent"),
            )
        write_parquet(parsed.unread, param(output, "unread"), "ingest", rec, inputs)
        info = {**parsed.info, "path": str(raw)}
        write_json(info, param(output, "info"), "ingest", rec, inputs)
        logger.info(
            "%s read as %s: %d lines, %d rejected %s",
            raw,
            parsed.format,
            parsed.info["lines"],
            parsed.unread.height,
            parsed.info["unread_by_reason"],
        )
