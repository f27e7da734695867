"""Long runs: an hour simulated with metrics only keeps memory flat, and the memory check
predicts what a recorded run really takes once written out as `syntrack run` writes it."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import textwrap

import pytest

from syntrack import scenario as sc

MB = 2**20


def _status_bytes(key: str) -> int:
    with open("/proc/self/status") as f:
        return int(re.search(rf"^{key}:\s+(\d+) kB", f.read(), re.M).group(1)) * 1024


def _peak_growth_bytes(fn) -> int:
    """How far above the resident memory at the call fn's run peaks (the kernel's peak RSS,
    reset first where /proc allows it)."""
    base = _status_bytes("VmRSS")
    with open("/proc/self/clear_refs", "w") as f:  # no peak measurement without it: fail
        f.write("5")  # resets VmHWM to the current RSS
    fn()
    return _status_bytes("VmHWM") - base


def _metrics_only(duration_s: float):
    s, label = sc.load("paper-square", [f"duration_s={duration_s}"])
    batch = sc.Setup.of(s, label).simulate_batch(record=False)
    assert not batch.diverged[0] and batch.n_valid[0] == round(duration_s / 0.005) + 1
    return batch


def test_an_hour_with_metrics_only_keeps_memory_flat():
    """720 000 steps: a recorded series would take 144 MB, and evaluating the whole reference
    at once peaked 190 MB above the start; the run now peaks the same as one half as long."""
    _metrics_only(1800.0)  # compile, fill the caches and the allocator's pools
    half = _peak_growth_bytes(lambda: _metrics_only(1800.0))
    hour = _peak_growth_bytes(lambda: _metrics_only(3600.0))
    assert hour - half < 8 * MB, (half / MB, hour / MB)
    assert hour < 32 * MB, hour / MB


_RECORDED_RUN = textwrap.dedent("""
    import json, re, sys, tempfile
    from pathlib import Path
    from syntrack import scenario as sc
    from syntrack.cli.run import write_run

    def status(key):
        with open("/proc/self/status") as f:
            return int(re.search(rf"^{key}:\\s+(\\d+) kB", f.read(), re.M).group(1)) * 1024

    def run(duration_s, folder):
        s, label = sc.load("paper-eight", [f"duration_s={duration_s}",
                                           "metrics.steady_from_s=5"])
        setup = sc.Setup.of(s, label)
        write_run(setup.simulate(), s, Path(folder) / "out", plots=True)
        return setup

    with tempfile.TemporaryDirectory() as d:
        run(20.0, d + "/warm")  # imports, the compiled loop, the writers
        base = status("VmRSS")
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")  # resets VmHWM to the current RSS
        setup = run(float(sys.argv[1]), d)
        print(json.dumps({"peak": status("VmHWM") - base, "samples": setup.n_steps + 1}))
""")


@pytest.mark.parametrize("duration_s", [200, 600])
def test_the_memory_check_bounds_a_written_run(duration_s):
    """A fresh process, so that the allocator's pools hold nothing from earlier tests; two
    lengths, so that both the per-sample and the fixed part of the model are checked."""
    from syntrack.memory_budget import memory_needed_bytes

    # glibc moves its mmap threshold up as large blocks are freed, so how much freed memory a
    # process keeps depends on its history and on what it has imported; a fixed threshold
    # returns large blocks when freed. Even so the same 200 s run peaked at 22.9 MiB in CI's
    # fresh clone and 32.7 to 38.8 MiB in a developer's checkout (a cold or warm numba cache,
    # other extras installed): hence the bounds below, not a symmetric band.
    env = {**os.environ, "MALLOC_MMAP_THRESHOLD_": "65536"}
    out = subprocess.run([sys.executable, "-c", _RECORDED_RUN, str(duration_s)],
                         capture_output=True, text=True, timeout=300, env=env)
    assert out.returncode == 0, out.stderr
    measured = json.loads(out.stdout.strip().splitlines()[-1])
    predicted = memory_needed_bytes(1, measured["samples"])
    assert measured["samples"] == duration_s * 200 + 1
    # the check refuses runs that would not fit: the peak may exceed the prediction by at most
    # a quarter, and the prediction the peak by at most 60 % (it would refuse runs that fit)
    ratio = predicted / measured["peak"]
    assert 0.8 < ratio < 1.6, (predicted / MB, measured["peak"] / MB)
