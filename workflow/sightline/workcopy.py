"""A copy of the pipeline in another folder: the workflow, its config, data and profiles,
without outputs, ``.snakemake`` or the environment (what a rebuild or a test runs in)."""

from __future__ import annotations

import shutil
from pathlib import Path

#: What a working copy of the pipeline holds (raw sessions are copied as needed).
PIPELINE_ITEMS = ("Snakefile", "config", "profiles", "workflow", "data")


def copy_pipeline(src: str | Path, dest: str | Path) -> Path:
    """Copy :data:`PIPELINE_ITEMS` from ``src`` to ``dest`` (created), caches left out."""
    src, dest = Path(src), Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    for item in PIPELINE_ITEMS:
        path = src / item
        if path.is_dir():
            shutil.copytree(path, dest / item, ignore=shutil.ignore_patterns("__pycache__"))
        elif path.is_file():
            shutil.copy2(path, dest / item)
    return dest
