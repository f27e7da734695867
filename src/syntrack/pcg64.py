"""numpy's PCG64 bit generator, re-implemented as numba kernels over a 4-word state.

Each simulated robot carries its own stream, so run i of a batch draws exactly what the same
run draws alone, on any thread. The stream is bit-identical to
`numpy.random.Generator(numpy.random.PCG64(seed)).random()` (tested), so a seed means the same
thing inside and outside the compiled loop.

State layout, shape (4,) uint64: (state_hi, state_lo, inc_hi, inc_lo).

Each random source of a robot has its own stream, so that turning one source on or off never
changes what another draws: `pcg64_streams(seed)` has shape (N_STREAMS, 4), row
STREAM_TORQUE_NOISE is `PCG64(seed)` itself (the torque noise draws what it always drew) and
row STREAM_SENSORS is `PCG64(SeedSequence(seed, spawn_key=(STREAM_SENSORS,)))`, a child of
the same seed (numpy's recipe for independent streams).
"""

from __future__ import annotations

import numpy as np
from numba import njit

_M32 = np.uint64(0xFFFFFFFF)
_S32 = np.uint64(32)
_S11 = np.uint64(11)
_S58 = np.uint64(58)
_S63 = np.uint64(63)
_S64 = np.uint64(64)
_ONE = np.uint64(1)
_ZERO = np.uint64(0)
_MULT_HI = np.uint64(0x2360ED051FC65DA4)  # PCG_DEFAULT_MULTIPLIER_128, high word
_MULT_LO = np.uint64(0x4385DF649FCCF645)
_TWO_POW_M53 = 1.0 / 9007199254740992.0


# A run's random sources, each its own stream of its seed: the rows of a robot's stream array
# in the kernels, and the SeedSequence spawn key each row is seeded from (None: the seed itself).
STREAM_TORQUE_NOISE = 0
STREAM_SENSORS = 1
N_STREAMS = 2
SPAWN_KEYS = (None, 2)
SAMPLING_SPAWN_KEY = 1  # Monte Carlo's sampled values (montecarlo.sample_values), drawn in numpy


def pcg64_state(seed: int, stream: int = STREAM_TORQUE_NOISE) -> np.ndarray:
    """The 4-word state of stream `stream` of a seed: `numpy.random.PCG64(seed)` (seeded
    through SeedSequence) for the torque noise, `PCG64(SeedSequence(seed, spawn_key=(key,)))`
    with key = SPAWN_KEYS[stream] for the others."""
    key = SPAWN_KEYS[stream]
    seq = seed if key is None else np.random.SeedSequence(seed, spawn_key=(key,))
    st = np.random.PCG64(seq).state["state"]
    mask = (1 << 64) - 1
    s, inc = int(st["state"]), int(st["inc"])
    return np.array([s >> 64, s & mask, inc >> 64, inc & mask], dtype=np.uint64)


def pcg64_streams(seed: int) -> np.ndarray:
    """One robot's streams, shape (N_STREAMS, 4) uint64: row i is `pcg64_state(seed, i)`."""
    return np.stack([pcg64_state(seed, i) for i in range(N_STREAMS)])


@njit(cache=True, error_model="numpy")
def _mulhi64(a, b):
    """High 64 bits of the 128-bit product of two uint64."""
    a0 = a & _M32
    a1 = a >> _S32
    b0 = b & _M32
    b1 = b >> _S32
    p00 = a0 * b0
    p01 = a0 * b1
    p10 = a1 * b0
    p11 = a1 * b1
    mid = (p00 >> _S32) + (p01 & _M32) + (p10 & _M32)
    return p11 + (p01 >> _S32) + (p10 >> _S32) + (mid >> _S32)


@njit(cache=True, error_model="numpy")
def pcg64_next_uint64(st):
    """Advance the state in place (LCG step mod 2^128) and return the XSL-RR output."""
    new_hi, new_lo, out = pcg64_step(st[0], st[1], st[2], st[3])
    st[0] = new_hi
    st[1] = new_lo
    return out


@njit(cache=True, error_model="numpy")
def pcg64_step(hi, lo, inc_hi, inc_lo):
    """pcg64_next_uint64 on the state's four words: (new state_hi, new state_lo, output);
    scalars, for the SIMD lanes (lanes.py)."""
    new_lo = lo * _MULT_LO
    new_hi = _mulhi64(lo, _MULT_LO) + lo * _MULT_HI + hi * _MULT_LO
    sum_lo = new_lo + inc_lo
    # the carry out of that sum, from the bits (a compare would become llvm.uadd.with.overflow,
    # which the loop vectoriser cannot widen)
    carry = ((new_lo & inc_lo) | ((new_lo | inc_lo) & ~sum_lo)) >> _S63
    new_hi = new_hi + inc_hi + carry
    xored = new_hi ^ sum_lo
    rot = new_hi >> _S58
    return new_hi, sum_lo, (xored >> rot) | (xored << ((_S64 - rot) & _S63))


@njit(cache=True, error_model="numpy")
def uint64_to_unit(u):
    """A double in [0, 1) from one 64-bit draw, as numpy's `Generator.random()` makes it."""
    return np.float64(u >> _S11) * _TWO_POW_M53


@njit(cache=True, error_model="numpy")
def pcg64_next_double(st):
    """A double in [0, 1), as numpy's `Generator.random()` makes it from one 64-bit draw."""
    return uint64_to_unit(pcg64_next_uint64(st))
