"""Error-state (multiplicative) Kalman smoother with gyroscope-bias states.

Built for post-processing: the pipeline sees the whole recording, so the estimate at every
sample may use the samples after it. A forward error-state Kalman filter is followed by a
Rauch-Tung-Striebel (RTS) backward pass; the output is the smoothed orientation and its
per-sample covariance.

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
* Accelerometer (gravity direction): with ``a_e = R(q) a/|a|``, the east and north components
  of ``e_U - a_e = -[a_e x] dtheta``. **Linear-acceleration gating**: skipped when
  ``| |a| - g_ref |`` exceeds ``acc_gate_mps2`` (shocks); below, linear acceleration is noise
  (optionally inflated with the deviation), which the smoother averages out.
* Magnetometer (heading only): the azimuth of the horizontal part of ``R(q) m`` must equal the
  declination (magnetic north's true azimuth). With ``mag_tilt_coupling`` the full
  linearisation (the dip couples tilt errors into heading) is used, otherwise only the heading
  error state is observed. **Magnetic-disturbance gating**: per sample on ``| |m| - m_ref |``
  and the dip deviation; in the second pass on their window means under the first pass's
  orientation (:func:`_gate_mask`).
* Passes (``two_pass``): a forward pass; the magnetometer delay behind the gyroscope
  (:func:`estimate_mag_lag`) and the disturbance mask from it; a forward + RTS pass; and, when
  a rejected span is explained by a constant offset in device axes (an attached magnet,
  :func:`compensate_sensor_fixed_spans`), a third pass with that span corrected.
* Without a gyroscope the propagation is a random walk of the attitude
  (``nogyro_attitude_walk_rad_sqrt_s``) and the bias states are frozen.

The covariance is propagated with the structure of ``F`` exploited; covariances are stored
packed (21 numbers per 6 x 6) for the backward pass. The compiled kernels are in
:mod:`sightline.fusion.smoother_kernels`; this module holds the parameters, the set-up and the
passes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sightline.fusion.quatmath import triad_quat
from sightline.fusion.smoother_kernels import _PACK, _lag_scores, backward_kernel, forward_kernel


@dataclass(frozen=True)
class SmootherParams:
    """Noise and gating parameters of the smoother (units in the names).

    Noise is specified as densities, independent of the sampling rate. The ratio of a
    measurement density to the gyroscope density is the time constant (s) over which that
    measurement corrects the gyroscope.
    """

    gyro_noise_rad_s_sqrt_hz: float = 0.002  # angle random walk of the gyroscope
    gyro_bias_rw_rad_s2_sqrt_hz: float = 1e-5  # gyroscope-bias random walk
    acc_noise_rad_sqrt_s: float = 0.012  # gravity-direction noise density
    acc_gate_mps2: float = 20.0  # skip the accelerometer beyond this | |a| - g_ref |
    acc_deviation_noise_rad_sqrt_s_per_mps2: float = 0.0  # extra density per m/s^2 of | |a| - g |
    heading_noise_deg_sqrt_s: float = 2.4  # magnetometer-heading noise density
    mag_norm_gate_uT: float = 4.0  # skip the magnetometer beyond this | |m| - m_ref |
    mag_dip_gate_deg: float = 5.0  # ... or beyond this dip-angle deviation
    mag_gate_window_s: float = 1.0  # second pass: averaging window of the disturbance test
    mag_norm_gate_mean_uT: float = 1.5  # ... gate on the window-mean of |m| - m_ref
    mag_dip_gate_mean_deg: float = 2.0  # ... gate on the window-mean of dip - dip_ref
    mag_gate_mad_factor: float = 5.0  # ... gates at least this many robust sigmas
    mag_lag: str | float = "auto"  # magnetometer delay behind the gyroscope, s, or "auto"
    mag_max_lag_s: float = 0.05  # search range of the automatic delay estimate
    mag_tilt_coupling: bool = True  # full heading linearisation (magnetometer also sees tilt)
    nogyro_attitude_walk_rad_sqrt_s: float = 0.05  # without a gyroscope: attitude random walk
    init_window_s: float = 0.5  # initial attitude: TRIAD on the mean of this first span
    sigma_init_attitude_deg: float = 10.0
    sigma_init_bias_rad_s: float = 0.02
    mag_span_offsets: bool = True  # third pass: re-admit disturbed spans explained by an offset
    mag_span_min_s: float = 3.0  # ... spans at least this long
    mag_span_min_spread: float = 0.02  # ... whose field directions spread at least this much
    two_pass: bool = True  # second pass with the delay and disturbance mask from the first
    smooth: bool = True  # run the RTS backward pass

    @classmethod
    def from_mapping(cls, values: dict) -> SmootherParams:
        """Build from a config mapping; unknown keys raise ``TypeError`` naming them."""
        return cls(**dict(values))


@dataclass
class SmootherResult:
    """Output of :func:`run_smoother` (arrays over the N samples)."""

    q: np.ndarray  # (N, 4) device -> ENU
    cov: np.ndarray  # (N, 3, 3) attitude-error covariance, ENU, rad^2
    bias: np.ndarray  # (N, 3) gyro bias, rad/s
    flags: np.ndarray  # (N,) int8: bit 0 accelerometer used, bit 1 magnetometer used
    info: dict = field(default_factory=dict)  # references, delay, gyro/mag use


def magnetic_references(acc: np.ndarray, mag: np.ndarray, acc_gate_mps2: float) -> dict:
    """Robust references of the recording: ``g_ref`` (m/s^2), ``m_ref`` (uT), ``dip_ref_deg``.

    Medians over the whole recording (post-processing); the dip angle (positive down) from
    ``asin(-a.m / |a||m|)`` over the samples whose specific force is within 0.5 m/s^2 of
    ``g_ref``.
    """
    an = np.linalg.norm(acc, axis=1)
    mn = np.linalg.norm(mag, axis=1)
    ok_a = np.isfinite(an) & (an > 0)
    g_ref = float(np.median(an[ok_a])) if ok_a.any() else 9.80665
    ok_m = np.isfinite(mn) & (mn > 0)
    m_ref = float(np.median(mn[ok_m])) if ok_m.any() else math.nan
    ok = ok_a & ok_m & (np.abs(an - g_ref) < min(acc_gate_mps2, 0.5))
    if ok.sum() < 10:
        ok = ok_a & ok_m
    if ok.any():
        s = -np.sum(acc[ok] * mag[ok], axis=1) / (an[ok] * mn[ok])
        dip = float(np.degrees(np.median(np.arcsin(np.clip(s, -1, 1)))))
    else:
        dip = math.nan
    return {"g_ref_mps2": g_ref, "m_ref_uT": m_ref, "dip_ref_deg": dip}


def initial_attitude(
    t: np.ndarray, acc: np.ndarray, mag: np.ndarray | None, window_s: float, decl_rad: float
) -> np.ndarray:
    """TRIAD quaternion from the mean specific force and field over the first ``window_s``."""
    sel = t <= t[0] + window_s
    a = np.nanmean(acc[sel], axis=0)
    m = None
    if mag is not None and np.isfinite(mag[sel]).any():
        m = np.nanmean(mag[sel], axis=0)
    if m is None or not np.isfinite(m).all():
        m = np.array([0.0, 1.0, 0.0])  # no magnetometer: heading arbitrary (device +y north)
    q = np.array(triad_quat(*a, *m, decl_rad))
    if not np.isfinite(q).all():
        q = np.array([1.0, 0.0, 0.0, 0.0])
    return q


def estimate_mag_lag(
    t: np.ndarray, q: np.ndarray, mag: np.ndarray, ok: np.ndarray, max_lag_s: float
) -> float:
    """Delay (s) of the magnetometer behind the orientation ``q``, from the data alone.

    The Earth's field is constant in ENU, so the right delay makes ``R(q_k) m(t_k + lag)`` the
    least spread. Integer sample shifts within ``max_lag_s`` are scored on every 2nd sample,
    the minimum refined by a parabola. Returns 0 when the recording holds too little rotation
    to tell (the best shift is not 1 % less spread than none) or the minimum lies at the edge
    of the search range.
    """
    dt = float(np.median(np.diff(t)))
    smax = max(1, int(round(max_lag_s / dt)))
    shifts = np.arange(-smax, smax + 1, dtype=np.int64)
    scores = np.empty(len(shifts))
    _lag_scores(np.ascontiguousarray(q), np.ascontiguousarray(mag), ok, shifts, 2, scores)
    if not np.isfinite(scores).all():
        return 0.0
    i = int(np.argmin(scores))
    zero = scores[smax]
    # not observable (too little rotation) or not within the search range: no correction
    if zero - scores[i] < max(1e-7, 0.01 * zero) or i in (0, len(shifts) - 1):
        return 0.0
    frac = 0.0
    if 0 < i < len(shifts) - 1:
        a, b, c = scores[i - 1], scores[i], scores[i + 1]
        den = a - 2 * b + c
        frac = 0.5 * (a - c) / den if den > 0 else 0.0
    return float((shifts[i] + frac) * dt)


def shift_stream(t: np.ndarray, x: np.ndarray, lag_s: float) -> np.ndarray:
    """``x`` read ``lag_s`` later, ``x(t + lag_s)``, by linear interpolation (ends held)."""
    if lag_s == 0.0:
        return x
    return np.stack([np.interp(t + lag_s, t, x[:, i]) for i in range(x.shape[1])], axis=1)


def _gate_mask(
    q: np.ndarray, mag: np.ndarray, refs: dict, params: SmootherParams, dt: float
) -> tuple[np.ndarray, np.ndarray, dict]:
    """Magnetometer samples outside magnetic disturbances, judged under orientation ``q``.

    The signed deviations of ``|m|`` from ``m_ref`` and of the dip angle from ``dip_ref`` are
    averaged over ``mag_gate_window_s`` (a disturbance shifts them persistently; noise
    averages out); a sample passes when both averages are within their gates, which are
    widened to ``mag_gate_mad_factor`` robust standard deviations of the averages when the
    recording is noisier than the gates assume. The rejected spans are then widened by the
    same window on both sides.

    Returns the widened mask (N,), the mask before widening and the gates used.
    """
    from scipy.ndimage import minimum_filter1d, uniform_filter1d

    mn = np.linalg.norm(mag, axis=1)
    w = max(1, int(round(params.mag_gate_window_s / dt)))
    with np.errstate(invalid="ignore", divide="ignore"):
        dip = np.degrees(np.arcsin(np.clip(-_rotate_up(q, mag / mn[:, None]), -1, 1)))
    dn = np.nan_to_num(mn - refs["m_ref_uT"])
    dd = np.nan_to_num(dip - refs["dip_ref_deg"])
    sn = uniform_filter1d(dn, w, mode="nearest")
    sd = uniform_filter1d(dd, w, mode="nearest")

    def robust_sigma(x: np.ndarray) -> float:
        x = x[::4]  # every 4th sample: the window means are smooth
        return float(1.4826 * np.median(np.abs(x - np.median(x))))

    gate_n = max(params.mag_norm_gate_mean_uT, params.mag_gate_mad_factor * robust_sigma(sn))
    gate_d = max(params.mag_dip_gate_mean_deg, params.mag_gate_mad_factor * robust_sigma(sd))
    raw = np.isfinite(mn) & (np.abs(sn) <= gate_n) & (np.abs(sd) <= gate_d)
    ok = raw
    if w > 1:
        ok = minimum_filter1d(raw.astype(np.uint8), size=2 * w + 1, mode="nearest").astype(bool)
    return ok, raw, {"mag_norm_gate_mean_uT": gate_n, "mag_dip_gate_mean_deg": gate_d}


def compensate_sensor_fixed_spans(
    t: np.ndarray,
    q: np.ndarray,
    mag: np.ndarray,
    mag_ok: np.ndarray,
    refs: dict,
    params: SmootherParams,
    dt: float,
) -> tuple[np.ndarray, np.ndarray, list[dict]]:
    """Re-admit rejected magnetometer spans explained by a constant offset in device axes.

    A magnet or iron moving with the device (an attached magnet, a phone case) adds a
    constant vector ``b`` in device axes for as long as it is there. Each run of samples that
    fail the disturbance test of :func:`_gate_mask` under ``q`` (before widening; runs closer
    than the test window merged) lasting at least ``mag_span_min_s`` is a span; ``b`` is the
    median of ``m_k - R(q_k)^T m_enu`` over it, with ``m_enu`` the median field in ENU over the
    accepted samples (``mag_ok``). The span is re-admitted with ``m - b`` when the device turned
    enough during it for ``b`` not to absorb heading (``1 - |mean R^T m_enu| / |m_enu|`` at least
    ``mag_span_min_spread``) and the corrected field passes the disturbance test of
    :func:`_gate_mask` on 80 % of the span with a median residual ``|R (m - b) - m_enu|`` at
    most twice that of the accepted samples (or ``mag_norm_gate_mean_uT``): an offset fixed in
    ENU (iron in the room) turns with the device in device axes and fails this test.

    Returns the corrected field (N, 3), the new mask and one record per span.
    """
    spans: list[dict] = []
    good = mag_ok & np.isfinite(mag).all(axis=1)
    if good.sum() < 10:
        return mag, mag_ok, spans
    _, core_ok, _ = _gate_mask(q, mag, refs, params, dt)
    bad = ~core_ok & np.isfinite(mag).all(axis=1)
    w = max(1, int(round(params.mag_gate_window_s / dt)))
    edges = np.flatnonzero(np.diff(np.r_[0, bad.astype(np.int8), 0]))
    runs: list[list[int]] = []
    for start, stop in zip(edges[::2], edges[1::2], strict=True):
        if runs and start - runs[-1][1] < w:
            runs[-1][1] = stop
        else:
            runs.append([start, stop])
    min_len = max(2, int(round(params.mag_span_min_s / dt)))
    runs = [r for r in runs if r[1] - r[0] >= min_len]
    if not runs:
        return mag, mag_ok, spans
    idx = np.flatnonzero(good)[::4]  # the reference field from every 4th accepted sample
    enu_good = np.einsum("nij,nj->ni", _matrices(q[idx]), mag[idx])
    m_enu = np.median(enu_good, axis=0)
    resid_good = float(np.median(np.linalg.norm(enu_good - m_enu, axis=1)))
    out = mag.copy()
    ok_new = mag_ok.copy()
    for start, stop in runs:
        sl = slice(start, stop)
        rot = _matrices(q[sl])  # (n, 3, 3) device -> ENU
        pred = np.einsum("nji,j->ni", rot, m_enu)  # R^T m_enu
        offset = np.median(mag[sl] - pred, axis=0)
        spread = float(1.0 - np.linalg.norm((pred / np.linalg.norm(m_enu)).mean(axis=0)))
        corrected = mag[sl] - offset
        ok_span, raw_span, _ = _gate_mask(q[sl], corrected, refs, params, dt)
        frac = float(np.mean(raw_span))
        resid = float(
            np.median(np.linalg.norm(np.einsum("nij,nj->ni", rot, corrected) - m_enu, axis=1))
        )
        accepted = (
            spread >= params.mag_span_min_spread
            and frac >= 0.8
            and resid <= max(2.0 * resid_good, params.mag_norm_gate_mean_uT)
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


def _matrices(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (N, 3, 3) of quaternions (N, 4)."""
    from sightline.quaternion import to_matrix

    return to_matrix(q)


