"""Which back-end runs a batch, and why: the route table ROUTES, a row per back-end and one for
the mixed batch's split, asked in order (the first row whose condition holds runs the batch).
simulate_batch (through simulate_routed) and transcendentals_used read the same table. The
back-ends: a controller kind stepped from Python (nmpc.loop.run_python_episodes), the C
library in the loop (deploy.sil.run_c_episodes), the episode driver of the
plants stepped from Python (episode.run_episodes), the SIMD lanes (lanes.simulate_lanes) and
the scalar compiled loop (scalar_loop.simulate_windows runs both of these last).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from syntrack import lanes
from syntrack.actuators import Actuator
from syntrack.controllers import registry
from syntrack.controllers.layout import C_MODEL, C_SHAPE
from syntrack.episode import is_stepped, run_episodes
from syntrack.errors import UserError
from syntrack.memory_budget import check_memory
from syntrack.models import INTEGRATORS
from syntrack.packed_batch import PackedBatch, robot_stages, sensor_row
from syntrack.results import BatchResult, RunOutcome
from syntrack.robot import has_friction
from syntrack.run_options import TRANSCENDENTALS
from syntrack.scalar_loop import simulate_windows
from syntrack.sensors import Sensors
from syntrack.trajectories import Reference, reference_table


class BatchFacts(NamedTuple):
    """What the route table reads of a batch, or of one run's components: controller_impl;
    stepped (plants stepped from Python, episode.is_stepped); transcendentals, as asked; and
    what the SIMD lanes' cover reads: the plant and controller kinds, the integrator's name,
    the controller rows cp (N, N_CTRL_PARAMS), the robots' stages (N,) bool
    (packed_batch.robot_stages) and their wheel friction (N,) bool (wheel_friction: the
    lanes have none, so such a robot is kept out of them as one with a stage is)."""

    controller_impl: str
    stepped: bool
    transcendentals: str
    plant_kind: int
    ctrl_kind: int
    integrator: str
    cp: np.ndarray
    stages: np.ndarray
    friction: np.ndarray

    def robots_in_lanes(self) -> np.ndarray:
        """(N,) bool: the robots the SIMD lanes could run alone (lanes.covered_robots)."""
        return lanes.covered_robots(int(self.plant_kind), int(self.ctrl_kind),
                                    INTEGRATORS[self.integrator], self.cp,
                                    self.stages | self.friction)

    def lanes_cover(self) -> bool:
        """Whether the SIMD lanes run the whole batch (lanes.covers)."""
        return lanes.covers(int(self.plant_kind), int(self.ctrl_kind),
                            INTEGRATORS[self.integrator], self.cp,
                            bool((self.stages | self.friction).any()))

    def lanes_cover_some(self) -> bool:
        """Whether the SIMD lanes could run some robots of the batch but not all."""
        in_lanes = self.robots_in_lanes()
        return bool(in_lanes.any() and not in_lanes.all())


class Route(NamedTuple):
    """A row of the route table: the back-end's name; why it runs a batch, in words; when, a
    condition on BatchFacts; poly, whether it computes with poly_trig's polynomials where they
    are asked for (the SIMD lanes alone do); run(reference, batch, facts, used) -> BatchResult,
    used being what the batch computes with (computed_with)."""

    name: str
    why: str
    when: Callable[[BatchFacts], bool]
    poly: bool
    run: Callable[[Reference, PackedBatch, BatchFacts, str], BatchResult]


def computed_with(route: Route, asked: str) -> str:
    """"libm" or "poly": what a batch computes with on this route, given what was asked. "poly"
    where the route does not run it is refused (it would silently be libm); "auto" is poly
    where it does."""
    if asked == "libm":
        return "libm"
    if route.poly:
        return "poly"
    if asked == "poly":
        raise UserError('transcendentals: "poly" runs only in the SIMD lane loop (dynamic plant, '
                        'rk4, cascade-synergetic with analytic rates, no shaping, sensor, delay '
                        'or actuator model, no wheel friction), and not every robot of this '
                        'batch runs there; use "libm" or "auto"')
    return "libm"


def batch_result(batch: PackedBatch, used: str, drive: Callable[[RunOutcome], np.ndarray]
                 ) -> BatchResult:
    """The batch's result: a new outcome (PackedBatch.new_outcome) written by drive(outcome),
    which returns the reference table (empty when not recorded)."""
    outcome = batch.new_outcome()
    return batch.result(outcome, drive(outcome), used)


def _run_c_library(reference: Reference, batch: PackedBatch, facts: BatchFacts,
                   used: str) -> BatchResult:
    # imported here: the C library's binding only for the batches that run it
    from syntrack.deploy.sil import run_c_episodes

    def drive(outcome: RunOutcome) -> np.ndarray:
        ref_table = reference_table(reference, batch.dt_s, int(batch.settings.n_steps))
        run_c_episodes(batch.controller_impl, batch.plants, ref_table, np.int64(batch.ctrl_kind),
                       batch.params, batch.rng, batch.s_init, batch.settings, outcome)
        return ref_table
    return batch_result(batch, used, drive)


def _run_episodes(reference: Reference, batch: PackedBatch, facts: BatchFacts,
                  used: str) -> BatchResult:
    def drive(outcome: RunOutcome) -> np.ndarray:
        ref_table = reference_table(reference, batch.dt_s, int(batch.settings.n_steps))
        run_episodes(batch.plants, ref_table, np.int64(batch.ctrl_kind), batch.params,
                     batch.rng, batch.s_init, batch.settings, outcome)
        return ref_table
    return batch_result(batch, used, drive)


def _run_compiled(reference: Reference, batch: PackedBatch, facts: BatchFacts, used: str, *,
                  lanes_run: bool) -> BatchResult:
    return batch_result(batch, used, lambda outcome: simulate_windows(
        reference, np.int64(batch.plant_kind), np.int64(batch.ctrl_kind), batch.params,
        batch.rng, batch.s_init, batch.settings, outcome, bool(facts.stages.any()), lanes_run,
        used))


def _run_lanes(reference: Reference, batch: PackedBatch, facts: BatchFacts,
               used: str) -> BatchResult:
    return _run_compiled(reference, batch, facts, used, lanes_run=True)


def _run_scalar(reference: Reference, batch: PackedBatch, facts: BatchFacts,
                used: str) -> BatchResult:
    return _run_compiled(reference, batch, facts, used, lanes_run=False)


def _run_apart(reference: Reference, batch: PackedBatch, facts: BatchFacts,
               used: str) -> BatchResult:
    """The robots the lanes could run alone and the others run apart, one group after the
    other, each by its own route (so with what it computes with alone: `used` is not read),
    each copied into the whole batch's arrays as it ends."""
    in_lanes = facts.robots_in_lanes()
    groups = (np.flatnonzero(in_lanes), np.flatnonzero(~in_lanes))
    if batch.settings.record:
        check_memory(batch.n + max(map(len, groups)), int(batch.settings.n_steps) + 1)
    merged = None
    for idx in groups:
        merged = _merged_into(merged, batch.n, idx, simulate_routed(reference, batch.robots(idx)))
    return merged


