"""Robot parameters of the differential-drive robot (SI units) and their packed form.

The default robot is the paper's (Sec. IV): m = 27 kg, m_w = 0.5 kg, I_c = 0.732 kg m^2,
I_w = 0.0025 kg m^2, I_m = 0.0012 kg m^2, d = 0.05 m, R = 0.0975 m, l = 0.164 m.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields

import numpy as np

from syntrack.constraints import NON_NEGATIVE, POSITIVE, POSITIVE_OR_INF, check_fields, ruled
from syntrack.errors import UserError

# Layout of the packed parameter vector that the compiled kernels read (see `RobotParams.pack`).
P_CHASSIS_MASS = 0  # m_c [kg]
P_COM_OFFSET = 1  # d [m]
P_WHEEL_RADIUS = 2  # R [m]
P_HALF_TRACK = 3  # l [m]
P_LINEAR_INERTIA = 4  # M_v = m + 2 I_w / R^2 [kg]
P_ANGULAR_INERTIA = 5  # M_w = I + 2 l^2 I_w / R^2 [kg m^2]
P_MAX_WHEEL_TORQUE = 6  # per-wheel torque limit [N m], inf for none
P_VISCOUS = 7  # b: each wheel's viscous friction [N m s/rad]
P_COULOMB = 8  # c: each wheel's Coulomb friction [N m]
N_ROBOT_PARAMS = 9
# What RobotParams.pack stores at P_CHASSIS_MASS .. P_COULOMB: fields or properties
PACKED_TERMS = ("chassis_mass_kg", "com_offset_m", "wheel_radius_m", "half_track_m",
                "linear_inertia_kg", "angular_inertia_kgm2", "max_wheel_torque_Nm",
                "viscous_Nm_s_rad", "coulomb_Nm")
# The wheel friction's fields: a torque b phi' + c sign(phi') on each wheel against its
# speed phi' (models.py); 0 (the default) is the paper's frictionless robot
FRICTION_FIELDS = ("viscous_Nm_s_rad", "coulomb_Nm")


@dataclass(frozen=True)
class RobotParams:
    """Physical parameters of the robot, SI units; the derived terms of eq. (9) as properties.

    Raises `UserError` naming the field for a non-finite or non-positive value, or when the
    wheels weigh as much as the robot (m_c <= 0). `max_wheel_torque_Nm` may be `inf` (no limit);
    the wheel friction (FRICTION_FIELDS) may be 0, and is by default.
    """

    # m: total mass, chassis and both driving wheels
    mass_kg: float = ruled(27.0, POSITIVE.within(1e-3, 1e5, "kg"))
    # m_w: each driving wheel with its motor
    wheel_mass_kg: float = ruled(0.5, POSITIVE.within(1e-4, 1e4, "kg"))
    # I_c: chassis about the vertical axis through C
    chassis_inertia_kgm2: float = ruled(0.732, POSITIVE.within(1e-8, 1e6, "kg m^2"))
    # I_w: each wheel and motor about the wheel axis
    wheel_inertia_kgm2: float = ruled(0.0025, POSITIVE.within(1e-10, 1e4, "kg m^2"))
    # I_m: each wheel and motor about a diameter
    wheel_diameter_inertia_kgm2: float = ruled(0.0012, POSITIVE.within(1e-10, 1e4, "kg m^2"))
    # d: from the axle midpoint A forward to the centre of mass C
    com_offset_m: float = ruled(0.05, POSITIVE.within(1e-6, 100, "m"))
    wheel_radius_m: float = ruled(0.0975, POSITIVE.within(1e-4, 10, "m"))  # R
    # l: half the distance between the wheels
    half_track_m: float = ruled(0.164, POSITIVE.within(1e-4, 100, "m"))
    # per-wheel saturation of the applied torque
    max_wheel_torque_Nm: float = ruled(math.inf, POSITIVE_OR_INF.within(1e-6, 1e6, "N m"))
    # b: each wheel's viscous friction, a torque b phi' against the wheel's speed phi'
    viscous_Nm_s_rad: float = ruled(0.0, NON_NEGATIVE.within(0.0, 1e4, "N m s/rad"))
    # c: each wheel's Coulomb friction, a torque c sign(phi') against the wheel's speed
    coulomb_Nm: float = ruled(0.0, NON_NEGATIVE.within(0.0, 1e6, "N m"))

    def __post_init__(self) -> None:
        check_fields(self, "robot")
        if self.chassis_mass_kg <= 0:
            raise UserError(
                f"robot.wheel_mass_kg: two wheels of {self.wheel_mass_kg} kg weigh at least the "
                f"whole robot ({self.mass_kg} kg), leaving no chassis mass"
            )

    @property
    def chassis_mass_kg(self) -> float:
        """m_c = m - 2 m_w [kg] (erratum 2: the total mass counts both driving wheels)."""
        return self.mass_kg - 2.0 * self.wheel_mass_kg

    @property
    def total_inertia_kgm2(self) -> float:
        """I = I_c + m_c d^2 + 2 m_w l^2 + 2 I_m [kg m^2]."""
        return (
            self.chassis_inertia_kgm2
            + self.chassis_mass_kg * self.com_offset_m * self.com_offset_m
            + 2.0 * self.wheel_mass_kg * self.half_track_m * self.half_track_m
            + 2.0 * self.wheel_diameter_inertia_kgm2
        )

    @property
    def linear_inertia_kg(self) -> float:
        """M_v = m + 2 I_w / R^2 [kg]: the v channel's effective mass in eq. (9)."""
        radius_m = self.wheel_radius_m
        return self.mass_kg + 2.0 * self.wheel_inertia_kgm2 / (radius_m * radius_m)

    @property
    def angular_inertia_kgm2(self) -> float:
        """M_w = I + 2 l^2 I_w / R^2 [kg m^2]: the w channel's effective inertia in eq. (9)."""
        return (
            self.total_inertia_kgm2
            + 2.0 * self.half_track_m * self.half_track_m * self.wheel_inertia_kgm2
            / (self.wheel_radius_m * self.wheel_radius_m)
        )

    def pack(self) -> np.ndarray:
        """The float64 vector, shape (N_ROBOT_PARAMS,), that the kernels read (P_* indices)."""
        return np.array([getattr(self, name) for name in PACKED_TERMS], dtype=float)

    def replace(self, **changes: float) -> RobotParams:
        """A copy with some fields changed (validated again)."""
        unknown = set(changes) - {f.name for f in fields(self)}
        if unknown:
            raise UserError(f"robot: unknown parameter(s) {sorted(unknown)}")
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, float]:
        return dataclasses.asdict(self)


