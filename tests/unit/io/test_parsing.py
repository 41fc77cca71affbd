"""The readers' shared pieces: ordered rejection rules, counts, the truncated last line."""

from __future__ import annotations

import gzip

import polars as pl

from sightline.io.lines import plain_text, scan_lines
from sightline.io.parsing import first_reason, mark_truncated_last_line, row_counts


def test_first_reason_takes_the_first_rule_that_holds_and_null_conditions_do_not():
    df = pl.DataFrame({"a": [True, False, None, False], "b": [True, True, True, False]})
    reason = first_reason([(pl.col("a"), "first"), (pl.col("b"), "second")])
    assert df.select(reason.alias("r"))["r"].to_list() == ["first", "second", "second", None]


def test_first_reason_none_keeps_the_row():
    df = pl.DataFrame({"blank": [True, False], "bad": [True, True]})
    reason = first_reason([(pl.col("blank"), None), (pl.col("bad"), "malformed")])
    assert df.select(reason.alias("r"))["r"].to_list() == [None, "malformed"]


def test_row_counts_sorted_and_joined_keys():
    df = pl.DataFrame({"action": ["r", "d", "d"], "reason": ["x", "z", "y"]})
    assert row_counts(df, "reason") == {"x": 1, "y": 1, "z": 1}
    assert list(row_counts(df, "action", "reason")) == ["d:y", "d:z", "r:x"]
    assert row_counts(df.lazy(), "action") == {"d": 2, "r": 1}


def test_truncated_last_line_only_without_final_newline():
    rows = pl.DataFrame({"line": [1, 2], "reason": [None, "field_count"]})
    cut = mark_truncated_last_line(rows, ends_with_newline=False)
    assert cut["reason"].to_list() == [None, "truncated_last_line"]
    assert mark_truncated_last_line(rows, ends_with_newline=True).equals(rows)


def test_a_log_name_with_glob_characters_is_read_as_that_file(tmp_path):
    (tmp_path / "A1 x.txt").write_text("other\n")  # what "A[1] ?.txt" would match as a pattern
    path = tmp_path / "A[1] ?.txt.gz"
    path.write_bytes(gzip.compress(b"first\nsecond\n"))
    with plain_text(path) as text:
        assert scan_lines(text).collect()["text"].to_list() == ["first", "second"]
