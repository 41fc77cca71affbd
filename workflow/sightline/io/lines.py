"""Reading a log as numbered text lines, fast and in bounded memory.

A log is scanned with polars' lazy CSV reader using a separator that text logs never contain
(``\\x1f``, the ASCII unit separator) and no quoting, so each physical line becomes one string
row; blank lines are kept (as nulls) so that row numbers are source line numbers. Invalid
UTF-8 is decoded lossily (the line is then rejected, not the file). A line that does contain
``\\x1f`` is flagged through a second column (``extra``) so it can be rejected as malformed.

Gzip files (detected by their magic bytes, not their name) are decompressed in a streaming
fashion into a temporary file first; the raw file is never modified.
"""

from __future__ import annotations

import gzip
import shutil
import tempfile
import zlib
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path

import polars as pl

from sightline.errors import LogError

GZIP_MAGIC = b"\x1f\x8b"
SNIFF_BYTES = 65536
SEPARATOR = "\x1f"


def is_gzip(path: str | Path) -> bool:
    with open(path, "rb") as fh:
        return fh.read(2) == GZIP_MAGIC


def head_bytes(path: str | Path, n: int = SNIFF_BYTES) -> bytes:
    """The first ``n`` bytes of the (decompressed) content."""
    path = Path(path)
    try:
        if is_gzip(path):
            with gzip.open(path, "rb") as fh:
                return fh.read(n)
        with open(path, "rb") as fh:
            return fh.read(n)
    except (OSError, EOFError, zlib.error) as exc:
        raise LogError(f"{path}: cannot be read: {exc}") from exc


def looks_binary(head: bytes) -> bool:
    """True for content that is not text: more than 5 % NUL or other control bytes.

    A stray NUL or control byte in a text log (a crash, a bad write) only spoils its line.
    """
    if not head:
        return False
    control = sum(head.count(bytes([b])) for b in (*range(0, 9), *range(14, 27), *range(28, 32)))
    return control > 0.05 * len(head)


def check_text(path: str | Path) -> bytes:
    """Raise ``LogError`` for a missing, empty or binary file; return the head bytes."""
    path = Path(path)
    if not path.exists():
        raise LogError(f"{path}: log file does not exist")
    if path.is_dir():
        raise LogError(f"{path}: is a folder, expected a log file")
    head = head_bytes(path)
    if not head.strip():
        raise LogError(f"{path}: the log is empty (no data lines)")
    if looks_binary(head):
        raise LogError(
            f"{path}: the log is binary, not a text log (expected Sensor Fusion, GnssLogger or "
            "CSV text, optionally gzip-compressed)"
        )
    return head


@contextmanager
def plain_text(path: str | Path) -> Iterator[Path]:
    """A path to the uncompressed content of ``path`` (a temporary copy for gzip)."""
    path = Path(path)
    if not is_gzip(path):
        yield path
        return
    with tempfile.TemporaryDirectory(prefix="sightline-") as tmp:
        out = Path(tmp) / (path.stem or "log")
        try:
            with gzip.open(path, "rb") as src, open(out, "wb") as dst:
                shutil.copyfileobj(src, dst, length=1 << 20)
        except (OSError, EOFError, zlib.error) as exc:
            raise LogError(f"{path}: not a valid gzip file: {exc}") from exc
        yield out


def scan_lines(path: str | Path) -> pl.LazyFrame:
    """Lazy frame ``line`` (int64, 1-based), ``text`` (str; null for a blank line), ``bad``.

    ``bad`` is true for a line holding the separator byte ``\\x1f`` (such a line is not text
    of any supported format); its ``text`` then keeps only what precedes the second such byte.
    """
    lf = pl.scan_csv(
        path,
        has_header=False,
        separator=SEPARATOR,
        quote_char=None,
        schema={"text": pl.String, "extra": pl.String},
        encoding="utf8-lossy",
        truncate_ragged_lines=True,
        extra_columns="ignore",
        missing_columns="insert",
        row_index_name="line",
        row_index_offset=1,
        glob=False,  # a log named "A[1].txt" is that file, not a pattern
    )
    bad = pl.col("extra").is_not_null()
    return lf.select(
        pl.col("line").cast(pl.Int64),
        pl.when(bad)
        .then(pl.concat_str([pl.col("text").fill_null(""), pl.lit(SEPARATOR), pl.col("extra")]))
        .otherwise(pl.col("text"))
        .alias("text"),
        bad.alias("bad"),
    )


def fetch_lines(path: str | Path, lines: Iterable[int]) -> dict[int, str]:
    """The text of the given 1-based line numbers of ``path`` (gzip or plain)."""
    wanted = sorted(set(int(n) for n in lines))
    if not wanted:
        return {}
    with plain_text(path) as p:
        df = (
            scan_lines(p)
            .join(pl.LazyFrame({"line": wanted}, schema={"line": pl.Int64}), on="line", how="semi")
            .select("line", pl.col("text").fill_null(""))
            .collect(engine="streaming")
        )
    return dict(zip(df["line"].to_list(), df["text"].to_list(), strict=True))


def ends_with_newline(path: str | Path) -> bool:
    """True when the (uncompressed) file's last byte is a newline."""
    with open(path, "rb") as fh:
        fh.seek(0, 2)
        if fh.tell() == 0:
            return True
        fh.seek(-1, 2)
        return fh.read(1) == b"\n"
