"""Rule adapters of the field-test family (``workflow/rules/field.smk``): ``pose``, ``pair``
and ``intersect`` (:mod:`.stages`), ``field_metrics``, ``field_summary`` and ``gps_static``
(:mod:`.reports`), and the helpers the rule file calls for its inputs and params.

Nothing here reads the Snakemake config: every value arrives through ``params``; the domain
code is in :mod:`sightline.field`.
"""

from sightline.adapters.field.reports import (
    gps_static_paper,
    run_gps_static,
    run_metrics,
    run_summary,
)
from sightline.adapters.field.stages import (
    log_start_clock_s,
    run_intersect,
    run_pair,
    run_pose,
)
from sightline.field.session import observer_files, session_info

__all__ = [
    "gps_static_paper",
    "log_start_clock_s",
    "observer_files",
    "run_gps_static",
    "run_intersect",
    "run_metrics",
    "run_pair",
    "run_pose",
    "run_summary",
    "session_info",
]
