"""numpy's SeedSequence and PCG64 seeding for many seeds at once, in numpy arrays.

A batch of N runs needs N seeds turned into PCG64 states (pcg64.pcg64_streams) and Monte
Carlo needs N run seeds (montecarlo.run_seed) and N sampling streams; numpy builds one
SeedSequence object per seed, about 10 us each. The functions here compute the same words
for all seeds together: `generate_state(entropy, n_words)` is
`SeedSequence(entropy_words).generate_state(n_words, np.uint32)` for each row of a
(N, L) uint32 array of entropy words (L words per seed: rows of one length are hashed
together, as numpy's pool mixing depends on L); `pcg64_states(seeds, spawn_key)` is
`pcg64.pcg64_state` (numpy's `PCG64(SeedSequence(seed, spawn_key))` state words) for many
seeds. Bit-identical to numpy (tests/test_seed_sequence.py checks them against numpy's
own objects over seeds of every length).

The algorithm is numpy's (numpy/random/bit_generator.pyx, after M. O'Neill's seed_seq): a
pool of 4 uint32 words hashed from the entropy words, mixed all-to-all, then cycled out
through a second hash; uint32 arithmetic wraps, as numpy's uint32 arrays do.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

POOL_SIZE = 4
_INIT_A, _MULT_A = 0x43B0D7E5, 0x931E8875
_INIT_B, _MULT_B = 0x8B51F9DD, 0x58F38DED
_MIX_MULT_L, _MIX_MULT_R = np.uint32(0xCA01F9DD), np.uint32(0x4973F715)
_XSHIFT = np.uint32(16)
_M32 = 0xFFFFFFFF
_M64 = (1 << 64) - 1
_M128 = (1 << 128) - 1
_PCG_MULT = 0x2360ED051FC65DA44385DF649FCCF645  # PCG_DEFAULT_MULTIPLIER_128


def int_words(n: int) -> list[int]:
    """numpy's _int_to_uint32_array: the 32-bit words of n >= 0, least significant first
    ([0] for 0)."""
    if n < 0:
        raise ValueError("expected a non-negative integer")
    words = []
    while True:
        words.append(n & _M32)
        n >>= 32
        if n == 0:
            return words


class _HashConst:
    """The running hash constant of numpy's hashmix (it does not depend on the data)."""

    def __init__(self, value: int, mult: int):
        self.value, self.mult = value, mult

    def next(self) -> np.uint32:
        current = self.value
        self.value = (self.value * self.mult) & _M32
        return np.uint32(current), np.uint32(self.value)


def _hashmix(value: np.ndarray, const: _HashConst) -> np.ndarray:
    before, after = const.next()
    value = (value ^ before) * after
    return value ^ (value >> _XSHIFT)


