"""Every validation rule, each on input built to break it."""

from __future__ import annotations

import dataclasses

import numpy as np
import polars as pl
import pytest
import yaml
from support import REPO_ROOT, TEST_DATA

from sightline.io import read_log
from sightline.io.canonical import REQUIRED_VALUES, STREAMS, conform
from sightline.settings.validation import Validation
from sightline.validation.models import validated_schema
from sightline.validation.report import summary_tables
from sightline.validation.streams import kind_limits, required_streams, validate_streams

DATA = TEST_DATA / "sensorfusion"
REPO = REPO_ROOT


def frames(
    n: int = 200,
    dt_ms: float = 10.0,
    t0_ms: float = 1_000_000.0,
    gyro: bool = True,
    gps_every: int = 100,
) -> dict[str, pl.DataFrame]:
    """Canonical streams of a still phone: 100 Hz IMU, 1 Hz GPS; line numbers interleaved."""
    t = t0_ms + dt_ms * np.arange(n)
    line = np.arange(n) * 5 + 1
    one = np.ones(n)
    out = {
        "acc": {"t_raw": t, "ax_mps2": 0.1 * one, "ay_mps2": 0.2 * one, "az_mps2": 9.8 * one},
        "gyr": {"t_raw": t + 1, "gx_rad_s": 0.01 * one, "gy_rad_s": 0 * one, "gz_rad_s": 0 * one},
        "mag": {"t_raw": t + 2, "mx_uT": 20 * one, "my_uT": -5 * one, "mz_uT": -40 * one},
        "ori": {"t_raw": t + 3, "qw": one, "qx": 0 * one, "qy": 0 * one, "qz": 0 * one},
    }
    streams = {}
    for k, (s, cols) in enumerate(out.items()):
        df = pl.DataFrame({"line": line + k, **cols})
        streams[s] = conform(s, df.with_columns(((pl.col("t_raw") - t0_ms) / 1e3).alias("t_s")))
    g = slice(0, n, gps_every)
    streams["gps"] = conform(
        "gps",
        pl.DataFrame(
            {
                "line": line[g] + 4,
                "t_raw": t[g] + 4,
                "lat_deg": 42.489 * one[g],
                "lon_deg": -71.887 * one[g],
                "alt_m": 611.0 * one[g],
                "accuracy_m": 3.0 * one[g],
                "provider": ["GPS"] * len(t[g]),
            }
        ).with_columns(((pl.col("t_raw") - t0_ms) / 1e3).alias("t_s")),
    )
    if not gyro:
        streams["gyr"] = streams["gyr"].clear()
    return streams


INFO = {"time_unit_s": 1e-3, "time_base": "boot", "t0_raw": 1_000_000.0, "sources": {}}
LIMITS = Validation.from_mapping(
    {"min_samples": {"acc": 10, "gyr": 10, "mag": 10, "gps": 1, "ori": 1}}
)


def run(streams, limits=LIMITS, **kw):
    return validate_streams(streams, INFO, limits, source="phone.txt", **kw)


def reasons(result, stream=None):
    rej = result.rejected if stream is None else result.rejected.filter(pl.col("stream") == stream)
    return {(r["line"], r["reason"], r["action"]) for r in rej.iter_rows(named=True)}


def test_clean_input_passes_untouched():
    r = run(frames())
    assert r.usable and r.problems == [] and r.rejected.height == 0
    for s in STREAMS:
        validated_schema(s, LIMITS).validate(r.streams[s])
    assert r.report["streams"]["acc"]["rate_hz"] == pytest.approx(100.0)
    assert r.report["streams"]["acc"]["span_s"] == pytest.approx(1.99)
    assert r.report["gyroscope_present"] is True
    assert r.report["gps"] == {
        "fixes": 2,
        "fixes_in_window": 2,
        "by_provider": {"GPS": 2},
        "median_accuracy_m": 3.0,
    }


