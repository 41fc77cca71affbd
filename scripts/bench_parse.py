"""Parse-speed benchmark of the log readers: time and peak memory per 1 million lines.

Writes a synthetic Sensor Fusion log (ACC/GYR/MAG at 100 Hz each, ORI, 1 Hz GPS, 2 % NaN
values, a few out-of-order and garbage lines) of ``--lines`` lines to a temporary folder,
then parses it in a fresh Python process (so the peak resident memory is the reader's own),
``--repeat`` times, and prints the best wall time, lines per second and the peak RSS. With
``--validate`` the child also runs the validation stage on the parsed streams.

    .venv/bin/python scripts/bench_parse.py                 # 1 M lines, plain text
    .venv/bin/python scripts/bench_parse.py --gzip          # the same log gzip-compressed
    .venv/bin/python scripts/bench_parse.py --validate      # parse + validate
"""

from __future__ import annotations

import argparse
import gzip
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import polars as pl

CHILD = r"""
import json, sys, time
from sightline.io import read_log
from sightline.settings.validation import Validation
from sightline.validation.streams import validate_streams
path, repeat, do_validate = sys.argv[1], int(sys.argv[2]), sys.argv[3] == "1"
best = float("inf")
for _ in range(repeat):
    t0 = time.perf_counter()
    parsed = read_log(path)
    if do_validate:
        validate_streams(parsed.streams, parsed.info, Validation())
    best = min(best, time.perf_counter() - t0)
rows = sum(df.height for df in parsed.streams.values())
peak_mb = [int(l.split()[1]) for l in open("/proc/self/status") if l.startswith("VmHWM")][0] / 1024
print(json.dumps({"seconds": best, "rows": rows, "rejected": parsed.unread.height,
                  "lines": parsed.info["lines"], "peak_rss_mb": peak_mb}))
"""

BASELINE = r"""
import json
import sightline.io, sightline.validation.streams
hwm = [int(l.split()[1]) for l in open("/proc/self/status") if l.startswith("VmHWM")][0]
print(json.dumps({"peak_rss_mb": hwm / 1024}))
"""


def write_log(path: Path, n_lines: int, seed: int = 0) -> None:
    """A synthetic Sensor Fusion log of ``n_lines`` lines (vectorised; deterministic)."""
    rng = np.random.default_rng(seed)
    # per 100 Hz tick: ACC, GYR, MAG, ORI (4 lines), GPS once per 100 ticks
    ticks = int(np.ceil(n_lines / 4.01))
    t = 1_000_000 + 10 * np.arange(ticks)
    frames = []
    for k, (tag, n_val, scale, offset) in enumerate(
        [
            ("ACC", 3, 0.05, np.array([0.0, 0.0, 9.81])),
            ("GYR", 3, 0.01, np.zeros(3)),
            ("MAG", 3, 1.0, np.array([20.0, -5.0, -40.0])),
        ]
    ):
        v = offset + scale * rng.standard_normal((ticks, n_val))
        v[rng.random(ticks) < 0.02, 0] = np.nan
        frames.append(
            pl.DataFrame(
                {
                    "t": (t + k).astype(str),
                    "tag": tag,
                    **{f"v{i}": v[:, i] for i in range(n_val)},
                }
            )
        )
    q = np.column_stack([np.ones(ticks), np.zeros((ticks, 3))])
    frames.append(
        pl.DataFrame(
            {"t": (t + 3).astype(str), "tag": "ORI", **{f"v{i}": q[:, i] for i in range(4)}}
        )
    )
    g = t[::100]
    frames.append(
        pl.DataFrame(
            {
                "t": (g + 5).astype(str),
                "tag": "GPS",
                "v0": 42.489 + 1e-5 * rng.standard_normal(g.size),
                "v1": -71.8867 + 1e-5 * rng.standard_normal(g.size),
                "v2": 611.0 + rng.standard_normal(g.size),
            }
        )
    )
    order = []
    for k, f in enumerate(frames):
        order.append(f.with_columns(pl.lit(k).alias("_k"), pl.int_range(pl.len()).alias("_i")))
    cols = ["t", "tag", "v0", "v1", "v2", "v3"]
    body = (
        pl.concat(order, how="diagonal")
        .sort("t", "_k")
        .head(n_lines)
        .select(
            pl.concat_str(
                [pl.col(c).cast(pl.String) for c in cols], separator="\t", ignore_nulls=True
            ).alias("line")
        )
    )
    lines = body["line"].to_list()
    for i in range(50, len(lines), max(len(lines) // 20, 1)):
        lines[i] = "garbage line " + str(i)
    path.write_text("\n".join(lines) + "\n")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lines", type=int, default=1_000_000)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--gzip", action="store_true", help="benchmark the gzip-compressed log")
    parser.add_argument("--validate", action="store_true", help="also run validation")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="sightline-bench-") as tmp:
        path = Path(tmp) / "sensorLog_bench.txt"
        write_log(path, args.lines)
        size_mb = path.stat().st_size / 1e6
        if args.gzip:
            gz = path.with_suffix(".txt.gz")
            with open(path, "rb") as src, gzip.open(gz, "wb", compresslevel=6) as dst:
                shutil.copyfileobj(src, dst)
            path = gz
        base = json.loads(
            subprocess.run(
                [sys.executable, "-c", BASELINE], check=True, capture_output=True, text=True
            ).stdout
        )
        res = json.loads(
            subprocess.run(
                [sys.executable, "-c", CHILD, str(path), str(args.repeat), str(int(args.validate))],
                check=True,
                capture_output=True,
                text=True,
            ).stdout
        )
    what = "parse + validate" if args.validate else "parse"
    per_m = res["seconds"] / res["lines"] * 1e6
    print(f"log: {res['lines']} lines, {size_mb:.1f} MB{' (gzip)' if args.gzip else ''}")
    print(
        f"{what}: {res['seconds']:.3f} s best of {args.repeat}  ({per_m:.3f} s per 1 M lines, "
        f"{res['lines'] / res['seconds']:.3g} lines/s)"
    )
    print(f"rows kept: {res['rows']}, lines rejected by the reader: {res['rejected']}")
    print(
        f"peak RSS: {res['peak_rss_mb']:.0f} MB (imports alone: {base['peak_rss_mb']:.0f} MB; "
        f"parsing: +{res['peak_rss_mb'] - base['peak_rss_mb']:.0f} MB)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
