"""Software in the loop: the simulator with the C library as its controller.

`simulate_batch(..., controller_impl="c-double" | "c-float")` (scenario key
`controller_impl`) runs every robot in the episode driver (episode.run_episode), one control
period at a time from Python, with `c_period` in place of episode.compiled_period: the same
stage functions in the same order (closed_loop.before_control: torque noise, sensors; then
the controller; closed_loop.after_control: delay, actuators, metrics, log), the controller
being one `syn_step` of the compiled C library (binding.py) configured from the robot's
packed controller row. Compiled plants (dynamic, kinematic) are stepped from
Python by `CompiledPlantEpisode` with the compiled loop's own step and divergence checks;
plants stepped from Python (MuJoCo) as usual. So with the double build every result is the
numba run's (tests/test_c_library.py), and the float build shows what single precision costs.
"""

from __future__ import annotations

from contextlib import contextmanager

from syntrack.closed_loop import (
    ActuationRows,
    Command,
    SensingRows,
    after_control,
    before_control,
    period_memory,
    step_clock,
)
from syntrack.deploy.binding import SYN_OK, CController
from syntrack.deploy.config import packed_fields
from syntrack.divergence import divergence_cause  # the compiled loop's own checks
from syntrack.episode import is_stepped, robot_params, run_episode
from syntrack.models import step_compiled_plant, wheel_angles_after, wheel_speeds_of
from syntrack.robot import P_HALF_TRACK, P_MAX_WHEEL_TORQUE, P_WHEEL_RADIUS

IMPLS = {"c-double": "double", "c-float": "float"}  # controller_impl -> the C build


class VelocityCommand:
    """The velocity command of the last period, what a kinematic plant follows (v [m/s],
    omega [rad/s]): written by the period, read by CompiledPlantEpisode.step."""

    def __init__(self) -> None:
        self.v_m_s = 0.0
        self.omega_rad_s = 0.0


def c_period(controller: CController, command: VelocityCommand, ref, params, rng, settings, acc,
             log):
    """episode.compiled_period's contract with the C controller as the controller: the
    stages before and after it are closed_loop's (every stage its robot configures), with the
    C library's own torque limit where neither a delay nor an actuator stage acts; the
    arguments as there."""
    out = controller.output
    inputs = controller.inputs
    table = ref.tolist()  # the reference table as Python floats, converted once
    memory = period_memory(rng, params.sp)
    sensing = SensingRows(params.sp, memory.es)
    actuation = ActuationRows(params.sp, params.ap, memory.delay_buffer)
    limit, clock, flat_log = params.pp[P_MAX_WHEEL_TORQUE], step_clock(settings), log.reshape(-1)
    dp = params.dp

    def period(k, truth):
        noise, seen = before_control(k, clock, dp, rng, truth, sensing)
        r = table[k]
        inputs[:7] = r
        inputs[7:] = seen
        if controller.step_inputs() != SYN_OK:
            return False, 0.0, 0.0, noise[0], noise[1], 0.0, 0.0, 0.0
        output = Command(out.e_x_m, out.e_y_m, out.e_theta_rad, out.v_c_m_s, out.omega_c_rad_s,
                         out.lyapunov, out.tau_right_cmd_Nm, out.tau_left_cmd_Nm)
        limited = (out.tau_right_Nm, out.tau_left_Nm, out.saturated & 1,
                   (out.saturated >> 1) & 1)
        tau_r, tau_l, v_cmd, omega_cmd, e_pos = after_control(
            k, clock, limit, actuation, truth, (r[0], r[1], r[2]), noise, seen, output, limited,
            acc, flat_log)
        command.v_m_s, command.omega_rad_s = v_cmd, omega_cmd
        return True, tau_r, tau_l, noise[0], noise[1], v_cmd, omega_cmd, e_pos

    return period


class CompiledPlantEpisode:
    """A compiled plant (dynamic or kinematic) stepped from Python: simulate_one's plant step,
    wheel odometry and divergence checks, behind the PlantEpisode interface of episode.py."""

    def __init__(self, plant_kind, pp, dt_s, integrator, initial_state, command: VelocityCommand):
        x, y, theta, v, omega = map(float, initial_state)
        self._s = [x, y, theta, v, omega, 0.0, 0.0]
        self._kind, self._pp, self._dt_s, self._integrator = plant_kind, pp, dt_s, integrator
        self._inv_r, self._l = 1.0 / pp[P_WHEEL_RADIUS], pp[P_HALF_TRACK]
        self._command = command
        self._input = (0.0, 0.0, 0.0, 0.0)

    @property
    def state(self):
        x, y, theta, v, omega, wr, wl = self._s
        return (x, y, theta, v, omega, wr, wl, *wheel_speeds_of(v, omega, self._l, self._inv_r))

    def jump(self, dx_m, dy_m):
        self._s[0] += dx_m
        self._s[1] += dy_m

    def apply(self, tau_right_Nm, tau_left_Nm, d1_N, d2_Nm):
        self._input = (tau_right_Nm, tau_left_Nm, d1_N, d2_Nm)

    def step(self) -> int:
        x, y, theta, v, omega, wr, wl = self._s
        x, y, theta_new, v, omega, travel = step_compiled_plant(
            self._kind, self._pp, x, y, theta, v, omega, *self._input, self._command.v_m_s,
            self._command.omega_rad_s, self._dt_s, self._integrator)
        self._s = [x, y, theta_new, v, omega, *wheel_angles_after(
            wr, wl, travel, theta_new - theta, self._l, self._inv_r)]
        return int(divergence_cause(x, y, theta_new, v, omega))


@contextmanager
def compiled_episode(plant_kind, pp, dt_s, integrator, initial_state, command: VelocityCommand):
    """A context manager yielding a CompiledPlantEpisode (what a stepped plant's
    start_episode yields)."""
    yield CompiledPlantEpisode(plant_kind, pp, dt_s, integrator, initial_state, command)


def run_c_episodes(impl, plants, ref, ctrl_kind, params, rng, s_init, settings,
                   outcome) -> None:
    """episode.run_episodes with the C controller (impl "c-double" or "c-float") on any plant;
    the arguments as there."""
    st, out = settings, outcome
    for i, plant in enumerate(plants):
        robot = robot_params(params, i)
        fields = packed_fields(int(ctrl_kind), robot.cp, st.dt_s, robot.pp[P_MAX_WHEEL_TORQUE])
        controller = CController(fields, IMPLS[impl])
        command = VelocityCommand()
        if is_stepped(plant):
            episode_of = plant.start_episode(st.dt_s, s_init[i])
        else:
            episode_of = compiled_episode(plant.kind, robot.pp, st.dt_s, st.integrator,
                                           s_init[i], command)
        period = c_period(controller, command, ref, robot, rng[i], st, out.acc[i],
                          out.log[i] if st.record else out.log[0])
        with episode_of as episode:
            out.n_valid[i], out.cause[i], out.diverged_at_s[i] = run_episode(
                episode, period, st, out.recovery_s[i])
