"""The control period's stages (closed_loop.py): composed from Python, as deploy/sil.py
composes them around the C controller, they are the compiled period bit for bit; the
controller's own torque limit is applied only where no delay or actuator stage acts; and the
log row (results.write_log_row) puts each stage's value in the column of its name."""

from __future__ import annotations

import math

import numpy as np
import pytest

from syntrack.actuators import Actuator, DCMotor
from syntrack.closed_loop import (
    ActuationRows,
    Applied,
    Command,
    LoopParams,
    LoopSettings,
    SensingRows,
    after_control,
    before_control,
    controlled,
    period_memory,
    step_clock,
)
from syntrack.controllers import CascadeSynergetic
from syntrack.disturbances import TorqueNoise
from syntrack.episode import compiled_period
from syntrack.metrics import N_ACC
from syntrack.pcg64 import N_STREAMS
from syntrack.results import LOG_SIGNALS, N_LOG, write_log_row
from syntrack.robot import P_MAX_WHEEL_TORQUE, RobotParams
from syntrack.sensors import Sensors
from syntrack.trajectories import FigureEight, reference_window

DT_S = 0.005
N_STEPS = 400


def _robot(sensors: Sensors, actuator: Actuator, limit_Nm: float = 10.0) -> LoopParams:
    robot = RobotParams(max_wheel_torque_Nm=limit_Nm)
    return LoopParams(pp=robot.pack(), cp=CascadeSynergetic().pack(),
                      dp=TorqueNoise().pack(),
                      sp=sensors.pack(DT_S, robot.wheel_radius_m, robot.half_track_m),
                      ap=actuator.pack())


