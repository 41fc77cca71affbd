#!/usr/bin/env python
"""Pipeline timing: cold run, no-op rerun, and a rerun after changing one EKF parameter.

Runs Snakemake in a temporary copy of the repository (the working tree is never touched), with
the environment already installed:

1. **cold**: ``snakemake --cores N`` from nothing (all bundled sessions and all studies);
2. **no-op**: the same command again, nothing changed (must do no job);
3. **EKF change**: one numeric key of the fusion section of ``config/config.yaml`` is scaled,
   and the run repeated; the rules that ran are listed (they must be the fuse stage and what
   follows it: nothing upstream of fuse re-runs).

Usage::

    .venv/bin/python scripts/bench_pipeline.py [--cores 2] [--param ekf.gyro_noise_rad_s]
        [--keep DIR] [--target TARGET ...]

Prints the three wall-clock times (seconds) and the re-run rules; exits non-zero when the no-op
run did work or the parameter change re-ran a rule upstream of fuse.
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
COPY_ITEMS = (
    "Snakefile",
    "config",
    "profiles",
    "workflow",
    "data",
    "raw",
    "pyproject.toml",
    "Makefile",
)
#: Rules that must not re-run after a fusion parameter changes (they are upstream of fuse).
UPSTREAM_OF_FUSE = re.compile(r"^(check_session|ingest|validate|calibrate\w*)$")
FUSION_SECTIONS = ("ekf", "fusion", "fuse")


def copy_repo(dest: Path) -> None:
    """Copy the inputs of the pipeline (no outputs, no .snakemake, no .venv)."""
    for item in COPY_ITEMS:
        src = REPO / item
        if src.is_dir():
            shutil.copytree(src, dest / item, ignore=shutil.ignore_patterns("__pycache__"))
        elif src.exists():
            shutil.copy2(src, dest / item)


def snakemake(workdir: Path, cores: int, targets: list[str], *extra: str) -> tuple[float, str]:
    """Run snakemake in ``workdir``; return (wall seconds, combined output)."""
    cmd = [str(REPO / ".venv" / "bin" / "snakemake"), "--cores", str(cores), *extra, *targets]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=workdir, capture_output=True, text=True)
    dt = time.perf_counter() - t0
    out = proc.stdout + proc.stderr
    if proc.returncode != 0:
        sys.stderr.write(out[-6000:])
        raise SystemExit(f"snakemake failed ({' '.join(cmd)}) with exit code {proc.returncode}")
    return dt, out


def rules_run(output: str) -> Counter:
    """Count of jobs per rule in a snakemake log (``rule X:`` / ``localrule X:`` headers)."""
    return Counter(re.findall(r"^(?:local)?rule (\w+):$", output, flags=re.M))


def find_fusion_param(config: dict, dotted: str | None) -> tuple[list[str], float]:
    """The config key to change (dotted path) and its current value."""
    if dotted:
        keys = dotted.split(".")
        node = config
        for k in keys:
            node = node[k]
        return keys, float(node)
    for section in FUSION_SECTIONS:
        block = config.get(section)
        if isinstance(block, dict):
            method = block.get("method")
            stack = [([section, k], v) for k, v in block.items()]
            if isinstance(block.get(method), dict):  # the active method's keys first
                stack = [([section, method, k], v) for k, v in block[method].items()] + stack
            while stack:
                keys, v = stack.pop(0)
                if isinstance(v, bool):
                    continue
                if isinstance(v, (int, float)) and v > 0 and "seed" not in keys[-1]:
                    return keys, float(v)
                if isinstance(v, dict):
                    stack += [([*keys, k], w) for k, w in v.items()]
    raise SystemExit(f"no numeric fusion parameter found in sections {FUSION_SECTIONS}")


def set_param(config_path: Path, keys: list[str], value: float) -> None:
    """Rewrite one key of the YAML config in place (a temporary copy)."""
    text = config_path.read_text()
    config = yaml.safe_load(text)
    node = config
    for k in keys[:-1]:
        node = node[k]
    node[keys[-1]] = value
    config_path.write_text(yaml.safe_dump(config, sort_keys=False))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--param", default=None, help="dotted config key to change (default: auto)")
    ap.add_argument("--keep", type=Path, default=None, help="run in this folder and keep it")
    ap.add_argument("--target", action="append", default=[], help="targets (default: all)")
    args = ap.parse_args(argv)

    tmp = None
    if args.keep:
        work = args.keep
        if work.exists():
            shutil.rmtree(work)
        work.mkdir(parents=True)
    else:
        tmp = tempfile.TemporaryDirectory(prefix="sightline-bench-")
        work = Path(tmp.name)
    try:
        copy_repo(work)
        cold, out_cold = snakemake(work, args.cores, args.target)
        noop, out_noop = snakemake(work, args.cores, args.target)
        config_path = work / "config" / "config.yaml"
        keys, value = find_fusion_param(yaml.safe_load(config_path.read_text()), args.param)
        set_param(config_path, keys, value * 1.5)
        change, out_change = snakemake(work, args.cores, args.target)
    finally:
        if tmp is not None:
            tmp.cleanup()

    cold_rules, noop_rules, changed = (
        rules_run(out_cold),
        rules_run(out_noop),
        rules_run(out_change),
    )
    print(f"cold run ({sum(cold_rules.values())} jobs, --cores {args.cores}): {cold:.1f} s")
    print(f"no-op rerun ({sum(noop_rules.values())} jobs): {noop:.1f} s")
    print(
        f"after {'.'.join(keys)}: {value:g} -> {value * 1.5:g} "
        f"({sum(changed.values())} jobs): {change:.1f} s"
    )
    print("re-run rules: " + ", ".join(f"{r} x{n}" for r, n in sorted(changed.items())))
    bad = sorted(r for r in changed if UPSTREAM_OF_FUSE.match(r))
    ok = not noop_rules and not bad and "fuse" in changed
    if noop_rules:
        print(f"FAIL: the no-op rerun ran jobs: {dict(noop_rules)}")
    if bad:
        print(f"FAIL: rules upstream of fuse re-ran: {bad}")
    if "fuse" not in changed:
        print("FAIL: fuse did not re-run after a fusion parameter changed")
    cold_ok = "met" if cold < 180.0 else "MISSED"
    noop_ok = "met" if noop < 10.0 else "MISSED"
    print(f"targets: cold < 180 s: {cold_ok}; no-op < 10 s: {noop_ok}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
