"""Software in the loop: the C library as the simulator's controller (controller_impl).

Double build: the paper's scenarios give the numba run's metrics (asserted within 1e-9
relative, as promised; measured: the same bits, time series included), also with the stages
the C side mirrors (delay, odometry, DC motor, kinematic plant). Float build: the steady
RMSE within FLOAT_RMSE_REL of the double run's."""

import functools

import numpy as np
import pytest

from syntrack import scenario as sc
from syntrack.results import LOG_SAT_R
from syntrack.scenario import Setup

FLOAT_RMSE_REL = 1e-5  # measured: 4e-8 (paper-square), 2e-9 (paper-eight)
# at the torque limit the anti-windup switch amplifies single precision's rounding:
FLOAT_RMSE_REL_LIMITED = 1e-4  # measured at 10 N m: 5e-6 (integral), 2e-7 (bounded)
INTEGRAL_KINDS = ("cascade-synergetic-integral", "cascade-synergetic-bounded")


@functools.cache  # a run is used by several tests (its arrays are only read)
def _batch(name, impl, *overrides):
    """The C library calls libm: the numba run it equals is the one with libm (the reference)."""
    s, label = sc.load(name, [f"controller_impl={impl}", "transcendentals=libm", *overrides])
    return Setup.of(s, label).simulate_batch(record=True)


def _metrics(batch):
    return batch.metrics_frame().iloc[0]


@pytest.mark.parametrize("name", ["paper-eight", "paper-square"])
def test_c_double_in_the_loop_is_the_numba_run(name):
    numba, c = _batch(name, "numba"), _batch(name, "c-double")
    a, b = _metrics(numba), _metrics(c)
    numbers = [key for key in a.index if isinstance(a[key], (float, int, np.number))]
    assert "steady.rmse_position_m" in numbers and len(numbers) > 10
    for key in a.index:
        if key in numbers:
            assert b[key] == pytest.approx(a[key], rel=1e-9, abs=1e-12, nan_ok=True), key
        else:
            assert b[key] == a[key], key
    np.testing.assert_array_equal(c.log, numba.log)  # in fact bit for bit
    np.testing.assert_array_equal(c.recovery_s, numba.recovery_s)


def test_c_float_in_the_loop_costs_little():
    for name in ("paper-eight", "paper-square"):
        double = _metrics(_batch(name, "c-double"))["steady.rmse_position_m"]
        single = _metrics(_batch(name, "c-float"))["steady.rmse_position_m"]
        assert single != double  # it did run in single precision
        assert abs(single / double - 1) < FLOAT_RMSE_REL, name


@pytest.mark.parametrize("overrides", [
    ["sensor.delay_steps=3", "robot.max_wheel_torque_Nm=10"],
    ["sensor.source=estimate", "sensor.encoder_ticks_per_rev=2048",
     "sensor.encoder_noise_ticks=0.5", "sensor.pose_period_s=0.1", "sensor.pose_noise_m=0.01",
     "controller.kind=cascade-pi"],
    ["actuator.motor=true", "controller.kind=cascade-smc", "shaping.enabled=true"],
    ["plant=kinematic", "controller.kind=kinematic", "disturbance.torque_noise.enabled=false",
     "sensor.delay_steps=1"],
    # wheel friction in the plant and its feedforward in the model (inverse dynamics, PI's)
    ["robot.viscous_Nm_s_rad=0.1", "robot.coulomb_Nm=1", "robot.max_wheel_torque_Nm=10"],
    ["robot.viscous_Nm_s_rad=0.1", "robot.coulomb_Nm=1", "controller.kind=cascade-pi"],
])
def test_c_double_mirrors_every_stage_of_the_period(overrides):
    short = ["duration_s=6", "metrics.steady_from_s=2", *overrides]
    numba, c = _batch("paper-eight", "numba", *short), _batch("paper-eight", "c-double", *short)
    np.testing.assert_array_equal(c.log, numba.log)
    np.testing.assert_array_equal(c.acc, numba.acc)


def test_a_diverging_run_stops_the_same_way():
    # T_v = dt / 5: the discrete inner loop is unstable; the C run stops at the same step
    bad = ["duration_s=6", "metrics.steady_from_s=2", "controller.T_v_s=0.001"]
    numba, c = _batch("paper-eight", "numba", *bad), _batch("paper-eight", "c-double", *bad)
    assert numba.cause[0] != 0 and numba.n_valid[0] < 100
    assert (c.n_valid[0], c.cause[0], c.diverged_at_s[0]) == (
        numba.n_valid[0], numba.cause[0], numba.diverged_at_s[0])


@pytest.mark.parametrize("kind", INTEGRAL_KINDS)
def test_the_integral_kinds_in_the_loop_are_the_numba_run(kind):
    """paper-eight as it is (noise, no limit: the bounded kind is then the integral law) and at
    10 N m: C double gives the numba run bit for bit, C float its steady RMSE within
    FLOAT_RMSE_REL (FLOAT_RMSE_REL_LIMITED at the limit)."""
    for extra in ([], ["robot.max_wheel_torque_Nm=10"]):
        overrides = (f"controller.kind={kind}", *extra)
        numba = _batch("paper-eight", "numba", *overrides)
        double = _batch("paper-eight", "c-double", *overrides)
        np.testing.assert_array_equal(double.log, numba.log)
        np.testing.assert_array_equal(double.acc, numba.acc)
        np.testing.assert_array_equal(double.recovery_s, numba.recovery_s)
        a = _metrics(double)["steady.rmse_position_m"]
        b = _metrics(_batch("paper-eight", "c-float", *overrides))["steady.rmse_position_m"]
        bound = FLOAT_RMSE_REL_LIMITED if extra else FLOAT_RMSE_REL
        assert b != a and abs(b / a - 1) < bound, overrides


@pytest.mark.parametrize("options", [["controller.anti_windup=false"],
                                     ["controller.attractor=rational"]])
def test_the_bounded_kinds_options_in_the_loop(options):
    short = ["duration_s=20", "metrics.steady_from_s=10", "robot.max_wheel_torque_Nm=10",
             "controller.kind=cascade-synergetic-bounded", *options]
    numba, c = _batch("paper-eight", "numba", *short), _batch("paper-eight", "c-double", *short)
    assert np.any(numba.log[:, LOG_SAT_R] != 0)  # the limit is reached
    np.testing.assert_array_equal(c.log, numba.log)
    np.testing.assert_array_equal(c.acc, numba.acc)
