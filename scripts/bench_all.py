"""Run every benchmark script in scripts/ (bench_*.py) in turn and print their figures.

Usage: ``make bench`` (or ``.venv/bin/python scripts/bench_all.py [NAME ...]``). Each script
prints its own figures; the README records them.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path


def main(argv: list[str]) -> int:
    here = Path(__file__).resolve().parent
    scripts = sorted(p for p in here.glob("bench_*.py") if p.name != "bench_all.py")
    if argv:
        scripts = [p for p in scripts if any(name in p.stem for name in argv)]
    failed = 0
    for script in scripts:
        print(f"==> {script.name}", flush=True)
        failed += subprocess.call([sys.executable, str(script)]) != 0
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
