"""Pieces of ``sightline audit --rebuild``: tables compared value by value at the stated
tolerances, the copy of the sources (outside ones linked at their relative place)."""

from __future__ import annotations

from pathlib import Path

import polars as pl

from sightline.audit.lineage import Node
from sightline.audit.rebuild import _copy_sources, _depth_outside, compare, compare_tables


def test_tables_are_compared_value_by_value(tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    pl.DataFrame({"x": [1.0, 2.0], "s": ["p", "q"], "n": [1, 2]}).write_csv(a)
    pl.DataFrame({"x": [1.0, 2.0 + 1e-12], "s": ["p", "q"], "n": [1, 2]}).write_csv(b)
    ok, detail = compare_tables(a, b, rtol=1e-9, atol=0.0)
    assert ok and "largest difference 1e-12" in detail
    ok, detail = compare_tables(a, b, rtol=0.0, atol=0.0)
    assert not ok and detail.startswith("x: 1 of 2 rows differ (row 1")
    pl.DataFrame({"x": [1.0, 2.0], "s": ["p", "Q"], "n": [1, 2]}).write_csv(b)
    ok, detail = compare_tables(a, b, rtol=1e-9, atol=1e-12)
    assert not ok and detail.startswith("s: 1 of 2 rows differ")
    pl.DataFrame({"x": [1.0], "s": ["p"], "n": [1]}).write_csv(b)
    assert compare_tables(a, b, 1e-9, 1e-12) == (False, "2 rows here, 1 rebuilt")


def test_compare_says_identical_equal_or_differs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    there = tmp_path / "there"
    (there / "r").mkdir(parents=True)
    Path("r").mkdir()
    Path("r/t.csv").write_text("x\n1.0\n")
    (there / "r/t.csv").write_text("x\n1.0\n")
    assert compare("r/t.csv", there, 1e-9, 1e-12)[0] == "identical"
    (there / "r/t.csv").write_text("x\n1.0000000000001\n")
    assert compare("r/t.csv", there, 1e-9, 1e-12)[0] == "equal"
    (there / "r/t.csv").write_text("x\n1.5\n")
    assert compare("r/t.csv", there, 1e-9, 1e-12)[0] == "differs"
    (there / "r/t.csv").unlink()
    assert compare("r/t.csv", there, 1e-9, 1e-12) == ("missing", "not made by the rebuild")


def test_sources_are_copied_and_outside_ones_linked(tmp_path, monkeypatch):
    work = tmp_path / "repo"
    (work / "raw/s").mkdir(parents=True)
    (work / "raw/s/session.yaml").write_text("kind: x\n")
    (work / "raw/s/A.txt").write_text("1\n")
    (work / "data").mkdir()
    (work / "data/d.yaml").write_text("a: 1\n")
    (tmp_path / "shared/trials").mkdir(parents=True)
    (tmp_path / "shared/trials/t1.csv").write_text("t\n")
    monkeypatch.chdir(work)
    ids = ["raw/s/A.txt", "data/d.yaml", "../shared/trials/t1.csv"]
    sources = [Node(i, "source", i) for i in ids]
    assert _depth_outside(sources) == 1
    there = tmp_path / "tmp" / "up" / "work"
    there.mkdir(parents=True)
    assert _copy_sources(sources, "raw", there) == []
    assert (there / "raw/s/session.yaml").is_file()  # the whole session folder
    assert (there / "data/d.yaml").read_text() == "a: 1\n"
    linked = tmp_path / "tmp" / "up" / "shared/trials/t1.csv"
    assert linked.is_symlink() and linked.read_text() == "t\n"
    assert _copy_sources([Node("/abs/x", "source", "/abs/x")], "raw", there) == ["/abs/x"]
