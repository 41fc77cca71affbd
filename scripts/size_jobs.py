#!/usr/bin/env python
"""What each rule's jobs used in a finished run: the figures behind ``threads:``/``resources:``.

Every stage ends its log with a line ``usage: <s> s in the stage, peak RSS <MB> MB of its
process`` (``sightline.adapters.runner.usage_line``). This script reads those lines from the
logs of a run (``intermediate/**/logs/*.log`` by default) and prints, per rule, the number of
jobs, the median and the largest time in the stage, and the largest peak RSS of the process that
ran it: the job's own where each job is a process of its own (``--workflow-profile none``), the
whole Snakemake process's where jobs share one (a local run; a cluster group job, whose figure is
what the group needs).

Usage::

    .venv/bin/python scripts/size_jobs.py [INTERMEDIATE_DIR]
"""

from __future__ import annotations

import re
import statistics
import sys
from collections import defaultdict
from pathlib import Path

USAGE = re.compile(r"sightline\.(\w+): usage: ([\d.]+) s in the stage, peak RSS (\d+) MB")


def usage(root: Path) -> dict[str, list[tuple[float, int]]]:
    """``{rule: [(seconds, peak MB), ...]}`` from every log under ``root``."""
    found: dict[str, list[tuple[float, int]]] = defaultdict(list)
    for log in sorted(root.rglob("*.log")):
        for m in USAGE.finditer(log.read_text(errors="replace")):
            found[m.group(1)].append((float(m.group(2)), int(m.group(3))))
    return dict(found)


def main(argv: list[str]) -> int:
    root = Path(argv[0]) if argv else Path("intermediate")
    table = usage(root)
    if not table:
        print(f"no usage lines under {root}", file=sys.stderr)
        return 1
    print("| rule | jobs | median s | max s | max peak RSS MB |")
    print("|---|---|---|---|---|")
    for rule, rows in sorted(table.items()):
        secs = [r[0] for r in rows]
        print(
            f"| {rule} | {len(rows)} | {statistics.median(secs):.2f} | {max(secs):.2f} | "
            f"{max(r[1] for r in rows)} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
