"""Does LLVM vectorise the lane loop? Compiles lanes._lanes_period afresh (run it with an empty
NUMBA_CACHE_DIR: machine code loaded from the cache cannot be inspected) with LLVM's
vectoriser remarks on, and prints them and the count of packed-double instructions on ymm/zmm
registers in its machine code, for libm and poly.

    NUMBA_CACHE_DIR=$(mktemp -d) .venv/bin/python bench/lanes_vectorised.py
"""

from __future__ import annotations

import re

import llvmlite.binding as llvm
import numpy as np

from syntrack.lane_block import LANES, N_W
from syntrack.lanes import _lanes_period


def main() -> int:
    llvm.set_option("", "-pass-remarks=loop-vectorize")
    llvm.set_option("", "-pass-remarks-missed=loop-vectorize")
    w = np.zeros(N_W * LANES)
    rw = np.zeros(4 * LANES, dtype=np.uint64)
    ref = (0.0,) * 7
    for flag in (None, True):  # libm, poly
        _lanes_period(w, rw, LANES, 0.0, 0.005, True, True, 0.005, ref, flag)
    for sig, asm in _lanes_period.inspect_asm().items():
        packed = len(re.findall(r"\tv\w+p[ds]\s[^\n]*%[yz]mm", asm))
        mode = "libm" if "none" in str(sig[9]).lower() else "poly"
        print(f"{mode}: {packed} packed ymm/zmm instructions")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
