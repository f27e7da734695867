"""compare_bound without CasADi: a folder that is no bound's is refused in one line, and the
first difference between two resolved scenarios is named."""

import json

import pytest

from syntrack import scenario as sc
from syntrack.cli import main
from syntrack.compare_bound import first_difference, read_yardstick
from syntrack.errors import UserError


def test_the_first_difference_is_named_by_its_dotted_key():
    ours = {"a": 1, "b": {"c": 2.0, "d": [1, 2]}, "seed": 0}
    assert first_difference(ours, ours) is None
    assert first_difference(ours, {**ours, "b": {"c": 2.5, "d": [1, 2]}}) == ("b.c", 2.0, 2.5)
    assert first_difference(ours, {"a": 1, "b": ours["b"]}) == ("seed", 0, None)


def _bound_folder(tmp_path, overrides, rmse=0.05):
    scenario, _ = sc.load("paper-square", overrides)
    (tmp_path / "scenario.toml").write_text(scenario.to_toml())
    (tmp_path / "bound.json").write_text(json.dumps({"steady_rmse_m": rmse}))
    return tmp_path


def test_a_bound_folder_of_the_same_scenario_is_read(tmp_path):
    folder = _bound_folder(tmp_path, ["seed=4", "controller.k_x=3"])
    scenario, _ = sc.load("paper-square", ["seed=4"])
    y = read_yardstick(folder, scenario)
    assert (y.seed, y.steady_rmse_m, y.ratio(0.1)) == (4, 0.05, 2.0)


@pytest.mark.parametrize("rmse,says", [(0.0, "no yardstick"), ("x", "not bound's")])
def test_a_bound_json_without_a_yardstick_is_refused(tmp_path, rmse, says):
    folder = _bound_folder(tmp_path, [], rmse)
    with pytest.raises(UserError, match=says):
        read_yardstick(folder, sc.load("paper-square")[0])


def test_compare_refuses_a_folder_that_is_no_bounds_in_one_line(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["compare", "paper-square", "--bound", str(tmp_path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no bound.json" in err, err
    assert not out.exists()
