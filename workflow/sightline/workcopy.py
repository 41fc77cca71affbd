"""A copy of the pipeline in another folder: the workflow, its config, data and profiles,
without outputs, ``.snakemake`` or the environment (what a rebuild or a test runs in)."""

from __future__ import annotations

import shutil
from pathlib import Path

#: What a working copy of the pipeline holds (raw sessions are copied as needed).
PIPELINE_ITEMS = ("Snakefile", "config", "profiles", "workflow", "data")


def copy_pipeline(src: str | Path, dest: str | Path, keep_caches: bool = False) -> Path:
    """Copy :data:`PIPELINE_ITEMS` from ``src`` to ``dest`` (created).

    ``__pycache__`` folders are left out unless ``keep_caches``: they hold the compiled numba
    kernels (``*.nbi``, ``*.nbc``), which numba loads in the copy when the source file's size and
    time stamp match (``copytree`` keeps them), so a copy that runs its own package does not
    compile every kernel again; a kernel whose source differs is compiled afresh.
    """
    src, dest = Path(src), Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    ignore = None if keep_caches else shutil.ignore_patterns("__pycache__")
    for item in PIPELINE_ITEMS:
        path = src / item
        if path.is_dir():
            shutil.copytree(path, dest / item, ignore=ignore)
        elif path.is_file():
            shutil.copy2(path, dest / item)
    return dest
