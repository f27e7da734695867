"""Runs of a controller kind stepped from Python (the registry's `python_period`:
cascade-nmpc), on the simulator's own parts: the batch packed by packed_batch.pack_batch (so
the same seeds, noise streams, slips, sensors and actuators), a compiled plant stepped by its
own step and divergence checks (deploy/sil.py's CompiledPlantEpisode) or a plant stepped from
Python as usual, the episode driver (episode.run_episode: slips, recovery, divergence) and the
result as every back-end writes it. Only the controller differs. batch_routes' route
"python-controller" runs simulate_batch's batches of such a kind here (run_python_episodes);
compare calls simulate_setup, which also returns the solve times.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

import numpy as np

from syntrack.casadi_plant import import_casadi
from syntrack.controllers import registry
from syntrack.deploy.sil import VelocityCommand, compiled_episode
from syntrack.episode import is_stepped, robot_params, run_episode
from syntrack.errors import UserError
from syntrack.nmpc import EXTRA_MISSING
from syntrack.packed_batch import PackedBatch, pack_batch
from syntrack.results import BatchResult
from syntrack.trajectories import Reference, reference_table


@dataclass(frozen=True)
class SolveTimes:
    """The controller's compute per run: each solve's wall time [s] and the failed solves."""

    solve_times_s: list[np.ndarray]
    failures: list[int]

    def summary(self) -> dict:
        """Median and p99 of one solve [ms] over every run's solves, their count, failures."""
        times = np.concatenate(self.solve_times_s) if self.solve_times_s else np.zeros(0)
        return {"solve_time_ms.p50": float(np.median(times)) * 1e3 if times.size else np.nan,
                "solve_time_ms.p99": float(np.percentile(times, 99)) * 1e3 if times.size
                else np.nan, "solves": int(times.size), "failed_solves": int(sum(self.failures))}


def period_factory(code: int):
    """The controller-side factory of the kind of code `code`, from its python_period."""
    kind = next(k for k in registry.kinds() if k.code == code and not k.in_fast_loop)
    module, _, name = kind.python_period.partition(":")
    return getattr(importlib.import_module(module), name)


def run_python_episodes(reference: Reference, batch: PackedBatch
                        ) -> tuple[BatchResult, SolveTimes]:
    """A packed batch of a kind stepped from Python, one robot after the other (as
    episode.run_episodes); its result (computed with libm) and its solve times."""
    import_casadi(EXTRA_MISSING)
    if batch.controller_impl != "numba":
        raise UserError(f"controller_impl: {batch.controller_impl!r}: this controller kind "
                        "runs in Python, not in the C library")
    factory, st = period_factory(int(batch.ctrl_kind)), batch.settings
    table = reference_table(reference, batch.dt_s, int(st.n_steps))
    outcome, times, failures = batch.new_outcome(), [], []
    for i, plant in enumerate(batch.plants):
        robot = robot_params(batch.params, i)
        if is_stepped(plant):
            episode_of = plant.start_episode(st.dt_s, batch.s_init[i])
        else:  # its velocity command is never read: the kind applies torques
            episode_of = compiled_episode(plant.kind, robot.pp, st.dt_s, st.integrator,
                                          batch.s_init[i], VelocityCommand())
        log = outcome.log[i] if st.record else outcome.log[0]
        period, solver = factory(table, robot, batch.rng[i], st, outcome.acc[i], log)
        with episode_of as episode:
            outcome.n_valid[i], outcome.cause[i], outcome.diverged_at_s[i] = run_episode(
                episode, period, st, outcome.recovery_s[i])
        times.append(np.asarray(solver.solve_times_s))
        failures.append(solver.failures)
    return batch.result(outcome, table, "libm"), SolveTimes(times, failures)


def simulate_setup(setup, *, record: bool, seed) -> tuple[BatchResult, SolveTimes]:
    """Setup.simulate_batch(record, seed=seed) of a scenario whose kind is stepped from
    Python, with its solve times: one run per seed (an int or a list)."""
    opts = {**setup.options(), "seed": seed}
    try:
        batch = pack_batch(setup.controller, setup.plant, record=record, plant_rows=None,
                           noise_rows=None, **opts)
        return run_python_episodes(setup.reference, batch)
    except UserError as exc:
        raise UserError(f"{setup.label}: {exc}") from None
