"""Mergeable statistics of error clouds: per-block power sums and radial histograms.

A chunk job reduces each block of draws, for each configuration, to

* **power sums** about the truth (the error's origin): ``n``, and for D axes ``x, y[, z]``
  the sums of ``x, x^2, x^3, x^4`` per axis, of ``x y, x^2 y, x y^2, x^2 y^2`` per pair of
  axes and of the radial error ``r = |e|`` (:func:`sum_names`). The gather adds the blocks'
  sums in block order (:func:`fold_sums`), so every float sum is taken in the same order
  whatever the chunk count, and :func:`stats_from_sums` turns them into the same statistics
  :func:`sightline.studies.common.radial_stats` computes from the whole cloud (means,
  sigmas, RMS, the overall sigma, mean and RMS radial error, and all their standard errors);
  the tests hold the two to 1e-9.
* a **radial histogram** (integer counts, which add exactly in any order): bins of constant
  relative width :data:`HIST_LOG_WIDTH` (0.25 %) over ``[HIST_LO, HIST_HI]`` times a reference
  radius (the configuration's first-order sigma), one underflow and one overflow bin, and the
  exact smallest and largest radial error. :func:`hist_quantiles` reads the median (CEP50)
  and CEP95 from it by linear interpolation within a bin.

:func:`moment_sums` and :func:`radial_histogram` are the numpy definitions; the compiled
kernels (:mod:`sightline.studies.kernels`) compute the same numbers draw by draw.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np
import polars as pl
from numpy.typing import NDArray

AXES = "xyz"

#: Histogram range relative to the reference radius, and the width of a bin in ln(r).
HIST_LO = 1.0e-2
HIST_HI = 1.0e2
HIST_LOG_WIDTH = 0.0025
#: Regular bins; with the underflow (index 0) and overflow (index N + 1) bins a row has N + 2.
HIST_BINS = int(np.ceil(np.log(HIST_HI / HIST_LO) / HIST_LOG_WIDTH))
#: Bin edges relative to the reference radius: regular bin j (1..N) is [edges[j-1], edges[j]).
HIST_EDGES = HIST_LO * np.exp(HIST_LOG_WIDTH * np.arange(HIST_BINS + 1))

#: Columns of a sums table besides the sums: block, configuration and counts.
COUNT_COLUMNS = ("n", "n_behind", "n_parallel")


def sum_names(dim: int) -> list[str]:
    """Monomials whose sums a block keeps, as axis letters (``"xxy"`` = sum of x^2 y) and ``r``.

    Order: per axis the powers 1..4, then per pair of axes ``ab, aab, abb, aabb``, then ``r``
    (13 names in 2-D, 25 in 3-D). The kernels accumulate in exactly this order.
    """
    names = [c * p for c in AXES[:dim] for p in range(1, 5)]
    for i in range(dim):
        for j in range(i + 1, dim):
            a, b = AXES[i], AXES[j]
            names += [a + b, a + a + b, a + b + b, a + a + b + b]
    return names + ["r"]


def sum_columns(dim: int) -> list[str]:
    """Column names ``s_<monomial>`` of a sums table."""
    return [f"s_{m}" for m in sum_names(dim)]


#: Statistics of a cloud in output order (axis statistics, then the overall ones): the same
#: keys as :func:`sightline.studies.common.radial_stats` plus the exclusion counts.
_AXIS_STATS = (
    "mean_{c}_err_m",
    "mean_{c}_err_se_m",
    "sigma_{c}_m",
    "sigma_{c}_se_m",
    "rms_{c}_m",
    "rms_{c}_se_m",
)
_TAIL_STATS = (
    "sigma_m",
    "sigma_se_m",
    "mean_radial_m",
    "mean_radial_se_m",
    "rms_m",
    "rms_se_m",
    "median_radial_m",
    "cep95_m",
    "n",
    "n_behind",
    "n_parallel",
)


def stat_names(dim: int) -> list[str]:
    """Statistic columns of a ``dim``-D cloud, in the order the study tables show them."""
    return [f.format(c=c) for c in AXES[:dim] for f in _AXIS_STATS] + list(_TAIL_STATS)


# --------------------------------------------------------------------------------------------
# numpy definitions (the kernels compute the same, draw by draw)
# --------------------------------------------------------------------------------------------


def moment_sums(err: NDArray) -> tuple[NDArray, NDArray]:
    """Power sums of error clouds.

    Parameters
    ----------
    err : ndarray, shape (C, N, D)
        Errors of C configurations, m; rows with a NaN are excluded draws.

    Returns
    -------
    n (C,) int64, sums (C, len(sum_names(D))) float64
    """
    dim = err.shape[-1]
    ok = np.all(np.isfinite(err), axis=-1)
    e = np.where(ok[..., None], err, 0.0)
    r = np.sqrt(np.sum(e * e, axis=-1))
    cols = []
    for name in sum_names(dim):
        if name == "r":
            cols.append(np.sum(r, axis=-1))
            continue
        term = np.ones(e.shape[:-1])
        for c in name:
            term = term * e[..., AXES.index(c)]
        cols.append(np.sum(term, axis=-1))
    return ok.sum(axis=-1).astype(np.int64), np.stack(cols, axis=-1)


def radial_histogram(radial: NDArray, r_ref: NDArray) -> tuple[NDArray, NDArray]:
    """Histogram rows (C, HIST_BINS + 2) uint32 and extremes (C, 2) of radial errors (C, N).

    NaN entries (excluded draws) are left out; an empty row has extremes (+inf, -inf).
    """
    c = radial.shape[0]
    hist = np.zeros((c, HIST_BINS + 2), dtype=np.uint32)
    ext = np.empty((c, 2))
    ext[:, 0], ext[:, 1] = np.inf, -np.inf
    for k in range(c):
        v = radial[k][np.isfinite(radial[k])]
        idx = np.searchsorted(HIST_EDGES, v / r_ref[k], side="right")
        hist[k] = np.bincount(idx, minlength=HIST_BINS + 2).astype(np.uint32)
        if v.size:
            ext[k] = v.min(), v.max()
    return hist, ext


def reference_radius(sigma_predicted_m: NDArray) -> NDArray[np.float64]:
    """The histogram's reference radius: the first-order sigma, 1 m where it is 0 or NaN."""
    s = np.asarray(sigma_predicted_m, dtype=np.float64)
    return np.where(np.isfinite(s) & (s > 0), s, 1.0)


