"""Smartphone attitude benchmark: real phones against optical motion capture.

T. Michel, H. Fourati, P. Geneves, N. Layaida, "On Attitude Estimation with Smartphones",
PerCom 2017; data and MATLAB code from github.com/tyrex-team/benchmarks-attitude-smartphones
(CeCILL 2.1). The layout is the upstream repository's (``shared/docs/formats.md`` section 4):

* ``datasets/android/<trial>/`` and ``datasets/ios/<trial>/``: the phone's text logs (time in
  the first column), ``timeAlignment.txt`` (seconds **added** to the phone's stamps to get
  truth time), the phone's own orientation (``rotation-vector.txt`` x y z w on Android,
  ``attitude.txt`` w x y z in CoreMotion's x-north frame on iOS);
* ``datasets/{android,ios}/calib_{acc,gyr,mag}_<device>_d<k>/``: the calibration recordings a
  trial names (``N5d2`` = ``..._Nexus5_d2``, ``i5d3`` = ``..._iPhone5_d3``);
* ``datasets/qualisys/<trial>.mat``: the truth, ``RigidBodies(1).Rotations`` 1 x 9 x N (a 3 x 3
  rotation stored column-major, device -> lab = ENU) at ``FrameRate`` (60 Hz), frame k at
  ``k / FrameRate``; NaN frames are not scored;
* ``trials.json`` (the list of trials with their motion, disturbance, calibration session and
  hand-marked bad truth intervals) when present, else the ``loadTest`` calls of the authors'
  ``src/Benchmark/AttitudeBenchmarks.m``: a full upstream checkout reads as well.

The phone streams are calibrated by the project's own code (the gyroscope bias from the still
spans of ``calib_gyr``, the hard/soft iron from the ellipsoid fit of ``calib_mag``) and then go
through the calibrate stage as a field observer's would (:func:`prepare_input`). Scoring is in
:mod:`sightline.benchmarks.metrics`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sightline.benchmarks.phone_layout import (
    CALIBRATION_DEVICES,
    PLATFORMS,
    TrialSpec,
    available_trials,
    calibration_folders,
    parse_attitude_benchmarks_m,
    trial_folder,
    trial_inputs,
    trial_list,
    truth_file,
)
from sightline.errors import SightlineError
from sightline.quaternion import multiply, normalize

__all__ = [
    "CALIBRATION_DEVICES",
    "PLATFORMS",
    "PhoneTrial",
    "Prepared",
    "TrialSpec",
    "available_trials",
    "calibration_folders",
    "load_trial",
    "parse_attitude_benchmarks_m",
    "prepare_input",
    "prepare_trial",
    "run_methods",
    "trial_folder",
    "trial_inputs",
    "trial_list",
    "truth_file",
]

F64 = NDArray[np.float64]
STANDARD_GRAVITY = 9.80665
#: The benchmark's site and day (AttitudeBenchmarks.m): Grenoble, 2016-05-31.
SITE = {"lat_deg": 45.187778, "lon_deg": 5.726945, "alt_m": 200.0, "date": "2016-05-31"}
#: Truth samples scored: truth time in [0, 120] s (getAttitudeErrors.m).
SCORED_SPAN_S = (0.0, 120.0)


@dataclass(frozen=True)
class Stream:
    """A phone stream on truth time: ``t_s`` (N,) and ``values`` (N, K)."""

    t_s: F64
    values: F64


@dataclass(frozen=True)
class PhoneTrial:
    """One trial read: the raw phone streams on truth time, the phone's own orientation and
    the truth."""

    spec: TrialSpec
    acc: Stream  # m/s^2, device axes (Android convention: +g up when still)
    gyr: Stream  # rad/s, uncalibrated
    mag: Stream  # uT, uncalibrated
    own: Stream  # phone's own orientation, device -> ENU about *magnetic* north, (N, 4)
    truth_t_s: F64  # (M,)
    truth_q: F64  # (M, 4) device -> ENU, NaN where the motion capture lost the phone
    time_offset_s: float  # timeAlignment.txt


# --------------------------------------------------------------------------- reading
def read_table(path: Path, min_cols: int) -> F64:
    """A space-separated numeric text file (N, K >= ``min_cols``); errors name the file."""
    if not path.is_file():
        raise SightlineError(f"{path}: missing")
    text = path.read_text(errors="replace")
    lines = text.strip().splitlines()
    ncols = len(lines[0].split()) if lines else 0
    try:
        x = np.array(text.split(), dtype=np.float64)
    except ValueError as exc:
        raise SightlineError(f"{path}: not a space-separated numeric table ({exc})") from exc
    if ncols == 0 or x.size != ncols * len(lines):
        bad = next((i for i, ln in enumerate(lines, 1) if len(ln.split()) != ncols), 0)
        raise SightlineError(f"{path}: line {bad} has not {ncols} values like line 1")
    x = x.reshape(len(lines), ncols)
    if x.shape[0] < 2 or x.shape[1] < min_cols:
        raise SightlineError(
            f"{path}: {x.shape[0]} rows of {x.shape[1]} columns, need at least 2 rows of {min_cols}"
        )
    order = np.argsort(x[:, 0], kind="stable")
    x = x[order]
    keep = np.r_[True, np.diff(x[:, 0]) > 0]  # one row per time stamp
    return x[keep]


def _ini_value(path: Path, key: str) -> str | None:
    if not path.is_file():
        return None
    for line in path.read_text(errors="replace").splitlines():
        k, sep, v = line.partition("=")
        if sep and k.strip() == key:
            return v.strip()
    return None


def phone_clock_offset_s(folder: Path, platform: str) -> float:
    """Seconds to *add* to a phone stamp for it to be on the trial's own clock: iOS stamps
    are seconds since boot (``description.txt`` ``BootTime`` is subtracted), Android's 0."""
    if platform != "ios":
        return 0.0
    value = _ini_value(folder / "description.txt", "BootTime")
    if value is None:
        raise SightlineError(f"{folder / 'description.txt'}: no BootTime (iOS time origin)")
    try:
        return -float(value)
    except ValueError as exc:
        raise SightlineError(f"{folder / 'description.txt'}: BootTime {value!r}") from exc