def _rotate_up(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Up (ENU z) component of ``R(q) v`` for (N, 4) and (N, 3)."""
    w, x, y, z = q.T
    return (
        2 * (x * z - w * y) * v[:, 0]
        + 2 * (y * z + w * x) * v[:, 1]
        + (1 - 2 * (x * x + y * y)) * v[:, 2]
    )


def _one_pass(t, g, a, m, mag_ok, use_gyro, decl, q0, b0, p0, params, refs, use_mag, smooth=True):
    n = len(t)
    q_plus = np.empty((n, 4))
    b_plus = np.empty((n, 3))
    q_minus = np.empty((n, 4))
    pp_plus = np.empty((n, 21))
    pp_minus = np.empty((n, 21))
    flags = np.zeros(n, dtype=np.int8)
    walk = params.gyro_noise_rad_s_sqrt_hz if use_gyro else params.nogyro_attitude_walk_rad_sqrt_s
    forward_kernel(
        t,
        g,
        a,
        m,
        mag_ok,
        use_gyro,
        decl,
        q0,
        b0,
        p0,
        walk**2,
        params.gyro_bias_rw_rad_s2_sqrt_hz**2 if use_gyro else 0.0,
        params.acc_noise_rad_sqrt_s**2,
        params.acc_gate_mps2,
        params.acc_deviation_noise_rad_sqrt_s_per_mps2**2,
        refs["g_ref_mps2"],
        math.radians(params.heading_noise_deg_sqrt_s) ** 2,
        params.mag_norm_gate_uT,
        math.radians(params.mag_dip_gate_deg),
        refs["m_ref_uT"] if use_mag else 0.0,
        math.radians(refs["dip_ref_deg"]) if use_mag else 0.0,
        params.mag_tilt_coupling,
        q_plus,
        b_plus,
        q_minus,
        pp_plus,
        pp_minus,
        _PACK,
        flags,
    )
    if smooth and params.smooth and n > 1:
        q_s = np.empty((n, 4))
        b_s = np.empty((n, 3))
        cov = np.empty((n, 3, 3))
        backward_kernel(
            t, use_gyro, q_plus, b_plus, q_minus, pp_plus, pp_minus, _PACK, q_s, b_s, cov
        )
        return q_s, b_s, cov, flags
    return q_plus, b_plus, pp_plus[:, _PACK[:3, :3]], flags


def run_smoother(
    t_s: np.ndarray,
    gyr: np.ndarray | None,
    acc: np.ndarray,
    mag: np.ndarray | None,
    params: SmootherParams = SmootherParams(),
    declination_deg: float = 0.0,
    bias0_rad_s: np.ndarray | None = None,
) -> SmootherResult:
    """Fuse one recording: forward error-state filter and RTS smoother (one or two passes).

    With ``two_pass`` and a magnetometer, a first pass gives the orientation from which the
    magnetometer delay (``mag_lag: auto``) and the magnetic-disturbance mask (norm and dip
    gates, widened by ``mag_gate_window_s``) are found; the second pass uses them.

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
    params : SmootherParams
    declination_deg : float
        Magnetic declination, degrees east: the output refers to true north.
    bias0_rad_s : ndarray (3,), optional
        Initial gyro bias estimate (rad/s) remaining in ``gyr``.

    Returns
    -------
    SmootherResult
    """
    t = np.ascontiguousarray(t_s, dtype=np.float64)
    a = np.ascontiguousarray(acc, dtype=np.float64)
    n = len(t)
    if n < 2:
        raise ValueError(f"need at least 2 samples to fuse, got {n}")
    use_gyro = gyr is not None and bool(np.isfinite(np.asarray(gyr, float)).any())
    use_mag = mag is not None and bool(np.isfinite(np.asarray(mag, float)).any())
    g = np.ascontiguousarray(gyr if use_gyro else np.zeros_like(a), dtype=np.float64)
    m = np.ascontiguousarray(mag if use_mag else np.full_like(a, np.nan), dtype=np.float64)
    refs = magnetic_references(a, m, params.acc_gate_mps2)
    use_mag = use_mag and math.isfinite(refs["m_ref_uT"])
    decl = math.radians(declination_deg)
    q0 = initial_attitude(t, a, m if use_mag else None, params.init_window_s, decl)
    b0 = np.zeros(3) if bias0_rad_s is None else np.asarray(bias0_rad_s, float)
    p0 = np.zeros((6, 6))
    p0[:3, :3] = np.eye(3) * math.radians(params.sigma_init_attitude_deg) ** 2
    p0[3:, 3:] = np.eye(3) * (params.sigma_init_bias_rad_s**2 if use_gyro else 1e-12)
    mag_ok = np.isfinite(m).all(axis=1) if use_mag else np.zeros(n, dtype=bool)
    lag = 0.0 if params.mag_lag == "auto" else float(params.mag_lag)
    m = shift_stream(t, m, lag) if use_mag else m
    args = (use_gyro, decl, q0, b0, p0, params, refs, use_mag)
    multi = params.two_pass and use_mag and use_gyro
    # the first of several passes only finds the delay and the disturbances: forward is enough
    q, b, cov, flags = _one_pass(t, g, a, m, mag_ok, *args, smooth=not multi)
    passes = 1
    spans: list[dict] = []
    if multi:
        dt = float(np.median(np.diff(t)))
        if params.mag_lag == "auto":
            ok1, _, _ = _gate_mask(q, m, refs, params, dt)
            lag = estimate_mag_lag(t, q, m, mag_ok & ok1, params.mag_max_lag_s)
            m = np.ascontiguousarray(shift_stream(t, m, lag))
        ok2, _, gates = _gate_mask(q, m, refs, params, dt)
        mag_ok = mag_ok & ok2
        refs = {**refs, **gates}
        q, b, cov, flags = _one_pass(t, g, a, m, mag_ok, *args)
        passes = 2
        if params.mag_span_offsets:
            m2, ok3, spans = compensate_sensor_fixed_spans(t, q, m, mag_ok, refs, params, dt)
            if any(sp["accepted"] for sp in spans):
                m, mag_ok = m2, ok3
                q, b, cov, flags = _one_pass(t, g, a, m, mag_ok, *args)
                passes = 3
    info = {
        **{k: v for k, v in refs.items()},
        "mag_lag_s": lag,
        "passes": passes,
        "mag_spans": spans,
        "gyro_used": use_gyro,
        "mag_used": use_mag,
        "acc_used_fraction": float(np.mean(flags & 1 > 0)),
        "mag_used_fraction": float(np.mean(flags & 2 > 0)),
    }
    return SmootherResult(q, cov, b, flags, info)
