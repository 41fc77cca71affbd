"""Numba's on-disk caches, invalidated by every source they were compiled from.

Numba's ``cache=True`` keys a compiled function by its own source file's modification time and
size only. A kernel that calls a compiled function of another module (the quaternion helpers
of :mod:`sightline.fusion.quatmath`), or that reads another module's constant (compiled in as
a literal), keeps its cached machine code when only that other module changes: the cache then
runs old code, and a rerun's results depend on which cache a copy of the tree carries.

:func:`guard_cache` closes the gap. Each kernel module calls it with its own name when it is
imported, before any of its functions is compiled or loaded: it hashes the module's source
closure (the module and every ``sightline`` module it imports, transitively:
:func:`sightline.codehash.closure_files`) and compares the digest with a stamp beside the
module's cache files (``__pycache__/<module>.numba-sources``). When they differ, that module's
cache files (``<module>.*.nbi``, ``<module>.*.nbc``) are removed, so numba compiles afresh and
writes new ones, and the stamp is rewritten. The digests use file contents, so a checkout or a
copy that keeps modification times cannot fool it either.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

#: The package's modules that define numba kernels (each calls :func:`guard_cache`); a test
#: checks that every module using ``njit`` is listed and calls it.
KERNEL_MODULES = (
    "sightline.fusion.prep_kernels",
    "sightline.fusion.quatmath",
    "sightline.fusion.report_ekf",
    "sightline.fusion.smoother_kernels",
    "sightline.studies.kernels",
)
STAMP_SUFFIX = ".numba-sources"


def sources_digest(files: list[Path]) -> str:
    """SHA-256 over the names and contents of ``files`` (in the given order)."""
    h = hashlib.sha256()
    for f in files:
        h.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


def invalidate_stale(cache_dir: Path, stem: str, digest: str) -> int:
    """Remove the numba cache files of module ``stem`` in ``cache_dir`` unless its stamp says
    ``digest``; then write the stamp. Returns the number of files removed.

    Nothing happens when ``cache_dir`` does not exist yet or cannot be written (numba then
    caches elsewhere or not at all, and compiles afresh).
    """
    stamp = cache_dir / f"{stem}{STAMP_SUFFIX}"
    try:
        if stamp.read_text() == digest:
            return 0
    except OSError:
        pass
    if not cache_dir.is_dir() or not os.access(cache_dir, os.W_OK):
        return 0
    removed = 0
    for pattern in (f"{stem}.*.nbi", f"{stem}.*.nbc"):
        for f in cache_dir.glob(pattern):
            try:
                f.unlink()
                removed += 1
            except FileNotFoundError:  # another process removed it first
                pass
    tmp = stamp.with_name(f"{stamp.name}.{os.getpid()}.tmp")
    tmp.write_text(digest)
    os.replace(tmp, stamp)
    return removed


def guard_cache(module: str) -> int:
    """Invalidate ``module``'s numba cache when its source closure changed (module docstring).

    Parameters
    ----------
    module : str
        Dotted name of a kernel module (``__name__`` when it calls this at import).

    Returns
    -------
    int
        Cache files removed.
    """
    from sightline.codehash import closure_files, module_file

    source = module_file(module)
    if source is None:
        return 0
    cache_dir = source.parent / "__pycache__"
    return invalidate_stale(cache_dir, source.stem, sources_digest(closure_files(module)))
