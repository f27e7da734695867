"""Kind codes of the built-in controllers and the packed layouts shared by every controller
kernel (a new controller declares its code in its own module; registry.py refuses a code
another class has).

Parameters, shape (N_CTRL_PARAMS,): the kinematic gains of law (19), inner-loop gains
whose meaning depends on the kind, how v_c', omega_c' are obtained, the controller's own
model of the robot (a packed RobotParams) and its command shaping. Memory, shape
(N_CTRL_STATE,): what a controller carries from one step to the next.
"""

from syntrack.robot import N_ROBOT_PARAMS

PAPER_INNER_BANDWIDTH_RAD_S = 10.0  # 1 / T of the paper's synergetic loop (T = 0.1 s)
N_SHAPING_PARAMS = 7  # the command-shaping entries (shaping.py SH_* indices)

CTRL_KINEMATIC = 0  # law (19) alone: drives the kinematic plant
CTRL_CASCADE_SYNERGETIC = 1  # the paper's inner loop, eq. (25)
CTRL_CASCADE_PI = 2  # PI velocity loops with anti-windup
CTRL_CASCADE_COMPUTED_TORQUE = 3  # backstepping computed torque (Fierro & Lewis)
CTRL_CASCADE_SMC = 4  # sliding mode with a boundary layer

DERIVATIVE_ANALYTIC = 0
DERIVATIVE_FINITE_DIFFERENCE = 1
DERIVATIVES = {"analytic": DERIVATIVE_ANALYTIC, "finite-difference": DERIVATIVE_FINITE_DIFFERENCE}

C_K_X, C_K_Y, C_K_THETA = 0, 1, 2
C_G0, C_G1, C_G2, C_G3, C_G4 = 3, 4, 5, 6, 7  # inner-loop gains (see each controller's pack)
C_T_V = C_G0  # the first inner-loop gain: the synergetic T_v [s], then T_omega
C_DERIVATIVE = 8
C_MODEL = 9
C_SHAPE = C_MODEL + N_ROBOT_PARAMS  # command shaping (shaping.py), N_SHAPING_PARAMS entries
N_CTRL_PARAMS = C_SHAPE + N_SHAPING_PARAMS

S_PREV_V_C, S_PREV_OMEGA_C, S_HAS_PREV = 0, 1, 2  # finite-difference memory
S_INT_V, S_INT_OMEGA = 3, 4  # PI integrators [N m]
S_SHAPED_V, S_SHAPED_OMEGA, S_SHAPED_INIT = 5, 6, 7  # shaped command (v_s, omega_s)
N_CTRL_STATE = 8
