"""Helpers shared by the stage adapters: parameter access, relative links, the rule's log."""

from __future__ import annotations

import logging
import os
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

_REQUIRED = object()


def param(obj: Any, name: str, default: Any = _REQUIRED) -> Any:
    """Named item of a Snakemake ``input`` / ``output`` / ``params`` object, or of a mapping.

    Parameters
    ----------
    obj : snakemake.io.Namedlist or mapping
        The rule's ``input``, ``output`` or ``params`` (or a plain dict in direct calls).
    name : str
        The item's name.
    default : any, optional
        Returned when the item is missing; without it a missing item is a ``KeyError``
        naming it.
    """
    if isinstance(obj, Mapping):
        if name in obj:
            return obj[name]
    elif hasattr(obj, name):
        return getattr(obj, name)
    if default is _REQUIRED:
        raise KeyError(f"rule item {name!r} is missing")
    return default


def first_file(obj: Any, name: str) -> str | None:
    """The first file of an optional (possibly list-valued) named input, or ``None``."""
    value = param(obj, name, None)
    if not value:
        return None
    if isinstance(value, (str, Path)):
        return str(value)
    return str(list(value)[0])


def relpath(target: str | Path, page: str | Path) -> str:
    """Link from the HTML ``page`` to ``target`` (both paths from the same root)."""
    return os.path.relpath(target, Path(page).parent)


@contextmanager
def stage_log(log_files: Sequence[str], name: str) -> Iterator[logging.Logger]:
    """A logger writing to the rule's first log file for the duration of the block.

    Any exception raised in the block is logged (with its message, which names the file or
    key at fault) and re-raised so that Snakemake marks the job failed.
    """
    # One logger per log file: jobs may run concurrently in threads of one process.
    logger = logging.getLogger(f"sightline.{name}.{log_files[0] if log_files else id(log_files)}")
    logger.setLevel(logging.INFO)
    logger.propagate = False
    handler: logging.Handler
    if log_files:
        Path(log_files[0]).parent.mkdir(parents=True, exist_ok=True)
        handler = logging.FileHandler(log_files[0], mode="w")
    else:
        handler = logging.NullHandler()
    handler.setFormatter(logging.Formatter(f"%(levelname)s sightline.{name}: %(message)s"))
    logger.addHandler(handler)
    try:
        yield logger
    except Exception as exc:
        logger.error("%s", exc)
        raise
    finally:
        logger.removeHandler(handler)
        handler.close()


def read_by_observer(observers: Sequence[str], files: Sequence[str]) -> dict[str, Any]:
    """One Parquet file per observer, in the same order, read into ``{observer: polars frame}``."""
    import polars as pl

    return {o: pl.read_parquet(f) for o, f in zip(observers, files, strict=True)}
