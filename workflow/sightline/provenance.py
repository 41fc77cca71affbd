"""Provenance of stage artifacts: parameters, input checksums, package version and code.

Every artifact the pipeline writes records what produced it, from what, with which
parameters (:mod:`sightline.records`: the record of the running job and where each format
keeps it). Parquet artifacts carry it in the file's key/value metadata under the key
``sightline``; JSON artifacts carry it under a top-level ``provenance`` key. Nothing
time-dependent is recorded, so the same inputs and parameters give byte-identical files.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from sightline import __version__
from sightline.codehash import CURRENT_CODE
from sightline.records import (
    PARQUET_KEY,
    current_record,
    in_job,
    json_with_record,
    jsonable,
    parquet_with_record,
    read_record,
    relative,
    sha256_file,
)

if TYPE_CHECKING:
    import polars as pl

METADATA_KEY = PARQUET_KEY
__all__ = ["provenance_record", "read_provenance", "sha256_file", "write_json", "write_parquet"]


def provenance_record(
    stage: str,
    params: Mapping[str, Any] | None = None,
    inputs: Iterable[str | Path] = (),
) -> dict[str, Any]:
    """Build the provenance record of one artifact.

    Parameters
    ----------
    stage : str
        Name of the rule / stage that produced the artifact.
    params : mapping, optional
        The parameters the stage used.
    inputs : iterable of path
        Input files; each is recorded with its SHA-256.

    Returns
    -------
    dict
        Inside a job (:func:`sightline.records.job_context`, opened by the adapter runner) the
        job's record (:mod:`sightline.records`: the rule's stage, params, inputs, outputs,
        code), with ``params`` given here kept as ``details``. Outside a job (an adapter
        called directly) ``{"stage", "package", "version", "code": {module path: sha256},
        "params", "inputs": {path: sha256}}`` from the arguments.
    """
    job = current_record(dict(params or {}))
    if job is not None:
        return job
    return {
        "stage": stage,
        "package": "sightline",
        "version": __version__,
        "code": dict(CURRENT_CODE.get()),
        "params": jsonable(dict(params or {})),
        "inputs": {relative(p): sha256_file(p) for p in sorted(str(p) for p in inputs)},
    }


def write_parquet(
    df: pl.DataFrame,
    path: str | Path,
    stage: str,
    params: Mapping[str, Any] | None = None,
    inputs: Iterable[str | Path] = (),
) -> Path:
    """Write ``df`` to Parquet with its provenance in the file metadata.

    The file is written with fixed settings (zstd, no statistics timestamps) so that the same
    frame and provenance give the same bytes; in a job the record's ``content`` is the digest
    of the data pages.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    record = provenance_record(stage, params, inputs)
    parquet_with_record(
        df.to_arrow(), path, record, in_job(), compression="zstd", write_statistics=True
    )
    return path


def read_provenance(path: str | Path) -> dict[str, Any]:
    """Return the provenance record stored in an artifact (any format, or its sidecar)."""
    record = read_record(path)
    if record is None:
        raise KeyError(f"{path}: no sightline provenance record")
    return record


def write_json(
    payload: Mapping[str, Any],
    path: str | Path,
    stage: str,
    params: Mapping[str, Any] | None = None,
    inputs: Iterable[str | Path] = (),
) -> Path:
    """Write a JSON artifact with a ``provenance`` key (sorted keys, stable bytes)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    record = provenance_record(stage, params, inputs)
    path.write_text(json_with_record(jsonable(dict(payload)), record, content=in_job()))
    return path
