"""cascade-nmpc (syntrack.nmpc): its model is the simulator's eq. (9), its limits hold as
constraints on a short paper-eight at 10 N m, it runs in compare with its solve times, and bad
options or a missing optimal extra get one line and exit 2."""

import json
import math
import sys

import numpy as np
import pytest

from syntrack import scenario as sc
from syntrack.cli import main
from syntrack.models import INTEGRATOR_RK4, body_torques, step_dynamic
from syntrack.nmpc import EXTRA_MISSING
from syntrack.nmpc.loop import simulate_setup
from syntrack.results import (
    LOG_OMEGA,
    LOG_SAT_L,
    LOG_SAT_R,
    LOG_TAU_L,
    LOG_TAU_L_CMD,
    LOG_TAU_R,
    LOG_TAU_R_CMD,
    LOG_V,
)

LIMIT_NM = 10.0
SHORT = ["--set", "duration_s=2", "--set", "metrics.steady_from_s=1", "--no-plots", "--quiet"]


def _setup(*sets):
    s, label = sc.load("paper-eight", ["controller.kind=cascade-nmpc",
                                       f"robot.max_wheel_torque_Nm={LIMIT_NM}", *sets])
    return sc.Setup.of(s, label)


def test_the_model_is_the_simulators_rk4_step_of_eq_9(casadi):
    """The problem's model (one step a shooting interval, no noise) is the simulator's step of
    the controller's model, to the last bit."""
    from syntrack.casadi_plant import rk4_period
    from syntrack.nmpc.period import horizon_solver
    from syntrack.nmpc.solver import NO_NOISE

    setup = _setup("controller.horizon_s=0.5", "controller.nodes=10")
    model = setup.controller.model.pack()
    assert horizon_solver(setup.controller.pack(), 0.005, math.inf).interval_s == 0.05
    step = rk4_period(casadi, model, 0.05)
    for x, u in [((0.1, -0.2, 0.3, 0.8, 0.4), (3.0, -2.0)), ((0, 0, -2.0, -0.5, 1.5), (-9, 9))]:
        mine = np.asarray(step(x, u, NO_NOISE)).ravel()
        tau_v, tau_omega = body_torques(*u)
        theirs = step_dynamic(model, *x, tau_v, tau_omega, 0.0, 0.0, 0.05, INTEGRATOR_RK4)
        np.testing.assert_array_equal(mine, theirs)


