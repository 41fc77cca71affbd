"""How magnetically disturbed a recording is, judged against the World Magnetic Model.

A field ``B`` plus a disturbance ``d`` turns the heading by about ``d_E / B_h`` (the part of
``d`` across the horizontal field, over the horizontal field), while it changes the norm by
``dF = d_N cos I + d_D sin I`` and the dip by ``dI = (d_D cos I - d_N sin I) / F``. The norm
and the dip see the two other components of ``d``; for a disturbance of no preferred
direction the three are alike, so the heading error it causes is about

    s = sqrt((dF / F)^2 + dI^2) / (sqrt(2) cos I)        (rad)

(:func:`disturbance_deg`). :func:`field_disturbance` measures ``dF`` and ``dI`` of a fused
recording: the norm of the calibrated field and its dip under the fused orientation (any
method), averaged over ``WINDOW_S`` (noise averages out, a disturbance does not), against the
model's intensity ``F`` and inclination ``I`` at the site and date, RMS over the recording.
A recording near iron shows it; the heading prior of the 95 % ellipse grows with ``s``
(:func:`sightline.field.estimate.heading_prior_deg`, fitted on the smartphone benchmark).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

F64 = NDArray[np.float64]

#: Averaging window (s) of the norm and dip deviations.
WINDOW_S = 1.0


def disturbance_deg(
    norm_dev_uT: float, dip_dev_deg: float, intensity_uT: float, inclination_deg: float
) -> float:
    """The heading-error scale ``s`` (deg) of RMS norm and dip deviations from the model."""
    rel = math.hypot(norm_dev_uT / intensity_uT, math.radians(dip_dev_deg))
    return math.degrees(rel / (math.sqrt(2.0) * math.cos(math.radians(inclination_deg))))


def field_disturbance(
    t_s: F64,
    q: F64,
    mag: F64,
    intensity_uT: float,
    inclination_deg: float,
) -> dict[str, Any]:
    """``dF``, ``dI`` and ``s`` of a fused recording against the model (see the module).

    Parameters
    ----------
    t_s : ndarray (N,)
        Sample times, s.
    q : ndarray (N, 4)
        The fused device -> ENU orientation.
    mag : ndarray (N, 3)
        The calibrated field, uT (device axes).
    intensity_uT, inclination_deg : float
        The model's total intensity and inclination (positive down) there.

    Returns
    -------
    dict
        ``norm_dev_rms_uT``, ``dip_dev_rms_deg``, ``disturbance_deg`` (NaN when nothing is
        finite), ``model_intensity_uT``, ``model_inclination_deg``, ``window_s``.
    """
    from scipy.ndimage import uniform_filter1d

    from sightline.quaternion import rotate

    mag = np.asarray(mag, float)
    norm = np.linalg.norm(mag, axis=1)
    up = rotate(np.asarray(q, float), mag)[:, 2]
    with np.errstate(invalid="ignore", divide="ignore"):
        dip = np.degrees(np.arcsin(np.clip(-up / norm, -1.0, 1.0)))
    ok = np.isfinite(norm) & (norm > 0) & np.isfinite(dip)
    out: dict[str, Any] = {
        "model_intensity_uT": float(intensity_uT),
        "model_inclination_deg": float(inclination_deg),
        "window_s": WINDOW_S,
    }
    if ok.sum() < 2:
        return out | dict.fromkeys(
            ("norm_dev_rms_uT", "dip_dev_rms_deg", "disturbance_deg"), float("nan")
        )
    t = np.asarray(t_s, float)[ok]
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    w = max(1, int(round(WINDOW_S / dt)))
    dn = uniform_filter1d(norm[ok] - intensity_uT, w, mode="nearest")
    dd = uniform_filter1d(dip[ok] - inclination_deg, w, mode="nearest")
    n_rms = float(np.sqrt(np.mean(dn**2)))
    d_rms = float(np.sqrt(np.mean(dd**2)))
    return out | {
        "norm_dev_rms_uT": n_rms,
        "dip_dev_rms_deg": d_rms,
        "disturbance_deg": disturbance_deg(n_rms, d_rms, intensity_uT, inclination_deg),
    }
