"""identify.excitation: the written scenario runs with `syntrack run FILE`, keeps the robot's
limits (no step saturated, with the paper's torque noise; the slips, which are not the
reference's doing, switched off) and excites what identification needs: accelerations of both
signs in v and omega, omega of both signs, |omega| and |v omega| far from zero, v' apart from
omega^2 and omega' apart from v omega, torques over much of the limit."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from syntrack.cli import main
from syntrack.errors import UserError
from syntrack.identify import excitation
from syntrack.identify.excitation import write_excitation_scenario
from syntrack.scenario import load

LIMIT_NM = 10.0
SETTLED_S = 5.0  # after the ramp from rest


def _run(tmp_path, path, *sets):
    out = tmp_path / "run"
    code = main(["run", str(path), "--set", "disturbance.slip.enabled=false",
                 *[w for s in sets for w in ("--set", s)], "--no-plots", "--quiet",
                 "--out", str(out)])
    assert code == 0
    metrics = json.loads((out / "metrics.json").read_text())
    table = np.genfromtxt(out / "timeseries.csv", delimiter=",", names=True)
    return metrics, table


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("excitation")
    path = write_excitation_scenario("paper-eight", tmp_path / "out",
                                     [f"robot.max_wheel_torque_Nm={LIMIT_NM}"])
    return path, *_run(tmp_path, path)


def test_the_written_scenario_keeps_the_robot_and_runs_unsaturated(paper_run):
    path, metrics, table = paper_run
    assert path.name == "excitation.toml" and path.read_text().startswith("# Excitation")
    scenario, _ = load(str(path))
    assert scenario.name == "paper-eight-excitation"
    assert scenario.robot.max_wheel_torque_Nm == LIMIT_NM
    assert scenario.controller.kind == "cascade-synergetic"
    assert scenario.disturbance.torque_noise.enabled
    assert scenario.trajectory.kind == "expression"
    assert metrics["whole"]["saturated_time_s"] == 0.0
    assert not np.any(table["saturation_right"]) and not np.any(table["saturation_left"])
    assert not metrics["diverged"]
    # the robot starts at rest on the reference and follows it closely (< 3 cm)
    assert table["v_m_s"][0] == 0.0 and metrics["whole"]["max_position_error_m"] < 0.03


def test_it_excites_what_identification_needs(paper_run):
    _, _, table = paper_run
    settled = table["t_s"] >= SETTLED_S
    t, v, omega = table["t_s"], table["v_m_s"], table["omega_rad_s"]
    dv, domega = np.gradient(v, t)[settled], np.gradient(omega, t)[settled]
    v, omega = v[settled], omega[settled]
    for accel, size in ((dv, 1.0), (domega, 3.0)):  # m/s^2, rad/s^2: both signs, large
        assert np.percentile(accel, 5) < -size and np.percentile(accel, 95) > size
    assert 0.35 < np.mean(omega < 0) < 0.65
    assert np.max(np.abs(omega)) > 2.0 and np.max(np.abs(v * omega)) > 3.0
    assert np.median(np.abs(omega)) > 0.3 and np.median(v) > 0.5
    # the regressors of each channel are not proportional to each other
    assert abs(np.corrcoef(dv, omega ** 2)[0, 1]) < 0.2
    assert abs(np.corrcoef(domega, v * omega)[0, 1]) < 0.2
    torque = np.abs(np.concatenate([table["tau_right_Nm"], table["tau_left_Nm"]]))
    assert 0.5 * LIMIT_NM < torque.max() < LIMIT_NM
    assert np.percentile(torque, 95) > 0.25 * LIMIT_NM


def test_shaping_and_a_wheel_speed_limit_bound_it(tmp_path):
    """mujoco-eight's limits (shaping on, 60 rad/s), on the dynamic plant: every bound kept."""
    path = write_excitation_scenario("mujoco-eight", tmp_path / "out")
    scenario, _ = load(str(path))
    a, s = scenario.trajectory.constants["A"], scenario.trajectory.constants["s"]
    assert a in excitation.EXTENTS_M
    bounds, robot = excitation.bounds_of(scenario)
    t_s = np.arange(round(scenario.duration_s / scenario.dt_s) + 1) * scenario.dt_s
    reached = excitation.peaks(excitation.reference(s, a), robot, t_s)
    assert all(reached[k] <= b for k, b in bounds.items())
    assert reached["turn rate [rad/s]"] > 0.99 * bounds["turn rate [rad/s]"]  # the one binding
    metrics, table = _run(tmp_path, path, 'plant="dynamic"')
    assert metrics["whole"]["saturated_time_s"] == 0.0
    speed = np.abs(np.concatenate([table["v_m_s"] + 0.164 * table["omega_rad_s"],
                                   table["v_m_s"] - 0.164 * table["omega_rad_s"]])) / 0.0975
    assert speed.max() < 0.8 * 60.0


def test_a_scenario_without_torques_is_refused(tmp_path):
    with pytest.raises(UserError, match="kinematic plant applies no torques"):
        write_excitation_scenario("paper-eight", tmp_path,
                                  ['plant="kinematic"', 'controller.kind="kinematic"',
                                   'disturbance.torque_noise.enabled=false'])


def test_without_any_limit_the_lateral_acceleration_sizes_it():
    scenario, label = load("paper-eight")
    assert math.isinf(scenario.robot.max_wheel_torque_Nm)
    excited = excitation.excitation_scenario(scenario, label)
    c = excited.trajectory.constants
    _, robot = excitation.bounds_of(scenario)
    t_s = np.arange(round(excited.duration_s / excited.dt_s) + 1) * excited.dt_s
    lateral = excitation.peaks(excitation.reference(c["s"], c["A"]), robot, t_s)[
        "lateral acceleration [m/s^2]"]
    assert excitation.LATERAL_ACCEL_M_S2 * 0.999 < lateral <= excitation.LATERAL_ACCEL_M_S2
