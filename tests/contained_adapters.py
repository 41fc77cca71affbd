"""Adapters that misbehave, for the tests of contained stages (importable by a child process:
``tests/`` is on the path of the test run and of the forkserver it starts)."""

from __future__ import annotations

import errno
import os
import time

from sightline.provenance import write_json


class FakePanic(BaseException):
    """Like polars' ``PanicException``: derives from ``BaseException``, not ``Exception``."""


def ok(input, output, params, wildcards, log) -> None:  # noqa: A002
    write_json({"pid": os.getpid()}, output[0], "test", {}, [])


def panic(input, output, params, wildcards, log) -> None:  # noqa: A002
    raise FakePanic("called `Option::unwrap()` on a `None` value")


def no_memory(input, output, params, wildcards, log) -> None:  # noqa: A002
    raise MemoryError()


def abort(input, output, params, wildcards, log) -> None:  # noqa: A002
    os.write(2, b"thread '<unnamed>' panicked at polars: line too long\n")
    os.abort()


def hang(input, output, params, wildcards, log) -> None:  # noqa: A002
    time.sleep(600)


def disk_full(input, output, params, wildcards, log) -> None:  # noqa: A002
    with open(output[0], "w") as fh:
        fh.write("partial")
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), output[0])


def hog(input, output, params, wildcards, log) -> None:  # noqa: A002
    """Touches memory page by page until it is stopped (about 600 MB at most)."""
    kept = []
    for _ in range(60):
        block = bytearray(10_000_000)
        block[::4096] = b"x" * len(block[::4096])
        kept.append(block)
        time.sleep(0.02)
    time.sleep(600)
