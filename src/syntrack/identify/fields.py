"""From eq. 9's combinations to the robot's fields, and the scenario fragment that carries
them (identified.toml).

Eq. 9 holds the robot only through R, l (kinematics, the rolling constraint) and M_v, m_c d,
M_w. The fields are solved from them with the wheels' own terms fixed at the prior (no log of
v, omega and the torques can tell a wheel's mass or inertia from the chassis'):

    mass_kg              = M_v - 2 I_w / R^2
    com_offset_m         = m_c d / (m - 2 m_w)
    chassis_inertia_kgm2 = M_w - m_c d^2 - 2 m_w l^2 - 2 I_m - 2 l^2 I_w / R^2

so RobotParams of these fields gives back exactly the identified combinations. m_c d is the
omega channel's ((R/l) m_c d): the v channel's omega^2 term is where unmodelled drag that grows
with omega^2 (casters, tyre scrub) lands; the v channel's value is reported as a check.
"""

from __future__ import annotations

import math

from syntrack.errors import UserError
from syntrack.robot import RobotParams

# the physical fields of RobotParams that eq. 9 involves (max_wheel_torque_Nm is a limit)
ROBOT_FIELDS = ("mass_kg", "wheel_mass_kg", "chassis_inertia_kgm2", "wheel_inertia_kgm2",
                "wheel_diameter_inertia_kgm2", "com_offset_m", "wheel_radius_m", "half_track_m")
FROM_DYNAMICS = ("mass_kg", "chassis_inertia_kgm2", "com_offset_m")
FROM_ROLLING = ("wheel_radius_m", "half_track_m")
FIXED_WHY = ("eq. 9 holds a wheel's mass and inertia only inside M_v and "
             "M_omega, together with the chassis'")
TABLES = ("robot", "controller.model")


def robot_fields(prior: RobotParams, radius_m: float, half_track_m: float,
                 combos: dict[str, float]) -> dict[str, float]:
    """The fields (ROBOT_FIELDS) that give R, l and the combinations (dynamics.COMBINATIONS:
    R M_v, (R/l) M_omega, (R/l) m_c d), the wheels' terms at the prior."""
    r, half = radius_m, half_track_m
    m_w, i_w, i_m = prior.wheel_mass_kg, prior.wheel_inertia_kgm2, prior.wheel_diameter_inertia_kgm2
    m_v = combos["R_M_v_kgm"] / r
    m_omega = combos["R_over_l_M_omega_kgm"] * half / r
    mcd = combos["R_over_l_mcd_kg"] * half / r
    mass = m_v - 2.0 * i_w / (r * r)
    d = mcd / (mass - 2.0 * m_w)
    inertia = (m_omega - (mass - 2.0 * m_w) * d * d - 2.0 * m_w * half * half - 2.0 * i_m
               - 2.0 * half * half * i_w / (r * r))
    return {"mass_kg": mass, "wheel_mass_kg": m_w, "chassis_inertia_kgm2": inertia,
            "wheel_inertia_kgm2": i_w, "wheel_diameter_inertia_kgm2": i_m, "com_offset_m": d,
            "wheel_radius_m": r, "half_track_m": half}


def identified_robot(prior: RobotParams, values: dict[str, float]) -> RobotParams:
    """The prior with these fields; an impossible robot (a field the data puts below zero,
    as m_c d from a robot whose centre of mass is behind the axle): one UserError line."""
    for name in FROM_DYNAMICS:
        if not (math.isfinite(values[name]) and values[name] > 0):
            raise UserError(f"identify: the data gives {name} = {values[name]:.4g}, which no "
                            f"[robot] can hold (it must be > 0); the model of eq. 9 does not fit"
                            " these logs: check the torque signs and units and the wheel order")
    return prior.replace(**values)


def _toml_number(value: float) -> str:
    return repr(float(value))


def fragment_toml(values: dict[str, float], identified: dict[str, bool], notes: dict[str, str],
                  header: str) -> str:
    """identified.toml: [robot] and [controller.model] with every ROBOT_FIELDS field, each
    followed by a comment: identified from what, or fixed at the prior and why. `header`:
    comment lines (without '#') at the top."""
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]
    for table in TABLES:
        lines += ["", f"[{table}]"]
        for name in ROBOT_FIELDS:
            what = "identified" if identified[name] else "fixed at the prior"
            lines.append(f"{name} = {_toml_number(values[name])}  # {what}: {notes[name]}")
    return "\n".join(lines) + "\n"


def field_notes(rolling_identified: bool) -> dict[str, str]:
    """Each field's comment in identified.toml."""
    rolling = ("the rolling constraint (wheel speeds against v, omega)" if rolling_identified
               else "the logs have no wheel speeds, so R and l cannot be told apart from the "
               "masses (eq. 9 holds them only in R M_v and (R/l) M_omega)")
    notes = {name: FIXED_WHY for name in ROBOT_FIELDS}
    notes.update({name: rolling for name in FROM_ROLLING})
    notes["mass_kg"] = "from R M_v (M_v = m + 2 I_w / R^2)"
    notes["com_offset_m"] = "from (R/l) m_c d, the omega channel"
    notes["chassis_inertia_kgm2"] = "from (R/l) M_omega (M_omega = I_c + m_c d^2 + 2 m_w l^2 + " \
        "2 I_m + 2 l^2 I_w / R^2)"
    return notes
