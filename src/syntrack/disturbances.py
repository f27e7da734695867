"""Disturbances, seeded and reproducible: the paper's torque noise and its periodic slips.

Torque noise (Sec. IV): d1 = mean_1 + U(-w, w) [N] on the v channel and d2 = mean_2 + U(-w, w)
[N m] on the omega channel, drawn once per control step from the robot's torque-noise stream
(pcg64.STREAM_TORQUE_NOISE: d1 first, then d2, each as numpy's `uniform(mean - w, mean + w)`)
and held over the step.
Slips: pose jumps (dx, dy) applied at the step boundary nearest at or after each time
first_s + j period_s that falls before the end of the run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from syntrack.constraints import FINITE, FLAG, NON_NEGATIVE, POSITIVE, check_fields, ruled
from syntrack.pcg64 import pcg64_next_double

# Packed torque-noise parameters, shape (N_NOISE_PARAMS,).
D_ENABLED, D_FORCE_MEAN, D_TORQUE_MEAN, D_HALF_WIDTH = 0, 1, 2, 3
N_NOISE_PARAMS = 4


# Plausible ranges, wide on purpose: a disturbance is a stimulus, and the MuJoCo tests drive
# the engine's blow-up warnings (mjMAXVAL, 1e10) with a 1e9 N m torque and a 1e11 m slip.
BLOW_UP = 1e10  # [N], [N m]: |mean| and half-width of the torque noise
SLIP_BLOW_UP_M = 1e12


@dataclass(frozen=True)
class TorqueNoise:
    """Uniform torque noise around a bias, the paper's d1 = -1 + U(-2, 2), d2 = 1 + U(-2, 2)."""

    enabled: bool = ruled(True, FLAG)
    force_mean_N: float = ruled(-1.0, FINITE.within(-BLOW_UP, BLOW_UP, "N"))
    torque_mean_Nm: float = ruled(1.0, FINITE.within(-BLOW_UP, BLOW_UP, "N m"))
    half_width: float = ruled(2.0, NON_NEGATIVE.within(0, BLOW_UP, "N and N m"))

    def __post_init__(self):
        check_fields(self, "disturbance.torque_noise")

    def pack(self) -> np.ndarray:
        return np.array(
            [float(self.enabled), self.force_mean_N, self.torque_mean_Nm, self.half_width]
        )


@dataclass(frozen=True)
class Slips:
    """Periodic pose jumps: (dx_m, dy_m) at first_s, first_s + period_s, ... before the end."""

    enabled: bool = ruled(True, FLAG)
    first_s: float = ruled(4.0, NON_NEGATIVE.within(0, 1e9, "s"))
    period_s: float = ruled(8.0, POSITIVE.within(1e-6, 1e9, "s"))
    dx_m: float = ruled(0.5, FINITE.within(-SLIP_BLOW_UP_M, SLIP_BLOW_UP_M, "m"))
    dy_m: float = ruled(0.5, FINITE.within(-SLIP_BLOW_UP_M, SLIP_BLOW_UP_M, "m"))

    def __post_init__(self):
        check_fields(self, "disturbance.slip")

    def steps(self, dt_s: float, n_steps: int) -> np.ndarray:
        """Step indices k (int64, shape (n_slips,)) at which a slip is applied, k < n_steps."""
        if not self.enabled:
            return np.zeros(0, dtype=np.int64)
        duration = n_steps * dt_s
        count = max(0, math.ceil((duration - self.first_s) / self.period_s))
        times = self.first_s + self.period_s * np.arange(count)
        k = np.ceil(times / dt_s - 1e-9).astype(np.int64)
        return np.unique(k[(k >= 0) & (k < n_steps)])


@njit(cache=True, error_model="numpy")
def draw_torque_noise(dp, rng):
    """(d1 [N], d2 [N m]) for one step; two draws from the PCG64 state `rng` when enabled."""
    if dp[D_ENABLED] == 0.0:
        return 0.0, 0.0
    w = dp[D_HALF_WIDTH]
    d1 = uniform_around(dp[D_FORCE_MEAN], w, pcg64_next_double(rng))
    d2 = uniform_around(dp[D_TORQUE_MEAN], w, pcg64_next_double(rng))
    return d1, d2


@njit(cache=True, error_model="numpy")
def uniform_around(mean, half_width, unit):
    """mean + U(-w, w) from a draw `unit` in [0, 1), as numpy's uniform(mean - w, mean + w)."""
    low = mean - half_width
    return low + ((mean + half_width) - low) * unit
