"""Summary statistics of metrics over runs, with censored recovery times.

A run's slowest slip recovery is censored when a slip was never recovered from (before the
next slip or the end of the run): it is longer than the run shows, by an unknown amount. Such
a value ranks above every recovered one, and a statistic that depends on it reads
NOT_RECOVERED instead of a number that would look better than the data: the mean, std and max
as soon as one run did not recover, and a percentile (numpy's linear rule, position
(n - 1) q) whenever it interpolates towards a censored value with a non-zero weight: p95 as
soon as about 5 % did not recover. Used by Monte Carlo summaries, compare and the figures.
"""

from __future__ import annotations

import numpy as np

NOT_RECOVERED = "not recovered"
PERCENTILES = (5, 50, 95)


def stats(values: np.ndarray) -> dict | None:
    """mean, std (ddof 1), p5, p50, p95, max of the non-NaN values (n,); None if none."""
    values = values[~np.isnan(values)]
    if values.size == 0:
        return None
    return {
        "mean": float(values.mean()),
        "std": float(values.std(ddof=1)) if values.size > 1 else 0.0,
        **{f"p{q}": float(np.percentile(values, q)) for q in PERCENTILES},
        "max": float(values.max()),
    }


def censored_percentile(values: np.ndarray, censored: np.ndarray, q: float) -> float | None:
    """Percentile q of values (n,), where censored (n,) bool ones are only known to exceed
    every other; None when it depends on a censored value."""
    # numpy's own interpolation with the censored values at two different heights: a
    # percentile that moves depends on one of them
    top = float(np.max(values[~censored], initial=0.0))
    low, high = (float(np.percentile(np.where(censored, fill, values), q))
                 for fill in (top, 1e300))
    return low if low == high else None


def censored_stats(times_s: np.ndarray, censored: np.ndarray) -> dict | None:
    """stats() of recovery times [s] (n,) with censored (n,) bool ones (ignored values), plus
    `not_recovered`, the count of censored runs; None for no runs."""
    count = int(censored.sum())
    if times_s.size == 0:
        return None
    if count == 0:
        return {"not_recovered": 0, **stats(times_s)}
    out = {"not_recovered": count, "mean": NOT_RECOVERED, "std": NOT_RECOVERED}
    for q in PERCENTILES:
        level = censored_percentile(times_s, censored, q)
        out[f"p{q}"] = NOT_RECOVERED if level is None else level
    out["max"] = NOT_RECOVERED
    return out
