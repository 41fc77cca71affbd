"""Start-up cost of a contained stage: the same light job in this process and in a child.

``ingest`` and ``validate`` run in a child process forked from a forkserver
(:mod:`sightline.adapters.contained`). This script runs the ``check_session`` adapter (a job
that does almost nothing: it writes one small JSON file) ``--jobs`` times in this process and
``--jobs`` times contained, and prints the median time per job of each, their difference (what
containing a job costs) and the first contained job's time (which starts the forkserver and
imports the readers, once per run). Figures: docs/performance.md, "Contained stages".

    .venv/bin/python scripts/bench_contained.py [--jobs 40]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace

from sightline.adapters.runner import run_stage


def _job(folder: Path, k: int, timeout_min: float | None) -> float:
    params = SimpleNamespace(
        error=None,
        spec={"kind": "field_test"},
        code={"adapter": "sightline.adapters.sessions:run_check_session", "modules": {}},
        timeout_min=timeout_min,
    )
    started = time.perf_counter()
    run_stage(
        "check_session",
        [str(folder / "session.yaml")],
        [str(folder / f"out{k}.json")],
        params,
        SimpleNamespace(session="s"),
        [str(folder / "job.log")],
    )
    return time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=40)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="sightline-bench-") as tmp:
        folder = Path(tmp)
        (folder / "session.yaml").write_text("kind: field_test\n")
        _job(folder, 0, None)  # imports of the in-process path, once
        inline = [_job(folder, k, None) for k in range(args.jobs)]
        first = _job(folder, 0, 15.0)
        contained = [_job(folder, k, 15.0) for k in range(args.jobs)]
    a, b = statistics.median(inline), statistics.median(contained)
    print(f"in this process: {1e3 * a:.1f} ms per job (median of {args.jobs})")
    print(f"contained:       {1e3 * b:.1f} ms per job (median of {args.jobs})")
    print(f"cost of containing a job: {1e3 * (b - a):.1f} ms")
    print(f"first contained job (starts the forkserver, imports the readers): {first:.2f} s")


if __name__ == "__main__":
    main()
