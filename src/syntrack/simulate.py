"""The fixed-step, batched, compiled closed-loop simulator.

Per control step k (t_k = k dt, k = 0 .. n_steps):
  1. a slip scheduled at k jumps the pose (before anything sees it);
  2. the controller side runs (closed_loop.control_period): the torque noise for
     [t_k, t_k+1) is drawn from the robot's torque-noise stream, the sensors (with noise from
     their own stream) give the controller its view of the state, the controller commands,
     the delay line and the actuators turn the command into applied wheel torques, the
     sample is logged and the metrics accumulated;
  3. the plant advances one step (RK4 or explicit Euler) with torques and noise held, and the
     wheels turn by the distance travelled and the heading change.
A robot whose state turns non-finite or absurd is stopped and flagged with the time and cause
(divergence.DivergenceCause).

The plant seam: compiled plants (models.COMPILED_PLANTS, stepped by models.step_compiled_plant)
run in this compiled batch loop; plants stepped from Python (a `start_episode` method: MuJoCo,
later a hardware bridge) run in the one episode driver of episode.py, on the same records
(closed_loop.LoopParams, LoopSettings, results.RunOutcome) and the same controller side.

Robots of a batch run in parallel (numba prange) and independently: run i of a batch is the
same run alone, bit for bit. The loop runs window by window (trajectories.windows), each
window's reference evaluated alone, so a run with metrics only takes the same memory whatever
its duration; the windows depend on the number of steps alone, never on the batch.
The whole loop is compiled and cached on disk (numba cache=True), so a second process does
not compile again.

simulate_batch in three steps: its inputs checked (by the rules of run_options.py, which the
scenario schema applies too) and packed (packed_batch.pack_batch); the back-end that runs them
chosen (the route table, batch_routes.ROUTES); and run (batch_routes.simulate_routed).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from syntrack.actuators import Actuator
from syntrack.batch_routes import simulate_routed
from syntrack.disturbances import Slips, TorqueNoise
from syntrack.packed_batch import pack_batch
from syntrack.results import BatchResult, RunResult
from syntrack.sensors import Sensors
from syntrack.trajectories import Reference


def simulate_batch(
    reference: Reference,
    controller,
    plant,
    *,
    initial_state=(0.0, 0.0, 0.0, 0.0, 0.0),
    torque_noise: TorqueNoise | Sequence[TorqueNoise] | None = None,
    slips: Slips | None = None,
    seed: int | Sequence[int] = 0,
    duration_s: float = 100.0,
    dt_s: float = 0.005,
    integrator: str = "rk4",
    record: bool = True,
    steady_from_s: float = 0.0,
    recovery_threshold_m: float = 0.05,
    actuator: Actuator | Sequence[Actuator] | None = None,
    sensors: Sensors | Sequence[Sensors] | None = None,
    controller_impl: str = "numba",
    plant_rows: np.ndarray | None = None,
    noise_rows: np.ndarray | None = None,
    transcendentals: str = "auto",
) -> BatchResult:
    """Simulate a batch of N closed-loop runs on one reference.

    `controller`, `plant`, `torque_noise`, `actuator`, `sensors` and `seed` are one object
    (shared) or a sequence of N; `initial_state` has shape (5,) / (3,) or (N, 5) / (N, 3)
    (x [m], y [m], theta [rad], v [m/s], omega [rad/s]). All controllers share one kind, all
    plants one kind. With record=False only metrics are kept, memory does not grow with the
    duration, and the result's t_s and reference_table are empty. Combinations that would
    silently do nothing are refused (run_options.refuse_no_ops). A plant stepped from Python
    (MuJoCo) runs its robots one after the other, in the episode driver (episode.py); so does
    every plant with controller_impl "c-double" or "c-float", the C library in the loop
    (deploy/sil.py): batch_routes.ROUTES says which back-end runs a batch, and why.

    plant_rows, noise_rows: N runs already packed, (N, width) float64, in place of each run's
    plant.pack() / torque_noise.pack() (Monte Carlo packs its sampled columns so, without an
    object per run: montecarlo.pack_runs); the objects given then only say the kinds and
    options. Only for compiled plants and the numba controller.
    transcendentals: "auto" (poly_trig's polynomials for the robots the SIMD lane loop runs,
    lanes.covered_robots, and libm for the others: a batch mixing both runs the two groups
    apart, so each robot's result is the one it has alone), "libm" (the reference), or "poly"
    (refused unless the lanes run every robot). The result's `transcendentals`, (N,), says what
    each robot used.
    """
    batch = pack_batch(
        controller, plant, initial_state=initial_state, torque_noise=torque_noise, slips=slips,
        seed=seed, duration_s=duration_s, dt_s=dt_s, integrator=integrator, record=record,
        steady_from_s=steady_from_s, recovery_threshold_m=recovery_threshold_m,
        actuator=actuator, sensors=sensors, controller_impl=controller_impl,
        plant_rows=plant_rows, noise_rows=noise_rows, transcendentals=transcendentals)
    return simulate_routed(reference, batch)


def simulate(reference: Reference, controller, plant, **options) -> RunResult:
    """Simulate one run (see `simulate_batch` for the options); the result of run 0."""
    return simulate_batch(reference, controller, plant, record=True, **options).run(0)
