"""Monte Carlo sampling: the --vary specs, the run seeds and each run's sampled values.

Run i of a study seeded with S uses the seed `run_seed(S, i)` for its torque noise, and its
sampled values come from a separate stream of the same seed (spawn key SAMPLING_SPAWN_KEY),
so a run is reproduced by `syntrack run SCENARIO --seed SEED --set KEY=VALUE ...` with the
values of its row of runs.csv (`packing.replay_overrides`).

Sampling specs (`--vary KEY=SPEC`):
  uniform:LOW,HIGH     absolute bounds, or relative to the nominal value with %:
                       uniform:-20%,+20%
  normal:SIGMA         nominal + SIGMA * N(0, 1); SIGMA absolute or a % of the nominal
Only the plant's `robot.*` are varied for the plant; the controller keeps its model. A value
is in the unit its key names (robot.mass_kg in kg, initial.theta_rad in rad).
"""

from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass

import numpy as np

from syntrack.errors import UserError
from syntrack.pcg64 import SAMPLING_SPAWN_KEY
from syntrack.scenario import RobotSpec, Scenario
from syntrack.seed_sequence import first_doubles, generate_states, int_words, pcg64_states

_ROBOT_KEYS = tuple(k for k in RobotSpec.model_fields if k != "max_wheel_torque_Nm")
_NOISE_KEYS = ("force_mean_N", "torque_mean_Nm", "half_width")


def variable_keys(scenario: Scenario) -> tuple[str, ...]:
    """The dotted keys --vary accepts for this scenario (the controller's depend on its kind)."""
    controller = scenario.controller
    gains = tuple(f"controller.{k}" for k, f in type(controller).model_fields.items()
                  if f.annotation is float)
    model = (tuple(f"controller.model.{k}" for k in _ROBOT_KEYS)
             if hasattr(controller, "model") else ())
    # the kinematic plant ignores masses and inertias: only its wheel geometry matters
    kinematic = scenario.plant == "kinematic"
    robot = ("wheel_radius_m", "half_track_m") if kinematic else _ROBOT_KEYS
    # nor does it apply torques, so torque noise has nothing to act on
    noise = () if kinematic else tuple(f"disturbance.torque_noise.{k}" for k in _NOISE_KEYS)
    return (
        *(f"robot.{k}" for k in robot), *model, *gains, *noise,
        "initial.x_m", "initial.y_m", "initial.theta_rad", "initial.v_m_s", "initial.omega_rad_s",
    )


_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"


@dataclass(frozen=True)
class Variation:
    """One --vary: `key` sampled by `kind` ("uniform" | "normal") with absolute parameters."""

    key: str
    kind: str
    low: float = 0.0  # uniform bounds (absolute)
    high: float = 0.0
    sigma: float = 0.0  # normal standard deviation (absolute)
    nominal: float = 0.0
    text: str = ""

    def sample(self, rng: np.random.Generator) -> float:
        if self.kind == "uniform":
            return float(rng.uniform(self.low, self.high))
        return float(self.nominal + self.sigma * rng.standard_normal())


def nominal_value(scenario: Scenario, key: str) -> float:
    """The scenario's value for a dotted key (controller.model.* fall back to robot.*)."""
    if key.startswith("controller.model."):
        override = getattr(scenario.controller.model, key.rsplit(".", 1)[1])
        if override is not None:
            return float(override)
        key = "robot." + key.rsplit(".", 1)[1]
    obj = scenario
    for part in key.split("."):
        obj = getattr(obj, part)
    return float(obj)


def _amount(text: str, nominal: float, where: str) -> tuple[float, bool]:
    """(value, relative): a number, or a percentage of |nominal| (signed, relative=True)."""
    text = text.strip()
    if m := re.fullmatch(rf"({_NUMBER})%", text):
        if nominal == 0.0:
            raise UserError(f"{where}: a relative spread ({text}) of a nominal value of 0")
        value = float(m.group(1)) / 100.0 * abs(nominal)
        if not math.isfinite(value):
            raise UserError(f"{where}: {text!r} is not a finite percentage")
        return value, True
    if re.fullmatch(_NUMBER, text):
        value = float(text)
        if not math.isfinite(value):  # 1e999 overflows to inf
            raise UserError(f"{where}: {text!r} is not a finite number")
        return value, False
    raise UserError(f"{where}: {text!r} is not a number or a percentage")