def _merged_into(merged: BatchResult | None, n: int, idx: np.ndarray,
                 part: BatchResult) -> BatchResult:
    """`part`, the BatchResult of robots idx of a batch of n, copied into `merged` (made from
    the first part: its per-robot arrays of n robots, the batch's own fields)."""
    names = ("acc", "recovery_s", "n_valid", "cause", "diverged_at_s", "transcendentals",
             *(("log",) if part.log is not None else ()))
    if merged is None:
        merged = dataclasses.replace(part, **{
            name: np.empty((n, *getattr(part, name).shape[1:]), dtype=getattr(part, name).dtype)
            for name in names})
    for name in names:
        getattr(merged, name)[idx] = getattr(part, name)
    return merged


def _run_python_controller(reference: Reference, batch: PackedBatch, facts: BatchFacts,
                           used: str) -> BatchResult:
    # imported here: CasADi (the optimal extra) only for the batches that run it
    from syntrack.nmpc.loop import run_python_episodes

    return run_python_episodes(reference, batch)[0]


# The route table: the first row whose condition holds runs the batch.
ROUTES = (
    Route("python-controller", "a controller kind stepped from Python (the registry's "
          "python_period: cascade-nmpc), in the episode driver, one robot after the other; "
          "never the compiled loop, which has no branch for it",
          lambda f: registry.stepped_from_python(f.ctrl_kind), False, _run_python_controller),
    Route("c-library", 'controller_impl "c-double" or "c-float": the C library in the loop '
          "(deploy/sil.py), in the episode driver, one robot after the other, on any plant",
          lambda f: f.controller_impl != "numba", False, _run_c_library),
    Route("episodes", "plants stepped from Python (MuJoCo): the episode driver (episode.py), "
          "one robot after the other",
          lambda f: f.stepped, False, _run_episodes),
    Route("split", 'transcendentals "auto", and the SIMD lanes could run some robots but not '
          "all: the two groups run apart, each by this table, and are merged, so that each "
          "robot's result is the one it has alone",
          lambda f: f.transcendentals == "auto" and f.lanes_cover_some(), False, _run_apart),
    Route("lanes", "every robot is one the SIMD lanes run (lanes.covers): the lane loop, through "
          "scalar_loop.simulate_windows (which keeps a lone robot with libm in the scalar loop, "
          "the same bit for bit)",
          lambda f: f.lanes_cover(), True, _run_lanes),
    Route("scalar", "any other batch of compiled plants: the scalar compiled loop, robots in "
          "parallel (scalar_loop.simulate_windows)",
          lambda f: True, False, _run_scalar),
)


