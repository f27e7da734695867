"""The held-out certificate and confidence intervals.

Certificate (a distribution-free upper tolerance bound, checked with Clopper-Pearson): from n
held-out runs, x_(r), the r-th smallest value of the metric (a diverged run counts as +inf),
is at or above the metric in at least a fraction `coverage` of runs, at confidence
`confidence`, for the smallest r whose one-sided Clopper-Pearson lower bound on
P(metric <= x_(r)) (r successes of n) is at least `coverage`. That holds exactly when
P(Binomial(n, coverage) >= r) <= 1 - confidence, the classical order-statistic bound, so the
threshold may be read off the same data. No such r when n is too small
(coverage^n > 1 - confidence).

The Clopper-Pearson bound is computed here (scipy is not a core dependency): the lower bound
for k successes of n at confidence 1 - alpha is the p with P(Binomial(n, p) >= k) = alpha,
found by bisection on the exact binomial tail (log-space sums), to 1e-12.

Bootstrap intervals: percentile bootstrap of a statistic over the runs, `n_resamples`
resamples drawn from a stream of the tune's seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from syntrack.counts import counted
from syntrack.tuning.objective import statistic

BOOTSTRAP_SPAWN_KEY = 3  # the bootstrap's stream of the tune's seed (see pcg64.SPAWN_KEYS)


def binomial_tail(k: int, n: int, p: float) -> float:
    """P(Binomial(n, p) >= k)."""
    if k <= 0:
        return 1.0
    if k > n:
        return 0.0
    if p <= 0.0:
        return 0.0
    if p >= 1.0:
        return 1.0
    lp, lq = math.log(p), math.log1p(-p)
    logs = [math.lgamma(n + 1) - math.lgamma(i + 1) - math.lgamma(n - i + 1) + i * lp
            + (n - i) * lq for i in range(k, n + 1)]
    top = max(logs)
    return min(1.0, math.exp(top) * math.fsum(math.exp(x - top) for x in logs))


def clopper_pearson_lower(k: int, n: int, confidence: float) -> float:
    """One-sided Clopper-Pearson lower bound on a proportion: k successes of n trials."""
    if not 0 <= k <= n or n < 1:
        raise ValueError(f"expected 0 <= k <= n, n >= 1; got k={k}, n={n}")
    alpha = 1.0 - confidence
    if k == 0:
        return 0.0
    lo, hi = 0.0, 1.0  # binomial_tail(k, n, p) increases with p
    while hi - lo > 1e-12:
        mid = 0.5 * (lo + hi)
        if binomial_tail(k, n, mid) < alpha:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@dataclass(frozen=True)
class Certificate:
    """`metric <= bound in at least coverage of runs, at confidence`; bound None when the
    runs cannot give one (reason says why)."""

    metric: str
    coverage: float
    confidence: float
    runs: int
    bound: float | None
    order: int | None  # r: the bound is the r-th smallest value
    lower_bound: float | None  # the Clopper-Pearson lower bound on P(metric <= bound)
    reason: str = ""

    def sentence(self) -> str:
        pct, conf = f"{100 * self.coverage:g} %", f"{100 * self.confidence:g} %"
        if self.bound is None:
            return f"no certificate: {self.reason}"
        return (f"{self.metric} <= {self.bound:.4g} in at least {pct} of runs, at {conf} "
                f"confidence (Clopper-Pearson, {self.runs} held-out runs, the {self.order}-th "
                f"smallest value)")

    def to_dict(self) -> dict:
        return {"metric": self.metric, "coverage": self.coverage,
                "confidence": self.confidence, "runs": self.runs, "bound": self.bound,
                "order_statistic": self.order, "clopper_pearson_lower": self.lower_bound,
                "method": "Clopper-Pearson (one-sided), order-statistic tolerance bound",
                "statement": self.sentence()}


def certificate(metric: str, values: np.ndarray, diverged: np.ndarray, coverage: float = 0.95,
                confidence: float = 0.99) -> Certificate:
    """The certificate of `metric` from held-out values (n,), diverged (n,) runs as +inf."""
    x = np.sort(np.where(diverged | np.isnan(values), math.inf, values))
    n = x.size
    for r in range(max(1, math.ceil(coverage * n)), n + 1):
        low = clopper_pearson_lower(r, n, confidence)
        if low >= coverage:
            bound = float(x[r - 1])
            if not math.isfinite(bound):
                return Certificate(metric, coverage, confidence, n, None, r, low,
                                   f"the {r}-th smallest run of {n} diverged")
            return Certificate(metric, coverage, confidence, n, bound, r, low)
    need = math.ceil(math.log(1.0 - confidence) / math.log(coverage))
    return Certificate(metric, coverage, confidence, n, None, None, None,
                       f"{counted(n, 'held-out run')} {'is' if n == 1 else 'are'} too few "
                       f"for {100 * coverage:g} % at "
                       f"{100 * confidence:g} % confidence (at least {need} are needed)")


def bootstrap_interval(values: np.ndarray, stat: str, seed: int, n_resamples: int = 1000,
                       level: float = 0.95) -> tuple[float, float]:
    """Percentile-bootstrap interval of `stat` over values (n,) (NaN, NaN for none)."""
    if values.size == 0:
        return math.nan, math.nan
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(
        seed, spawn_key=(BOOTSTRAP_SPAWN_KEY,))))
    idx = rng.integers(0, values.size, size=(n_resamples, values.size))
    samples = values[idx]
    if stat == "mean":
        est = samples.mean(axis=1)
    elif stat == "max":
        est = samples.max(axis=1)
    else:
        est = np.percentile(samples, float(stat[1:]), axis=1)
    tail = 100 * (1 - level) / 2
    return float(np.percentile(est, tail)), float(np.percentile(est, 100 - tail))


def summary(values: np.ndarray, diverged: np.ndarray, stats: tuple[str, ...], seed: int
            ) -> dict:
    """Each stat over the runs that did not diverge, with its bootstrap interval."""
    ok = values[~diverged & np.isfinite(values)]
    out = {"runs": int(values.size), "diverged": int(diverged.sum())}
    for stat in stats:
        low, high = bootstrap_interval(ok, stat, seed)
        out[stat] = statistic(ok, stat)
        out[f"{stat}_ci95"] = [low, high]
    return out
