"""The packed layouts shared by every controller kernel.

Parameters, shape (N_CTRL_PARAMS,): the kinematic gains of law (19), N_INNER_GAINS inner-loop
slots from C_G0 whose names and order each kind declares (`registry.InnerGains`: its module
derives a named column constant per slot), how v_c', omega_c' are obtained, the controller's
own model of the robot (a packed RobotParams) and its command shaping. Memory, shape
(N_CTRL_STATE,): what a controller carries from one step to the next.

Kind codes are declared in each kind's module, next to its kernel; registry.py refuses a code
another class has.
"""

from syntrack.robot import N_ROBOT_PARAMS

PAPER_INNER_BANDWIDTH_RAD_S = 10.0  # 1 / T of the paper's synergetic loop (T = 0.1 s)
N_SHAPING_PARAMS = 7  # the command-shaping entries (shaping.py SH_* indices)

DERIVATIVE_ANALYTIC = 0
DERIVATIVE_FINITE_DIFFERENCE = 1
DERIVATIVES = {"analytic": DERIVATIVE_ANALYTIC, "finite-difference": DERIVATIVE_FINITE_DIFFERENCE}

C_K_X, C_K_Y, C_K_THETA = 0, 1, 2
C_G0 = 3  # the first inner-loop slot: slot j of a kind's InnerGains is C_G0 + j
N_INNER_GAINS = 5
C_DERIVATIVE = C_G0 + N_INNER_GAINS
C_MODEL = C_DERIVATIVE + 1
C_SHAPE = C_MODEL + N_ROBOT_PARAMS  # command shaping (shaping.py), N_SHAPING_PARAMS entries
N_CTRL_PARAMS = C_SHAPE + N_SHAPING_PARAMS

S_PREV_V_C, S_PREV_OMEGA_C, S_HAS_PREV = 0, 1, 2  # finite-difference memory
S_INT_V, S_INT_OMEGA = 3, 4  # PI integrators [N m]
S_SHAPED_V, S_SHAPED_OMEGA, S_SHAPED_INIT = 5, 6, 7  # shaped command (v_s, omega_s)
N_CTRL_STATE = 8
