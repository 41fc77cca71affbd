"""Exceptions that carry a user-facing message naming the file, key or line at fault."""

import errno
import stat


class SightlineError(Exception):
    """Base class: the message is meant for the user as it is."""


class SessionError(SightlineError):
    """A session folder or its ``session.yaml`` cannot be used."""


class ConfigError(SightlineError):
    """``config/config.yaml`` (or a session's ``params:`` override) is invalid."""


class LogError(SightlineError):
    """A sensor log cannot serve: empty, wrong format, a required stream missing, ..."""


class EnvironmentFailure(RuntimeError):
    """A stage failed because of the machine (disk full, an I/O error), not of its input.

    Such a failure is not cached as the session's result: the job fails in Snakemake's terms
    (its outputs are removed) and the next run retries it (docs/reliability.md).
    """


#: errno values that say the machine, not the input, is at fault (the next run may pass)
ENVIRONMENT_ERRNOS = frozenset(
    {errno.ENOSPC, errno.EIO, errno.EDQUOT, errno.ENOMEM, errno.EMFILE, errno.ENFILE,
     errno.ESTALE, errno.EROFS}
)  # fmt: skip

#: how libraries that do not keep ``errno`` (Arrow, polars' Rust I/O) word those errors
ENVIRONMENT_MESSAGES = (
    "no space left on device",
    "disk quota exceeded",
    "input/output error",
    "read-only file system",
    "too many open files",
    "os error 28",
    "os error 5)",
    "os error 122",
)


def file_kind(mode: int) -> str:
    """What a file that is not a regular one is, from its ``st_mode`` (for messages)."""
    for test, name in (
        (stat.S_ISDIR, "a folder"),
        (stat.S_ISFIFO, "a FIFO (named pipe)"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return name
    return "not a regular file"


def environment_cause(exc: BaseException) -> BaseException | None:
    """The error of the machine behind ``exc`` (itself or a cause in its chain), or None.

    An ``OSError`` whose ``errno`` is in :data:`ENVIRONMENT_ERRNOS`, or any exception whose
    message reads like one (:data:`ENVIRONMENT_MESSAGES`): the input does not explain it.
    """
    seen: set[int] = set()
    current: BaseException | None = exc
    while current is not None and id(current) not in seen:
        seen.add(id(current))
        if isinstance(current, EnvironmentFailure):
            return current
        if isinstance(current, OSError) and current.errno in ENVIRONMENT_ERRNOS:
            return current
        if not isinstance(current, SightlineError):
            text = str(current).lower()
            if any(m in text for m in ENVIRONMENT_MESSAGES):
                return current
        current = current.__cause__ or current.__context__
    return None