def read_time_alignment(folder: Path) -> float:
    """``timeAlignment.txt``: seconds added to the phone time to get truth time."""
    path = folder / "timeAlignment.txt"
    if not path.is_file():
        raise SightlineError(f"{path}: missing (the phone-to-truth time offset)")
    try:
        return float(path.read_text().split()[0])
    except (ValueError, IndexError) as exc:
        raise SightlineError(f"{path}: not a number") from exc


def read_imu(folder: Path, platform: str, shift_s: float) -> dict[str, Stream]:
    """The raw acc / gyr / mag of a phone folder on a clock ``shift_s`` later.

    Android: ``accelerometer.txt`` m/s^2; ``gyroscope.txt`` and ``magnetometer.txt`` the
    first three (uncalibrated) value columns. iOS: the accelerometer in g with the opposite
    sign (times ``-9.80665``), gyroscope rad/s, magnetometer uT.
    """
    acc = read_table(folder / "accelerometer.txt", 4)
    gyr = read_table(folder / "gyroscope.txt", 4)
    mag = read_table(folder / "magnetometer.txt", 4)
    a = acc[:, 1:4] * (-STANDARD_GRAVITY if platform == "ios" else 1.0)
    return {
        "acc": Stream(acc[:, 0] + shift_s, np.ascontiguousarray(a)),
        "gyr": Stream(gyr[:, 0] + shift_s, np.ascontiguousarray(gyr[:, 1:4])),
        "mag": Stream(mag[:, 0] + shift_s, np.ascontiguousarray(mag[:, 1:4])),
    }


#: CoreMotion's reference frame (x toward magnetic north, z up) -> ENU: +90 deg about up.
_COREMOTION_TO_ENU = np.array([math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4)])


def read_own_orientation(folder: Path, platform: str, shift_s: float) -> Stream:
    """The phone's own orientation, device -> ENU about magnetic north, (N, 4) scalar first.

    Android ``rotation-vector.txt``: t, x, y, z, w(, accuracy). iOS ``attitude.txt``: t, w,
    x, y, z in CoreMotion's frame, turned by +90 deg about up.
    """
    if platform == "ios":
        x = read_table(folder / "attitude.txt", 5)
        q = multiply(_COREMOTION_TO_ENU, normalize(x[:, 1:5]))
    else:
        x = read_table(folder / "rotation-vector.txt", 5)
        q = normalize(x[:, [4, 1, 2, 3]])
    return Stream(x[:, 0] + shift_s, np.ascontiguousarray(q))


