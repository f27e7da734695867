"""A robot's log as identification reads it, whatever its source (a run folder, a CSV file with
a column map, a rosbag2/MCAP bag): signals on one time grid, named with units.

Every reader (run folders, CSV, bags) returns a `RobotLog`; every estimator takes one.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from syntrack.errors import UserError

# The signals a log must hold (all shape (n,)), and those it may lack (None).
REQUIRED = ("t_s", "tau_right_Nm", "tau_left_Nm", "v_m_s", "omega_rad_s")
OPTIONAL = ("omega_wheel_right_rad_s", "omega_wheel_left_rad_s", "phi_right_rad",
            "phi_left_rad")
MIN_SAMPLES = 16


@dataclass(frozen=True)
class RobotLog:
    """One log on one time grid; every array has shape (n,).

    t_s: sample times [s], strictly increasing. tau_right_Nm, tau_left_Nm: the wheel torques
    applied over [t_k, t_k+1) [N m] (after any limit: what reached the wheels). v_m_s,
    omega_rad_s: the body's forward speed [m/s] and yaw rate [rad/s] as measured (odometry).
    omega_wheel_*_rad_s: wheel speeds [rad/s] (encoders), phi_*_rad: wheel angles [rad]; either
    may be None where the source has none. `source` names where it came from, for messages.
    """

    source: str
    t_s: np.ndarray
    tau_right_Nm: np.ndarray
    tau_left_Nm: np.ndarray
    v_m_s: np.ndarray
    omega_rad_s: np.ndarray
    omega_wheel_right_rad_s: np.ndarray | None = None
    omega_wheel_left_rad_s: np.ndarray | None = None
    phi_right_rad: np.ndarray | None = None
    phi_left_rad: np.ndarray | None = None

    def __post_init__(self) -> None:
        n = None
        for f in fields(self):
            if f.name == "source":
                continue
            value = getattr(self, f.name)
            if value is None:
                if f.name in REQUIRED:
                    raise UserError(f"{self.source}: the log has no {f.name}")
                continue
            array = np.ascontiguousarray(value, dtype=float)
            if array.ndim != 1:
                raise UserError(f"{self.source}: {f.name} must be one column, not shape "
                                f"{array.shape}")
            if n is None:
                n = array.shape[0]
            elif array.shape[0] != n:
                raise UserError(f"{self.source}: {f.name} has {array.shape[0]} samples, "
                                f"t_s has {n}")
            if not np.all(np.isfinite(array)):
                raise UserError(f"{self.source}: {f.name} holds a value that is not finite "
                                f"(sample {int(np.argmin(np.isfinite(array)))})")
            array.flags.writeable = False
            object.__setattr__(self, f.name, array)
        if n < MIN_SAMPLES:
            raise UserError(f"{self.source}: {n} samples; identification needs at least "
                            f"{MIN_SAMPLES}")
        if np.any(np.diff(self.t_s) <= 0.0):
            raise UserError(f"{self.source}: t_s is not strictly increasing (sample "
                            f"{int(np.argmin(np.diff(self.t_s) > 0.0)) + 1})")

    @property
    def n_samples(self) -> int:
        return int(self.t_s.shape[0])

    @property
    def has_wheel_speeds(self) -> bool:
        """Wheel speeds logged, or derivable from logged wheel angles."""
        return (self.omega_wheel_right_rad_s is not None
                and self.omega_wheel_left_rad_s is not None) or (
            self.phi_right_rad is not None and self.phi_left_rad is not None)
