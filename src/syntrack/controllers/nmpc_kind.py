"""`cascade-nmpc`: nonlinear model-predictive control of the torques, declared here (its gains
and its registry record, no CasADi), solved in syntrack.nmpc.

Each solve (every `hold_periods` control periods, the torques held in between) minimises,
over `nodes` intervals of h = horizon_s / nodes (rounded to whole control steps),

    h * sum_{j=1..N} [ |p_j - p_r(t + j h)|^2 + heading_weight_m2 * 2 (1 - cos(theta_j - theta_r)) ]
    + h * torque_weight_m2_per_Nm2 * sum_{j=0..N-1} (tau_R,j^2 + tau_L,j^2)

subject to the believed model (`model`: eq. (9), no disturbance) stepped by one RK4 step per
interval (casadi_plant.rk4_period, the simulator's arithmetic; without wheel friction,
so a model with friction is refused), the measured state at node 0, |tau_R|, |tau_L| <=
model.max_wheel_torque_Nm and, where the actuators have one, |wheel speed| <=
max_wheel_speed_rad_s at every node: limits as constraints, not clipping. It runs in Python
(the registry's python_period), not in the compiled loop, its SIMD lanes or the C library.
"""

from __future__ import annotations

from dataclasses import dataclass

from syntrack.casadi_plant import FRICTION_REFUSAL
from syntrack.constraints import POSITIVE, Number
from syntrack.controllers.cascade import TorqueController
from syntrack.controllers.registry import ControllerKind, InnerGains, gain, register
from syntrack.errors import UserError

CTRL_CASCADE_NMPC = 90  # a registry code with no dispatch branch: NaN torques if compiled
NODES = Number(ge=2, le=400, integer=True)
HOLD_PERIODS = Number(ge=1, le=10000, integer=True)


@dataclass(frozen=True, kw_only=True)
class CascadeNMPC(TorqueController):
    """Receding-horizon torques: a CasADi/IPOPT solve on the believed model (docs/nmpc.md).

    horizon_s [s]: the prediction horizon; nodes: its shooting intervals; hold_periods: control
    periods between solves (the first torque of each plan held); heading_weight_m2 [m^2] and
    torque_weight_m2_per_Nm2 [m^2/(N m)^2]: the objective's weights. k_x, k_y, k_theta are
    kept only for the logged kinematic command and V (17); the plan does not use them."""

    horizon_s: float = gain(1.0, "s", rule=POSITIVE.within(1e-3, 60.0, "s"))
    nodes: int = gain(20, "1", "linear", NODES)
    hold_periods: int = gain(1, "1", "linear", HOLD_PERIODS)
    heading_weight_m2: float = gain(0.1, "m^2")
    torque_weight_m2_per_Nm2: float = gain(1e-6, "m^2/(N m)^2")
    kind = CTRL_CASCADE_NMPC
    # packed so that a batch's rows alone rebuild the problem (syntrack.nmpc.period); no
    # C port, no dispatch branch
    inner_gains = InnerGains(("horizon_s", "nodes", "hold_periods", "heading_weight_m2",
                              "torque_weight_m2_per_Nm2"), integers=("nodes", "hold_periods"))

    def __post_init__(self):
        super().__post_init__()
        if self.model.viscous_Nm_s_rad != 0.0 or self.model.coulomb_Nm != 0.0:
            raise UserError(f"controller.model: cascade-nmpc's model {FRICTION_REFUSAL} (set "
                            "controller.model.viscous_Nm_s_rad and coulomb_Nm to 0 to run it "
                            "without)")


C_NMPC_HORIZON = CascadeNMPC.inner_gains.column("horizon_s")  # packed columns (nmpc.period)
C_NMPC_NODES = CascadeNMPC.inner_gains.column("nodes")
C_NMPC_HOLD = CascadeNMPC.inner_gains.column("hold_periods")
C_NMPC_HEADING_WEIGHT = CascadeNMPC.inner_gains.column("heading_weight_m2")
C_NMPC_TORQUE_WEIGHT = CascadeNMPC.inner_gains.column("torque_weight_m2_per_Nm2")


NMPC = register(ControllerKind(
    "cascade-nmpc", CTRL_CASCADE_NMPC, CascadeNMPC,
    "Nonlinear MPC of the torques (CasADi + IPOPT, the optimal extra); Python-stepped, not in "
    "the fast loop or the C library.", python_period="syntrack.nmpc.period:nmpc_period"))
