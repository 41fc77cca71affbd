"""The random stream of a Monte Carlo study: fixed-size blocks of draws, and chunks of blocks.

A study's ``iterations`` draws are cut into ``n_blocks = ceil(iterations / block_draws)``
blocks of ``block_draws`` draws (the last one may be shorter). Block ``b`` draws its
standard normals from ``numpy.random.default_rng(SeedSequence(seed).spawn(n_blocks)[b])``, so
a block's draws depend only on the seed, the block size and ``b``: not on how many jobs the
study is split into, nor on which job draws it. A chunk is a run of whole, consecutive blocks
(:func:`chunk_blocks`); each chunk job returns one set of partial results per block, and the
gather combines them in block order, so every float sum is taken in the same order whatever
the chunk count (:mod:`sightline.studies.moments`). Within a block every configuration of the
study uses the same draws (common random numbers).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from typing import Any, TypeVar

import numpy as np
import polars as pl
from numpy.typing import NDArray

T = TypeVar("T")


def n_blocks(iterations: int, block_draws: int) -> int:
    """Blocks of a study: ``ceil(iterations / block_draws)``."""
    if iterations < 1 or block_draws < 1:
        raise ValueError(f"iterations ({iterations}) and block_draws ({block_draws}) must be >= 1")
    return -(-int(iterations) // int(block_draws))


def block_size(iterations: int, block_draws: int, block: int) -> int:
    """Draws in ``block``: ``block_draws``, except the last block, which holds the rest."""
    start = block * block_draws
    if not 0 <= block < n_blocks(iterations, block_draws):
        raise ValueError(f"block {block} outside 0..{n_blocks(iterations, block_draws) - 1}")
    return int(min(block_draws, iterations - start))


def chunk_blocks(total_blocks: int, chunks: int, chunk: int) -> range:
    """The blocks of chunk ``chunk`` (0-based) of ``chunks``: consecutive, as even as can be.

    Chunk ``k`` holds blocks ``floor(k B / K) .. floor((k + 1) B / K) - 1``; when there are more
    chunks than blocks some chunks are empty.
    """
    if chunks < 1 or not 0 <= chunk < chunks:
        raise ValueError(f"chunk {chunk} of {chunks}: expected 0 <= chunk < chunks")
    return range(chunk * total_blocks // chunks, (chunk + 1) * total_blocks // chunks)


def block_seed(seed: int, block: int) -> np.random.SeedSequence:
    """``SeedSequence(seed).spawn(n)[block]`` for any ``n > block`` (the spawn key is the index)."""
    return np.random.SeedSequence(int(seed), spawn_key=(int(block),))


def block_normals(seed: int, block: int, size: int, n_inputs: int) -> NDArray[np.float64]:
    """Standard-normal draws (size, n_inputs) of one block."""
    return np.random.default_rng(block_seed(seed, block)).standard_normal((size, n_inputs))


def blocks_of(
    seed: int, iterations: int, block_draws: int, n_inputs: int, blocks: range | None = None
) -> Iterator[tuple[int, NDArray[np.float64]]]:
    """``(block, draws (size, n_inputs))`` of ``blocks`` (default: every block), in order."""
    total = n_blocks(iterations, block_draws)
    for b in range(total) if blocks is None else blocks:
        yield b, block_normals(seed, b, block_size(iterations, block_draws, b), n_inputs)


# --------------------------------------------------------------------------------------------
# chunk tables: the raw samples of the small studies, and running a study in one process
# --------------------------------------------------------------------------------------------

#: ``status`` of a draw in a samples table.
KEPT, BEHIND, PARALLEL = 0, 1, 2


def samples_frame(block: int, err: NDArray, behind: NDArray, parallel: NDArray) -> pl.DataFrame:
    """One block's raw errors ``err`` (C, N, D) as rows ``block, config, status, err_*_m``.

    Rows go by configuration, then draw; ``status`` is :data:`KEPT`, :data:`BEHIND` (a
    solution behind an observer) or :data:`PARALLEL`, whose errors are NaN.
    """
    c, n, dim = err.shape
    status = np.where(parallel, PARALLEL, np.where(behind, BEHIND, KEPT)).astype(np.int8)
    cols = {
        "block": np.full(c * n, block, np.int32),
        "config": np.repeat(np.arange(c, dtype=np.int32), n),
        "status": status.reshape(-1),
    }
    cols.update({f"err_{a}_m": err[..., i].reshape(-1) for i, a in enumerate("xyz"[:dim])})
    return pl.DataFrame(cols)


def empty_samples(dim: int) -> pl.DataFrame:
    """A samples table without rows (a chunk without blocks)."""
    schema = {"block": pl.Int32, "config": pl.Int32, "status": pl.Int8}
    schema.update({f"err_{a}_m": pl.Float64 for a in "xyz"[:dim]})
    return pl.DataFrame(schema=schema)


def gather_samples(
    parts: Iterable[pl.DataFrame], total_blocks: int, n_configs: int, dim: int, what: str
) -> tuple[NDArray, NDArray]:
    """Errors (C, N, D) and statuses (C, N) of every block, in block then draw order.

    Raises ``ValueError`` unless the chunks' tables hold every block once, with every
    configuration.
    """
    df = pl.concat(list(parts))
    got = df["block"].unique().sort().to_list()
    if got != list(range(total_blocks)):
        raise ValueError(
            f"{what}: the chunks hold blocks {got[:3]}..{got[-3:]}, expected every block "
            f"0..{total_blocks - 1} once"
        )
    df = df.sort(["config", "block"], maintain_order=True)
    n = df.height // n_configs
    if n * n_configs != df.height:
        raise ValueError(f"{what}: configurations with different numbers of draws")
    cols = [f"err_{a}_m" for a in "xyz"[:dim]]
    err = df.select(cols).to_numpy().reshape(n_configs, n, dim)
    return np.ascontiguousarray(err), df["status"].to_numpy().reshape(n_configs, n)


def run_in_process(
    chunk: Callable[[Any, range], Mapping[str, pl.DataFrame]],
    gather: Callable[[Any, Mapping[str, Sequence[pl.DataFrame]]], T],
    cfg: Any,
    chunks: int = 1,
) -> T:
    """A whole study in this process: its ``chunks`` chunks one after another, then the gather.

    The same result as the pipeline's chunk and gather jobs (tests, benchmarks).
    """
    total = n_blocks(int(cfg.iterations), int(cfg.block_draws))
    parts = [chunk(cfg, chunk_blocks(total, chunks, k)) for k in range(chunks)]
    return gather(cfg, {name: [p[name] for p in parts] for name in parts[0]})
