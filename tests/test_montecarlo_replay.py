"""Monte Carlo replays are exact: the printed replay of a study's run is that run, bit for bit.

Every family of keys that can vary, on an unshaped and two shaped scenarios (shaping bounds
derived from the believed robot: on the dynamic plant from the controller's model, on the
kinematic plant from the robot itself). The path is the CLI's: rows written to runs.csv,
the worst run from the summary of the file, its replay loaded as `syntrack run` would.
"""

import math

import pytest

from syntrack import montecarlo as mc
from syntrack import scenario as sc
from syntrack.robot import FRICTION_FIELDS
from syntrack.scenario import SHAPING_BOUNDS

SHORT = ["duration_s=24", "metrics.steady_from_s=10"]
SCENARIOS = {
    "unshaped": ("paper-eight", SHORT),
    "shaped": ("mujoco-eight", ["plant=dynamic", *SHORT]),
    "kinematic-shaped": ("paper-eight", ["plant=kinematic", "controller.kind=kinematic",
                                         "disturbance.torque_noise.enabled=false",
                                         "shaping.enabled=true", "robot.max_wheel_torque_Nm=10",
                                         "actuator.max_wheel_speed_rad_s=60", *SHORT]),
}
FAMILIES = {
    "robot": ("robot.",),
    "controller.model": ("controller.model.",),
    "gains": ("controller.",),
    "torque-noise": ("disturbance.torque_noise.",),
    "initial": ("initial.",),
}
SPREAD = {"initial.x_m": "uniform:-0.5,0.5", "initial.y_m": "uniform:1.5,2.5",
          "initial.theta_rad": "uniform:-0.5,0.5", "initial.v_m_s": "uniform:0,0.5",
          "initial.omega_rad_s": "uniform:-0.5,0.5",
          # the wheel friction: 0 nominal, >= 0
          **{f"{table}.{name}": "uniform:0,0.2" for table in ("robot", "controller.model")
             for name in FRICTION_FIELDS}}
# the kinematic plant has no controller model and applies no torques to add noise to
CASES = [(s, f) for s in SCENARIOS for f in FAMILIES
         if not (s == "kinematic-shaped" and f in ("controller.model", "torque-noise"))]


def family_keys(scenario, family: str) -> list[str]:
    prefix = FAMILIES[family][0]
    keys = [k for k in mc.variable_keys(scenario) if k.startswith(prefix)]
    if family == "gains":
        keys = [k for k in keys if not k.startswith("controller.model.")]
    return keys


def row_of(metrics) -> dict:
    """A run's metrics as runs.csv holds them (None where the file has an empty cell)."""
    m = metrics.to_dict()
    row = {f"{w}.{k}": v for w in ("whole", "steady") for k, v in m[w].items()}
    for key in ("max_recovery_time_s", "unrecovered_slips", "diverged", "diverged_at_s",
                "divergence_cause"):
        row[key] = m[key]
    return row


def cell(value):
    return None if isinstance(value, float) and math.isnan(value) else value


@pytest.mark.parametrize("scenario_name,family", CASES, ids=[f"{s}-{f}" for s, f in CASES])
def test_worst_run_replays_bit_for_bit(scenario_name, family, tmp_path):
    name, overrides = SCENARIOS[scenario_name]
    s, label = sc.load(name, overrides)
    setup = sc.Setup.of(s, label)
    keys = family_keys(s, family)
    assert keys, family
    variations = [mc.parse_variation(f"{k}={SPREAD.get(k, 'uniform:-10%,+10%')}", s)
                  for k in keys]
    path = tmp_path / "runs.csv"
    mc.run_study(setup, 6, 11, variations, path, first_chunk_runs=2, chunk_runs=3)
    rows = mc.read_rows(path)

    for i in range(len(rows)):  # every run's replay builds that run's components
        values = [rows[k][i] for k in keys]
        replay = mc.replay_overrides(setup, variations, values, int(rows["seed"][i]))
        s2, label2 = sc.load(name, [*overrides, *replay])
        again = sc.Setup.of(s2, label2)
        controller, plant, noise, initial = mc.run_components(setup, variations, values)
        assert (again.controller, again.plant, again.torque_noise, again.initial_state) == (
            controller, plant, noise, initial), i

    worst = mc.summarize(path, variations, 6)["worst_run"]
    replay = mc.replay_overrides(setup, variations, list(worst["values"].values()),
                                 worst["seed"])
    s2, label2 = sc.load(name, [*overrides, *replay])
    replayed = row_of(sc.Setup.of(s2, label2).simulate().metrics)
    written = {k: cell(v) for k, v in rows.iloc[worst["run"]].items()}
    assert {k: written[k] for k in replayed} == replayed
    assert [written[k] for k in keys] == list(worst["values"].values())


def test_replay_pins_what_the_study_resolved():
    """The study keeps the bounds the nominal scenario resolved; the replay says so."""
    name, overrides = SCENARIOS["shaped"]
    s, label = sc.load(name, overrides)
    setup = sc.Setup.of(s, label)
    v = [mc.parse_variation("controller.model.mass_kg=uniform:40,41", s)]
    replay = mc.replay_overrides(setup, v, [40.5], 7)
    for key in SHAPING_BOUNDS:
        assert f"shaping.{key}={getattr(s.shaping, key)!r}" in replay
    s2, _ = sc.load(name, [*overrides, *replay])
    assert s2.shaping == s.shaping
    # without the pins the replay would resolve its bounds from the varied model
    unpinned, _ = sc.load(name, [*overrides, "controller.model.mass_kg=40.5"])
    assert unpinned.shaping.max_accel_m_s2 != s.shaping.max_accel_m_s2
    unshaped, label = sc.load("paper-eight", SHORT)
    assert not any(o.startswith("shaping.") for o in mc.replay_overrides(
        sc.Setup.of(unshaped, label), [], [], 7))
