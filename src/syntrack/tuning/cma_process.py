"""pycma in a process of its own, whose numpy computes the same bits on every x86-64 CPU.

pycma samples and adapts with numpy's BLAS-backed products (`np.dot`) and SIMD ufuncs
(`np.exp`). OpenBLAS picks its kernels by CPU (Haswell, Zen, SkylakeX: other blockings, FMA)
and numpy its ufunc loops (AVX-512's exp is not AVX2's), so the candidates' last bits, and then
the search's path, depended on the machine: the README's paper-square tune ended at gains
(6.13, 0.578, ...) with OpenBLAS's Prescott kernels and at others (5.62, 0.711, ...) with this
machine's own. The child runs pycma with OpenBLAS held to its Prescott (SSE3) kernels on one
thread and numpy's SIMD dispatch off (`portable_numpy_env`), so every CPU runs the same
arithmetic; its scalar exp and log are glibc's (see docs/reproducibility.md).

`CMAProcess(x0, sigma0, options, seed, spawn_key)` starts it (`numpy_env` in place of
`portable_numpy_env()` for tests); `ask()`, `tell(xs, fitness)`, `stop()`, `sigma` and
`xfavorite()` are pycma's. pycma's normal draws come from numpy's PCG64
stream `SeedSequence(seed, spawn_key=(spawn_key,))`, made in the child. Messages are JSON lines
(floats written by repr, so they round-trip exactly: `tell` gets back the very candidates
`ask` gave). The child is in a session of its own, so a Ctrl-C meant for the tune does not stop
it, and it exits when its stdin closes.
"""

from __future__ import annotations

import json
import math
import os
import select
import subprocess
import sys
import tempfile

import numpy as np

from syntrack.held_signals import signals_held

OPENBLAS_KERNELS = "Prescott"  # SSE3: runs on every x86-64 CPU
POLL_S = 0.5
GIVE_UP_S = 5.0  # a reply still missing this long after a Ctrl-C: the child is stopped


def numpy_simd_groups() -> str:
    """The SIMD groups numpy dispatches to above its baseline (X86_V3 = AVX2, X86_V4 and
    AVX512_* = AVX-512 on x86-64), as NPY_DISABLE_CPU_FEATURES takes them; "" where this
    numpy's layout does not say."""
    try:
        from numpy._core._multiarray_umath import __cpu_dispatch__
    except ImportError:
        return ""
    return " ".join(__cpu_dispatch__)


def portable_numpy_env() -> dict[str, str]:
    """Environment variables that hold a new process's numpy to the same arithmetic on every
    x86-64 CPU: its SIMD dispatch off and OpenBLAS's kernels fixed, on one thread."""
    groups = numpy_simd_groups()
    env = {"OPENBLAS_CORETYPE": OPENBLAS_KERNELS, "OPENBLAS_NUM_THREADS": "1",
           "OMP_NUM_THREADS": "1"}
    if groups:
        env["NPY_DISABLE_CPU_FEATURES"] = groups
    return env


class CMAProcessError(RuntimeError):
    """The pycma child process failed; the message ends with what it wrote on stderr."""


