"""`syntrack bound` on a short scenario: the optimum is below every torque controller on the
same realisation, its torques replayed through the simulator's plant give the solver's cost,
what it writes, and the mistakes it refuses (exit 2) or the solves it fails (exit 1)."""

import json

import numpy as np
import pandas as pd
import pytest

from syntrack.cli import main
from syntrack.results import SIGNALS

# 8 s, the steady window from 2 s, a slip at 4 s, the paper's noise, 10 N m per wheel
SHORT = ["paper-eight", "--set", "duration_s=8", "--set", "metrics.steady_from_s=2",
         "--set", "robot.max_wheel_torque_Nm=10"]
WHEEL_SPEED_LIMIT = ["--set", "actuator.max_wheel_speed_rad_s=25"]


@pytest.fixture(scope="module")
def short_bound(tmp_path_factory):
    """The command's output folder on SHORT, with a wheel-speed limit, the recovery table and
    the slip-blind optimum."""
    out = tmp_path_factory.mktemp("bound") / "out"
    assert main(["bound", *SHORT, *WHEEL_SPEED_LIMIT, "--recovery", "--recovery-horizon", "2",
                 "--slip-blind", "--quiet", "--out", str(out)]) == 0
    return out


def test_the_optimum_is_below_every_torque_controller(short_bound, casadi):
    report = json.loads((short_bound / "bound.json").read_text())
    kinds = {c["kind"] for c in report["controllers"]}
    assert {"cascade-synergetic", "cascade-pi", "cascade-computed-torque"} <= kinds
    assert "kinematic-ideal" not in kinds  # no torques, another plant: the limits do not bind it
    assert report["check_bound_below_every_controller"]
    for c in report["controllers"]:
        assert report["steady_rmse_m"] < c["steady_rmse_m"], c
    assert report["solver"]["success"] and report["solver"]["tolerance"] == 1e-9
    assert report["warm_start"] == min(report["controllers"],
                                       key=lambda c: c["steady_rmse_m"])["label"]


def test_the_replay_reproduces_the_solvers_cost_and_keeps_the_limits(short_bound, casadi):
    report = json.loads((short_bound / "bound.json").read_text())
    cost = report["cost"]
    assert cost["replay_consistent"] and cost["replay_relative_difference"] <= 1e-6
    series = pd.read_csv(short_bound / "trajectory.csv")
    assert list(series.columns) == [s for s in SIGNALS if s in series.columns]
    assert len(series) == 8 / 0.005 + 1
    steady = series["t_s"] >= 2.0 - 1e-12
    error = np.hypot(series["x_ref_m"] - series["x_m"], series["y_ref_m"] - series["y_m"])
    np.testing.assert_allclose(error, series["position_error_m"], rtol=1e-12, atol=1e-15)
    assert np.sqrt(np.mean(error[steady] ** 2)) == pytest.approx(report["steady_rmse_m"],
                                                                 rel=1e-12)
    assert np.sum(error[steady] ** 2) == pytest.approx(cost["solver_tracking_sum_m2"], rel=1e-6)
    torques = series[["tau_right_Nm", "tau_left_Nm"]].to_numpy()
    assert np.abs(torques).max() <= 10.0
    assert 24.0 < report["max_abs_wheel_speed_rad_s"] <= 25.0 + 1e-9  # the limit binds


def test_the_realisation_is_the_scenarios_own(short_bound, casadi):
    """The noise in trajectory.csv is what `syntrack run` logs for the same scenario."""
    from syntrack import scenario as sc

    scenario, label = sc.load("paper-eight", [*SHORT[2::2], *WHEEL_SPEED_LIMIT[1::2]])
    run = sc.Setup.of(scenario, label).simulate()
    series = pd.read_csv(short_bound / "trajectory.csv")
    np.testing.assert_array_equal(series["d1_N"].to_numpy()[:-1], run.d1_N[:-1])
    np.testing.assert_array_equal(series["d2_Nm"].to_numpy()[:-1], run.d2_Nm[:-1])