def test_out_of_order_rows_are_sorted_and_counted():
    s = frames()
    acc = s["acc"]
    # swap the stamps of two rows: the later line now carries the earlier stamp
    t = acc["t_raw"].to_numpy().copy()
    t[[50, 51]] = t[[51, 50]]
    s["acc"] = acc.with_columns(pl.Series("t_raw", t), pl.Series("t_s", (t - 1e6) / 1e3))
    r = run(s)
    assert r.report["streams"]["acc"]["out_of_order"] == 1
    assert reasons(r, "acc") == {(int(acc["line"][51]), "out_of_order", "repaired")}
    out = r.streams["acc"]
    assert out["t_s"].is_sorted() and out.height == 200


def test_exact_duplicates_dropped_same_stamp_other_values_kept():
    s = frames()
    acc = s["acc"]
    dup = acc.slice(10, 1).with_columns(pl.lit(9999, dtype=pl.Int64).alias("line"))
    other = acc.slice(20, 1).with_columns(
        pl.lit(9998, dtype=pl.Int64).alias("line"), pl.lit(0.5).alias("ax_mps2")
    )
    s["acc"] = pl.concat([acc, dup, other])
    r = run(s)
    assert (9999, "duplicate", "dropped") in reasons(r, "acc")
    assert (9998, "duplicate", "dropped") not in reasons(r, "acc")
    assert r.report["streams"]["acc"]["same_time_different_values"] == 2
    assert r.streams["acc"].height == 201


@pytest.mark.parametrize(
    ("stream", "column", "value", "reason"),
    [
        ("acc", "az_mps2", 500.0, "acc_norm_out_of_range"),
        ("acc", "az_mps2", 0.0, "acc_norm_out_of_range"),
        ("acc", "ax_mps2", float("inf"), "acc_norm_out_of_range"),
        ("gyr", "gz_rad_s", 50.0, "gyr_rate_out_of_range"),
        ("mag", "mz_uT", -250.0, "mag_magnitude_out_of_range"),
        ("mag", "mx_uT", 0.0, "mag_magnitude_out_of_range"),  # |m| = 40.3: ok; see below
        ("gps", "lat_deg", 91.0, "lat_out_of_range"),
        ("gps", "lon_deg", -181.0, "lon_out_of_range"),
        ("gps", "alt_m", 20000.0, "alt_out_of_range"),
        ("gps", "accuracy_m", -1.0, "accuracy_negative"),
        ("ori", "qw", 2.0, "ori_norm_out_of_range"),
    ],
)
def test_physical_ranges(stream, column, value, reason):
    s = frames()
    df = s[stream]
    row = 0
    s[stream] = df.with_columns(
        pl.when(pl.int_range(pl.len()) == row).then(value).otherwise(pl.col(column)).alias(column)
    )
    r = run(s)
    line = int(df["line"][row])
    if (stream, column, value) == ("mag", "mx_uT", 0.0):  # |(0,-5,-40)| = 40.3 uT: in range
        assert r.rejected.height == 0
        return
    assert reasons(r, stream) == {(line, reason, "dropped")}
    assert r.streams[stream].height == df.height - 1
    assert r.report["streams"][stream]["dropped_by_reason"] == {reason: 1}


def test_magnetometer_bounds_10_to_200_uT():
    s = frames()
    mag = s["mag"]
    s["mag"] = mag.with_columns(
        pl.Series("mx_uT", [5.0, 199.0, 201.0] + [20.0] * (mag.height - 3)),
        pl.Series("my_uT", [0.0] * mag.height),
        pl.Series("mz_uT", [0.0, 0.0, 0.0] + [-40.0] * (mag.height - 3)),
    )
    r = run(s)
    dropped = {line for line, reason, _ in reasons(r, "mag")}
    assert dropped == {int(mag["line"][0]), int(mag["line"][2])}
    # a magnetometer sweep's raw readings may be as low as the hard iron allows
    r = run(s, kind="magnetometer_sweep")
    assert {line for line, _, _ in reasons(r, "mag")} == {int(mag["line"][2])}


