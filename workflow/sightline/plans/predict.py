"""The predicted 95 % ellipse of a session recorded at a placement: the session's own error
model, batched over placements.

A placement is one "epoch" of nominal lines of sight (every observer aimed exactly at the
target point) through :func:`sightline.field.estimate.epoch_jacobian` (the intersection
method itself, by central differences), and its ellipse is
:func:`sightline.field.estimate.mean_ellipse`, the function that gives a session's group its
95 % ellipse of the mean. What a session estimates from its epochs, a plan states from its
conditions:

* the bias priors, the same as the session's: ``metrics.uncertainty.gps_bias_sigma_m`` per
  observer (``intersection.surveyed_sigma_m`` for tape-measure positions), the heading prior
  :func:`sightline.field.estimate.heading_prior_deg` (calibrated or not; no disturbance
  known in advance, so not grown);
* the epoch scatter of the mean: each observer's heading noise about the mean
  (``planning.scatter.<holding>``: ``sigma`` and its correlation time ``tau``) averaged
  over the recording of ``T`` s, a heading offset of ``sigma sqrt(2 tau / T)`` per observer
  (never above ``sigma``) through the same Jacobian (:func:`expected_scatter`);
* the number of batch means the session would keep (:func:`expected_batches`), for the
  degrees of freedom and the Hotelling quantile.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import stats

from sightline.field.estimate import (
    bias_covariances,
    epoch_jacobian,
    heading_prior_deg,
    mean_ellipse,
)
from sightline.field.intersect import LineSet, intersection_angle_deg
from sightline.settings.field import EstimateUncertainty
from sightline.settings.planning import Planning

F64 = NDArray[np.float64]


@dataclass(frozen=True)
class Conditions:
    """The expected conditions of a planned session, resolved to the error model's inputs."""

    method: str
    positions: str
    holding: str
    calibrated: bool
    duration_s: float
    scatter_sigma_deg: float
    scatter_correlation_s: float
    position_sigma_m: float
    heading_prior_deg: float
    batches: int
    min_angle_deg: float
    #: the declination's uncertainty at the target (deg), shared by every observer
    declination_sigma_deg: float = 0.0

    @property
    def scatter_of_mean_deg(self) -> float:
        """The heading offset (deg) the averaged noise leaves: ``sigma sqrt(2 tau / T)``,
        at most ``sigma``."""
        f = min(1.0, np.sqrt(2.0 * self.scatter_correlation_s / self.duration_s))
        return float(self.scatter_sigma_deg * f)


