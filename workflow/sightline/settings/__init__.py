"""Typed settings of the pipeline: one frozen dataclass per ``config/config.yaml`` section.

:class:`Config` is the whole file; each section class lives with its family's module here
(``studies``, ``field``, ``validation``, ``calibration``, ``fusion``). The JSON schema that
Snakemake validates ``config/config.yaml`` against (``workflow/schemas/config.schema.json``) is
generated from these classes by :func:`config_schema` (``sightline config-schema --write``), so
adding a parameter is one field here plus its line in ``config/config.yaml``. This package
imports nothing heavy: the rule files and the command line may use it at parse time.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from sightline.settings.base import Section, section_schema, setting
from sightline.settings.calibration import Calibration
from sightline.settings.field import Intersection, Metrics, Pairing, Pose
from sightline.settings.fusion import Benchmarks, Fusion
from sightline.settings.limits import Limits
from sightline.settings.planning import Planning
from sightline.settings.studies import Studies, ZeroError
from sightline.settings.validation import Validation

__all__ = ["Config", "Paths", "Section", "config_schema", "setting"]

SCHEMA_DRAFT = "https://json-schema.org/draft/2020-12/schema"


@dataclass(frozen=True)
class Paths(Section):
    """``paths``: where the pipeline reads and writes."""

    DESCRIPTION = "Folders and data files the pipeline reads and writes."
    raw_dir: str = setting(
        "raw", "path", "folder of session folders (each with a session.yaml)", minLength=1
    )
    intermediate_dir: str = setting(
        "intermediate", "path", "stage artifacts (Parquet/JSON), per session", minLength=1
    )
    reports_dir: str = setting(
        "reports", "path", "CSV + HTML + PNG reports, index.html", minLength=1
    )
    paper_values: str = setting(
        "data/paper_values.yaml",
        "path",
        "the reference report's numbers, transcribed as data",
        minLength=1,
    )


@dataclass(frozen=True)
class Config(Section):
    """The whole ``config/config.yaml``: every tunable of the pipeline, by section."""

    DESCRIPTION = (
        "Every tunable of the Sightline pipeline. Each section is owned by one stage family."
    )
    paths: Paths = setting(Paths, "", "folders and data files")
    zero_error: ZeroError = setting(ZeroError, "", "zero-error validation of the geometry")
    studies: Studies = setting(Studies, "", "Monte Carlo studies of report Chapter 5")
    pose: Pose = setting(Pose, "", "per observer: GPS track joined with the orientation stream")
    pairing: Pairing = setting(Pairing, "", "per session: which epochs belong together")
    intersection: Intersection = setting(
        Intersection, "", "per session: lines of sight -> target estimates"
    )
    metrics: Metrics = setting(Metrics, "", "per session and summary: error statistics")
    validation: Validation = setting(Validation, "", "what a usable log is")
    limits: Limits = setting(Limits, "", "what one session's input may cost")
    calibration: Calibration = setting(Calibration, "", "calibrate stage (report Section 4.1)")
    fusion: Fusion = setting(Fusion, "", "fuse stage: orientation per sample and pointing angles")
    benchmarks: Benchmarks = setting(Benchmarks, "", "the BROAD benchmark of the fusion methods")
    planning: Planning = setting(Planning, "", "plans of field tests: where observers should stand")


def config_schema() -> dict[str, Any]:
    """The JSON schema of ``config/config.yaml``, generated from :class:`Config`."""
    return {
        "$schema": SCHEMA_DRAFT,
        "title": "config/config.yaml",
        **section_schema(Config),
    }
