"""Actuators per wheel: the torque limit, a wheel-speed limit and a DC motor with a gearbox.

The DC motor is quasi-static (armature inductance neglected): the torque commanded at the
wheel needs the current i = tau / (N eta K_t) and the voltage V = R_a i + K_e N phidot; the
voltage is clipped to the supply, so the torque available falls along the line
tau = N eta K_t (V_max - K_e N phidot) / R_a as the wheel speeds up. Flags per wheel (bits):
1 the torque limit clipped, 2 the supply voltage clipped, 4 the wheel-speed limit cut the torque.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from syntrack.constraints import FRACTION, POSITIVE, POSITIVE_OR_INF, check_fields, ruled
from syntrack.errors import UserError

A_MOTOR, A_RESISTANCE, A_TORQUE_CONST, A_BACK_EMF, A_GEAR, A_EFFICIENCY, A_SUPPLY = range(7)
A_MAX_WHEEL_SPEED = 7
N_ACTUATOR_PARAMS = 8

SAT_TORQUE, SAT_VOLTAGE, SAT_SPEED = 1, 2, 4


@dataclass(frozen=True)
class DCMotor:
    """A brushed DC gear-motor driving one wheel (SI units; speeds at the motor shaft).

    Defaults: a Pioneer-3-class motor (docs/realism.md): 12 V, 38.3:1 gearbox; stall torque
    9.4 N m and free speed 12.3 rad/s (1.2 m/s) at the wheel.
    """

    resistance_ohm: float = ruled(1.0, POSITIVE.within(1e-4, 1e4, "ohm"))
    torque_constant_Nm_A: float = ruled(0.0255, POSITIVE.within(1e-5, 100, "N m/A"))
    back_emf_V_s_rad: float = ruled(0.0255, POSITIVE.within(1e-5, 100, "V s/rad"))
    gear_ratio: float = ruled(38.3, POSITIVE.within(1e-2, 1e4, "(motor turns per wheel turn)"))
    efficiency: float = ruled(0.8, FRACTION.within(1e-3, 1, "(of the motor power)"))
    supply_voltage_V: float = ruled(12.0, POSITIVE.within(1e-2, 1e4, "V"))

    def __post_init__(self):
        check_fields(self, "actuator")

    @property
    def stall_torque_Nm(self) -> float:
        """Wheel torque at zero speed and full voltage."""
        return (self.gear_ratio * self.efficiency * self.torque_constant_Nm_A
                * self.supply_voltage_V / self.resistance_ohm)

    @property
    def free_speed_rad_s(self) -> float:
        """Wheel speed at which the full voltage is all back-EMF (no torque left)."""
        return self.supply_voltage_V / (self.back_emf_V_s_rad * self.gear_ratio)

    def available_torque_Nm(self, wheel_speed_rad_s):
        """Largest forward wheel torque at a wheel speed: the motor's torque-speed line."""
        w = np.asarray(wheel_speed_rad_s, dtype=float)
        return (self.gear_ratio * self.efficiency * self.torque_constant_Nm_A
                * (self.supply_voltage_V - self.back_emf_V_s_rad * self.gear_ratio * w)
                / self.resistance_ohm)


@dataclass(frozen=True)
class Actuator:
    """Per-wheel actuation beyond the robot's torque limit: a DC motor and a speed limit."""

    motor: DCMotor | None = None
    max_wheel_speed_rad_s: float = ruled(math.inf, POSITIVE_OR_INF.within(1e-3, 1e5, "rad/s"))

    def __post_init__(self):
        check_fields(self, "actuator")
        if self.motor is not None and not isinstance(self.motor, DCMotor):
            raise UserError(f"actuator.motor: expected a DCMotor or None, got {self.motor!r}")

    def pack(self) -> np.ndarray:
        p = np.zeros(N_ACTUATOR_PARAMS)
        if self.motor is not None:
            m = self.motor
            p[A_MOTOR] = 1.0
            p[A_RESISTANCE], p[A_TORQUE_CONST], p[A_BACK_EMF] = (
                m.resistance_ohm, m.torque_constant_Nm_A, m.back_emf_V_s_rad)
            p[A_GEAR], p[A_EFFICIENCY], p[A_SUPPLY] = m.gear_ratio, m.efficiency, m.supply_voltage_V
        p[A_MAX_WHEEL_SPEED] = self.max_wheel_speed_rad_s
        return p


@njit(cache=True, error_model="numpy")
def clip_torque(tau_cmd_Nm, torque_limit_Nm):
    """(torque clipped to +-limit, SAT_TORQUE if it was clipped else 0)."""
    if tau_cmd_Nm > torque_limit_Nm:
        return torque_limit_Nm, SAT_TORQUE
    if tau_cmd_Nm < -torque_limit_Nm:
        return -torque_limit_Nm, SAT_TORQUE
    return tau_cmd_Nm, 0


@njit(cache=True, error_model="numpy")
def actuate(ap, torque_limit_Nm, tau_cmd_Nm, wheel_speed_rad_s):
    """(applied torque [N m], motor voltage [V], saturation flags) for one wheel."""
    tau, flags = clip_torque(tau_cmd_Nm, torque_limit_Nm)
    voltage = 0.0
    if ap[A_MOTOR] != 0.0:
        gain = ap[A_GEAR] * ap[A_EFFICIENCY] * ap[A_TORQUE_CONST]  # wheel torque per ampere
        emf = ap[A_BACK_EMF] * ap[A_GEAR] * wheel_speed_rad_s
        voltage = ap[A_RESISTANCE] * tau / gain + emf
        v_max = ap[A_SUPPLY]
        if voltage > v_max or voltage < -v_max:
            voltage = v_max if voltage > 0 else -v_max
            tau = gain * (voltage - emf) / ap[A_RESISTANCE]
            flags |= SAT_VOLTAGE
            # beyond the free speed the clipped voltage can brake harder than asked: the
            # torque limit still holds (the voltage follows the torque actually applied)
            tau, again = clip_torque(tau, torque_limit_Nm)
            if again:
                flags |= SAT_TORQUE
                voltage = ap[A_RESISTANCE] * tau / gain + emf
    if abs(wheel_speed_rad_s) >= ap[A_MAX_WHEEL_SPEED] and tau * wheel_speed_rad_s > 0.0:
        tau = 0.0
        flags |= SAT_SPEED
        if ap[A_MOTOR] != 0.0:  # no current: the terminals see the back-EMF alone
            voltage = ap[A_BACK_EMF] * ap[A_GEAR] * wheel_speed_rad_s
    return tau, voltage, flags
