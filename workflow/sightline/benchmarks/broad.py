"""BROAD benchmark: orientation error against optical ground truth (Laidig et al., 2021).

Each trial (``shared/docs/formats.md`` section 3) is a MATLAB file with the IMU streams
(``imu_gyr`` rad/s, ``imu_acc`` m/s^2, ``imu_mag`` uT), the true orientation ``opt_quat``
(sensor -> ENU, scalar first, NaN where the motion capture lost the sensor) and the boolean
``movement`` marking the samples to score.

Metric (BROAD's own): ``e = q_est * conj(q_true)``; total error ``2 acos|e_w|``, heading
error ``2 atan|e_z / e_w|``, inclination error ``2 acos sqrt(e_w^2 + e_z^2)``; each the RMS
over the ``movement`` samples with finite truth, in degrees; no heading offset removed.

Our methods get the input the pipeline gives them: the calibrate stage's NaN fill, grid,
filters and still-span gyroscope bias (the ``calibration`` config), then
:func:`sightline.fusion.fuse`. Peers (``vqf`` offline and online, ``imufusion``) get the raw
streams with their default settings. Throughput is the samples per second of the fusion call
alone (after a warm-up run), measured in the same process.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sightline.errors import SightlineError
from sightline.quaternion import multiply


@dataclass(frozen=True)
class Trial:
    """One BROAD trial."""

    name: str
    fs_hz: float
    t_s: np.ndarray  # (N,)
    gyr: np.ndarray  # (N, 3) rad/s
    acc: np.ndarray  # (N, 3) m/s^2
    mag: np.ndarray  # (N, 3) uT
    q_true: np.ndarray  # (N, 4) sensor -> ENU
    movement: np.ndarray  # (N,) bool


def load_trial(path: str | Path) -> Trial:
    """Read one BROAD ``.mat`` trial; a missing variable is a ``SightlineError`` naming it."""
    from scipy.io import loadmat

    path = Path(path)
    try:
        d = loadmat(path, squeeze_me=True)
    except Exception as exc:  # scipy raises several types for a bad file
        raise SightlineError(f"{path}: not a readable MATLAB file ({exc})") from exc
    need = ("imu_gyr", "imu_acc", "imu_mag", "opt_quat", "movement", "sampling_rate")
    missing = [k for k in need if k not in d]
    if missing:
        raise SightlineError(f"{path}: BROAD variables {missing} missing (expected {list(need)})")
    fs = float(d["sampling_rate"])
    n = len(d["imu_acc"])
    return Trial(
        name=path.stem,
        fs_hz=fs,
        t_s=np.arange(n) / fs,
        gyr=np.ascontiguousarray(d["imu_gyr"], dtype=float),
        acc=np.ascontiguousarray(d["imu_acc"], dtype=float),
        mag=np.ascontiguousarray(d["imu_mag"], dtype=float),
        q_true=np.asarray(d["opt_quat"], dtype=float),
        movement=np.asarray(d["movement"]).astype(bool),
    )


def orientation_errors(
    q_est: np.ndarray, q_true: np.ndarray, movement: np.ndarray
) -> dict[str, float]:
    """BROAD's RMS errors (degrees) of ``q_est`` against ``q_true`` over ``movement``.

    Returns ``total_rmse_deg``, ``heading_rmse_deg``, ``inclination_rmse_deg`` and ``n``
    (samples scored).
    """
    q_true = np.asarray(q_true, float)
    conj = q_true * np.array([1.0, -1.0, -1.0, -1.0])
    e = multiply(np.asarray(q_est, float), conj)
    ok = np.asarray(movement, bool) & np.isfinite(q_true).all(axis=1) & np.isfinite(e).all(axis=1)
    if not ok.any():
        raise SightlineError("no movement samples with finite truth to score")
    ew, ez = e[ok, 0], e[ok, 3]
    total = 2.0 * np.arccos(np.clip(np.abs(ew), 0.0, 1.0))
    with np.errstate(divide="ignore"):
        heading = 2.0 * np.arctan(np.abs(ez / ew))
    inclination = 2.0 * np.arccos(np.clip(np.sqrt(ew**2 + ez**2), 0.0, 1.0))

    def rms(x: np.ndarray) -> float:
        return float(np.degrees(np.sqrt(np.mean(x**2))))

    return {
        "total_rmse_deg": rms(total),
        "heading_rmse_deg": rms(heading),
        "inclination_rmse_deg": rms(inclination),
        "n": int(ok.sum()),
    }


# --------------------------------------------------------------------------- our methods
def prepare_input(trial: Trial, calibration: Mapping[str, Any]) -> dict[str, np.ndarray]:
    """The calibrate stage on a trial (NaN fill, grid, filters, still-span gyro bias)."""
    from sightline.calibration.streams import calibrate_streams
    from sightline.settings.calibration import Calibration

    p = dict(copy.deepcopy(calibration))
    p["resample_hz"] = trial.fs_hz  # keep BROAD's own sample grid (truth is on it)
    cfg = Calibration.from_mapping(p, "calibration")
    cols, applied = calibrate_streams(
        (trial.t_s, trial.acc), (trial.t_s, trial.gyr), (trial.t_s, trial.mag), cfg
    )
    if len(cols["t_s"]) != len(trial.t_s):
        raise SightlineError(
            f"{trial.name}: the calibrate grid has {len(cols['t_s'])} samples, "
            f"the trial {len(trial.t_s)}"
        )
    return {**cols, "still_span_s": applied["still_span_s"]}


def run_ours(
    trial: Trial,
    method: str,
    fusion: Mapping[str, Any],
    calibration: Mapping[str, Any],
    declination_deg: float = 0.0,
) -> tuple[np.ndarray, float]:
    """Quaternions of one of our methods on a trial, and the seconds the fusion call took."""
    from sightline.fusion import fuse

    x = prepare_input(trial, calibration)
    params = {**fusion, "method": method}
    still = tuple(x["still_span_s"]) if x["still_span_s"] else None
    t0 = time.perf_counter()
    res = fuse(x["t_s"], x["gyr"], x["acc"], x["mag"], params, declination_deg, still)
    return res.q, time.perf_counter() - t0


# --------------------------------------------------------------------------- peers
def _vqf_offline(trial: Trial) -> tuple[np.ndarray, float]:
    from vqf import offlineVQF

    t0 = time.perf_counter()
    out = offlineVQF(trial.gyr, trial.acc, trial.mag, 1.0 / trial.fs_hz, None)
    return np.asarray(out["quat9D"]), time.perf_counter() - t0


def _vqf_online(trial: Trial) -> tuple[np.ndarray, float]:
    from vqf import VQF

    t0 = time.perf_counter()
    out = VQF(1.0 / trial.fs_hz).updateBatch(trial.gyr, trial.acc, trial.mag)
    return np.asarray(out["quat9D"]), time.perf_counter() - t0


_NWU_TO_ENU = np.array([math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4)])  # +90 deg about up


def _imufusion(trial: Trial) -> tuple[np.ndarray, float]:
    """imufusion's AHRS with default settings, sample by sample from Python.

    imufusion 1.3 reports the sensor orientation in its default North-West-Up frame; a fixed
    +90 degree turn about up maps it to ENU. Its inputs are deg/s, g and any field unit.
    """
    import imufusion

    ahrs = imufusion.Ahrs()
    ahrs.set_settings(imufusion.AhrsSettings(sample_rate=trial.fs_hz))
    ahrs.set_sample_period(1.0 / trial.fs_hz)
    g = np.ascontiguousarray(np.degrees(trial.gyr))
    a = np.ascontiguousarray(trial.acc / 9.80665)
    m = np.ascontiguousarray(trial.mag)
    q = np.empty((len(g), 4))
    t0 = time.perf_counter()
    for k in range(len(g)):
        ahrs.update(g[k], a[k], m[k])
        q[k] = ahrs.get_quaternion()
    elapsed = time.perf_counter() - t0
    return multiply(_NWU_TO_ENU, q), elapsed


PEERS: dict[str, tuple[str, Callable[[Trial], tuple[np.ndarray, float]]]] = {
    "vqf_offline": ("vqf", _vqf_offline),
    "vqf_online": ("vqf", _vqf_online),
    "imufusion": ("imufusion", _imufusion),
}


def available_peers(enabled: Mapping[str, bool]) -> list[str]:
    """The enabled peers whose package is installed."""
    import importlib.util

    return [
        name
        for name, (module, _) in PEERS.items()
        if enabled.get(name, False) and importlib.util.find_spec(module) is not None
    ]


def _warm_up(methods: Sequence[str], fusion, calibration) -> None:
    """Compile / load the numba kernels on a short synthetic record before timing."""
    from sightline.fusion import fuse

    n = 600
    t = np.arange(n) / 100.0
    acc = np.tile([0.0, 0.0, 9.81], (n, 1))
    mag = np.tile([0.0, 20.0, -40.0], (n, 1))
    gyr = np.zeros((n, 3))
    for method in methods:
        fuse(t, gyr, acc, mag, {**fusion, "method": method}, 0.0, (0.0, 5.0))


def run_benchmark(
    paths: Sequence[str | Path],
    methods: Sequence[str],
    fusion: Mapping[str, Any],
    calibration: Mapping[str, Any],
    peers: Sequence[str] = (),
    report_filters_variant: bool = True,
    declination_deg: float = 0.0,
    log: Callable[[str], None] = lambda s: None,
) -> list[dict[str, Any]]:
    """Score every method and peer on every trial; one row per (trial, method).

    ``report_filters_variant`` adds ``report_ekf_report_filters``: the report's EKF on the
    report's full pre-filtering (the 0.001 Hz gyroscope high-pass enabled).
    """
    runs: list[tuple[str, str, Mapping[str, Any]]] = [(m, m, calibration) for m in methods]
    if report_filters_variant and "report_ekf" in methods:
        cal = copy.deepcopy(dict(calibration))
        cal["lowpass"] = {**cal["lowpass"], "enabled": True}
        cal["highpass_gyro"] = {**cal["highpass_gyro"], "enabled": True}
        runs.append(("report_ekf_report_filters", "report_ekf", cal))
    _warm_up(methods, fusion, calibration)
    rows = []
    for path in paths:
        trial = load_trial(path)
        n = len(trial.t_s)
        for name, method, cal in runs:
            q, sec = run_ours(trial, method, fusion, cal, declination_deg)
            err = orientation_errors(q, trial.q_true, trial.movement)
            rows.append(_row(trial.name, name, err, n, sec))
            log(f"{trial.name} {name}: {err['total_rmse_deg']:.3f} deg, {n / sec:.3g} samples/s")
        for peer in peers:
            q, sec = PEERS[peer][1](trial)
            err = orientation_errors(q, trial.q_true, trial.movement)
            rows.append(_row(trial.name, peer, err, n, sec))
            log(f"{trial.name} {peer}: {err['total_rmse_deg']:.3f} deg, {n / sec:.3g} samples/s")
    return rows


def _row(
    trial: str, method: str, err: Mapping[str, float], n: int, seconds: float
) -> dict[str, Any]:
    return {
        "trial": trial,
        "method": method,
        "total_rmse_deg": err["total_rmse_deg"],
        "heading_rmse_deg": err["heading_rmse_deg"],
        "inclination_rmse_deg": err["inclination_rmse_deg"],
        "samples_per_s": n / seconds if seconds > 0 else math.inf,
    }


def mean_rows(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """One ``trial = "mean"`` row per method (means over the trials, in the order met)."""
    out = []
    for method in dict.fromkeys(r["method"] for r in rows):
        sel = [r for r in rows if r["method"] == method]
        out.append(
            {
                "trial": "mean",
                "method": method,
                **{
                    k: float(np.mean([r[k] for r in sel]))
                    for k in (
                        "total_rmse_deg",
                        "heading_rmse_deg",
                        "inclination_rmse_deg",
                        "samples_per_s",
                    )
                },
            }
        )
    return out
