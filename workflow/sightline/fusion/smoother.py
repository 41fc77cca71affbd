"""Error-state (multiplicative) Kalman smoother with gyroscope-bias states.

Built for post-processing: the pipeline sees the whole recording, so the estimate at every
sample may use the samples after it. The measurements are prepared from the whole recording
first (gravity, magnetic disturbances, rest, the magnetometer delay); then one forward
error-state Kalman filter and a Rauch-Tung-Striebel (RTS) backward pass give the smoothed
orientation and its per-sample covariance.

Model
-----
Nominal state: the unit quaternion ``q`` (device -> ENU, true north) and the gyroscope bias
``b`` (rad/s, device axes). Error state ``dx = (dtheta, db)`` (6,) with
``q_true = exp(dtheta) * q`` (``dtheta`` a small rotation in ENU, rad) and ``b_true = b + db``.
Noise is given as densities (process variance ``density^2 dt`` per step, measurement variance
``density^2 / dt``) so that the result does not depend on the sampling rate.

* Propagation with the bias-corrected gyroscope, ``q_k = q_{k-1} * exp((omega_k - b) dt)``;
  ``F = [[I, -R(q_k) dt], [0, I]]``; angle random walk on ``dtheta``, rate random walk on
  ``db``.
* **Gravity that stays right while the phone accelerates** (:func:`smoothed_gravity`, the
  idea of VQF, Laidig & Seel 2023): the specific force is turned into a frame that follows the
  gyroscope alone (strapdown from the start), low-passed there with a zero-phase Butterworth
  filter of time constant ``acc_lp_tau_s`` and turned back. In that frame linear acceleration
  integrates to a velocity change, which is bounded, so swinging, running and pocket motion
  average out, while in device axes they do not (a swinging arm's centripetal acceleration
  points along the arm for the whole swing). The accelerometer measurement is the direction
  of that smoothed gravity, ``e_U - R(q) u = -[R(q) u x] dtheta`` (east and north rows), with
  the density ``acc_noise_rad_sqrt_s`` grown by ``acc_deviation_noise_rad_sqrt_s_per_mps2``
  per m/s^2 of the moving RMS of ``|a| - g`` (how far the data is from free gravity) and
  skipped beyond ``acc_gate_mps2``.
* **Magnetometer** (heading only): the azimuth of the horizontal part of ``R(q) m`` must equal
  the declination; with ``mag_tilt_coupling`` the full linearisation (the dip couples tilt
  errors into heading). **Disturbances** (:func:`disturbance_mask`) are judged against a
  reference that does not depend on the instantaneous accelerometer: the field norm, and the
  dip against the smoothed gravity, each against the recording's own most common value
  (:func:`magnetic_references`); window means beyond ``mag_norm_gate_uT`` /
  ``mag_dip_gate_deg`` reject a span (widened by the window), and inside the gates the heading
  noise grows with the deviations.
* **Rest** (:func:`rest_mask`): where the gyroscope and the accelerometer stay within
  ``rest_gyro_deg_s`` / ``rest_acc_mps2`` of their moving means for ``rest_min_s``, the
  moving-mean gyroscope is the bias (density ``rest_bias_noise_deg_s_sqrt_s``): the heading
  bias stays estimated when the magnetometer is rejected.
* **Magnetometer delay** behind the gyroscope (:func:`estimate_mag_lag`, ``mag_lag: auto``),
  from the gyroscope-only orientation.
* **Device-fixed disturbances** (an attached magnet): when a rejected span is explained by a
  constant offset in device axes (:func:`compensate_sensor_fixed_spans`), a second pass runs
  with that span corrected.
* Without a gyroscope the propagation is a random walk of the attitude
  (``nogyro_attitude_walk_rad_sqrt_s``), the bias states are frozen and the gravity is the
  accelerometer's direction.

The covariance is propagated with the structure of ``F`` exploited; covariances are stored
packed (21 numbers per 6 x 6) for the backward pass. The compiled kernels are in
:mod:`sightline.fusion.smoother_kernels`; this module holds the set-up and the passes. The
parameters are :class:`sightline.settings.fusion.Smoother` (config ``fusion.smoother``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from sightline.fusion.prep_kernels import (
    acc_norm_dev_kernel,
    moving_dev_rms,
    moving_mean,
    norm_dip_kernel,
    rest_kernel,
    shift_kernel,
    smoothed_gravity_kernel,
)
from sightline.fusion.quatmath import triad_quat
from sightline.fusion.smoother_kernels import (
    _PACK,
    _lag_scores,
    backward_kernel,
    fill_kernel,
    forward_kernel,
    rotate_kernel,
)
from sightline.settings.fusion import Smoother as SmootherParams

F64 = NDArray[np.float64]
STANDARD_GRAVITY = 9.80665

__all__ = [
    "SmootherParams",
    "SmootherResult",
    "compensate_sensor_fixed_spans",
    "disturbance_mask",
    "estimate_mag_lag",
    "field_features",
    "forward_pass",
    "magnetic_references",
    "prepare_measurements",
    "rest_mask",
    "run_smoother",
    "smooth_pass",
    "smoothed_gravity",
]


@dataclass
class SmootherResult:
    """Output of :func:`run_smoother` (arrays over the N samples)."""

    q: np.ndarray  # (N, 4) device -> ENU
    cov: np.ndarray  # (N, 3, 3) attitude-error covariance, ENU, rad^2
    bias: np.ndarray  # (N, 3) gyro bias, rad/s
    flags: np.ndarray  # (N,) int8: bit 0 accelerometer used, bit 1 magnetometer, bit 2 rest
    info: dict = field(default_factory=dict)  # references, delay, gyro/mag use


# --------------------------------------------------------------------------- moving statistics
def _window(seconds: float, dt: float, minimum: int = 1) -> int:
    """An odd window of about ``seconds`` at step ``dt``, at least ``minimum`` samples."""
    w = max(minimum, int(round(seconds / dt)))
    return w if w % 2 else w + 1


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """``[start, stop)`` of every run of True."""
    edges = np.flatnonzero(np.diff(np.r_[0, mask.astype(np.int8), 0]))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist(), strict=True))


# --------------------------------------------------------------------------- measurements
def rest_mask(
    gyr: F64 | None, acc: F64, dt: float, params: SmootherParams
) -> tuple[np.ndarray, F64]:
    """Samples at rest (N,) and the moving-mean gyroscope (N, 3) there.

    As VQF's rest detection: over a centred window of ``rest_window_s`` the RMS deviation of
    the gyroscope from its moving mean stays below ``rest_gyro_deg_s``, that of the
    accelerometer below ``rest_acc_mps2``, and the moving-mean rate below
    ``rest_max_rate_deg_s`` (a bias cannot be larger), for at least ``rest_min_s``.
    """
    n = len(acc)
    rest = np.zeros(n, bool)
    g_lp = np.zeros((n, 3))
    if gyr is None or not params.rest_detection:
        return rest, g_lp
    rest_kernel(
        gyr,
        acc,
        _window(params.rest_window_s, dt, 3),
        math.radians(params.rest_gyro_deg_s),
        params.rest_acc_mps2,
        math.radians(params.rest_max_rate_deg_s),
        max(1, int(round(params.rest_min_s / dt))),
        rest,
        g_lp,
    )
    return rest, g_lp


def gravity_reference(acc: F64, dt: float) -> float:
    """``|g|`` as the accelerometer reads it (m/s^2): the median ``|a|`` over quasi-static
    samples (1-s moving RMS of ``|a| - 9.80665`` under 1.5 m/s^2 and the 1-s RMS deviation of
    the specific force from its moving mean under 0.3 m/s^2), else standard gravity."""
    n = len(acc)
    w = _window(1.0, dt, 3)
    mean = np.empty((n, 3))
    dev = np.empty(n)
    moving_dev_rms(acc, w, mean, dev)
    off = np.empty(n)
    acc_norm_dev_kernel(acc, STANDARD_GRAVITY, w, off)
    calm = (dev < 0.3) & (off < 1.5)
    if calm.sum() < w:
        return STANDARD_GRAVITY
    an = np.linalg.norm(acc[calm][::4], axis=1)
    an = an[np.isfinite(an)]
    return float(np.median(an)) if len(an) else STANDARD_GRAVITY


def lowpass_coefficients(tau_s: float, dt: float) -> F64 | None:
    """2nd-order Butterworth low-pass ``(b0, b1, b2, a1, a2)`` of cut-off
    ``sqrt(2) / (2 pi tau_s)`` (VQF's cut-off for a time constant) at step ``dt``; None when
    ``tau_s`` is 0 or the cut-off is not below 0.45 times the sampling rate."""
    from scipy.signal import butter

    if tau_s <= 0:
        return None
    fs = 1.0 / dt
    fc = math.sqrt(2.0) / (2.0 * math.pi * tau_s)
    if not fc < 0.45 * fs:
        return None
    b, a = butter(2, fc, fs=fs)
    return np.array([b[0], b[1], b[2], a[1], a[2]], dtype=np.float64)


def smoothed_gravity(
    t: F64, gyr: F64 | None, acc: F64, tau_s: float, bias: F64 | None = None
) -> tuple[F64, F64 | None]:
    """The gravity ("up") direction in device axes (N, 3) that linear acceleration does not
    move, and the gyroscope-only orientation (N, 4) it was smoothed in (None without one).

    ``a_I = R(q_g) a`` in the frame of the gyroscope strapdown ``q_g`` (from identity, with a
    constant ``bias`` (3,) rad/s removed), a 2nd-order Butterworth low-pass run forward and
    backward (zero phase; :func:`lowpass_coefficients`; the ends padded with ``3 tau_s`` of odd
    reflection, as ``scipy.signal.filtfilt`` pads) and ``u = R(q_g)^T lowpass(a_I) /
    |...|``. Without a gyroscope, or with ``tau_s`` 0, the accelerometer's own direction.
    """
    a = np.ascontiguousarray(acc, dtype=np.float64)
    dt = float(np.median(np.diff(t)))
    coeffs = lowpass_coefficients(tau_s, dt) if gyr is not None else None
    if coeffs is None:
        with np.errstate(invalid="ignore", divide="ignore"):
            return a / np.linalg.norm(a, axis=1, keepdims=True), None
    n = len(t)
    q_g = np.empty((n, 4))
    up = np.empty((n, 3))
    b = np.zeros(3) if bias is None else np.asarray(bias, dtype=np.float64)
    smoothed_gravity_kernel(
        np.ascontiguousarray(t, dtype=np.float64),
        np.ascontiguousarray(gyr, dtype=np.float64),
        a,
        b,
        coeffs,
        int(round(3.0 * tau_s / dt)),
        q_g,
        up,
    )
    return up, q_g


def acc_variance(acc: F64, g_ref: float, dt: float, params: SmootherParams) -> F64:
    """Variance density (N,) rad^2 s of the gravity direction: ``acc_noise^2 + (c d)^2`` with
    ``d`` the moving RMS (``acc_deviation_window_s``) of ``|a| - g_ref`` and ``c`` the
    deviation coefficient; infinite (skipped) where ``d`` exceeds ``acc_gate_mps2``."""
    dev = np.empty(len(acc))
    acc_norm_dev_kernel(acc, g_ref, _window(params.acc_deviation_window_s, dt), dev)
    coef = params.acc_deviation_noise_rad_sqrt_s_per_mps2
    var = params.acc_noise_rad_sqrt_s**2 + (coef * dev) ** 2
    return np.where(dev <= params.acc_gate_mps2, var, np.inf)


def _mode(x: F64, bin_width: float) -> float:
    """The most common value of ``x`` (histogram of ``bin_width``, 3-bin smoothing)."""
    x = x[np.isfinite(x)]
    if not len(x):
        return math.nan
    lo, hi = np.percentile(x, [0.5, 99.5])
    if not hi > lo:
        return float(np.median(x))
    bins = max(1, int(math.ceil((hi - lo) / bin_width)))
    counts, edges = np.histogram(x, bins=bins, range=(lo, hi))
    if bins >= 3:
        counts = np.convolve(counts, np.ones(3), mode="same")
    i = int(np.argmax(counts))
    return float(0.5 * (edges[i] + edges[i + 1]))


def field_features(up: F64, mag: F64) -> tuple[F64, F64]:
    """The field norm (N,) and its dip against ``up`` (N,), degrees positive down."""
    n = len(mag)
    norm = np.empty(n)
    dip = np.empty(n)
    norm_dip_kernel(np.ascontiguousarray(up), np.ascontiguousarray(mag), norm, dip)
    return norm, np.degrees(dip)


def magnetic_references(norm: F64, dip: F64, norm_gate_uT: float) -> dict[str, float]:
    """The recording's own undisturbed field: ``m_ref_uT`` and ``dip_ref_deg``.

    The most common field norm (a disturbance spreads the norm, the Earth's field piles it up;
    robust even when most of the recording is disturbed), refined by the median within
    ``2 norm_gate_uT`` of it; the dip against the smoothed gravity likewise, over the samples
    of that norm. From every 4th sample.
    """
    mn, dp = norm[::4], dip[::4]
    ok = np.isfinite(mn) & (mn > 0)
    if ok.sum() < 10:
        return {"m_ref_uT": math.nan, "dip_ref_deg": math.nan}
    m0 = _mode(mn[ok], 0.25)
    near = ok & (np.abs(mn - m0) <= 2.0 * norm_gate_uT)
    m_ref = float(np.median(mn[near])) if near.sum() >= 10 else m0
    sel = ok & (np.abs(mn - m_ref) <= norm_gate_uT) & np.isfinite(dp)
    if sel.sum() < 10:
        sel = ok & np.isfinite(dp)
    if not sel.any():
        return {"m_ref_uT": m_ref, "dip_ref_deg": math.nan}
    d0 = _mode(dp[sel], 0.25)
    close = sel & (np.abs(dp - d0) <= 10.0)
    dip_ref = float(np.median(dp[close])) if close.sum() >= 10 else d0
    return {"m_ref_uT": m_ref, "dip_ref_deg": dip_ref}


def disturbance_mask(
    norm: F64, dip: F64, refs: dict[str, float], dt: float, params: SmootherParams
) -> tuple[np.ndarray, np.ndarray, F64, dict]:
    """Magnetometer samples outside magnetic disturbances, and the heading-noise factor.

    The deviations of the field norm from ``m_ref`` and of the dip (against the smoothed
    gravity, :func:`field_features`) from ``dip_ref`` are averaged over ``mag_gate_window_s``
    (a disturbance shifts them persistently; noise averages out); a sample passes when both
    are within ``mag_norm_gate_uT`` / ``mag_dip_gate_deg``, widened to ``mag_gate_mad_factor``
    robust standard deviations of the accepted averages for a noisy sensor but never beyond
    ``mag_gate_max_factor`` times the gates. The rejected spans are widened by the window on
    both sides. Inside, the heading variance is multiplied by
    ``1 + (dn / gate_n)^2 + (dd / gate_d)^2`` (``mag_soft_gate``).

    Returns the widened mask (N,), the mask before widening, the variance factor (N,) and the
    gates used with the RMS of the window-mean deviations.
    """
    from scipy.ndimage import minimum_filter1d

    n = len(norm)
    w = _window(params.mag_gate_window_s, dt)
    dev = np.empty((n, 2))
    dev[:, 0] = norm - refs["m_ref_uT"]
    dev[:, 1] = dip - refs["dip_ref_deg"]
    means = np.empty((n, 2))
    moving_mean(dev, w, means)
    sn, sd = means[:, 0], means[:, 1]
    top = params.mag_gate_max_factor
    inside = (np.abs(sn) <= top * params.mag_norm_gate_uT) & (
        np.abs(sd) <= top * params.mag_dip_gate_deg
    )

    def robust_sigma(x: F64) -> float:
        x = x[inside][::4]
        if len(x) < 20:
            return 0.0
        return float(1.4826 * np.median(np.abs(x - np.median(x))))

    k = params.mag_gate_mad_factor
    gate_n = min(max(params.mag_norm_gate_uT, k * robust_sigma(sn)), top * params.mag_norm_gate_uT)
    gate_d = min(max(params.mag_dip_gate_deg, k * robust_sigma(sd)), top * params.mag_dip_gate_deg)
    raw = np.isfinite(norm) & (norm > 0) & (np.abs(sn) <= gate_n) & (np.abs(sd) <= gate_d)
    ok = raw
    if w > 1:
        ok = minimum_filter1d(raw.view(np.uint8), size=2 * w + 1, mode="nearest").view(bool)
    if params.mag_soft_gate:
        factor = 1.0 + (sn / gate_n) ** 2 + (sd / gate_d) ** 2
    else:
        factor = np.ones(n)
    stats = {
        "mag_norm_gate_uT": gate_n,
        "mag_dip_gate_deg": gate_d,
        "norm_dev_rms_uT": float(np.sqrt(np.mean(sn**2))) if n else math.nan,
        "dip_dev_rms_deg": float(np.sqrt(np.mean(sd**2))) if n else math.nan,
    }
    return ok, raw, factor, stats


def estimate_mag_lag(
    t: F64, q: F64, mag: F64, ok: np.ndarray, max_lag_s: float, chunk_s: float = 5.0
) -> float:
    """Delay (s) of the magnetometer behind the orientation ``q``, from the data alone.

    The Earth's field is constant in a fixed frame, so the right delay makes ``R(q_k)
    m(t_k + lag)`` the least spread; ``q`` may drift slowly (the gyroscope-only orientation):
    the spread is summed over chunks of ``chunk_s``. Integer sample shifts within
    ``max_lag_s`` are scored on about 50 samples per second (every other shift, then the
    neighbours of the best), the minimum refined by a parabola. Returns 0
    when the recording holds too little rotation to tell (the best shift is not 1 % less
    spread than none) or the minimum lies at the edge of the search range.
    """
    dt = float(np.median(np.diff(t)))
    smax = max(1, int(round(max_lag_s / dt)))
    chunk = max(4 * smax + 2, int(round(chunk_s / dt)))
    stride = max(1, int(round(0.02 / dt)))  # about 50 scored samples per second
    qc, mc = np.ascontiguousarray(q), np.ascontiguousarray(mag)
    scored: dict[int, float] = {}

    def score(shifts: list[int]) -> None:
        new = [s for s in shifts if -smax <= s <= smax and s not in scored]
        if new:
            out = np.empty(len(new))
            _lag_scores(qc, mc, ok, np.array(new, dtype=np.int64), stride, chunk, out)
            scored.update(zip(new, out.tolist(), strict=True))

    # every other shift, then the neighbours of the best: the spread is smooth in the shift
    score(list(range(-smax, smax + 1, 2)) + [0])
    if not all(math.isfinite(v) for v in scored.values()):
        return 0.0
    best = min(scored, key=lambda s: (scored[s], abs(s)))
    score([best - 1, best + 1])
    best = min(scored, key=lambda s: (scored[s], abs(s)))
    score([best - 1, best + 1])
    zero = scored[0]
    if zero - scored[best] < max(1e-7, 0.01 * zero) or abs(best) >= smax:
        return 0.0
    a, b, c = scored[best - 1], scored[best], scored[best + 1]
    den = a - 2 * b + c
    frac = 0.5 * (a - c) / den if den > 0 else 0.0
    return float((best + frac) * dt)


def shift_stream(t: F64, x: F64, lag_s: float) -> F64:
    """``x`` read ``lag_s`` later, ``x(t + lag_s)``, by linear interpolation (ends held) on
    the uniform grid ``t``."""
    if lag_s == 0.0:
        return x
    out = np.empty_like(x, dtype=np.float64)
    shift_kernel(
        np.ascontiguousarray(x, dtype=np.float64), lag_s / float(np.median(np.diff(t))), out
    )
    return out


def initial_attitude(
    t: F64, up: F64, mag: F64 | None, window_s: float, decl_rad: float
) -> np.ndarray:
    """TRIAD quaternion from the mean gravity direction and field over the first ``window_s``."""
    sel = t <= t[0] + window_s
    a = np.nanmean(up[sel], axis=0)
    m = None
    if mag is not None and np.isfinite(mag[sel]).any():
        m = np.nanmean(mag[sel], axis=0)
    if m is None or not np.isfinite(m).all():
        m = np.array([0.0, 1.0, 0.0])  # no magnetometer: heading arbitrary (device +y north)
    q = np.array(triad_quat(*a, *m, decl_rad))
    if not np.isfinite(q).all():
        q = np.array([1.0, 0.0, 0.0, 0.0])
    return q


def _up_of(q: F64) -> F64:
    """The ENU up axis in device axes (N, 3) under orientations ``q`` (N, 4)."""
    out = np.empty((len(q), 3))
    rotate_kernel(np.ascontiguousarray(q), np.tile([0.0, 0.0, 1.0], (len(q), 1)), True, out)
    return out


def compensate_sensor_fixed_spans(
    t: F64,
    q: F64,
    mag: F64,
    mag_ok: np.ndarray,
    raw_ok: np.ndarray,
    refs: dict,
    params: SmootherParams,
    dt: float,
) -> tuple[F64, np.ndarray, list[dict]]:
    """Re-admit rejected magnetometer spans explained by a constant offset in device axes.

    A magnet or iron moving with the device (an attached magnet, a phone case) adds a
    constant vector ``b`` in device axes for as long as it is there. Each run of samples that
    failed the disturbance test (``raw_ok`` False; runs closer than the test window merged)
    lasting at least ``mag_span_min_s`` is a span; ``b`` is the median of
    ``m_k - R(q_k)^T m_enu`` over it, with ``m_enu`` the median field in ENU over the accepted
    samples (``mag_ok``). The span is re-admitted with ``m - b`` when the device turned enough
    during it for ``b`` not to absorb heading (``1 - |mean R^T m_enu| / |m_enu|`` at least
    ``mag_span_min_spread``) and the corrected field passes the disturbance test on 80 % of the
    span with a median residual ``|R (m - b) - m_enu|`` at most twice that of the accepted
    samples (or ``mag_norm_gate_uT``): an offset fixed in ENU (iron in the room) turns with
    the device in device axes and fails this test.

    Returns the corrected field (N, 3), the new mask and one record per span.
    """
    from sightline.quaternion import to_matrix

    spans: list[dict] = []
    good = mag_ok & np.isfinite(mag).all(axis=1)
    if good.sum() < 10:
        return mag, mag_ok, spans
    bad = ~raw_ok & np.isfinite(mag).all(axis=1)
    w = max(1, int(round(params.mag_gate_window_s / dt)))
    runs: list[list[int]] = []
    for start, stop in _runs(bad):
        if runs and start - runs[-1][1] < w:
            runs[-1][1] = stop
        else:
            runs.append([start, stop])
    min_len = max(2, int(round(params.mag_span_min_s / dt)))
    runs = [r for r in runs if r[1] - r[0] >= min_len]
    if not runs:
        return mag, mag_ok, spans
    idx = np.flatnonzero(good)[::4]  # the reference field from every 4th accepted sample
    enu_good = np.einsum("nij,nj->ni", to_matrix(q[idx]), mag[idx])
    m_enu = np.median(enu_good, axis=0)
    resid_good = float(np.median(np.linalg.norm(enu_good - m_enu, axis=1)))
    out = mag.copy()
    ok_new = mag_ok.copy()
    for start, stop in runs:
        sl = slice(start, stop)
        rot = to_matrix(q[sl])  # (n, 3, 3) device -> ENU
        pred = np.einsum("nji,j->ni", rot, m_enu)  # R^T m_enu
        offset = np.median(mag[sl] - pred, axis=0)
        spread = float(1.0 - np.linalg.norm((pred / np.linalg.norm(m_enu)).mean(axis=0)))
        corrected = mag[sl] - offset
        ok_span, raw_span, _, _ = disturbance_mask(
            *field_features(_up_of(q[sl]), corrected), refs, dt, params
        )
        frac = float(np.mean(raw_span))
        resid = float(
            np.median(np.linalg.norm(np.einsum("nij,nj->ni", rot, corrected) - m_enu, axis=1))
        )
        accepted = (
            spread >= params.mag_span_min_spread
            and frac >= 0.8
            and resid <= max(2.0 * resid_good, params.mag_norm_gate_uT)
        )
        spans.append(
            {
                "t_start_s": float(t[start]),
                "t_stop_s": float(t[stop - 1]),
                "offset_uT": [float(v) for v in offset],
                "spread": spread,
                "consistent_fraction": frac,
                "residual_uT": resid,
                "residual_accepted_uT": resid_good,
                "accepted": bool(accepted),
            }
        )
        if accepted:
            out[sl] = corrected
            ok_new[sl] = ok_span
    return np.ascontiguousarray(out), ok_new, spans


# --------------------------------------------------------------------------- the passes
@dataclass
class _Measurements:
    """Everything one forward + backward pass needs besides the gyroscope."""

    up: F64  # (N, 3) gravity direction in device axes
    acc_var: F64  # (N,) rad^2 s, inf = skip
    mag: F64  # (N, 3)
    mag_var: F64  # (N,) rad^2 s, inf = skip
    rest: np.ndarray  # (N,) bool
    gyr_rest: F64  # (N, 3)


def node_indices(t: F64, rate_hz: float) -> np.ndarray:
    """Sample indices (M,) of the Kalman nodes: every ``round(fs / rate_hz)``-th sample (every
    sample for ``rate_hz`` 0 or above the sampling rate), always the first and the last."""
    n = len(t)
    dt = float(np.median(np.diff(t))) if n > 1 else 1.0
    step = max(1, int(round(1.0 / (rate_hz * dt)))) if rate_hz > 0 else 1
    idx = np.arange(0, n, step, dtype=np.int64)
    if idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    return idx


#: The forward filter's node arrays, in the order both kernels take them.
_PASS_ARRAYS = ("q_plus", "b_plus", "q_minus", "pp_plus", "pp_minus", "s_mat")


def forward_pass(t, g, meas: _Measurements, use_gyro, decl, q0, b0, p0, params) -> dict:
    """The forward filter at the nodes (:func:`forward_kernel`); its outputs by name."""
    nodes = node_indices(t, params.node_rate_hz)
    m = len(nodes)
    fw = {
        "nodes": nodes,
        "q_plus": np.empty((m, 4)),
        "b_plus": np.empty((m, 3)),
        "q_minus": np.empty((m, 4)),
        "pp_plus": np.empty((m, 21)),
        "pp_minus": np.empty((m, 21)),
        "s_mat": np.empty((m, 9)),
        "flags": np.zeros(m, dtype=np.int8),
        "use_gyro": use_gyro,
    }
    walk = params.gyro_noise_rad_s_sqrt_hz if use_gyro else params.nogyro_attitude_walk_rad_sqrt_s
    forward_kernel(
        t,
        g,
        nodes,
        meas.up,
        meas.acc_var,
        meas.mag,
        meas.mag_var,
        meas.rest,
        meas.gyr_rest,
        math.radians(params.rest_bias_noise_deg_s_sqrt_s) ** 2,
        use_gyro,
        decl,
        q0,
        b0,
        p0,
        walk**2,
        params.gyro_bias_rw_rad_s2_sqrt_hz**2 if use_gyro else 0.0,
        params.mag_tilt_coupling,
        *(fw[k] for k in _PASS_ARRAYS),
        _PACK,
        fw["flags"],
    )
    return fw


def _state_arrays(n: int) -> tuple[F64, F64, F64]:
    """Empty quaternions (n, 4), biases (n, 3) and attitude covariances (n, 3, 3)."""
    return np.empty((n, 4)), np.empty((n, 3)), np.empty((n, 3, 3))


def smooth_pass(t, g, fw: dict, smooth: bool):
    """RTS at the nodes (when ``smooth``) and every sample from the nodes: ``q`` (N, 4),
    ``b`` (N, 3), ``cov`` (N, 3, 3) and the flags of the node ending each sample's interval."""
    n = len(t)
    nodes, use_gyro = fw["nodes"], fw["use_gyro"]
    m = len(nodes)
    smooth = smooth and m > 1
    if smooth:
        q_n, b_n, cov_n = _state_arrays(m)
        backward_kernel(use_gyro, *(fw[k] for k in _PASS_ARRAYS), _PACK, q_n, b_n, cov_n)
    else:
        q_n, b_n = fw["q_plus"], fw["b_plus"]
        cov_n = np.ascontiguousarray(fw["pp_plus"][:, _PACK[:3, :3]])
    q, b, cov = _state_arrays(n)
    fill_kernel(t, g, nodes, use_gyro, smooth, q_n, b_n, cov_n, q, b, cov)
    owner = np.minimum(np.searchsorted(nodes, np.arange(n)), m - 1)
    return q, b, cov, fw["flags"][owner]


def _one_pass(t, g, meas: _Measurements, use_gyro, decl, q0, b0, p0, params):
    """Forward filter, RTS and every sample: ``q``, ``b``, ``cov``, flags."""
    fw = forward_pass(t, g, meas, use_gyro, decl, q0, b0, p0, params)
    return smooth_pass(t, g, fw, params.smooth)


def prepare_measurements(
    t: F64, g: F64 | None, a: F64, m: F64 | None, params: SmootherParams, declination_deg: float
) -> dict:
    """Everything the passes need, from the whole recording: the smoothed gravity and its
    variance, rest, the magnetic references, the delay and the disturbance mask.

    ``g`` None: no gyroscope; ``m`` None: no magnetometer. Returns ``meas``
    (:class:`_Measurements`), ``mag`` (the shifted field), ``raw_ok`` / ``mag_ok`` (the
    disturbance masks before and after widening), ``acc_var`` (before the NaN check of the
    gravity), ``refs``, ``stats``, ``lag``, ``g_ref``, ``use_mag`` and ``dt``."""
    n = len(t)
    dt = float(np.median(np.diff(t)))
    up, q_gyro = smoothed_gravity(t, g, a, params.acc_lp_tau_s)
    g_ref = gravity_reference(a, dt)
    acc_var = acc_variance(a, g_ref, dt, params)
    rest, gyr_rest = rest_mask(g, a, dt, params)
    refs: dict = {}
    if m is not None:
        norm, dip = field_features(up, m)
        refs = magnetic_references(norm, dip, params.mag_norm_gate_uT)
    use_mag = m is not None and math.isfinite(refs.get("m_ref_uT", math.nan))
    lag = 0.0
    mag_ok = raw_ok = np.zeros(n, dtype=bool)
    factor = np.ones(n)
    stats: dict = {}
    if use_mag:
        if params.mag_lag != "auto":
            lag = float(params.mag_lag)
        elif q_gyro is not None:
            near = np.abs(norm - refs["m_ref_uT"]) <= 2.0 * params.mag_norm_gate_uT
            lag = estimate_mag_lag(t, q_gyro, m, near, params.mag_max_lag_s)
        if lag:
            m = np.ascontiguousarray(shift_stream(t, m, lag))
            norm, dip = field_features(up, m)
        mag_ok, raw_ok, factor, stats = disturbance_mask(norm, dip, refs, dt, params)
    heading_var = math.radians(params.heading_noise_deg_sqrt_s) ** 2
    mag_arr = m if m is not None else np.full_like(a, np.nan)
    meas = _Measurements(
        up=np.ascontiguousarray(up),
        acc_var=np.where(np.isfinite(up).all(axis=1), acc_var, np.inf),
        mag=np.ascontiguousarray(mag_arr, dtype=np.float64),
        mag_var=np.where(mag_ok, heading_var * factor, np.inf),
        rest=rest,
        gyr_rest=np.ascontiguousarray(gyr_rest),
    )
    return {
        "meas": meas,
        "acc_var": acc_var,
        "mag_ok": mag_ok,
        "raw_ok": raw_ok,
        "refs": refs,
        "stats": stats,
        "lag": lag,
        "g_ref": g_ref,
        "use_mag": use_mag,
        "dt": dt,
        "heading_var": heading_var,
    }


def run_smoother(
    t_s: F64,
    gyr: F64 | None,
    acc: F64,
    mag: F64 | None,
    params: SmootherParams | None = None,
    declination_deg: float = 0.0,
    bias0_rad_s: F64 | None = None,
) -> SmootherResult:
    """Fuse one recording (see the module docstring).

    Parameters
    ----------
    t_s : ndarray (N,)
        Sample times (s), increasing.
    gyr : ndarray (N, 3) or None
        Angular rate (rad/s); ``None`` or all-NaN: no gyroscope (attitude random walk).
    acc : ndarray (N, 3)
        Specific force (m/s^2).
    mag : ndarray (N, 3) or None
        Magnetic field (uT); ``None``/all-NaN: no heading reference (heading from the start).
    params : SmootherParams, optional
        ``fusion.smoother`` (None: the defaults).
    declination_deg : float
        Magnetic declination, degrees east: the output refers to true north.
    bias0_rad_s : ndarray (3,), optional
        Initial gyro bias estimate (rad/s) remaining in ``gyr``.

    Returns
    -------
    SmootherResult
    """
    params = SmootherParams() if params is None else params
    t = np.ascontiguousarray(t_s, dtype=np.float64)
    a = np.ascontiguousarray(acc, dtype=np.float64)
    n = len(t)
    if n < 2:
        raise ValueError(f"need at least 2 samples to fuse, got {n}")
    use_gyro = gyr is not None and bool(np.isfinite(np.asarray(gyr, float)).any())
    has_mag = mag is not None and bool(np.isfinite(np.asarray(mag, float)).any())
    g = np.ascontiguousarray(gyr if use_gyro else np.zeros_like(a), dtype=np.float64)
    m = np.ascontiguousarray(mag, dtype=np.float64) if has_mag else None
    decl = math.radians(declination_deg)
    prep = prepare_measurements(t, g if use_gyro else None, a, m, params, declination_deg)
    meas, use_mag, dt = prep["meas"], prep["use_mag"], prep["dt"]
    q0 = initial_attitude(t, meas.up, meas.mag if use_mag else None, params.init_window_s, decl)
    b0 = np.zeros(3) if bias0_rad_s is None else np.asarray(bias0_rad_s, float)
    p0 = np.zeros((6, 6))
    p0[:3, :3] = np.eye(3) * math.radians(params.sigma_init_attitude_deg) ** 2
    p0[3:, 3:] = np.eye(3) * (params.sigma_init_bias_rad_s**2 if use_gyro else 1e-12)
    args = (use_gyro, decl, q0, b0, p0, params)
    fw = forward_pass(t, g, meas, *args)
    passes = 1
    b_mean = np.mean(fw["b_plus"][len(fw["nodes"]) // 2 :], axis=0)  # the converged half
    refine = params.acc_lp_rebias_deg_s
    if use_gyro and refine > 0 and np.max(np.abs(b_mean)) > math.radians(refine):
        # an uncalibrated gyroscope: smooth the gravity again without its bias, filter again
        up, _ = smoothed_gravity(t, g, a, params.acc_lp_tau_s, b_mean)
        meas.up = np.ascontiguousarray(up)
        meas.acc_var = np.where(np.isfinite(up).all(axis=1), prep["acc_var"], np.inf)
        fw = forward_pass(t, g, meas, *args)
        passes += 1
    q, b, cov, flags = smooth_pass(t, g, fw, params.smooth)
    spans: list[dict] = []
    mag_ok, raw_ok = prep["mag_ok"], prep["raw_ok"]
    if use_mag and use_gyro and params.mag_span_offsets and not raw_ok.all():
        m2, ok3, spans = compensate_sensor_fixed_spans(
            t, q, meas.mag, mag_ok, raw_ok, prep["refs"], params, dt
        )
        if any(sp["accepted"] for sp in spans):
            meas.mag = m2
            meas.mag_var = np.where(
                ok3, np.where(mag_ok, meas.mag_var, prep["heading_var"]), np.inf
            )
            q, b, cov, flags = _one_pass(t, g, meas, *args)
            passes += 1
    info = {
        "g_ref_mps2": prep["g_ref"],
        **prep["refs"],
        **prep["stats"],
        "mag_lag_s": prep["lag"],
        "passes": passes,
        "mag_spans": spans,
        "gyro_used": use_gyro,
        "mag_used": use_mag,
        "acc_used_fraction": float(np.mean(flags & 1 > 0)),
        "mag_used_fraction": float(np.mean(flags & 2 > 0)),
        "mag_rejected_fraction": float(np.mean(~mag_ok)) if use_mag else None,
        "rest_fraction": float(np.mean(meas.rest)),
    }
    return SmootherResult(q, cov, b, flags, info)