def test_null_island_fix_dropped():
    s = frames()
    s["gps"] = s["gps"].with_columns(
        pl.Series("lat_deg", [0.0, 42.0]), pl.Series("lon_deg", [0.0, -71.0])
    )
    r = run(s)
    assert {reason for _, reason, _ in reasons(r, "gps")} == {"null_island"}


def test_nan_rows_kept_counted_and_too_many_fail():
    s = frames()
    acc = s["acc"]
    nan_every_50 = pl.when(pl.int_range(pl.len()) % 50 == 0).then(float("nan"))
    s["acc"] = acc.with_columns(nan_every_50.otherwise(pl.col("ax_mps2")).alias("ax_mps2"))
    r = run(s)
    e = r.report["streams"]["acc"]
    assert r.usable and e["nan_rows"] == 4 and e["nan_fraction"]["ax_mps2"] == pytest.approx(0.02)
    assert r.streams["acc"].height == 200  # NaN rows are kept for the calibrate stage
    assert e["samples_in_window"] == 196  # ... but are not finite samples
    assert r.rejected.height == 0
    s["acc"] = acc.with_columns(pl.lit(float("nan")).alias("ay_mps2"))
    r = run(s)
    assert not r.usable
    assert any("100.0 % of rows hold NaN" in p for p in r.problems)


def test_rate_and_gaps():
    s = frames()
    acc = s["acc"]
    t = acc["t_raw"].to_numpy().copy()
    t[100:] += 1500.0  # a 1.5 s hole
    s["acc"] = acc.with_columns(pl.Series("t_raw", t), pl.Series("t_s", (t - 1e6) / 1e3))
    r = run(s)
    e = r.report["streams"]["acc"]
    assert e["gaps"] == 1 and e["max_gap_s"] == pytest.approx(1.51)
    assert e["gap_list"] == [{"start_s": pytest.approx(0.99), "duration_s": pytest.approx(1.51)}]
    assert e["rate_hz"] == pytest.approx(100.0)


def test_acc_offset_by_2_to_the_17_s_is_detected_and_corrected():
    got = read_log(DATA / "acc_offset_2p17.txt")
    r = validate_streams(got.streams, got.info, LIMITS, source="acc_offset_2p17.txt")
    assert r.usable
    clock = r.report["clock"]["streams"]["acc"]
    assert clock["status"] == "corrected" and clock["power_of_two"] == 17
    assert clock["correction_s"] == -131072.0
    assert any("2^17 s" in w for w in r.report["warnings"])
    assert r.report["clock"]["reference"] == ["gyr", "mag"]
    # after correction ACC interleaves with GYR/MAG again: first ACC 1 ms after the start
    assert r.streams["acc"]["t_s"][0] == pytest.approx(0.0)
    assert r.streams["gyr"]["t_s"][0] == pytest.approx(0.001)
    assert r.report["streams"]["acc"]["repaired_by_reason"] == {"clock_offset_corrected": 100}
    assert r.rejected.filter(pl.col("reason") == "clock_offset_corrected").height == 100


def test_power_of_two_correction_can_be_disabled():
    got = read_log(DATA / "acc_offset_2p17.txt")
    limits = dataclasses.replace(LIMITS, correct_power_of_two_offsets=False)
    r = validate_streams(got.streams, got.info, limits, source="x.txt")
    assert not r.usable
    assert any("clock disagreement" in p and "2^17" in p for p in r.problems)


def test_other_constant_offset_is_never_fused():
    s = frames()
    s["acc"] = s["acc"].with_columns(pl.col("t_raw") + 5000.0, pl.col("t_s") + 5.0)
    r = run(s)
    assert not r.usable
    assert any("offset by +4.998 s" in p and "not fused" in p for p in r.problems)
    assert r.report["clock"]["streams"]["acc"]["status"] == "disagrees"


def test_gps_offset_by_power_of_two_corrected():
    s = frames()
    s["gps"] = s["gps"].with_columns(pl.col("t_raw") + 2.0**20 * 1e3, pl.col("t_s") + 2.0**20)
    r = run(s)
    assert r.usable
    assert r.report["clock"]["streams"]["gps"]["power_of_two"] == 20
    assert r.streams["gps"]["t_s"].to_list() == pytest.approx([0.004, 1.004])


