"""The same bits whatever the CPU (issue 22): nothing that reaches a result is computed by a
numpy function whose kernel numpy picks by CPU (pycma's, in the tune's child process, are held
to fixed kernels), and the pinned golden cases come out byte-identical with numpy held to its
baseline and numba compiled for a generic x86-64 CPU.

numpy's float64 transcendental ufuncs and its BLAS-backed products run a kernel chosen at import
by the CPU (on AVX-512 SVML-based ones, whose last bits differ from AVX2's and glibc's), and
glibc's libm picks an FMA or an SSE2 build of sin, exp, atan2, pow, ... by CPU. References and
their derivatives are computed with `syntrack.portable_math` instead (IEEE basic operations).
"""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
import traceback

import numpy as np
import pytest

from golden import (
    CASES,
    EXPECTED,
    MUJOCO_CASES,
    generic_cpu,
    hashes_elsewhere,
    numpy_simd_groups,
    other_openblas_kernels,
)
from syntrack.cli import main
from syntrack.jet import Jet
from syntrack.trajectories import (
    Circle,
    ExpressionReference,
    FigureEight,
    FunctionReference,
    Line,
    Square,
)

# numpy's float64 functions whose implementation depends on the CPU it runs on
DISPATCHED = ("sin", "cos", "tan", "arcsin", "arccos", "arctan", "arctan2", "sinh", "cosh",
              "tanh", "arcsinh", "arccosh", "arctanh", "exp", "exp2", "expm1", "log", "log2",
              "log10", "log1p", "cbrt", "power", "float_power", "hypot", "dot", "vdot", "inner",
              "matmul", "einsum", "tensordot")
GLIBC_SSE2_BUILDS = {"GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX2,-FMA"}
PORTABLE_CASES = ["run paper-square", "run paper-eight",
                  "montecarlo paper-eight --runs 200 --vary robot.mass_kg=uniform:-20%,+20%"]
SHORT = ["--set", "duration_s=3", "--set", "metrics.steady_from_s=1", "--no-plots", "--quiet"]


@pytest.fixture
def dispatched_calls(monkeypatch):
    """Every call of a DISPATCHED numpy function on plain numbers or arrays, as (name, caller);
    a call on a Jet dispatches to syntrack.jet (portable) and is not counted."""
    calls: list[tuple[str, str]] = []
    for name in DISPATCHED:
        real = getattr(np, name)

        def spy(*args, _real=real, _name=name, **kwargs):
            if not any(isinstance(a, Jet) for a in args):
                frame = traceback.extract_stack(limit=2)[0]
                calls.append((_name, f"{frame.filename}:{frame.lineno}"))
            return _real(*args, **kwargs)

        monkeypatch.setattr(np, name, spy)
    return calls


EXPRESSION = ExpressionReference(  # every function of the expression language
    x="a * sin(w * t) + cos(t) * atan(t / 9) + abs(sin(t)) + sqrt(t + 1) + tan(t / 200)"
      " + exp(-t / 50) + log(t + 2) + (t + 1) ** 1.5 + 2 ** (t / 100)",
    y="a * sin(w * t) * cos(w * t) + t ** 3 / 1000 + sinh(t / 100) + cosh(t / 100)"
      " + tanh(t - 50) + asin(t / 200) + acos(t / 300)",
    constants={"a": 10.0, "w": 0.2})
REFERENCES = [Square(), FigureEight(), Circle(), Line(speed_m_s=0.5, heading_rad=0.3),
              EXPRESSION, FunctionReference(lambda t: (3.0 * np.sin(0.1 * t), np.cos(t) * t))]


@pytest.mark.parametrize("reference", REFERENCES, ids=lambda r: r.kind)
def test_references_use_no_cpu_dispatched_numpy_function(reference, dispatched_calls):
    reference.evaluate(np.arange(0, 20001) * 0.005)  # 0 .. 100 s
    assert dispatched_calls == []


@pytest.mark.parametrize("command", [
    ["run", "paper-eight"],
    ["run", "paper-square", "--set", "transcendentals=libm"],
    ["compare", "paper-eight", "--runs", "2"],
    ["montecarlo", "paper-eight", "--runs", "8", "--vary", "robot.mass_kg=uniform:-20%,+20%"],
    ["tune", "paper-eight", "--generations", "2", "--candidates", "4", "--runs-per-candidate",
     "2", "--holdout", "4"],
])
def test_commands_compute_no_result_with_a_cpu_dispatched_numpy_function(
        command, dispatched_calls, tmp_path):
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        assert main([*command, *SHORT, "--out", str(tmp_path / "out")]) == 0
    assert dispatched_calls == []


def test_golden_cases_are_the_same_with_numpy_at_its_baseline_and_numba_generic(tmp_path):
    """numpy's AVX2 and AVX-512 kernels switched off (on a machine that has AVX-512 this runs
    its SVML-free paths) and numba compiled for a generic x86-64 (SSE2, no FMA): each case's
    files are byte-identical to the pinned ones."""
    found = hashes_elsewhere(generic_cpu(tmp_path), "--no-mujoco")
    assert found == {case: EXPECTED[case] for case in CASES if case not in MUJOCO_CASES}


def test_default_paper_cases_are_the_same_with_glibc_sse2_builds():
    """glibc's libm as on a CPU without AVX2 and FMA (its SSE2 builds of sin, exp, atan2, ...
    differ from the FMA builds in the last bit for some arguments: scripts/libm_builds.py).
    The paper's scenarios by default (transcendentals = "auto": poly_trig in the compiled loop,
    portable_math in the reference) call no libm function whose bits depend on the build, so
    they are the same; where the loop calls libm they are not, and are not compared."""
    found = hashes_elsewhere(GLIBC_SSE2_BUILDS, *(a for case in PORTABLE_CASES
                                                  for a in ("--case", case)))
    assert found == {case: EXPECTED[case] for case in PORTABLE_CASES}


def test_a_tune_is_the_same_whatever_blas_kernels_and_numpy_dispatch_its_process_has(tmp_path):
    """pycma's dot products and exp ran on the CPU's own OpenBLAS kernels and numpy loops, so a
    tune's candidates, and then its path, depended on the CPU (the README's paper-square tune
    ended at other gains with OPENBLAS_CORETYPE=Prescott); its child process now holds them
    fixed, so the tune process's own settings change no bit."""
    def tune(name, env):
        out = tmp_path / name
        done = subprocess.run(
            [sys.executable, "-m", "syntrack", "tune", "paper-eight", "--generations", "3",
             "--candidates", "4", "--runs-per-candidate", "2", "--holdout", "4", *SHORT,
             "--out", str(out)],
            env={**os.environ, **env}, capture_output=True, text=True, timeout=600)
        assert done.returncode == 0, done.stderr[-2000:]
        return {f: (out / f).read_bytes() for f in ("candidates.csv", "history.csv")}

    assert tune("prescott", {"OPENBLAS_CORETYPE": "Prescott"}) == tune(
        "other", {"OPENBLAS_CORETYPE": other_openblas_kernels(),
                  "NPY_DISABLE_CPU_FEATURES": numpy_simd_groups()})
