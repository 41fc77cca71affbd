"""Writers shared by the studies adapters (the Parquet + CSV twins, the HTML page), the typed
``study`` parameters of a rule, the chunk jobs of the Monte Carlo studies and the reading of
their tables by the gather job, and the runner of the studies whose gather returns one frame.

A Monte Carlo study is a chunk rule (``<study>_chunk``, one job per chunk: :func:`run_chunk`
writes the tables the engine's ``*_chunk`` returns, one Parquet file each) and a gather rule
(``<study>``: :func:`chunk_tables` reads every chunk's tables for the engine's ``*_gather``,
after checking that each was drawn with the gather's parameters). The gather's tables are the
same for any chunk count (so are its CSVs, byte for byte); the provenance records of its files
name the chunk files it read.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple, TypeVar

import polars as pl
from great_tables import GT

from sightline.adapters.common import param, relpath, stage_log
from sightline.errors import ConfigError
from sightline.provenance import read_provenance, write_parquet
from sightline.records import jsonable
from sightline.report.tables import gt_table, write_csv, write_html_page
from sightline.settings import Section
from sightline.studies import blocks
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


def _listed(value: Any) -> list[Any]:
    return list(value) if isinstance(value, list | tuple) else [value]


# --------------------------------------------------------------------------------------------
# chunk jobs and the gather's tables
# --------------------------------------------------------------------------------------------


class ChunkedStudy(NamedTuple):
    """A Monte Carlo study's chunk step: ``chunk(section, blocks) -> {table: frame}``."""

    stage: str
    #: the config section class of ``studies.<stage>``
    settings: type[Section]
    chunk: Callable[[Any, range], Mapping[str, pl.DataFrame]]


#: Keys a chunk file's record adds to the study's parameters.
CHUNK_KEYS = ("chunk", "chunks")


def _chunk_params(raw: Mapping[str, Any], chunk: int, chunks: int) -> dict[str, Any]:
    return {**raw, "chunk": chunk, "chunks": chunks}


def _drawn_with(path: str) -> dict[str, Any]:
    """The study parameters a chunk file was drawn with (its record's ``details`` in a job,
    else its ``params``), without the chunk keys."""
    rec = read_provenance(path)
    drawn = dict(rec.get("details") or rec.get("params") or {})
    return {k: v for k, v in drawn.items() if k not in CHUNK_KEYS}


def run_chunk(study: ChunkedStudy, output: Any, params: Any, wildcards: Any, log: Any) -> None:
    """One chunk job of ``study``: draw its blocks, write each table to the output so named.

    ``params.chunks`` is the chunk count and ``wildcards.chunk`` this job's index.
    """
    from sightline.adapters.runner import job_threads
    from sightline.studies.kernels import set_threads

    set_threads(job_threads())  # the chunk rule's threads: for the parallel kernels
    cfg, raw = study_settings(params, study.settings, study.stage)
    chunks, chunk = int(param(params, "chunks")), int(wildcards.chunk)
    with stage_log(log, f"{study.stage}_chunk") as logger:
        total = blocks.n_blocks(int(cfg.iterations), int(cfg.block_draws))
        mine = blocks.chunk_blocks(total, chunks, chunk)
        if len(mine) and (len(mine) * int(cfg.block_draws)) >= 2**32:
            raise ConfigError(
                f"studies.{study.stage}: {len(mine) * cfg.block_draws} draws in one chunk "
                "overflow its histogram counts; raise studies.chunks"
            )
        for name, df in study.chunk(cfg, mine).items():
            write_parquet(
                df, param(output, name), f"{study.stage}_chunk", _chunk_params(raw, chunk, chunks)
            )
        logger.info(
            "%s chunk %d of %d: blocks %s of %d (%d draws per block)",
            study.stage,
            chunk + 1,
            chunks,
            f"{mine.start}..{mine.stop - 1}" if len(mine) else "none",
            total,
            cfg.block_draws,
        )


def chunk_tables(
    input_: Any, names: Sequence[str], stage: str, raw: Mapping[str, Any]
) -> dict[str, Iterator[pl.DataFrame]]:
    """The gather's tables: ``{name: every chunk's table, read one by one}``.

    Raises
    ------
    ConfigError
        Naming the file, when a chunk was drawn with other study parameters than the gather's
        (a chunk file left from another configuration).
    """
    expected = jsonable(dict(raw))

    def read(files: list[str]) -> Iterator[pl.DataFrame]:
        for f in files:
            got = _drawn_with(f)
            if got != expected:
                diff = sorted(k for k in set(got) | set(expected) if got.get(k) != expected.get(k))
                raise ConfigError(
                    f"{f}: drawn with other studies.{stage} values ({', '.join(diff)}) than the "
                    "gather uses; delete it and rerun"
                )
            yield pl.read_parquet(f)

    return {name: read([str(p) for p in _listed(param(input_, name))]) for name in names}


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
    """A study whose gather returns one frame, and how its figures and page are made."""

    stage: str
    #: the config section class of ``studies.<stage>``
    settings: type[Section]
    #: ``(section, chunk tables) -> frame``
    gather: Callable[[Any, Mapping[str, Any]], pl.DataFrame]
    #: names of the chunk tables the gather reads (the rule's inputs of those names)
    tables: tuple[str, ...]
    #: ``(frame, section, rule output) -> figure files in page order``
    figures: Callable[[pl.DataFrame, Any, Any], Sequence[str | Path]]
    #: ``(frame, section) -> page``
    page: Callable[[pl.DataFrame, Any], StudyPage]


def run_single(study: SingleFrameStudy, input_: Any, output: Any, params: Any, log: Any) -> None:
    """The gather rule of ``study``: the chunks' tables gathered, the twins, figures, page."""
    cfg, raw = study_settings(params, study.settings, study.stage)
    with stage_log(log, study.stage) as logger:
        df = study.gather(cfg, chunk_tables(input_, study.tables, study.stage, raw))
        write_frame(df, output.parquet, output.csv, study.stage, raw, input_)
        images = study.figures(df, cfg, output)
        write_study_page(output.html, study.page(df, cfg), images)
        logger.info(
            "%s: %d rows, %d excluded draws", study.stage, df.height, df["n_excluded"].sum()
        )
