"""Hard- and soft-iron calibration of the magnetometer from a sweep (report Section 4.1).

:func:`fit_ellipsoid` / :func:`magnetometer_calibration`: the ellipsoid's centre, radii and
eigenvectors give the offset and the 3 x 3 correction ``m_cal = W (m - c)`` (report
Figures 4-1..4-8); :func:`apply_mag_calibration` applies it; :func:`sweep_calibration` is the
``calibrate_magnetometer`` stage on one sweep.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sightline.calibration import CalibrationError
from sightline.calibration.filters import fill_nan_last_valid
from sightline.settings.calibration import MagnetometerFit

F64 = NDArray[np.float64]


@dataclass(frozen=True)
class EllipsoidFit:
    """Ellipsoid ``(m - c)^T A (m - c) = 1`` fitted to a magnetometer point cloud."""

    center: F64  # (3,) hard-iron offset, uT
    radii: F64  # (3,) semi-axes, uT, in the order of the eigenvector columns
    evecs: F64  # (3, 3) unit semi-axis directions (columns)
    rms_residual: float  # RMS of |W (m - c)| - r_ref over the points, uT


def fit_ellipsoid(points: F64) -> EllipsoidFit:
    """Least-squares ellipsoid through a point cloud (N, 3): centre, radii, eigenvectors.

    Algebraic fit of ``A x^2 + B y^2 + C z^2 + 2D xy + 2E xz + 2F yz + 2G x + 2H y + 2I z = 1``
    (the form of the widely used MATLAB ``ellipsoid_fit`` with its centre, radii and eigenvectors,
    as the report's "spherical fit"), then the centre from the linear terms and the radii and
    axes from the eigen-decomposition of the translated quadric.

    Raises
    ------
    CalibrationError
        Fewer than 9 points, or a fit that is not an ellipsoid (the sweep did not turn the
        device through enough directions).
    """
    p = np.asarray(points, dtype=np.float64)
    p = p[np.isfinite(p).all(axis=1)]
    if len(p) < 9:
        raise CalibrationError(f"ellipsoid fit: {len(p)} valid samples, need at least 9")
    shift = p.mean(axis=0)  # conditioning: fit about the mean
    x, y, z = (p - shift).T
    design = np.stack(
        [x * x, y * y, z * z, 2 * x * y, 2 * x * z, 2 * y * z, 2 * x, 2 * y, 2 * z], 1
    )
    scale = np.max(np.abs(design), axis=0)
    scale[scale == 0] = 1.0
    sol, *_ = np.linalg.lstsq(design / scale, np.ones(len(p)), rcond=None)
    v = sol / scale
    a3 = np.array([[v[0], v[3], v[4]], [v[3], v[1], v[5]], [v[4], v[5], v[2]]])
    try:
        c = np.linalg.solve(a3, -v[6:9])
    except np.linalg.LinAlgError as exc:
        raise CalibrationError("ellipsoid fit: singular quadric (degenerate sweep)") from exc
    k = 1.0 + c @ a3 @ c  # (m-c)^T A3 (m-c) = 1 + c^T A3 c
    if not k > 0:
        raise CalibrationError("ellipsoid fit: the fitted quadric is not an ellipsoid")
    evals, evecs = np.linalg.eigh(a3 / k)
    if not np.all(evals > 0):
        raise CalibrationError(
            "ellipsoid fit: the fitted quadric is not an ellipsoid (eigenvalues "
            f"{np.round(evals, 6).tolist()}); the sweep must turn the phone through all directions"
        )
    radii = 1.0 / np.sqrt(evals)
    center = c + shift
    w = evecs @ np.diag(np.cbrt(np.prod(radii)) / radii) @ evecs.T
    res = np.linalg.norm((p - center) @ w.T, axis=1) - np.cbrt(np.prod(radii))
    return EllipsoidFit(center, radii, evecs, float(np.sqrt(np.mean(res**2))))


def magnetometer_calibration(
    mag_uT: F64, reference: str, min_radius_ratio: float
) -> dict[str, Any]:
    """Hard- and soft-iron calibration of a magnetometer sweep (report Section 4.1).

    ``m_cal = W (m - offset)`` with ``offset`` the ellipsoid centre (Eq. 4-1) and
    ``W = V diag(r_ref / r) V^T`` (the scaling matrix from the radii times the transformation
    from the eigenvectors, applied in the eigenvector frame and rotated back so that the axes
    are not permuted). ``r_ref`` is the geometric mean radius (``reference: mean_radius``;
    the field strength is preserved) or 1 (``unit``). A fit whose smallest / largest radius
    is below ``min_radius_ratio`` (the sweep's coverage) is refused. Both come from the
    ``calibration.magnetometer`` section (:class:`~sightline.settings.calibration.MagnetometerFit`).

    Returns a JSON-ready mapping: offset, matrix, centre, radii, eigenvectors, residuals and
    the before / offset-only / fully-calibrated per-axis mean and range (Figs 4-2, 4-6, 4-8).
    """
    m = np.asarray(mag_uT, dtype=np.float64)
    m = m[np.isfinite(m).all(axis=1)]
    fit = fit_ellipsoid(m)
    if fit.radii.min() / fit.radii.max() < min_radius_ratio:
        raise CalibrationError(
            f"magnetometer sweep: radii {np.round(fit.radii, 2).tolist()} uT differ by more than "
            f"the factor 1/{min_radius_ratio:g} allowed (calibration.magnetometer.min_radius_ratio)"
            "; the sweep does not cover enough directions"
        )
    r_ref = float(np.cbrt(np.prod(fit.radii))) if reference == "mean_radius" else 1.0
    w = fit.evecs @ np.diag(r_ref / fit.radii) @ fit.evecs.T
    offset_only = m - fit.center
    full = offset_only @ w.T
    return {
        "offset_uT": fit.center.tolist(),
        "matrix": w.tolist(),
        "center_uT": fit.center.tolist(),
        "radii_uT": fit.radii.tolist(),
        "eigenvectors": fit.evecs.tolist(),
        "reference_radius_uT": r_ref,
        "rms_residual_uT": fit.rms_residual,
        "n_samples": int(len(m)),
        "stages": {
            "uncalibrated": axis_stats(m),
            "offset_removed": axis_stats(offset_only),
            "fully_calibrated": axis_stats(full),
        },
    }


def axis_stats(m: F64) -> dict[str, list[float] | float]:
    """Per-axis mean and range (max - min) in uT, and the mean and std of ``|m|``."""
    n = np.linalg.norm(m, axis=1)
    return {
        "mean_uT": np.mean(m, axis=0).tolist(),
        "range_uT": np.ptp(m, axis=0).tolist(),
        "norm_mean_uT": float(np.mean(n)),
        "norm_std_uT": float(np.std(n)),
    }


def apply_mag_calibration(mag_uT: F64, offset_uT: F64, matrix: F64) -> F64:
    """``W (m - offset)`` for every row of ``mag_uT`` (N, 3)."""
    return (np.asarray(mag_uT, float) - np.asarray(offset_uT, float)) @ np.asarray(matrix, float).T


def sweep_calibration(mag_uT: F64, cfg: MagnetometerFit, source: str) -> tuple[F64, dict[str, Any]]:
    """The ``calibrate_magnetometer`` stage on a sweep's validated magnetometer (N, 3), uT.

    NaN readings are filled with the last valid value first.

    Parameters
    ----------
    cfg : MagnetometerFit
        The ``calibration.magnetometer`` config section (``min_samples``, ``reference``,
        ``min_radius_ratio``).
    source : str
        The stream's file, named in the error.

    Returns
    -------
    filled, result
        The NaN-filled readings (N, 3) and :func:`magnetometer_calibration`'s result with
        ``nan_filled`` (values replaced).

    Raises
    ------
    CalibrationError
        Fewer than ``min_samples`` samples, or a fit that fails.
    """
    m, n_filled = fill_nan_last_valid(mag_uT)
    if len(m) < cfg.min_samples:
        raise CalibrationError(
            f"{source}: {len(m)} magnetometer samples, calibration.magnetometer.min_samples "
            f"is {cfg.min_samples}"
        )
    result = magnetometer_calibration(m, cfg.reference, cfg.min_radius_ratio)
    return m, {"nan_filled": n_filled, **result}
