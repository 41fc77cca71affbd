"""Helpers shared by the stage adapters: logging to the rule's log file."""

from __future__ import annotations

import logging
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path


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