def has_friction(packed: np.ndarray) -> np.ndarray:
    """Whether each packed robot (rows of pack(), shape (N, N_ROBOT_PARAMS)) has wheel
    friction: (N,) bool."""
    packed = np.asarray(packed, dtype=float)
    return (packed[:, P_VISCOUS] != 0.0) | (packed[:, P_COULOMB] != 0.0)


# RobotParams' derived properties, evaluated over columns (each field a float or an array)
_RobotColumns = type("_RobotColumns", (), {name: value for name, value in vars(RobotParams).items()
                                           if isinstance(value, property)})


def pack_columns(robot: RobotParams, changes: dict[str, np.ndarray]) -> np.ndarray:
    """pack() of N robots, shape (N, N_ROBOT_PARAMS): `robot` with each field in `changes`
    replaced by a column of N values (not checked: the caller checks them by the fields'
    rules). Evaluated on object arrays, in Python's float arithmetic, so each row is bit for
    bit what pack() gives for that robot."""
    columns = _RobotColumns()
    n = len(next(iter(changes.values())))
    for f in fields(robot):
        value = changes.get(f.name)
        setattr(columns, f.name, getattr(robot, f.name) if value is None
                else np.asarray(value, dtype=float).astype(object))
    out = np.empty((n, N_ROBOT_PARAMS))
    for i, name in enumerate(PACKED_TERMS):
        out[:, i] = getattr(columns, name)
    return out
