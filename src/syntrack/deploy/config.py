"""The C library's `syn_config_t` from a simulator controller: its fields by name, the values
the numba kernels read (the packed controller row, layout.py), so the C controller gets the
very numbers the simulated one uses.

The names are the C struct's members ("k_x", "model.wheel_radius_m", "shaping.enabled"...);
syntrack_config.h (header.py) and the golden vectors (vectors.py) both write them. What a
scenario sets that the library has no stage for is `not_in_c_library` (export-c refuses it).
"""

from __future__ import annotations

import math

import numpy as np
import tomli_w

from syntrack.controllers import registry
from syntrack.controllers.layout import C_DERIVATIVE, C_K_THETA, C_K_X, C_K_Y, C_MODEL, C_SHAPE
from syntrack.controllers.registry import InnerGains
from syntrack.errors import UserError


def c_ports() -> dict[int, InnerGains]:
    """Each registered kind code the C library implements (its InnerGains declares a c_kind)
    and that declaration, by code; read from the registry when called."""
    return {code: cls.inner_gains for code, cls in sorted(registry.codes().items())
            if cls.inner_gains.c_kind is not None}


def kind_names() -> dict[int, str]:
    """syn_kind_t's enumerator of each kind code with a C port, "SYN_KIND_PI", ..."""
    return {code: g.c_kind for code, g in c_ports().items()}


def inner_gains() -> dict[int, tuple[str, ...]]:
    """The inner-loop slots C_G0.. of each kind with a C port as syn_config_t members
    (InnerGains.c_members; the bounded kind's last slot, its options, is unpacked into two
    members, not listed here)."""
    return {code: g.c_members for code, g in c_ports().items()}


def integer_fields() -> set[str]:
    """The syn_config_t members of integer type (int or an enum), the others syn_real_t."""
    return {"kind", "derivative", "shaping.enabled",
            *(m for g in c_ports().values() for m in g.c_integers)}


DERIVATIVE_NAMES = ("SYN_DERIVATIVE_ANALYTIC", "SYN_DERIVATIVE_FINITE_DIFFERENCE")
MODEL_FIELDS = ("chassis_mass_kg", "com_offset_m", "wheel_radius_m", "half_track_m",
                "linear_inertia_kg", "angular_inertia_kgm2", "max_wheel_torque_Nm",
                "viscous_Nm_s_rad", "coulomb_Nm")  # P_*
SHAPING_FIELDS = ("enabled", "max_speed_m_s", "max_turn_rate_rad_s", "max_accel_m_s2",
                  "max_angular_accel_rad_s2", "bandwidth_rad_s", "max_lateral_accel_m_s2")


def config_fields(controller, dt_s: float, max_wheel_torque_Nm: float) -> dict[str, float]:
    """syn_config_t's members for a simulator controller, dt_s [s] and the output's per-wheel
    torque limit [N m] (the plant robot's, as the simulator applies it); integer members
    (integer_fields()) as floats holding integers."""
    return packed_fields(int(controller.kind), controller.pack(), dt_s, max_wheel_torque_Nm)


def packed_fields(kind: int, cp, dt_s: float, max_wheel_torque_Nm: float) -> dict[str, float]:
    """config_fields from a kind code and a packed controller row, shape (N_CTRL_PARAMS,)."""
    ports = c_ports()
    if kind not in ports:
        names = [k.name for k in registry.kinds() if k.code == kind]
        what = f"{names[0]} (code {kind})" if names else f"code {kind}"
        raise UserError(f"controller.kind: {what} has no C implementation (the C library has "
                        f"{', '.join(g.c_kind for g in ports.values())})")
    cp = np.asarray(cp, dtype=float)
    fields = {"kind": float(kind), "dt_s": float(dt_s), "k_x": cp[C_K_X], "k_y": cp[C_K_Y],
              "k_theta": cp[C_K_THETA], "derivative": cp[C_DERIVATIVE]}
    fields |= ports[kind].c_fields(cp)
    if registry.codes()[kind].produces_torque:
        for j, name in enumerate(MODEL_FIELDS):
            fields[f"model.{name}"] = cp[C_MODEL + j]
    for j, name in enumerate(SHAPING_FIELDS):
        fields[f"shaping.{name}"] = cp[C_SHAPE + j]
    fields["max_wheel_torque_Nm"] = float(max_wheel_torque_Nm)
    return {name: float(value) for name, value in fields.items()}


def of_setup(setup) -> dict[str, float]:
    """config_fields of a scenario's Setup (its controller, dt_s and the plant's torque limit)."""
    return config_fields(setup.controller, setup.scenario.dt_s,
                         setup.plant.robot.max_wheel_torque_Nm)


# The closed loop's stages before and after the controller that the C library does not have
# (its syn_step is the controller, shaping and the torque limit): any [sensor] or [actuator]
# setting of a scenario (the odometry estimate and its noise, the control delay, the DC motor,
# the wheel-speed limit) is a stage the header cannot carry.
NOT_IN_C_LIBRARY = ("sensor", "actuator")


def not_in_c_library(scenario) -> list[str]:
    """Each `KEY = VALUE` (TOML) of a scenario that sets a stage the C library lacks: the keys
    of NOT_IN_C_LIBRARY's tables that differ from their defaults, in table order."""
    out = []
    for name in NOT_IN_C_LIBRARY:
        table = getattr(scenario, name)
        default = type(table)()
        for key in type(table).model_fields:
            value = getattr(table, key)
            if value != getattr(default, key):
                out.append(f"{name}.{key} = {tomli_w.dumps({'v': value})[4:].strip()}")
    return out


def c_number(value: float) -> str:
    """A C99 literal of a double, exact (shortest repr), INFINITY for inf."""
    if math.isinf(value):
        return "INFINITY" if value > 0 else "-INFINITY"
    text = repr(float(value))
    return text if any(ch in text for ch in ".eE") else text + ".0"
