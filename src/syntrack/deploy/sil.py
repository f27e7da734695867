"""Software in the loop: the simulator with the C library as its controller.

`simulate_batch(..., controller_impl="c-double" | "c-float")` (scenario key
`controller_impl`) runs every robot in the episode driver (episode.run_episode), one control
period at a time from Python, with `c_period` in place of closed_loop.control_period: the
same stages in the same order (torque noise, sensors, controller, delay, actuators, metrics,
log), the controller being one `syn_step` of the compiled C library (binding.py) configured
from the robot's packed controller row. Compiled plants (dynamic, kinematic) are stepped from
Python by `CompiledPlantEpisode` with the compiled loop's own step and divergence checks;
plants stepped from Python (MuJoCo) as usual. So with the double build every result is the
numba run's (tests/test_c_library.py), and the float build shows what single precision costs.
"""

from __future__ import annotations

import math
from contextlib import contextmanager

from numba import njit

from syntrack.actuators import A_MAX_WHEEL_SPEED, A_MOTOR, actuate, clip_torque
from syntrack.angles import wrap_angle
from syntrack.deploy.binding import SYN_OK, CController
from syntrack.deploy.config import packed_fields
from syntrack.disturbances import draw_torque_noise
from syntrack.divergence import divergence_cause  # the compiled loop's own checks
from syntrack.episode import is_stepped, run_episode
from syntrack.metrics import accumulate
from syntrack.models import step_compiled_plant
from syntrack.pcg64 import STREAM_SENSORS, STREAM_TORQUE_NOISE
from syntrack.results import (
    LOG_D1,
    LOG_D2,
    LOG_E_POS,
    LOG_ETHETA,
    LOG_EX,
    LOG_EY,
    LOG_OMEGA,
    LOG_OMEGAC,
    LOG_SAT_L,
    LOG_SAT_R,
    LOG_TAU_L,
    LOG_TAU_L_CMD,
    LOG_TAU_R,
    LOG_TAU_R_CMD,
    LOG_THETA,
    LOG_THETA_EST,
    LOG_V,
    LOG_V_LYAP,
    LOG_VC,
    LOG_VOLT_L,
    LOG_VOLT_R,
    LOG_X,
    LOG_X_EST,
    LOG_Y,
    LOG_Y_EST,
)
from syntrack.robot import P_HALF_TRACK, P_MAX_WHEEL_TORQUE, P_WHEEL_RADIUS
from syntrack.sensors import SEN_DELAY, SEN_ESTIMATE, delayed, sense

IMPLS = {"c-double": "double", "c-float": "float"}  # controller_impl -> the C build


@njit(cache=True, error_model="numpy")
def _hypot(a, b):
    """The compiled loop's hypot (libm's; CPython's math.hypot rounds differently)."""
    return math.hypot(a, b)


class _Command:
    """The velocity command of the last period (what a kinematic plant follows)."""

    v_m_s = 0.0
    omega_rad_s = 0.0


