"""The time law sigma(t) of a path's progress coordinate, with exact derivatives.

A `RawProfile` is piecewise quadratic in time (constant acceleration per interval): what the
time-optimal parameterisation (topp.py) or a rest-to-rest trapezoid gives. Its acceleration
jumps; the `TimeLaw` smooths it with a moving average over `window_s`:

    sigma(t) = (1 / T) integral_{t - T}^{t} sigma_raw,

so sigma' = (sigma_raw(t) - sigma_raw(t - T)) / T and so on: every derivative is exact (a
difference of the raw profile's own), the acceleration is continuous (piecewise linear), the
jerk is bounded by the raw acceleration's range over T, and a profile that starts at rest
starts with zero acceleration too. The average of feasible states is nearly feasible; the
remaining excess is removed by a uniform slow-down `time_scale` (see limits.py).

A loop's law is periodic after its first lap: raw time `period_start_s`, raw period
`period_s`, progress `advance` per period.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from syntrack.errors import UserError


@dataclass(frozen=True)
class RawProfile:
    """sigma_raw: breakpoints t_s (n + 1,), sigma and its rate there (n + 1,), the constant
    acceleration of each interval (n,); at rest at sigma[0] before t_s[0] = 0, and moving at
    rate[-1] after the last breakpoint."""

    t_s: np.ndarray
    sigma: np.ndarray
    rate: np.ndarray
    accel: np.ndarray

    @classmethod
    def from_rates(cls, sigma: np.ndarray, rate: np.ndarray) -> RawProfile:
        """The profile through progress values sigma (increasing) at rates `rate` [1/s],
        constant acceleration between them."""
        step = np.diff(sigma)
        mean_rate = 0.5 * (rate[:-1] + rate[1:])
        if (mean_rate <= 0.0).any():
            i = int(np.argmax(mean_rate <= 0.0))
            raise UserError(f"trajectory: the path cannot be time-parameterised: the profile "
                            f"stops at progress {sigma[i]:g} (a limit is 0 there)")
        duration = step / mean_rate
        accel = (rate[1:] - rate[:-1]) / duration
        t_s = np.concatenate([[0.0], np.cumsum(duration)])
        return cls(t_s, np.asarray(sigma, float), np.asarray(rate, float), accel)

    @classmethod
    def join(cls, parts: list[RawProfile]) -> RawProfile:
        """The parts one after the other (each starting where the last ended)."""
        t, sigma, rate, accel = [parts[0].t_s], [parts[0].sigma], [parts[0].rate], []
        for part in parts[1:]:
            t.append(part.t_s[1:] - part.t_s[0] + t[-1][-1])
            sigma.append(part.sigma[1:] - part.sigma[0] + sigma[-1][-1])
            rate.append(part.rate[1:])
        accel = [p.accel for p in parts]
        return cls(np.concatenate(t), np.concatenate(sigma), np.concatenate(rate),
                   np.concatenate(accel))

    def _primitive(self) -> np.ndarray:
        """The integral of sigma_raw from 0 to each breakpoint, shape (n + 1,)."""
        h = np.diff(self.t_s)
        piece = self.sigma[:-1] * h + self.rate[:-1] * h * h / 2 + self.accel * h ** 3 / 6
        return np.concatenate([[0.0], np.cumsum(piece)])

    def evaluate(self, t_s: np.ndarray) -> tuple[np.ndarray, ...]:
        """(integral from 0, sigma, rate, acceleration) of sigma_raw at times t_s (any
        shape); the acceleration is the right-sided one at a breakpoint."""
        t_s = np.asarray(t_s, dtype=float)
        n = len(self.accel)
        i = np.clip(np.searchsorted(self.t_s, t_s, side="right") - 1, 0, n - 1)
        tau = t_s - self.t_s[i]
        a = self.accel[i]
        before, after = t_s < self.t_s[0], t_s >= self.t_s[-1]
        a = np.where(before | after, 0.0, a)
        # past the end: the last breakpoint's state, moving on at its rate
        last = np.where(after, n, i)
        tau = np.where(after, t_s - self.t_s[-1], tau)
        s0, r0 = self.sigma[last], self.rate[last]
        s0 = np.where(before, self.sigma[0], s0)
        r0 = np.where(before, 0.0, r0)
        tau = np.where(before, t_s - self.t_s[0], tau)
        integral = self._primitive()[last] + s0 * tau + r0 * tau * tau / 2 + a * tau ** 3 / 6
        return integral, s0 + r0 * tau + a * tau * tau / 2, r0 + a * tau, a

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1])


@dataclass(frozen=True)
class TimeLaw:
    """sigma(t) = the moving average of `raw` over `window_s`, slowed down by `time_scale`
    (final time = time_scale * raw time); periodic after `period_start_s` (raw time) with raw
    period `period_s` and `advance` progress a period, or at rest after the end where
    `period_s` is 0."""

    raw: RawProfile
    window_s: float
    time_scale: float = 1.0
    period_start_s: float = 0.0
    period_s: float = 0.0
    advance: float = 0.0

    def scaled(self, time_scale: float) -> TimeLaw:
        return TimeLaw(self.raw, self.window_s, time_scale, self.period_start_s, self.period_s,
                       self.advance)

    @property
    def raw_end_s(self) -> float:
        """The raw time after which an open law is at rest, or a loop's law repeats itself."""
        if self.period_s:
            return self.period_start_s + self.window_s + self.period_s
        return self.raw.duration_s + self.window_s

    @property
    def end_s(self) -> float:
        """raw_end_s in final time [s]: an open path's arrival, a loop's first lap and one
        steady lap."""
        return self.time_scale * self.raw_end_s

    @property
    def lap_s(self) -> float:
        """A loop's steady lap time [s] (final time); 0 for an open path."""
        return self.time_scale * self.period_s

    def raw_time(self, t_s) -> tuple[np.ndarray, np.ndarray]:
        """(raw time, periods taken off) at final times t_s (shape (n,)): a loop's raw time
        folded to before raw_end_s, an open law's held at raw_end_s (at rest from there)."""
        tau = np.asarray(t_s, dtype=float) / self.time_scale
        laps = np.zeros_like(tau)
        if self.period_s:
            first = self.period_start_s + self.window_s
            laps = np.maximum(np.floor((tau - first) / self.period_s), 0.0)
            tau = tau - laps * self.period_s
        else:
            tau = np.minimum(tau, self.raw_end_s)
        return tau, laps

    def progress(self, t_s) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(sigma, sigma', sigma'', sigma''') at final times t_s (shape (n,)), derivatives in
        final time."""
        tau, laps = self.raw_time(t_s)
        w = self.window_s
        now, then = self.raw.evaluate(tau), self.raw.evaluate(tau - w)
        sigma = (now[0] - then[0]) / w + laps * self.advance
        scale = 1.0 / self.time_scale
        return (sigma, (now[1] - then[1]) / w * scale, (now[2] - then[2]) / w * scale ** 2,
                (now[3] - then[3]) / w * scale ** 3)


def trapezoid(distance: float, max_rate: float, max_accel: float,
              dwell_s: float) -> RawProfile:
    """A rest-to-rest motion over `distance` (> 0) under a rate and an acceleration bound (both
    finite), then at rest for dwell_s (> 0)."""
    peak = min(max_rate, math.sqrt(distance * max_accel))
    t_ramp = peak / max_accel
    cruise = distance / peak - t_ramp
    ramp = peak * t_ramp / 2
    t = np.cumsum([0.0, t_ramp, cruise, t_ramp, dwell_s])
    sigma = np.array([0.0, ramp, distance - ramp, distance, distance])
    rate = np.array([0.0, peak, peak, 0.0, 0.0])
    accel = np.array([max_accel, 0.0, -max_accel, 0.0])
    if cruise <= 1e-12 * t_ramp:  # no cruise: drop the empty interval
        t, sigma, rate, accel = np.delete(t, 2), np.delete(sigma, 2), np.delete(rate, 2), \
            np.delete(accel, 1)
    return RawProfile(t, sigma, rate, accel)
