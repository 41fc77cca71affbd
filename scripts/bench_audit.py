"""Time ``sightline audit --all`` on the tree the last run left (run ``make`` first).

Usage: ``.venv/bin/python scripts/bench_audit.py [--runs N]``, in the repository root. Prints
the counts of the audit, the wall and CPU seconds of each run (a fresh ``sightline`` process,
as a user runs it), the median, and the load average before the runs (the machine is
shared). Exits 1 when the audit is not all ``ok``.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

SIGHTLINE = Path(sys.executable).parent / "sightline"


def one_run() -> tuple[float, float, dict]:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(
        [str(SIGHTLINE), "audit", "--all", "--json"], capture_output=True, text=True
    )
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    body = json.loads(proc.stdout) if proc.stdout.strip() else {}
    return wall, cpu, body


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args(argv)
    load = os.getloadavg()
    walls, cpus, body = [], [], {}
    for _ in range(args.runs):
        wall, cpu, body = one_run()
        walls.append(wall)
        cpus.append(cpu)
    nodes = body.get("nodes", [])
    files = sum(1 for n in nodes if n["kind"] != "config")
    print(
        f"sightline audit --all: {files} files and {len(nodes) - files} config sections, "
        f"counts {body.get('counts')}"
    )
    print(f"load average before: {load[0]:.1f} {load[1]:.1f} {load[2]:.1f}")
    print(
        "wall s: "
        + " ".join(f"{w:.2f}" for w in walls)
        + f" (median {statistics.median(walls):.2f})"
    )
    print(
        "cpu s:  " + " ".join(f"{c:.2f}" for c in cpus) + f" (median {statistics.median(cpus):.2f})"
    )
    counts = body.get("counts") or {}
    return 0 if counts and all(v == 0 for k, v in counts.items() if k != "ok") else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
