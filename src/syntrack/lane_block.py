"""A block of the SIMD lane loop's robots (lanes.py) in structure-of-arrays layout: one flat
work array of rows of LANES doubles (W_* rows: state, parameters, per-step results) and one of
the PCG64 torque-noise streams (R_* rows, uint64), filled from the batch's per-robot arrays
before the block's window and written back after it.
"""

from __future__ import annotations

from numba import njit

from syntrack.controllers.layout import C_G0, C_G1, C_K_THETA, C_K_X, C_K_Y, C_MODEL, C_SHAPE
from syntrack.disturbances import (
    D_ENABLED,
    D_FORCE_MEAN,
    D_HALF_WIDTH,
    D_TORQUE_MEAN,
)
from syntrack.metrics import N_ACC
from syntrack.models import model_terms
from syntrack.pcg64 import STREAM_TORQUE_NOISE
from syntrack.results import N_LOG
from syntrack.robot import P_HALF_TRACK, P_MAX_WHEEL_TORQUE
from syntrack.simulate import RUNNING

# robots per block, the stride of the work array's rows; the lane loop runs over the block's
# robots (fewer in the last block), a trip count LLVM does not know, so that it vectorises
# with a run-time alias check (a known count under 16 would forbid that check, and with it
# the vectorisation: measured in the machine code)
LANES = 32

# Rows of a block's work array (each LANES doubles): state, parameters, per-step results.
(W_X, W_Y, W_THETA, W_V, W_OMEGA,
 W_K_X, W_K_Y, W_K_THETA, W_T_V, W_T_OMEGA,
 W_MCD, W_R, W_L_OVER_R, W_M_V, W_M_W,  # the plant's model terms
 W_C_MCD, W_C_R, W_C_R_OVER_L, W_C_M_V, W_C_M_W,  # the controller's model
 W_LIMIT, W_NOISE_ON, W_FORCE_MEAN, W_TORQUE_MEAN, W_HALF_WIDTH,
 W_RUNNING, W_OK, W_CODE, W_E_POS) = range(29)
W_ACC = 29  # 2 windows x N_ACC rows
W_LOG = W_ACC + 2 * N_ACC  # N_LOG rows, the step's log row, copied out when recorded
N_W = W_LOG + N_LOG
# rows of a block's PCG64 torque-noise streams (uint64)
R_HI, R_LO, R_INC_HI, R_INC_LO = range(4)



@njit(cache=True, error_model="numpy")
def load_block(i0, n, pp, cp, dp, rng, state, acc, cause, w, rw):
    """Fill the work arrays of the block of robots i0 .. min(n, i0 + LANES) - 1."""
    L = LANES
    for j in range(min(L, n - i0)):
        i = i0 + j
        w[W_X * L + j] = state[i, 0]
        w[W_Y * L + j] = state[i, 1]
        w[W_THETA * L + j] = state[i, 2]
        w[W_V * L + j] = state[i, 3]
        w[W_OMEGA * L + j] = state[i, 4]
        w[W_K_X * L + j] = cp[i, C_K_X]
        w[W_K_Y * L + j] = cp[i, C_K_Y]
        w[W_K_THETA * L + j] = cp[i, C_K_THETA]
        w[W_T_V * L + j] = cp[i, C_G0]
        w[W_T_OMEGA * L + j] = cp[i, C_G1]
        mcd, r, l_over_r, m_v, m_w = model_terms(pp[i])
        w[W_MCD * L + j], w[W_R * L + j], w[W_L_OVER_R * L + j] = mcd, r, l_over_r
        w[W_M_V * L + j], w[W_M_W * L + j] = m_v, m_w
        model = cp[i, C_MODEL:C_SHAPE]
        mcd, r, l_over_r, m_v, m_w = model_terms(model)
        w[W_C_MCD * L + j], w[W_C_R * L + j] = mcd, r
        w[W_C_R_OVER_L * L + j] = r / model[P_HALF_TRACK]
        w[W_C_M_V * L + j], w[W_C_M_W * L + j] = m_v, m_w
        w[W_LIMIT * L + j] = pp[i, P_MAX_WHEEL_TORQUE]
        w[W_NOISE_ON * L + j] = 1.0 if dp[i, D_ENABLED] != 0.0 else 0.0
        w[W_FORCE_MEAN * L + j] = dp[i, D_FORCE_MEAN]
        w[W_TORQUE_MEAN * L + j] = dp[i, D_TORQUE_MEAN]
        w[W_HALF_WIDTH * L + j] = dp[i, D_HALF_WIDTH]
        w[W_RUNNING * L + j] = 1.0 if cause[i] == RUNNING else 0.0
        for a in range(2 * N_ACC):
            w[(W_ACC + a) * L + j] = acc[i, a // N_ACC, a % N_ACC]
        st = rng[i, STREAM_TORQUE_NOISE]
        rw[R_HI * L + j], rw[R_LO * L + j] = st[0], st[1]
        rw[R_INC_HI * L + j], rw[R_INC_LO * L + j] = st[2], st[3]


@njit(cache=True, error_model="numpy")
def store_block(i0, n, w, rw, rng, state, acc):
    """The block's state, metrics and torque-noise streams back into the batch's arrays."""
    L = LANES
    for j in range(min(L, n - i0)):
        i = i0 + j
        state[i, 0] = w[W_X * L + j]
        state[i, 1] = w[W_Y * L + j]
        state[i, 2] = w[W_THETA * L + j]
        state[i, 3] = w[W_V * L + j]
        state[i, 4] = w[W_OMEGA * L + j]
        for a in range(2 * N_ACC):
            acc[i, a // N_ACC, a % N_ACC] = w[(W_ACC + a) * L + j]
        rng[i, STREAM_TORQUE_NOISE, 0] = rw[R_HI * L + j]
        rng[i, STREAM_TORQUE_NOISE, 1] = rw[R_LO * L + j]
