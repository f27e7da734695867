"""The memory a batch's recorded time series take once one run is written out, and the refusal
of those that would not fit (check_memory): the model's figures are measured (tests/test_soak.py).
"""

from __future__ import annotations

import os

from syntrack.errors import UserError
from syntrack.results import N_LOG, SIGNALS
from syntrack.trajectories import N_REF


def available_memory_bytes() -> int:
    """Memory available to this process now (MemAvailable), or total RAM if unknown."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


# Writing one recorded run out (`syntrack run`): a column of every signal, and the copies the
# CSV writer and the figures make (about 14 columns; plotting clears each figure once saved);
# and what the writers and matplotlib take whatever the length. Measured as the peak RSS of a
# fresh process (tests/test_soak.py, glibc's mmap threshold fixed): 640 B per sample and 8 MiB
# (32.7 MiB at 40 001 samples, 79.5 MiB at 120 001).
WRITTEN_COLUMNS = len(SIGNALS) + 14
WRITE_BASE_BYTES = 8 * 2**20


def memory_needed_bytes(n_robots: int, n_samples: int) -> int:
    """Peak memory [bytes] of n_robots recorded runs of n_samples each, one of them then written
    out: every robot's log (N_LOG signals), the reference table and time grid they share, and
    the written run's columns."""
    per_sample = 8 * (n_robots * N_LOG + N_REF + 1 + WRITTEN_COLUMNS)
    return per_sample * n_samples + WRITE_BASE_BYTES


def check_memory(n_robots: int, n_samples: int) -> None:
    """Refuse recorded time series that would not fit in memory once written out."""
    need = memory_needed_bytes(n_robots, n_samples)
    have = available_memory_bytes()
    if need > 0.8 * have:
        raise UserError(
            f"duration_s/dt_s: the time series of {n_robots} run(s) of {n_samples} samples "
            f"(what `run` writes, and `montecarlo` for its worst run) needs "
            f"{need / 2**30:.1f} GiB, more than the {have / 2**30:.1f} GiB of memory available"
        )
