"""GnssLogger reader on the three real samples (gnss_lib_py, MIT) and made-up layouts."""

from __future__ import annotations

import numpy as np
import polars as pl
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from support import TEST_DATA

from sightline import quaternion
from sightline.errors import LogError
from sightline.io import read_log
from sightline.io.canonical import STREAMS, schema
from sightline.io.gnsslogger import read_gnsslogger

DATA = TEST_DATA / "gnsslogger"


def test_licence_beside_the_samples():
    assert "MIT License" in (DATA / "LICENSE.gnss_lib_py").read_text()


def test_pixel4_v2_layout():
    got = read_gnsslogger(DATA / "Pixel4_GnssLog.txt")
    assert got.format == "gnsslogger"
    n = {s: got.streams[s].height for s in STREAMS}
    assert n == {"acc": 22, "gyr": 22, "mag": 7, "gps": 4, "ori": 0}
    for s in STREAMS:
        assert got.streams[s].schema == pl.Schema(schema(s))
    first_gyr = got.streams["gyr"].sort("line").row(0, named=True)
    assert first_gyr["line"] == 21
    assert first_gyr["t_raw"] == 1589494244844.0 and first_gyr["t_s"] == 0.0
    assert first_gyr["gx_rad_s"] == pytest.approx(-0.0035500922)
    # header says MagXmicroT (lower-case m): columns are matched case-insensitively
    mag = got.streams["mag"].sort("line").row(0, named=True)
    assert (mag["mx_uT"], mag["my_uT"], mag["mz_uT"]) == pytest.approx(
        (25.06863, -48.203823, -17.910692)
    )
    gps = got.streams["gps"].sort("line")
    assert gps["provider"].to_list() == ["FLP", "GPS", "GPS", "FLP"]
    assert gps["accuracy_m"][0] == pytest.approx(3.9)
    assert gps["lat_deg"][0] == pytest.approx(37.4235845)
    # the real file holds a corrupted altitude ("-29co.199999") and a bare "," line
    rej = dict(zip(got.unread["line"], got.unread["reason"], strict=True))
    assert rej == {32: "malformed", 88: "bad_number"}
    assert "-29co.199999" in got.unread.filter(pl.col("line") == 88)["text"][0]
    assert got.info["tag_counts"]["Raw"] == 29 and got.info["tag_counts"]["Status"] == 14
    assert got.info["time_base"] == "unix"


def test_all_sensors_v3_prefers_calibrated_rows_and_converts_orientation():
    got = read_gnsslogger(DATA / "all_sensors.txt")
    assert got.info["sources"] == {
        "acc": "Accel",
        "gyr": "Gyro",
        "mag": "Mag",
        "ori": "OrientationDeg",
    }
    acc = got.streams["acc"].row(0, named=True)
    assert (acc["ax_mps2"], acc["ay_mps2"], acc["az_mps2"]) == pytest.approx(
        (0.17288144, 0.44925246, 9.886545)
    )
    ori = got.streams["ori"].row(0, named=True)
    q = np.array([ori["qw"], ori["qx"], ori["qy"], ori["qz"]])
    # OrientationDeg: yaw 245, roll 0, pitch -2 (Android); the project's pitch is +2
    yaw, pitch, roll = quaternion.to_ypr_deg(q)
    assert (yaw, pitch, roll) == pytest.approx((245.0, 2.0, 0.0), abs=1e-9)
    assert got.streams["gps"].height == 0
    assert got.unread.height == 0


def test_pixel6_uncalibrated_rows_minus_bias():
    got = read_gnsslogger(DATA / "pixel6.txt")
    assert got.info["sources"]["mag"] == "UncalMag minus bias"
    assert got.info["sources"]["acc"] == "UncalAccel minus bias"
    mag = got.streams["mag"]
    norm = np.sqrt(mag["mx_uT"] ** 2 + mag["my_uT"] ** 2 + mag["mz_uT"] ** 2).to_numpy()
    assert np.all((norm > 35) & (norm < 65))  # the Earth's field at Stanford is about 48 uT
    gps = got.streams["gps"]
    assert gps.height == 243
    assert set(gps["provider"].unique()) == {"GPS", "FLP", "NLP"}
    assert gps["alt_m"].is_nan().sum() == 0
    assert got.info["tag_counts"]["Raw"] == 930 and got.info["tag_counts"]["Agc"] == 80


def test_columns_are_taken_from_the_header(tmp_path):
    p = tmp_path / "reordered.txt"
    p.write_text(
        "# Header Description:\n"
        "# Accel,AccelZMps2,utcTimeMillis,AccelXMps2,Extra,AccelYMps2\n"
        "# Fix,UnixTimeMillis,LongitudeDegrees,LatitudeDegrees,Provider\n"
        "Accel,9.5,1600000000000,0.25,x,0.5\n"
        "Accel,9.6,1600000000010,0.26,y,0.6,newer,trailing,fields\n"
        "Accel,9.7,1600000000020\n"
        "Fix,1600000000005,-71.5,42.5,GPS\n"
        "Fix,1600000000006,,42.5,GPS\n"
    )
    got = read_gnsslogger(p)
    acc = got.streams["acc"].sort("line")
    assert acc["ax_mps2"].to_list() == [0.25, 0.26]
    assert acc["ay_mps2"].to_list() == [0.5, 0.6]
    assert acc["az_mps2"].to_list() == [9.5, 9.6]
    assert acc["t_s"].to_list() == [0.0, 0.01]
    gps = got.streams["gps"].row(0, named=True)
    assert (gps["lat_deg"], gps["lon_deg"]) == (42.5, -71.5)
    assert np.isnan(gps["alt_m"]) and gps["accuracy_m"] is None  # not in this header
    assert dict(zip(got.unread["line"], got.unread["reason"], strict=True)) == {
        6: "field_count",
        8: "missing_value",
    }


