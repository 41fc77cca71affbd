"""Rule adapter of the index page (rule ``index``): ``reports/index.html``."""

from __future__ import annotations

from pathlib import Path

from sightline.adapters.common import stage_log
from sightline.report.index import write_index


def run(input, output, params, log) -> None:
    """List every file in the index's folder (``reports/``); the inputs are all other targets."""
    with stage_log(log, "index") as logger:
        missing = [str(p) for p in input if not Path(p).exists()]
        if missing:  # cannot happen under snakemake; guards direct calls
            logger.warning("inputs missing: %s", ", ".join(missing))
        reports_dir = Path(output[0]).parent
        path = write_index(
            reports_dir,
            output[0],
            dict(params.failed_sessions or {}),
            list(params.simulated_sessions or []),
        )
        logger.info("wrote %s listing the reports under %s", path, reports_dir)
