"""Throughput of every fusion method and peer, in one run, on one core.

Prints samples per second, wall-clock and CPU time (best of ``--repeats`` runs, after a
warm-up that loads or compiles the numba kernels), for:

* ``report_ekf core``: the compiled per-sample loop of the report's EKF;
* ``report_ekf``: the whole call (kernel + covariance mapping);
* ``smoother forward`` / ``smoother backward``: the two compiled loops of one pass, and
  ``smoother pass`` their sum (the core loop of one forward + RTS pass);
* ``smoother``: the whole call as the pipeline runs it (up to three passes, delay
  estimation, disturbance tests);
* peers when installed: ``vqf_offline``, ``vqf_online`` (batch), ``imufusion`` (Python loop);
  peers are timed on the whole call (imufusion's Python loop included).

Usage: ``.venv/bin/python scripts/bench_fusion.py [--trial PATH.mat] [--repeats 3]``
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from sightline.benchmarks.broad import PEERS, available_peers, load_trial, run_peer  # noqa: E402
from sightline.fusion.report_ekf import EkfNoise, ekf_kernel, run_report_ekf  # noqa: E402
from sightline.fusion.smoother import (  # noqa: E402
    _PACK,
    SmootherParams,
    backward_kernel,
    forward_kernel,
    initial_attitude,
    magnetic_references,
    run_smoother,
)

REPO = Path(__file__).resolve().parents[1]
DEFAULT_TRIAL = REPO / "tests" / "data" / "broad" / "02_undisturbed_slow_rotation_B.mat"


def best_rate(fn: Callable[[], object], n: int, repeats: int) -> tuple[float, float]:
    """Best samples/s of ``fn`` over ``repeats`` timed runs (after one warm-up run).

    Returns ``(wall-clock, CPU-time)`` rates; on a busy machine the CPU-time rate is the
    better estimate of what one idle core does.
    """
    fn()
    wall = cpu = float("inf")
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall = min(wall, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    return n / wall, n / max(cpu, 1e-9)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trial", type=Path, default=DEFAULT_TRIAL, help="BROAD .mat trial")
    ap.add_argument("--repeats", type=int, default=3, help="timed runs per method (best is kept)")
    args = ap.parse_args()
    tr = load_trial(args.trial)
    n = len(tr.t_s)
    t, g, a, m = tr.t_s, tr.gyr, tr.acc, tr.mag
    rates: dict[str, tuple[float, float]] = {}

    # report EKF
    noise = EkfNoise((0.05,) * 3, (0.7,) * 3, (0.0017,) * 3)
    q = np.empty((n, 4))
    cov3 = np.empty((n, 3, 3))
    used = np.zeros(n, dtype=np.bool_)
    va, vm, vg = (
        np.square(np.asarray(s, float))
        for s in (noise.sigma_acc_mps2, noise.sigma_mag_uT, noise.sigma_gyro_rad_s)
    )
    rates["report_ekf core"] = best_rate(
        lambda: ekf_kernel(t, g, a, m, True, 0.0, va, vm, vg, 0.0025, 1e-12, q, cov3, used),
        n,
        args.repeats,
    )
    rates["report_ekf"] = best_rate(lambda: run_report_ekf(t, g, a, m, noise), n, args.repeats)

    # smoother: one forward and one backward pass
    sp = SmootherParams()
    refs = magnetic_references(a, m, sp.acc_gate_mps2)
    q0 = initial_attitude(t, a, m, sp.init_window_s, 0.0)
    p0 = np.diag([0.03] * 3 + [4e-4] * 3)
    bufs = {
        "q_plus": np.empty((n, 4)),
        "b_plus": np.empty((n, 3)),
        "q_minus": np.empty((n, 4)),
        "pp_plus": np.empty((n, 21)),
        "pp_minus": np.empty((n, 21)),
        "flags": np.zeros(n, np.int8),
    }
    ok = np.ones(n, dtype=bool)

    def forward() -> None:
        forward_kernel(
            t,
            g,
            a,
            m,
            ok,
            True,
            0.0,
            q0,
            np.zeros(3),
            p0,
            sp.gyro_noise_rad_s_sqrt_hz**2,
            sp.gyro_bias_rw_rad_s2_sqrt_hz**2,
            sp.acc_noise_rad_sqrt_s**2,
            sp.acc_gate_mps2,
            0.0,
            refs["g_ref_mps2"],
            np.radians(sp.heading_noise_deg_sqrt_s) ** 2,
            sp.mag_norm_gate_uT,
            np.radians(sp.mag_dip_gate_deg),
            refs["m_ref_uT"],
            np.radians(refs["dip_ref_deg"]),
            True,
            bufs["q_plus"],
            bufs["b_plus"],
            bufs["q_minus"],
            bufs["pp_plus"],
            bufs["pp_minus"],
            _PACK,
            bufs["flags"],
        )

    out_q, out_b, out_c = np.empty((n, 4)), np.empty((n, 3)), np.empty((n, 3, 3))

    def backward() -> None:
        backward_kernel(
            t,
            True,
            bufs["q_plus"],
            bufs["b_plus"],
            bufs["q_minus"],
            bufs["pp_plus"],
            bufs["pp_minus"],
            _PACK,
            out_q,
            out_b,
            out_c,
        )

    rates["smoother forward"] = best_rate(forward, n, args.repeats)
    rates["smoother backward"] = best_rate(backward, n, args.repeats)
    fw, bw = rates["smoother forward"], rates["smoother backward"]
    rates["smoother pass"] = (1.0 / (1.0 / fw[0] + 1.0 / bw[0]), 1.0 / (1.0 / fw[1] + 1.0 / bw[1]))
    rates["smoother"] = best_rate(lambda: run_smoother(t, g, a, m, sp), n, args.repeats)

    for peer in available_peers({name: True for name in PEERS}):
        rates[peer] = best_rate(lambda peer=peer: run_peer(tr, peer), n, args.repeats)

    print(f"{tr.name}: {n} samples at {tr.fs_hz:.1f} Hz, best of {args.repeats}")
    print(f"{'method':22s} {'samples/s (wall)':>18s} {'samples/s (CPU)':>18s}")
    for name, (wall, cpu) in rates.items():
        print(f"{name:22s} {wall:18,.0f} {cpu:18,.0f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
