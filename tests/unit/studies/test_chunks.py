"""Chunked Monte Carlo: the block stream, chunks of blocks, and results identical for any
chunk count (sightline.studies.blocks, sightline.studies.moments)."""

from __future__ import annotations

import numpy as np
import polars as pl
import pytest
from support import tiny_studies

from sightline.settings.studies import Studies
from sightline.studies import blocks, efficiency, mc2d, mc3d, moments

pytestmark = pytest.mark.xdist_group("studies_numba")

TINY = Studies.from_mapping(tiny_studies(), "studies")

#: (chunk step, gather step) of every Monte Carlo study.
STUDIES = {
    "mc2d_static": (mc2d.mc2d_static_chunk, mc2d.mc2d_static_gather),
    "mc2d_distance": (mc2d.mc2d_distance_chunk, mc2d.mc2d_distance_gather),
    "angle_sweep_2d": (mc2d.angle_sweep_2d_chunk, mc2d.angle_sweep_2d_gather),
    "mc3d_static": (mc3d.mc3d_static_chunk, mc3d.mc3d_static_gather),
    "mc3d_noise_sweep": (mc3d.mc3d_noise_sweep_chunk, mc3d.mc3d_noise_sweep_gather),
    "mc3d_moving": (mc3d.mc3d_moving_chunk, mc3d.mc3d_moving_gather),
    "efficiency": (efficiency.efficiency_chunk, efficiency.efficiency_gather),
}


def test_block_layout():
    assert blocks.n_blocks(25_000, 1000) == 25 and blocks.n_blocks(25_001, 1000) == 26
    assert [blocks.block_size(2500, 1000, b) for b in range(3)] == [1000, 1000, 500]
    for total, chunks in ((25, 7), (8, 8), (3, 7), (1, 1)):
        parts = [blocks.chunk_blocks(total, chunks, k) for k in range(chunks)]
        assert [b for p in parts for b in p] == list(range(total))  # whole blocks, in order
        sizes = [len(p) for p in parts]
        assert max(sizes) - min(sizes) <= 1
    with pytest.raises(ValueError):
        blocks.chunk_blocks(5, 2, 2)
    with pytest.raises(ValueError):
        blocks.block_size(2500, 1000, 3)


def test_block_seed_is_the_spawned_child():
    for b in (0, 1, 6):
        spawned = np.random.SeedSequence(5011).spawn(7)[b]
        mine = blocks.block_seed(5011, b)
        assert mine.spawn_key == spawned.spawn_key and mine.entropy == spawned.entropy
        np.testing.assert_array_equal(
            np.random.default_rng(spawned).standard_normal((4, 3)),
            blocks.block_normals(5011, b, 4, 3),
        )
    # a block's draws depend on the seed and the block only
    a = dict(blocks.blocks_of(1, 1000, 100, 6))
    b = dict(blocks.blocks_of(1, 1000, 100, 6, range(7, 10)))
    np.testing.assert_array_equal(a[8], b[8])
    assert not np.array_equal(a[0], a[1])


@pytest.mark.parametrize("study", sorted(STUDIES))
def test_results_are_identical_for_any_chunk_count(study):
    """1, 3 and 8 chunks of the 8 blocks, and 11 (three of them empty): equal frames."""
    chunk, gather = STUDIES[study]
    cfg = getattr(TINY, study)
    assert blocks.n_blocks(cfg.iterations, cfg.block_draws) == 8
    results = [blocks.run_in_process(chunk, gather, cfg, k) for k in (1, 3, 8, 11)]
    first = results[0][0] if isinstance(results[0], tuple) else results[0]
    for res in results[1:]:
        frame = res[0] if isinstance(res, tuple) else res
        assert frame.equals(first), study
        if isinstance(res, tuple) and isinstance(res[1], dict):  # the static studies' samples
            for key, val in res[1].items():
                np.testing.assert_array_equal(val, results[0][1][key])


def test_more_draws_extend_the_stream():
    """Blocks are fixed: 800 draws begin with the 400 draws of the same seed."""
    cfg = TINY.mc2d_static
    _, short = mc2d.mc2d_static(cfg)
    _, longer = mc2d.mc2d_static(type(cfg).from_mapping({**cfg.to_dict(), "iterations": 800}))
    np.testing.assert_array_equal(longer["static"][:400], short["static"])


def test_gather_names_missing_or_mismatched_chunks():
    cfg = TINY.angle_sweep_2d
    parts = [mc2d.angle_sweep_2d_chunk(cfg, blocks.chunk_blocks(8, 4, k)) for k in range(4)]
    tables = {"sums": [p["sums"] for p in parts[:3]], "hist": [p["hist"] for p in parts[:3]]}
    with pytest.raises(ValueError, match=r"missing \[6, 7\]"):
        mc2d.angle_sweep_2d_gather(cfg, tables)
    twice = {"sums": [p["sums"] for p in parts + parts[:1]], "hist": [p["hist"] for p in parts]}
    with pytest.raises(ValueError, match="numbers of configs"):
        mc2d.angle_sweep_2d_gather(cfg, twice)
    static = mc2d.mc2d_static_chunk(TINY.mc2d_static, range(0, 3))
    with pytest.raises(ValueError, match="expected every block 0..7"):
        mc2d.mc2d_static_gather(TINY.mc2d_static, {"samples": [static["samples"]]})


def test_chunk_tables_are_lean():
    """A chunk keeps per block only its sums; histograms are one row per configuration."""
    cfg = TINY.mc3d_moving
    out = mc3d.mc3d_moving_chunk(cfg, range(2, 5))
    n_cfg = out["hist"].height
    assert out["sums"].height == 3 * n_cfg and sorted(set(out["sums"]["block"])) == [2, 3, 4]
    assert out["sums"].columns[:5] == ["block", "config", *moments.COUNT_COLUMNS]
    assert out["hist"]["counts"].dtype == pl.Array(pl.UInt32, moments.HIST_BINS + 2)
    counts = np.asarray(out["hist"]["counts"].to_numpy(), dtype=np.int64)
    kept = out["sums"].group_by("config").agg(pl.col("n").sum()).sort("config")["n"]
    np.testing.assert_array_equal(counts.sum(axis=1), kept.to_numpy())
