"""Provenance of stage artifacts: parameters, input checksums, package version and code.

Every artifact the pipeline writes records what produced it, from what, with which
parameters. Parquet artifacts carry it in the file's key/value metadata under the key
``sightline``; JSON artifacts carry it under a top-level ``provenance`` key. Nothing
time-dependent is recorded, so the same inputs and parameters give byte-identical files.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import polars as pl
import pyarrow.parquet as pq

from sightline import __version__
from sightline.codehash import CURRENT_CODE

METADATA_KEY = b"sightline"


def sha256_file(path: str | Path, chunk_bytes: int = 1 << 20) -> str:
    """Return the hex SHA-256 of a file, read in chunks (constant memory)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        while chunk := fh.read(chunk_bytes):
            h.update(chunk)
    return h.hexdigest()


def _jsonable(value: Any) -> Any:
    """Convert numpy scalars/arrays, paths and tuples into plain JSON values."""
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in sorted(value.items(), key=lambda kv: str(kv[0]))}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    if hasattr(value, "tolist"):
        return _jsonable(value.tolist())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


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
        The parameters the stage used (exactly those passed through ``params:``).
    inputs : iterable of path
        Input files; each is recorded with its SHA-256.

    Returns
    -------
    dict
        ``{"stage", "package", "version", "code": {module path: sha256}, "params",
        "inputs": {path: sha256}}``; ``code`` lists the package modules the stage runs
        (:mod:`sightline.codehash`).
    """
    return {
        "stage": stage,
        "package": "sightline",
        "version": __version__,
        "code": dict(CURRENT_CODE.get()),
        "params": _jsonable(dict(params or {})),
        "inputs": {str(p): sha256_file(p) for p in sorted(str(p) for p in inputs)},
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
    frame and provenance give the same bytes.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    table = df.to_arrow()
    record = provenance_record(stage, params, inputs)
    meta = dict(table.schema.metadata or {})
    meta[METADATA_KEY] = json.dumps(record, sort_keys=True).encode()
    table = table.replace_schema_metadata(meta)
    pq.write_table(table, path, compression="zstd", write_statistics=True)
    return path


def read_provenance(path: str | Path) -> dict[str, Any]:
    """Return the provenance record stored in a Parquet or JSON artifact."""
    path = Path(path)
    if path.suffix == ".json":
        return json.loads(path.read_text())["provenance"]
    meta = pq.read_schema(path).metadata or {}
    if METADATA_KEY not in meta:
        raise KeyError(f"{path}: no sightline provenance in the Parquet metadata")
    return json.loads(meta[METADATA_KEY])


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
    body = {**_jsonable(dict(payload)), "provenance": provenance_record(stage, params, inputs)}
    path.write_text(json.dumps(body, indent=2, sort_keys=True, allow_nan=False) + "\n")
    return path
