#!/usr/bin/env python
"""Pipeline timings: planning, cold runs, numba compilation, and a rerun after a parameter change.

Works in a fresh clone of the repository (the committed tree) with its own environment
(``make env``: the cached packages make it take seconds), so nothing of the working tree is
touched and the first run really starts without any compiled numba cache. Prints:

1. **first run on a fresh clone** (``--cores 2``; every numba kernel is compiled) and the same
   cold run again with the warm numba cache (outputs removed), on 2 cores and on 1 core;
2. **no-op planning** with the bundled sessions: ``snakemake -n`` after the full run (best and
   median of ``--repeat``);
3. **a fusion parameter changed**: the rerun's time and the rules it re-ran (none upstream of
   fuse may re-run);
4. **planning with 100 simulated field sessions** (copies of the bundled simulated field tests
   with their calibration sessions): ``snakemake -n`` before anything is built, then after a
   full run of them.

Usage::

    .venv/bin/python scripts/bench_pipeline.py [--repeat 3] [--sessions 100] [--skip-100]
        [--keep DIR]

The figures go into docs/performance.md with the date and the machine's load (printed at the
start and the end). Exits non-zero when the no-op planning did any job or a rule upstream of fuse
re-ran after the fusion change.
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
#: Rules that must not re-run after a fusion parameter changes (they are upstream of fuse).
UPSTREAM_OF_FUSE = re.compile(r"^(check_session|ingest|validate|calibrate\w*)$")
FUSION_PARAM = ("fusion", "smoother", "gyro_noise_rad_s_sqrt_hz")
OUTPUTS = ("intermediate", "reports", ".snakemake")


def load() -> str:
    """The load averages (1, 5, 15 min) and the number of cores."""
    one, five, fifteen = os.getloadavg()
    return f"load {one:.2f} {five:.2f} {fifteen:.2f} on {os.cpu_count()} cores"


def clone(dest: Path) -> None:
    """A clone of the committed tree with its own environment."""
    subprocess.run(["git", "clone", "-q", str(REPO), str(dest)], check=True)
    subprocess.run(["make", "-s", "env"], cwd=dest, check=True, capture_output=True)


def snakemake(work: Path, *args: str, check: bool = True) -> tuple[float, str]:
    """Run the clone's snakemake; (wall seconds, output)."""
    cmd = [str(work / ".venv" / "bin" / "snakemake"), *args]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=work, capture_output=True, text=True)
    dt = time.perf_counter() - t0
    out = proc.stdout + proc.stderr
    if check and proc.returncode not in (0, 3):
        sys.stderr.write(out[-6000:])
        raise SystemExit(f"{' '.join(cmd)} failed with exit code {proc.returncode}")
    return dt, out


def rules_run(output: str) -> Counter:
    """Count of jobs per rule in a snakemake log (``rule X:`` / ``localrule X:`` headers)."""
    return Counter(re.findall(r"^[ \t]*(?:local)?rule (\w+):$", output, flags=re.M))


def clean(work: Path) -> None:
    for name in OUTPUTS:
        shutil.rmtree(work / name, ignore_errors=True)


def planning(work: Path, repeat: int, *targets: str) -> tuple[float, float, int]:
    """(best s, median s, jobs planned) of ``snakemake -n`` over ``repeat`` runs."""
    times, jobs = [], 0
    for _ in range(repeat):
        dt, out = snakemake(work, "-n", "--cores", "2", *targets)
        times.append(dt)
        jobs = sum(rules_run(out).values())
    return min(times), statistics.median(times), jobs


def set_param(config_path: Path, keys: tuple[str, ...], factor: float) -> tuple[float, float]:
    config = yaml.safe_load(config_path.read_text())
    node = config
    for k in keys[:-1]:
        node = node[k]
    old = float(node[keys[-1]])
    node[keys[-1]] = old * factor
    config_path.write_text(yaml.safe_dump(config, sort_keys=False))
    return old, old * factor


