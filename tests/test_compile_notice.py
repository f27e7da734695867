"""A cold numba cache is said before it compiles (one line on stderr, not with --quiet), and
`syntrack run` reports its simulated time without the compile, the compile apart."""

import importlib
import io
import os
import re
import subprocess
import sys

from syntrack.cli.compiling import (
    COMPILE_ESTIMATE_S,
    NOTICE,
    SIDE_COMPILE,
    SIMULATOR_LOOPS,
    CompileWatch,
    estimate_s,
    remember_s,
)

RESULT = re.compile(r"paper-square: 2 s simulated in (\d+) ms( \(and ([\d.]+) s compiling, "
                    r"once\))? -> ")


def _run(cache, out, *more) -> str:
    """stdout and stderr of `syntrack run` in one stream, in the order printed."""
    done = subprocess.run(
        [sys.executable, "-m", "syntrack", "run", "paper-square", "--no-plots", "--out",
         str(out), "--set", "duration_s=2", "--set", "metrics.steady_from_s=1", *more],
        env={**os.environ, "NUMBA_CACHE_DIR": str(cache)}, stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT, text=True, check=True)
    return done.stdout


def test_a_cold_run_says_it_compiles_first_and_times_the_simulation_alone(tmp_path):
    cold = _run(tmp_path / "cache", tmp_path / "cold")
    assert NOTICE in cold
    result = RESULT.search(cold)
    assert result is not None and result.group(2) is not None, cold
    assert cold.index(NOTICE) < result.start()  # said before it compiles, not after
    cold_ms, compile_s = int(result.group(1)), float(result.group(3))
    assert compile_s > 1.0  # numba compiled the loop here: seconds
    warm = _run(tmp_path / "cache", tmp_path / "warm")
    assert NOTICE not in warm
    warm_result = RESULT.search(warm)
    assert warm_result is not None and warm_result.group(2) is None, warm
    warm_ms = int(warm_result.group(1))
    assert cold_ms < 10 * warm_ms + 1000 < compile_s * 1e3  # the compile is not in the ms
    # the next cold cache's estimate is the compile measured here, not the built-in figure
    assert os.path.exists(tmp_path / "cache" / "compile-seconds.json")
    quiet = _run(tmp_path / "cache2", tmp_path / "quiet", "--quiet")
    assert quiet == ""


class _Event:
    def __init__(self, is_start: bool, function=None):
        self.is_start, self.is_end = is_start, not is_start
        self.data = {"dispatcher": function}


def test_the_watch_says_it_once_at_the_loop_and_counts_nested_compiles_once():
    from syntrack.fdlibm import atan2
    from syntrack.lanes import advance_block

    ticks = iter([0.0, 1.0, 10.0, 13.0, 20.0, 21.5])
    stream = io.StringIO()
    watch = CompileWatch("run", quiet=False, stream=stream, clock=lambda: next(ticks))
    watch.notify(_Event(True, atan2))  # a kernel before the loop: timed, not announced
    watch.notify(_Event(False, atan2))
    assert stream.getvalue() == ""
    for is_start in (True, True, False, False, True, False):  # a compile inside a compile
        watch.notify(_Event(is_start, advance_block))
    assert watch.seconds == 1.0 + 3.0 + 1.5
    assert stream.getvalue().count(NOTICE) == 1
    quiet_stream = io.StringIO()
    quiet = CompileWatch("run", quiet=True, stream=quiet_stream, clock=lambda: 0.0)
    quiet.notify(_Event(True, advance_block))
    quiet.notify(_Event(False, advance_block))
    assert quiet_stream.getvalue() == ""


def test_the_estimate_is_the_last_compile_measured_here(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba-0123"))
    assert estimate_s("montecarlo") == COMPILE_ESTIMATE_S
    remember_s("montecarlo", 7.25)
    remember_s("run", 11.0)
    assert (estimate_s("montecarlo"), estimate_s("run")) == (7.2, 11.0)
    (tmp_path / "compile-seconds.json").write_text("not json")
    assert estimate_s("run") == COMPILE_ESTIMATE_S


def test_each_simulator_loop_named_is_a_numba_dispatcher():
    from numba.core.dispatcher import Dispatcher

    for name in SIMULATOR_LOOPS:
        module, function = name.rsplit(".", 1)
        assert isinstance(getattr(importlib.import_module(module), function), Dispatcher), name


def test_the_side_compile_starts_at_the_first_compile_and_is_waited_for(tmp_path):
    from syntrack.fdlibm import atan2
    from syntrack.lanes import advance_block

    marker = tmp_path / "side"
    beside = (sys.executable, "-c", "import pathlib, time; time.sleep(0.5); "
              f"pathlib.Path({str(marker)!r}).write_text('done')")
    watch = CompileWatch("run", quiet=True, stream=io.StringIO(), beside=beside)
    watch.wait_beside()  # none started: nothing to wait for
    assert watch.side is None and watch.seconds == 0.0
    watch.notify(_Event(True, atan2))  # the first compile: the cache is cold
    side = watch.side
    assert side is not None
    watch.notify(_Event(False, atan2))
    watch.notify(_Event(True, advance_block))
    watch.notify(_Event(False, advance_block))
    assert watch.side is side  # one, not one a compile
    watch.wait_beside()
    assert watch.side.returncode == 0 and marker.read_text() == "done"


def test_the_side_compile_leaves_what_the_writers_of_run_and_montecarlo_call_cached(tmp_path):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    subprocess.run(SIDE_COMPILE, env=env, check=True)
    probe = """
import numpy as np
from numba.core import event
from syntrack.csv_text import TextColumn, float_columns_csv, table_csv_bytes
compiled = []
class Seen(event.Listener):
    def on_start(self, ev):
        compiled.append(ev.data["dispatcher"].py_func.__qualname__)
    def on_end(self, ev):
        pass
with event.install_listener("numba:compile", Seen()):
    float_columns_csv({f"c{i}": np.linspace(0.0, 1.0, 3000) for i in range(33)})
    table_csv_bytes([np.arange(5.0), np.arange(5), np.arange(5) > 2,
                     TextColumn(np.zeros(5, dtype=np.int64), ("diverged, speed",))])
print(compiled)
"""
    done = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True,
                          text=True, check=True)
    assert done.stdout.strip() == "[]"  # nothing left to compile
