"""A block of the SIMD lane loop's robots (lanes.py) in structure-of-arrays layout: one flat
work array of rows of LANES doubles (W_* rows: state, parameters, per-step results) and one of
the PCG64 torque-noise streams (R_* rows, uint64), filled from the batch's per-robot arrays
before the window (load_blocks) and written back after it (store_blocks).
"""

from __future__ import annotations

import numpy as np

from syntrack.controllers.cascade import C_SYN_T_OMEGA, C_SYN_T_V
from syntrack.controllers.layout import C_K_THETA, C_K_X, C_K_Y, C_MODEL, C_SHAPE
from syntrack.disturbances import (
    D_ENABLED,
    D_FORCE_MEAN,
    D_HALF_WIDTH,
    D_TORQUE_MEAN,
)
from syntrack.divergence import RUNNING
from syntrack.metrics import N_ACC
from syntrack.pcg64 import STREAM_TORQUE_NOISE
from syntrack.results import N_LOG
from syntrack.robot import (
    P_ANGULAR_INERTIA,
    P_CHASSIS_MASS,
    P_COM_OFFSET,
    P_HALF_TRACK,
    P_LINEAR_INERTIA,
    P_MAX_WHEEL_TORQUE,
    P_WHEEL_RADIUS,
)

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
 W_RUNNING, W_OK, W_CODE, W_E_POS,
 # the wheels (advanced lane by lane, only when recorded): angles, the plant's geometry, and
 # the distance the step travelled (the integral of v, written by the SIMD loop)
 W_PHI_R, W_PHI_L, W_HALF_TRACK, W_INV_R, W_TRAVEL) = range(34)
W_ACC = 34  # 2 windows x N_ACC rows
W_LOG = W_ACC + 2 * N_ACC  # N_LOG rows, the step's log row, copied out when recorded
N_W = W_LOG + N_LOG
# rows of a block's PCG64 torque-noise streams (uint64)
R_HI, R_LO, R_INC_HI, R_INC_LO = range(4)


def load_blocks(pp: np.ndarray, cp: np.ndarray, dp: np.ndarray, rng: np.ndarray,
                state: np.ndarray, acc: np.ndarray, cause: np.ndarray) -> tuple[np.ndarray,
                                                                               np.ndarray]:
    """The work arrays of the batch's blocks of LANES robots (the last padded with zeros):
    w (n_blocks, N_W * LANES) float64 and rw (n_blocks, 4 * LANES) uint64, each block's rows
    contiguous. Arguments: the batch's per-robot arrays (scalar_loop.RunMemory, LoopParams,
    results.RunOutcome), leading axis N. Done by numpy, not compiled: the same values (the
    model terms are models.model_terms' single products and quotients) without the compile."""
    n = state.shape[0]
    blocks = -(-n // LANES)
    w = np.zeros((N_W, blocks * LANES))
    rw = np.zeros((4, blocks * LANES), dtype=np.uint64)
    for row, column in ((W_X, 0), (W_Y, 1), (W_THETA, 2), (W_V, 3), (W_OMEGA, 4),
                        (W_PHI_R, 5), (W_PHI_L, 6)):
        w[row, :n] = state[:, column]
    for row, column in ((W_K_X, C_K_X), (W_K_Y, C_K_Y), (W_K_THETA, C_K_THETA), (W_T_V, C_SYN_T_V),
                        (W_T_OMEGA, C_SYN_T_OMEGA)):
        w[row, :n] = cp[:, column]
    model = cp[:, C_MODEL:C_SHAPE]  # the controller's, in RobotParams.pack's layout
    for rows, p in (((W_MCD, W_R, W_M_V, W_M_W), pp), ((W_C_MCD, W_C_R, W_C_M_V, W_C_M_W),
                                                      model)):
        w[rows[0], :n] = p[:, P_CHASSIS_MASS] * p[:, P_COM_OFFSET]
        w[rows[1], :n] = p[:, P_WHEEL_RADIUS]
        w[rows[2], :n] = p[:, P_LINEAR_INERTIA]
        w[rows[3], :n] = p[:, P_ANGULAR_INERTIA]
    w[W_L_OVER_R, :n] = pp[:, P_HALF_TRACK] / pp[:, P_WHEEL_RADIUS]
    w[W_C_R_OVER_L, :n] = model[:, P_WHEEL_RADIUS] / model[:, P_HALF_TRACK]
    w[W_HALF_TRACK, :n] = pp[:, P_HALF_TRACK]
    w[W_INV_R, :n] = 1.0 / pp[:, P_WHEEL_RADIUS]  # as the scalar loop's 1 / R
    w[W_LIMIT, :n] = pp[:, P_MAX_WHEEL_TORQUE]
    w[W_NOISE_ON, :n] = dp[:, D_ENABLED] != 0.0
    for row, column in ((W_FORCE_MEAN, D_FORCE_MEAN), (W_TORQUE_MEAN, D_TORQUE_MEAN),
                        (W_HALF_WIDTH, D_HALF_WIDTH)):
        w[row, :n] = dp[:, column]
    w[W_RUNNING, :n] = cause == RUNNING
    w[W_ACC:W_ACC + 2 * N_ACC, :n] = acc.reshape(n, 2 * N_ACC).T
    rw[:, :n] = rng[:, STREAM_TORQUE_NOISE, :].T  # R_HI .. R_INC_LO: the stream's words
    return _by_block(w, blocks), _by_block(rw, blocks)


def _by_block(rows: np.ndarray, blocks: int) -> np.ndarray:
    """(width, blocks * LANES) -> (blocks, width * LANES), contiguous: block b's rows."""
    out = _aligned(rows.dtype, (blocks, rows.shape[0] * LANES))
    out[...] = rows.reshape(rows.shape[0], blocks, LANES).transpose(1, 0, 2).reshape(blocks, -1)
    return out


def _aligned(dtype, shape: tuple[int, int]) -> np.ndarray:
    """A new array whose rows start on a 64-byte boundary (a cache line), as numba's own arrays."""
    size = shape[0] * shape[1]
    raw = np.zeros(size + 8, dtype=dtype)
    skip = (-raw.ctypes.data % 64) // raw.itemsize
    return raw[skip:skip + size].reshape(shape)


def store_blocks(w: np.ndarray, rw: np.ndarray, rng: np.ndarray, state: np.ndarray,
                 acc: np.ndarray) -> None:
    """The blocks' state, metrics and torque-noise streams (load_blocks' w, rw, advanced)
    back into the batch's arrays."""
    n = state.shape[0]
    rows = w.reshape(w.shape[0], N_W, LANES).transpose(1, 0, 2).reshape(N_W, -1)[:, :n]
    state[:, :5] = rows[W_X:W_OMEGA + 1].T
    state[:, 5] = rows[W_PHI_R]
    state[:, 6] = rows[W_PHI_L]
    acc[...] = rows[W_ACC:W_ACC + 2 * N_ACC].T.reshape(acc.shape)
    words = rw.reshape(rw.shape[0], 4, LANES).transpose(1, 0, 2).reshape(4, -1)[:, :n]
    rng[:, STREAM_TORQUE_NOISE, 0] = words[R_HI]
    rng[:, STREAM_TORQUE_NOISE, 1] = words[R_LO]
