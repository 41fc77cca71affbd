"""``sightline.sessions.create``: the pieces of ``sightline new-session``."""

from __future__ import annotations

import datetime as dt

import polars as pl
import pytest

from sightline.errors import SessionError
from sightline.sessions import create


def test_copied_name_keeps_the_extension(tmp_path):
    assert create.copied_name("A", tmp_path / "sensorLog_20180820T101010.txt.gz") == "A.txt.gz"
    assert create.copied_name("B", tmp_path / "gnss_log_2023_11_07.txt") == "B.txt"
    assert create.copied_name("C", tmp_path / "log.v1.2 final.txt") == "C.txt"
    assert create.copied_name("D", tmp_path / "noext") == "D"
    assert create.copied_name("E", tmp_path) == "E"  # a per-stream CSV folder


def test_first_fix_utc_uses_only_unix_stamps():
    gps = pl.DataFrame({"t_raw": [5_000_000.0, 1534759200500.0, 1534759199000.0]})
    assert create.first_fix_utc(gps, 0.001) == dt.datetime(2018, 8, 20, 9, 59, 59, tzinfo=dt.UTC)
    assert create.first_fix_utc(gps.head(1), 0.001) is None  # since-boot only
    assert create.first_fix_utc(gps.clear(), 0.001) is None


def test_check_overlap():
    logs = {"A": "a.txt", "B": "b.txt", "C": "c.txt"}
    create.check_overlap({"A": (0.0, 10.0), "B": (9.0, 20.0)}, logs)
    with pytest.raises(SessionError, match=r"c.txt \(observer C"):
        create.check_overlap({"A": (0.0, 10.0), "B": (9.0, 20.0), "C": (10.0, 30.0)}, logs)


def test_clock_span_within_the_window():
    report = {"source": "a.txt", "time": {"t0_s": 100.0, "log_span_s": [0.0, 60.0]}}
    assert create.clock_span_s(report, None) == (100.0, 160.0)
    assert create.clock_span_s(report, [5.0, 65.0]) == (105.0, 160.0)


def test_observer_names_and_axes():
    assert create.observer_names(3, None) == ["A", "B", "C"]
    assert create.observer_names(2, " north , south") == ["north", "south"]
    assert create.pointing_axes(2, None) == [None, None]
    assert create.pointing_axes(2, ["top_edge"]) == [[0.0, 1.0, 0.0]] * 2
    assert create.pointing_axes(2, ["0,0,-1", "1,0,0"])[1] == [1.0, 0.0, 0.0]
    with pytest.raises(SessionError, match="X,Y,Z"):
        create.parse_axis("0,0,nan")


def test_target_and_date():
    assert create.parse_target("-33.9,18.4") == {"lat": -33.9, "lon": 18.4}
    assert create.parse_target("1,2,3.5")["alt_m"] == 3.5
    for bad in ("1,2,3,4", "1;2", "1,200"):
        with pytest.raises(SessionError, match="--target"):
            create.parse_target(bad)
    assert create.parse_date("2024-02-29") == "2024-02-29"
    for bad in ("2023-02-29", "20.8.2018", "2018-8-20"):
        with pytest.raises(SessionError, match="--date"):
            create.parse_date(bad)
