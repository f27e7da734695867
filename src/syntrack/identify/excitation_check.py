"""The excitation check: data too poor to identify from is refused, before any estimate, in
one line that says what is missing and how to get better data.

Each combination needs its regressor to move, and apart from the others: the yaw rate (the
omega^2 term and the omega channel), v omega (the (R/l) m_c d term), and both torques (R M_v
and (R/l) M_omega). Measured over the samples that would be fitted: the 95th percentiles of
|omega| and |v omega|, the 5-95 percentile ranges of tau_v and tau_omega, and each channel's
condition number (of the normal matrix with scaled columns: how far the regressors are from
collinear; a circle at constant speed makes omega^2 a constant, the bias's twin).
"""

from __future__ import annotations

import numpy as np

from syntrack.errors import UserError

MIN_OMEGA_P95_RAD_S = 0.2
MIN_V_OMEGA_P95_M_S2 = 0.05
MIN_TORQUE_RANGE_NM = 0.2  # tau_v and tau_omega, the 5-95 percentile range
MAX_CONDITION = 1e4
FIX = ("run `syntrack identify --excitation SCENARIO --out DIR` to get a reference that "
       "excites yaw rate, v omega and both torques within the robot's limits, drive the robot "
       "along it and identify from that log")


def excitation(terms: dict[str, np.ndarray]) -> dict[str, float]:
    """The measures over pooled fitted intervals: terms holds (m,) arrays of omega_rad_s,
    v_omega_m_rad_s2, tau_v_Nm, tau_omega_Nm."""
    def span(x):
        return float(np.percentile(x, 95) - np.percentile(x, 5)) if x.size else 0.0

    def p95(x):
        return float(np.percentile(np.abs(x), 95)) if x.size else 0.0

    return {"omega_p95_rad_s": p95(terms["omega_rad_s"]),
            "v_omega_p95_m_s2": p95(terms["v_omega_m_rad_s2"]),
            "tau_v_range_Nm": span(terms["tau_v_Nm"]),
            "tau_omega_range_Nm": span(terms["tau_omega_Nm"])}


def check_excitation(measures: dict[str, float], conditions: dict[str, float],
                     sources: str) -> None:
    """One UserError line (with FIX) for the first measure below its minimum, or a channel
    whose condition number exceeds MAX_CONDITION; nothing when the data will do."""
    limits = (("omega_p95_rad_s", MIN_OMEGA_P95_RAD_S, "95th percentile of |omega|", "rad/s"),
              ("v_omega_p95_m_s2", MIN_V_OMEGA_P95_M_S2, "95th percentile of |v omega|",
               "m/s^2"),
              ("tau_v_range_Nm", MIN_TORQUE_RANGE_NM, "range of tau_R + tau_L", "N m"),
              ("tau_omega_range_Nm", MIN_TORQUE_RANGE_NM, "range of tau_R - tau_L", "N m"))
    for key, minimum, what, unit in limits:
        if not measures[key] >= minimum:
            raise UserError(f"identify: {sources} excite the robot too little to identify it: "
                            f"the {what} is {measures[key]:.3g} {unit} (needs >= {minimum:g}); "
                            + FIX)
    for channel, value in conditions.items():
        if not value <= MAX_CONDITION:
            raise UserError(f"identify: {sources} cannot separate the {channel} channel's terms "
                            f"(condition number {value:.3g}, needs <= {MAX_CONDITION:g}: the "
                            "regressors move together); " + FIX)
