"""Identification on the MuJoCo plant standing in for a real robot whose parameters are not
the paper's (issue 26): m = 34 kg, I_c = 1.1 kg m^2, d = 0.10 m, R = 0.1025 m, l = 0.175 m,
the controller believing the paper's robot. Two 60 s runs of mujoco-eight at 10 N m are
identified, a third is predicted, and the identified model then drives the controller.

Until timeseries.csv logs the wheels, the test records MuJoCo's wheel joints itself (a plant
that wraps MuJoCoPlant and keeps each step's state), and identified.toml is applied with
--set assignments, its keys one by one (the same keys --overlay will merge)."""

import json
import math
import tomllib
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np
import pytest

from syntrack import scenario as sc
from syntrack.cli import main
from syntrack.identify.dynamics import estimate_of_robot
from syntrack.identify.synthetic import WHEEL_COLUMNS, write_run_folder
from syntrack.robot import RobotParams
from syntrack.scenario import Setup

PERTURBED = {"mass_kg": 34.0, "chassis_inertia_kgm2": 1.1, "com_offset_m": 0.10,
             "wheel_radius_m": 0.1025, "half_track_m": 0.175}
PAPER = RobotParams()
# the perturbed robot, the controller keeping the paper's model
SCENARIO = [*(f"robot.{k}={v!r}" for k, v in PERTURBED.items()),
            *(f"controller.model.{k}={getattr(PAPER, k)!r}" for k in PERTURBED)]


@dataclass
class RecordingPlant:
    """A stepped plant that keeps every state its episodes read (the wheels included)."""

    plant: object
    states: list = field(default_factory=list)

    def __getattr__(self, name):
        return getattr(self.plant, name)

    @contextmanager
    def start_episode(self, dt_s, initial_state):
        with self.plant.start_episode(dt_s, initial_state) as episode:
            yield _Recorded(episode, self.states)


class _Recorded:
    def __init__(self, episode, states):
        self.episode, self.states = episode, states
        states.append(episode.state)

    @property
    def state(self):
        return self.episode.state

    def jump(self, dx_m, dy_m):
        self.episode.jump(dx_m, dy_m)

    def apply(self, *args):
        self.episode.apply(*args)

    def step(self):
        code = self.episode.step()
        self.states.append(self.episode.state)
        return code


def recorded_run(folder, seed: int, duration_s: float):
    """A run folder of the perturbed robot in mujoco-eight, its wheels from MuJoCo's joints."""
    scenario, label = sc.load("mujoco-eight", [*SCENARIO, f"duration_s={duration_s!r}",
                                               f"seed={seed}"])
    setup = Setup.of(scenario, label)
    plant = RecordingPlant(setup.plant)
    result = setup.simulate_batch(record=True, plant=[plant]).run(0)
    assert not result.diverged
    states = np.array(plant.states)[: result["t_s"].shape[0]]
    signals = dict(result.signals)
    for i, name in enumerate(WHEEL_COLUMNS):  # state: ..., phi_R, phi_L, w_R, w_L
        signals.setdefault(name, states[:, 5 + i])
    robot = RobotParams(**scenario.robot.model_dump())
    return write_run_folder(folder, scenario, signals, robot)


@pytest.fixture(scope="module")
def identified(tmp_path_factory):
    root = tmp_path_factory.mktemp("mujoco-identify")
    runs = [recorded_run(root / f"run{seed}", seed, 60.0) for seed in (1, 2, 3)]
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


def test_the_identified_model_tracks_within_0_3_of_the_papers_error(mujoco, identified):
    data = tomllib.loads((identified / "identified.toml").read_text())
    fragment = [f"controller.model.{k}={v!r}" for k, v in data["controller"]["model"].items()]
    true_robot = [f"robot.{k}={v!r}" for k, v in PERTURBED.items()]
    clean = ["disturbance.torque_noise.enabled=false", "disturbance.slip.enabled=false"]
    rmse = {}
    for name, keys in (("paper model", SCENARIO), ("identified", [*fragment, *true_robot])):
        scenario, label = sc.load("mujoco-eight", [*keys, *clean])
        result = Setup.of(scenario, label).simulate()
        rmse[name] = result.metrics.steady["rmse_position_m"]
        assert math.isfinite(rmse[name])
    assert rmse["identified"] <= 0.3 * rmse["paper model"], rmse
