"""The held-out check: the start and the tuned gains on the same fresh runs.

The held-out runs are generation HOLDOUT of the tune's seed (generation.py): never seen by the
search or the final choice. Both gain sets run in one batched call; for each, the objective's
metric is summarised (mean, p50, p95, max with bootstrap intervals over the runs that did not
diverge), the runs that break a constraint are counted, and the certificate is computed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from syntrack.montecarlo.sampling import Variation
from syntrack.scenario import Setup
from syntrack.tuning.certificate import Certificate, certificate, summary
from syntrack.tuning.generation import HOLDOUT, draw_runs, simulate_candidates
from syntrack.tuning.objective import STATS, Objective, metric_columns

COVERAGE, CONFIDENCE = 0.95, 0.99


@dataclass(frozen=True)
class HeldOut:
    """Per gain set ("initial", "tuned"): the summary dict and the certificate."""

    runs: int
    seeds: list[int]
    summaries: dict[str, dict]
    certificates: dict[str, Certificate]

    def improvement(self, stat: str) -> float:
        """1 - tuned / initial of `stat` (0.6: 60 % lower)."""
        return 1.0 - self.summaries["tuned"][stat] / self.summaries["initial"][stat]


def held_out(setup: Setup, variations: list[Variation], objective: Objective, master_seed: int,
             n_runs: int, gain_sets: dict[str, dict[str, float]]) -> HeldOut:
    """Every gain set on the n_runs held-out runs, in one batched call."""
    runs = draw_runs(setup, variations, master_seed, HOLDOUT, n_runs)
    names = list(gain_sets)
    batch = simulate_candidates(setup, runs, [gain_sets[n] for n in names])
    metrics = sorted({objective.metric, *(c.metric for c in objective.constraints)})
    columns = metric_columns(batch, metrics)
    summaries, certificates = {}, {}
    for i, name in enumerate(names):
        rows = slice(i * n_runs, (i + 1) * n_runs)
        values, diverged = columns[objective.metric][rows], batch.diverged[rows]
        out = summary(values, diverged, STATS, master_seed)
        for c in objective.constraints:
            out[f"violating: {c.text}"] = int((~c.holds(columns[c.metric][rows])
                                               & ~diverged).sum())
        summaries[name] = out
        certificates[name] = certificate(objective.metric, values, diverged, COVERAGE,
                                         CONFIDENCE)
    return HeldOut(n_runs, runs.seeds, summaries, certificates)


def improvement_text(h: HeldOut, stat: str) -> str:
    value = h.improvement(stat)
    return "n/a" if not np.isfinite(value) else f"{100 * value:.1f} %"
