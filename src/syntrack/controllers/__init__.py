"""Tracking controllers: the kinematic law (19), the paper's synergetic cascade, baselines,
and the synergetic extensions (integral macro-variables, bounded attractor).

Each kind is registered in its module (`syntrack.controllers.registry`); importing them all
here (dispatch.py imports every kind's kernel) is what fills the registry.
"""

from syntrack.controllers.baselines import CascadeComputedTorque, CascadePI, CascadeSMC
from syntrack.controllers.cascade import (
    CascadeSynergetic,
    KinematicController,
    KinematicLaw,
    TorqueController,
)
from syntrack.controllers.dispatch import control_step
from syntrack.controllers.nmpc_kind import CascadeNMPC
from syntrack.controllers.registry import ControllerKind, InnerGains, register
from syntrack.controllers.synergetic_bounded import CascadeSynergeticBounded
from syntrack.controllers.synergetic_integral import CascadeSynergeticIntegral

__all__ = [
    "CascadeComputedTorque",
    "CascadeNMPC",
    "CascadePI",
    "CascadeSMC",
    "CascadeSynergetic",
    "CascadeSynergeticBounded",
    "CascadeSynergeticIntegral",
    "ControllerKind",
    "InnerGains",
    "KinematicController",
    "KinematicLaw",
    "TorqueController",
    "control_step",
    "register",
]