def test_rows_without_header_and_unknown_types(tmp_path):
    p = tmp_path / "nohdr.txt"
    p.write_text(
        "# Fix,Provider,LatitudeDegrees,LongitudeDegrees,AltitudeMeters,SpeedMps,AccuracyMeters,"
        "BearingDegrees,UnixTimeMillis\n"
        "# Raw,utcTimeMillis,TimeNanos\n"
        "Fix,GPS,42.5,-71.5,100,0,3,0,1600000000000\n"
        "Gyro,1600000000001,123,0.1,0.2,0.3\n"
        "Raw,1600000000002,5\n"
        "Weird,1,2,3\n"
    )
    got = read_gnsslogger(p)
    assert dict(zip(got.unread["line"], got.unread["reason"], strict=True)) == {
        4: "no_header",
        6: "unknown_tag",
    }
    assert got.info["unknown_tags"] == {"Weird": 1}
    assert got.info["tag_counts"] == {"Fix": 1, "Raw": 1}


def test_no_header_lines_at_all_is_an_error(tmp_path):
    p = tmp_path / "bare.txt"
    p.write_text("Fix,GPS,42.5,-71.5,100,0,3,0,1600000000000\n")
    with pytest.raises(LogError, match="header"):
        read_gnsslogger(p)


def _android_orientation(r: np.ndarray) -> tuple[float, float, float]:
    """Android SensorManager.getOrientation of a device->ENU matrix: (yaw, roll, pitch) deg."""
    azimuth = np.degrees(np.arctan2(r[0, 1], r[1, 1])) % 360.0
    pitch = np.degrees(np.arcsin(-r[2, 1]))
    roll = np.degrees(np.arctan2(-r[2, 0], r[2, 2]))
    return azimuth, roll, pitch


def test_orientation_deg_matches_android_get_orientation(tmp_path, rng):
    q_true = quaternion.normalize(rng.standard_normal((20, 4)))
    lines = ["# OrientationDeg,utcTimeMillis,elapsedRealtimeNanos,yawDeg,rollDeg,pitchDeg"]
    for i, q in enumerate(q_true):
        yaw, roll, pitch = _android_orientation(quaternion.to_matrix(q))
        angles = ",".join(repr(float(a)) for a in (yaw, roll, pitch))
        lines.append(f"OrientationDeg,{1600000000000 + i},{i},{angles}")
    p = tmp_path / "ori.txt"
    p.write_text("\n".join(lines) + "\n")
    ori = read_gnsslogger(p).streams["ori"].sort("line")
    q_got = ori.select("qw", "qx", "qy", "qz").to_numpy()
    dots = np.abs(np.sum(q_got * q_true, axis=1))
    np.testing.assert_allclose(dots, 1.0, atol=1e-9)


def test_read_log_detects_gnsslogger():
    got = read_log(DATA / "pixel6.txt")
    assert got.format == "gnsslogger" and got.info["format_detected"] == "gnsslogger"


GARBAGE = st.text(
    alphabet=st.characters(blacklist_categories=("Cs",), blacklist_characters="\n\r#"),
    min_size=1,
    max_size=60,
).filter(lambda s: s.strip() != "" and s.split(",")[0].strip() not in KNOWN)
KNOWN = {
    "Fix", "Raw", "Status", "Agc", "Nav", "Accel", "UncalAccel", "Gyro", "UncalGyro", "Mag",
    "UncalMag", "OrientationDeg",
}  # fmt: skip


@settings(max_examples=30)
@given(garbage=st.lists(GARBAGE, min_size=1, max_size=6), data=st.data())
def test_garbage_lines_rejected_with_line_numbers(tmp_path_factory, garbage, data):
    lines = (DATA / "all_sensors.txt").read_text().splitlines()
    positions = []
    for g in garbage:
        i = data.draw(st.integers(len(lines) - 7, len(lines)))  # among the data rows
        lines.insert(i, g)
        positions = [p + 1 if p >= i else p for p in positions] + [i]
    p = tmp_path_factory.mktemp("gl") / "x.txt"
    p.write_text("\n".join(lines) + "\n")
    got = read_gnsslogger(p)
    assert sorted(got.unread["line"].to_list()) == sorted(q + 1 for q in positions)
    clean = read_gnsslogger(DATA / "all_sensors.txt")
    for s in STREAMS:
        assert got.streams[s].drop("line").equals(clean.streams[s].drop("line"))