def _mix(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    result = _MIX_MULT_L * x - _MIX_MULT_R * y
    return result ^ (result >> _XSHIFT)


def pool(entropy: np.ndarray) -> np.ndarray:
    """SeedSequence's pool, (N, POOL_SIZE) uint32, of each row of entropy words (N, L)."""
    entropy = np.asarray(entropy, dtype=np.uint32)
    n, length = entropy.shape
    const = _HashConst(_INIT_A, _MULT_A)
    zero = np.zeros(n, dtype=np.uint32)
    with np.errstate(over="ignore"):
        mixer = [_hashmix(entropy[:, i] if i < length else zero, const)
                 for i in range(POOL_SIZE)]
        for i_src in range(POOL_SIZE):
            for i_dst in range(POOL_SIZE):
                if i_src != i_dst:
                    mixer[i_dst] = _mix(mixer[i_dst], _hashmix(mixer[i_src], const))
        for i_src in range(POOL_SIZE, length):
            for i_dst in range(POOL_SIZE):
                mixer[i_dst] = _mix(mixer[i_dst], _hashmix(entropy[:, i_src], const))
    return np.stack(mixer, axis=1)


def generate_state(entropy: np.ndarray, n_words: int) -> np.ndarray:
    """`SeedSequence(row).generate_state(n_words, np.uint32)` of each row of entropy words
    (N, L): shape (N, n_words) uint32."""
    mixed = pool(entropy)
    const = _HashConst(_INIT_B, _MULT_B)
    out = np.empty((mixed.shape[0], n_words), dtype=np.uint32)
    with np.errstate(over="ignore"):
        for i in range(n_words):
            before, after = const.next()
            value = (mixed[:, i % POOL_SIZE] ^ before) * after
            out[:, i] = value ^ (value >> _XSHIFT)
    return out


def entropy_rows(entropies: Sequence[Sequence[int]]) -> dict[int, tuple[list[int], np.ndarray]]:
    """Group entropies (each a sequence of 32-bit words) by length: {length: (indices, (n,
    length) uint32 words)}."""
    groups: dict[int, list[int]] = {}
    for i, words in enumerate(entropies):
        groups.setdefault(len(words), []).append(i)
    return {length: (idx, np.array([entropies[i] for i in idx], dtype=np.uint32))
            for length, idx in groups.items()}


def generate_states(entropies: Sequence[Sequence[int]], n_words: int) -> np.ndarray:
    """generate_state for entropies of any lengths (grouped by length): (N, n_words) uint32."""
    out = np.empty((len(entropies), n_words), dtype=np.uint32)
    for idx, words in entropy_rows(entropies).values():
        out[idx] = generate_state(words, n_words)
    return out


def seed_words(seed: int, spawn_key: int | None = None) -> list[int]:
    """The entropy words SeedSequence(seed[, spawn_key=(spawn_key,)]) hashes: the seed's
    words, padded with zeros to the pool's size when a spawn key follows, then the key's."""
    words = int_words(seed)
    if spawn_key is None:
        return words
    return words + [0] * max(0, POOL_SIZE - len(words)) + int_words(spawn_key)


def pcg64_states(seeds: Sequence[int], spawn_key: int | None = None) -> np.ndarray:
    """numpy's `PCG64(SeedSequence(seed[, spawn_key=(spawn_key,)]))` state of each seed, as
    pcg64.pcg64_state's 4 words (state_hi, state_lo, inc_hi, inc_lo): (N, 4) uint64."""
    words = generate_states([seed_words(s, spawn_key) for s in seeds], 8)
    u64 = words[:, 0::2].astype(np.uint64) | (words[:, 1::2].astype(np.uint64) << np.uint64(32))
    out = np.empty((len(seeds), 4), dtype=np.uint64)
    for i, (s0, s1, s2, s3) in enumerate(u64.tolist()):
        # pcg64_set_seed: srandom_r(state = s0 s1, seq = s2 s3) in 128-bit arithmetic
        init_state, init_seq = (s0 << 64) | s1, (s2 << 64) | s3
        inc = ((init_seq << 1) | 1) & _M128
        state = inc  # one step from state 0
        state = (state + init_state) & _M128
        state = (state * _PCG_MULT + inc) & _M128
        out[i] = (state >> 64, state & _M64, inc >> 64, inc & _M64)
    return out


def first_doubles(states: np.ndarray, k: int) -> np.ndarray:
    """The first k `Generator.random()` draws of each PCG64 state (N, 4) uint64 (as
    pcg64_states gives them): (N, k) float64, each from one 64-bit output (XSL-RR) by
    numpy's (x >> 11) * 2^-53."""
    out = np.empty((states.shape[0], k))
    for i, (hi, lo, inc_hi, inc_lo) in enumerate(states.tolist()):
        state, inc = (hi << 64) | lo, (inc_hi << 64) | inc_lo
        for j in range(k):
            state = (state * _PCG_MULT + inc) & _M128
            high, xored = state >> 64, ((state >> 64) ^ state) & _M64
            rot = high >> 58
            value = ((xored >> rot) | (xored << ((64 - rot) & 63))) & _M64
            out[i, j] = (value >> 11) * (1.0 / 9007199254740992.0)
    return out
