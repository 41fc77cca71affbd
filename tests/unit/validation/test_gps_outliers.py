"""GPS outliers: a far fix and a burst jump are dropped with their reason; jitter is not."""

from __future__ import annotations

import dataclasses

import numpy as np
import polars as pl
import pytest

from sightline.field.metrics import observer_stats
from sightline.field.pose import session_origin
from sightline.geodesy import enu_to_geodetic
from sightline.io.canonical import conform
from sightline.settings.validation import Validation
from sightline.validation.gps import gps_outliers, robust_bound, speed_outliers
from sightline.validation.streams import validate_streams

ORIGIN = (42.4890544777778, -71.8867415611111, 611.0)
LIMITS = Validation.from_mapping(
    {"min_samples": {"acc": 10, "gyr": 10, "mag": 10, "gps": 1, "ori": 1}}
)
INFO = {"time_unit_s": 1e-3, "time_base": "boot", "t0_raw": 1_000_000.0, "sources": {}}


def gps_frame(
    en_m: np.ndarray, t_s: np.ndarray, accuracy_m: float | None = 3.0, line0: int = 1
) -> pl.DataFrame:
    """Canonical GPS rows at local east/north ``en_m`` (m) about ORIGIN, times ``t_s`` (s)."""
    n = len(t_s)
    enu = np.column_stack([en_m, np.zeros(n)])
    geo = enu_to_geodetic(enu, *ORIGIN)
    acc = np.full(n, np.nan if accuracy_m is None else accuracy_m)
    df = pl.DataFrame(
        {
            "line": np.arange(n) * 10 + line0,
            "t_raw": 1_000_000.0 + 1e3 * t_s,
            "t_s": t_s,
            "lat_deg": geo[:, 0],
            "lon_deg": geo[:, 1],
            "alt_m": geo[:, 2],
            "accuracy_m": acc,
            "provider": ["GPS"] * n,
        }
    )
    return conform("gps", df)


def jitter(n: int, sigma_m: float, seed: int) -> np.ndarray:
    """A static observer at 1 Hz: independent Gaussian jitter, ``sigma_m`` per axis."""
    return np.random.default_rng(seed).normal(0.0, sigma_m, (n, 2))


def still_streams(gps: pl.DataFrame, seconds: float) -> dict[str, pl.DataFrame]:
    """Canonical IMU streams of a still phone at 10 Hz over ``seconds``, plus ``gps``."""
    t = np.arange(0.0, seconds, 0.1)
    one = np.ones(t.size)
    cols = {
        "acc": {"ax_mps2": 0.1 * one, "ay_mps2": 0.2 * one, "az_mps2": 9.8 * one},
        "gyr": {"gx_rad_s": 0.01 * one, "gy_rad_s": 0 * one, "gz_rad_s": 0 * one},
        "mag": {"mx_uT": 20 * one, "my_uT": -5 * one, "mz_uT": -40 * one},
        "ori": {"qw": one, "qx": 0 * one, "qy": 0 * one, "qz": 0 * one},
    }
    out = {}
    for k, (s, values) in enumerate(cols.items()):
        df = pl.DataFrame(
            {"line": np.arange(t.size) * 10 + 2 + k, "t_raw": 1_000_000.0 + 1e3 * t, "t_s": t}
            | values
        )
        out[s] = conform(s, df)
    return out | {"gps": gps}


@pytest.fixture
def bad_track():
    """120 s static at 1 m jitter; fix 40 is 2.5 km east, fixes 70..73 jump 40 m north."""
    en = jitter(120, 1.0, seed=3)
    clean = gps_frame(en.copy(), np.arange(120.0))
    en[40] += (2500.0, 0.0)
    en[70:74] += (0.0, 40.0)
    return clean, gps_frame(en, np.arange(120.0))


def test_far_fix_and_burst_are_rejected_with_their_reasons(bad_track):
    clean, bad = bad_track
    res = validate_streams(still_streams(bad, 120.0), INFO, LIMITS, source="phone.txt")
    rej = res.rejected.filter(pl.col("stream") == "gps")
    got = {(r["line"], r["reason"], r["action"]) for r in rej.iter_rows(named=True)}
    lines = bad["line"].to_list()
    assert got == {(lines[40], "gps_outlier_distance", "dropped")} | {
        (lines[i], "gps_outlier_speed", "dropped") for i in range(70, 74)
    }
    entry = res.report["streams"]["gps"]
    assert entry["dropped_by_reason"] == {"gps_outlier_distance": 1, "gps_outlier_speed": 4}
    assert res.report["rejected_by_reason"]["dropped:gps_outlier_speed"] == 4
    assert entry["outliers"]["bound_m"] == 50.0  # the floor: the spread is ~1.4 m
    assert entry["rows_read"] == 120 and entry["rows_validated"] == 115
    assert any("5 outlier fix(es) dropped" in w for w in res.report["warnings"])
    assert res.usable
    # only accepted fixes reach the later stages: the origin and the spread do not move
    kept = res.streams["gps"]
    assert set(kept["line"].to_list()).isdisjoint(rej["line"].to_list())
    expected = clean.filter(~pl.col("line").is_in(rej["line"].implode()))
    assert session_origin([kept]) == pytest.approx(session_origin([expected]), abs=1e-12)
    moved = np.subtract(session_origin([bad]), session_origin([kept]))[:2]
    assert abs(moved[1]) * 111e3 * np.cos(np.radians(ORIGIN[0])) > 15.0  # what it was before
    pose = pl.DataFrame({"azimuth_deg": [0.0], "elevation_deg": [0.0], "sigma_azimuth_deg": [1.0]})
    sigma = observer_stats(kept, pose, ORIGIN, None, None)
    assert sigma["gps_sigma_lon_m"] < 2.0 and sigma["gps_sigma_lat_m"] < 2.0
    assert observer_stats(bad, pose, ORIGIN, None, None)["gps_sigma_lon_m"] > 200.0