def _settings() -> LoopSettings:
    return LoopSettings(slip_steps=np.zeros(0, dtype=np.int64), slip_dx_m=0.0, slip_dy_m=0.0,
                        dt_s=DT_S, n_steps=np.int64(N_STEPS), integrator=np.int64(0),
                        steady_step=np.int64(N_STEPS // 2), recovery_threshold_m=0.05,
                        record=True)


def _rng() -> np.ndarray:
    rng = np.zeros((N_STREAMS, 4), dtype=np.uint64)
    rng[:, 1] = np.arange(1, N_STREAMS + 1, dtype=np.uint64) * np.uint64(0x9E3779B97F4A7C15)
    rng[:, 3] = np.uint64(1)  # an odd increment
    return rng


def _truths(ref: np.ndarray):
    """A true state a step near the reference, with wheel angles and speeds: the stages do not
    need a plant to be compared."""
    for k, (x_r, y_r, theta_r, v_r, omega_r, _, _) in enumerate(ref):
        wobble = 0.05 * math.sin(0.03 * k)
        yield (x_r + wobble, y_r - wobble, theta_r + 0.5 * wobble, v_r, omega_r, 0.01 * k,
               0.012 * k, 10.0 * v_r + omega_r, 10.0 * v_r - omega_r)


def _python_period(ref, ctrl_kind, params, rng, settings, acc, log):
    """deploy/sil.py's composition of the stages, with the compiled controller in the C
    library's place."""
    memory = period_memory(rng, params.sp)
    sensing = SensingRows(params.sp, memory.es)
    actuation = ActuationRows(params.sp, params.ap, memory.delay_buffer)
    clock, flat_log = step_clock(settings), log.reshape(-1)

    def period(k, truth):
        noise, seen = before_control(k, clock, params.dp, rng, truth, sensing)
        ok, command = controlled(ctrl_kind, params.cp, memory.cs, DT_S, ref, k, seen)
        if not ok:
            return False, 0.0, 0.0, noise[0], noise[1], 0.0, 0.0, 0.0
        tau_r, tau_l, v_cmd, omega_cmd, e_pos = after_control(
            k, clock, params.pp[P_MAX_WHEEL_TORQUE], actuation, truth, tuple(ref[k, :3]), noise,
            seen, command, None, acc, flat_log)
        return True, tau_r, tau_l, noise[0], noise[1], v_cmd, omega_cmd, e_pos

    return period


@pytest.mark.parametrize("sensors, actuator", [
    (Sensors(), Actuator()),
    (Sensors(source="estimate", encoder_ticks_per_rev=2048, encoder_noise_ticks=0.5,
             pose_period_s=0.1, pose_noise_m=0.01, delay_steps=2), Actuator()),
    (Sensors(delay_steps=3), Actuator(motor=DCMotor(), max_wheel_speed_rad_s=40.0)),
])
def test_the_stages_composed_from_python_are_the_compiled_period(sensors, actuator):
    ref = np.array(reference_window(FigureEight(amplitude_m=10.0), DT_S, 0, N_STEPS))
    params, settings = _robot(sensors, actuator), _settings()
    kind = CascadeSynergetic().kind
    runs = []
    for make in (compiled_period, _python_period):
        rng, acc, log = _rng(), np.zeros((2, N_ACC)), np.zeros((N_STEPS + 1, N_LOG))
        period = make(ref, kind, params, rng, settings, acc, log)
        outputs = [period(k, truth) for k, truth in enumerate(_truths(ref))]
        runs.append((outputs, acc, log, rng))
    (out_a, acc_a, log_a, rng_a), (out_b, acc_b, log_b, rng_b) = runs
    assert all(o[0] for o in out_a) and out_a == out_b
    np.testing.assert_array_equal(acc_a, acc_b)
    np.testing.assert_array_equal(log_a, log_b)
    np.testing.assert_array_equal(rng_a, rng_b)
    assert acc_a[1, 0] == N_STEPS - N_STEPS // 2 + 1  # the steady window's samples
    assert np.any(log_a[:, LOG_SIGNALS.index("d1_N")] != 0.0)  # the noise was drawn


def _after(sensors: Sensors, actuator: Actuator, limited):
    """after_control on one commanded step of 30 N m a wheel (limit 10 N m)."""
    params, settings = _robot(sensors, actuator), _settings()
    memory = period_memory(_rng(), params.sp)
    actuation = ActuationRows(params.sp, params.ap, memory.delay_buffer)
    command = Command(0.1, 0.0, 0.0, 1.0, 0.0, 0.5, 30.0, -30.0)
    truth = (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 5.0, -5.0)  # wheel speeds with the torques
    return after_control(5, step_clock(settings), params.pp[P_MAX_WHEEL_TORQUE], actuation,
                         truth, (0.1, 0.0, 0.0), (0.0, 0.0), truth[:5], command, limited,
                         np.zeros((2, N_ACC)), np.zeros((N_STEPS + 1) * N_LOG))


def test_the_controllers_own_limit_acts_only_without_delay_and_actuators():
    own = (7.0, -7.0, 1, 1)  # what a controller that limits itself applied
    assert _after(Sensors(), Actuator(), own)[:2] == (7.0, -7.0)
    assert _after(Sensors(), Actuator(), None)[:2] == (10.0, -10.0)  # the torque limit
    # delayed: the command of 5 steps ago (none yet) is what acts, not the controller's own
    assert _after(Sensors(delay_steps=5), Actuator(), own)[:2] == (0.0, 0.0)
    assert _after(Sensors(), Actuator(max_wheel_speed_rad_s=4.0), own)[:2] == (0.0, 0.0)


def test_the_log_row_puts_each_value_in_the_column_of_its_name():
    command = Command(*(10.0 + i for i in range(len(Command._fields))))
    applied = Applied(*(20.0 + i for i in range(len(Applied._fields))))
    truth, seen = (1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0), (31.0, 32.0, 33.0)
    noise, e_pos = (41.0, 42.0), 50.0
    stride, at = 3, 2  # a column of a work array, as the SIMD lanes keep theirs
    out = np.full(at + N_LOG * stride, -1.0)
    write_log_row(out, at, stride, truth, seen, command, applied, noise, e_pos, truth[5:])
    row = dict(zip(LOG_SIGNALS, out[at::stride], strict=True))
    expected = {**command._asdict(), **applied._asdict(), "x_m": 1.0, "y_m": 2.0,
                "theta_rad": 3.0, "v_m_s": 4.0, "omega_rad_s": 5.0, "x_est_m": 31.0,
                "y_est_m": 32.0, "theta_est_rad": 33.0, "d1_N": 41.0, "d2_Nm": 42.0,
                "position_error_m": 50.0, "phi_right_rad": 6.0, "phi_left_rad": 7.0,
                "omega_wheel_right_rad_s": 8.0, "omega_wheel_left_rad_s": 9.0}
    assert row == expected
    assert np.all(np.delete(out, np.s_[at::stride]) == -1.0)  # nothing else written