def read_truth(path: Path) -> tuple[F64, F64]:
    """Truth times (M,) s and device -> ENU quaternions (M, 4) (NaN where lost).

    ``RigidBodies(1).Rotations`` is 1 x 9 x M, each a 3 x 3 rotation stored column-major: the
    matrix ``R`` with ``R[:, j] = r[3j:3j+3]`` rotates device vectors into the lab (ENU) frame
    (the authors' ``dcm2quat(reshape(r, 3, 3)')``, a passive lab -> device matrix).
    """
    from scipy.io import loadmat

    from sightline.quaternion import from_matrix

    try:
        d = loadmat(path, squeeze_me=False, struct_as_record=False)
    except Exception as exc:  # scipy raises several types for a bad file
        raise SightlineError(f"{path}: not a readable MATLAB file ({exc})") from exc
    names = [k for k in d if not k.startswith("__")]
    if not names:
        raise SightlineError(f"{path}: no variable")
    try:
        s = d[names[0]][0, 0]
        rate = float(np.asarray(s.FrameRate).ravel()[0])
        rot = np.asarray(s.RigidBodies[0, 0].Rotations, dtype=np.float64)
    except (AttributeError, IndexError, TypeError, ValueError) as exc:
        raise SightlineError(
            f"{path}: expected a Qualisys export with FrameRate and RigidBodies(1).Rotations "
            f"({exc})"
        ) from exc
    if rot.ndim != 3 or rot.shape[1] != 9 or not rate > 0:
        raise SightlineError(f"{path}: Rotations of shape {rot.shape}, expected 1 x 9 x N")
    r = rot[0].T.reshape(-1, 3, 3)  # r[k] row-major = R^T (column-major storage of R)
    mats = np.swapaxes(r, 1, 2)  # R: device -> lab
    ok = np.isfinite(mats).all(axis=(1, 2))
    q = np.full((len(mats), 4), np.nan)
    if ok.any():
        q[ok] = from_matrix(mats[ok])
    return np.arange(len(mats)) / rate, q


def load_trial(root: str | Path, spec: TrialSpec) -> PhoneTrial:
    """Read one trial: the raw streams and the phone's own orientation on truth time."""
    folder = trial_folder(root, spec)
    if not folder.is_dir():
        raise SightlineError(f"{folder}: trial folder missing")
    align = read_time_alignment(folder)
    shift = phone_clock_offset_s(folder, spec.platform) + align
    imu = read_imu(folder, spec.platform, shift)
    own = read_own_orientation(folder, spec.platform, shift)
    t_true, q_true = read_truth(truth_file(root, spec))
    return PhoneTrial(spec, imu["acc"], imu["gyr"], imu["mag"], own, t_true, q_true, align)


# --------------------------------------------------------------------------- calibration
@lru_cache(maxsize=16)
def _calibration_cached(
    gyr_folder: str, mag_folder: str, platform: str, gyro_cfg: str, mag_cfg: str
) -> tuple[dict, dict]:
    from sightline.calibration.gyroscope import stationary_calibration
    from sightline.calibration.magnetometer import sweep_calibration
    from sightline.settings.calibration import GyroBias, MagnetometerFit

    gp = GyroBias.from_mapping(json.loads(gyro_cfg), "calibration.gyro_bias")
    mp = MagnetometerFit.from_mapping(json.loads(mag_cfg), "calibration.magnetometer")
    g_imu = read_imu(Path(gyr_folder), platform, 0.0)
    gyro = stationary_calibration(
        g_imu["gyr"].t_s, g_imu["gyr"].values, g_imu["acc"].t_s, g_imu["acc"].values, gp
    )
    m_imu = read_imu(Path(mag_folder), platform, 0.0)
    _, mag = sweep_calibration(m_imu["mag"].values, mp, str(Path(mag_folder) / "magnetometer.txt"))
    mag["session"] = Path(mag_folder).name
    gyro_rec = {**gyro.result, "session": Path(gyr_folder).name}
    return mag, gyro_rec


