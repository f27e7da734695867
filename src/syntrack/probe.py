"""How long a batch of runs will take, from a short probe of it, timed.

A batch's cost is about its robot-steps (robots x steps: the loop's time per step hardly
depends on which step), so the first steps of a few of its own robots, simulated with its own
settings and compiled code, give its rate whatever the length of its runs. `measure` runs the
probe once untimed (that loads the compiled loop, or compiles it on a cold cache), then times
it at growing lengths until one takes PROBE_S or is a whole run: a probe takes about PROBE_S
(a few times it at most), not a fraction of the study. The probe's results are thrown away.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

FIRST_STEPS = 16  # the untimed probe (and the first timed one) is this many steps
PROBE_S = 0.25  # a timed probe is lengthened until it takes at least this long
MAX_GROWTH = 8  # ... by at most this factor of steps at a time


@dataclass(frozen=True)
class Rate:
    """A probe timed: `robots` robots over `steps` steps took `seconds`."""

    robots: int
    steps: int
    seconds: float

    @property
    def robot_steps_per_s(self) -> float:
        return self.robots * self.steps / self.seconds if self.seconds > 0 else math.inf

    def seconds_for(self, robot_steps: float) -> float:
        """The time of `robot_steps` at this rate [s]."""
        return robot_steps / self.robot_steps_per_s

    def __str__(self) -> str:
        robots = "1 robot" if self.robots == 1 else f"{self.robots:,} robots"
        return f"{robots} x {self.steps:,} steps"


def measure(simulate: Callable[[int], object], robots: int, max_steps: int, *,
            probe_s: float = PROBE_S, clock: Callable[[], float] = time.perf_counter) -> Rate:
    """Time `simulate(steps)` (the first `steps` steps of the same `robots` robots each call)
    after one untimed call; steps from FIRST_STEPS up to max_steps, a run's length."""
    steps = max(1, min(FIRST_STEPS, max_steps))
    simulate(steps)  # untimed: the compile or the load of the compiled loop is not the rate
    while True:
        started = clock()
        simulate(steps)
        seconds = clock() - started
        if seconds >= probe_s or steps >= max_steps:
            return Rate(robots, steps, seconds)
        growth = MAX_GROWTH if seconds <= 0 else min(MAX_GROWTH, 1.25 * probe_s / seconds)
        steps = min(max_steps, max(2 * steps, math.ceil(steps * growth)))


def probe_robots(setup, n_runs: int) -> int:
    """Robots of the probe that times a study of `n_runs` runs of `setup` (a scenario.Setup),
    for `measure`: in the compiled loop, two
    blocks of SIMD lanes per thread, as its chunks of thousands of runs keep every core busy;
    one where the runs are stepped one after another (a Python-stepped plant, the C library);
    never more than the study."""
    from syntrack.models import COMPILED_PLANTS

    if setup.plant.kind not in COMPILED_PLANTS or setup.scenario.controller_impl != "numba":
        return 1
    from numba import get_num_threads

    from syntrack.lanes import LANES

    return min(n_runs, 2 * LANES * get_num_threads())
