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

import numpy as np

from syntrack.closed_loop import control_period
from syntrack.controllers.layout import N_CTRL_STATE
from syntrack.divergence import CAUSE_NON_FINITE_CONTROL, CAUSE_NON_FINITE_STATE, CAUSE_NONE
from syntrack.metrics import track_recovery
from syntrack.sensors import N_ESTIMATOR_STATE, SEN_DELAY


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


def run_episode(episode: PlantEpisode, ref, ctrl_kind, pp, cp, dp, sp, ap, rng, slip_steps,
                slip_dx_m, slip_dy_m, dt_s, n_steps, steady_step, recovery_threshold_m, record,
                log, acc, recovery_s, period=control_period) -> tuple[int, int, float]:
    """Run one robot's episode to its end; returns (n_valid, cause, diverged_at_s).

    ref: the whole reference table (n_steps + 1, N_REF); pp, cp, dp, sp, ap: that robot's packed
    plant-robot, controller, noise, sensor and actuator parameters; rng: its PCG64 streams
    (N_STREAMS, 4), advanced in place; log (n_steps + 1, N_LOG), written when record; acc
    (2, N_ACC) and recovery_s (n_slips,), updated in place. period: the controller side,
    closed_loop.control_period or one with its signature (deploy/sil.py: the C library's).
    """
    cs = np.zeros(N_CTRL_STATE)
    es = np.zeros(N_ESTIMATOR_STATE)
    delay_buffer = np.zeros((max(1, int(sp[SEN_DELAY])), 4))
    n_slips = slip_steps.shape[0]
    next_slip, pending = 0, -1
    for k in range(n_steps + 1):
        if next_slip < n_slips and slip_steps[next_slip] == k:
            episode.jump(slip_dx_m, slip_dy_m)
            pending, next_slip = next_slip, next_slip + 1
        x, y, theta, v, omega, wr, wl, wsr, wsl = episode.state
        ok, tau_r, tau_l, d1, d2, _, _, e_pos = period(
            k, n_steps, dt_s, ref, ctrl_kind, cp, cs, dp, sp, es, delay_buffer, ap, pp, rng,
            x, y, theta, v, omega, wr, wl, wsr, wsl, steady_step, acc, record, log)
        if not ok:
            return k, CAUSE_NON_FINITE_CONTROL, k * dt_s
        pending = track_recovery(recovery_s, pending, k, slip_steps, dt_s, e_pos,
                                 recovery_threshold_m)
        if k == n_steps:
            break
        episode.apply(tau_r, tau_l, d1, d2)
        code = episode.step()
        if not code and not all(math.isfinite(c) for c in episode.state):
            code = CAUSE_NON_FINITE_STATE
        if code:
            return k + 1, code, (k + 1) * dt_s
    return n_steps + 1, CAUSE_NONE, 0.0


def run_episodes(plants, ref, ctrl_kind, params, rng, s_init, settings, outcome) -> None:
    """scalar_loop.simulate_packed's contract for N robots on plants stepped from Python, one
    robot after the other: plants, N SteppedPlant; params: closed_loop.LoopParams; rng
    (N, N_STREAMS, 4); s_init (N, 5); settings: closed_loop.LoopSettings; outcome:
    results.RunOutcome, written."""
    p, st, out = params, settings, outcome
    for i, plant in enumerate(plants):
        with plant.start_episode(st.dt_s, s_init[i]) as episode:
            out.n_valid[i], out.cause[i], out.diverged_at_s[i] = run_episode(
                episode, ref, ctrl_kind, p.pp[i], p.cp[i], p.dp[i], p.sp[i], p.ap[i], rng[i],
                st.slip_steps, st.slip_dx_m, st.slip_dy_m, st.dt_s, st.n_steps, st.steady_step,
                st.recovery_threshold_m, st.record, out.log[i] if st.record else out.log[0],
                out.acc[i], out.recovery_s[i])
