"""Intersection stage of a field test: every paired epoch, every method, with uncertainty.

Methods (``intersection.methods``):

* ``2d``: the report's field method, the closed-form 2-D law-of-sines intersection of two
  horizontal bearings (Eq. 2-1..2-15, ``sightline.intersect.intersect_2d_law_of_sines``); for a
  joint set of three or more observers, the 2-D least-squares point of their bearings (the
  3-D solver with every line horizontal and in one plane). Altitude is not estimated.
* ``ls3d``: the 3-D least-squares closest point of the lines of sight (Eq. 2-16..2-32),
  unweighted;
* ``ls3d_weighted``: the same with each line weighted by the inverse variance of its
  perpendicular error at the target range (``sightline.uncertainty.weighted_ls``).

Each solution carries its first-order covariance (``sightline.uncertainty``), the 1-sigma
horizontal error ellipse, its latitude/longitude/altitude, the intersection angle and flags.
A solution behind an observer, from lines closer to parallel than ``min_angle_deg``, or not
finite is kept in the artifact but excluded from the statistics (``included = false``).

Observer positions (``intersection.positions``): ``gps`` (the poses) or ``surveyed`` (the
tape-measure positions about the target, constant, with ``surveyed_sigma_m``), which
separates the orientation error from the GPS error.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, get_args, get_type_hints

import numpy as np
import polars as pl
from numpy.typing import NDArray

from sightline import intersect as isect
from sightline import uncertainty as unc
from sightline.field.metrics import ONE_SIGMA_2D
from sightline.field.pairing import PAIRS_SCHEMA
from sightline.field.pose import (
    ENU_COLUMNS,
    ENU_SIGMA_COLUMNS,
    GEODETIC_COLUMNS,
    POINTING_COLUMNS,
    POINTING_SIGMA_COLUMNS,
)
from sightline.geodesy import (
    azel_to_enu,
    azimuth_to_theta_deg,
    enu_to_geodetic,
    surveyed_position_enu,
    wrap_deg,
)
from sightline.settings.field import Intersection

#: The ``intersection.methods`` (declared once, in :class:`~sightline.settings.field.Intersection`).
METHODS = get_args(get_args(get_type_hints(Intersection)["methods"])[0])

#: Columns of ``intersections.parquet`` carried over from ``pairs.parquet``.
KEY_FROM_PAIRS = ("set_id", "epoch")
TIMING_FROM_PAIRS = ("n_obs", "t_pair_s", "dt_max_s")
#: The solution's columns: position (ENU and WGS-84), covariance, ellipse, geometry.
SOLUTION_FLOAT_COLUMNS = (
    *ENU_COLUMNS,
    *GEODETIC_COLUMNS,
    "cov_ee_m2",
    "cov_en_m2",
    "cov_nn_m2",
    "cov_eu_m2",
    "cov_nu_m2",
    "cov_uu_m2",
    "ellipse_a_m",
    "ellipse_b_m",
    "ellipse_azimuth_deg",
    "angle_deg",
    "min_range_m",
    "max_miss_m",
)
FLAG_COLUMNS = ("finite", "behind_observer", "near_parallel", "included")

INTERSECTIONS_SCHEMA = {
    **{c: PAIRS_SCHEMA[c] for c in KEY_FROM_PAIRS},
    "method": pl.String,
    "positions": pl.String,
    **{c: PAIRS_SCHEMA[c] for c in TIMING_FROM_PAIRS},
    **dict.fromkeys(SOLUTION_FLOAT_COLUMNS, pl.Float64),
    **dict.fromkeys(FLAG_COLUMNS, pl.Boolean),
    "flag": pl.String,
}

#: Pose columns that make an observer's line of sight.
LINE_COLUMNS = (*ENU_COLUMNS, *ENU_SIGMA_COLUMNS, *POINTING_COLUMNS, *POINTING_SIGMA_COLUMNS)


class LineSet:
    """Lines of sight of one observer set at E epochs (K observers).

    Attributes
    ----------
    p : ndarray (E, K, 3)
        Observer positions, ENU m.
    az, el : ndarray (E, K)
        Pointing azimuth / elevation, deg (true north).
    sig_pos : ndarray (E, K, 3)
        Position standard deviations (e, n, u), m.
    sig_az, sig_el : ndarray (E, K)
        Pointing standard deviations, deg.
    """

    def __init__(self, p, az, el, sig_pos, sig_az, sig_el):
        self.p = np.asarray(p, float)
        self.az = np.asarray(az, float)
        self.el = np.asarray(el, float)
        self.sig_pos = np.asarray(sig_pos, float)
        self.sig_az = np.asarray(sig_az, float)
        self.sig_el = np.asarray(sig_el, float)

    @property
    def n_epochs(self) -> int:
        return self.p.shape[0]

    @property
    def n_lines(self) -> int:
        return self.p.shape[1]


def intersection_angle_deg(az_deg: NDArray[np.float64]) -> NDArray[np.float64]:
    """Intersection angle (deg) of an epoch's horizontal lines of sight, shape (E, K) -> (E,).

    For two lines the angle between their azimuths in [0, 180] (90 in the report's 90-degree
    test). For more, the pairwise angle whose sine is largest (the best-conditioned pair).
    """
    az = np.asarray(az_deg, float)
    k = az.shape[1]
    best = np.full(az.shape[0], np.nan)
    best_sin = np.full(az.shape[0], -1.0)
    for i in range(k):
        for j in range(i + 1, k):
            ang = np.abs(wrap_deg(az[:, i] - az[:, j]))
            s = np.abs(np.sin(np.radians(ang)))
            better = s > best_sin
            best = np.where(better, ang, best)
            best_sin = np.where(better, s, best_sin)
    return best


def _points_2d(lines: LineSet) -> tuple[NDArray, NDArray]:
    """2-D method, positions only: horizontal points (E, 2) and ranges (E, K)."""
    if lines.n_lines == 2:
        p, az = lines.p, lines.az
        sol = isect.intersect_2d_law_of_sines(
            p[:, 0, 0],
            p[:, 0, 1],
            azimuth_to_theta_deg(az[:, 0]),
            p[:, 1, 0],
            p[:, 1, 1],
            azimuth_to_theta_deg(az[:, 1]),
        )
        return np.column_stack([sol.x_m, sol.y_m]), np.column_stack([sol.range_a_m, sol.range_b_m])
    flat_p = lines.p.copy()
    flat_p[..., 2] = 0.0
    sol3 = isect.intersect_ls(flat_p, azel_to_enu(lines.az, np.zeros_like(lines.az)))
    return sol3.point_m[:, :2], sol3.range_m


def _solve_2d(lines: LineSet) -> tuple[NDArray, NDArray, NDArray]:
    """2-D method: positions (E, 3) with NaN up, covariances (E, 3, 3), ranges (E, K)."""
    e = lines.n_epochs
    xy, ranges = _points_2d(lines)
    if lines.n_lines == 2:
        p, az, sp = lines.p, lines.az, lines.sig_pos
        cov2 = unc.intersection_2d_covariance(
            p[:, 0, :2],
            az[:, 0],
            p[:, 1, :2],
            az[:, 1],
            unc.cov_from_sigmas(sp[:, 0, :2]),
            unc.cov_from_sigmas(sp[:, 1, :2]),
            np.radians(lines.sig_az[:, 0]) ** 2,
            np.radians(lines.sig_az[:, 1]) ** 2,
        )
    else:
        flat_p = lines.p.copy()
        flat_p[..., 2] = 0.0
        d = azel_to_enu(lines.az, np.zeros_like(lines.az))
        sig = lines.sig_pos.copy()
        sig[..., 2] = 0.0
        cov3 = unc.ls_covariance_3d(
            flat_p, d, unc.cov_from_sigmas(sig), np.radians(lines.sig_az) ** 2, 0.0
        )
        cov2 = cov3[:, :2, :2]
    pos = np.column_stack([xy, np.full(e, np.nan)])
    cov = np.full((e, 3, 3), np.nan)
    cov[:, :2, :2] = cov2
    return pos, cov, ranges


def _points_ls(lines: LineSet, weighted: bool) -> tuple[Any, NDArray | None]:
    """3-D LS, positions only: the solution (``sightline.intersect`` LS result) and the line
    weights of the weighted method (None unweighted)."""
    d = azel_to_enu(lines.az, lines.el)
    first = isect.intersect_ls(lines.p, d)
    if not weighted:
        return first, None
    # the weights of sightline.uncertainty.weighted_ls, kept for the covariance
    sig_angle = np.radians(np.sqrt(0.5 * (lines.sig_az**2 + lines.sig_el**2)))
    sig_pos = np.sqrt(np.mean(lines.sig_pos**2, axis=-1))
    sol = unc.weighted_ls(lines.p, d, sig_angle, sig_pos)
    rng = np.linalg.norm(first.point_m[:, None, :] - lines.p, axis=-1)
    return sol, unc.line_weights(rng, sig_angle, sig_pos)


def _solve_ls(lines: LineSet, weighted: bool) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """3-D LS: positions (E, 3), covariances (E, 3, 3), ranges (E, K), miss distances (E, K)."""
    sol, weights = _points_ls(lines, weighted)
    cov = unc.ls_covariance_3d(
        lines.p,
        azel_to_enu(lines.az, lines.el),
        unc.cov_from_sigmas(lines.sig_pos),
        np.radians(lines.sig_az) ** 2,
        np.radians(lines.sig_el) ** 2,
        weights=weights,
    )
    return sol.point_m, cov, sol.range_m, sol.distance_m


def solve_points(lines: LineSet, method: str) -> NDArray[np.float64]:
    """The horizontal solutions (E, 2) east / north, m, of one method, without covariances or
    flags: what :func:`solve_lines` finds, at a fraction of its cost (the bias Jacobian of
    :mod:`sightline.field.estimate` differentiates it)."""
    if method not in METHODS:
        raise ValueError(f"intersection.methods: unknown method {method!r}; expected {METHODS}")
    if method == "2d":
        return _points_2d(lines)[0]
    return _points_ls(lines, weighted=method == "ls3d_weighted")[0].point_m[:, :2]


def solve_lines(lines: LineSet, method: str, min_angle_deg: float) -> dict[str, NDArray[Any]]:
    """Solve one observer set's epochs with one method and flag the solutions.

    Returns a mapping of the ``INTERSECTIONS_SCHEMA`` geometry columns (ENU, covariance,
    ellipse, angle, ranges, flags) as arrays of length E.
    """
    if method not in METHODS:
        raise ValueError(f"intersection.methods: unknown method {method!r}; expected {METHODS}")
    e = lines.n_epochs
    if method == "2d":
        pos, cov, ranges = _solve_2d(lines)
        miss = np.zeros((e, lines.n_lines))
    else:
        pos, cov, ranges, miss = _solve_ls(lines, weighted=method == "ls3d_weighted")
    angle = intersection_angle_deg(lines.az)
    near_parallel = np.abs(np.sin(np.radians(angle))) < np.sin(np.radians(min_angle_deg))
    finite = np.all(np.isfinite(pos[:, :2]), axis=1)
    behind = finite & np.any(ranges < 0, axis=1)
    included = finite & ~near_parallel & ~behind
    flag = np.where(
        ~finite,
        "degenerate",
        np.where(near_parallel, "near_parallel", np.where(behind, "behind_observer", "ok")),
    )
    ell = one_sigma_ellipse(cov[:, :2, :2])
    return {
        "e_m": pos[:, 0],
        "n_m": pos[:, 1],
        "u_m": pos[:, 2],
        "cov_ee_m2": cov[:, 0, 0],
        "cov_en_m2": cov[:, 0, 1],
        "cov_nn_m2": cov[:, 1, 1],
        "cov_eu_m2": cov[:, 0, 2],
        "cov_nu_m2": cov[:, 1, 2],
        "cov_uu_m2": cov[:, 2, 2],
        "ellipse_a_m": ell[:, 0],
        "ellipse_b_m": ell[:, 1],
        "ellipse_azimuth_deg": ell[:, 2],
        "angle_deg": angle,
        "min_range_m": np.min(ranges, axis=1),
        "max_miss_m": np.max(miss, axis=1),
        "finite": finite,
        "behind_observer": behind,
        "near_parallel": near_parallel & finite,
        "included": included,
        "flag": flag,
    }


def one_sigma_ellipse(cov_en: NDArray) -> NDArray[np.float64]:
    """1-sigma semi-axes (m) and major-axis azimuth (deg) of (..., 2, 2) EN covariances.

    Returns (..., 3); NaN where the covariance is not finite.
    """
    c = np.asarray(cov_en, float)
    ok = np.all(np.isfinite(c), axis=(-2, -1))
    safe = np.where(ok[..., None, None], c, np.eye(2))
    a, b, az = unc.error_ellipse(safe, prob=ONE_SIGMA_2D)
    out = np.stack([a, b, az], axis=-1)
    return np.where(ok[..., None], out, np.nan)


def surveyed_positions(
    target_enu: NDArray[np.float64],
    surveyed: Mapping[str, Mapping[str, float]],
    observers: Sequence[str],
    mean_gps_u: Mapping[str, float],
) -> NDArray[np.float64] | None:
    """Tape-measure observer positions (K, 3) in ENU, or None when any observer lacks them.

    Horizontal: the target plus ``surveyed_position_enu(distance_m, bearing_deg)``. Up: the
    target's up plus ``height_m`` when given, else the observer's mean GPS up.
    """
    out = []
    for o in observers:
        s = surveyed.get(o)
        if not s:
            return None
        en = target_enu[:2] + surveyed_position_enu(s["distance_m"], s["bearing_deg"])
        u = target_enu[2] + s["height_m"] if s.get("height_m") is not None else mean_gps_u[o]
        out.append([en[0], en[1], u])
    return np.asarray(out, float)


def _set_lines(
    grp: pl.DataFrame, poses: Mapping[str, pl.DataFrame]
) -> tuple[list[str], dict[str, NDArray[np.float64]]]:
    """The observers of one set's paired epochs and their ``LINE_COLUMNS``, each (E, K)."""
    observers = grp["observers"][0].to_list()
    rows = np.asarray(grp["pose_row"].to_list(), dtype=np.int64)
    cols = {
        c: np.column_stack([poses[o][c].to_numpy()[rows[:, k]] for k, o in enumerate(observers)])
        for c in LINE_COLUMNS
    }
    return observers, cols