def test_a_model_with_wheel_friction_is_refused_in_one_line(capsys):
    """The CasADi model has no friction: a friction robot (its model believes in it too) is
    refused, naming the fields to set."""
    friction = ["--set", "controller.kind=cascade-nmpc", "--set", "robot.coulomb_Nm=0.2"]
    assert main(["run", "paper-eight", *friction, *SHORT]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "wheel friction" in err and "controller.model" in err, err


def test_torque_and_wheel_speed_limits_hold_as_constraints_on_paper_eight(casadi):
    """10 s of paper-eight (the paper's noise and slips, seed 0) at 10 N m, with a wheel-speed
    limit that binds: no commanded or applied torque sample beyond the limit, never clipped
    by the actuators, and every wheel speed within its limit (1 % for the noise between
    nodes, which the plan does not see)."""
    max_speed = 25.0  # rad/s: the eight's reference needs up to ~27 at this track
    setup = _setup("duration_s=10", "metrics.steady_from_s=5",
                   f"actuator.max_wheel_speed_rad_s={max_speed}")
    batch, times = simulate_setup(setup, record=True, seed=0)
    run_log = batch.log[0]
    assert not batch.run(0).metrics.diverged
    for column in (LOG_TAU_R_CMD, LOG_TAU_L_CMD, LOG_TAU_R, LOG_TAU_L):
        assert np.max(np.abs(run_log[:, column])) <= LIMIT_NM
    assert np.max(np.abs(run_log[:, LOG_TAU_R_CMD])) > 0.9 * LIMIT_NM  # the limit is reached
    assert not run_log[:, [LOG_SAT_R, LOG_SAT_L]].any()  # nothing was clipped
    model = setup.controller.model
    v, omega = run_log[:, LOG_V], run_log[:, LOG_OMEGA]
    speeds = np.abs(np.r_[v + model.half_track_m * omega, v - model.half_track_m * omega])
    speeds /= model.wheel_radius_m
    assert speeds.max() <= 1.01 * max_speed
    assert speeds.max() > 0.95 * max_speed  # the speed limit binds
    summary = times.summary()
    assert summary["solves"] == batch.log.shape[1] and summary["failed_solves"] == 0


def test_hold_periods_solves_every_kth_period_and_holds_the_torque(casadi):
    setup = _setup("duration_s=0.5", "metrics.steady_from_s=0.1", "controller.hold_periods=4")
    batch, times = simulate_setup(setup, record=True, seed=0)
    run_log = batch.log[0]
    assert times.summary()["solves"] == math.ceil(run_log.shape[0] / 4)
    torque = run_log[:, LOG_TAU_R_CMD]
    for k in range(0, run_log.shape[0] - 4, 4):
        assert np.all(torque[k:k + 4] == torque[k])


def test_compare_runs_it_beside_the_others_with_its_solve_times(casadi, tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["compare", "paper-eight", "--controllers", "cascade-synergetic,cascade-nmpc",
                 "--max-wheel-torque", "10", "--gain", "cascade-nmpc.nodes=10", "--out",
                 str(out), *SHORT]) == 0
    compute = json.loads((out / "compute.json").read_text())
    assert list(compute) == ["cascade-nmpc"]
    assert compute["cascade-nmpc"]["solves"] == 401
    assert 0 < compute["cascade-nmpc"]["solve_time_ms.p50"] <= compute[
        "cascade-nmpc"]["solve_time_ms.p99"]
    assert "not in the C library or the fast loop" in compute["cascade-nmpc"]["runs_in"]
    table = (out / "comparison.csv").read_text().splitlines()
    assert "solve_time_ms.p50" in table[0] and len(table) == 3
    assert "median solve [ms]" in (out / "comparison.md").read_text()
    scenario = (out / "scenario.toml").read_text()
    assert "cascade-nmpc" not in scenario  # the scenario given, not a controller's


def test_run_routes_it_to_the_python_controller_and_repeats_compare(casadi, tmp_path):
    """`syntrack run` (simulate_batch's route "python-controller") gives the run compare's
    path (simulate_setup) gives, bit for bit."""
    from syntrack.batch_routes import ROUTES

    assert ROUTES[0].name == "python-controller"
    setup = _setup("duration_s=1", "metrics.steady_from_s=0.5", "controller.nodes=8")
    routed = setup.simulate_batch(record=True)
    direct, _ = simulate_setup(setup, record=True, seed=setup.scenario.seed)
    np.testing.assert_array_equal(routed.log, direct.log)
    assert routed.metric_rows() == direct.metric_rows()
    assert not routed.run(0).metrics.diverged


@pytest.mark.parametrize("bad", ["horizon_s=0", "horizon_s=-1", "nodes=1", "nodes=2.5",
                                 "hold_periods=0", "heading_weight_m2=0"])
def test_bad_options_get_one_line_and_exit_2(bad, capsys):
    argv = ["compare", "paper-eight", "--controllers", "cascade-nmpc", "--gain",
            f"cascade-nmpc.{bad}", *SHORT]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and bad.split("=")[0] in err
    argv = ["run", "paper-eight", "--set", "controller.kind=cascade-nmpc", "--set",
            f"controller.{bad}", *SHORT]
    assert main(argv) == 2


@pytest.mark.parametrize("argv", [
    ["--gain", "cascade-nmpc.horizon_s"], ["--gain", "cascade-pi.kp_v=1"], ["--tune"]])
def test_bad_compare_uses_get_one_line_and_exit_2(argv, capsys):
    assert main(["compare", "paper-eight", "--controllers", "cascade-nmpc", *argv,
                 *SHORT]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1, err


def test_without_the_optimal_extra_choosing_it_is_one_line_and_exit_2(monkeypatch, capsys,
                                                                      tmp_path):
    monkeypatch.setitem(sys.modules, "casadi", None)  # import casadi raises ImportError
    assert main(["compare", "paper-eight", "--controllers", "cascade-nmpc", "--out",
                 str(tmp_path / "c"), *SHORT]) == 2
    assert capsys.readouterr().err == f"error: {EXTRA_MISSING}\n"
