"""Writers shared by the studies adapters (the Parquet + CSV twins, the HTML page), the typed
``study`` parameters of a rule, and the runner of the studies whose engine returns one frame."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple, TypeVar

import polars as pl
from great_tables import GT

from sightline.adapters.common import param, relpath, stage_log
from sightline.provenance import write_parquet
from sightline.report.tables import gt_table, write_csv, write_html_page
from sightline.settings import Section
from sightline.studies.pages import StudyPage

S = TypeVar("S", bound=Section)


def study_settings(params: Any, cls: type[S], stage: str) -> tuple[S, dict[str, Any]]:
    """The rule's ``study`` parameters as the section ``studies.<stage>``, and as given.

    Returns
    -------
    section : Section
        ``cls`` built from the rule's mapping (the engines, figures and pages take it).
    raw : dict
        The rule's mapping itself, which the provenance records (unchanged by typing).
    """
    raw = dict(param(params, "study"))
    return cls.from_mapping(raw, f"studies.{stage}"), raw


def inputs_of(input_: Any) -> list[str]:
    """The rule's input files as strings (none for the studies that draw their own data)."""
    return [str(p) for p in (list(input_) if input_ else [])]


def write_frame(
    df: pl.DataFrame, parquet: str, csv: str, stage: str, params: Mapping[str, Any], input_: Any
) -> None:
    """``df`` as Parquet (with the provenance of ``stage``, ``params``, inputs) and as CSV."""
    write_parquet(df, parquet, stage, params, inputs_of(input_))
    write_csv(df, csv)


def named(output: Any, roles: Sequence[str] | Mapping[str, str]) -> dict[str, str]:
    """Files of the rule's named outputs by figure role (``{role: output name}`` or names)."""
    pairs = roles.items() if isinstance(roles, Mapping) else ((r, r) for r in roles)
    return {role: str(param(output, name)) for role, name in pairs}


def write_page(
    html: str, title: str, tables: Sequence[GT], notes: Sequence[str], images: Sequence[Any]
) -> None:
    """The HTML page with its tables, notes and the figures linked relative to the page."""
    write_html_page(html, title, tables, notes, [relpath(p, html) for p in images])


def write_study_page(html: str, page: StudyPage, images: Sequence[str | Path]) -> None:
    """A study's page: its tables formatted to four decimals."""
    tables = [gt_table(df, caption, decimals=4) for df, caption in page.tables]
    write_page(html, page.title, tables, page.notes, images)


class SingleFrameStudy(NamedTuple):
    """A study whose engine returns one frame, and how its figures and page are made."""

    stage: str
    #: the config section class of ``studies.<stage>``
    settings: type[Section]
    engine: Callable[[Any], pl.DataFrame]
    #: ``(frame, section, rule output) -> figure files in page order``
    figures: Callable[[pl.DataFrame, Any, Any], Sequence[str | Path]]
    #: ``(frame, section) -> page``
    page: Callable[[pl.DataFrame, Any], StudyPage]


def run_single(study: SingleFrameStudy, input_: Any, output: Any, params: Any, log: Any) -> None:
    """The rule of ``study``: engine on the ``study`` section, the twins, figures, page."""
    cfg, raw = study_settings(params, study.settings, study.stage)
    with stage_log(log, study.stage) as logger:
        df = study.engine(cfg)
        write_frame(df, output.parquet, output.csv, study.stage, raw, input_)
        images = study.figures(df, cfg, output)
        write_study_page(output.html, study.page(df, cfg), images)
        logger.info(
            "%s: %d rows, %d excluded draws", study.stage, df.height, df["n_excluded"].sum()
        )
