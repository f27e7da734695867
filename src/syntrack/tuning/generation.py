"""One generation: every candidate on the same runs (common random numbers), one batched call.

A generation's runs are drawn from the tune's seed S and the generation's index g: run j has
the seed `run_seed(run_seed(S, g), j)` (montecarlo.run_seed, so a run seeds its noise and its
sampled `--vary` values exactly as run j of a Monte Carlo study of seed `run_seed(S, g)`
does). Every candidate of the generation gets those same runs, so two candidates differ only
by their gains. The held-out set and the final selection are generations of their own, with
indices no search generation reaches (HOLDOUT, SELECTION).

The candidates x runs robots are simulated in ONE `simulate_batch` call, metrics only: robot
c * n_runs + j is candidate c on run j. On --workers / --scheduler that call is the Setup's
of campaign.batches.OnExecutor, which splits it into slices of robots run by the executor and
puts their results back in robot order: the same batch bit for bit.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from syntrack.montecarlo.packing import run_components
from syntrack.montecarlo.sampling import Variation, run_seed, sample_values
from syntrack.results import BatchResult
from syntrack.scenario import Setup

MAX_GENERATIONS = 2**32  # search generations are 0 .. MAX_GENERATIONS - 1
HOLDOUT = MAX_GENERATIONS  # the held-out runs' generation index
SELECTION = MAX_GENERATIONS + 1  # the final choice among the finalists


@dataclass(frozen=True)
class Runs:
    """The runs a generation's candidates share: seeds (n_runs,), sampled values per run, and
    each run's (controller, plant, torque_noise, initial_state) before the candidate's gains."""

    seeds: list[int]
    values: list[list[float]]
    components: list[tuple]

    def __len__(self) -> int:
        return len(self.seeds)


def draw_runs(setup: Setup, variations: list[Variation], master_seed: int, generation: int,
              n_runs: int) -> Runs:
    """The n_runs runs of generation `generation` of a tune seeded with master_seed."""
    base = run_seed(master_seed, generation)
    seeds = [run_seed(base, j) for j in range(n_runs)]
    values = [sample_values(s, variations) for s in seeds]
    components = [run_components(setup, variations, v) for v in values]
    return Runs(seeds, values, components)


def simulate_candidates(setup: Setup, runs: Runs, candidates: list[dict[str, float]]
                        ) -> BatchResult:
    """Every candidate (a dict of gain values) on every run, in one batched call; robot
    c * len(runs) + j is candidate c on run j."""
    controllers, plants, noises, initials = [], [], [], []
    for gains in candidates:
        for controller, plant, noise, initial in runs.components:
            controllers.append(dataclasses.replace(controller, **gains))
            plants.append(plant)
            noises.append(noise)
            initials.append(initial)
    return setup.simulate_batch(
        record=False, seed=runs.seeds * len(candidates), initial_state=np.array(initials),
        controller=controllers, plant=plants, torque_noise=noises)