def wheel_friction(pp: np.ndarray, cp: np.ndarray) -> np.ndarray:
    """(N,) bool: the robots whose plant (rows pp) or controller model (in rows cp) has wheel
    friction (robot.has_friction)."""
    return has_friction(pp) | has_friction(cp[:, C_MODEL:C_SHAPE])


def route_of(facts: BatchFacts) -> Route:
    """The row of ROUTES that runs a batch of these facts."""
    return next(route for route in ROUTES if route.when(facts))


def facts_of(batch: PackedBatch) -> BatchFacts:
    """What the route table reads of a packed batch."""
    return BatchFacts(
        controller_impl=batch.controller_impl, stepped=batch.stepped,
        transcendentals=batch.transcendentals, plant_kind=batch.plant_kind,
        ctrl_kind=batch.ctrl_kind, integrator=batch.integrator, cp=batch.params.cp,
        stages=robot_stages(batch.params.sp, batch.params.ap),
        friction=wheel_friction(batch.params.pp, batch.params.cp))


def simulate_routed(reference: Reference, batch: PackedBatch) -> BatchResult:
    """The batch run on `reference` by the back-end the route table picks for it."""
    facts = facts_of(batch)
    route = route_of(facts)
    return route.run(reference, batch, facts, computed_with(route, batch.transcendentals))


def transcendentals_used(asked: str, controller, plant, *, integrator: str = "rk4",
                         controller_impl: str = "numba", actuator: Actuator | None = None,
                         sensors: Sensors | None = None, dt_s: float = 0.005) -> str:
    """What a run of these components computes its sines, cosines and hypot with, "libm" or
    "poly", decided before it runs by the route table simulate_batch reads; "poly" where the
    SIMD lanes would not run is refused."""
    TRANSCENDENTALS.check("transcendentals", asked)
    actuator = Actuator() if actuator is None else actuator
    sensors = Sensors() if sensors is None else sensors
    stages = robot_stages(sensor_row(sensors, controller, plant, dt_s)[None, :],
                          actuator.pack()[None, :])
    facts = BatchFacts(
        controller_impl=controller_impl, stepped=is_stepped(plant), transcendentals=asked,
        plant_kind=plant.kind, ctrl_kind=controller.kind, integrator=integrator,
        cp=controller.pack()[None, :], stages=stages,
        friction=wheel_friction(plant.pack()[None, :], controller.pack()[None, :]))
    return computed_with(route_of(facts), asked)
