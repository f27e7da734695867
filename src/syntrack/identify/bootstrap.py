"""Uncertainty by a block bootstrap over time: the logs cut into consecutive blocks of
`block_s` seconds, as many blocks drawn with replacement (pooled over the logs), everything
refitted on each draw; an estimate's uncertainty is its standard deviation over the draws.

Blocks much longer than the filter's window and the closed loop's time constants keep the
errors' correlation in time inside a block, which the least-squares covariance ignores (it
assumes independent errors). What it cannot see is a bias that every block shares: the
difference between eq. 9 and the real robot (unmodelled drag, the casters, contact). The
output-error cross-check (output_error.py) and the held-out predictions are there for that.

Each draw is a weighted sum of per-block sufficient statistics (rolling.py, dynamics.py), so
the refits cost a few small linear solves each.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

DEFAULT_DRAWS = 200
DEFAULT_BLOCK_S = 2.0
SEED = 20260  # fixed: the same logs give the same report
ROUNDING_FLOOR = 1e-12


@dataclass(frozen=True)
class Blocks:
    """Per-block sums of statistics: `stats[name]` (n_blocks, ...), and each block's
    (series index, first interval, stop) in `spans`."""

    stats: dict
    spans: list


def cut_blocks(per_series: dict[str, list[np.ndarray]], dt_s: list[float],
               block_s: float) -> Blocks:
    """Blocks of `block_s` over each series; per_series[name][i]: series i's per-interval
    statistics (n_i, ...), every name of one length per series."""
    names = list(per_series)
    sums = {name: [] for name in names}
    spans = []
    for i, step in enumerate(dt_s):
        n = per_series[names[0]][i].shape[0]
        length = max(1, int(round(block_s / step)))
        starts = np.arange(0, n, length)
        for name in names:
            sums[name].append(np.add.reduceat(per_series[name][i], starts, axis=0))
        spans += [(i, int(a), int(min(a + length, n))) for a in starts]
    return Blocks({name: np.concatenate(parts) for name, parts in sums.items()}, spans)


def draw_weights(n_blocks: int, draws: int, seed: int = SEED) -> np.ndarray:
    """(draws, n_blocks): how often each block is drawn in each bootstrap draw."""
    rng = np.random.default_rng(seed)
    picks = rng.integers(0, n_blocks, size=(draws, n_blocks))
    weights = np.zeros((draws, n_blocks))
    np.add.at(weights, (np.arange(draws)[:, None], picks), 1.0)
    return weights


def resampled(blocks: Blocks, refit, draws: int = DEFAULT_DRAWS, seed: int = SEED) -> dict:
    """{quantity: (draws,)} of refit({name: summed statistics}) -> {quantity: value} over the
    bootstrap draws (a draw whose refit fails gives NaN for its quantities)."""
    n_blocks = len(blocks.spans)
    weights = draw_weights(n_blocks, draws, seed)
    results = []
    for w in weights:
        summed = {name: np.tensordot(w, s, axes=1) for name, s in blocks.stats.items()}
        try:
            results.append(refit(summed))
        except (ArithmeticError, ValueError, np.linalg.LinAlgError):
            results.append(None)
    keys = next((list(r) for r in results if r is not None), [])
    return {k: np.array([np.nan if r is None else r[k] for r in results], dtype=float)
            for k in keys}


def spread(draws: dict[str, np.ndarray], estimates: dict[str, float]) -> dict[str, float]:
    """{quantity: standard deviation over the draws} (finite draws only), at least
    ROUNDING_FLOOR x |its estimate|: noiseless logs leave only rounding, which the draws
    cannot resolve."""
    return {k: max(float(np.nanstd(v, ddof=1)), ROUNDING_FLOOR * abs(estimates[k]))
            for k, v in draws.items()}