class CMAProcess:
    """A pycma CMAEvolutionStrategy in a child process (see the module docstring)."""

    def __init__(self, x0: list[float], sigma0: float, options: dict, seed: int,
                 spawn_key: int, numpy_env: dict[str, str] | None = None):
        self._stderr = tempfile.TemporaryFile()
        # -P: a cma.py or numpy/ in the current folder must not stand in for the real ones
        self._child = subprocess.Popen(
            [sys.executable, "-P", "-m", "syntrack.tuning.cma_process"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self._stderr,
            env={**os.environ, **(portable_numpy_env() if numpy_env is None else numpy_env)},
            start_new_session=True, text=True)
        self.sigma = float(sigma0)
        try:
            self._call({"x0": [float(v) for v in x0], "sigma0": float(sigma0),
                        "options": options, "seed": int(seed), "spawn_key": int(spawn_key)})
        except BaseException:
            self.close()
            raise

    def _call(self, message: dict) -> dict:
        # a Ctrl-C between a message and its reply would leave the reply unread, to be taken
        # for the next one's: signals wait for the reply (a few milliseconds), unless it does
        # not come within GIVE_UP_S of one, when the child is stopped
        with signals_held() as noted:
            try:
                self._child.stdin.write(json.dumps(message) + "\n")
                self._child.stdin.flush()
                line = self._reply(noted)
            except (BrokenPipeError, OSError):
                line = ""
        if not line:
            self._child.wait()
            self._stderr.seek(0)
            said = self._stderr.read().decode(errors="replace").strip()
            raise CMAProcessError(f"pycma's process ended (exit {self._child.returncode}): "
                                  f"{said[-2000:]}")
        return json.loads(line)

    def _reply(self, noted: list[int]) -> str:
        """The child's next line; "" if it ended, or was stopped because a signal noted in
        `noted` waited GIVE_UP_S for it."""
        waited_s = 0.0
        while not select.select([self._child.stdout], [], [], POLL_S)[0]:
            waited_s = waited_s + POLL_S if noted else 0.0
            if waited_s >= GIVE_UP_S:
                self._child.kill()
                return ""
        return self._child.stdout.readline()

    def ask(self) -> list[np.ndarray]:
        """The generation's candidates, each shape (n,)."""
        return [np.array(x, dtype=float) for x in self._call({"op": "ask"})["xs"]]

    def tell(self, xs: list[np.ndarray], fitness: list[float]) -> None:
        """The candidates `ask` gave with their fitness (lower is better)."""
        reply = self._call({"op": "tell", "xs": [[float(v) for v in x] for x in xs],
                            "fitness": [float(f) for f in fitness]})
        self.sigma = reply["sigma"]

    def stop(self) -> list[str]:
        """pycma's stopping rules that hold now (empty: go on)."""
        return self._call({"op": "stop"})["stop"]

    def xfavorite(self) -> np.ndarray:
        """pycma's mean (its favourite solution), shape (n,)."""
        return np.array(self._call({"op": "xfavorite"})["x"], dtype=float)

    def close(self) -> None:
        if not self._child.stdin.closed:
            try:
                self._child.stdin.close()
            except OSError:  # BrokenPipeError: the child is gone
                pass
        if self._child.poll() is None:
            try:
                self._child.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self._child.kill()
                self._child.wait()
        self._child.stdout.close()
        self._stderr.close()

    def __enter__(self) -> CMAProcess:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _serve(stdin, stdout) -> None:
    """The child: one pycma strategy, answering one JSON line with one JSON line."""
    import warnings

    import cma

    warnings.simplefilter("ignore")  # pycma's notes on flat fitness and bounds
    spec = json.loads(stdin.readline())
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(
        spec["seed"], spawn_key=(spec["spawn_key"],))))
    options = {**spec["options"], "randn": lambda *shape: rng.standard_normal(shape),
               "seed": math.nan}
    es = cma.CMAEvolutionStrategy(spec["x0"], spec["sigma0"], options)
    stdout.write("{}\n")
    stdout.flush()
    for line in stdin:
        message = json.loads(line)
        op = message["op"]
        if op == "ask":
            reply = {"xs": [[float(v) for v in x] for x in es.ask()]}
        elif op == "tell":
            es.tell([np.array(x, dtype=float) for x in message["xs"]], message["fitness"])
            reply = {"sigma": float(es.sigma)}
        elif op == "stop":
            reply = {"stop": sorted(es.stop())}
        elif op == "xfavorite":
            reply = {"x": [float(v) for v in es.result.xfavorite]}
        else:
            raise ValueError(f"unknown message {op!r}")
        stdout.write(json.dumps(reply) + "\n")
        stdout.flush()


if __name__ == "__main__":
    _serve(sys.stdin, sys.stdout)
