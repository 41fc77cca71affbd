"""Sightline CSV layout: one long file, or one file per stream in a folder."""

from __future__ import annotations

import gzip

import numpy as np
import polars as pl
import pytest

from sightline.errors import LogError
from sightline.io import read_log
from sightline.io.canonical import STREAMS, schema
from sightline.io.csvlog import read_csv_log

LONG = (
    "# exported by some app\n"
    "stream,t_ms,ax_mps2,ay_mps2,az_mps2,gx_rad_s,gy_rad_s,gz_rad_s,mx_uT,my_uT,mz_uT,"
    "lat_deg,lon_deg,alt_m,accuracy_m,provider,qw,qx,qy,qz,comment\n"
    "acc,1000,0.1,0.2,9.8,,,,,,,,,,,,,,,,\n"
    "gyr,1001,,,,0.01,0.02,0.03,,,,,,,,,,,,,\n"
    "mag,1002,,,,,,,20,-5,-40,,,,,,,,,,\n"
    "gps,1500,,,,,,,,,,42.1,-71.2,,4.5,fused,,,,,hello\n"
    "ori,1003,,,,,,,,,,,,,,,1,0,0,0,\n"
    "acc,1010,NaN,0.2,9.8,,,,,,,,,,,,,,,,\n"
    "acc,1020,,0.2,9.8,,,,,,,,,,,,,,,,\n"
    "acc,1030,x,0.2,9.8,,,,,,,,,,,,,,,,\n"
    "baro,1040,,,,,,,,,,,,,,,,,,,\n"
    "acc,1050,0.1\n"
)


def test_long_layout(tmp_path):
    p = tmp_path / "long.csv"
    p.write_text(LONG)
    got = read_log(p)
    assert got.format == "csv" and got.info["layout"] == "long"
    for s in STREAMS:
        assert got.streams[s].schema == pl.Schema(schema(s))
        assert got.streams[s].height >= 1
    acc = got.streams["acc"].sort("line")
    assert acc["line"].to_list() == [3, 8]
    assert np.isnan(acc["ax_mps2"][1])
    gps = got.streams["gps"].row(0, named=True)
    assert gps["lat_deg"] == 42.1 and gps["accuracy_m"] == 4.5 and gps["provider"] == "fused"
    assert np.isnan(gps["alt_m"])  # empty optional altitude -> NaN
    assert got.streams["gyr"]["t_s"][0] == pytest.approx(0.001)
    assert got.info["time_column"] == "t_ms" and got.info["ignored_columns"] == ["comment"]
    assert dict(zip(got.unread["line"], got.unread["reason"], strict=True)) == {
        9: "missing_value",
        10: "bad_number",
        11: "unknown_tag",
        12: "field_count",
    }


def test_per_stream_folder_with_gzip_member(tmp_path):
    folder = tmp_path / "phone"
    folder.mkdir()
    (folder / "acc.csv").write_text("t_s,ax_mps2,ay_mps2,az_mps2\n10.0,0,0,9.8\n10.01,0,0,9.81\n")
    (folder / "mag.csv").write_text("t_s,mx_uT,my_uT,mz_uT\n10.005,20,-5,-40\n")
    with gzip.open(folder / "gps.csv.gz", "wt") as fh:
        fh.write("t_s,lat_deg,lon_deg\n9.5,42.0,-71.0\nbad,42.0,-71.0\n")
    got = read_csv_log(folder)
    assert got.info["layout"] == "per_stream"
    assert got.streams["acc"].height == 2 and got.streams["gyr"].height == 0
    assert got.streams["gps"]["t_s"][0] == 0.0  # earliest stamp of any stream
    assert got.streams["acc"]["t_s"].to_list() == pytest.approx([0.5, 0.51])
    assert got.unread.row(0, named=True) | {"text": None} == {
        "stream": "gps",
        "line": 3,
        "reason": "bad_timestamp",
        "action": "dropped",
        "text": None,
    }
    assert set(got.info["stream_files"]) == {"acc", "mag", "gps"}


@pytest.mark.parametrize(
    ("header", "message"),
    [
        ("stream,ax_mps2,ay_mps2,az_mps2", "time column"),
        ("stream,t_s,t_ms,ax_mps2", "time column"),
        ("t_ms,ax_mps2,ay_mps2,az_mps2", "'stream' column"),
    ],
)
def test_header_errors(tmp_path, header, message):
    p = tmp_path / "h.csv"
    p.write_text(header + "\nacc,1,2,3\n")
    with pytest.raises(LogError, match=message):
        read_csv_log(p)


def test_folder_without_stream_files(tmp_path):
    with pytest.raises(LogError, match="per-stream"):
        read_log(tmp_path)


def test_per_stream_files_must_share_the_time_unit(tmp_path):
    (tmp_path / "acc.csv").write_text("t_s,ax_mps2,ay_mps2,az_mps2\n1,0,0,9.8\n")
    (tmp_path / "mag.csv").write_text("t_ms,mx_uT,my_uT,mz_uT\n1,20,-5,-40\n")
    with pytest.raises(LogError, match="different time columns"):
        read_csv_log(tmp_path)
