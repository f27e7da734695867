"""Every MuJoCo scenario (plant = "mujoco") under every controller kind and both integrators,
shortened to 10 s: no non-finite value in any output and no divergence, or a documented
refusal naming both keys (the kinematic controller makes no torques for MuJoCo to apply; the
finite-difference derivative does nothing under the scenarios' shaping). The checks are those
of tests/test_every_scenario.py (on sys.path, beside tests/conftest.py).
"""

import pytest

from syntrack import scenario as sc
from syntrack.errors import UserError
from test_every_scenario import (
    INTEGRATORS,
    KINDS,
    KINEMATIC_KINDS,
    SOURCES,
    check_combination,
    overrides,
    plant_of,
)

MUJOCO_SOURCES = [s for s in SOURCES if plant_of(s) == "mujoco"]
SHORT = ["duration_s=10.0", "metrics.steady_from_s=5.0"]  # one slip, at 4 s


@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("source", MUJOCO_SOURCES)
def test_every_mujoco_scenario_runs_finite_under_every_kind(tmp_path, source, kind, integrator):
    check_combination(source, overrides(source, kind, integrator, "mujoco", SHORT),
                      tmp_path / "out")


def test_there_are_mujoco_scenarios_and_the_kinematic_controller_is_refused_on_them():
    assert {"mujoco-square", "mujoco-eight"} <= set(MUJOCO_SOURCES)
    for kind in KINEMATIC_KINDS:
        with pytest.raises(UserError, match="controller.kind.*plant"):
            sc.load(MUJOCO_SOURCES[0], overrides(MUJOCO_SOURCES[0], kind, "rk4", "mujoco",
                                                 SHORT))