@pytest.mark.parametrize("sigma_m", [3.0, 4.0, 5.0])
@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("accuracy_m", [None, 7.5])
def test_static_jitter_is_not_rejected(sigma_m, seed, accuracy_m):
    """Independent 1 Hz jitter of a static phone (3-5 m per axis), with or without accuracy."""
    n = 600
    gps = gps_frame(jitter(n, sigma_m, seed), np.arange(float(n)), accuracy_m)
    masks, stats = gps_outliers(gps, 1e-3, LIMITS)
    assert stats["gps_outlier_distance"] == stats["gps_outlier_speed"] == 0
    assert not masks["gps_outlier_distance"].any() and not masks["gps_outlier_speed"].any()
    assert stats["spread_m"] == pytest.approx(np.sqrt(2) * sigma_m, rel=0.15)


def test_a_walk_is_not_rejected_and_a_jump_is():
    """A 1.4 m/s walk of 120 m and back passes; one fix 60 m aside of the path does not."""
    t = np.arange(172.0)
    east = np.interp(t, [0, 86, 171], [0.0, 120.0, 0.0])
    en = np.column_stack([east, np.zeros(t.size)]) + jitter(t.size, 1.0, seed=1)
    masks, stats = gps_outliers(gps_frame(en, t), 1e-3, LIMITS)
    assert stats["gps_outlier_distance"] == stats["gps_outlier_speed"] == 0
    en[100, 1] += 60.0
    masks, stats = gps_outliers(gps_frame(en, t), 1e-3, LIMITS)
    assert np.flatnonzero(masks["gps_outlier_speed"]).tolist() == [100]
    assert stats["gps_outlier_distance"] == 0  # the walk's spread makes the bound wide


def test_a_wild_first_fix_does_not_reject_the_rest():
    en = jitter(30, 1.0, seed=2)
    en[0] += (45.0, 0.0)  # inside the distance floor, so only the speed check can see it
    masks, _ = gps_outliers(gps_frame(en, np.arange(30.0)), 1e-3, LIMITS)
    assert np.flatnonzero(masks["gps_outlier_speed"]).tolist() == [0]


def test_nan_fixes_are_left_alone_and_the_switch_turns_the_checks_off(bad_track):
    _, bad = bad_track
    nan_row = bad.with_columns(
        pl.when(pl.col("line") == bad["line"][5])
        .then(float("nan"))
        .otherwise(pl.col("lat_deg"))
        .alias("lat_deg")
    )
    masks, stats = gps_outliers(nan_row, 1e-3, LIMITS)
    assert not masks["gps_outlier_distance"][5] and not masks["gps_outlier_speed"][5]
    assert stats["gps_outlier_distance"] == 1 and stats["gps_outlier_speed"] == 4
    off = dataclasses.replace(LIMITS, reject_gps_outliers=False)
    masks, stats = gps_outliers(bad, 1e-3, off)
    assert stats["gps_outlier_distance"] == stats["gps_outlier_speed"] == 0
    assert not stats["enabled"]
    empty, stats = gps_outliers(bad.clear(), 1e-3, LIMITS)
    assert empty["gps_outlier_distance"].size == 0 and stats["bound_m"] is None


def test_robust_bound_and_speed_walk():
    en = np.array([[0.0, 0.0], [1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0], [900.0, 0.0]])
    b = robust_bound(en, k=5.0, floor_m=1.0)
    assert b["centre_m"] == pytest.approx([0.0, 0.0])
    assert b["spread_m"] == pytest.approx(1.4826 * 0.5)  # MAD east 0.5 m, north 0 m
    assert b["bound_m"] == pytest.approx(5.0 * b["spread_m"])
    assert b["distance_m"][-1] == pytest.approx(900.0)
    t = np.arange(4.0)
    track = np.array([[0.0, 0.0], [2.0, 0.0], [30.0, 0.0], [4.0, 0.0]])
    acc = np.ones(4)
    fast = speed_outliers(t, track, acc, 2.0, 3.0, start=0)
    assert fast.tolist() == [False, False, True, False]  # 4 m in 2 s from fix 1: accepted
    assert speed_outliers(t, track, acc, 2.0, 3.0, start=3).tolist() == [False, False, True, False]


def test_kind_override_sets_the_gps_static_speed():
    from sightline.validation.streams import kind_limits

    assert kind_limits(LIMITS, "gps_static").gps_max_speed_mps == 0.5
    assert kind_limits(LIMITS, "field_test").gps_max_speed_mps == 3.0
