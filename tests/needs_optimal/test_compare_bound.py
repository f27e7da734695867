"""`compare --bound DIR` on a short scenario: each controller's run is the bound's realisation
(its steady RMSE is the one bound.json holds), the "× bound" column in comparison.csv,
comparison.md and ratio_to_bound.json, and a bound made for another scenario or seed refused
in one line, exit 2, before anything runs."""

import json
import math

import pandas as pd
import pytest

from syntrack.cli import main

# 8 s, the steady window from 2 s, a slip at 4 s, the paper's noise, 10 N m per wheel
SHORT = ["paper-eight", "--set", "duration_s=8", "--set", "metrics.steady_from_s=2",
         "--set", "robot.max_wheel_torque_Nm=10"]


@pytest.fixture(scope="module")
def bound_and_comparison(tmp_path_factory):
    """A bound of SHORT and compare --bound of it: (bound.json, the compare folder)."""
    root = tmp_path_factory.mktemp("compare-bound")
    assert main(["bound", *SHORT, "--quiet", "--out", str(root / "bound")]) == 0
    assert main(["compare", *SHORT, "--bound", str(root / "bound"), "--no-plots", "--quiet",
                 "--out", str(root / "compare")]) == 0
    return json.loads((root / "bound" / "bound.json").read_text()), root / "compare"


def test_each_ratio_is_the_runs_steady_rmse_over_the_bounds(bound_and_comparison, casadi):
    bound, folder = bound_and_comparison
    table = pd.read_csv(folder / "comparison.csv").set_index("controller")
    by_label = {c["label"]: c for c in bound["controllers"]}
    assert set(by_label) < set(table.index)
    for name, row in table.iterrows():
        if name == "kinematic-ideal":  # on the kinematic plant: no torque limit to bound
            assert math.isnan(row["ratio_to_bound"])
            continue
        rmse = row["steady.rmse_position_m.mean"]
        assert row["ratio_to_bound"] == rmse / bound["steady_rmse_m"] and rmse > bound[
            "steady_rmse_m"]
        if name in by_label:  # the same realisation as the bound's own runs, to the bit
            assert rmse == by_label[name]["steady_rmse_m"]
            assert row["ratio_to_bound"] == pytest.approx(by_label[name]["ratio_to_bound"],
                                                          rel=1e-15)


def test_the_table_and_the_json_carry_it(bound_and_comparison, casadi):
    bound, folder = bound_and_comparison
    lines = (folder / "comparison.md").read_text().splitlines()
    header = next(line for line in lines if line.startswith("| controller"))
    assert header.endswith("| × bound |")
    pi = next(line for line in lines if line.startswith("| cascade-pi |"))
    table = pd.read_csv(folder / "comparison.csv").set_index("controller")
    assert pi.endswith(f"| {table.loc['cascade-pi', 'ratio_to_bound']:.3g} |")
    ratios = json.loads((folder / "ratio_to_bound.json").read_text())
    assert ratios["bound_steady_rmse_m"] == bound["steady_rmse_m"] and ratios["seed"] == 0
    rows = {r["controller"]: r for r in ratios["controllers"]}
    assert rows["kinematic-ideal"]["ratio_to_bound"] is None
    assert rows["cascade-pi"]["ratio_to_bound"] == table.loc["cascade-pi", "ratio_to_bound"]


@pytest.mark.parametrize("argv,says", [
    (["--seed", "3"], "seed = 0 there, 3 here"),
    (["--max-wheel-torque", "12"], "robot.max_wheel_torque_Nm = 10.0 there, 12.0 here"),
    (["--set", "duration_s=9"], "duration_s"),
    (["--runs", "2"], "one run per controller"),
    (["--tune"], "--bound is not used"),
])
def test_a_bound_of_another_scenario_or_runs_is_refused(bound_and_comparison, argv, says,
                                                        tmp_path, capsys, casadi):
    _, folder = bound_and_comparison
    out = tmp_path / "out"
    argv = ["compare", *SHORT, *argv, "--bound", str(folder.parent / "bound"), "--no-plots",
            "--out", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and says in err, err
    assert not out.exists()


def test_its_own_controllers_gains_may_differ(bound_and_comparison, tmp_path, casadi):
    """[controller] changes only the bound's warm start, not its problem: not compared."""
    _, folder = bound_and_comparison
    assert main(["compare", *SHORT, "--set", "controller.k_x=3", "--controllers",
                 "cascade-pi", "--bound", str(folder.parent / "bound"), "--no-plots",
                 "--quiet", "--out", str(tmp_path / "out")]) == 0
