"""What a cold start compiles: the numba dispatchers `syntrack ARGS...` compiles, seconds each.

Runs the command in this process with numba's "numba:compile" events recorded (numba
broadcasts one only for a signature it finds neither in memory nor in the disk cache) and
prints the top-level compiles (what Python called; inclusive of the kernels they call), then
the largest nested ones. The numba cache is a new empty folder unless --cache names one (to
see what a second command compiles after a first, give both the same --cache).

    .venv/bin/python bench/compile_breakdown.py [--cache DIR] run paper-eight --no-plots --quiet
"""

from __future__ import annotations

import os
import sys
import tempfile
import time

NESTED_SHOWN = 10


def _name(dispatcher) -> str:
    function = getattr(dispatcher, "py_func", None)
    return f"{function.__module__}.{function.__qualname__}" if function else str(dispatcher)


def breakdown(argv: list[str]) -> None:
    from numba.core import event

    from syntrack.cli import main  # syntrack points numba at its cache folder, after numba too

    stack: list[tuple[str, float]] = []
    top: list[tuple[float, str]] = []
    nested: list[tuple[float, str, int]] = []

    class Recorder(event.Listener):
        def on_start(self, ev):
            stack.append((_name(ev.data["dispatcher"]), time.perf_counter()))

        def on_end(self, ev):
            name, started = stack.pop()
            seconds = time.perf_counter() - started
            (nested.append((seconds, name, len(stack))) if stack else top.append((seconds, name)))

    with event.install_listener("numba:compile", Recorder()):
        started = time.perf_counter()
        code = main(argv)
        wall = time.perf_counter() - started
    print(f"syntrack {' '.join(argv)}: exit {code}, {wall:.1f} s in this process, "
          f"{sum(s for s, _ in top):.1f} s of it compiling")
    for seconds, name in sorted(top, reverse=True):
        print(f"  {seconds:6.2f} s  {name}")
    print(f"  largest nested compiles (depth, inclusive), first {NESTED_SHOWN}:")
    for seconds, name, depth in sorted(nested, reverse=True)[:NESTED_SHOWN]:
        print(f"    {seconds:6.2f} s  {'  ' * (depth - 1)}{name} (depth {depth})")


def main() -> None:
    argv = sys.argv[1:]
    if argv[:1] == ["--cache"]:
        os.environ["NUMBA_CACHE_DIR"], argv = argv[1], argv[2:]
        breakdown(argv)
        return
    with tempfile.TemporaryDirectory() as cache:
        os.environ["NUMBA_CACHE_DIR"] = cache
        breakdown(argv)


if __name__ == "__main__":
    main()
