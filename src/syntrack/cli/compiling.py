"""Saying so when numba compiles: a cold cache (a new machine, or any change to syntrack's
sources, see syntrack.numba_cache_folder) costs a compile of seconds before the first run.

`compile_notice` listens to numba's "numba:compile" events, which numba broadcasts only when a
dispatcher has no machine code for a signature, in memory or in the disk cache: never on a
warm cache. It measures the seconds spent compiling, so that a command can report its
simulated time without them. When one of SIMULATOR_LOOPS starts compiling it prints one line
on stderr (not with quiet: it is progress) with the time the last compile of the same command
took on this machine, remembered beside the cache folders (COMPILE_SECONDS_FILE), or
COMPILE_ESTIMATE_S before any. Smaller kernels compiled before them (a second or so, some
while the input is still being checked) are timed but not announced: a refused input still
gets its one line alone.

With `beside` (what `syntrack run` gives: SIDE_COMPILE), the first compile starts a second
process that compiles the CSV writers (csv_text.compile_writers, seconds of their own) on
another core into the same disk cache while this one compiles the loop; `CompileWatch.
wait_beside` waits for it before the first write, which then loads them from the cache. If
it fails, the write compiles them itself: the bytes are the same either way.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from contextlib import contextmanager

# `syntrack run paper-eight --no-plots`'s compiles, cold, on a shared 2-core machine: ~10 s
# (bench/compile_breakdown.py: the lane loop lanes.advance_block 6 to 8 s, portable_math's
# ufuncs ~1.5 s, and the wait for timeseries.csv's writer, compiled beside: SIDE_COMPILE)
COMPILE_ESTIMATE_S = 10.0
COMPILE_SECONDS_FILE = "compile-seconds.json"  # {command: seconds}, in $NUMBA_CACHE_DIR's parent
# the compiled loops whose compile (seconds each, cold) a command waits for: "module.name"
# (tests/test_compile_notice.py checks that each names a numba dispatcher)
SIMULATOR_LOOPS = frozenset({"syntrack.lanes.advance_block",
                             "syntrack.scalar_loop.simulate_packed"})
NOTICE = "compiling the simulator for this machine, once: about"  # the line, before its N s
SIDE_COMPILE = (sys.executable, "-c",
                "from syntrack.csv_text import compile_writers; compile_writers()")
SIDE_TIMEOUT_S = 300.0  # a side compile still running after this is stopped (then: see above)


class CompileWatch:
    """numba's compiles while it is installed: `seconds` spent compiling (nested compiles
    counted once, and the wait for the side compile), the notice printed at the first of
    SIMULATOR_LOOPS (`announced`), and the process `beside` (argv) started at the first
    compile (a cold cache)."""

    def __init__(self, command: str, quiet: bool, stream, clock=time.perf_counter,
                 beside: tuple[str, ...] | None = None):
        self.command, self.quiet, self.stream, self.clock = command, quiet, stream, clock
        self.seconds, self.announced = 0.0, False
        self._depth, self._started = 0, 0.0
        self.beside, self.side = beside, None  # side: the process beside, once started

    def on_start(self, event) -> None:
        if self._depth == 0:
            loop = _name(event) in SIMULATOR_LOOPS
            if self.beside is not None and self.side is None:  # the first compile: cold
                self.side = _start(self.beside)
            if not (self.announced or self.quiet) and loop:
                print(f"syntrack {self.command}: {NOTICE} {estimate_s(self.command):.0f} s",
                      file=self.stream, flush=True)
                self.announced = True
            self._started = self.clock()
        self._depth += 1

    def wait_beside(self) -> None:
        """Wait for the side compile, if one was started (its seconds count as compiling)."""
        if self.side is None or self.side.poll() is not None:
            return
        started = self.clock()
        try:
            self.side.wait(timeout=SIDE_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            self.stop_beside()
        self.seconds += self.clock() - started

    def stop_beside(self) -> None:
        """Stop the side compile if it still runs (this command ends without waiting)."""
        if self.side is not None and self.side.poll() is None:
            self.side.kill()
            self.side.wait()

    def on_end(self, event) -> None:
        self._depth -= 1
        if self._depth == 0:
            self.seconds += self.clock() - self._started

    def notify(self, event) -> None:  # what numba.core.event.broadcast calls
        (self.on_start if event.is_start else self.on_end)(event)


def _start(argv: tuple[str, ...]) -> subprocess.Popen | None:
    try:
        return subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
    except OSError:  # no second process: the writers compile in this one
        return None


def _name(event) -> str:
    """"module.qualname" of the function an event's dispatcher compiles."""
    function = getattr(event.data.get("dispatcher"), "py_func", None)
    return f"{function.__module__}.{function.__qualname__}" if function is not None else ""


def _seconds_file() -> str:
    return os.path.join(os.path.dirname(os.environ["NUMBA_CACHE_DIR"]), COMPILE_SECONDS_FILE)


def _remembered() -> dict:
    try:
        with open(_seconds_file()) as f:
            seen = json.load(f)
        return seen if isinstance(seen, dict) else {}
    except (OSError, ValueError, KeyError):
        return {}


def estimate_s(command: str) -> float:
    """The last compile of `command` measured here [s], else COMPILE_ESTIMATE_S."""
    seconds = _remembered().get(command)
    return float(seconds) if isinstance(seconds, (int, float)) and seconds > 0 \
        else COMPILE_ESTIMATE_S


def remember_s(command: str, seconds: float) -> None:
    """Keep `seconds` as the next estimate for `command`; silently not where the folder is
    not writable (the estimate then stays COMPILE_ESTIMATE_S)."""
    path = _seconds_file()
    try:
        os.makedirs(os.path.dirname(path), exist_ok=True)
        tmp = f"{path}.{os.getpid()}.tmp"
        with open(tmp, "w") as f:
            json.dump({**_remembered(), command: round(seconds, 1)}, f)
        os.replace(tmp, path)
    except (OSError, KeyError):
        pass


@contextmanager
def compile_notice(command: str, quiet: bool, stream=None,
                   beside: tuple[str, ...] | None = None):
    """Inside: numba's compiles announced (see the module) and timed, `beside` started at the
    loop's compile; yields the CompileWatch. The time of a compile that happened is remembered
    for the next estimate."""
    from numba.core import event

    event.Listener.register(CompileWatch)  # a virtual subclass: numba is imported only here
    watch = CompileWatch(command, quiet, sys.stderr if stream is None else stream,
                         beside=beside)
    with event.install_listener("numba:compile", watch):
        try:
            yield watch
        finally:
            watch.stop_beside()
            if watch.seconds > 0:
                remember_s(command, watch.seconds)
