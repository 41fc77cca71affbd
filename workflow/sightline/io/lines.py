"""Reading a log as numbered text lines, fast and in bounded memory.

A log is scanned with polars' lazy CSV reader using a separator that text logs never contain
(``\\x1f``, the ASCII unit separator) and no quoting, so each physical line becomes one string
row; blank lines are kept (as nulls) so that row numbers are source line numbers. Invalid
UTF-8 is decoded lossily (the line is then rejected, not the file). A line that does contain
``\\x1f`` is flagged through a second column (``extra``) so it can be rejected as malformed.

Gzip files (detected by their magic bytes, not their name) are decompressed in a streaming
fashion into a temporary file first; the raw file is never modified.

Reading is bounded (:class:`ReadLimits`, the config section ``limits``): only regular files
are opened (a FIFO or a device is refused after ``os.stat``, never opened), a log may be
refused when it is a symbolic link leading out of its session folder, and the content is
streamed once in chunks before any reader sees it, counting its bytes (after decompression)
and measuring its longest line, so that a gzip bomb or a line of 100 MB fails within the
first chunks past the limit, in memory of one chunk, with a message naming the file and line.
"""

from __future__ import annotations

import gzip
import os
import stat
import tempfile
import zlib
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO

import polars as pl

from sightline.errors import LogError, environment_cause, file_kind

GZIP_MAGIC = b"\x1f\x8b"
SNIFF_BYTES = 65536
SEPARATOR = "\x1f"
#: bytes read (and, for gzip, decompressed) at a time while checking a log's bounds
CHUNK_BYTES = 1 << 20


@dataclass(frozen=True)
class ReadLimits:
    """Bounds on reading one log file (the config section ``limits``).

    Attributes
    ----------
    max_bytes : int
        Largest content, bytes after gzip decompression (``limits.log_max_bytes``).
    max_line_bytes : int
        Longest line, bytes without its newline (``limits.line_max_bytes``).
    """

    max_bytes: int = 2_000_000_000
    max_line_bytes: int = 4096

    @classmethod
    def from_config(cls, limits: Mapping[str, Any] | None) -> ReadLimits:
        """From the config section ``limits`` (keys left out take the defaults)."""
        limits = limits or {}
        default = cls()
        return cls(
            int(limits.get("log_max_bytes", default.max_bytes)),
            int(limits.get("line_max_bytes", default.max_line_bytes)),
        )


DEFAULT_LIMITS = ReadLimits()


def is_environment_error(exc: BaseException) -> bool:
    """True for an error of the machine (disk full, I/O error, ...), not of the input."""
    return environment_cause(exc) is not None


def regular_file(path: str | Path, root: str | Path | None = None) -> Path:
    """``path``, checked to be a regular file (inside ``root`` when given) without opening it.

    Raises
    ------
    LogError
        Missing, not a regular file (a FIFO, a device, a socket, a folder), or a symbolic link
        that leads out of ``root`` (the session folder); the message names ``path``.
    OSError
        An error of the machine (:func:`is_environment_error`), left for the caller.
    """
    path = Path(path)
    if root is not None and not inside(path, root):
        raise LogError(
            f"{path}: is a symbolic link leading outside the session folder {root}; a log "
            "must lie in its session folder (copy the file there)"
        )
    try:
        mode = os.stat(path).st_mode  # follows links; never opens (a FIFO would block)
    except FileNotFoundError:
        raise LogError(f"{path}: log file does not exist") from None
    except OSError as exc:
        if is_environment_error(exc):
            raise
        raise LogError(f"{path}: cannot be read: {exc.strerror or exc}") from exc
    if not stat.S_ISREG(mode):
        raise LogError(f"{path}: is {file_kind(mode)}; a log must be a regular file")
    return path


def inside(path: str | Path, root: str | Path) -> bool:
    """True when ``path``, with every symbolic link resolved, lies in ``root`` (resolved)."""
    return Path(path).resolve().is_relative_to(Path(root).resolve())


def _open_regular(path: Path) -> BinaryIO:
    """Open a regular file for reading without ever blocking on a FIFO (checked again)."""
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise LogError(f"{path}: is not a regular file; a log must be a regular file")
    os.set_blocking(fd, True)
    return os.fdopen(fd, "rb")


def is_gzip(path: str | Path) -> bool:
    with _open_regular(Path(path)) as fh:
        return fh.read(2) == GZIP_MAGIC


def head_bytes(path: str | Path, n: int = SNIFF_BYTES) -> bytes:
    """The first ``n`` bytes of the (decompressed) content."""
    path = regular_file(path)
    try:
        with _content(path) as fh:
            return fh.read(n)
    except (OSError, EOFError, zlib.error) as exc:
        if is_environment_error(exc):
            raise
        raise LogError(f"{path}: cannot be read: {exc}") from exc


