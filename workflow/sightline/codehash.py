"""Code fingerprints: which package modules a stage runs, and their SHA-256.

A rule names the adapter module its ``run:`` block calls. :func:`code_fingerprint` follows
that module's imports within the ``sightline`` package, transitively (imports inside functions
included: they run too), adds the ``__init__`` of every package on the way and the data files
beside the modules (``prose.yaml``, ``defaults.yaml``: the pages' wording and the simulator's
defaults are code in effect), and returns ``{path relative to the repository root: sha256}``.

The mapping is part of each rule's ``params`` (so editing a module reruns exactly the stages
that import it, and reverting the edit reruns them again) and of the provenance record of every
artifact (key ``code``). It reads files only; it imports nothing, so it is cheap at parse time.
"""

from __future__ import annotations

import ast
import hashlib
import json
import os
from contextvars import ContextVar
from functools import cache
from pathlib import Path

PACKAGE = "sightline"
PACKAGE_DIR = Path(__file__).resolve().parent
REPO_ROOT = PACKAGE_DIR.parents[1]
DATA_SUFFIXES = (".yaml", ".yml", ".json")

#: The code fingerprint of the job running in this thread (set by the adapter runner; the
#: provenance record of every artifact the job writes carries it under ``code``).
CURRENT_CODE: ContextVar[tuple[tuple[str, str], ...]] = ContextVar("sightline_code", default=())


def module_file(name: str) -> Path | None:
    """The source file of a dotted ``sightline`` module, or ``None`` when there is none."""
    if name != PACKAGE and not name.startswith(PACKAGE + "."):
        return None
    parts = name.split(".")[1:]
    if not parts:
        return PACKAGE_DIR / "__init__.py"
    rel = Path(*parts)
    for candidate in (PACKAGE_DIR / rel / "__init__.py", PACKAGE_DIR / rel.with_suffix(".py")):
        if candidate.is_file():
            return candidate
    return None


def _package_of(name: str, path: Path) -> str:
    return name if path.name == "__init__.py" else name.rpartition(".")[0]


def _imported_names(source: bytes, filename: str, package: str) -> list[str]:
    """Every module name an ``import`` statement of ``source`` names (absolute), sorted."""
    tree = ast.parse(source, filename=filename)
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = _absolute(node, package)
            if base is None:
                continue
            found.add(base)
            # `from pkg import mod` imports the submodule when there is one
            found.update(f"{base}.{alias.name}" for alias in node.names)
    return sorted(found)


def _cache_file() -> Path:
    root = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(root) / "sightline" / "module-imports.json"


_UNSAVED: set[str] = set()


@cache
def _import_cache() -> dict[str, list[str]]:
    try:
        data = json.loads(_cache_file().read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def _save_import_cache() -> None:
    """Write the cache atomically (several planning processes may write at once)."""
    path = _cache_file()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
        tmp.write_text(json.dumps(_import_cache(), sort_keys=True), encoding="utf-8")
        os.replace(tmp, path)
        _UNSAVED.clear()
    except OSError:  # a read-only home: the cache is an optimisation only
        pass


@cache
def direct_imports(name: str) -> frozenset[str]:
    """The ``sightline`` modules that module ``name`` imports (anywhere in its body).

    Parsing every module of a closure costs about half a second per workflow parse, so the
    imported names are cached in ``~/.cache/sightline/module-imports.json`` under the module
    name and the SHA-256 of its source: a cached entry is exact for that content.
    """
    path = module_file(name)
    if path is None:
        return frozenset()
    source = path.read_bytes()
    key = f"{name}:{hashlib.sha256(source).hexdigest()}"
    cached = _import_cache().get(key)
    if not isinstance(cached, list):
        cached = _imported_names(source, str(path), _package_of(name, path))
        _import_cache()[key] = cached
        _UNSAVED.add(key)
    return frozenset(m for m in cached if module_file(m) is not None)


def _absolute(node: ast.ImportFrom, package: str) -> str | None:
    if node.level == 0:
        return node.module
    parts = package.split(".")
    if node.level > len(parts):
        return None
    base = ".".join(parts[: len(parts) - node.level + 1])
    return f"{base}.{node.module}" if node.module else base


def _with_parents(name: str) -> list[str]:
    parts = name.split(".")
    return [".".join(parts[: i + 1]) for i in range(len(parts))]


@cache
def module_closure(name: str) -> frozenset[str]:
    """``name``, every ``sightline`` module it imports transitively, and their packages."""
    seen: set[str] = set()
    todo = [name]
    while todo:
        current = todo.pop()
        for mod in _with_parents(current):
            if mod not in seen and module_file(mod) is not None:
                seen.add(mod)
                todo.extend(direct_imports(mod))
    return frozenset(seen)


@cache
def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def closure_files(name: str) -> list[Path]:
    """Source files of :func:`module_closure` plus the data files beside them, sorted."""
    files = {module_file(m) for m in module_closure(name)}
    folders = {f.parent for f in files if f is not None}
    for folder in folders:
        files.update(p for p in folder.iterdir() if p.suffix in DATA_SUFFIXES and p.is_file())
    return sorted(f for f in files if f is not None)


def code_fingerprint(*modules: str) -> dict[str, str]:
    """``{path relative to the repository root: sha256}`` of what ``modules`` run.

    Parameters
    ----------
    *modules : str
        Dotted module names (the adapter module(s) a rule calls).

    Returns
    -------
    dict
        Sorted by path; paths use ``/``.
    """
    files: set[Path] = set()
    for name in modules:
        if module_file(name) is None:
            raise ValueError(f"{name}: no such module in the {PACKAGE} package")
        files.update(closure_files(name))
    if _UNSAVED:
        _save_import_cache()
    return {f.relative_to(REPO_ROOT).as_posix(): _sha256(f) for f in sorted(files)}
