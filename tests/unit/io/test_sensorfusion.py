"""Sensor Fusion reader: every pitfall of formats.md section 1, gzip, property tests."""

from __future__ import annotations

import gzip
import math
from pathlib import Path

import numpy as np
import polars as pl
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from support import TEST_DATA

from sightline.errors import LogError
from sightline.io import read_log
from sightline.io.canonical import STREAMS, schema
from sightline.io.sensorfusion import read_sensorfusion

DATA = TEST_DATA / "sensorfusion"


def write_gz(src: Path, dst: Path) -> Path:
    with open(src, "rb") as fh, gzip.GzipFile(dst, "wb", mtime=0) as out:
        out.write(fh.read())
    return dst


@pytest.fixture(scope="module")
def pitfalls():
    return read_sensorfusion(DATA / "pitfalls.txt")


def test_canonical_columns_for_every_stream(pitfalls):
    for s in STREAMS:
        assert pitfalls.streams[s].schema == pl.Schema(schema(s))


def test_values_units_and_line_numbers(pitfalls):
    acc = pitfalls.streams["acc"]
    first = acc.filter(pl.col("line") == 1).row(0, named=True)
    assert first["t_raw"] == 100000.0
    assert first["ax_mps2"] == pytest.approx(0.0123)
    assert first["az_mps2"] == pytest.approx(9.80665)
    gyr = pitfalls.streams["gyr"].filter(pl.col("line") == 2).row(0, named=True)
    assert gyr["gx_rad_s"] == pytest.approx(4.02e-4)  # exponent forms
    assert gyr["gy_rad_s"] == pytest.approx(-1.5e-3)
    gps = pitfalls.streams["gps"].sort("line")
    assert gps["lat_deg"].to_list() == pytest.approx([42.4890544, 42.4890546])
    assert gps["alt_m"].to_list() == pytest.approx([611.2, 611.0])
    assert gps["accuracy_m"].null_count() == 2 and gps["provider"].null_count() == 2
    ori = pitfalls.streams["ori"].row(0, named=True)
    assert (ori["qw"], ori["qz"]) == pytest.approx((0.7071068, 0.7071068))


def test_time_from_earliest_stamp_in_seconds(pitfalls):
    # the earliest canonical stamp is the MAG on line 3 (99998 ms); RSSWIFI's Unix stamp is
    # not canonical and does not move the start
    assert pitfalls.info["t0_raw"] == 99998.0
    assert pitfalls.info["time_base"] == "boot"
    assert pitfalls.info["time_unit_s"] == 1e-3
    mag = pitfalls.streams["mag"].sort("line")
    assert mag["t_s"][0] == 0.0
    acc = pitfalls.streams["acc"].filter(pl.col("line") == 1)
    assert acc["t_s"][0] == pytest.approx(0.002)
    assert pitfalls.info["other_time_bases"]["RSSWIFI"] == {"unix": 1, "boot": 0}


def test_unordered_lines_are_kept_as_read(pitfalls):
    mag = pitfalls.streams["mag"]
    assert mag["line"].to_list() == [3, 8, 27]  # the reader does not sort; validation does


def test_nan_rows_kept_and_duplicates_left_to_validation(pitfalls):
    acc = pitfalls.streams["acc"]
    assert acc.filter(pl.col("ax_mps2").is_nan())["line"].to_list() == [6, 9]
    assert sorted(acc["line"].to_list()) == [1, 6, 9, 10, 11, 29]
    assert math.isnan(pitfalls.streams["gyr"].filter(pl.col("line") == 7)["gy_rad_s"][0])


def test_rejected_lines_with_reasons(pitfalls):
    rej = {(r["line"], r["reason"]) for r in pitfalls.unread.iter_rows(named=True)}
    assert rej == {
        (20, "unknown_tag"),
        (22, "malformed"),
        (23, "field_count"),
        (24, "bad_number"),
        (25, "bad_timestamp"),
        (30, "truncated_last_line"),
    }
    texts = dict(zip(pitfalls.unread["line"], pitfalls.unread["text"], strict=True))
    assert texts[22] == "this is not a sensor line"
    assert texts[30] == "100036\tACC\t0.016\t-0.00"
    assert pitfalls.info["unknown_tags"] == {"HUM": 1}


def test_other_tags_counted_not_kept(pitfalls):
    counts = pitfalls.info["tag_counts"]
    for tag in ("PRS", "LGT", "PRX", "TMP", "BAT", "RAWGYR", "RAWMAG", "RSSWIFI"):
        assert counts[tag] == 1
    assert pitfalls.info["sources"]["gyr"] == "GYR"  # GYR present: RAWGYR not used
    assert pitfalls.info["blank_lines"] == 1
    assert pitfalls.info["lines"] == 30


