"""A Monte Carlo run's sampled values as the simulation's inputs: packed into simulate_batch's
arrays for a whole batch (`pack_runs`), as objects for one run (`run_components`), and as the
--set assignments that replay one run (`replay_overrides`).

Dependent values. A study resolves the scenario once: the values the scenario derives from
others (the controller's model follows [robot] where [controller.model] is silent; shaping
bounds not given in [shaping] come from the believed robot's torque budget) are fixed at the
nominal scenario, and each run changes only its sampled keys. That is the study's meaning
(the controller and its command bounds are designed once, before the robot is built; a run
samples the error of that design) and it leaves rows as they were. A replay is a fresh
scenario that would re-derive those values from the sampled ones, so `replay_overrides` pins
each of them to the study's value: the model of every varied `robot.*` key, and every shaping
bound when shaping is on. The replay is then the row's run, bit for bit.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from syntrack.constraints import RULE, ruled_fields
from syntrack.disturbances import D_FORCE_MEAN, D_HALF_WIDTH, D_TORQUE_MEAN, TorqueNoise
from syntrack.errors import UserError
from syntrack.models import COMPILED_PLANTS
from syntrack.montecarlo.sampling import Variation, run_seed, sample_values
from syntrack.robot import P_CHASSIS_MASS, RobotParams, pack_columns
from syntrack.run_options import INITIAL_STATE, check_initial_state
from syntrack.scenario import SHAPING_BOUNDS, Setup

_NOISE_COLUMNS = {"force_mean_N": D_FORCE_MEAN, "torque_mean_Nm": D_TORQUE_MEAN,
                  "half_width": D_HALF_WIDTH}
_INITIAL_ORDER = ("x_m", "y_m", "theta_rad", "v_m_s", "omega_rad_s")


def _rules(component) -> dict:
    return {f.name: f.metadata[RULE] for f in ruled_fields(component)}


def pack_runs(setup: Setup, variations: list[Variation], values: list[list[float]]):
    """simulate_batch's options for these runs' sampled values, packed straight into arrays
    (no object per run): plant_rows for `robot.*`, noise_rows for
    `disturbance.torque_noise.*`, initial_state for `initial.*`; None where a varied key
    needs the per-run path (run_components): a `controller.*` key, a plant stepped from
    Python or the C controller, or a robot key the odometry would see (a controller without
    a model). Also (first_bad): the index of the first run whose values break a rule, or
    None. Each row is bit for bit what run_components' objects pack to (tested per key)."""
    by_kind: dict[str, dict[str, np.ndarray]] = {"robot": {}, "noise": {}, "initial": {}}
    columns = np.array(values, dtype=float).reshape(len(values), len(variations))
    for j, v in enumerate(variations):
        name = v.key.rsplit(".", 1)[1]
        if v.key.startswith("robot."):
            by_kind["robot"][name] = columns[:, j]
        elif v.key.startswith("disturbance.torque_noise."):
            by_kind["noise"][name] = columns[:, j]
        elif v.key.startswith("initial."):
            by_kind["initial"][name] = columns[:, j]
        else:
            return None
    if by_kind["robot"] and (setup.plant.kind not in COMPILED_PLANTS
                             or getattr(setup.controller, "model", None) is None):
        return None
    if setup.scenario.controller_impl != "numba":
        return None
    n = columns.shape[0]
    ok = np.ones(n, dtype=bool)
    options = {}
    if by_kind["robot"]:
        rules = _rules(RobotParams)
        for name, col in by_kind["robot"].items():
            ok &= rules[name].holds(col)
        pp = pack_columns(setup.plant.robot, by_kind["robot"])
        ok &= pp[:, P_CHASSIS_MASS] > 0
        options["plant_rows"] = pp
    if by_kind["noise"]:
        rules = _rules(TorqueNoise)
        dp = np.tile(setup.torque_noise.pack(), (n, 1))
        for name, col in by_kind["noise"].items():
            ok &= rules[name].holds(col)
            dp[:, _NOISE_COLUMNS[name]] = col
        options["noise_rows"] = dp
    if by_kind["initial"]:
        initial = np.tile(np.array(setup.initial_state, dtype=float), (n, 1))
        for name, col in by_kind["initial"].items():
            initial[:, _INITIAL_ORDER.index(name)] = col
        for j, rule in enumerate(INITIAL_STATE.values()):
            ok &= rule.holds(initial[:, j])
        options["initial_state"] = initial
    return options, (None if ok.all() else int(np.argmin(ok)))


