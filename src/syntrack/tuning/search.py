"""The search: CMA-ES (pycma, ask/tell) over the search space, one batched call a generation.

Each generation asks pycma for its candidates, simulates them on the generation's common runs
(generation.py), and tells pycma their ranks (objective.ranks: feasible first), so no penalty
constant enters. pycma runs in a child process whose numpy computes the same bits on every
x86-64 CPU (cma_process.py), and its normal draws come from a private stream of the tune's seed
(CMA_SPAWN_KEY), not from numpy's global generator, so the same seed gives the same candidates
bit for bit whatever else the process does and whichever CPU runs it.

Stopping: after `generations`, on one of pycma's own stopping rules on the search distribution
(its `stop()`, the rule recorded; see NO_F_RULES), or on Ctrl-C / SIGTERM (the generation under
way is dropped). Then the final choice: the best candidate of each of the last generations (up
to MAX_FINALISTS), pycma's mean and the start gains are simulated together on fresh common runs
(generation SELECTION) and the best by rank is the tuned candidate. A candidate chosen by its
own lucky draw would otherwise be favoured (the winner's curse); the start gains among the
finalists make the tuned gains the start ones when nothing beat them.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from syntrack.montecarlo.sampling import Variation
from syntrack.scenario import Setup
from syntrack.tuning.cma_process import CMAProcess, CMAProcessError
from syntrack.tuning.generation import SELECTION, draw_runs, simulate_candidates
from syntrack.tuning.objective import Objective, Score, metric_columns, ranks, score_runs
from syntrack.tuning.space import SearchSpace

CMA_SPAWN_KEY = 4  # pycma's normal draws: a stream of the tune's seed (see pcg64.SPAWN_KEYS)
SIGMA0 = 0.2  # pycma's initial step size, in units of each gain's search range
MAX_FINALISTS = 8
TOLX = 1e-4  # stop when every coordinate's step is below 1e-4 of its range (pycma's tolx)
# pycma's rules on function values (their history, flatness, stagnation of the median) read
# ranks here, whose best is always 0: they would stop any search early, so they are off; its
# rules on the distribution (tolx, tolupsigma, condition, no-effect axes) stay.
NO_F_RULES = {"tolfun": 0.0, "tolfunhist": 0.0, "tolfunrel": 0.0, "tolflatfitness": 10**9,
              "tolstagnation": 10**9}


@dataclass(frozen=True)
class Evaluated:
    """One candidate evaluated in one generation (SELECTION for the final choice)."""

    generation: int
    index: int
    gains: dict[str, float]
    score: Score
    rank: int


@dataclass
class SearchResult:
    """What a search did: every evaluated candidate, one history row per generation, the
    tuned candidate (from the final choice) and why the search stopped."""

    space: SearchSpace
    objective: Objective
    evaluated: list[Evaluated] = field(default_factory=list)
    history: list[dict] = field(default_factory=list)
    finalists: list[Evaluated] = field(default_factory=list)
    tuned: Evaluated | None = None
    stop_reason: str = ""
    interrupted: BaseException | None = None
    search_s: float = 0.0
    simulate_s: float = 0.0  # of search_s, inside simulate_batch


def score_batch(objective: Objective, batch, n_candidates: int, n_runs: int) -> list[Score]:
    """Scores of the candidates of a batch (robot c * n_runs + j is candidate c, run j)."""
    names = sorted({objective.metric, *(c.metric for c in objective.constraints)})
    columns = metric_columns(batch, names)
    diverged = batch.diverged
    out = []
    for c in range(n_candidates):
        rows = slice(c * n_runs, (c + 1) * n_runs)
        out.append(score_runs(objective, {k: v[rows] for k, v in columns.items()},
                              diverged[rows]))
    return out


def evaluate(setup: Setup, variations: list[Variation], objective: Objective, master_seed: int,
             generation: int, n_runs: int, candidates: list[dict[str, float]]
             ) -> list[Evaluated]:
    """Candidates on the common runs of `generation`, one batched call, scored and ranked."""
    runs = draw_runs(setup, variations, master_seed, generation, n_runs)
    batch = simulate_candidates(setup, runs, candidates)
    scores = score_batch(objective, batch, len(candidates), n_runs)
    return [Evaluated(generation, i, gains, s, r)
            for i, (gains, s, r) in enumerate(zip(candidates, scores, ranks(scores),
                                                  strict=True))]


def _cma(space: SearchSpace, master_seed: int, popsize: int | None,
         generations: int) -> CMAProcess:
    opts = {"bounds": [0.0, 1.0], "maxiter": generations, "verbose": -9, "verb_log": 0,
            "verb_disp": 0, "tolx": TOLX, **NO_F_RULES}
    if popsize is not None:
        opts["popsize"] = popsize
    return CMAProcess(list(space.start_unit()), SIGMA0, opts, master_seed, CMA_SPAWN_KEY)


def popsize_default(n_gains: int) -> int:
    """pycma's default population size: 4 + floor(3 ln n)."""
    return 4 + int(3 * math.log(n_gains))


