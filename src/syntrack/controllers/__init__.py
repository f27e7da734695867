"""Tracking controllers: the kinematic law (19), the paper's synergetic cascade, baselines.

Each kind is registered in its module (`syntrack.controllers.registry`).
"""

from syntrack.controllers.baselines import CascadeComputedTorque, CascadePI, CascadeSMC
from syntrack.controllers.cascade import CascadeSynergetic, KinematicController
from syntrack.controllers.dispatch import control_step
from syntrack.controllers.registry import ControllerKind, register

__all__ = [
    "CascadeComputedTorque",
    "CascadePI",
    "CascadeSMC",
    "CascadeSynergetic",
    "ControllerKind",
    "KinematicController",
    "control_step",
    "register",
]