def trial_calibration(
    root: str | Path, spec: TrialSpec, calibration: Mapping[str, Any]
) -> tuple[dict[str, Any], dict[str, Any]]:
    """The magnetometer (offset, matrix) and gyroscope (bias) calibrations of the trial's
    calibration recordings, by the project's own calibration code and ``calibration`` config
    (cached per recording and settings)."""
    folders = calibration_folders(root, spec)
    for key in ("gyr", "mag"):
        if not folders[key].is_dir():
            raise SightlineError(f"trial {spec.name}: calibration folder {folders[key]} missing")
    return _calibration_cached(
        str(folders["gyr"]),
        str(folders["mag"]),
        spec.platform,
        json.dumps(dict(calibration["gyro_bias"]), sort_keys=True),
        json.dumps(dict(calibration["magnetometer"]), sort_keys=True),
    )


def prepare_input(
    trial: PhoneTrial,
    calibration: Mapping[str, Any],
    mag_cal: Mapping[str, Any],
    gyro_cal: Mapping[str, Any],
) -> dict[str, Any]:
    """The calibrate stage on a trial (the field observer's path): NaN fill, one grid at the
    accelerometer's rate (``calibration.resample_hz`` null), hard/soft iron, gyroscope bias of
    the calibration recording, filters. Returns ``t_s``, ``acc``, ``gyr``, ``mag`` and
    ``still_span_s``."""
    from sightline.calibration.streams import calibrate_streams
    from sightline.settings.calibration import Calibration

    cfg = Calibration.from_mapping(dict(calibration), "calibration")
    cols, applied = calibrate_streams(
        (trial.acc.t_s, trial.acc.values),
        (trial.gyr.t_s, trial.gyr.values),
        (trial.mag.t_s, trial.mag.values),
        cfg,
        mag_cal,
        gyro_cal,
    )
    return {**cols, "still_span_s": applied["still_span_s"], "applied": applied}


def declination_deg(site: Mapping[str, Any] = SITE) -> float:
    """WMM declination (deg east) at the benchmark's site and day."""
    from sightline.magnetic import declination_deg as wmm

    return float(wmm(site["lat_deg"], site["lon_deg"], site["alt_m"], site["date"]))


# --------------------------------------------------------------------------- the benchmark
@dataclass(frozen=True)
class Prepared:
    """One trial ready to fuse and score: the calibrated input on its grid and the truth
    there (NaN where not scored)."""

    spec: TrialSpec
    x: dict[str, Any]  # t_s, acc, gyr, mag, still_span_s, applied
    q_truth: F64  # (N, 4) on x["t_s"]
    own_t_s: F64
    own_q: F64  # the phone's own orientation, true north
    own_truth: F64  # the truth at own_t_s
    declination_deg: float


def prepare_trial(
    root: str | Path,
    spec: TrialSpec,
    calibration: Mapping[str, Any],
    site: Mapping[str, Any] = SITE,
) -> Prepared:
    """Read, calibrate and align one trial (:func:`load_trial`, :func:`trial_calibration`,
    :func:`prepare_input`); the truth slerped to the grid over the scored span."""
    from sightline.benchmarks.metrics import truth_at
    from sightline.fusion.vqf import turn_to_true_north

    trial = load_trial(root, spec)
    mag_cal, gyro_cal = trial_calibration(root, spec, calibration)
    x = prepare_input(trial, calibration, mag_cal, gyro_cal)
    bad = spec.bad_intervals_s
    q_truth = truth_at(x["t_s"], trial.truth_t_s, trial.truth_q, bad, SCORED_SPAN_S)
    own_truth = truth_at(trial.own.t_s, trial.truth_t_s, trial.truth_q, bad, SCORED_SPAN_S)
    decl = declination_deg(site)
    own_q = turn_to_true_north(trial.own.values, decl)
    return Prepared(spec, x, q_truth, trial.own.t_s, own_q, own_truth, decl)


def score(
    q: F64, q_truth: F64, axis: tuple[float, float, float], max_elevation_deg: float
) -> dict[str, float]:
    """Orientation and aiming errors of ``q`` against the truth on the same times."""
    from sightline.benchmarks.metrics import orientation_errors, pointing_errors

    scored = np.isfinite(q_truth).all(axis=1)
    return {
        **orientation_errors(q, q_truth, scored),
        **pointing_errors(q, q_truth, scored, axis, max_elevation_deg),
    }