def _observer_positions(
    positions: str,
    cols: Mapping[str, NDArray[np.float64]],
    observers: Sequence[str],
    poses: Mapping[str, pl.DataFrame],
    surveyed_sigma_m: float,
    target_enu: NDArray[np.float64] | None,
    surveyed: Mapping[str, Mapping[str, float]],
) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """Observer positions (E, K, 3) and their sigmas (E, K, 3), m, from one position source.

    ``gps``: the poses'; ``surveyed``: the tape-measure positions with ``surveyed_sigma_m``, or
    None without a target or a surveyed position for every observer.
    """
    p_gps = np.stack([cols[c] for c in ENU_COLUMNS], axis=-1)
    if positions == "gps":
        return p_gps, np.stack([cols[c] for c in ENU_SIGMA_COLUMNS], axis=-1)
    if target_enu is None:
        return None
    mean_u = {o: float(poses[o]["u_m"].mean()) for o in observers}
    sp = surveyed_positions(target_enu, surveyed, observers, mean_u)
    if sp is None:
        return None
    p = np.broadcast_to(sp, p_gps.shape).copy()
    return p, np.full(p.shape, float(surveyed_sigma_m))


def group_lines(
    grp: pl.DataFrame,
    poses: Mapping[str, pl.DataFrame],
    positions: str,
    surveyed_sigma_m: float,
    target_enu: NDArray[np.float64] | None = None,
    surveyed: Mapping[str, Mapping[str, float]] | None = None,
) -> tuple[list[str], LineSet] | None:
    """The observers and lines of sight of one set's paired epochs from one position source.

    ``grp`` holds the set's rows of ``pairs.parquet`` in epoch order; None when the surveyed
    positions cannot be formed (no target, or an observer without ``surveyed``).
    """
    observers, cols = _set_lines(grp, poses)
    where = _observer_positions(
        positions, cols, observers, poses, surveyed_sigma_m, target_enu, surveyed or {}
    )
    if where is None:
        return None
    p, sig_p = where
    lines = LineSet(
        p,
        cols["azimuth_deg"],
        cols["elevation_deg"],
        sig_p,
        cols["sigma_azimuth_deg"],
        cols["sigma_elevation_deg"],
    )
    return observers, lines


