"""The paper's controllers as immutable objects: packed parameters plus a kind code.

- `KinematicLaw`: the gains of the kinematic law (19), k_x, k_y, k_theta, and its command
  shaping, declared once: the base of every controller class (their first fields);
  `TorqueController` adds the model a cascade's inner loop believes.
- `KinematicController`: the law (19) alone; drives the kinematic plant (ideal velocity
  tracking: the bound no cascade can beat).
- `CascadeSynergetic`: the paper's cascade, law (19) outside, synergetic law (25) inside, with
  v_c', omega_c' analytic (erratum 6, default) or by a backward difference over one step.
- `pack_controller`: a controller's packed parameters (layout.py), its inner gains placed by
  the names its class declares (`inner_gains`, registry.InnerGains).

Each torque controller carries its own `RobotParams` (its model), separate from the plant's.
The kernels are in kinematic.py, synergetic.py and dispatch.py; baselines in baselines.py.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from syntrack.constraints import OneOf, check_fields, ruled
from syntrack.controllers.kinematic import CTRL_KINEMATIC
from syntrack.controllers.layout import (
    C_DERIVATIVE,
    C_G0,
    C_K_THETA,
    C_K_X,
    C_K_Y,
    C_MODEL,
    C_SHAPE,
    DERIVATIVES,
    N_CTRL_PARAMS,
    N_CTRL_STATE,  # noqa: F401  (re-exported: the memory layout)
)
from syntrack.controllers.registry import ControllerKind, InnerGains, gain, register
from syntrack.controllers.shaping import Shaping
from syntrack.controllers.synergetic import CTRL_CASCADE_SYNERGETIC
from syntrack.errors import UserError
from syntrack.robot import RobotParams

DERIVATIVE = OneOf(tuple(DERIVATIVES))


def check_controller(controller) -> None:
    """Check a controller's ruled fields, its parts, and refuse settings that do nothing."""
    check_fields(controller, "controller")
    if not isinstance(controller.shaping, Shaping):
        raise UserError(f"controller.shaping: expected a Shaping, got {controller.shaping!r}")
    model = getattr(controller, "model", None)
    if controller.produces_torque and not isinstance(model, RobotParams):
        raise UserError(f"controller.model: expected a RobotParams, got {model!r}")
    if getattr(controller, "derivative", None) == "finite-difference" and (
            controller.shaping.enabled):
        raise UserError(
            "controller.derivative: 'finite-difference' (or controller.kind = "
            "'cascade-synergetic-fd') has no effect with shaping.enabled = true: the inner loop "
            "takes the shaped command's exact rate"
        )


def pack_controller(controller, **inner_gains: float) -> np.ndarray:
    """The packed parameter vector, shape (N_CTRL_PARAMS,), in the layout of layout.py: the
    controller's k_x, k_y, k_theta, its inner gains by slot name (exactly the slots its class's
    `inner_gains` declares, ValueError otherwise), its derivative ("analytic" where it has none),
    its model (torque controllers; zeros otherwise) and its shaping."""
    p = np.zeros(N_CTRL_PARAMS)
    p[C_K_X], p[C_K_Y], p[C_K_THETA] = controller.k_x, controller.k_y, controller.k_theta
    gains = type(controller).inner_gains.place(inner_gains)
    p[C_G0:C_G0 + len(gains)] = gains
    p[C_DERIVATIVE] = DERIVATIVES[getattr(controller, "derivative", "analytic")]
    if controller.produces_torque:
        p[C_MODEL:C_SHAPE] = controller.model.pack()
    p[C_SHAPE:] = controller.shaping.pack()
    return p


@dataclass(frozen=True, kw_only=True)
class KinematicLaw:
    """What every controller has, its first fields: the gains of the kinematic law (19),
    k_x [1/s], k_y [m^2/s], k_theta [m^2] (V adds m^2 and k_theta (1 - cos e_theta)), and the
    shaping of its command. A subclass sets `kind` (its registry code) and `inner_gains`, and
    is checked on construction (check_controller)."""

    k_x: float = gain(2.8, "1/s")
    k_y: float = gain(0.1, "m^2/s")
    k_theta: float = gain(0.1, "m^2")
    shaping: Shaping = field(default_factory=Shaping)
    produces_torque = False

    def __post_init__(self):
        check_controller(self)

    def pack(self) -> np.ndarray:
        """The packed row (pack_controller), each inner-gain slot the field of its name; a class
        whose slots are derived from its fields overrides this."""
        return pack_controller(self, **{slot: float(getattr(self, slot))
                                        for slot in type(self).inner_gains.slots})


@dataclass(frozen=True, kw_only=True)
class TorqueController(KinematicLaw):
    """A cascade: the kinematic law outside, an inner loop that commands torques through
    `model`, what the controller believes about the robot (separate from the plant's)."""

    model: RobotParams = field(default_factory=RobotParams)
    produces_torque = True


@dataclass(frozen=True, kw_only=True)
class KinematicController(KinematicLaw):
    """The Lyapunov kinematic law (19) alone; drives the kinematic plant."""

    kind = CTRL_KINEMATIC
    inner_gains = InnerGains((), c_kind="SYN_KIND_KINEMATIC")


@dataclass(frozen=True, kw_only=True)
class CascadeSynergetic(TorqueController):
    """The paper's cascade: kinematic law (19) -> synergetic inner loop (25), corrected.

    T_v_s, T_omega_s [s] are the synergetic time constants; `model` is what the controller
    believes about the robot; `derivative` is "analytic" or "finite-difference".
    """

    T_v_s: float = gain(0.1, "s")
    T_omega_s: float = gain(0.1, "s")
    derivative: str = ruled("analytic", DERIVATIVE)
    kind = CTRL_CASCADE_SYNERGETIC
    inner_gains = InnerGains(("T_v_s", "T_omega_s"), c_kind="SYN_KIND_SYNERGETIC",
                             c_struct="synergetic")


C_SYN_T_V = CascadeSynergetic.inner_gains.column("T_v_s")  # packed columns (dispatch, lanes)
C_SYN_T_OMEGA = CascadeSynergetic.inner_gains.column("T_omega_s")

KINEMATIC = register(ControllerKind(
    "kinematic", CTRL_KINEMATIC, KinematicController,
    'The law (19) alone, on the kinematic plant ("kinematic-ideal" is the same).',
    aliases=("kinematic-ideal",), compare_name="kinematic-ideal", compare_rank=0))
SYNERGETIC = register(ControllerKind(
    "cascade-synergetic", CTRL_CASCADE_SYNERGETIC, CascadeSynergetic, "The paper's cascade.",
    compare_name="cascade-synergetic", compare_rank=50))
SYNERGETIC_FD = register(ControllerKind(
    "cascade-synergetic-fd", CTRL_CASCADE_SYNERGETIC, CascadeSynergetic,
    "The paper's law with v_c', omega_c' by finite differences.",
    fixed={"derivative": "finite-difference"}, compare_name="cascade-synergetic-fd",
    compare_rank=40))