# --------------------------------------------------------------------------------------------
# statistics from the sums and the histogram
# --------------------------------------------------------------------------------------------


def _sd_and_se(mu2: NDArray, spread4: NDArray, n: NDArray) -> tuple[NDArray, NDArray]:
    """Sample sd (ddof 1) from the central second moment ``mu2`` and the SE of the sd.

    ``spread4`` is ``E[q^2] - E[q]^2`` of the squared deviations ``q``; the SE is
    ``sqrt(spread4 / (n - 1)) / (2 sd)`` (the delta method; valid for any kurtosis).
    """
    sd = np.sqrt(np.maximum(mu2, 0.0) * n / (n - 1))
    se = np.sqrt(np.maximum(spread4, 0.0) / (n - 1)) / (2 * sd)
    return sd, np.where(sd > 0, se, 0.0)


def _rms_and_se(ms: NDArray, ms4: NDArray, n: NDArray) -> tuple[NDArray, NDArray]:
    """RMS ``sqrt(E[x^2])`` and its SE ``sd(x^2) / sqrt(n) / (2 rms)`` from E[x^2], E[x^4]."""
    rms = np.sqrt(np.maximum(ms, 0.0))
    se = np.sqrt(np.maximum(ms4 - ms * ms, 0.0) / (n - 1)) / (2 * rms)
    return rms, np.where(rms > 0, se, 0.0)


