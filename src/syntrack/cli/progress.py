"""The progress a study prints on stderr: its size, an estimate, then a bar or lines."""

from __future__ import annotations

import math
import sys
import time

from syntrack.counts import counted
from syntrack.errors import UserError

PROGRESS_INTERVAL_S = 10.0  # the least time between two progress lines when not on a terminal
LONG_STUDY_S = 3600.0  # a study estimated to take longer is said to, plainly, even when quiet
ALLOWED_STUDY_S = 86400.0  # a study estimated to take longer is refused without --allow-long


def duration_text(seconds: float) -> str:
    """A duration for people: 12 s, 3.4 min, 2.1 h, 5.3 days."""
    if not math.isfinite(seconds):
        return "an unknown time"
    for unit, size in (("days", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if seconds >= 1.5 * size:
            return f"{seconds / size:.1f} {unit}"
    return f"{seconds:.0f} s" if seconds >= 10 else f"{seconds:.2g} s"


class StudyProgress:
    """What a study prints on stderr while it runs (with quiet, only an estimate over
    LONG_STUDY_S).

    `announce`: runs x steps = robot-steps, before the probe (a cold start compiles then).
    `estimate`: the whole study's time at a probe's rate (syntrack.probe.Rate), said plainly
    when over LONG_STUDY_S with the number of runs that fit in an hour, and refused over
    ALLOWED_STUDY_S unless allowed. `start`, then `advance` after each chunk: a tqdm bar on a
    terminal, else a line (runs done, rate, ETA) after the first chunk and then at most every
    PROGRESS_INTERVAL_S. `total_runs` is what is left to run (a resumed study's remaining
    runs), `planned_runs` the study's (default: the same). `clock` and `tty` are for tests.
    """

    def __init__(self, total_runs: int, n_steps: int, quiet: bool, stream=None,
                 clock=time.monotonic, tty: bool | None = None, planned_runs: int | None = None):
        self.total, self.n_steps, self.quiet = total_runs, n_steps, quiet
        self.planned = total_runs if planned_runs is None else planned_runs
        self.stream = sys.stderr if stream is None else stream
        self.clock = clock
        self.tty = self.stream.isatty() if tty is None else tty
        self.done = 0
        self.bar = None
        self.started = self.last_line = self.clock()

    def _say(self, line: str) -> None:
        if self.bar is not None:
            self.bar.write(line, file=self.stream)
        else:
            print(line, file=self.stream, flush=True)

    def _runs(self) -> str:
        runs = counted(self.total, "run", fmt=",")
        return f"all {runs}" if self.total == self.planned else f"the {runs} left"

    def announce(self, name: str) -> None:
        """The size of the study (nothing with quiet)."""
        if not self.quiet:
            self._say(f"{name}: {counted(self.total, 'run', fmt=',')} x {self.n_steps:,} steps = "
                      f"{self.total * self.n_steps:,} robot-steps")

    def estimate(self, name: str, rate, allow_long: bool, where: str = "here") -> float:
        """Say how long the study will take at the probe's `rate` (timed `where`); the
        estimate [s]. Over ALLOWED_STUDY_S without allow_long: a one-line UserError instead,
        naming the estimate and --allow-long."""
        total_s = rate.seconds_for(self.total * self.n_steps)
        about = (f"about {duration_text(total_s)} for {self._runs()} (a probe of {rate} "
                 f"timed {where})")
        if total_s > ALLOWED_STUDY_S and not allow_long:
            raise UserError(f"{name}: {about}, more than {ALLOWED_STUDY_S / 3600:g} h: use "
                            "fewer runs or shorter runs, or give --allow-long")
        if self.quiet and total_s <= LONG_STUDY_S:
            return total_s
        line = f"{name}: {about}"
        if total_s > LONG_STUDY_S:
            line += "; that is over an hour: "
            if self.total == self.planned:
                fit = max(1, int(LONG_STUDY_S / rate.seconds_for(self.n_steps)))
                line += f"use fewer runs (--runs {fit:,} takes about an hour), or "
            line += "Ctrl-C keeps the completed runs"
        self._say(line)
        return total_s

    def start(self) -> None:
        """The study starts now: its clock, and the bar on a terminal."""
        self.started = self.last_line = self.clock()
        if self.tty and not self.quiet:
            from tqdm import tqdm

            self.bar = tqdm(total=self.total, unit="run", file=self.stream, dynamic_ncols=True)

    def advance(self, n_runs: int) -> None:
        """Called after each chunk with the number of runs it completed."""
        first = self.done == 0
        self.done += n_runs
        if self.quiet:
            return
        if self.bar is not None:
            self.bar.update(n_runs)
            return
        now = self.clock()
        if self.done < self.total and (first or now - self.last_line >= PROGRESS_INTERVAL_S):
            elapsed = now - self.started
            rate = self.done / elapsed if elapsed > 0 else math.inf
            self._say(f"  {self.done:,} of {counted(self.total, 'run', fmt=',')} "
                      f"({100 * self.done / self.total:.0f} %), {rate:.4g} runs/s, ETA "
                      f"{duration_text((self.total - self.done) / rate)}")
            self.last_line = now

    def close(self) -> float:
        """Close the bar; the seconds since the start."""
        if self.bar is not None:
            self.bar.close()
            self.bar = None
        return self.clock() - self.started
