"""Pairing stage: which epochs of the observers describe the same moment.

``pairing: elapsed`` aligns logs by the time since each log's start (observers recorded one
after the other with one phone, as in the report's field tests); ``pairing: clock`` aligns them
on a shared clock (simultaneous recordings). Either way a log's ``clock_offset_s`` is added to
its times, and ``window_s`` restricts every log to a span of seconds from its start.

With N >= 2 observers every pair is formed and, for N >= 3, one joint set of all N. For each
set the epochs of its first observer (the reference) inside the window are matched to the
nearest epoch of each other observer; a match farther than ``tolerance_s`` leaves the epoch
unpaired, and the reason is counted.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from itertools import combinations
from typing import Any

import numpy as np
import polars as pl
from numpy.typing import NDArray

from sightline.settings.field import Pairing

PAIRING_MODES = ("elapsed", "clock")

PAIRS_SCHEMA = {
    "set_id": pl.String,
    "epoch": pl.Int64,
    "n_obs": pl.Int64,
    "t_pair_s": pl.Float64,
    "dt_max_s": pl.Float64,
    "observers": pl.List(pl.String),
    "pose_row": pl.List(pl.Int64),
    "t_obs_s": pl.List(pl.Float64),
}


def observer_sets(observers: Sequence[str]) -> list[tuple[str, ...]]:
    """Every pair of observers, then the joint set of all when there are three or more.

    Observers keep the given order inside each set; the first of a set is its reference.
    """
    obs = list(observers)
    sets = [tuple(p) for p in combinations(obs, 2)]
    if len(obs) >= 3:
        sets.append(tuple(obs))
    return sets


def set_id(observers: Sequence[str]) -> str:
    """Identifier of an observer set, e.g. ``"A+B"``."""
    return "+".join(observers)


def _nearest(sorted_t: NDArray, t: NDArray) -> tuple[NDArray, NDArray]:
    """Index into ``sorted_t`` of the nearest element to each ``t`` and the absolute gap."""
    if len(sorted_t) == 0:
        return np.zeros(len(t), dtype=np.int64), np.full(len(t), np.inf)
    j = np.clip(np.searchsorted(sorted_t, t), 1, max(len(sorted_t) - 1, 1))
    if len(sorted_t) == 1:
        return np.zeros(len(t), dtype=np.int64), np.abs(t - sorted_t[0])
    left, right = sorted_t[j - 1], sorted_t[j]
    use_left = np.abs(t - left) <= np.abs(right - t)
    idx = np.where(use_left, j - 1, j)
    return idx.astype(np.int64), np.abs(sorted_t[idx] - t)


def _time_lines(
    t_s: Mapping[str, NDArray[np.float64]],
    shift_s: Mapping[str, float],
    window_s: Sequence[float] | None,
) -> tuple[dict[str, NDArray[np.bool_]], dict[str, NDArray[np.float64]], dict[str, Any]]:
    """Each observer's epochs in the window, its times on the pairing line, and their counts.

    Returns
    -------
    in_window : mapping observer -> ndarray of bool, shape (M_o,)
        Finite epochs inside ``window_s`` (every finite epoch without a window).
    line : mapping observer -> ndarray, shape (M_o,)
        Pose times plus the observer's shift, s.
    counts : mapping observer -> dict
        ``epochs``, ``in_window``, ``outside_window`` and ``shift_s`` (the pairing report).
    """
    in_win: dict[str, NDArray[np.bool_]] = {}
    line: dict[str, NDArray[np.float64]] = {}
    counts: dict[str, Any] = {}
    for o in t_s:
        t = np.asarray(t_s[o], dtype=float)
        mask = np.isfinite(t)
        if window_s is not None:
            mask &= (t >= window_s[0]) & (t <= window_s[1])
        in_win[o] = mask
        line[o] = t + float(shift_s.get(o, 0.0))
        counts[o] = {
            "epochs": int(len(t)),
            "in_window": int(mask.sum()),
            "outside_window": int(len(t) - mask.sum()),
            "shift_s": float(shift_s.get(o, 0.0)),
        }
    return in_win, line, counts


def _match_set(
    obs_set: Sequence[str],
    in_win: Mapping[str, NDArray[np.bool_]],
    line: Mapping[str, NDArray[np.float64]],
    tolerance_s: float,
) -> tuple[NDArray[np.float64], NDArray[np.bool_], dict[str, NDArray], NDArray, dict[str, int]]:
    """Match the reference's epochs (the set's first observer) to every other observer's.

    Returns
    -------
    t_ref : ndarray (R,)
        The reference's epochs in the window, on the pairing line, s.
    ok : ndarray of bool (R,)
        Epochs with a match within ``tolerance_s`` for every other observer.
    matched : mapping observer -> ndarray of int (R,)
        Pose row of each observer's match (the reference's own rows for the reference).
    dt_max : ndarray (R,)
        Largest gap of the accepted matches, s.
    reasons : mapping str -> int
        Epochs not paired, by the first observer without a match.
    """
    ref, others = obs_set[0], obs_set[1:]
    ref_rows = np.flatnonzero(in_win[ref])
    t_ref = line[ref][ref_rows]
    ok = np.ones(len(ref_rows), dtype=bool)
    matched = {ref: ref_rows}
    dt_max = np.zeros(len(ref_rows))
    reasons: dict[str, int] = {}
    for o in others:
        cand = np.flatnonzero(in_win[o])
        order = np.argsort(line[o][cand], kind="stable")
        cand = cand[order]
        idx, gap = _nearest(line[o][cand], t_ref)
        hit = gap <= tolerance_s
        reasons[f"no epoch of {o} within {tolerance_s:g} s"] = int((ok & ~hit).sum())
        ok &= hit
        matched[o] = cand[idx] if len(cand) else np.zeros(len(ref_rows), dtype=np.int64)
        dt_max = np.maximum(dt_max, np.where(hit, gap, 0.0))
    return t_ref, ok, matched, dt_max, reasons


def pair_epochs(
    t_s: Mapping[str, NDArray[np.float64]],
    shift_s: Mapping[str, float],
    tolerance_s: float,
    window_s: Sequence[float] | None = None,
) -> tuple[pl.DataFrame, dict[str, Any]]:
    """Pair the observers' pose epochs.

    Parameters
    ----------
    t_s : mapping observer -> ndarray, shape (M_o,)
        Each observer's pose times, s from its log's start (row order of its pose file).
    shift_s : mapping observer -> float
        Added to the observer's times to put them on the pairing time line (elapsed: the
        ``clock_offset_s``; clock: the log start on the shared clock plus ``clock_offset_s``).
    tolerance_s : float
        Largest accepted gap between matched epochs, s.
    window_s : (start, end), optional
        Only epochs with ``start <= t_s <= end`` (each log's own time) take part.

    Returns
    -------
    pairs : polars.DataFrame
        One row per paired epoch and observer set (``PAIRS_SCHEMA``), sorted by set, epoch.
    report : dict
        Per observer: epochs, epochs in the window; per set: reference epochs, paired, and the
        reasons the others were not paired.
    """
    in_win, line, counts = _time_lines(t_s, shift_s, window_s)
    report: dict[str, Any] = {"tolerance_s": tolerance_s, "window_s": window_s}
    report |= {"observers": counts, "sets": {}}
    rows: list[pl.DataFrame] = []
    for obs_set in observer_sets(list(t_s)):
        t_ref, ok, matched, dt_max, reasons = _match_set(obs_set, in_win, line, tolerance_s)
        n_pair = int(ok.sum())
        sid = set_id(obs_set)
        report["sets"][sid] = {
            "observers": list(obs_set),
            "reference": obs_set[0],
            "reference_epochs_in_window": int(len(t_ref)),
            "paired": n_pair,
            "not_paired": {k: v for k, v in reasons.items() if v},
        }
        if n_pair == 0:
            continue
        pose_rows = np.column_stack([matched[o][ok] for o in obs_set])
        t_obs = np.column_stack([np.asarray(t_s[o], float)[matched[o][ok]] for o in obs_set])
        rows.append(
            pl.DataFrame(
                {
                    "set_id": [sid] * n_pair,
                    "epoch": np.arange(n_pair, dtype=np.int64),
                    "n_obs": np.full(n_pair, len(obs_set), dtype=np.int64),
                    "t_pair_s": t_ref[ok],
                    "dt_max_s": dt_max[ok],
                    "observers": [list(obs_set)] * n_pair,
                    "pose_row": pose_rows.tolist(),
                    "t_obs_s": t_obs.tolist(),
                },
                schema=PAIRS_SCHEMA,
            )
        )
    pairs = pl.concat(rows) if rows else pl.DataFrame(schema=PAIRS_SCHEMA)
    return pairs, report


def tolerance_s(cfg: Pairing, session_tolerance_s: float | None) -> float:
    """The pairing tolerance of a session, s: session.yaml's ``pairing_tolerance_s`` when
    given, else the config's ``pairing.tolerance_s``.

    Parameters
    ----------
    cfg : sightline.settings.field.Pairing
        The ``pairing`` config section.
    session_tolerance_s : float or None
        session.yaml's ``pairing_tolerance_s``, s (None when the session does not set it).

    Returns
    -------
    float
        The value as given (an integer in the YAML stays one: it is recorded as is).
    """
    return session_tolerance_s if session_tolerance_s is not None else cfg.tolerance_s


def clock_shift_s(
    mode: str, clock_offset_s: float, log_start_clock_s: float | None, observer: str
) -> float:
    """Shift that puts an observer's ``t_s`` on the pairing time line.

    ``elapsed``: ``clock_offset_s``; ``clock``: the log's start on its own clock (s) plus
    ``clock_offset_s``. Raises ``ValueError`` when the clock mode lacks the log's start.
    """
    if mode not in PAIRING_MODES:
        raise ValueError(f"pairing: expected one of {PAIRING_MODES}, got {mode!r}")
    if mode == "elapsed":
        return float(clock_offset_s)
    if log_start_clock_s is None or not np.isfinite(log_start_clock_s):
        raise ValueError(
            f"pairing: clock needs the start time of observer {observer}'s log on its clock, "
            "which its validated streams do not give"
        )
    return float(log_start_clock_s) + float(clock_offset_s)


def clock_shifts(
    mode: str,
    observers: Sequence[str],
    clock_offset_s: Mapping[str, float | None],
    log_start_clock_s: Sequence[float | None],
) -> dict[str, float]:
    """Every observer's shift onto the pairing time line (``clock_shift_s``), by observer.

    Parameters
    ----------
    mode : str
        ``elapsed`` or ``clock``.
    observers : sequence of str
        The session's observers.
    clock_offset_s : mapping observer -> float or None
        session.yaml's ``clock_offset_s`` (None or missing counts as 0 s).
    log_start_clock_s : sequence of float or None
        Each observer's log start on its clock, s, in the order of ``observers``; empty when
        the mode does not need them.
    """
    shifts = {}
    for k, o in enumerate(observers):
        start = log_start_clock_s[k] if log_start_clock_s else None
        offset = float(clock_offset_s.get(o) or 0.0)
        shifts[o] = clock_shift_s(mode, offset, start, o)
    return shifts