def run_components(setup: Setup, variations: list[Variation], values: list[float]):
    """(controller, plant, torque_noise, initial_state) of one run with its sampled values."""
    robot = setup.plant.robot
    model = setup.controller.model if hasattr(setup.controller, "model") else None
    ctrl_changes, robot_changes, model_changes, noise_changes = {}, {}, {}, {}
    initial = list(setup.initial_state)
    order = ("x_m", "y_m", "theta_rad", "v_m_s", "omega_rad_s")
    for v, value in zip(variations, values, strict=True):
        name = v.key.rsplit(".", 1)[1]
        if v.key.startswith("robot."):
            robot_changes[name] = value
        elif v.key.startswith("controller.model."):
            model_changes[name] = value
        elif v.key.startswith("controller."):
            ctrl_changes[name] = value
        elif v.key.startswith("disturbance.torque_noise."):
            noise_changes[name] = value
        else:
            initial[order.index(name)] = value
    if robot_changes:
        robot = dataclasses.replace(robot, **robot_changes)
    controller = setup.controller
    if model_changes:
        if model is None:
            raise UserError("controller.model: this controller has no model to vary")
        ctrl_changes["model"] = dataclasses.replace(model, **model_changes)
    if ctrl_changes:
        controller = dataclasses.replace(controller, **ctrl_changes)
    plant = dataclasses.replace(setup.plant, robot=robot) if robot_changes else setup.plant
    noise = (dataclasses.replace(setup.torque_noise, **noise_changes) if noise_changes
             else setup.torque_noise)
    if tuple(initial) != setup.initial_state:  # checked here, so the error names the run
        check_initial_state(np.array([initial]))
    return controller, plant, noise, tuple(initial)


def replay_overrides(setup: Setup, variations: list[Variation], values: list[float],
                     seed: int) -> list[str]:
    """--set assignments that make `syntrack run` repeat one run exactly.

    Besides the seed and the sampled values, every value the study resolved from the nominal
    scenario is pinned (see the module docstring): the controller's model of each varied
    `robot.*` key, and the resolved shaping bounds when shaping is on.
    """
    out = [f"seed={seed}"]
    model = getattr(setup.controller, "model", None)
    for v, value in zip(variations, values, strict=True):
        out.append(f"{v.key}={float(value)!r}")
        if v.key.startswith("robot.") and model is not None:
            name = v.key.rsplit(".", 1)[1]
            pinned = f"controller.model.{name}"
            if not any(w.key == pinned for w in variations):
                out.append(f"{pinned}={float(getattr(model, name))!r}")
    shaping = setup.scenario.shaping
    if shaping.enabled:
        out += [f"shaping.{k}={float(getattr(shaping, k))!r}" for k in SHAPING_BOUNDS]
    return out


def named_components(setup: Setup, variations: list[Variation], i: int, seed: int,
                     values: list[float]):
    """run_components of run i, its error naming the run, its seed and its sampled values."""
    try:
        return run_components(setup, variations, values)
    except UserError as exc:
        sampled = dict(zip([v.key for v in variations], values, strict=True))
        raise UserError(f"--vary: run {i} (seed {seed}) sampled {sampled}: {exc}") from None


def check_first_run(setup: Setup, variations: list[Variation], master_seed: int) -> None:
    """Build run 0's components, simulating nothing: a sample that breaks a rule there is
    refused before a study says anything."""
    seed = run_seed(master_seed, 0)
    named_components(setup, variations, 0, seed, sample_values(seed, variations))