def test_stream_that_starts_late_is_a_warning_not_an_offset():
    s = frames(n=600)
    s["mag"] = s["mag"].slice(300)  # MAG starts 3 s late, ends with the others
    r = run(s)
    assert r.usable
    assert r.report["clock"]["streams"]["mag"]["status"] == "span_mismatch"


def test_time_base_outlier_rows_dropped():
    s = frames()
    gps = s["gps"]
    s["gps"] = pl.concat(
        [
            gps,
            gps.slice(0, 1).with_columns(
                pl.lit(777, dtype=pl.Int64).alias("line"), pl.lit(1.5e12).alias("t_raw")
            ),
        ]
    )
    r = run(s)
    assert (777, "time_base_outlier", "dropped") in reasons(r, "gps")


def test_foreign_time_base_stream_fails_or_aligns():
    s = frames()
    s["gps"] = s["gps"].with_columns(pl.col("t_raw") + 1.5e12)  # Unix ms GPS in a boot log
    r = run(s)
    assert not r.usable
    assert any("GPS stamps are unix time" in p for p in r.problems)
    r = run(s, limits=dataclasses.replace(LIMITS, foreign_time_base="align_start"))
    assert r.usable
    assert r.streams["gps"]["t_s"].to_list() == pytest.approx([0.0, 1.0])
    assert r.report["streams"]["gps"]["repaired_by_reason"] == {"foreign_time_base_aligned": 2}


@pytest.mark.parametrize("missing", ["acc", "mag", "gps"])
def test_missing_required_stream_is_unusable(missing):
    s = frames()
    s[missing] = s[missing].clear()
    r = run(s)
    assert not r.usable
    assert any(f"no {missing}" in p.lower() or f"({missing.upper()})" in p for p in r.problems)
    assert all(p.startswith("phone.txt: ") for p in r.problems)


def test_all_rows_rejected_is_unusable():
    s = frames()
    s["mag"] = s["mag"].with_columns(pl.lit(1000.0).alias("mx_uT"))
    r = run(s)
    assert any("all 200 magnetometer (MAG) rows were rejected" in p for p in r.problems)


def test_no_gyroscope_is_valid_and_says_so():
    got = read_log(DATA / "no_gyro.txt")
    r = validate_streams(got.streams, got.info, LIMITS, source="no_gyro.txt")
    assert r.usable
    assert r.report["gyroscope_present"] is False
    assert any("no gyroscope" in w for w in r.report["warnings"])
    assert r.streams["gyr"].height == 0


def test_required_streams_follow_the_session_kind():
    s = frames(gyro=False)
    assert not run(s, kind="gyro_stationary").usable
    only_gps = {k: (v if k == "gps" else v.clear()) for k, v in frames().items()}
    r = run(only_gps, kind="gps_static")
    assert r.usable and r.report["warnings"] == []


def test_too_few_samples_in_the_window():
    s = frames(gps_every=10)
    r = run(s, window_s=[1.5, 60.0])  # 0.5 s of data inside the window: 50 samples
    assert r.usable
    limits = dataclasses.replace(
        LIMITS, min_samples=dataclasses.replace(LIMITS.min_samples, acc=60)
    )
    r = run(s, limits=limits, window_s=[1.5, 60.0])
    assert not r.usable
    assert any(
        "only 50 finite accelerometer (ACC) samples in window_s [1.5, 60.0]" in p
        for p in r.problems
    )
    r = run(frames(), window_s=[100.0, 160.0])
    assert any("lies outside the log" in p for p in r.problems)


def test_t_s_is_re_zeroed_on_the_earliest_valid_sample():
    s = frames()
    acc = s["acc"]
    # an out-of-range row carrying the earliest stamp must not define the log's start
    early = acc.slice(0, 1).with_columns(
        pl.lit(4242, dtype=pl.Int64).alias("line"),
        pl.lit(990_000.0).alias("t_raw"),
        pl.lit(-10.0).alias("t_s"),
        pl.lit(1e4).alias("az_mps2"),
    )
    s["acc"] = pl.concat([early, acc])
    r = run(s)
    assert r.report["time"]["t0_raw"] == 1_000_000.0
    assert r.report["t0_s"] == 1000.0
    assert r.streams["acc"]["t_s"][0] == 0.0