def expected_batches(duration_s: float, correlation_s: float, cfg: EstimateUncertainty) -> int:
    """The batch means a session of ``duration_s`` would keep (the rule of
    :func:`sightline.field.estimate.choose_batches` on its expected value): from
    ``max_batches``, halve while the lag-1 correlation of adjacent batch means of an
    exponentially correlated noise (correlation time ``correlation_s``, batches of length
    ``L``: ``rho = (tau/L)(1 - e^{-L/tau})^2 / (2 (1 - (tau/L)(1 - e^{-L/tau})))``) exceeds
    the test's one-sided critical value, never below ``min_batches``."""
    k = int(cfg.max_batches)
    z = float(stats.norm.ppf(1.0 - cfg.batch_test_level))
    tau = float(correlation_s)
    while k > cfg.min_batches:
        x = tau / (duration_s / k)
        g = x * (1.0 - np.exp(-1.0 / x))
        rho = g * (1.0 - np.exp(-1.0 / x)) / (2.0 * (1.0 - g)) if g < 1 else 1.0
        if rho <= z * np.sqrt((k - 2) / ((k - 1) * (k + 1))):
            break
        k = max(k // 2, int(cfg.min_batches))
    return k


def conditions_of(
    conditions: Mapping[str, Any] | None,
    planning: Planning,
    uncertainty: EstimateUncertainty,
    surveyed_sigma_m: float,
    min_angle_deg: float,
    declination_sigma_deg: float = 0.0,
) -> Conditions:
    """The plan's ``conditions`` (defaults: calibrated, ``planning.duration_s``, hand-held,
    2-D, GPS positions) with the config's values for them; ``declination_sigma_deg`` the
    declination's uncertainty at the target (deg)."""
    c = dict(conditions or {})
    holding = c.get("holding", "hand_held")
    scatter = getattr(planning.scatter, holding)
    duration = float(c.get("duration_s", planning.duration_s))
    calibrated = bool(c.get("magnetometer_calibrated", True))
    positions = c.get("positions", "gps")
    return Conditions(
        method=c.get("method", "2d"),
        positions=positions,
        holding=holding,
        calibrated=calibrated,
        duration_s=duration,
        scatter_sigma_deg=scatter.sigma_deg,
        scatter_correlation_s=scatter.correlation_s,
        position_sigma_m=uncertainty.gps_bias_sigma_m if positions == "gps" else surveyed_sigma_m,
        heading_prior_deg=heading_prior_deg(None, uncertainty, calibrated),
        batches=expected_batches(duration, scatter.correlation_s, uncertainty),
        min_angle_deg=min_angle_deg,
        declination_sigma_deg=float(declination_sigma_deg),
    )


def nominal_lines(observers: F64, target: F64, cond: Conditions) -> LineSet:
    """Lines of sight (E epochs, K observers) aimed exactly at the target: ``observers``
    (E, K, 3) ENU m, ``target`` (E, 3) or (3,)."""
    p = np.asarray(observers, float)
    t = np.broadcast_to(np.asarray(target, float), (p.shape[0], 3))
    d = t[:, None, :] - p
    az = np.degrees(np.arctan2(d[..., 0], d[..., 1]))
    el = np.degrees(np.arctan2(d[..., 2], np.hypot(d[..., 0], d[..., 1])))
    if cond.method == "2d":
        el = np.zeros_like(el)
    sig_pos = np.full(p.shape, cond.position_sigma_m)
    sig = np.full(az.shape, cond.scatter_sigma_deg)
    return LineSet(p, az, el, sig_pos, sig, sig)


def expected_scatter(jac: F64, cond: Conditions) -> F64:
    """The scatter part (..., 2, 2) m^2 of the mean expected for the conditions: each
    observer's averaged heading noise (:attr:`Conditions.scatter_of_mean_deg`) through the
    Jacobian (``jac`` (..., 2, 3K))."""
    k = jac.shape[-1] // 3
    _, head = bias_covariances(jac, np.zeros(k), np.full(k, cond.scatter_of_mean_deg))
    return head


def predict(observers: F64, target: F64, cond: Conditions) -> dict[str, Any]:
    """The predicted 95 % ellipse of the mean for every placement.

    Parameters
    ----------
    observers : ndarray (..., K, 3)
        Every observer's ENU position (m) of each placement (fixed and free alike).
    target : ndarray (..., 3) or (3,)
        The target point (ENU m) of each placement.
    cond : Conditions
        :func:`conditions_of`.

    Returns
    -------
    dict
        :func:`sightline.field.estimate.mean_ellipse`'s values (``a_m``, ``b_m``,
        ``azimuth_deg``, ``cov``, ``dof``, ...) of the leading shape, and ``angle_deg``
        (the crossing angle of the best-conditioned pair) and ``min_range_m``. NaN where the
        session would exclude the epochs (lines closer to parallel than
        ``intersection.min_angle_deg``) or the solution is not finite.
    """
    obs = np.asarray(observers, float)
    lead, k = obs.shape[:-2], obs.shape[-2]
    flat = obs.reshape(-1, k, 3)
    tgt = np.broadcast_to(np.asarray(target, float), (*lead, 3)).reshape(-1, 3)
    lines = nominal_lines(flat, tgt, cond)
    jac = epoch_jacobian(lines, cond.method)
    scatter = expected_scatter(jac, cond)
    out = mean_ellipse(
        jac,
        scatter,
        np.full(len(flat), cond.batches),
        np.full(k, cond.position_sigma_m),
        np.full(k, cond.heading_prior_deg),
        cond.declination_sigma_deg,
    )
    angle = intersection_angle_deg(lines.az)
    rng = np.linalg.norm((tgt[:, None, :] - flat)[..., :2], axis=-1).min(axis=1)
    bad = np.abs(np.sin(np.radians(angle))) < np.sin(np.radians(cond.min_angle_deg))
    for key in ("a_m", "b_m", "azimuth_deg"):
        out[key] = np.where(bad, np.nan, out[key]).reshape(lead)
    out["angle_deg"] = angle.reshape(lead)
    out["min_range_m"] = rng.reshape(lead)
    out["cov"] = out["cov"].reshape((*lead, 2, 2))
    out["dof"] = np.asarray(out["dof"]).reshape(lead)
    return out
