"""ctypes binding of the C library (c/ in the source checkout), double or float build.

`library(precision)` builds the shared library with `make -C c shared` (make checks the
sources' times, so this is quick once built) and loads it; `CController` wraps one
`syn_controller_t`. The structures mirror c/include/syntrack.h member for member: syn_config_t's
from the same declaration the C header's gain structs are generated from (c_kinds.py).
"""

from __future__ import annotations

import ctypes
import functools
import shutil
import subprocess

import numpy as np

from syntrack.deploy.c_kinds import tables
from syntrack.deploy.c_tables import C_DIR
from syntrack.deploy.config import MODEL_FIELDS, SHAPING_FIELDS, integer_fields
from syntrack.errors import UserError

PRECISIONS = {"double": ctypes.c_double, "float": ctypes.c_float}
SYN_OK = 0


def _members(real, names, group: str = ""):
    """ctypes fields of syn_config_t members: c_int for integer_fields(), else the real type."""
    integers = integer_fields()
    return [(name, ctypes.c_int if f"{group}{name}" in integers else real)
            for name in names]


def _struct(name: str, fields):
    return type(name, (ctypes.Structure,), {"_fields_": fields})


def _structs(real):
    """The ctypes structures; syn_config_t's from deploy/config.py's fields and the kinds'
    gain structs (c_kinds.tables(), what syntrack_kinds.h declares)."""
    gains = [(group, _struct(f"{group}_gains", _members(real, [g.name for g in members],
                                                        f"{group}.")))
             for group, members in tables().groups.items()]
    Config = _struct("Config", [
        *_members(real, ("kind", "dt_s", "k_x", "k_y", "k_theta", "derivative")), *gains,
        ("model", _struct("Model", _members(real, MODEL_FIELDS, "model."))),
        ("shaping", _struct("Shaping", _members(real, SHAPING_FIELDS, "shaping."))),
        ("max_wheel_torque_Nm", real)])

    class Reference(ctypes.Structure):
        _fields_ = [(name, real) for name in (
            "x_m", "y_m", "theta_rad", "v_m_s", "omega_rad_s", "dv_m_s2", "domega_rad_s2")]

    class Measurement(ctypes.Structure):
        _fields_ = [(name, real) for name in (
            "x_m", "y_m", "theta_rad", "v_m_s", "omega_rad_s")]

    class Output(ctypes.Structure):
        _fields_ = [(name, real) for name in (
            "tau_right_Nm", "tau_left_Nm", "tau_right_cmd_Nm", "tau_left_cmd_Nm", "v_c_m_s",
            "omega_c_rad_s", "e_x_m", "e_y_m", "e_theta_rad", "lyapunov")] + [
            ("saturated", ctypes.c_uint)]

    class Memory(ctypes.Structure):
        _fields_ = [("prev_v_c_m_s", real), ("prev_omega_c_rad_s", real),
                    ("has_prev", ctypes.c_int), ("int_v_Nm", real), ("int_omega_Nm", real),
                    ("shaped_v_m_s", real), ("shaped_omega_rad_s", real),
                    ("shaped_init", ctypes.c_int)]

    class Controller(ctypes.Structure):
        _fields_ = [("config", Config), ("memory", Memory),
                    ("initialised", ctypes.c_uint)]

    return Config, Reference, Measurement, Output, Controller


@functools.cache
def library(precision: str):
    """(the loaded library, its structure classes) for "double" or "float"."""
    if precision not in PRECISIONS:
        raise UserError(f"controller_impl: precision {precision!r} is not one of "
                        f"{', '.join(PRECISIONS)}")
    if not (C_DIR / "include" / "syntrack.h").is_file():
        raise UserError(f"controller_impl: the C library's sources are not at {C_DIR} (software "
                        "in the loop needs a source checkout of syntrack)")
    if shutil.which("make") is None:
        raise UserError("controller_impl: building the C library needs `make` and a C compiler")
    path = C_DIR / "build" / precision / "libsyntrack.so"
    done = subprocess.run(["make", "-s", "-C", str(C_DIR), f"build/{precision}/libsyntrack.so"],
                          capture_output=True, text=True)
    if done.returncode != 0 or not path.is_file():
        first = (done.stderr or done.stdout).strip().splitlines()[:1]
        raise UserError(f"controller_impl: building the C library failed: "
                        f"{first[0] if first else 'no output'}")
    lib = ctypes.CDLL(str(path))
    structs = _structs(PRECISIONS[precision])
    config, reference, measurement, output, controller = structs
    lib.syn_init.argtypes = [ctypes.POINTER(controller), ctypes.POINTER(config)]
    lib.syn_init.restype = ctypes.c_int
    lib.syn_step.argtypes = [ctypes.POINTER(controller), ctypes.POINTER(reference),
                             ctypes.POINTER(measurement), ctypes.POINTER(output)]
    lib.syn_step.restype = ctypes.c_int
    lib.syn_status_name.argtypes = [ctypes.c_int]
    lib.syn_status_name.restype = ctypes.c_char_p
    return lib, structs


def _set(struct, member: str, value: float) -> None:
    *path, last = member.split(".")
    for part in path:
        struct = getattr(struct, part)
    kind = dict(struct._fields_)[last]
    setattr(struct, last, int(value) if kind is ctypes.c_int else value)


class CController:
    """One C controller (syn_controller_t) of a precision, configured by member name
    (deploy/config.py's fields); `step` runs syn_step on 7 reference and 5 state values.
    `inputs` is a numpy view of the reference and measurement structures (12 reals, in their
    member order: what `step` fills), for callers that fill it in one assignment."""

    def __init__(self, fields: dict[str, float], precision: str = "double"):
        self.lib, (Config, Reference, Measurement, Output, Controller) = library(precision)
        self.config = Config()
        for member, value in fields.items():
            _set(self.config, member, value)
        self.controller = Controller()
        self.output = Output()
        status = self.lib.syn_init(ctypes.byref(self.controller), ctypes.byref(self.config))
        if status != SYN_OK:
            raise UserError(f"controller: the C library refuses the config: "
                            f"{self.status_name(status)}")
        real = np.float32 if precision == "float" else np.float64
        self.inputs = np.empty(12, dtype=real)  # reference (7) then measurement (5)
        self.reference = Reference.from_buffer(self.inputs)
        self.measurement = Measurement.from_buffer(self.inputs, 7 * self.inputs.itemsize)
        self._syn_step = self.lib.syn_step
        self._args = (ctypes.byref(self.controller), ctypes.byref(self.reference),
                      ctypes.byref(self.measurement), ctypes.byref(self.output))

    def status_name(self, status: int) -> str:
        return self.lib.syn_status_name(status).decode()

    def step(self, x_r, y_r, theta_r, v_r, omega_r, dv_r, domega_r, x, y, theta, v,
             omega) -> int:
        """syn_step; returns the status, the results in self.output."""
        self.inputs[:] = (x_r, y_r, theta_r, v_r, omega_r, dv_r, domega_r, x, y, theta, v,
                          omega)
        return self._syn_step(*self._args)

    def step_inputs(self) -> int:
        """syn_step on what `inputs` holds."""
        return self._syn_step(*self._args)