def c_period(controller: CController, command: _Command):
    """closed_loop.control_period's contract with the C controller as the controller."""
    out = controller.output
    inputs = controller.inputs
    rows = {}  # the reference table as Python floats, converted once

    def period(k, n_steps, dt_s, ref, ctrl_kind, cp, cs, dp, sp, es, delay_buffer, ap, pp,
               rng, x, y, theta, v, omega, wheel_right_rad, wheel_left_rad,
               wheel_speed_right_rad_s, wheel_speed_left_rad_s, steady_step, acc, record, log):
        last = k == n_steps
        t = k * dt_s
        d1 = 0.0
        d2 = 0.0
        if not last:
            d1, d2 = draw_torque_noise(dp, rng[STREAM_TORQUE_NOISE])
        estimate = sp[SEN_ESTIMATE] != 0.0
        if estimate:
            xm, ym, thm, vm, wm = sense(sp, es, rng[STREAM_SENSORS], k, dt_s, x, y, theta, v,
                                        omega, wheel_right_rad, wheel_left_rad)
        else:
            xm, ym, thm, vm, wm = x, y, theta, v, omega
        table = rows.get(id(ref))
        if table is None:
            table = rows[id(ref)] = ref.tolist()
        r = table[k]
        x_r, y_r, theta_r = r[0], r[1], r[2]
        inputs[:7] = r
        inputs[7:] = xm, ym, thm, vm, wm
        status = controller.step_inputs()
        if status != SYN_OK:
            return False, 0.0, 0.0, d1, d2, 0.0, 0.0, 0.0
        e_x, e_y, e_theta = out.e_x_m, out.e_y_m, out.e_theta_rad
        v_c, omega_c, lyap = out.v_c_m_s, out.omega_c_rad_s, out.lyapunov
        tau_r_cmd, tau_l_cmd = out.tau_right_cmd_Nm, out.tau_left_cmd_Nm
        # the delay line holds the wheel torques (the C output) where the simulator's holds
        # (tau_v, tau_omega): the same values up to the rounding of the split
        delay = sp[SEN_DELAY] != 0.0
        if delay:
            req_r, req_l, v_cmd, omega_cmd = delayed(delay_buffer, sp[SEN_DELAY], k, tau_r_cmd,
                                                     tau_l_cmd, v_c, omega_c)
        else:
            req_r, req_l, v_cmd, omega_cmd = tau_r_cmd, tau_l_cmd, v_c, omega_c
        limit = pp[P_MAX_WHEEL_TORQUE]
        volt_r = 0.0
        volt_l = 0.0
        if ap[A_MOTOR] != 0.0 or ap[A_MAX_WHEEL_SPEED] < math.inf:
            tau_r, volt_r, sat_r = actuate(ap, limit, req_r, wheel_speed_right_rad_s)
            tau_l, volt_l, sat_l = actuate(ap, limit, req_l, wheel_speed_left_rad_s)
        elif delay:
            tau_r, sat_r = clip_torque(req_r, limit)
            tau_l, sat_l = clip_torque(req_l, limit)
        else:  # the torque limit alone: the C library's own
            tau_r, tau_l = out.tau_right_Nm, out.tau_left_Nm
            sat_r, sat_l = out.saturated & 1, (out.saturated >> 1) & 1
        command.v_m_s, command.omega_rad_s = v_cmd, omega_cmd
        e_pos = _hypot(x_r - x, y_r - y)
        e_theta_true = wrap_angle(theta_r - theta) if estimate else e_theta
        step = 0.0 if last else dt_s
        saturated = (sat_r | sat_l) != 0
        accumulate(acc[0], t, step, e_pos, e_theta_true, tau_r, tau_l, tau_r_cmd, tau_l_cmd,
                   saturated)
        if k >= steady_step:
            accumulate(acc[1], t, step, e_pos, e_theta_true, tau_r, tau_l, tau_r_cmd,
                       tau_l_cmd, saturated)
        if record:
            row = log[k]
            row[LOG_X], row[LOG_Y], row[LOG_THETA], row[LOG_V], row[LOG_OMEGA] = (
                x, y, theta, v, omega)
            row[LOG_EX], row[LOG_EY], row[LOG_ETHETA] = e_x, e_y, e_theta
            row[LOG_VC], row[LOG_OMEGAC] = v_c, omega_c
            row[LOG_TAU_R], row[LOG_TAU_L] = tau_r, tau_l
            row[LOG_TAU_R_CMD], row[LOG_TAU_L_CMD] = tau_r_cmd, tau_l_cmd
            row[LOG_D1], row[LOG_D2], row[LOG_V_LYAP], row[LOG_E_POS] = d1, d2, lyap, e_pos
            row[LOG_VOLT_R], row[LOG_VOLT_L] = volt_r, volt_l
            row[LOG_SAT_R], row[LOG_SAT_L] = sat_r, sat_l
            row[LOG_X_EST], row[LOG_Y_EST], row[LOG_THETA_EST] = xm, ym, thm
        return True, tau_r, tau_l, d1, d2, v_cmd, omega_cmd, e_pos

    return period


class CompiledPlantEpisode:
    """A compiled plant (dynamic or kinematic) stepped from Python: simulate_one's plant step,
    wheel odometry and divergence checks, behind the PlantEpisode interface of episode.py."""

    def __init__(self, plant_kind, pp, dt_s, integrator, initial_state, command: _Command):
        x, y, theta, v, omega = map(float, initial_state)
        self._s = [x, y, theta, v, omega, 0.0, 0.0]
        self._kind, self._pp, self._dt_s, self._integrator = plant_kind, pp, dt_s, integrator
        self._inv_r, self._l = 1.0 / pp[P_WHEEL_RADIUS], pp[P_HALF_TRACK]
        self._command = command
        self._input = (0.0, 0.0, 0.0, 0.0)

    @property
    def state(self):
        x, y, theta, v, omega, wr, wl = self._s
        return (x, y, theta, v, omega, wr, wl, (v + self._l * omega) * self._inv_r,
                (v - self._l * omega) * self._inv_r)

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
        turn = self._l * (theta_new - theta)
        self._s = [x, y, theta_new, v, omega, wr + (travel + turn) * self._inv_r,
                   wl + (travel - turn) * self._inv_r]
        return int(divergence_cause(x, y, theta_new, v, omega))


@contextmanager
def _compiled_episode(plant_kind, pp, dt_s, integrator, initial_state, command):
    yield CompiledPlantEpisode(plant_kind, pp, dt_s, integrator, initial_state, command)


def run_c_episodes(impl, plants, ref, ctrl_kind, params, rng, s_init, settings,
                   outcome) -> None:
    """episode.run_episodes with the C controller (impl "c-double" or "c-float") on any plant;
    the arguments as there."""
    p, st, out = params, settings, outcome
    for i, plant in enumerate(plants):
        fields = packed_fields(int(ctrl_kind), p.cp[i], st.dt_s, p.pp[i][P_MAX_WHEEL_TORQUE])
        controller = CController(fields, IMPLS[impl])
        command = _Command()
        if is_stepped(plant):
            episode_of = plant.start_episode(st.dt_s, s_init[i])
        else:
            episode_of = _compiled_episode(plant.kind, p.pp[i], st.dt_s, st.integrator,
                                           s_init[i], command)
        with episode_of as episode:
            out.n_valid[i], out.cause[i], out.diverged_at_s[i] = run_episode(
                episode, ref, ctrl_kind, p.pp[i], p.cp[i], p.dp[i], p.sp[i], p.ap[i], rng[i],
                st.slip_steps, st.slip_dx_m, st.slip_dy_m, st.dt_s, st.n_steps, st.steady_step,
                st.recovery_threshold_m, st.record, out.log[i] if st.record else out.log[0],
                out.acc[i], out.recovery_s[i], period=c_period(controller, command))