def parse_variation(assignment: str, scenario: Scenario) -> Variation:
    """Parse `KEY=SPEC` against the scenario's nominal values."""
    key, sep, spec = assignment.partition("=")
    key, spec = key.strip(), spec.strip()
    where = f"--vary {assignment}"
    if not sep or not key or not spec:
        raise UserError(f"{where}: expected KEY=SPEC, e.g. robot.mass_kg=uniform:-20%,+20%")
    keys = variable_keys(scenario)
    if key not in keys:
        close = difflib.get_close_matches(key, keys, n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else ""
        raise UserError(f"{where}: {key!r} cannot be varied{hint}")
    if key.startswith("disturbance.torque_noise.") and not (
            scenario.disturbance.torque_noise.enabled):
        raise UserError(f"{where}: disturbance.torque_noise.enabled is false, so varying "
                        f"{key} would change nothing")
    nominal = nominal_value(scenario, key)
    kind, _, args = spec.partition(":")
    if kind == "uniform":
        parts = args.split(",")
        if len(parts) != 2:
            raise UserError(f"{where}: expected uniform:LOW,HIGH (e.g. uniform:-20%,+20%)")
        (lo, rel_lo), (hi, rel_hi) = (_amount(p, nominal, where) for p in parts)
        if rel_lo != rel_hi:
            raise UserError(f"{where}: give both bounds as percentages or both as values")
        if rel_lo:
            lo, hi = nominal + lo, nominal + hi
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise UserError(f"{where}: the bounds {lo:g}, {hi:g} are not finite")
        if not lo < hi:
            raise UserError(f"{where}: the low bound {lo:g} is not below the high bound {hi:g}")
        return Variation(key, "uniform", low=lo, high=hi, nominal=nominal, text=assignment)
    if kind == "normal":
        if not args:
            raise UserError(f"{where}: expected normal:SIGMA (e.g. normal:10%)")
        sigma, _ = _amount(args, nominal, where)
        if not sigma > 0:
            raise UserError(f"{where}: the standard deviation must be positive")
        return Variation(key, "normal", sigma=sigma, nominal=nominal, text=assignment)
    raise UserError(f"{where}: unknown distribution {kind!r} (uniform or normal)")


def run_seed(master_seed: int, i: int) -> int:
    """Seed of run i of a study seeded with master_seed (an integer < 2^63)."""
    state = np.random.SeedSequence([master_seed, i]).generate_state(2, np.uint32)
    return int(state[0]) << 31 | int(state[1]) >> 1


def sample_values(seed: int, variations: list[Variation]) -> list[float]:
    """The sampled values of a run, from a stream of its seed separate from its noise."""
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(
        seed, spawn_key=(SAMPLING_SPAWN_KEY,))))
    return [v.sample(rng) for v in variations]


def run_seeds(master_seed: int, runs) -> list[int]:
    """run_seed(master_seed, i) of each run index i, computed together (seed_sequence)."""
    master = int_words(master_seed)
    state = generate_states([master + int_words(i) for i in runs], 2).astype(np.uint64)
    return ((state[:, 0] << np.uint64(31)) | (state[:, 1] >> np.uint64(1))).tolist()


def sampled_rows(seeds: list[int], variations: list[Variation]) -> list[list[float]]:
    """sample_values(seed, variations) of each seed. Uniform specs alone are drawn for all
    seeds at once (each takes one draw, low + (high - low) u, as numpy's Generator.uniform);
    a normal spec (numpy's ziggurat) takes the per-run path."""
    if not variations:
        return [[] for _ in seeds]
    if any(v.kind != "uniform" for v in variations):
        return [sample_values(s, variations) for s in seeds]
    u = first_doubles(pcg64_states(seeds, SAMPLING_SPAWN_KEY), len(variations))
    low = np.array([v.low for v in variations])
    high = np.array([v.high for v in variations])
    return (low + (high - low) * u).tolist()
