"""casadi_plant.rk4_period, the one CasADi model of eq. 9 that `syntrack bound` and
cascade-nmpc share: the simulator's RK4 step to the last bit, torque noise included, and a
robot with wheel friction (which it leaves out) refused."""

import numpy as np
import pytest

from syntrack.errors import UserError
from syntrack.models import INTEGRATOR_RK4, body_torques, step_dynamic
from syntrack.robot import RobotParams


def test_one_period_is_the_simulators_rk4_step_with_the_noise(casadi):
    from syntrack.casadi_plant import rk4_period

    row = RobotParams(max_wheel_torque_Nm=10.0, mass_kg=11.0).pack()
    rng = np.random.default_rng(3)
    for dt_s in (0.005, 0.04):
        step = rk4_period(casadi, row, dt_s)
        for _ in range(50):
            x, u, d = rng.normal(size=5), 8 * rng.normal(size=2), rng.normal(size=2)
            mine = np.asarray(step(x, u, d)).ravel()
            theirs = step_dynamic(row, *x, *body_torques(*u), *d, dt_s, INTEGRATOR_RK4)
            np.testing.assert_array_equal(mine, theirs)


@pytest.mark.parametrize("friction", [{"viscous_Nm_s_rad": 0.01}, {"coulomb_Nm": 0.1}])
def test_a_robot_with_wheel_friction_is_refused(casadi, friction):
    from syntrack.casadi_plant import rk4_period

    with pytest.raises(UserError, match="wheel friction"):
        rk4_period(casadi, RobotParams(**friction).pack(), 0.005)
