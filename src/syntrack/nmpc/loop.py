"""Runs of a controller kind stepped from Python (the registry's `python_period`:
cascade-nmpc), on the simulator's own parts: the batch packed by packed_batch.pack_batch (so
the same seeds, noise streams, slips, sensors and actuators), a compiled plant stepped by its
own step and divergence checks (deploy/sil.py's CompiledPlantEpisode) or a plant stepped from
Python as usual, the episode driver (episode.run_episode: slips, recovery, divergence) and the
result as every back-end writes it (batch_routes.batch_result). Only the controller differs.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

import numpy as np

from syntrack.batch_routes import batch_result
from syntrack.controllers import registry
from syntrack.deploy.sil import VelocityCommand, compiled_episode
from syntrack.episode import is_stepped, robot_params, run_episode
from syntrack.errors import UserError
from syntrack.packed_batch import pack_batch
from syntrack.results import BatchResult
from syntrack.trajectories import reference_table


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


def period_factory(kind: registry.ControllerKind):
    """The kind's controller-side factory, imported from its python_period."""
    module, _, name = kind.python_period.partition(":")
    return getattr(importlib.import_module(module), name)


def simulate_setup(setup, *, record: bool, seed) -> tuple[BatchResult, SolveTimes]:
    """Setup.simulate_batch(record, seed=seed) for a kind stepped from Python: one run per
    seed (an int or a list), one after the other; returns the result and the solve times."""
    kind = registry.get(setup.scenario.controller.kind)
    if kind.in_fast_loop:
        raise ValueError(f"{kind.name} runs in the compiled loop: use Setup.simulate_batch")
    opts = {**setup.options(), "seed": seed}
    if opts.pop("controller_impl") != "numba":
        raise UserError(f"{setup.label}: controller_impl: {kind.name} runs in Python, not in "
                        "the C library")
    factory = period_factory(kind)
    batch = pack_batch(setup.controller, setup.plant, record=record, controller_impl="numba",
                       plant_rows=None, noise_rows=None, **opts)
    times, failures = [], []

    def drive(outcome) -> np.ndarray:
        st = batch.settings
        table = reference_table(setup.reference, batch.dt_s, int(st.n_steps))
        for i, plant in enumerate(batch.plants):
            robot = robot_params(batch.params, i)
            command = VelocityCommand()
            if is_stepped(plant):
                episode_of = plant.start_episode(st.dt_s, batch.s_init[i])
            else:
                episode_of = compiled_episode(plant.kind, robot.pp, st.dt_s, st.integrator,
                                              batch.s_init[i], command)
            log = outcome.log[i] if st.record else outcome.log[0]
            period, solver = factory(setup.controller, table, robot, batch.rng[i], st,
                                     outcome.acc[i], log)
            with episode_of as episode:
                outcome.n_valid[i], outcome.cause[i], outcome.diverged_at_s[i] = run_episode(
                    episode, period, st, outcome.recovery_s[i])
            times.append(np.asarray(solver.solve_times_s))
            failures.append(solver.failures)
        return table

    result = batch_result(batch, "libm", drive)
    return result, SolveTimes(times, failures)