def test_last_line_with_newline_is_not_truncated(tmp_path):
    text = (DATA / "pitfalls.txt").read_text() + "\n"
    p = tmp_path / "complete.txt"
    p.write_text(text)
    rej = read_sensorfusion(p).unread
    assert rej.filter(pl.col("line") == 30)["reason"].to_list() == ["field_count"]


def test_gzip_reads_the_same(tmp_path, pitfalls):
    gz = write_gz(DATA / "pitfalls.txt", tmp_path / "pitfalls.txt.gz")
    got = read_log(gz)
    assert got.format == "sensorfusion"
    for s in STREAMS:
        assert got.streams[s].equals(pitfalls.streams[s])
    assert got.unread.equals(pitfalls.unread)


def test_gzip_detected_by_content_not_name(tmp_path, pitfalls):
    gz = write_gz(DATA / "pitfalls.txt", tmp_path / "no_suffix")
    assert read_log(gz).streams["acc"].equals(pitfalls.streams["acc"])


def test_raw_fallback_when_calibrated_tag_absent(tmp_path):
    p = tmp_path / "raw_only.txt"
    p.write_text(
        "1000\tRAWGYR\t0.011\t0.021\t0.031\t0.01\t0.02\t0.03\n"
        "1001\tRAWMAG\t31.5\t5.75\t-33.0\t10.0\t10.0\t10.0\n"
        "1002\tACC\t0\t0\t9.8\n"
    )
    got = read_sensorfusion(p)
    g = got.streams["gyr"].row(0, named=True)
    assert (g["gx_rad_s"], g["gy_rad_s"], g["gz_rad_s"]) == pytest.approx((0.001, 0.001, 0.001))
    m = got.streams["mag"].row(0, named=True)
    assert (m["mx_uT"], m["my_uT"], m["mz_uT"]) == pytest.approx((21.5, -4.25, -43.0))
    assert got.info["sources"] == {
        "acc": "ACC",
        "gyr": "RAWGYR minus bias",
        "mag": "RAWMAG minus bias",
    }


def test_crlf_invalid_utf8_and_control_bytes(tmp_path):
    p = tmp_path / "mixed.txt"
    p.write_bytes(
        b"1000\tACC\t0\t0\t9.8\r\n"
        b"1001\tACC\t\xff\xfe\t0\t9.8\r\n"
        b"1002\tACC\t0\t0\t9.8\x1f1003\tACC\t0\t0\t9.8\n"
        b"1004\tMAG\t20\t-5\t-40\r\n"
    )
    got = read_sensorfusion(p)
    assert got.streams["acc"]["line"].to_list() == [1]
    assert got.streams["mag"]["line"].to_list() == [4]
    assert dict(zip(got.unread["line"], got.unread["reason"], strict=True)) == {
        2: "bad_number",
        3: "malformed",
    }


def test_gps_only_log_on_unix_time():
    got = read_sensorfusion(DATA / "gps_only_unix.txt")
    assert got.info["time_base"] == "unix"
    assert got.streams["gps"]["t_s"].to_list() == [0.0, 1.0, 2.0, 3.0, 4.0]
    assert all(got.streams[s].height == 0 for s in ("acc", "gyr", "mag", "ori"))


def test_no_gyroscope_log_has_empty_gyr_frame():
    got = read_sensorfusion(DATA / "no_gyro.txt")
    assert got.streams["gyr"].height == 0
    assert got.streams["gyr"].columns == list(schema("gyr"))
    assert got.streams["acc"].height == 100 and got.streams["gps"].height == 2


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b"", "empty"),
        (b"\n\n   \n", "empty"),
        (b"\x00\x01\x02\x03binary\x00" * 50, "binary"),
    ],
)
def test_unusable_files_raise(tmp_path, content, message):
    p = tmp_path / "bad.txt"
    p.write_bytes(content)
    with pytest.raises(LogError, match=message) as exc:
        read_sensorfusion(p)
    assert str(p) in str(exc.value)


