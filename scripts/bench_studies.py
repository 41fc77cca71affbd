"""Time every Chapter 5 Monte Carlo study at the configured (full) size.

Usage::

    .venv/bin/python scripts/bench_studies.py [--config config/config.yaml] [--iterations N]
        [--chunks K] [--study NAME]

Prints the compile time of the numba kernels (once per machine; cached afterwards), the wall
time of each study's engine (its K chunk steps one after another, then the gather: simulation
and statistics, no figures), the peak memory of the process, and the total, which the project
requires to stay under 60 s on 2 cores at 25,000 iterations.
"""

from __future__ import annotations

import argparse
import dataclasses
import resource
import time
from pathlib import Path

import numpy as np
import yaml

from sightline.settings.studies import Studies
from sightline.studies import blocks, common, efficiency, kernels, mc2d, mc3d

#: label -> (config section, chunk step, gather step)
STUDIES = {
    "mc2d_static (5.1.1)": ("mc2d_static", mc2d.mc2d_static_chunk, mc2d.mc2d_static_gather),
    "mc2d_distance (5.1.2)": (
        "mc2d_distance",
        mc2d.mc2d_distance_chunk,
        mc2d.mc2d_distance_gather,
    ),
    "angle_sweep_2d (5.1.3)": (
        "angle_sweep_2d",
        mc2d.angle_sweep_2d_chunk,
        mc2d.angle_sweep_2d_gather,
    ),
    "mc3d_static (5.2.1)": ("mc3d_static", mc3d.mc3d_static_chunk, mc3d.mc3d_static_gather),
    "mc3d_noise_sweep (5.2.2)": (
        "mc3d_noise_sweep",
        mc3d.mc3d_noise_sweep_chunk,
        mc3d.mc3d_noise_sweep_gather,
    ),
    "mc3d_moving (5.2.3)": ("mc3d_moving", mc3d.mc3d_moving_chunk, mc3d.mc3d_moving_gather),
    "efficiency (CRLB)": ("efficiency", efficiency.efficiency_chunk, efficiency.efficiency_gather),
}


def warm_up() -> float:
    """Compile (or load from cache) the numba kernels; returns the seconds it took."""
    t0 = time.perf_counter()
    z = np.random.default_rng(0).standard_normal((16, 10))
    pose = np.array([[0.0, 0.0, 0.0, 45.0, 0.0]])
    sig = np.array([[1.0, 1.0, 1.0, 1.0, 1.0]])
    truth = np.array([[50.0, 50.0, 0.0]])
    ref = np.ones(1)
    kernels.pair3d_sums(
        pose, pose + [100, 0, 0, -90, 0], (sig, sig), z, truth, (ref, *kernels.new_histogram(1))
    )
    pairs = common.Pairs2D(
        np.array([[0.0, 0.0]]),
        np.array([45.0]),
        np.array([[100.0, 0.0]]),
        np.array([-45.0]),
        np.array([1.0]),
        np.array([1.0]),
    )
    kernels.pair2d_sums(pairs, z[:, :6], np.array([50.0, 50.0]), ref, *kernels.new_histogram(1))
    for dim in (2, 3):
        kernels.error_sums(z[None, :, :dim], ref, *kernels.new_histogram(1))
    kernels.pair_sums(z[None, :, 0], z[None, :, 1])
    return time.perf_counter() - t0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="config/config.yaml", type=Path)
    ap.add_argument(
        "--iterations", type=int, default=None, help="override every study's iterations"
    )
    ap.add_argument("--chunks", type=int, default=1, help="chunk steps per study (default 1)")
    ap.add_argument("--study", default=None, help="time only this study (config section name)")
    args = ap.parse_args()
    studies = Studies.from_mapping(yaml.safe_load(args.config.read_text())["studies"], "studies")
    print(f"numba kernels ready in {warm_up():.2f} s (compile or cache load; not counted)")
    total = 0.0
    for label, (key, chunk, gather) in STUDIES.items():
        if args.study and key != args.study:
            continue
        cfg = getattr(studies, key)
        if args.iterations:
            cfg = dataclasses.replace(cfg, iterations=args.iterations)
        t0 = time.perf_counter()
        blocks.run_in_process(chunk, gather, cfg, args.chunks)
        dt = time.perf_counter() - t0
        total += dt
        print(f"{label:28s} {cfg.iterations:>9d} iterations  {dt:7.2f} s")
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(f"{'total':28s} {'':>20s}  {total:7.2f} s  (budget 60 s on 2 cores)")
    print(f"peak memory of the process: {peak:.0f} MB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
