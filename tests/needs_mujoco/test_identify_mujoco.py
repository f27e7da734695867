"""Identification on the MuJoCo plant standing in for a real robot whose parameters are not
the paper's (issue 26): m = 34 kg, I_c = 1.1 kg m^2, d = 0.10 m, R = 0.1025 m, l = 0.175 m,
the controller believing the paper's robot (examples/overlays/mujoco-perturbed-robot.toml).
Two 60 s runs of mujoco-eight at 10 N m (`syntrack run` folders: timeseries.csv logs
MuJoCo's wheel joints) are identified, a third is predicted, and the identified model then
drives the controller: `syntrack run mujoco-eight --overlay DIR/identified.toml` with the
true robot set back, as the issue's acceptance says."""

import json
import tomllib
from pathlib import Path

import pytest

from syntrack.cli import main
from syntrack.identify.dynamics import estimate_of_robot
from syntrack.robot import RobotParams

PERTURBED_ROBOT = (Path(__file__).resolve().parents[2] / "examples" / "overlays"
                   / "mujoco-perturbed-robot.toml")
PERTURBED = tomllib.loads(PERTURBED_ROBOT.read_text())["robot"]
TRUE_ROBOT = [arg for k, v in PERTURBED.items() for arg in ("--set", f"robot.{k}={v!r}")]
CLEAN = ["--no-disturbance", "--no-plots", "--quiet"]


def run(out: Path, *args: str) -> Path:
    """A `syntrack run mujoco-eight` of the perturbed robot, with these arguments."""
    assert main(["run", "mujoco-eight", "--overlay", str(PERTURBED_ROBOT), *args,
                 "--out", str(out)]) == 0
    return out


def steady_rmse_m(folder: Path) -> float:
    return json.loads((folder / "metrics.json").read_text())["steady"]["rmse_position_m"]


@pytest.fixture(scope="module")
def identified(tmp_path_factory):
    root = tmp_path_factory.mktemp("mujoco-identify")
    runs = [run(root / f"log{seed}", "--set", "duration_s=60", "--seed", str(seed),
                "--no-plots", "--quiet") for seed in (1, 2, 3)]
    out = root / "identified"
    assert main(["identify", str(runs[0]), str(runs[1]), "--held-out", str(runs[2]),
                 "--out", str(out), "--quiet"]) == 0
    return out


def test_the_perturbed_robot_is_identified_within_the_issues_bounds(mujoco, identified):
    report = json.loads((identified / "report.json").read_text())
    truth = RobotParams(**PERTURBED)
    fields = report["fields"]
    for name, bound in (("wheel_radius_m", 0.01), ("half_track_m", 0.01)):
        value = fields[f"controller.model.{name}"]["value"]
        assert abs(value / getattr(truth, name) - 1) < bound, name
    combos = report["combinations"]
    expected = estimate_of_robot(truth).combinations()
    assert abs(combos["R_M_v_kgm"]["value"] / expected["R_M_v_kgm"] - 1) < 0.01
    assert abs(combos["R_over_l_M_omega_kgm"]["value"] / expected["R_over_l_M_omega_kgm"]
               - 1) < 0.03
    mcd = truth.chassis_mass_kg * truth.com_offset_m
    robot = tomllib.loads((identified / "identified.toml").read_text())["controller"]["model"]
    identified_mcd = (robot["mass_kg"] - 2 * robot["wheel_mass_kg"]) * robot["com_offset_m"]
    assert abs(identified_mcd / mcd - 1) < 0.03


def test_held_out_two_second_predictions_are_five_times_better_than_the_prior(mujoco, identified):
    two = json.loads((identified / "report.json").read_text())["prediction"]["2s"]
    assert two["identified"]["v_rms_m_s"] <= 0.2 * two["prior"]["v_rms_m_s"]
    assert two["identified"]["omega_rms_rad_s"] <= 0.2 * two["prior"]["omega_rms_rad_s"]


def test_the_identified_model_tracks_within_0_3_of_the_papers_error(mujoco, identified,
                                                                     tmp_path):
    fragment = identified / "identified.toml"
    paper = run(tmp_path / "paper-model", *CLEAN)
    learned = run(tmp_path / "identified-model", "--overlay", str(fragment), *TRUE_ROBOT,
                  *CLEAN)
    scenario = tomllib.loads((learned / "scenario.toml").read_text())
    model = tomllib.loads(fragment.read_text())["controller"]["model"]
    assert scenario["controller"]["model"] == {**scenario["controller"]["model"], **model}
    assert {k: scenario["robot"][k] for k in PERTURBED} == PERTURBED  # set back after it
    rmse = {"paper model": steady_rmse_m(paper), "identified": steady_rmse_m(learned)}
    assert rmse["identified"] <= 0.3 * rmse["paper model"], rmse
