"""Pairing stage: elapsed / clock alignment, tolerance, window, observer sets."""

from __future__ import annotations

import numpy as np
import pytest

from sightline.field.pairing import (
    PAIRS_SCHEMA,
    clock_shift_s,
    observer_sets,
    pair_epochs,
    tolerance_s,
)
from sightline.settings.field import Pairing


def test_observer_sets_pairs_then_joint():
    assert observer_sets(["A", "B"]) == [("A", "B")]
    assert observer_sets(["A", "B", "C"]) == [("A", "B"), ("A", "C"), ("B", "C"), ("A", "B", "C")]


def test_session_tolerance_overrides_the_config():
    cfg = Pairing.from_mapping({"tolerance_s": 0.2}, "pairing")
    assert tolerance_s(cfg, None) == 0.2
    assert tolerance_s(cfg, 0.05) == 0.05
    assert tolerance_s(Pairing(), None) == Pairing().tolerance_s


def test_elapsed_pairing_of_identical_grids_pairs_everything():
    t = np.arange(0.0, 10.0, 0.1)
    pairs, report = pair_epochs({"A": t, "B": t[:50]}, {"A": 0.0, "B": 0.0}, 0.05)
    assert dict(pairs.schema) == PAIRS_SCHEMA
    assert pairs.height == 50
    assert pairs["dt_max_s"].max() == 0.0
    assert pairs["pose_row"].to_list()[7] == [7, 7]
    rep = report["sets"]["A+B"]
    assert rep["paired"] == 50 and rep["reference_epochs_in_window"] == 100
    assert rep["not_paired"] == {"no epoch of B within 0.05 s": 50}


def test_clock_pairing_uses_shift_and_tolerance():
    # B started its log 100.03 s later on the shared clock: its t_s = A's t_s - 100.03
    ta = np.arange(100.0, 110.0, 0.1)
    tb = np.arange(0.0, 9.9, 0.1)
    shifts = {
        "A": clock_shift_s("clock", 0.0, 5000.0, "A"),
        "B": clock_shift_s("clock", 0.0, 5100.03, "B"),
    }
    pairs, _ = pair_epochs({"A": ta, "B": tb}, shifts, 0.05)
    assert pairs.height == 99
    assert pairs["dt_max_s"].max() == pytest.approx(0.03, abs=1e-6)
    t_obs = np.asarray(pairs["t_obs_s"].to_list())
    np.testing.assert_allclose(t_obs[:, 0] - t_obs[:, 1], 100.0 - 0.03 + 0.0, atol=0.051)
    none, report = pair_epochs({"A": ta, "B": tb}, shifts, 0.01)
    assert none.height == 0
    assert report["sets"]["A+B"]["not_paired"] == {"no epoch of B within 0.01 s": 100}


def test_clock_offset_is_added_in_elapsed_mode():
    assert clock_shift_s("elapsed", 2.5, None, "A") == 2.5
    with pytest.raises(ValueError, match="start time"):
        clock_shift_s("clock", 0.0, None, "B")
    with pytest.raises(ValueError, match="expected one of"):
        clock_shift_s("gps", 0.0, 1.0, "B")


def test_window_restricts_each_log_to_its_own_span():
    t = np.arange(0.0, 70.0, 1.0)
    pairs, report = pair_epochs({"A": t, "B": t}, {}, 0.1, window_s=(5, 65))
    assert pairs["t_pair_s"].min() == 5.0 and pairs["t_pair_s"].max() == 65.0
    assert report["observers"]["A"]["outside_window"] == 9
    assert pairs.height == 61


def test_three_observers_give_every_pair_and_a_joint_set():
    t = np.arange(0.0, 5.0, 0.5)
    pairs, report = pair_epochs({"A": t, "B": t + 0.01, "C": t[::2]}, {}, 0.05)
    counts = dict(pairs.group_by("set_id").len().iter_rows())
    assert counts == {"A+B": 10, "A+C": 5, "B+C": 5, "A+B+C": 5}
    joint = pairs.filter(pairs["set_id"] == "A+B+C")
    assert joint["n_obs"].unique().to_list() == [3]
    assert joint["observers"][0].to_list() == ["A", "B", "C"]
    assert joint["pose_row"].to_list()[1] == [2, 2, 1]
    assert report["sets"]["A+B+C"]["not_paired"] == {"no epoch of C within 0.05 s": 5}


def test_no_epochs_gives_an_empty_frame_with_the_schema():
    pairs, report = pair_epochs({"A": np.array([]), "B": np.array([1.0])}, {}, 0.1)
    assert pairs.height == 0 and dict(pairs.schema) == PAIRS_SCHEMA
    assert report["sets"]["A+B"]["paired"] == 0


def test_run_pair_clock_mode_reads_the_log_starts(tmp_path):
    """The adapter puts each log on the shared clock from validation.json's start time."""
    import json
    from types import SimpleNamespace as NS

    import polars as pl

    from sightline.adapters.field.pair import log_start_clock_s, run_pair
    from sightline.errors import SightlineError
    from sightline.provenance import read_provenance

    starts = {"A": 1_534_780_000.0, "B": 1_534_780_012.5}  # B started 12.5 s later (Unix s)
    poses, vals = [], []
    for o, t0 in starts.items():
        pl.DataFrame({"t_s": np.arange(0.0, 30.0, 0.1)}).write_parquet(tmp_path / f"{o}.parquet")
        time_block = {"t0_raw": t0 * 1e3, "unit_s": 1e-3, "base": "unix"}
        (tmp_path / f"{o}.json").write_text(json.dumps({"time": time_block}))
        poses.append(str(tmp_path / f"{o}.parquet"))
        vals.append(str(tmp_path / f"{o}.json"))
    assert log_start_clock_s(vals[1]) == pytest.approx(starts["B"])
    assert log_start_clock_s(tmp_path / "missing.json") is None
    sess = {
        "observers": ["A", "B"],
        "mode": "clock",
        "tolerance_s": None,
        "window_s": None,
        "clock_offset_s": {"A": 0, "B": 0},
    }
    out = NS(pairs=str(tmp_path / "pairs.parquet"), report=str(tmp_path / "pairing.json"))
    params = {"pairing": {"tolerance_s": 0.05}, "session": sess}
    run_pair({"poses": poses, "validation": vals}, out, params, NS(session="s"), [])
    pairs = pl.read_parquet(out.pairs)
    t = np.asarray(pairs["t_obs_s"].to_list())
    np.testing.assert_allclose(t[:, 0] - t[:, 1], 12.5, atol=1e-6)
    assert pairs.height == 175  # A's 12.5 .. 29.9 s overlap B's 0 .. 17.4 s
    prov = read_provenance(out.pairs)
    assert prov["params"]["shift_s"]["B"] - prov["params"]["shift_s"]["A"] == pytest.approx(12.5)
    report = json.loads((tmp_path / "pairing.json").read_text())
    assert report["sets"]["A+B"]["paired"] == 175 and report["mode"] == "clock"
    # without the log starts the clock mode cannot pair, and says why
    with pytest.raises(SightlineError, match="start time of observer A"):
        run_pair({"poses": poses, "validation": []}, out, params, NS(session="s"), [])
