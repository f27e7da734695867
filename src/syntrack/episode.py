"""The episode driver for plants stepped from Python (MuJoCo today; a hardware or ROS bridge
later): one loop for every such plant, the counterpart of scalar_loop.simulate_one for compiled
plants.

The plant seam. A compiled plant (models.py: dynamic, kinematic) is a kind code and a packed
parameter row, stepped inside the compiled batch loop (simulate.py). A plant stepped from
Python instead has a method `start_episode(dt_s, initial_state)` returning a context manager
that yields one robot's PlantEpisode: its state read, its input write, its step (and the pose
jump a slip makes). Everything else is this driver's, the same as in the compiled loop: slips
at step boundaries, the controller side (closed_loop.control_period: noise, sensors,
controller, delay, actuators, metrics, log), slip-recovery tracking, the controller's and the
estimator's memory and delay buffer, and the divergence bookkeeping (n_valid, cause,
diverged_at_s).

Per control step k = 0 .. n_steps: a slip scheduled at k jumps the pose; the controller side
runs on `episode.state`; at k < n_steps the torques and the noise are written (`apply`) and
the plant advances one step (`step`), which returns 0 or a DivergenceCause code.
"""

from __future__ import annotations

import math
from typing import Protocol

from syntrack.closed_loop import LoopParams, control_period, period_memory, step_clock
from syntrack.divergence import CAUSE_NON_FINITE_CONTROL, CAUSE_NON_FINITE_STATE, CAUSE_NONE
from syntrack.metrics import track_recovery
from syntrack.robot import P_MAX_WHEEL_TORQUE


class PlantEpisode(Protocol):
    """One robot's run on a plant stepped from Python."""

    state: tuple
    """The true state now: (x, y, theta, v, omega, wheel angle right, left [rad], wheel speed
    right, left [rad/s]); theta continuous (not wrapped). Updated by jump and step."""

    def jump(self, dx_m: float, dy_m: float) -> None:
        """Move the robot by (dx, dy), a slip, keeping its velocities."""

    def apply(self, tau_right_Nm: float, tau_left_Nm: float, d1_N: float, d2_Nm: float) -> None:
        """Hold these wheel torques and this torque noise over the next step (d1 a force along
        the heading, d2 a torque about the vertical, as in eq. (9))."""

    def step(self) -> int:
        """Advance one control step; 0, or the DivergenceCause code that ends the run (a
        non-finite state that the plant does not name otherwise is NON_FINITE_STATE)."""


class SteppedPlant(Protocol):
    """A plant stepped from Python: it starts one episode per robot."""

    def start_episode(self, dt_s: float, initial_state):
        """A context manager yielding the PlantEpisode of a robot at initial_state (x, y,
        theta, v, omega); leaving it releases what the episode holds."""


def is_stepped(plant) -> bool:
    """Whether `plant` is stepped from Python (this driver) rather than compiled."""
    # not isinstance(plant, SteppedPlant): a runtime-checkable Protocol costs ~50 us a call
    return callable(getattr(plant, "start_episode", None))


def compiled_period(ref, ctrl_kind, params, rng, settings, acc, log):
    """One robot's controller side on the compiled controllers (closed_loop.control_period),
    as run_episode takes it: period(k, truth) -> (ok, tau_right, tau_left, d1, d2, v_cmd,
    omega_cmd, e_pos), truth the episode's state.

    ref: the whole reference table (n_steps + 1, N_REF); params: the robot's
    closed_loop.LoopParams rows (each (width,)); rng: its PCG64 streams (N_STREAMS, 4),
    advanced in place; settings: closed_loop.LoopSettings; acc (2, N_ACC), updated in place;
    log (n_steps + 1, N_LOG), written when settings.record.
    """
    memory = period_memory(rng, params.sp)
    limit, clock, flat_log = params.pp[P_MAX_WHEEL_TORQUE], step_clock(settings), log.reshape(-1)
    cp, dp, sp, ap = params.cp, params.dp, params.sp, params.ap
    cs, es, delay_buffer = memory.cs, memory.es, memory.delay_buffer

    def period(k, truth):
        return control_period(k, ref, ctrl_kind, limit, cp, dp, rng, cs, clock, truth, acc,
                              flat_log, sp, ap, es, delay_buffer)

    return period


def run_episode(episode: PlantEpisode, period, settings, recovery_s) -> tuple[int, int, float]:
    """Run one robot's episode to its end; returns (n_valid, cause, diverged_at_s).

    period: its controller side, compiled_period's or one with its contract (deploy/sil.py:
    the C library's); settings: closed_loop.LoopSettings; recovery_s (n_slips,), updated in
    place.
    """
    slip_steps, dt_s, n_steps = settings.slip_steps, settings.dt_s, int(settings.n_steps)
    n_slips = slip_steps.shape[0]
    next_slip, pending = 0, -1
    for k in range(n_steps + 1):
        if next_slip < n_slips and slip_steps[next_slip] == k:
            episode.jump(settings.slip_dx_m, settings.slip_dy_m)
            pending, next_slip = next_slip, next_slip + 1
        ok, tau_r, tau_l, d1, d2, _, _, e_pos = period(k, episode.state)
        if not ok:
            return k, CAUSE_NON_FINITE_CONTROL, k * dt_s
        pending = track_recovery(recovery_s, pending, k, slip_steps, dt_s, e_pos,
                                 settings.recovery_threshold_m)
        if k == n_steps:
            break
        episode.apply(tau_r, tau_l, d1, d2)
        code = episode.step()
        if not code and not all(math.isfinite(c) for c in episode.state):
            code = CAUSE_NON_FINITE_STATE
        if code:
            return k + 1, code, (k + 1) * dt_s
    return n_steps + 1, CAUSE_NONE, 0.0


def robot_params(params, i: int):
    """Robot i's rows of a batch's closed_loop.LoopParams (each (N, width)): a LoopParams of
    (width,) rows."""
    return LoopParams(*(rows[i] for rows in params))


def run_episodes(plants, ref, ctrl_kind, params, rng, s_init, settings, outcome) -> None:
    """scalar_loop.simulate_packed's contract for N robots on plants stepped from Python, one
    robot after the other: plants, N SteppedPlant; params: closed_loop.LoopParams; rng
    (N, N_STREAMS, 4); s_init (N, 5); settings: closed_loop.LoopSettings; outcome:
    results.RunOutcome, written."""
    st, out = settings, outcome
    for i, plant in enumerate(plants):
        period = compiled_period(ref, ctrl_kind, robot_params(params, i), rng[i], st,
                                 out.acc[i], out.log[i] if st.record else out.log[0])
        with plant.start_episode(st.dt_s, s_init[i]) as episode:
            out.n_valid[i], out.cause[i], out.diverged_at_s[i] = run_episode(
                episode, period, st, out.recovery_s[i])
