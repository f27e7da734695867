"""The simulated robot of `syntrack ros sim` without its ROS side: one robot's run of a
scenario on the episode driver (episode.run_episode), the controller outside, asked for its
command once a period.

The plant is the scenario's (the dynamic plant of eq. (9) or the kinematic one, stepped from
Python by deploy.sil.CompiledPlantEpisode with the compiled loop's own step and divergence
checks, or MuJoCo), with the simulator's slips (run_episode), torque noise and sensors
(closed_loop.before_control), delay line, actuators, metrics and log
(closed_loop.after_control), packed as simulate_batch packs them (packed_batch.pack_batch).
Only the controller stage is replaced: `period_of(run, command_of)` calls command_of(k, truth,
seen), the controller's closed_loop.Command at t_k (over ROS: cli/ros_sim.py; in a test: the
compiled controller, closed_loop.controlled), between the two stages. With the compiled controller
there the run is `syntrack run`'s with transcendentals "libm", bit for bit.

No rclpy here.
"""

from __future__ import annotations

import numpy as np

from syntrack.closed_loop import (
    ActuationRows,
    Command,
    SensingRows,
    after_control,
    before_control,
    controlled,
    period_memory,
    step_clock,
)
from syntrack.deploy.sil import VelocityCommand, compiled_episode
from syntrack.episode import is_stepped, robot_params, run_episode
from syntrack.errors import UserError
from syntrack.packed_batch import pack_batch
from syntrack.results import BatchResult
from syntrack.robot import P_MAX_WHEEL_TORQUE
from syntrack.trajectories import reference_table

TRANSCENDENTALS_USED = "libm"  # a plant stepped from Python computes with libm


ZERO_COMMAND = Command(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


class PlantRun:
    """One robot's run of a scenario (its scenario.Setup) as the simulator packs it.

    Attributes: batch, the packed batch of one robot (packed_batch.PackedBatch); robot, its
    closed_loop.LoopParams rows (each (width,)); settings (closed_loop.LoopSettings);
    ref_table (n_steps + 1, N_REF), the reference at t_k; outcome (results.RunOutcome of one
    robot), written as the run goes; velocity, the kinematic plant's VelocityCommand.
    """

    def __init__(self, setup) -> None:
        s = setup.scenario
        if s.transcendentals == "poly":
            raise UserError(f'{setup.label}: transcendentals: "poly" runs only in the SIMD lane '
                            'loop; the ROS sim steps its plant from Python with libm: use '
                            '"libm" or "auto"')
        opts = setup.options()
        self.batch = pack_batch(setup.controller, setup.plant, record=True, plant_rows=None,
                                noise_rows=None, **opts)
        self.setup = setup
        self.robot = robot_params(self.batch.params, 0)
        self.settings = st = self.batch.settings
        self.n_steps, self.dt_s = int(st.n_steps), float(st.dt_s)
        self.ref_table = reference_table(setup.reference, self.dt_s, self.n_steps)
        self.outcome = self.batch.new_outcome()
        self.velocity = VelocityCommand()

    def episode(self):
        """A context manager yielding the robot's episode.PlantEpisode at its start."""
        plant, s_init = self.batch.plants[0], self.batch.s_init[0]
        if is_stepped(plant):
            return plant.start_episode(self.dt_s, s_init)
        return compiled_episode(plant.kind, self.robot.pp, self.dt_s, self.settings.integrator,
                                 s_init, self.velocity)

    def result(self) -> BatchResult:
        """The run's BatchResult (one robot), as simulate_batch gives it."""
        return self.batch.result(self.outcome, self.ref_table, TRANSCENDENTALS_USED)


def period_of(run: PlantRun, command_of):
    """episode.compiled_period's contract, period(k, truth) -> (ok, tau_right, tau_left, d1,
    d2, v_cmd, omega_cmd, e_pos), with command_of(k, truth, seen) -> closed_loop.Command as
    the controller stage: before_control (torque noise, sensors), command_of, after_control
    (delay, actuators, metrics, log), every stage its robot configures. truth: the true state
    (episode.PlantEpisode.state); seen: (x, y, theta, v, omega) as the controller sees it at
    t_k. The period is always ok: a controller that
    commands zero effort is applied, not a divergence."""
    robot, velocity = run.robot, run.velocity
    memory = period_memory(run.batch.rng[0], robot.sp)
    rng, dp, table = memory.rng, robot.dp, run.ref_table
    sensing = SensingRows(robot.sp, memory.es)
    actuation = ActuationRows(robot.sp, robot.ap, memory.delay_buffer)
    limit, clock = robot.pp[P_MAX_WHEEL_TORQUE], step_clock(run.settings)
    acc, flat_log = run.outcome.acc[0], run.outcome.log[0].reshape(-1)

    def period(k, truth):
        noise, seen = before_control(k, clock, dp, rng, truth, sensing)
        command = command_of(k, truth, seen)
        pose_r = (table[k, 0], table[k, 1], table[k, 2])
        tau_r, tau_l, v_cmd, omega_cmd, e_pos = after_control(
            k, clock, limit, actuation, truth, pose_r, noise, seen, command, None, acc,
            flat_log)
        velocity.v_m_s, velocity.omega_rad_s = v_cmd, omega_cmd
        return True, tau_r, tau_l, noise[0], noise[1], v_cmd, omega_cmd, e_pos

    return period


def run_with(run: PlantRun, command_of) -> BatchResult:
    """Run the whole episode with command_of as the controller (period_of); returns
    run.result()."""
    period, out = period_of(run, command_of), run.outcome
    with run.episode() as episode:
        out.n_valid[0], out.cause[0], out.diverged_at_s[0] = run_episode(
            episode, period, run.settings, out.recovery_s[0])
    return run.result()


def compiled_controller(run: PlantRun):
    """command_of for period_of: the scenario's compiled controller (closed_loop.controlled,
    the simulator's own kernel, on its packed row and a memory of its own) on what it sees;
    the zero command where its output is not finite (what the controller node commands)."""
    ctrl_kind, cp = np.int64(run.batch.ctrl_kind), run.robot.cp
    dt_s, table = run.dt_s, run.ref_table
    cs = period_memory(run.batch.rng[0], run.robot.sp).cs

    def command_of(k, truth, seen):
        ok, command = controlled(ctrl_kind, cp, cs, dt_s, table, k, seen)
        return command if ok else ZERO_COMMAND

    return command_of