def stats_from_sums(n: NDArray, sums: NDArray, dim: int) -> dict[str, NDArray]:
    """The statistics of :func:`sightline.studies.common.radial_stats` from power sums.

    Parameters
    ----------
    n : (C,) draws kept; sums : (C, len(sum_names(dim))) their power sums (block order).

    Returns
    -------
    dict
        ``n`` and, per axis, the mean error and its SE, the sample sigma (ddof 1) and its SE,
        the RMS about the truth and its SE; the overall sigma ``sqrt(sum sigma_c^2)``, the
        mean radial error (Eq. 5-1) and the RMS radial error with their SEs. NaN where fewer
        than two draws were kept. Central moments come from the raw sums about the truth,
        which is accurate to ~1e-12 because the mean offset of every cloud is small against
        its spread.
    """
    e = {name: col for name, col in zip(sum_names(dim), np.asarray(sums, float).T, strict=True)}
    nf = np.asarray(n, dtype=np.float64)
    out: dict[str, NDArray] = {"n": np.asarray(n, dtype=np.int64)}
    with np.errstate(invalid="ignore", divide="ignore"):
        e = {k: np.where(nf >= 2, v / nf, np.nan) for k, v in e.items()}
        axes = AXES[:dim]
        m = {c: e[c] for c in axes}
        mu2 = {c: e[c * 2] - m[c] ** 2 for c in axes}
        for c in axes:
            mu4 = e[c * 4] - 4 * m[c] * e[c * 3] + 6 * m[c] ** 2 * e[c * 2] - 3 * m[c] ** 4
            sd, sd_se = _sd_and_se(mu2[c], mu4 - mu2[c] ** 2, nf)
            out[f"mean_{c}_err_m"], out[f"mean_{c}_err_se_m"] = m[c], sd / np.sqrt(nf)
            out[f"sigma_{c}_m"], out[f"sigma_{c}_se_m"] = sd, sd_se
            out[f"rms_{c}_m"], out[f"rms_{c}_se_m"] = _rms_and_se(e[c * 2], e[c * 4], nf)
        # overall sigma: q = sum_c (x_c - m_c)^2; E[q^2] needs the mixed central moments
        q_mean = sum(mu2[c] for c in axes)
        q2 = sum(
            e[c * 4] - 4 * m[c] * e[c * 3] + 6 * m[c] ** 2 * e[c * 2] - 3 * m[c] ** 4 for c in axes
        )
        r2, r4 = sum(e[c * 2] for c in axes), sum(e[c * 4] for c in axes)
        for i in range(dim):
            for j in range(i + 1, dim):
                a, b = axes[i], axes[j]
                ma, mb = m[a], m[b]
                mu22 = (
                    e[a + a + b + b]
                    - 2 * mb * e[a + a + b]
                    - 2 * ma * e[a + b + b]
                    + mb**2 * e[a + a]
                    + ma**2 * e[b + b]
                    + 4 * ma * mb * e[a + b]
                    - 3 * ma**2 * mb**2
                )
                q2 = q2 + 2 * mu22
                r4 = r4 + 2 * e[a + a + b + b]
        out["sigma_m"], out["sigma_se_m"] = _sd_and_se(q_mean, q2 - q_mean**2, nf)
        mr = e["r"]
        var_r = np.maximum(r2 - mr**2, 0.0) * nf / (nf - 1)
        out["mean_radial_m"], out["mean_radial_se_m"] = mr, np.sqrt(var_r / nf)
        out["rms_m"], out["rms_se_m"] = _rms_and_se(r2, r4, nf)
    return out


def hist_quantiles(
    hist: NDArray, ext: NDArray, r_ref: NDArray, levels: Sequence[float]
) -> NDArray[np.float64]:
    """Quantiles (len(levels), C) of the radial error from histogram rows (C, HIST_BINS + 2).

    The empirical distribution function is taken as linear within each bin: regular bins
    between their edges (times ``r_ref``), the underflow bin from the smallest error to the
    lowest edge and the overflow bin from the highest edge to the largest error (``ext``,
    the exact extremes). The quantile ``p`` is where it reaches ``p n``; NaN for an empty row.
    """
    hist = np.asarray(hist, dtype=np.int64)
    c = hist.shape[0]
    out = np.full((len(levels), c), np.nan)
    for k in range(c):
        n = int(hist[k].sum())
        if n == 0:
            continue
        lo, hi = float(ext[k, 0]), float(ext[k, 1])
        edges = np.concatenate([[lo], np.clip(HIST_EDGES * r_ref[k], lo, hi), [hi]])
        cum = np.cumsum(hist[k])
        for i, p in enumerate(levels):
            t = p * n
            j = int(np.searchsorted(cum, t, side="left"))
            before = cum[j - 1] if j > 0 else 0
            frac = (t - before) / hist[k, j]
            out[i, k] = min(max(edges[j] + frac * (edges[j + 1] - edges[j]), lo), hi)
    return out


# --------------------------------------------------------------------------------------------
# chunk tables and the gather
# --------------------------------------------------------------------------------------------


def sums_frame(block: int, counts: NDArray, sums: NDArray, dim: int) -> pl.DataFrame:
    """One block's sums table: ``block, config, n, n_behind, n_parallel, s_*``.

    ``counts`` (C, 3) holds ``n, n_behind, n_parallel``; ``sums`` (C, K) the power sums.
    """
    c = counts.shape[0]
    cols = {"block": np.full(c, block, np.int64), "config": np.arange(c, dtype=np.int64)}
    cols.update({k: counts[:, i].astype(np.int64) for i, k in enumerate(COUNT_COLUMNS)})
    cols.update({k: sums[:, i] for i, k in enumerate(sum_columns(dim))})
    return pl.DataFrame(cols)


def empty_sums(dim: int) -> pl.DataFrame:
    """A sums table without rows (a chunk without blocks)."""
    return sums_frame(0, np.zeros((0, 3), np.int64), np.zeros((0, len(sum_names(dim)))), dim)


def hist_frame(hist: NDArray, ext: NDArray) -> pl.DataFrame:
    """A chunk's histogram table: ``config, r_min_m, r_max_m, counts`` (HIST_BINS + 2)."""
    return pl.DataFrame(
        {
            "config": np.arange(hist.shape[0], dtype=np.int64),
            "r_min_m": ext[:, 0],
            "r_max_m": ext[:, 1],
            "counts": hist,
        }
    )