def _solution_frame(
    grp: pl.DataFrame,
    method: str,
    positions: str,
    sol: Mapping[str, NDArray[Any]],
    p: NDArray[np.float64],
    origin: tuple[float, float, float],
) -> pl.DataFrame:
    """Rows of ``intersections.parquet`` for one set, method and position source.

    The 2-D method's horizontal solutions are converted to WGS-84 at the observers' mean up
    (``p`` (E, K, 3) m); their altitude stays NaN.
    """
    enu = np.column_stack([sol["e_m"], sol["n_m"], np.nan_to_num(sol["u_m"])])
    if method == "2d":  # horizontal solution: convert at the observers' mean up
        enu[:, 2] = p[:, :, 2].mean(axis=1)
    geo = enu_to_geodetic(np.nan_to_num(enu), *origin).reshape(-1, 3)
    bad = ~np.all(np.isfinite(enu[:, :2]), axis=1)
    geo[bad] = np.nan
    n = grp.height
    frame = {
        "set_id": grp["set_id"].to_list(),
        "epoch": grp["epoch"].to_numpy(),
        "method": [method] * n,
        "positions": [positions] * n,
        **{c: grp[c].to_numpy() for c in TIMING_FROM_PAIRS},
        **{k: sol[k] for k in ENU_COLUMNS},
        "lat_deg": geo[:, 0],
        "lon_deg": geo[:, 1],
        "alt_m": np.where(np.isfinite(sol["u_m"]), geo[:, 2], np.nan),
        **{k: v for k, v in sol.items() if k not in ENU_COLUMNS},
    }
    return pl.DataFrame(frame, schema=INTERSECTIONS_SCHEMA, strict=False)