def many_sessions(work: Path, n: int) -> list[str]:
    """Replace the clone's raw/ by ``n`` copies of its simulated field tests (+ calibrations)."""
    raw = work / "raw"
    bundled = sorted(p for p in raw.iterdir() if (p / "session.yaml").is_file())
    specs = {p.name: yaml.safe_load((p / "session.yaml").read_text()) for p in bundled}
    field = [p for p in bundled if specs[p.name]["kind"] == "field_test"]
    keep = work / "raw_bundled"
    raw.rename(keep)
    raw.mkdir()
    for p in bundled:
        if specs[p.name]["kind"] != "field_test":
            shutil.copytree(keep / p.name, raw / p.name)
    names = []
    for k in range(n):
        src = field[k % len(field)]
        name = f"{src.name}_copy{k:03d}"
        shutil.copytree(keep / src.name, raw / name)
        names.append(name)
    return names


def row(label: str, value: str) -> None:
    print(f"| {label} | {value} |", flush=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs of each planning figure")
    ap.add_argument("--sessions", type=int, default=100, help="field sessions of the big case")
    ap.add_argument("--skip-100", action="store_true", help="skip the many-sessions figures")
    ap.add_argument("--keep", type=Path, default=None, help="work in this folder and keep it")
    args = ap.parse_args(argv)

    print(f"# bench_pipeline on {platform.node()} ({platform.processor() or platform.machine()})")
    print(f"# {time.strftime('%Y-%m-%d %H:%M')}, {load()}")
    tmp = None if args.keep else tempfile.TemporaryDirectory(prefix="sightline-bench-")
    work = args.keep if args.keep else Path(tmp.name) / "clone"
    if work.exists():
        shutil.rmtree(work)
    ok = True
    try:
        clone(work)
        print("| what | figure |\n|---|---|")
        dt, out = snakemake(work, "--cores", "2")
        row("first run on a fresh clone, 2 cores (numba compiles)", f"{dt:.1f} s, "
            f"{sum(rules_run(out).values())} jobs")  # fmt: skip
        for cores in (2, 1):
            clean(work)
            dt, out = snakemake(work, "--cores", str(cores))
            row(f"cold run, warm numba cache, {cores} core{'s' * (cores > 1)}", f"{dt:.1f} s")
        best, med, jobs = planning(work, args.repeat)
        row(f"no-op planning, bundled sessions (best / median of {args.repeat})",
            f"{best:.2f} s / {med:.2f} s ({jobs} jobs)")  # fmt: skip
        ok &= jobs == 0
        old, new = set_param(work / "config" / "config.yaml", FUSION_PARAM, 1.5)
        dt, out = snakemake(work, "--cores", "2")
        changed = rules_run(out)
        bad = sorted(r for r in changed if UPSTREAM_OF_FUSE.match(r))
        ok &= not bad and "fuse" in changed
        row(f"rerun after {'.'.join(FUSION_PARAM)} {old:g} -> {new:g}",
            f"{dt:.1f} s, {sum(changed.values())} jobs "
            f"({', '.join(f'{r} x{n}' for r, n in sorted(changed.items()))})")  # fmt: skip
        if bad:
            print(f"FAIL: rules upstream of fuse re-ran: {bad}")
        subprocess.run(["git", "checkout", "-q", "config/config.yaml"], cwd=work, check=True)
        if not args.skip_100:
            clean(work)
            names = many_sessions(work, args.sessions)
            best, med, jobs = planning(work, args.repeat)
            row(f"planning, {len(names)} field sessions, nothing built",
                f"{best:.2f} s / {med:.2f} s ({jobs} jobs)")  # fmt: skip
            dt, _ = snakemake(work, "--cores", "2")
            row(f"full run with {len(names)} field sessions, 2 cores", f"{dt:.0f} s")
            best, med, jobs = planning(work, args.repeat)
            row(f"no-op planning, {len(names)} field sessions built",
                f"{best:.2f} s / {med:.2f} s ({jobs} jobs)")  # fmt: skip
            ok &= jobs == 0
    finally:
        print(f"# done {time.strftime('%Y-%m-%d %H:%M')}, {load()}")
        if tmp is not None:
            tmp.cleanup()
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