def test_the_slip_blind_optimum_lies_between_the_optimum_and_the_controllers(short_bound,
                                                                             casadi):
    """Without foresight of the slip (at 4 s) it does worse than the clairvoyant optimum, and
    here still better than every controller; its replay gives its segments' cost."""
    report = json.loads((short_bound / "bound.json").read_text())
    blind = report["slip_blind"]
    assert [(s["first_sample"], s["last_sample"]) for s in blind["segments"]] == [(0, 800),
                                                                                   (800, 1600)]
    assert all(s["success"] for s in blind["segments"])
    assert blind["replay_relative_difference"] <= 1e-6
    assert report["steady_rmse_m"] < blind["steady_rmse_m"]
    assert blind["steady"]["max_position_error_m"] >= 0.5 * 2**0.5 - 1e-3  # the whole jump
    for c in report["controllers"]:
        assert blind["steady_rmse_m"] < c["steady_rmse_m"], c


def test_the_recovery_optima_are_below_every_controllers_recovery(short_bound, casadi):
    table = json.loads((short_bound / "recovery.json").read_text())
    assert table["jump_m"] == pytest.approx(0.5 * 2**0.5) and table["horizon_s"] == 2.0
    best, fastest = table["minimum_ise"], table["minimum_time_s"]
    assert best["success"] and 0 < fastest <= best["recovery_s"]
    assert len(table["controllers"]) >= 7
    for c in table["controllers"]:
        assert best["ise_m2_s"] < c["ise_m2_s"] and c["ise_ratio"] > 1, c
        assert c["recovery_s"] is None or fastest < c["recovery_s"], c
    assert "| minimum time |" in (short_bound / "recovery.md").read_text()


@pytest.mark.parametrize("argv,says", [
    (["--tol", "-1"], "--tol"),
    (["--max-iter", "0"], "--max-iter"),
    (["--regularisation", "nan"], "--regularisation"),
    (["--set", "integrator=euler"], "rk4"),
    (["--set", "actuator.motor=true"], "motor"),
    (["--set", "robot.viscous_Nm_s_rad=0.01"], "wheel friction"),
    (["--set", "robot.coulomb_Nm=0.1"], "wheel friction"),
    (["--recovery-horizon", "2"], "--recovery"),
    (["--recovery", "--set", "actuator.max_wheel_speed_rad_s=5"], "rad/s at the wheels"),
])
def test_bad_options_exit_2_in_one_line(argv, says, tmp_path, capsys, casadi):
    out = tmp_path / "out"
    assert main(["bound", *SHORT, *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and says in err and "Traceback" not in err, err
    assert not out.exists()


def test_a_solve_that_does_not_converge_fails_and_writes_nothing(tmp_path, capsys, casadi):
    out = tmp_path / "out"
    assert main(["bound", *SHORT, "--max-iter", "2", "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "IPOPT did not converge" in err and "nothing was written" in err, err
    assert list(tmp_path.iterdir()) == []


def test_an_existing_out_is_refused_before_any_work_and_force_replaces_it(casadi, tmp_path,
                                                                         capsys, monkeypatch):
    def must_not_run(*args, **kwargs):
        raise AssertionError("the bound ran although --out was refused")

    out = tmp_path / "out"
    out.mkdir()
    (out / "bound.json").write_text("an earlier bound")
    with monkeypatch.context() as patched:
        patched.setattr("syntrack.optimal.scenario_bound.bound", must_not_run)
        assert main(["bound", *SHORT, "--out", str(out)]) == 2
        # --force replaces only a folder syntrack wrote (its manifest.json lists it)
        assert main(["bound", *SHORT, "--quiet", "--force", "--out", str(out)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert "--force replaces it" in err[0] and "not a syntrack output folder" in err[1], err
    assert sorted(p.name for p in out.iterdir()) == ["bound.json"]
    assert (out / "bound.json").read_text() == "an earlier bound"
    replaced = tmp_path / "replaced"
    assert main(["bound", *SHORT, "--quiet", "--out", str(replaced)]) == 0
    assert main(["bound", *SHORT, "--quiet", "--force", "--out", str(replaced)]) == 0
    assert sorted(p.name for p in replaced.iterdir()) == [
        "bound.json", "manifest.json", "scenario.toml", "trajectory.csv"]