def test_rejected_rows_name_stream_line_reason_and_action():
    s = frames()
    s["acc"] = s["acc"].with_columns(
        pl.when(pl.int_range(pl.len()) == 3).then(1e3).otherwise(pl.col("az_mps2")).alias("az_mps2")
    )
    r = run(s)
    assert r.rejected.columns == ["stream", "line", "reason", "action", "text"]
    assert r.rejected.row(0, named=True)["stream"] == "acc"


def test_summary_tables():
    t = summary_tables(run(frames()).report)
    assert t["streams"]["stream"].to_list() == list(STREAMS)
    assert t["streams"].filter(pl.col("stream") == "acc")["rows_validated"][0] == 200
    assert t["clock"].height == 5


def test_defaults_equal_the_config_section():
    config = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    assert config["validation"] == Validation().to_dict()


def test_kind_limits_replace_only_the_limits_the_kind_overrides():
    base = Validation()
    sweep = kind_limits(base, "magnetometer_sweep")
    assert sweep.mag_min_uT == 1.0 and sweep.mag_max_uT == base.mag_max_uT
    assert dataclasses.replace(sweep, mag_min_uT=base.mag_min_uT) == base
    assert kind_limits(base, "field_test") is base and kind_limits(base, "unknown") is base
    assert required_streams(base, "field_test") == ["acc", "mag", "gps"]
    assert required_streams(base, "unknown") == []


@pytest.mark.parametrize("stream", ["acc", "gyr", "mag", "ori"])
def test_a_nan_beside_an_absurd_or_infinite_axis_is_rejected_not_kept(stream):
    s = frames()
    x, y = REQUIRED_VALUES[stream][1:3]
    bad = pl.int_range(pl.len())
    s[stream] = s[stream].with_columns(
        pl.when(bad == 7).then(float("nan")).otherwise(pl.col(x)).alias(x),
        pl.when(bad == 7)
        .then(1e308)
        .when(bad == 9)
        .then(float("-inf"))
        .otherwise(pl.col(y))
        .alias(y),
    )
    r = run(s)
    got = {(line, reason) for line, reason, _ in reasons(r, stream)}
    lines = s[stream]["line"].to_list()
    assert (lines[7], f"{stream}_axis_out_of_range") in got  # NaN + 1e308: norm is NaN
    assert lines[9] in {line for line, _ in got}  # -inf: out of range (the norm check)
    assert r.streams[stream].height == 198
    kept = r.streams[stream][y].to_numpy()
    assert (np.isfinite(kept) | np.isnan(kept)).all()


def test_the_text_of_rejected_rows_is_read_back_for_the_first_ones_of_each_reason(
    tmp_path, monkeypatch
):
    from sightline.validation import observer

    monkeypatch.setattr(observer, "TEXT_ROWS_PER_REASON", 2)
    log = tmp_path / "log.txt"
    log.write_text("".join(f"{1000 + k}\tACC\t0\t0\t9.8\n" for k in range(6)))
    rejected = pl.DataFrame(
        {"stream": ["acc"] * 5, "line": [1, 2, 3, 4, 6], "reason": ["duplicate"] * 4 + ["x"]},
    ).with_columns(pl.lit("dropped").alias("action"), pl.lit("").alias("text"))
    out = observer.fill_text(rejected, log, {})
    assert out.height == 5  # every row kept, with its line and reason
    texts = dict(zip(out["line"].to_list(), out["text"].to_list(), strict=True))
    assert texts[1].startswith("1000\tACC") and texts[2].startswith("1001")
    assert texts[3] == texts[4] == ""  # past the first 2 of their reason: counted, no text
    assert texts[6].startswith("1005")