def search(setup: Setup, space: SearchSpace, objective: Objective,
           variations: list[Variation], master_seed: int, generations: int, n_runs: int,
           popsize: int | None = None, progress: Callable[[dict], None] | None = None,
           interrupts: tuple = (KeyboardInterrupt,), final_setup: Setup | None = None
           ) -> SearchResult:
    """Tune the gains of `space`; see the module docstring. `progress(row)` after each
    generation; an exception in `interrupts` stops the search (recorded in `.interrupted`; its
    `stop_reason` attribute, if it has one, is the stop reason, else "interrupted"). The final
    choice runs on `final_setup` (default `setup`)."""
    result = SearchResult(space, objective)
    started = time.perf_counter()
    with _cma(space, master_seed, popsize, generations) as es:
        try:
            for g in range(generations):
                stop = es.stop()
                if stop:
                    result.stop_reason = "pycma: " + ", ".join(sorted(stop))
                    break
                xs = es.ask()
                candidates = [space.values(x) for x in xs]
                t0 = time.perf_counter()
                done = evaluate(setup, variations, objective, master_seed, g, n_runs,
                                candidates)
                result.simulate_s += time.perf_counter() - t0
                es.tell(xs, [float(e.rank) for e in done])
                result.evaluated += done
                result.history.append(_history_row(g, done, es.sigma, result))
                if progress is not None:
                    progress(result.history[-1])
            else:
                result.stop_reason = f"--generations {generations} done"
        except interrupts as exc:
            result.interrupted = exc
            result.stop_reason = getattr(exc, "stop_reason", "interrupted")
        try:
            mean = space.values(es.xfavorite()) if result.history else None
        except CMAProcessError:  # stopped under a Ctrl-C that its reply kept waiting
            mean = None
    result.search_s = time.perf_counter() - started
    result.finalists = _final_choice(final_setup or setup, variations, objective, master_seed,
                                     n_runs, result, mean)
    result.tuned = min(result.finalists, key=lambda e: (e.rank, e.index))
    return result


def _history_row(g: int, done: list[Evaluated], sigma: float, result: SearchResult) -> dict:
    values = np.array([e.score.value for e in done if e.score.feasible])
    best = min(done, key=lambda e: (e.rank, e.index))
    return {"generation": g, "candidates_evaluated": len(result.evaluated),
            "feasible": int(values.size),
            "best": best.score.value if best.score.feasible else math.nan,
            "median": float(np.median(values)) if values.size else math.nan,
            "sigma": float(sigma), **{f"best.{k}": v for k, v in best.gains.items()}}


def _final_choice(setup, variations, objective, master_seed, n_runs, result, mean):
    """The finalists simulated together on the SELECTION runs (see the module docstring)."""
    best_of = {}
    for e in result.evaluated:
        if e.rank == 0 and e.generation not in best_of:
            best_of[e.generation] = e.gains
    candidates = [] if mean is None else [mean]
    for g in sorted(best_of, reverse=True)[:MAX_FINALISTS]:
        candidates.append(best_of[g])
    candidates.append(result.space.start_values())
    unique = []
    for c in candidates:
        if c not in unique:
            unique.append(c)
    return evaluate(setup, variations, objective, master_seed, SELECTION, n_runs, unique)
