"""Throughput of every fusion method and peer, in one run, on one core.

Prints samples per second, wall-clock and CPU time (best of ``--repeats`` runs, after a
warm-up that loads or compiles the numba kernels), for:

* ``report_ekf core``: the compiled per-sample loop of the report's EKF;
* ``report_ekf``: the whole call (kernel + covariance mapping);
* ``smoother preparation``: the measurements of a recording (smoothed gravity, rest,
  references, disturbance mask, delay; :func:`sightline.fusion.smoother.prepare_measurements`);
* ``smoother forward`` / ``smoother RTS + fill``: the compiled loops of one pass (the forward
  filter at the nodes; the RTS pass at the nodes and every sample from them), and
  ``smoother pass`` their sum;
* ``smoother``: the whole call as the pipeline runs it (preparation, one pass, a second when
  an attached-magnet span is re-admitted);
* peers when installed: ``vqf_offline``, ``vqf_online`` (batch), ``imufusion`` (Python loop);
  peers are timed on the whole call (imufusion's Python loop included).

Every method runs on the same input, the calibrate stage's output for the trial (config
section ``calibration``), as in the pipeline. The last line is the speed target of the
default: the whole ``smoother`` call against ``vqf_offline``'s.

Usage: ``.venv/bin/python scripts/bench_fusion.py [--trial PATH.mat | --phone-trial NAME
[--phone-dir DIR]] [--repeats 3]``
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import yaml  # noqa: E402

from sightline.benchmarks.broad import (  # noqa: E402
    PEERS,
    available_peers,
    load_trial,
    prepare_input,
)
from sightline.fusion.report_ekf import EkfNoise, ekf_kernel, run_report_ekf  # noqa: E402
from sightline.fusion.smoother import (  # noqa: E402
    SmootherParams,
    forward_pass,
    initial_attitude,
    prepare_measurements,
    run_smoother,
    smooth_pass,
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
    ap.add_argument("--phone-trial", help="a trial of the smartphone benchmark instead")
    ap.add_argument("--phone-dir", type=Path, default=REPO.parent / "shared/data/phone_attitude")
    ap.add_argument("--repeats", type=int, default=3, help="timed runs per method (best is kept)")
    args_ = ap.parse_args()
    calibration = yaml.safe_load((REPO / "config" / "config.yaml").read_text())["calibration"]
    if args_.phone_trial:
        from sightline.benchmarks import phone

        spec = next(
            s for s in phone.available_trials(args_.phone_dir) if s.name == args_.phone_trial
        )
        x = phone.prepare_trial(args_.phone_dir, spec, calibration).x
        name = spec.name
    else:
        tr = load_trial(args_.trial)
        x = prepare_input(tr, calibration)
        name = tr.name
    t, g, a, m = x["t_s"], x["gyr"], x["acc"], x["mag"]
    n = len(t)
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
        args_.repeats,
    )
    rates["report_ekf"] = best_rate(lambda: run_report_ekf(t, g, a, m, noise), n, args_.repeats)

    # smoother: the preparation, the forward loop and the RTS + fill loops of one pass
    sp = SmootherParams()
    meas = prepare_measurements(t, g, a, m, sp, 0.0)["meas"]
    q0 = initial_attitude(t, meas.up, meas.mag, sp.init_window_s, 0.0)
    args = (True, 0.0, q0, np.zeros(3), np.diag([0.03] * 3 + [4e-4] * 3), sp)
    fw = forward_pass(t, g, meas, *args)
    rates["smoother preparation"] = best_rate(
        lambda: prepare_measurements(t, g, a, m, sp, 0.0), n, args_.repeats
    )
    rates["smoother forward"] = best_rate(lambda: forward_pass(t, g, meas, *args), n, args_.repeats)
    rates["smoother RTS + fill"] = best_rate(lambda: smooth_pass(t, g, fw, True), n, args_.repeats)
    parts = [rates[f"smoother {p}"] for p in ("forward", "RTS + fill")]
    rates["smoother pass"] = tuple(1.0 / sum(1.0 / r[i] for r in parts) for i in (0, 1))
    rates["smoother"] = best_rate(lambda: run_smoother(t, g, a, m, sp), n, args_.repeats)

    for peer in available_peers({p: True for p in PEERS}):
        fn = PEERS[peer][1]
        rates[peer] = best_rate(lambda fn=fn: fn(t, g, a, m), n, args_.repeats)

    print(f"{name}: {n} samples at {1 / np.median(np.diff(t)):.1f} Hz, best of {args_.repeats}")
    print(f"{'method':22s} {'samples/s (wall)':>18s} {'samples/s (CPU)':>18s}")
    for name, (wall, cpu) in rates.items():
        print(f"{name:22s} {wall:18,.0f} {cpu:18,.0f}")
    if "vqf_offline" in rates:
        sm, vq = rates["smoother"], rates["vqf_offline"]
        print(
            f"speed ratio smoother / vqf_offline (whole call): {sm[1] / vq[1]:.2f} (CPU), "
            f"{sm[0] / vq[0]:.2f} (wall)"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