@contextmanager
def _content(path: Path) -> Iterator[BinaryIO]:
    """The (decompressed) content of a regular file, as a binary stream."""
    with _open_regular(path) as raw:
        if raw.read(2) == GZIP_MAGIC:
            raw.seek(0)
            with gzip.GzipFile(fileobj=raw, mode="rb") as fh:
                yield fh  # type: ignore[misc]
        else:
            raw.seek(0)
            yield raw


def looks_binary(head: bytes) -> bool:
    """True for content that is not text: more than 5 % NUL or other control bytes.

    A stray NUL or control byte in a text log (a crash, a bad write) only spoils its line.
    """
    if not head:
        return False
    control = sum(head.count(bytes([b])) for b in (*range(0, 9), *range(14, 27), *range(28, 32)))
    return control > 0.05 * len(head)


def check_text(path: str | Path, root: str | Path | None = None) -> bytes:
    """Raise ``LogError`` for a missing, empty or binary file, or one that is not a regular
    file (in ``root``, when given: :func:`regular_file`); return the head bytes."""
    path = Path(path)
    if path.is_dir() and not path.is_symlink():
        raise LogError(f"{path}: is a folder, expected a log file")
    regular_file(path, root)
    head = head_bytes(path)
    if not head.strip():
        raise LogError(f"{path}: the log is empty (no data lines)")
    if looks_binary(head):
        raise LogError(
            f"{path}: the log is binary, not a text log (expected Sensor Fusion, GnssLogger or "
            "CSV text, optionally gzip-compressed)"
        )
    return head


class _Bounds:
    """The running checks of one log's content, chunk by chunk: size and longest line."""

    def __init__(self, path: Path, limits: ReadLimits):
        self.path, self.limits = path, limits
        self.total = 0  # bytes so far
        self.line = 1  # 1-based number of the line being read
        self.run = 0  # bytes of that line so far

    def _too_long(self, line: int) -> LogError:
        return LogError(
            f"{self.path}: line {line} is longer than {self.limits.max_line_bytes} bytes "
            "(limits.line_max_bytes); a log line is a few hundred bytes at most, so this is "
            "not a log of a supported format (or it is damaged)"
        )

    def feed(self, chunk: bytes) -> None:
        self.total += len(chunk)
        longest = self.limits.max_line_bytes
        parts = chunk.split(b"\n")
        if self.run + len(parts[0]) > longest:
            raise self._too_long(self.line)
        if len(parts) > 1:
            inner = parts[1:-1]
            if inner and max(map(len, inner)) > longest:
                k = next(i for i, p in enumerate(inner) if len(p) > longest)
                raise self._too_long(self.line + 1 + k)
            self.line += len(parts) - 1
            self.run = len(parts[-1])
        else:
            self.run += len(parts[0])
        if self.total > self.limits.max_bytes:
            raise LogError(
                f"{self.path}: its content is larger than {self.limits.max_bytes} bytes "
                f"(limits.log_max_bytes, counted after decompression; line {self.line} was "
                "being read when the limit was passed)"
            )


def _stream_checked(path: Path, limits: ReadLimits, sink: BinaryIO | None) -> None:
    """Read the whole (decompressed) content once, within ``limits``; copy it to ``sink``."""
    bounds = _Bounds(path, limits)
    try:
        with _content(path) as src:
            while chunk := src.read(CHUNK_BYTES):
                bounds.feed(chunk)
                if sink is not None:
                    sink.write(chunk)
    except (OSError, EOFError, zlib.error) as exc:
        if is_environment_error(exc):
            raise
        raise LogError(f"{path}: cannot be read (not a valid gzip file?): {exc}") from exc


@contextmanager
def plain_text(path: str | Path, limits: ReadLimits | None = None) -> Iterator[Path]:
    """A path to the uncompressed content of ``path`` (a temporary copy for gzip), checked.

    The content is streamed once within ``limits`` (default :data:`DEFAULT_LIMITS`) before
    the path is handed out: a log over a limit raises ``LogError`` naming the file and line.
    """
    path = regular_file(path)
    limits = limits or DEFAULT_LIMITS
    if not is_gzip(path):
        _stream_checked(path, limits, None)
        yield path
        return
    with tempfile.TemporaryDirectory(prefix="sightline-") as tmp:
        out = Path(tmp) / (path.stem or "log")
        with open(out, "wb") as dst:
            _stream_checked(path, limits, dst)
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


def fetch_lines(
    path: str | Path, lines: Iterable[int], limits: ReadLimits | None = None
) -> dict[int, str]:
    """The text of the given 1-based line numbers of ``path`` (gzip or plain)."""
    wanted = sorted(set(int(n) for n in lines))
    if not wanted:
        return {}
    with plain_text(path, limits) as p:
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
