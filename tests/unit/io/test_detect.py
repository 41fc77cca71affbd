"""Format detection from content, and the errors of read_log."""

from __future__ import annotations

import gzip

import pytest
from support import TEST_DATA

from sightline.errors import LogError
from sightline.io import read_log
from sightline.io.detect import detect_format, sniff

TESTS = TEST_DATA


@pytest.mark.parametrize(
    ("path", "fmt"),
    [
        (TESTS / "sensorfusion" / "pitfalls.txt", "sensorfusion"),
        (TESTS / "sensorfusion" / "gps_only_unix.txt", "sensorfusion"),
        (TESTS / "gnsslogger" / "Pixel4_GnssLog.txt", "gnsslogger"),
        (TESTS / "gnsslogger" / "all_sensors.txt", "gnsslogger"),
        (TESTS / "gnsslogger" / "pixel6.txt", "gnsslogger"),
    ],
)
def test_detects_real_and_hand_made_logs(path, fmt):
    assert detect_format(path)[0] == fmt


def test_detects_csv_and_gzip(tmp_path):
    p = tmp_path / "a.csv"
    p.write_text("# note\nstream,t_ms,ax_mps2,ay_mps2,az_mps2\nacc,1,0,0,9.8\n")
    assert detect_format(p)[0] == "csv"
    gz = tmp_path / "b.bin"
    gz.write_bytes(gzip.compress(p.read_bytes(), mtime=0))
    assert detect_format(gz)[0] == "csv"


def test_sniff_evidence_names_the_line():
    fmt, why = sniff("\n\n1000\tACC\t0\t0\t9.8\n")
    assert fmt == "sensorfusion" and "line 3" in why
    assert sniff("hello world\nfoo\n")[0] is None


@pytest.mark.parametrize(
    ("given", "path"),
    [
        ("gnsslogger", TESTS / "sensorfusion" / "pitfalls.txt"),
        ("sensorfusion", TESTS / "gnsslogger" / "pixel6.txt"),
        ("csv", TESTS / "gnsslogger" / "all_sensors.txt"),
    ],
)
def test_wrong_format_given_is_an_error(given, path):
    with pytest.raises(LogError, match=f"format '{given}' was given") as exc:
        read_log(path, given)
    assert str(path) in str(exc.value)


def test_unknown_format_name():
    with pytest.raises(LogError, match="unknown format"):
        read_log(TESTS / "sensorfusion" / "pitfalls.txt", "matlab")


def test_unrecognised_and_missing(tmp_path):
    p = tmp_path / "notes.txt"
    p.write_text("shopping list\nmilk\n")
    with pytest.raises(LogError, match="not a supported log format"):
        read_log(p)
    with pytest.raises(LogError, match="no sample could be read as sensorfusion"):
        read_log(p, "sensorfusion")
    with pytest.raises(LogError, match="does not exist"):
        read_log(tmp_path / "missing.txt")


def test_only_unknown_tags_reads_nothing(tmp_path):
    p = tmp_path / "other.txt"
    p.write_text("1000\tFOO\t1\n1001\tBAR\t2\n")
    with pytest.raises(LogError, match="no sample could be read") as exc:
        read_log(p)
    assert "unknown_tag" in str(exc.value)