def check_blocks(df: pl.DataFrame, total_blocks: int, what: str) -> None:
    """Raise ``ValueError`` unless ``df``'s blocks are exactly ``0 .. total_blocks - 1``."""
    got = df["block"].unique().sort().to_list()
    if got != list(range(total_blocks)):
        missing = sorted(set(range(total_blocks)) - set(got))
        extra = sorted(set(got) - set(range(total_blocks)))
        raise ValueError(
            f"{what}: the chunks hold blocks {got[:3]}..{got[-3:]} (missing {missing[:5]}, "
            f"unexpected {extra[:5]}); expected every block 0..{total_blocks - 1} once"
        )


def fold_blocks(
    df: pl.DataFrame,
    total_blocks: int,
    int_cols: Sequence[str],
    float_cols: Sequence[str],
    what: str,
    key: str = "config",
) -> tuple[NDArray, NDArray]:
    """Per-``key`` totals over all blocks; the float columns added in block order.

    Parameters
    ----------
    df : polars.DataFrame
        The chunks' per-block tables (``block``, ``key`` and the columns), concatenated in
        any order; every block must appear once, with the same keys.
    total_blocks : int
        Blocks of the study.

    Returns
    -------
    ints (K, len(int_cols)) int64, floats (K, len(float_cols)) float64
        Integer columns summed (exact in any order), float columns summed block after block
        from block 0, so that the result is the same for any chunking.
    """
    check_blocks(df, total_blocks, what)
    df = df.sort(["block", key])
    n_key = df.height // total_blocks
    if n_key * total_blocks != df.height or df.filter(pl.col("block") == 0).height != n_key:
        raise ValueError(f"{what}: blocks with different numbers of {key}s")
    ints = df.select(int_cols).to_numpy().reshape(total_blocks, n_key, len(int_cols))
    floats = df.select(float_cols).to_numpy().reshape(total_blocks, n_key, len(float_cols))
    acc = floats[0].copy()
    for b in range(1, total_blocks):
        acc += floats[b]
    return ints.sum(axis=0), acc


def fold_sums(
    df: pl.DataFrame, total_blocks: int, dim: int, what: str
) -> tuple[NDArray, NDArray, NDArray]:
    """:func:`fold_blocks` of sums tables: ``n (C,)``, ``counts (C, 3)``, ``sums (C, K)``."""
    counts, sums = fold_blocks(df, total_blocks, COUNT_COLUMNS, sum_columns(dim), what)
    return counts[:, 0], counts, sums


def fold_hist(parts: Iterable[pl.DataFrame], n_configs: int, what: str) -> tuple[NDArray, NDArray]:
    """Histogram rows (C, HIST_BINS + 2) int64 and extremes (C, 2) over the chunks' tables.

    ``parts`` is read one table at a time (a generator keeps only one chunk's counts in
    memory); each must hold every configuration ``0 .. n_configs - 1`` once.
    """
    hist = np.zeros((n_configs, HIST_BINS + 2), dtype=np.int64)
    ext = np.empty((n_configs, 2))
    ext[:, 0], ext[:, 1] = np.inf, -np.inf
    for df in parts:
        df = df.sort("config")
        if df["config"].to_list() != list(range(n_configs)):
            raise ValueError(
                f"{what}: a histogram table does not hold configurations "
                f"0..{n_configs - 1} once each"
            )
        hist += df["counts"].to_numpy()
        ext[:, 0] = np.minimum(ext[:, 0], df["r_min_m"].to_numpy())
        ext[:, 1] = np.maximum(ext[:, 1], df["r_max_m"].to_numpy())
    return hist, ext


def cloud_stats(
    df_sums: pl.DataFrame,
    hists: Iterable[pl.DataFrame],
    r_ref: NDArray,
    total_blocks: int,
    dim: int,
    what: str,
) -> dict[str, NDArray]:
    """Every statistic of :func:`stat_names` per configuration, from the chunks' tables.

    ``df_sums`` are the chunks' sums tables concatenated, ``hists`` their histogram tables
    (read one at a time), ``r_ref`` (C,) the histogram's reference radius, m.
    """
    n, counts, sums = fold_sums(df_sums, total_blocks, dim, what)
    out = stats_from_sums(n, sums, dim)
    hist, ext = fold_hist(hists, len(n), what)
    out["median_radial_m"], out["cep95_m"] = hist_quantiles(hist, ext, r_ref, (0.5, 0.95))
    out["n_behind"], out["n_parallel"] = counts[:, 1], counts[:, 2]
    return {k: out[k] for k in stat_names(dim)}
