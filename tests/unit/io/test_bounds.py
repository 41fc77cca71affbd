"""Logs are read within bounds: regular files only, inside the session folder, size and line
length checked while streaming (issue #20)."""

from __future__ import annotations

import gzip
import os
import signal
from pathlib import Path

import pytest
from support import TEST_DATA

from sightline.errors import LogError
from sightline.io import ReadLimits, read_log
from sightline.io import lines as lines_mod
from sightline.io.lines import fetch_lines, plain_text, regular_file

SMALL = TEST_DATA / "sensorfusion" / "no_gyro.txt"
LINE = b"60129048\tGYR\t-0.0026632\t0.0079896\t0.01012016\n"


@pytest.fixture
def alarm():
    """Fail (instead of hanging the suite) when the code under test blocks for 10 s."""

    def _raise(*_):
        raise TimeoutError("blocked")

    old = signal.signal(signal.SIGALRM, _raise)
    signal.alarm(10)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


def test_a_fifo_is_refused_without_being_opened(tmp_path, alarm):
    fifo = tmp_path / "A.txt"
    os.mkfifo(fifo)
    with pytest.raises(LogError, match=r"A\.txt: is a FIFO .*regular file"):
        read_log(fifo)
    with pytest.raises(LogError, match="FIFO"):
        read_log(fifo, "sensorfusion")


def test_a_device_is_refused(alarm):
    with pytest.raises(LogError, match="/dev/zero: is a character device"):
        read_log("/dev/zero", "sensorfusion")


def test_a_link_out_of_the_session_folder_is_refused_before_reading(tmp_path):
    session = tmp_path / "session"
    session.mkdir()
    (session / "inside.txt").symlink_to(SMALL)
    with pytest.raises(LogError, match="symbolic link leading outside the session folder"):
        read_log(session / "inside.txt", root=session)
    (session / "copy.txt").write_bytes(SMALL.read_bytes())
    (session / "link.txt").symlink_to("copy.txt")
    assert read_log(session / "link.txt", root=session).streams["acc"].height > 0
    assert read_log(session / "inside.txt").streams["acc"].height > 0  # no root: no check


def test_a_per_stream_folder_file_linked_outside_is_refused(tmp_path):
    session = tmp_path / "session"
    (session / "log").mkdir(parents=True)
    outside = tmp_path / "acc.csv"
    outside.write_text("t_ms,ax_mps2,ay_mps2,az_mps2\n0,0,0,9.8\n")
    (session / "log" / "acc.csv").symlink_to(outside)
    with pytest.raises(LogError, match="acc.csv: is a symbolic link leading outside"):
        read_log(session / "log", root=session)


def test_a_gzip_bomb_stops_at_the_size_limit(tmp_path):
    bomb = tmp_path / "bomb.txt.gz"
    with gzip.open(bomb, "wb") as fh:
        fh.write(LINE * (4_000_000 // len(LINE)))
    limits = ReadLimits(max_bytes=1_000_000)
    with pytest.raises(LogError, match=r"bomb\.txt\.gz: its content is larger than 1000000 bytes"):
        read_log(bomb, limits=limits)
    assert read_log(bomb).streams["gyr"].height == 4_000_000 // len(LINE)


@pytest.mark.parametrize("gz", [False, True])
def test_a_line_over_the_limit_is_named_before_any_reader_sees_it(tmp_path, gz):
    path = tmp_path / ("long.txt.gz" if gz else "long.txt")
    data = LINE * 3 + b"1\tACC\t" + b"9" * 5_000_000  # no newline at the end
    path.write_bytes(gzip.compress(data) if gz else data)
    with pytest.raises(LogError, match=r"long\.txt(\.gz)?: line 4 is longer than 4096 bytes"):
        read_log(path)
    assert read_log(path, limits=ReadLimits(max_line_bytes=10_000_000)).streams["gyr"].height == 3


@pytest.mark.parametrize("chunk", [1, 5, 7, 46, 1 << 20])
def test_line_numbers_are_exact_across_chunk_boundaries(tmp_path, monkeypatch, chunk):
    monkeypatch.setattr(lines_mod, "CHUNK_BYTES", chunk)
    path = tmp_path / "log.txt"
    limits = ReadLimits(max_line_bytes=len(LINE) - 1)  # LINE fits (without its newline)
    path.write_bytes(LINE * 5 + b"x" * len(LINE) + b"\n" + LINE)
    with pytest.raises(LogError, match="line 6 is longer"):
        with plain_text(path, limits):
            pass
    path.write_bytes(LINE * 7)
    with plain_text(path, limits) as p:
        assert Path(p).read_bytes() == LINE * 7


def test_fetch_lines_reads_within_the_limits(tmp_path):
    path = tmp_path / "log.txt.gz"
    path.write_bytes(gzip.compress(LINE * 10))
    assert fetch_lines(path, [2]) == {2: LINE.decode().rstrip("\n")}
    with pytest.raises(LogError, match="larger than"):
        fetch_lines(path, [2], ReadLimits(max_bytes=len(LINE) * 5))


def test_regular_file_names_the_missing_file(tmp_path):
    with pytest.raises(LogError, match="nothing.txt: log file does not exist"):
        regular_file(tmp_path / "nothing.txt")


def test_limits_from_the_config_section():
    assert ReadLimits.from_config({"log_max_bytes": 10, "line_max_bytes": 20}) == ReadLimits(10, 20)
    assert ReadLimits.from_config(None) == ReadLimits()
