"""The estimate of an (unknown) target and the 95 % ellipse of that estimate.

The estimate of a solution group is the mean of its included epoch solutions. Its covariance
sums the errors that do *not* average out over a session:

* the epoch scatter, as the covariance of the mean by batch means: the epochs are split into
  consecutive batches and the sample covariance of the batch means, divided by their number
  ``k``, estimates the covariance of the overall mean while keeping the autocorrelation of hand
  sway, fusion error and GPS wander. Batch means are only independent when a batch is long
  against the correlation time of the series, so ``k`` is chosen from the data
  (:func:`choose_batches`): start with ``max_batches``; while the batch means show a
  significantly positive lag-1 serial correlation (von Neumann / Young's C test, one-sided at
  ``batch_test_level``, on each principal axis of the batch means), merge adjacent batches to
  half as many, never below ``min_batches``;
* each observer's slow GPS offset, a prior of ``gps_bias_sigma_m`` per horizontal axis (the
  offset of a phone's fix from the truth stays for minutes: it is not divided by the number of
  fixes), or ``surveyed_sigma_m`` for tape-measure positions;
* each observer's heading error left after calibration, a prior of ``heading_bias_sigma_deg``
  grown with the magnetic disturbance its fusion saw (:func:`heading_prior_deg`;
  ``heading_bias_uncalibrated_sigma_deg`` without a magnetometer calibration session).

The biases reach the estimate through the Jacobian of the mean solution with respect to a
constant offset of each observer's east / north position and azimuth, by central differences
of the same intersection method over the same epochs (so a walking observer's changing
geometry is included). ``C = S + P`` (east, north) with ``S`` the scatter part and ``P`` the
(known) bias priors.

The 95 % region is small-sample honest. ``S`` is estimated from ``k`` batch means (``k - 1``
degrees of freedom), so for ``P = 0`` the exact region of the mean is Hotelling's:
``T^2 <= 2 (k-1)/(k-2) F_{2,k-2}(0.95)``, not ``chi2_2(0.95)`` (10.0 against 6.0 for
``k = 10``). With both parts the ellipse uses the Hotelling quantile of an effective number of
degrees of freedom of ``C``, by the multivariate Satterthwaite matching of Nel & van der Merwe
(1986, the multivariate Behrens-Fisher problem), with the known priors as a part of infinite
degrees of freedom::

    nu = (tr(C^2) + tr(C)^2) / ((tr(S^2) + tr(S)^2) / (k - 1))
    q  = 2 nu / (nu - 1) F_{2, nu-1}(0.95)        (-> chi2_2(0.95) as nu -> inf)

so it is exact in both limits (``P = 0``: Hotelling with ``nu = k - 1``; ``S = 0``: the
known-covariance ``chi2``). The semi-axes are ``sqrt(q lambda)`` of ``C``, the major axis'
azimuth clockwise from north. (Inflating ``S`` alone by the ratio of the two quantiles is also
exact in both limits, but over-covers in between: 98 % instead of 95 % for ``k = 5`` and
comparable parts in a Monte Carlo of normal batch means, against 94-95 % for this one.)

One function holds this error model, :func:`mean_ellipse`, batched over any leading shape: a
session's group calls it once with the scatter estimated from its epochs and the Jacobian
averaged over them; a plan (:mod:`sightline.plans.predict`) calls it once for every candidate
placement, with the Jacobian of the nominal lines of sight (:func:`epoch_jacobian`, one
"epoch" per placement) and the scatter expected for the stated conditions.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import polars as pl
from numpy.typing import ArrayLike, NDArray
from scipy import stats

from sightline import uncertainty as unc
from sightline.field.intersect import LineSet, group_lines, solve_points
from sightline.field.session import origin_of, target_enu_of, target_of
from sightline.settings.field import EstimateUncertainty

#: Probability of the ellipse of the mean estimate.
ELLIPSE_PROB = 0.95
#: Central-difference steps of the bias Jacobian: position (m) and azimuth (deg).
STEP_M = 0.5
STEP_DEG = 0.05

#: Columns added to each metrics row by :func:`estimate_columns`.
ESTIMATE_COLUMNS = (
    "est_lat_deg",
    "est_lon_deg",
    "est_alt_m",
    "est_cov_ee_m2",
    "est_cov_en_m2",
    "est_cov_nn_m2",
    "ellipse95_a_m",
    "ellipse95_b_m",
    "ellipse95_azimuth_deg",
    "ellipse95_dof",
    "n_eff_epochs",
    "scatter_batches",
    "sigma_scatter_m",
    "sigma_position_bias_m",
    "sigma_heading_bias_m",
)


def batch_means(en_m: NDArray[np.float64], batches: int) -> NDArray[np.float64]:
    """Means (k, 2) of ``batches`` consecutive, near-equal batches of epochs (E, 2)."""
    return np.array([chunk.mean(axis=0) for chunk in np.array_split(en_m, batches)])


def batch_means_cov(en_m: NDArray[np.float64], batches: int) -> NDArray[np.float64]:
    """Covariance (2, 2) m^2 of the mean of correlated epochs (E, 2), by ``batches`` batches.

    The epochs (in time order) are split into ``min(batches, E // 2)`` consecutive batches;
    the sample covariance of the batch means divided by their number estimates the covariance
    of the overall mean. With fewer than 4 epochs it is the white-noise value ``cov / E``
    (NaN for fewer than 2).
    """
    x = np.asarray(en_m, float)
    e = len(x)
    if e < 2:
        return np.full((2, 2), np.nan)
    b = min(int(batches), e // 2)
    if b < 2:
        return np.cov(x.T) / e
    return np.cov(batch_means(x, b).T, ddof=1) / b


def serial_correlation_z(means: NDArray[np.float64]) -> NDArray[np.float64]:
    """Standardized lag-1 serial correlation (2,) of batch means (k, 2) on their principal axes.

    Young's C statistic ``1 - sum(diff^2) / (2 sum((x - mean)^2))`` (one minus half the von
    Neumann ratio) of the batch means projected on each eigenvector of their covariance, over
    its standard deviation under independence ``sqrt((k-2) / ((k-1)(k+1)))``: about standard
    normal for independent batch means, large and positive when they are correlated. An axis
    without spread gives 0. Needs ``k >= 3``.
    """
    m = np.asarray(means, float)
    k = len(m)
    dev = m - m.mean(axis=0)
    _, vec = np.linalg.eigh(np.cov(dev.T))
    z = np.zeros(2)
    for i, axis in enumerate(vec.T):
        y = dev @ axis
        ss = float(y @ y)
        if ss > 0:
            c = 1.0 - float(np.sum(np.diff(y) ** 2)) / (2.0 * ss)
            z[i] = c / np.sqrt((k - 2) / ((k - 1) * (k + 1)))
    return z


def choose_batches(
    en_m: NDArray[np.float64], max_batches: int, min_batches: int, level: float
) -> int:
    """The number of batches of :func:`scatter_of_mean`, from the epochs (E, 2) themselves.

    Start with ``min(max_batches, E // 2)``; while more than ``min_batches`` and the batch
    means' lag-1 serial correlation is significantly positive on either principal axis
    (:func:`serial_correlation_z` above the one-sided normal quantile of ``level``), merge to
    ``max(k // 2, min_batches)`` batches (each batch about twice as long). Under 3 possible
    batches (fewer than 6 epochs) each epoch is its own batch (white noise assumed).
    """
    x = np.asarray(en_m, float)
    k = min(int(max_batches), len(x) // 2)
    if k < 3:
        return len(x)
    z_crit = stats.norm.ppf(1.0 - level)
    while k > min_batches and np.any(serial_correlation_z(batch_means(x, k)) > z_crit):
        k = max(k // 2, int(min_batches))
    return k


def scatter_of_mean(
    en_m: NDArray[np.float64], max_batches: int, min_batches: int, level: float
) -> tuple[NDArray[np.float64], int]:
    """Covariance (2, 2) m^2 of the mean of the epochs (E, 2) from the scatter, and the number
    of batches ``k`` it comes from (``k - 1`` degrees of freedom; :func:`choose_batches`).

    NaN and 0 for fewer than 3 epochs (no 2-D region can be estimated from them).
    """
    x = np.asarray(en_m, float)
    if len(x) < 3:
        return np.full((2, 2), np.nan), 0
    k = choose_batches(x, max_batches, min_batches, level)
    return np.cov(batch_means(x, k).T, ddof=1) / k, k


def effective_dof(
    scatter: NDArray[np.float64], total: NDArray[np.float64], batches: ArrayLike
) -> NDArray[np.float64] | float:
    """Effective degrees of freedom of ``total = scatter + known`` (..., 2, 2) when ``scatter``
    is estimated from ``batches`` (...) batch means and the rest is known (Nel & van der Merwe
    1986): ``(tr(C^2) + tr(C)^2) / ((tr(S^2) + tr(S)^2) / (k - 1))``; ``k - 1`` when the known
    part is zero, infinite when the scatter is. NaN when not finite or ``k < 3``. A float for
    a single (2, 2) pair, else an array of the batch shape."""
    s, c = np.asarray(scatter, float), np.asarray(total, float)
    k = np.broadcast_to(np.asarray(batches, float), s.shape[:-2])

    def tr2(m: NDArray) -> NDArray:  # tr(M^2) + tr(M)^2 of symmetric (..., 2, 2)
        return np.einsum("...ij,...ji->...", m, m) + np.trace(m, axis1=-2, axis2=-1) ** 2

    finite = np.all(np.isfinite(s), axis=(-2, -1)) & np.all(np.isfinite(c), axis=(-2, -1))
    ok = (k >= 3) & finite
    with np.errstate(divide="ignore", invalid="ignore"):
        den = np.where(ok, tr2(np.where(finite[..., None, None], s, 0.0)), 1.0) / np.where(
            ok, k - 1, 1.0
        )
        nu = np.where(den > 0, tr2(np.where(finite[..., None, None], c, 0.0)) / den, np.inf)
    out = np.where(ok, nu, np.nan)
    return float(out) if out.ndim == 0 else out


def region_quantile(dof: ArrayLike, prob: float = ELLIPSE_PROB) -> NDArray[np.float64] | float:
    """Quantile of the 2-D region of a mean whose covariance has ``dof`` degrees of freedom:
    Hotelling's ``2 dof / (dof - 1) F_{2, dof-1}(prob)``, ``chi2_2(prob)`` for infinite
    ``dof``; NaN for ``dof <= 1`` or NaN. Elementwise over an array of ``dof``."""
    d = np.asarray(dof, float)
    ok = d > 1
    finite = ok & np.isfinite(d)
    safe = np.where(finite, d, 2.0)
    q = np.where(finite, 2 * safe / (safe - 1) * stats.f.ppf(prob, 2, safe - 1), np.nan)
    q = np.where(ok & ~np.isfinite(d), stats.chi2.ppf(prob, 2), q)
    return float(q) if q.ndim == 0 else q


def epoch_jacobian(lines: LineSet, method: str) -> NDArray[np.float64]:
    """Jacobian (E, 2, 3K) of each epoch's (east, north) solution with respect to a constant
    offset of each observer's east, north (m) and azimuth (rad), in that order.

    Central differences of :func:`sightline.field.intersect.solve_points` (the intersection
    method itself) with steps ``STEP_M`` and ``STEP_DEG``; NaN where a solution is not finite.
    Vectorised over the epochs: a planned placement is one "epoch" (:mod:`sightline.plans`).
    """
    k = lines.n_lines
    jac = np.zeros((lines.n_epochs, 2, 3 * k))

    def en(p: NDArray, az: NDArray) -> NDArray:
        return solve_points(
            LineSet(p, az, lines.el, lines.sig_pos, lines.sig_az, lines.sig_el), method
        )

    for j in range(k):
        for axis in (0, 1):
            d = np.zeros_like(lines.p)
            d[:, j, axis] = STEP_M
            jac[:, :, 3 * j + axis] = (en(lines.p + d, lines.az) - en(lines.p - d, lines.az)) / (
                2 * STEP_M
            )
        d_az = np.zeros_like(lines.az)
        d_az[:, j] = STEP_DEG
        plus, minus = en(lines.p, lines.az + d_az), en(lines.p, lines.az - d_az)
        jac[:, :, 3 * j + 2] = (plus - minus) / (2 * np.radians(STEP_DEG))
    return jac


def bias_jacobian(lines: LineSet, method: str, included: NDArray[np.bool_]) -> NDArray:
    """Jacobian (2, 3K) of the mean (east, north) of the included epochs (``included`` (E,))
    with respect to a constant offset of each observer's east, north (m) and azimuth (rad):
    the mean of :func:`epoch_jacobian` over those epochs (the mean is linear)."""
    jac = epoch_jacobian(lines, method)[np.asarray(included, bool)]
    finite = np.all(np.isfinite(jac), axis=(1, 2))
    if not finite.any():
        return np.full(jac.shape[1:], np.nan)
    return jac[finite].mean(axis=0)


def bias_covariances(
    jac: NDArray[np.float64],
    position_sigma_m: ArrayLike,
    heading_sigma_deg: ArrayLike,
    common_heading_sigma_deg: ArrayLike = 0.0,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Covariances (..., 2, 2) m^2 of the mean from offsets of the observers' positions and
    headings: independent offsets per observer, plus one heading offset that all observers
    share (the declination's error: every line of sight turns by it alike).

    ``jac`` (..., 2, 3K) from :func:`bias_jacobian` / :func:`epoch_jacobian`;
    ``position_sigma_m`` (..., K) per horizontal axis, ``heading_sigma_deg`` (..., K) (or
    (K,) for every placement); ``common_heading_sigma_deg`` (...) or a scalar. The heading
    part is ``J_h (diag(sigma_k^2) + sigma_c^2 1 1^T) J_h^T``. Returns (position part, heading
    part).
    """
    jac = np.asarray(jac, float)
    k = jac.shape[-1] // 3
    lead = jac.shape[:-2]
    pos_sig = np.broadcast_to(np.asarray(position_sigma_m, float), (*lead, k))
    head_sig = np.broadcast_to(np.asarray(heading_sigma_deg, float), (*lead, k))
    pos_var = np.repeat(pos_sig**2, 2, axis=-1)
    pos_cols = np.array([3 * j + a for j in range(k) for a in (0, 1)])
    jp, jh = jac[..., pos_cols], jac[..., np.arange(k) * 3 + 2]
    head_var = np.radians(head_sig) ** 2
    pos = np.einsum("...ik,...k,...jk->...ij", jp, pos_var, jp)
    head = np.einsum("...ik,...k,...jk->...ij", jh, head_var, jh)
    common = np.broadcast_to(np.radians(np.asarray(common_heading_sigma_deg, float)) ** 2, lead)
    turn = jh.sum(axis=-1)  # (..., 2): the solution's move when every azimuth turns by 1 rad
    head = head + common[..., None, None] * turn[..., :, None] * turn[..., None, :]
    return pos, head


def ellipse95(cov_en: NDArray[np.float64], dof: ArrayLike = float("inf")) -> tuple[Any, Any, Any]:
    """95 % semi-axes (m) and major-axis azimuth (deg clockwise from north, [0, 180)) of
    (..., 2, 2) east-north covariances with ``dof`` (...) degrees of freedom
    (:func:`region_quantile`; infinite: known, ``chi2_2``); NaN where it is not finite.
    Floats for one covariance, arrays of the batch shape otherwise."""
    c = np.asarray(cov_en, float)
    grow = np.asarray(region_quantile(dof), float) / stats.chi2.ppf(ELLIPSE_PROB, 2)
    grow = np.broadcast_to(grow, c.shape[:-2])
    ok = np.all(np.isfinite(c), axis=(-2, -1)) & np.isfinite(grow)
    safe = np.where(ok[..., None, None], c * np.where(ok, grow, 1.0)[..., None, None], np.eye(2))
    a, b, az = unc.error_ellipse(safe, prob=ELLIPSE_PROB)
    out = tuple(np.where(ok, v, np.nan) for v in (a, b, az))
    if c.ndim == 2:
        return tuple(float(v) for v in out)
    return out


def mean_ellipse(
    jac: NDArray[np.float64],
    scatter: NDArray[np.float64],
    batches: ArrayLike,
    position_sigma_m: ArrayLike,
    heading_sigma_deg: ArrayLike,
    common_heading_sigma_deg: ArrayLike = 0.0,
) -> dict[str, Any]:
    """The covariance of the mean estimate and its 95 % ellipse: THE error model of an
    estimate, batched over any leading shape (one session's group, or every placement of a
    plan, :mod:`sightline.plans.predict`).

    Parameters
    ----------
    jac : ndarray (..., 2, 3K)
        Jacobian of the mean (east, north) with respect to each observer's east, north (m)
        and azimuth (rad) offset (:func:`bias_jacobian`, :func:`epoch_jacobian`).
    scatter : ndarray (..., 2, 2)
        The epoch scatter's covariance of the mean, m^2: estimated by batch means
        (:func:`scatter_of_mean`) for a session, expected for a plan.
    batches : array_like (...)
        The number of batch means ``scatter`` comes from (``k - 1`` degrees of freedom).
    position_sigma_m, heading_sigma_deg : array_like (..., K) or (K,)
        The bias priors of each observer (m per horizontal axis, deg).
    common_heading_sigma_deg : array_like (...) or float
        The heading offset all observers share (deg): the declination's uncertainty
        (:func:`sightline.fusion.pointing.declination_sigma_deg`).

    Returns
    -------
    dict
        ``cov`` (..., 2, 2) = ``scatter + position + heading`` and those parts, ``batches``,
        ``dof`` (:func:`effective_dof`), ``a_m``, ``b_m``, ``azimuth_deg`` (the 95 % ellipse,
        :func:`ellipse95`).
    """
    scatter = np.asarray(scatter, float)
    pos, head = bias_covariances(jac, position_sigma_m, heading_sigma_deg, common_heading_sigma_deg)
    cov = scatter + pos + head
    dof = effective_dof(scatter, cov, batches)
    a, b, az = ellipse95(cov, dof)
    return {
        "cov": cov,
        "scatter": scatter,
        "position": pos,
        "heading": head,
        "batches": batches,
        "dof": dof,
        "a_m": a,
        "b_m": b,
        "azimuth_deg": az,
    }


def heading_prior_deg(
    disturbance_deg: float | None, cfg: EstimateUncertainty, calibrated: bool = True
) -> float:
    """The heading-bias prior (deg) of one recording: ``heading_bias_sigma_deg`` grown with
    the magnetic disturbance the fusion saw, ``sqrt(sigma0^2 + (k s)^2)`` with ``s`` the
    heading-error scale of the field's norm and dip against the model
    (:func:`sightline.fusion.disturbance.field_disturbance`) and ``k`` =
    ``heading_bias_per_disturbance``; without a magnetometer calibration
    ``heading_bias_uncalibrated_sigma_deg`` (which already allows for hard iron)."""
    if not calibrated:
        return float(cfg.heading_bias_uncalibrated_sigma_deg)
    s = float("nan") if disturbance_deg is None else float(disturbance_deg)
    grow = cfg.heading_bias_per_disturbance * s if np.isfinite(s) else 0.0
    return float(np.hypot(cfg.heading_bias_sigma_deg, grow))


def heading_sigmas_deg(
    observers: Sequence[str],
    calibration: Mapping[str, Any] | None,
    cfg: EstimateUncertainty,
    disturbance_deg: Mapping[str, float | None] | None = None,
) -> list[float]:
    """The heading-bias prior of each observer (:func:`heading_prior_deg`): calibrated when
    the session names a magnetometer calibration session (session.yaml
    ``calibration.magnetometer``), grown with each observer's magnetic disturbance
    (``disturbance_deg``, from its ``fusion.json``; none: not grown)."""
    calibrated = bool((calibration or {}).get("magnetometer"))
    found = disturbance_deg or {}
    return [heading_prior_deg(found.get(o), cfg, calibrated) for o in observers]


def mean_covariance(
    lines: LineSet,
    method: str,
    included: NDArray[np.bool_],
    en_m: NDArray[np.float64],
    position_sigma_m: Sequence[float],
    heading_sigma_deg: Sequence[float],
    cfg: EstimateUncertainty,
    common_heading_sigma_deg: float = 0.0,
) -> dict[str, Any]:
    """Covariance (2, 2) of the mean estimate and its parts.

    Parameters
    ----------
    lines : LineSet
        The group's lines of sight at its E epochs (the intersection stage's).
    method : str
        The intersection method of the group.
    included : ndarray (E,) bool
        The epochs in the estimate.
    en_m : ndarray (n, 2)
        The included solutions (east, north), m, in time order.
    position_sigma_m, heading_sigma_deg : sequence (K,)
        Bias priors of each observer (m per horizontal axis, deg).
    cfg : EstimateUncertainty
        The batch rule (``max_batches``, ``min_batches``, ``batch_test_level``) of
        :func:`scatter_of_mean`.
    common_heading_sigma_deg : float
        The heading offset all observers share (deg; :func:`mean_ellipse`).

    Returns
    -------
    dict
        :func:`mean_ellipse` of the group (``cov`` (2, 2) m^2, its parts ``scatter``,
        ``position``, ``heading``, ``batches``, ``dof``, the 95 % ellipse ``a_m``, ``b_m``,
        ``azimuth_deg``) and ``n_eff`` (the epochs' covariance trace over the
        scatter-of-the-mean trace).
    """
    scatter, k = scatter_of_mean(en_m, cfg.max_batches, cfg.min_batches, cfg.batch_test_level)
    k_lines = lines.n_lines
    if included.any():
        jac = bias_jacobian(lines, method, included)
    else:
        jac = np.full((2, 3 * k_lines), np.nan)
    parts = mean_ellipse(
        jac, scatter, k, position_sigma_m, heading_sigma_deg, common_heading_sigma_deg
    )
    n = len(en_m)
    raw = np.trace(np.cov(np.asarray(en_m, float).T)) if n >= 2 else np.nan
    tr = np.trace(scatter)
    n_eff = float(np.clip(raw / tr, 1.0, n)) if n >= 2 and tr > 0 else float(n)
    return {**parts, "n_eff": n_eff}


def estimate_columns(
    parts: Mapping[str, Any], mean_geo: Mapping[str, float], is_2d: bool
) -> dict[str, float]:
    """The ``ESTIMATE_COLUMNS`` of a metrics row from :func:`mean_covariance` and the mean
    position (``mean_lat_deg, mean_lon_deg, mean_alt_m``); ``est_alt_m`` NaN for 2-D."""
    cov = np.asarray(parts["cov"], float)
    a, b, az = parts["a_m"], parts["b_m"], parts["azimuth_deg"]

    def rss(c: NDArray) -> float:
        return float(np.sqrt(np.trace(c))) if np.all(np.isfinite(c)) else float("nan")

    return {
        "est_lat_deg": float(mean_geo["mean_lat_deg"]),
        "est_lon_deg": float(mean_geo["mean_lon_deg"]),
        "est_alt_m": float("nan") if is_2d else float(mean_geo["mean_alt_m"]),
        "est_cov_ee_m2": float(cov[0, 0]),
        "est_cov_en_m2": float(cov[0, 1]),
        "est_cov_nn_m2": float(cov[1, 1]),
        "ellipse95_a_m": a,
        "ellipse95_b_m": b,
        "ellipse95_azimuth_deg": az,
        "ellipse95_dof": float(parts["dof"]),
        "n_eff_epochs": float(parts["n_eff"]),
        "scatter_batches": float(parts["batches"]),
        "sigma_scatter_m": rss(parts["scatter"]),
        "sigma_position_bias_m": rss(parts["position"]),
        "sigma_heading_bias_m": rss(parts["heading"]),
    }


def ellipse_scale(error_en_m: Sequence[float], a_m: float, b_m: float, azimuth_deg: float) -> float:
    """The factor by which an ellipse (semi-axes ``a_m``, ``b_m``, major axis at
    ``azimuth_deg``) must be scaled to reach an (east, north) offset from its centre."""
    az = np.radians(azimuth_deg)
    major = np.array([np.sin(az), np.cos(az)])
    minor = np.array([-major[1], major[0]])
    d = np.asarray(error_en_m, float)
    return float(np.hypot(d @ major / a_m, d @ minor / b_m))


def inside_ellipse(error_en_m: Sequence[float], a_m: float, b_m: float, azimuth_deg: float) -> bool:
    """Whether an (east, north) offset from the estimate lies inside its ellipse."""
    return ellipse_scale(error_en_m, a_m, b_m, azimuth_deg) <= 1.0


def group_estimate(
    group: pl.DataFrame,
    pairs: pl.DataFrame,
    poses: Mapping[str, pl.DataFrame],
    sess: Mapping[str, Any],
    cfg: EstimateUncertainty,
    surveyed_sigma_m: float,
    mean_geo: Mapping[str, float],
) -> dict[str, float]:
    """The estimate and its 95 % ellipse (``ESTIMATE_COLUMNS``) of one solution group.

    Parameters
    ----------
    group : polars.DataFrame
        The group's rows of ``intersections.parquet`` (one set, method, positions), in epoch
        order.
    pairs : polars.DataFrame
        ``pairs.parquet`` (the lines of sight are rebuilt from it and the poses).
    poses : mapping observer -> polars.DataFrame
        ``pose.parquet`` of each observer.
    sess : mapping
        ``observers``, ``target``, ``surveyed``, ``calibration`` (``session_info``),
        ``magnetic_disturbance_deg`` ({observer: deg}) and ``declination_sigma_deg`` (the
        declination's uncertainty, deg, shared by every observer), both from ``fusion.json``
        and optional.
    cfg : EstimateUncertainty
        The bias priors and the batch rule (``metrics.uncertainty``).
    surveyed_sigma_m : float
        The position bias of tape-measure positions (``intersection.surveyed_sigma_m``).
    mean_geo : mapping
        ``mean_lat_deg, mean_lon_deg, mean_alt_m`` of the group
        (:func:`sightline.field.metrics.solution_stats`).
    """
    sid, method, positions = (group[c][0] for c in ("set_id", "method", "positions"))
    grp_pairs = pairs.filter(pl.col("set_id") == sid).sort("epoch")
    origin = origin_of(next(iter(poses.values())))
    t_enu = target_enu_of(target_of(sess.get("target")), origin, poses)
    found = group_lines(
        grp_pairs, poses, positions, surveyed_sigma_m, t_enu, sess.get("surveyed") or {}
    )
    included = group.sort("epoch")["included"].to_numpy()
    if found is None or len(included) != found[1].n_epochs:
        nan = float("nan")
        return dict.fromkeys(ESTIMATE_COLUMNS, nan)
    observers, lines = found
    inc = group.sort("epoch").filter(pl.col("included"))
    en = np.column_stack([inc["e_m"].to_numpy(), inc["n_m"].to_numpy()])
    pos_sigma = cfg.gps_bias_sigma_m if positions == "gps" else surveyed_sigma_m
    parts = mean_covariance(
        lines,
        method,
        included,
        en,
        [pos_sigma] * len(observers),
        heading_sigmas_deg(
            observers, sess.get("calibration"), cfg, sess.get("magnetic_disturbance_deg")
        ),
        cfg,
        float(sess.get("declination_sigma_deg") or 0.0),
    )
    return estimate_columns(parts, mean_geo, method == "2d")