def test_corrupt_gzip_raises(tmp_path):
    p = tmp_path / "bad.txt.gz"
    good = gzip.compress(b"1000\tACC\t0\t0\t9.8\n" * 1000, mtime=0)
    p.write_bytes(good[: len(good) // 2])
    with pytest.raises(LogError, match="gzip|cannot be read"):
        read_sensorfusion(p)


# ------------------------------------------------------------------------------------------
# property-based tests
# ------------------------------------------------------------------------------------------

VALUE = st.floats(min_value=-1e4, max_value=1e4, allow_nan=False, allow_infinity=False)


@st.composite
def valid_lines(draw):
    """A list of valid Sensor Fusion lines (distinct stamps per tag) and what they encode."""
    n = draw(st.integers(min_value=1, max_value=25))
    tags = draw(
        st.lists(st.sampled_from(["ACC", "GYR", "MAG", "GPS", "ORI"]), min_size=n, max_size=n)
    )
    stamps = draw(st.lists(st.integers(0, 10**9), min_size=n, max_size=n, unique=True))
    lines = []
    for tag, t in zip(tags, stamps, strict=True):
        k = 4 if tag == "ORI" else 3
        vals = draw(st.lists(VALUE, min_size=k, max_size=k))
        nan = draw(st.booleans()) and tag != "GPS"
        text = [repr(v) if not (nan and i == 0) else "NaN" for i, v in enumerate(vals)]
        lines.append(f"{t}\t{tag}\t" + "\t".join(text))
    return lines


def _content(parsed):
    """Streams without line numbers, as sorted tuples (NaN-safe)."""
    out = {}
    for s in STREAMS:
        df = parsed.streams[s].drop("line")
        out[s] = sorted(
            tuple("nan" if isinstance(v, float) and math.isnan(v) else v for v in row)
            for row in df.iter_rows()
        )
    return out


@settings(max_examples=40)
@given(lines=valid_lines(), data=st.data())
def test_any_interleaving_parses_to_the_same_streams(tmp_path_factory, lines, data):
    perm = data.draw(st.permutations(lines))
    d = tmp_path_factory.mktemp("perm")
    a, b = d / "a.txt", d / "b.txt"
    a.write_text("\n".join(lines) + "\n")
    b.write_text("\n".join(perm) + "\n")
    pa_, pb = read_sensorfusion(a), read_sensorfusion(b)
    assert pa_.unread.height == 0 and pb.unread.height == 0
    assert _content(pa_) == _content(pb)
    # every valid line is in exactly one stream
    assert sum(df.height for df in pb.streams.values()) == len(lines)


GARBAGE = st.text(
    alphabet=st.characters(blacklist_categories=("Cs",), blacklist_characters="\n\r"),
    min_size=1,
    max_size=60,
).filter(lambda s: s.strip() != "")


def _is_valid_line(text: str) -> bool:
    """True when garbage happens to be a well-formed line of a known tag."""
    parts = [p.strip() for p in text.split("\t")]
    return len(parts) >= 2 and parts[1] in {
        "ACC", "GYR", "MAG", "GPS", "ORI", "RAWGYR", "RAWMAG", "PRS", "LGT", "PRX", "TMP",
        "BAT", "RSSWIFI",
    }  # fmt: skip


@settings(max_examples=40)
@given(lines=valid_lines(), garbage=st.lists(GARBAGE, min_size=1, max_size=8), data=st.data())
def test_garbage_lines_rejected_with_line_numbers(tmp_path_factory, lines, garbage, data):
    garbage = [g for g in garbage if not _is_valid_line(g)]
    mixed = list(lines)
    positions = []
    for g in garbage:
        i = data.draw(st.integers(0, len(mixed)))
        mixed.insert(i, g)
        positions = [p + 1 if p >= i else p for p in positions] + [i]
    d = tmp_path_factory.mktemp("garbage")
    clean, dirty = d / "clean.txt", d / "dirty.txt"
    clean.write_text("\n".join(lines) + "\n")
    dirty.write_bytes(("\n".join(mixed) + "\n").encode("utf-8", errors="surrogatepass"))
    pc, pd = read_sensorfusion(clean), read_sensorfusion(dirty)
    assert sorted(pd.unread["line"].to_list()) == sorted(p + 1 for p in positions)
    assert _content(pc) == _content(pd)


@settings(max_examples=25)
@given(blob=st.lists(st.binary(min_size=1, max_size=40), min_size=1, max_size=10))
def test_random_bytes_never_crash(tmp_path_factory, blob):
    d = tmp_path_factory.mktemp("bytes")
    p = d / "x.txt"
    p.write_bytes(b"1000\tACC\t0\t0\t9.8\n" + b"\n".join(blob) + b"\n")
    try:
        got = read_sensorfusion(p)
    except LogError:
        return  # binary content is refused with a message, never a crash
    assert got.streams["acc"].height >= 1
    n = got.info["lines"]
    assert got.unread["line"].is_between(1, n).all()


def test_numbers_as_java_prints_them(tmp_path):
    p = tmp_path / "java.txt"
    vals = ["9.80665", "-0.004", "4.02E-4", "1.0E10", "-Infinity", "NaN"]
    p.write_text(
        "".join(f"{1000 + i}\tPRS\t{v}\n" for i, v in enumerate(vals)) + "1\tACC\t0\t0\t1\n"
    )
    got = read_sensorfusion(p)
    assert got.unread.height == 0 and got.info["tag_counts"]["PRS"] == len(vals)
    np.testing.assert_equal(got.streams["acc"]["az_mps2"].to_numpy(), [1.0])
