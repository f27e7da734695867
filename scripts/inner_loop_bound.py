"""What any inner loop can reach on a MuJoCo scenario: the ideal inner loop and its variants,
every registered inner loop and the bounded kind's own settings, on compiled plants.

    .venv/bin/python scripts/inner_loop_bound.py --out FILE.json [SCENARIO ...]

For each scenario (default: mujoco-square mujoco-eight), with the scenario's outer loop, shaping,
slips and seed, in one process (each variant is the scenario with --set overrides):

- `ideal`: the kinematic plant (it delivers the shaped command exactly; torque noise off);
  `ideal-noacc` without shaping's two acceleration bounds; `ideal-noslip` without the slips;
- `unlimited`: the dynamic model with no torque limit and no noise, a fast attractor
  (T = 0.01 s), the wheel-speed limit and the scenario's resolved shaping bounds;
- `dynamic.KIND`: every kind of compare's default set on the dynamic model, with the
  scenario's limits and disturbances, at its defaults;
- `bounded.SETTING`: the bounded kind on the dynamic model with one setting changed.

What it runs takes about 3 s of CPU in all (the compiled plants).

FILE.json: {SCENARIO: {VARIANT: {"steady_rmse_m", "saturated_time_s", "diverged"}}}.
docs/synergetic-extensions.md (MuJoCo) compares these with the MuJoCo runs.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from syntrack import compare
from syntrack import scenario as sc
from syntrack.outputs import write_json_whole

IDEAL = ["plant=kinematic", "controller.kind=kinematic", "disturbance.torque_noise.enabled=false"]
NO_ACCEL_BOUNDS = ["shaping.max_accel_m_s2=inf", "shaping.max_angular_accel_rad_s2=inf"]
SHAPING_BOUNDS = ("max_speed_m_s", "max_turn_rate_rad_s", "max_accel_m_s2",
                  "max_angular_accel_rad_s2")
BOUNDED = "controller.kind=cascade-synergetic-bounded"
BOUNDED_SETTINGS = {  # each against dynamic.cascade-synergetic-bounded, its defaults
    "integral_ratio-0.5": ["controller.integral_ratio=0.5"],
    "T-0.05": ["controller.T_v_s=0.05", "controller.T_omega_s=0.05"],
    "anti_windup-false": ["controller.anti_windup=false"],
}


def variants(name: str) -> dict[str, list[str]]:
    """Variant name -> its --set overrides of scenario `name`."""
    scenario, _ = sc.load(name)
    # the shaping bounds derive from the torque limit: pinned before the limit is lifted
    pinned = [f"shaping.{k}={getattr(scenario.shaping, k)!r}" for k in SHAPING_BOUNDS]
    out = {
        "ideal": IDEAL,
        "ideal-noacc": [*IDEAL, *NO_ACCEL_BOUNDS],
        "ideal-noslip": [*IDEAL, "disturbance.slip.enabled=false"],
        "unlimited": ["plant=dynamic", "robot.max_wheel_torque_Nm=inf",
                      "disturbance.torque_noise.enabled=false", *pinned,
                      "controller.T_v_s=0.01", "controller.T_omega_s=0.01"],
    }
    for kind in compare.default_controllers(scenario):
        if kind != "kinematic-ideal":
            out[f"dynamic.{kind}"] = ["plant=dynamic", f"controller.kind={kind}"]
    for setting, overrides in BOUNDED_SETTINGS.items():
        out[f"bounded.{setting}"] = ["plant=dynamic", BOUNDED, *overrides]
    return out


def measure(name: str, overrides: list[str]) -> dict:
    """One variant's steady position RMSE [m], time at a limit [s] and whether it diverged."""
    scenario, label = sc.load(name, overrides)
    metrics = sc.Setup.of(scenario, label).simulate_batch(record=False).run_metrics(0)
    return {"steady_rmse_m": metrics.steady["rmse_position_m"],
            "saturated_time_s": metrics.whole["saturated_time_s"], "diverged": metrics.diverged}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*", default=["mujoco-square", "mujoco-eight"])
    ap.add_argument("--out", type=Path, required=True, help="the JSON file to write")
    args = ap.parse_args(argv)
    result = {name: {v: measure(name, o) for v, o in variants(name).items()}
              for name in args.scenarios}
    write_json_whole(args.out, result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
