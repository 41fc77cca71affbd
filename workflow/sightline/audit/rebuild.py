"""``sightline audit --rebuild PATH``: make PATH again from its sources, with today's config and
code, in a temporary folder, and compare what comes out with the files here.

The lineage of PATH (its records, down to the raw logs) names the sources: the session folders
under ``raw/`` are copied whole (logs and ``session.yaml``), every other source file (data,
benchmark files) to the same relative path (a file outside the working folder, ``../x``, is
linked at the same place relative to the copy), with the workflow (``Snakefile``, ``workflow/``,
``config/``, ``data/``, ``profiles/``: today's config and code). Snakemake then builds PATH
there from nothing. Each artifact of the lineage is compared with its rebuilt twin:

* tables (``.csv``, ``.parquet``) value by value: the same columns in the same order and the
  same rows; numbers equal when ``|here - rebuilt| <= atol + rtol * |rebuilt|`` (both NaN or
  both null count as equal), text and booleans exactly;
* every other file byte for byte; when the bytes differ but the content without the record is
  the same (:func:`sightline.records.content_digest`), only the record differs, and the keys
  that differ are named.

Tables whose values agree within the tolerances count as no difference; anything else is a
difference. Exit status 0 when nothing differs, 1 otherwise (2: PATH has no record, or the
rebuild itself failed).
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path, PurePosixPath
from typing import Any

from sightline import records as rc
from sightline.audit.lineage import Lineage, Node, short
from sightline.audit.today import Today, differences
from sightline.workcopy import copy_pipeline

#: Default tolerances of table values (stated in the output).
RTOL = 1e-9
ATOL = 1e-12


def _copy_workflow(here: Path, there: Path, configfile: Path) -> None:
    # The compiled numba kernels come along (no compilation in the rebuild); they are trusted
    # because they are invalidated by every source they were compiled from
    # (sightline.compiled), and a kernel compiled afresh gives the same bits as the cached one
    # (sightline.fusion.quatmath.FASTMATH; tests/unit/fusion/test_compiled_determinism.py).
    copy_pipeline(here, there, keep_caches=True)
    if not (there / configfile).exists() and not configfile.is_absolute():
        (there / configfile).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(here / configfile, there / configfile)


def _depth_outside(sources: list[Node]) -> int:
    """How many folders above the working folder the sources reach (``../`` prefixes)."""
    depth = 0
    for node in sources:
        parts = PurePosixPath(node.id).parts
        depth = max(depth, next((i for i, p in enumerate(parts) if p != ".."), len(parts)))
    return depth


def _copy_sources(sources: list[Node], raw_dir: str, there: Path) -> list[str]:
    """Copy the sources into ``there`` at their relative paths: the session folders under
    ``raw/`` whole, every other file as itself; a file outside the working folder (a
    benchmark folder named ``../...`` in the config) is linked at its place beside ``there``
    (read only). Returns the sources that cannot be placed (absolute paths)."""
    problems = []
    raw = rc.relative(raw_dir).rstrip("/") + "/"
    for node in sources:
        path = node.id
        if os.path.isabs(path):
            problems.append(path)
            continue
        if path.startswith(raw):
            session = path[len(raw) :].split("/", 1)[0]
            if not (there / raw / session).exists() and Path(raw, session).is_dir():
                shutil.copytree(Path(raw, session), there / raw / session)
            continue
        target = Path(os.path.normpath(there / path))
        if not node.exists or target.exists():
            continue
        target.parent.mkdir(parents=True, exist_ok=True)
        if path.startswith("../"):
            target.symlink_to(Path(path).resolve())
        else:
            shutil.copy2(path, target)
    return problems


def _n(n: int, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def _snakemake() -> list[str]:
    exe = Path(sys.executable).parent / "snakemake"
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "snakemake"]


def _read_table(path: Path) -> Any:
    import polars as pl

    if path.suffix == ".parquet":
        return pl.read_parquet(path)
    from sightline.report.tables import read_csv

    return read_csv(path, infer_schema_length=None)


def compare_tables(here: Path, there: Path, rtol: float, atol: float) -> tuple[bool, str]:
    """(equal within the tolerances, what differs or the largest difference)."""
    import numpy as np
    import polars as pl

    try:
        a, b = _read_table(here), _read_table(there)
    except Exception as exc:  # an unreadable table is a difference, said as such
        return False, f"cannot be read as a table: {exc}"
    if a.columns != b.columns:
        gone = [c for c in b.columns if c not in a.columns]
        new = [c for c in a.columns if c not in b.columns]
        return False, f"columns differ (only rebuilt: {gone}; only here: {new})"
    if a.height != b.height:
        return False, f"{a.height} rows here, {b.height} rebuilt"
    largest, problems = 0.0, []
    for col in a.columns:
        x, y = a[col], b[col]
        if x.dtype.is_numeric() and y.dtype.is_numeric() and not x.dtype.is_integer():
            xv = x.cast(pl.Float64).to_numpy()
            yv = y.cast(pl.Float64).to_numpy()
            close = np.isclose(xv, yv, rtol=rtol, atol=atol, equal_nan=True)
            diff = np.abs(xv - yv)
            finite = np.isfinite(diff)
            if finite.any():
                largest = max(largest, float(np.max(diff[finite])))
        else:
            close = np.array([u == v for u, v in zip(x.to_list(), y.to_list(), strict=True)])
        bad = np.flatnonzero(~close)
        if len(bad):
            i = int(bad[0])
            problems.append(
                f"{col}: {len(bad)} of {a.height} rows differ (row {i}: here {x[i]!r}, "
                f"rebuilt {y[i]!r})"
            )
    if problems:
        return False, "; ".join(problems)
    return True, f"values equal within tolerance (largest difference {largest:.3g})"


def _record_difference(here: dict | None, there: dict | None) -> str:
    if here is None or there is None:
        return "the record is missing on one side"
    keys = sorted(
        k for k in set(here) | set(there) if k != "content" and here.get(k) != there.get(k)
    )
    parts = []
    for k in keys:
        if k == "params":
            d = differences(here.get(k), there.get(k), "")
            parts.append("params " + ", ".join(f"{p}: {o} -> {n}" for p, o, n in d[:5]))
        elif k in ("inputs", "code"):
            a, b = here.get(k) or {}, there.get(k) or {}
            names = sorted(p for p in set(a) | set(b) if a.get(p) != b.get(p))
            parts.append(f"{k} " + ", ".join(names[:5]) + (" ..." if len(names) > 5 else ""))
        else:
            parts.append(k)
    return "; ".join(parts) or "nothing"


def compare(path: str, there: Path, rtol: float, atol: float) -> tuple[str, str]:
    """(``identical`` | ``equal`` | ``differs`` | ``missing``, detail) for one artifact."""
    here_p, there_p = Path(path), there / path
    if not here_p.is_file() and not there_p.is_file():
        return "identical", "missing here and rebuilt"
    if not there_p.is_file():
        return "missing", "not made by the rebuild"
    if not here_p.is_file():
        return "missing", "missing here (made by the rebuild)"
    a, b = here_p.read_bytes(), there_p.read_bytes()
    if a == b:
        return "identical", f"byte for byte ({short(rc.sha256_bytes(a), 8)})"
    kind = rc.kind_of(path)
    if path.endswith((".csv", ".parquet")):
        ok, detail = compare_tables(here_p, there_p, rtol, atol)
        if ok:
            rec = _record_difference(rc.read_record(here_p), rc.read_record(there_p))
            return "equal", detail + ("" if rec == "nothing" else f"; record differs: {rec}")
        return "differs", detail
    if rc.content_digest(a, kind) == rc.content_digest(b, kind):
        rec = _record_difference(rc.embedded_record(a, kind), rc.embedded_record(b, kind))
        return "differs", f"same content, record differs: {rec}"
    return (
        "differs",
        f"bytes differ ({short(rc.sha256_bytes(a), 8)} here, "
        f"{short(rc.sha256_bytes(b), 8)} rebuilt)",
    )


def rebuild(args: argparse.Namespace) -> int:
    path = rc.relative(args.paths[0])
    rtol = RTOL if args.rtol is None else args.rtol
    atol = ATOL if args.atol is None else args.atol
    today = Today(args.configfile)
    lineage = Lineage(today)
    lineage.add([path])
    lineage.check()
    if lineage.nodes[path].record is None:
        print(f"sightline audit: {path}: no provenance record, nothing to rebuild", file=sys.stderr)
        return 2
    nodes = lineage.reachable()
    artifacts = [n for n in nodes if n.kind == "artifact"]
    sources = [n for n in nodes if n.kind == "source"]
    top = Path(tempfile.mkdtemp(prefix="sightline-rebuild-"))
    # the copy sits deep enough in the temporary folder for sources named ../x to fit
    there = top.joinpath(*["up"] * _depth_outside(sources), "work")
    there.mkdir(parents=True)
    try:
        _copy_workflow(Path("."), there, args.configfile)
        outside = _copy_sources(sources, today.path_of("raw_dir", "raw"), there)
        if outside:
            print(
                f"sightline audit: sources with absolute paths cannot be copied: {outside}",
                file=sys.stderr,
            )
            return 2
        log = there / "rebuild.log"
        print(
            f"rebuilding {path} ({_n(len(artifacts), 'artifact')} from "
            f"{_n(len(sources), 'source')}) in {there}"
        )
        env = {**os.environ, "PYTHONPATH": str(there / "workflow")}
        cmd = [*_snakemake(), path, "--cores", str(args.cores)]
        if rc.relative(args.configfile) != "config/config.yaml":  # the Snakefile's own
            cmd += ["--configfile", str(args.configfile)]
        with open(log, "w") as fh:
            proc = subprocess.run(
                cmd, cwd=there, stdout=fh, stderr=subprocess.STDOUT, env=env, check=False
            )
        if proc.returncode not in (0, 3):  # 3: some sessions failed (their records stand in)
            tail = log.read_text(errors="replace").splitlines()[-20:]
            print("\n".join(["sightline audit: the rebuild failed:", *tail]), file=sys.stderr)
            return 2
        print(
            f"tables compared value by value: |here - rebuilt| <= {atol:g} + {rtol:g} * "
            f"|rebuilt| for numbers, text exactly; every other file byte for byte"
        )
        counts = dict.fromkeys(("identical", "equal", "differs", "missing"), 0)
        for node in sorted(artifacts, key=lambda n: (n.id != path, n.id)):
            status, detail = compare(node.id, there, rtol, atol)
            counts[status] += 1
            if status != "identical" or node.id == path:
                print(f"{status:9} {node.id}  {detail}")
        print(
            f"{_n(len(artifacts), 'artifact')}: {counts['identical']} identical byte for byte, "
            f"{counts['equal']} tables equal within tolerance, {counts['differs']} differ, "
            f"{counts['missing']} missing on one side"
        )
        return 1 if counts["differs"] or counts["missing"] else 0
    finally:
        if args.keep:
            print(f"kept {there}")
        else:
            shutil.rmtree(top, ignore_errors=True)
