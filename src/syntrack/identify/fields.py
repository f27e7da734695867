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

Wheel friction (`--friction`): each channel estimates the same per-wheel b and c (dynamics.py:
the v channel sees b (phi'_R + phi'_L) + c (sign phi'_R + sign phi'_L), the omega channel b
(phi'_R - phi'_L) + c (sign phi'_R - sign phi'_L)). The fields viscous_Nm_s_rad = b and
coulomb_Nm = c are the two channels' values weighted by their inverse bootstrap variances
(combined_friction), so that a channel that cannot see a term (a robot that never reverses:
the v channel's sign sum is the constant 2, the environment's) hardly counts. A value below 0
(no friction found) is written as 0, RobotParams' floor.
"""

from __future__ import annotations

import math

import numpy as np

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
# each friction field (robot.FRICTION_FIELDS) and its estimates from the v and omega channels
FRICTION_CHANNELS = {"viscous_Nm_s_rad": ("viscous_v_Nm_s_rad", "viscous_omega_Nm_s_rad"),
                     "coulomb_Nm": ("coulomb_v_Nm", "coulomb_omega_Nm")}
FRICTION_NOTE = ("per wheel, from both channels' wheel friction terms weighted by their "
                 "inverse bootstrap variances (a fit below 0, no friction found, is written as "
                 "0; report.json's friction has each channel's)")


def combined_friction(estimates: dict, stds: dict, draws: dict) -> tuple[dict, dict]:
    """({field: value}, {field: std}) of the friction fields fitted (FRICTION_CHANNELS whose
    channel estimates are in `estimates`): the channels' inverse-variance weighted mean
    (stds: the channels' bootstrap deviations), its deviation over the bootstrap draws
    ({quantity: (draws,)}) with the same weights. Not clipped at 0."""
    values, spreads = {}, {}
    for name, (v, w) in FRICTION_CHANNELS.items():
        if v not in estimates:
            continue
        weight_v, weight_w = 1.0 / stds[v] ** 2, 1.0 / stds[w] ** 2
        share = weight_v / (weight_v + weight_w)
        values[name] = share * estimates[v] + (1.0 - share) * estimates[w]
        mixed = share * draws[v] + (1.0 - share) * draws[w]
        spreads[name] = float(np.nanstd(mixed, ddof=1))
    return values, spreads


def friction_fields(estimates: dict) -> dict[str, float]:
    """The friction fields in `estimates` as RobotParams takes them: at least 0."""
    return {name: max(0.0, float(estimates[name])) for name in FRICTION_CHANNELS
            if name in estimates}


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
    """identified.toml: [robot] and [controller.model] with each field of `values` (every
    ROBOT_FIELDS field, and the friction fields where fitted), in its order, each followed
    by a comment: identified from what, or fixed at the prior and why. `header`: comment
    lines (without '#') at the top."""
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]
    for table in TABLES:
        lines += ["", f"[{table}]"]
        for name in values:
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
    notes.update({name: FRICTION_NOTE for name in FRICTION_CHANNELS})
    return notes
