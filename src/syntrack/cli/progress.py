"""The progress a study prints on stderr: its size, an estimate, then a bar or lines."""

from __future__ import annotations

import math
import sys
import time

PROGRESS_INTERVAL_S = 10.0  # the least time between two progress lines when not on a terminal
LONG_STUDY_S = 3600.0  # a study estimated to take longer is said to, plainly


def duration_text(seconds: float) -> str:
    """A duration for people: 12 s, 3.4 min, 2.1 h, 5.3 days."""
    if not math.isfinite(seconds):
        return "an unknown time"
    for unit, size in (("days", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if seconds >= 1.5 * size:
            return f"{seconds / size:.1f} {unit}"
    return f"{seconds:.0f} s" if seconds >= 10 else f"{seconds:.2g} s"


class StudyProgress:
    """What a study prints on stderr while it runs (nothing with quiet).

    Before it starts: runs x steps = robot-steps. After the first (short) chunk: an estimate of
    the whole, said plainly when over LONG_STUDY_S with the number of runs that fit in an
    hour. Then a tqdm bar on a terminal, else a line (runs done, rate, ETA) at most every
    PROGRESS_INTERVAL_S. `clock` and `tty` are for tests.
    """

    def __init__(self, total_runs: int, n_steps: int, quiet: bool, stream=None,
                 clock=time.monotonic, tty: bool | None = None):
        self.total, self.n_steps, self.quiet = total_runs, n_steps, quiet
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

    def start(self, name: str, warm_up=None) -> None:
        """Print the size of the study, then run `warm_up` untimed (it loads the compiled
        loop, so that the first chunk times the simulation alone; not needed with quiet)."""
        if not self.quiet:
            self._say(f"{name}: {self.total:,} runs x {self.n_steps:,} steps = "
                      f"{self.total * self.n_steps:,} robot-steps")
            if warm_up is not None:  # after the line: a cold start compiles for a while
                warm_up()
        self.started = self.last_line = self.clock()

    def advance(self, n_runs: int) -> None:
        """Called after each chunk with the number of runs it completed."""
        first = self.done == 0
        self.done += n_runs
        if self.quiet:
            return
        now = self.clock()
        elapsed = now - self.started
        rate = self.done / elapsed if elapsed > 0 else math.inf
        remaining_s = (self.total - self.done) / rate
        if first and self.done < self.total:
            total_s = self.total / rate
            line = (f"first {self.done:,} runs in {duration_text(elapsed)}: about "
                    f"{duration_text(total_s)} for all {self.total:,}")
            if total_s > LONG_STUDY_S:
                fit = max(1, int(rate * LONG_STUDY_S))
                line += (f"; that is over an hour: use fewer runs (--runs {fit:,} takes about "
                         "an hour), or Ctrl-C keeps the completed runs")
            self._say(line)
            if self.tty:
                from tqdm import tqdm

                self.bar = tqdm(total=self.total, initial=self.done, unit="run",
                                file=self.stream, dynamic_ncols=True)
            self.last_line = now
            return
        if self.bar is not None:
            self.bar.update(n_runs)
        elif now - self.last_line >= PROGRESS_INTERVAL_S and self.done < self.total:
            self._say(f"  {self.done:,} of {self.total:,} runs ({100 * self.done / self.total:.0f}"
                      f" %), {rate:.4g} runs/s, ETA {duration_text(remaining_s)}")
            self.last_line = now

    def close(self) -> float:
        """Close the bar; the seconds since the start."""
        if self.bar is not None:
            self.bar.close()
            self.bar = None
        return self.clock() - self.started