#: The row label of the phone's own orientation.
OWN = "phone_own"


#: The heading-prior columns of phone.csv.
PRIOR_COLUMNS = ("magnetic_disturbance_deg", "heading_prior_deg")


def prior_columns(
    p: Prepared, q: F64, uncertainty: Mapping[str, Any] | None, site: Mapping[str, Any] = SITE
) -> dict[str, float]:
    """The recording's magnetic disturbance against the WMM at the site and day
    (:func:`sightline.fusion.disturbance.field_disturbance` of the calibrated field under
    ``q``) and the heading prior the project gives it
    (:func:`sightline.field.estimate.heading_prior_deg`, config ``metrics.uncertainty``)."""
    from sightline.field.estimate import heading_prior_deg
    from sightline.fusion.disturbance import field_disturbance
    from sightline.magnetic import earth_field
    from sightline.settings.field import EstimateUncertainty

    model = earth_field(site["lat_deg"], site["lon_deg"], site["alt_m"], site["date"])
    d = field_disturbance(p.x["t_s"], q, p.x["mag"], model.intensity_uT, model.inclination_deg)
    s = d["disturbance_deg"]
    prior = math.nan
    if uncertainty is not None:
        cfg = EstimateUncertainty.from_mapping(dict(uncertainty), "metrics.uncertainty")
        prior = heading_prior_deg(s, cfg)
    return {"magnetic_disturbance_deg": s, "heading_prior_deg": prior}


def run_methods(
    p: Prepared,
    methods: tuple[str, ...] | list[str],
    fusion: Mapping[str, Any],
    peers: tuple[str, ...] | list[str],
    own: bool,
    axis: tuple[float, float, float],
    max_elevation_deg: float,
    uncertainty: Mapping[str, Any] | None = None,
) -> list[dict[str, Any]]:
    """Score our methods (through :func:`sightline.fusion.fuse`), the peers (at their
    defaults, on the same calibrated input, turned to true north) and the phone's own
    orientation on one prepared trial; one row per method, with the recording's magnetic
    disturbance and heading prior under that method's orientation (:func:`prior_columns`;
    NaN for the phone's own) and, for methods with a covariance, the share of samples whose
    heading error is within twice its sigma (``heading_coverage_2sigma``)."""
    from sightline.benchmarks.broad import PEERS, fuse_timed
    from sightline.benchmarks.metrics import heading_coverage
    from sightline.fusion.vqf import turn_to_true_north

    x = p.x
    n = len(x["t_s"])
    base = {
        "trial": p.spec.name,
        "device": p.spec.device,
        "motion": p.spec.motion,
        "disturbed": p.spec.disturbed,
    }
    rows = []
    for method in methods:
        res, sec = fuse_timed(x, method, fusion, p.declination_deg)
        err = score(res.q, p.q_truth, axis, max_elevation_deg)
        cover = heading_coverage(res.q, p.q_truth, res.cov)
        prior = prior_columns(p, res.q, uncertainty)
        rows.append(
            {
                **base,
                "method": method,
                **err,
                **prior,
                "heading_coverage_2sigma": cover,
                "samples_per_s": n / sec,
            }
        )
    for peer in peers:
        q, sec = PEERS[peer][1](x["t_s"], x["gyr"], x["acc"], x["mag"])
        q = turn_to_true_north(q, p.declination_deg)
        err = score(q, p.q_truth, axis, max_elevation_deg)
        prior = prior_columns(p, q, uncertainty)
        rows.append(
            {
                **base,
                "method": peer,
                **err,
                **prior,
                "heading_coverage_2sigma": math.nan,
                "samples_per_s": n / sec,
            }
        )
    if own:
        err = score(p.own_q, p.own_truth, axis, max_elevation_deg)
        rows.append(
            {
                **base,
                "method": OWN,
                **err,
                **dict.fromkeys(PRIOR_COLUMNS, math.nan),
                "heading_coverage_2sigma": math.nan,
                "samples_per_s": math.nan,
            }
        )
    return rows
