"""What a tune minimises: a metric, a statistic over the runs, and constraints.

Metric names are those of metrics.json and runs.csv: `<window>.<metric>` (e.g.
`steady.rmse_position_m`). A candidate's score is `--stat` (mean, p50, p95, max; numpy's
linear percentiles) of the metric over its runs. A constraint `METRIC<=BOUND` (or `>=`) must
hold in every run. A candidate is feasible when none of its runs diverged and every
constraint holds in every run.

Ranking, not penalties: feasible candidates first, by score; then the infeasible ones, by
fewer diverged runs, then fewer runs that break a constraint, then score. So a diverged or
infeasible candidate ranks below every feasible one and no penalty constant needs tuning;
CMA-ES only uses the ranks.
"""

from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass

import numpy as np

from syntrack.errors import UserError
from syntrack.metrics import METRIC_NAMES, WINDOWS, window_metrics
from syntrack.results import BatchResult

METRICS = tuple(f"{w}.{m}" for w in WINDOWS for m in METRIC_NAMES)
STATS = ("mean", "p50", "p95", "max")
_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"


def check_metric(name: str, where: str) -> str:
    if name not in METRICS:
        close = difflib.get_close_matches(name, METRICS, n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else ""
        raise UserError(f"{where}: {name!r} is not a metric{hint}; metrics are "
                        f"<window>.<name> with window whole or steady, e.g. "
                        f"steady.rmse_position_m")
    return name


def check_stat(stat: str) -> str:
    if stat not in STATS:
        raise UserError(f"--stat: {stat!r} is not one of {', '.join(STATS)}")
    return stat


def statistic(values: np.ndarray, stat: str) -> float:
    """`stat` of values (n,) (finite values assumed), NaN for none."""
    if values.size == 0:
        return math.nan
    if stat == "mean":
        return float(values.mean())
    if stat == "max":
        return float(values.max())
    return float(np.percentile(values, float(stat[1:])))


@dataclass(frozen=True)
class Constraint:
    """`metric op bound`, op "<=" or ">=", required in every run."""

    metric: str
    op: str
    bound: float
    text: str

    def holds(self, values: np.ndarray) -> np.ndarray:
        """Per run (n,), whether it holds (NaN never does)."""
        return values <= self.bound if self.op == "<=" else values >= self.bound

    def excess(self, values: np.ndarray) -> np.ndarray:
        """Per run (n,), how far beyond the bound the metric is (<= 0 where it holds), in the
        metric's unit."""
        return values - self.bound if self.op == "<=" else self.bound - values


def parse_constraint(text: str) -> Constraint:
    """`METRIC<=BOUND` or `METRIC>=BOUND`."""
    m = re.fullmatch(rf"\s*([\w.]+)\s*(<=|>=)\s*({_NUMBER})\s*", text)
    if not m:
        raise UserError(f"--constraint {text}: expected METRIC<=BOUND or METRIC>=BOUND, e.g. "
                        "steady.max_abs_wheel_torque_Nm<=10")
    bound = float(m.group(3))
    if not math.isfinite(bound):
        raise UserError(f"--constraint {text}: the bound is not finite")
    return Constraint(check_metric(m.group(1), f"--constraint {text}"), m.group(2), bound,
                      text.strip())


@dataclass(frozen=True)
class Objective:
    metric: str
    stat: str
    constraints: tuple[Constraint, ...] = ()

    @property
    def label(self) -> str:
        return f"{self.stat} {self.metric}"


@dataclass(frozen=True)
class Score:
    """A candidate's score over its runs, and why it is infeasible if it is."""

    value: float  # the objective's statistic over the runs that did not diverge (NaN: none)
    diverged_runs: int
    violating_runs: int  # runs (not diverged) that break a constraint
    # per constraint of the objective: runs (not diverged) that break it, and its worst
    # excess over those runs (Constraint.excess, the metric's unit; NaN: every run diverged)
    violations: tuple[int, ...] = ()
    worst_excess: tuple[float, ...] = ()

    @property
    def feasible(self) -> bool:
        return self.diverged_runs == 0 and self.violating_runs == 0

    def key(self) -> tuple:
        """Sort key: feasible first, then fewer diverged runs, fewer violating runs, score."""
        value = self.value if math.isfinite(self.value) else math.inf
        return (not self.feasible, self.diverged_runs, self.violating_runs, value)


def metric_columns(batch: BatchResult, names: list[str]) -> dict[str, np.ndarray]:
    """Per robot of the batch (N,), the values of each named metric (NaN where empty)."""
    windows = [[window_metrics(batch.acc[i, w]) for w in range(len(WINDOWS))]
               for i in range(len(batch))]
    out = {}
    for name in names:
        window, metric = name.split(".", 1)
        w = WINDOWS.index(window)
        out[name] = np.array([row[w][metric] for row in windows], dtype=float)
    return out


def score_runs(objective: Objective, columns: dict[str, np.ndarray], diverged: np.ndarray
               ) -> Score:
    """The Score of one candidate from its runs' metric columns (n,) and divergence (n,)."""
    ok = ~diverged
    violating = np.zeros(diverged.shape, dtype=bool)
    violations, worst = [], []
    for c in objective.constraints:
        broken = ~c.holds(columns[c.metric])
        violating |= broken
        violations.append(int((broken & ok).sum()))
        excess = c.excess(columns[c.metric][ok])
        worst.append(float(np.nanmax(excess)) if np.isfinite(excess).any() else math.nan)
    values = columns[objective.metric][ok]
    return Score(statistic(values[np.isfinite(values)], objective.stat),
                 int(diverged.sum()), int((violating & ok).sum()), tuple(violations),
                 tuple(worst))


def ranks(scores: list[Score]) -> list[int]:
    """Each candidate's rank by Score.key: how many candidates are strictly better (equal
    scores share a rank)."""
    keys = [s.key() for s in scores]
    return [sum(other < key for other in keys) for key in keys]
