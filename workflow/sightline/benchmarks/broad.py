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

from sightline.benchmarks.metrics import POINTING_COLUMNS, orientation_errors, pointing_errors
from sightline.errors import SightlineError
from sightline.quaternion import multiply

__all__ = [
    "PEERS",
    "Trial",
    "available_peers",
    "load_trial",
    "mean_rows",
    "orientation_errors",
    "pointing_errors",
    "prepare_input",
    "run_benchmark",
    "run_ours",
]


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


def fuse_timed(
    x: Mapping[str, Any], method: str, fusion: Mapping[str, Any], declination_deg: float = 0.0
) -> tuple[Any, float]:
    """One of our methods on prepared input ``x`` (``t_s``, ``gyr``, ``acc``, ``mag``,
    ``still_span_s``): the :class:`~sightline.fusion.FusionResult` and the seconds the whole
    :func:`~sightline.fusion.fuse` call took."""
    from sightline.fusion import fuse

    params = {**fusion, "method": method}
    still = tuple(x["still_span_s"]) if x.get("still_span_s") else None
    t0 = time.perf_counter()
    res = fuse(x["t_s"], x["gyr"], x["acc"], x["mag"], params, declination_deg, still)
    return res, time.perf_counter() - t0


def run_ours(
    trial: Trial,
    method: str,
    fusion: Mapping[str, Any],
    calibration: Mapping[str, Any],
    declination_deg: float = 0.0,
) -> tuple[np.ndarray, float]:
    """Quaternions of one of our methods on a trial, and the seconds the fusion call took."""
    res, seconds = fuse_timed(prepare_input(trial, calibration), method, fusion, declination_deg)
    return res.q, seconds


# --------------------------------------------------------------------------- peers
Peer = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, float]]


def _vqf_peer(offline: bool) -> Peer:
    def run(t, gyr, acc, mag):
        from sightline.fusion.vqf import run_vqf

        t0 = time.perf_counter()
        q, *_ = run_vqf(t, gyr, acc, mag, offline, 0.0, None)  # VQF's defaults
        return q, time.perf_counter() - t0

    return run


_NWU_TO_ENU = np.array([math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4)])  # +90 deg about up


def _imufusion(t, gyr, acc, mag) -> tuple[np.ndarray, float]:
    """imufusion's AHRS with default settings, sample by sample from Python.

    imufusion 1.3 reports the sensor orientation in its default North-West-Up frame; a fixed
    +90 degree turn about up maps it to ENU. Its inputs are deg/s, g and any field unit.
    """
    import imufusion

    fs = 1.0 / float(np.median(np.diff(t)))
    ahrs = imufusion.Ahrs()
    ahrs.set_settings(imufusion.AhrsSettings(sample_rate=fs))
    ahrs.set_sample_period(1.0 / fs)
    g = np.ascontiguousarray(np.degrees(gyr))
    a = np.ascontiguousarray(acc / 9.80665)
    m = np.ascontiguousarray(mag)
    q = np.empty((len(g), 4))
    t0 = time.perf_counter()
    for k in range(len(g)):
        ahrs.update(g[k], a[k], m[k])
        q[k] = ahrs.get_quaternion()
    elapsed = time.perf_counter() - t0
    return multiply(_NWU_TO_ENU, q), elapsed


#: Peer libraries at their defaults: name -> (module, fn(t_s, gyr, acc, mag) -> (q, seconds)).
#: Their heading refers to magnetic north.
PEERS: dict[str, tuple[str, Peer]] = {
    "vqf_offline": ("vqf", _vqf_peer(True)),
    "vqf_online": ("vqf", _vqf_peer(False)),
    "imufusion": ("imufusion", _imufusion),
}


def run_peer(trial: Trial, peer: str) -> tuple[np.ndarray, float]:
    """A peer on a BROAD trial's raw streams."""
    return PEERS[peer][1](trial.t_s, trial.gyr, trial.acc, trial.mag)


def available_peers(enabled: Mapping[str, bool]) -> list[str]:
    """The enabled peers whose package is installed."""
    import importlib.util

    return [
        name
        for name, (module, _) in PEERS.items()
        if enabled.get(name, False) and importlib.util.find_spec(module) is not None
    ]


def warm_up(methods: Sequence[str], fusion: Mapping[str, Any]) -> None:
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
    pointing_axis: Sequence[float] = (0.0, 0.0, -1.0),
    aim_max_elevation_deg: float = 60.0,
) -> list[dict[str, Any]]:
    """Score every method and peer on every trial; one row per (trial, method).

    ``report_filters_variant`` adds ``report_ekf_report_filters``: the report's EKF on the
    report's full pre-filtering (the 0.001 Hz gyroscope high-pass enabled). The pointing
    columns are those of the device ``pointing_axis`` (:func:`pointing_errors`).
    """
    runs: list[tuple[str, str, Mapping[str, Any]]] = [(m, m, calibration) for m in methods]
    if report_filters_variant and "report_ekf" in methods:
        cal = copy.deepcopy(dict(calibration))
        cal["lowpass"] = {**cal["lowpass"], "enabled": True}
        cal["highpass_gyro"] = {**cal["highpass_gyro"], "enabled": True}
        runs.append(("report_ekf_report_filters", "report_ekf", cal))
    warm_up(methods, fusion)
    rows = []
    for path in paths:
        trial = load_trial(path)
        n = len(trial.t_s)
        results = [
            (name, *run_ours(trial, method, fusion, cal, declination_deg))
            for name, method, cal in runs
        ] + [(peer, *run_peer(trial, peer)) for peer in peers]
        for name, q, sec in results:
            err = orientation_errors(q, trial.q_true, trial.movement)
            aim = pointing_errors(
                q, trial.q_true, trial.movement, pointing_axis, aim_max_elevation_deg
            )
            rows.append(_row(trial.name, name, {**err, **aim}, n, sec))
            log(f"{trial.name} {name}: {err['total_rmse_deg']:.3f} deg, {n / sec:.3g} samples/s")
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
        **{k: err.get(k, math.nan) for k in POINTING_COLUMNS},
        "samples_per_s": n / seconds if seconds > 0 else math.inf,
    }


#: The numeric columns averaged by :func:`mean_rows`.
MEAN_COLUMNS = (
    "total_rmse_deg",
    "heading_rmse_deg",
    "inclination_rmse_deg",
    *POINTING_COLUMNS,
    "samples_per_s",
)


def mean_rows(
    rows: Sequence[Mapping[str, Any]], label: str = "mean", columns: Sequence[str] = MEAN_COLUMNS
) -> list[dict[str, Any]]:
    """One ``trial = label`` row per method: the means over the trials (in the order met) of
    ``columns``, NaN-skipping for the pointing columns (trials without aiming samples)."""
    out = []
    for method in dict.fromkeys(r["method"] for r in rows):
        sel = [r for r in rows if r["method"] == method]
        row: dict[str, Any] = {"trial": label, "method": method}
        for k in columns:
            vals = np.array([r.get(k, math.nan) for r in sel], float)
            row[k] = float(np.nanmean(vals)) if np.isfinite(vals).any() else math.nan
        out.append(row)
    return out