def _group_counts(sol: Mapping[str, NDArray[Any]]) -> dict[str, int]:
    """Solutions of one group and how many are included, behind, near parallel, degenerate."""
    return {
        "solutions": len(sol["included"]),
        "included": int(sol["included"].sum()),
        "behind_observer": int(sol["behind_observer"].sum()),
        "near_parallel": int(sol["near_parallel"].sum()),
        "degenerate": int((~sol["finite"]).sum()),
    }


def intersect_session(
    pairs: pl.DataFrame,
    poses: Mapping[str, pl.DataFrame],
    origin: tuple[float, float, float],
    cfg: Intersection,
    target_enu: NDArray[np.float64] | None = None,
    surveyed: Mapping[str, Mapping[str, float]] | None = None,
) -> tuple[pl.DataFrame, dict[str, Any]]:
    """All intersections of a session.

    Parameters
    ----------
    pairs : polars.DataFrame
        ``pairs.parquet`` (``sightline.field.pairing.PAIRS_SCHEMA``).
    poses : mapping observer -> polars.DataFrame
        ``pose.parquet`` of each observer (row order as referenced by ``pose_row``).
    origin : (lat_deg, lon_deg, alt_m)
        ENU origin shared by the poses.
    cfg : sightline.settings.field.Intersection
        The ``intersection`` config section (``methods``, ``positions``, ``min_angle_deg``,
        ``surveyed_sigma_m``).
    target_enu : ndarray (3,), optional
        The target in the session ENU frame (needed for surveyed positions).
    surveyed : mapping observer -> {distance_m, bearing_deg[, height_m]}, optional

    Returns
    -------
    intersections : polars.DataFrame
        ``INTERSECTIONS_SCHEMA``, sorted by set, method, positions, epoch.
    counts : dict
        Per group ``set/method/positions``: solutions, included, behind observer, near
        parallel, degenerate; and groups that could not be formed, with the reason.
    """
    frames: list[pl.DataFrame] = []
    counts: dict[str, Any] = {"groups": {}, "skipped": {}}
    surveyed = surveyed or {}
    for sid in sorted(pairs["set_id"].unique().to_list()) if pairs.height else []:
        grp = pairs.filter(pl.col("set_id") == sid).sort("epoch")
        for positions in cfg.positions:
            found = group_lines(grp, poses, positions, cfg.surveyed_sigma_m, target_enu, surveyed)
            if found is None:
                counts["skipped"][f"{sid}/*/surveyed"] = (
                    "no target or no surveyed position for every observer of the set"
                )
                continue
            lines = found[1]
            for method in cfg.methods:
                sol = solve_lines(lines, method, cfg.min_angle_deg)
                frames.append(_solution_frame(grp, method, positions, sol, lines.p, origin))
                counts["groups"][f"{sid}/{method}/{positions}"] = _group_counts(sol)
    out = pl.concat(frames) if frames else pl.DataFrame(schema=INTERSECTIONS_SCHEMA)
    return out.sort(["set_id", "method", "positions", "epoch"]), counts
