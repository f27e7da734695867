"""The fdlibm kernels (syntrack.fdlibm, syntrack.fdlibm_exp): their error against mpmath over
random arguments across each domain (the bound per function is what the measurement
supports), C99's special values bit for bit (Python's math where it returns a value), and the
same bits when compiled for a generic x86-64 CPU (no AVX, no FMA)."""

from __future__ import annotations

import hashlib
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import mpmath
import numpy as np
import pytest

from syntrack import fdlibm, fdlibm_exp
from syntrack.fdlibm_rem_pio2 import MEDIUM_RANGE_RAD

INF, NAN = math.inf, math.nan
_KERNELS = {
    "exp": fdlibm_exp.exp, "log": fdlibm_exp.log, "pow": fdlibm_exp.pow,
    "sinh": fdlibm_exp.sinh, "cosh": fdlibm_exp.cosh, "tanh": fdlibm_exp.tanh,
    "tan": fdlibm.tan, "asin": fdlibm.asin, "acos": fdlibm.acos,
    "atan": fdlibm.atan, "atan2": fdlibm.atan2, "hypot": fdlibm.hypot,
}
# the most ulps each may be off where it is not 1: these round a few times more around a
# kernel within 1 ulp (atan2: the quotient y / x; hypot: the squares and their sum; sinh,
# cosh, tanh: expm1 or exp, whose error tanh's -t / (t + 2) amplifies up to 1.75 times)
_ULP_BOUND = {"atan2": 2.0, "hypot": 1.5, "sinh": 2.0, "cosh": 2.0, "tanh": 2.5}


def _signs(rng, n):
    return rng.choice([-1.0, 1.0], n)


def _log_uniform(rng, lo, hi, n, signed=True):
    values = np.exp(rng.uniform(math.log(lo), math.log(hi), n))
    return values * _signs(rng, n) if signed else values


def _around(points):
    """Each point and its neighbouring doubles, both signs."""
    points = np.asarray(points, dtype=float)
    near = np.concatenate([points, np.nextafter(points, INF), np.nextafter(points, -INF)])
    return np.concatenate([near, -near])


def _arguments(name, rng):
    """A few thousand arguments of the kernel `name`: a tuple of arrays, one per argument."""
    if name == "exp":
        return (np.concatenate([rng.uniform(-745.1, 709.7, 1500),
                                _log_uniform(rng, 1e-30, 709.0, 1500),
                                _around([0.5 * math.log(2), 1.5 * math.log(2), 2.0**-28,
                                         708.39, 709.78, 745.13])]),)
    if name == "log":
        return (np.concatenate([_log_uniform(rng, 5e-324, 1.7e308, 1500, signed=False),
                                rng.uniform(0.5, 2.0, 1000), 1.0 + rng.uniform(-1e-6, 1e-6, 500),
                                np.abs(_around([math.sqrt(0.5), math.sqrt(2.0), 1.0]))]),)
    if name == "pow":
        x = np.concatenate([_log_uniform(rng, 1e-5, 1e5, 1200, signed=False),
                            -_log_uniform(rng, 1e-2, 1e2, 600, signed=False),
                            1.0 + rng.uniform(-1e-9, 1e-9, 300),
                            _log_uniform(rng, 5e-324, 1e-300, 100, signed=False)])  # subnormal
        y = np.concatenate([rng.uniform(-60.0, 60.0, 1200),
                            rng.integers(-100, 100, 600).astype(float),
                            rng.uniform(-3e11, 3e11, 300), rng.uniform(0.01, 1.0, 100)])
        keep = np.abs(y * np.log2(np.abs(x))) < 1020.0  # results within the double range
        return x[keep], y[keep]
    if name in ("sinh", "cosh", "tanh"):
        return (np.concatenate([rng.uniform(-25.0, 25.0, 1500),
                                _log_uniform(rng, 1e-20, 710.4, 1500),
                                _around([2.0**-28, 0.5 * math.log(2), 1.0, 22.0, 709.78])]),)
    if name == "tan":
        k = np.arange(1.0, 400.0)
        return (np.concatenate([rng.uniform(-10.0, 10.0, 1000),
                                _log_uniform(rng, 1e-12, MEDIUM_RANGE_RAD, 1500),
                                _log_uniform(rng, MEDIUM_RANGE_RAD, 1.7e308, 1000),
                                _around(k * (math.pi / 2)), _around([0.6744, math.pi / 4]),
                                _around([MEDIUM_RANGE_RAD]), [1.7976931348623157e308],
                                [6381956970095103.0 * 2.0**797]]),)  # tan's hardest reduction
    if name in ("asin", "acos"):
        return (np.concatenate([rng.uniform(-1.0, 1.0, 1500), _log_uniform(rng, 1e-20, 1.0, 800),
                                (1.0 - _log_uniform(rng, 1e-16, 0.5, 700, signed=False))
                                * _signs(rng, 700),
                                _around([0.5, 0.975, 2.0**-27]), [1.0, -1.0]]),)
    if name == "atan":
        return (np.concatenate([_log_uniform(rng, 1e-300, 1e300, 2500),
                                _around([0.4375, 0.6875, 1.1875, 2.4375, 2.0**66, 2.0**-27])]),)
    # atan2 (y, x) and hypot (x, y): each of the two log-uniform and signed
    return _log_uniform(rng, 1e-300, 1e300, 2500), _log_uniform(rng, 1e-300, 1e300, 2500)


def _exact(name, *args):
    a = [mpmath.mpf(float(v)) for v in args]
    if name == "pow":
        return mpmath.power(a[0], a[1])
    if name == "hypot":
        return mpmath.sqrt(a[0] ** 2 + a[1] ** 2)
    return getattr(mpmath, name)(*a)


def _ulps(got, exact):
    """|got - exact| in units of the last place of exact rounded to a double."""
    nearest = float(exact)
    assert not math.isnan(nearest), (got, exact)
    if math.isinf(nearest):  # the exact value rounds to an overflow
        return 0.0 if got == nearest else INF
    spacing = math.ulp(nearest) if abs(nearest) >= 2.2250738585072014e-308 else 5e-324
    return float(abs(mpmath.mpf(got) - exact) / spacing)


@pytest.mark.parametrize("name", sorted(_KERNELS))
def test_error_against_mpmath_is_within_its_bound(name):
    mpmath.mp.prec = 160
    kernel = _KERNELS[name]
    columns = _arguments(name, np.random.default_rng(sorted(_KERNELS).index(name)))
    worst, worst_args = 0.0, None
    for args in zip(*columns, strict=True):
        error = _ulps(kernel(*args), _exact(name, *args))
        if error > worst:
            worst, worst_args = error, args
    assert worst <= _ULP_BOUND.get(name, 1.0), (name, worst, worst_args)


# (kernel, arguments, C99's value where Python's math raises instead of returning it)
_SPECIAL = [
    ("exp", (0.0,), None), ("exp", (-0.0,), None), ("exp", (INF,), None), ("exp", (-INF,), None),
    ("exp", (NAN,), None), ("exp", (710.0,), INF), ("exp", (-746.0,), None),
    ("exp", (-745.0,), None), ("exp", (5e-324,), None),
    ("log", (1.0,), None), ("log", (INF,), None), ("log", (NAN,), None), ("log", (0.0,), -INF),
    ("log", (-0.0,), -INF), ("log", (-1.0,), NAN), ("log", (-INF,), NAN),
    ("log", (5e-324,), None), ("log", (1.7976931348623157e308,), None),
    ("pow", (2.0, 0.0), None), ("pow", (NAN, -0.0), None), ("pow", (1.0, NAN), None),
    ("pow", (NAN, 1.0), None), ("pow", (2.0, NAN), None), ("pow", (-1.0, INF), None),
    ("pow", (-1.0, -INF), None), ("pow", (0.5, INF), None), ("pow", (0.5, -INF), None),
    ("pow", (2.0, INF), None), ("pow", (2.0, -INF), None), ("pow", (0.0, 3.0), None),
    ("pow", (-0.0, 3.0), None), ("pow", (-0.0, 2.0), None), ("pow", (-0.0, 0.5), None),
    ("pow", (0.0, -3.0), INF), ("pow", (-0.0, -3.0), -INF), ("pow", (-0.0, -2.0), INF),
    ("pow", (INF, 2.0), None), ("pow", (INF, -2.0), None), ("pow", (-INF, 3.0), None),
    ("pow", (-INF, -3.0), None), ("pow", (-INF, 2.0), None), ("pow", (-INF, -0.5), None),
    ("pow", (-8.0, 1.0 / 3.0), NAN), ("pow", (-1.5, 0.5), NAN), ("pow", (-2.0, 3.0), None),
    ("pow", (-2.0, 2.0**31 + 1.0), -INF), ("pow", (-0.5, 2.0**31 + 1.0), None),
    ("pow", (2.0, 1024.0), INF), ("pow", (-2.0, 1025.0), -INF), ("pow", (2.0, -1074.0), None),
    ("pow", (2.0, -1075.0), None), ("pow", (-2.0, -1075.0), None), ("pow", (3.0, 5.0), None),
    ("pow", (10.0, 22.0), None), ("pow", (2.0, 0.5), None), ("pow", (2.0, -1.0), None),
    ("sinh", (0.0,), None), ("sinh", (-0.0,), None), ("sinh", (INF,), None),
    ("sinh", (-INF,), None), ("sinh", (NAN,), None), ("sinh", (711.0,), INF),
    ("sinh", (-711.0,), -INF), ("sinh", (-5e-324,), None),
    ("cosh", (0.0,), None), ("cosh", (-0.0,), None), ("cosh", (INF,), None),
    ("cosh", (-INF,), None), ("cosh", (NAN,), None), ("cosh", (-711.0,), INF),
    ("tanh", (0.0,), None), ("tanh", (-0.0,), None), ("tanh", (INF,), None),
    ("tanh", (-INF,), None), ("tanh", (NAN,), None), ("tanh", (-30.0,), None),
    ("tanh", (5e-324,), None),
    ("tan", (0.0,), None), ("tan", (-0.0,), None), ("tan", (INF,), NAN), ("tan", (-INF,), NAN),
    ("tan", (NAN,), None), ("tan", (-5e-324,), None),
    ("asin", (0.0,), None), ("asin", (-0.0,), None), ("asin", (1.0,), None),
    ("asin", (-1.0,), None), ("asin", (NAN,), None), ("asin", (1.0000000000000002,), NAN),
    ("asin", (-INF,), NAN), ("asin", (-5e-324,), None),
    ("acos", (1.0,), None), ("acos", (-1.0,), None), ("acos", (0.0,), None),
    ("acos", (-0.0,), None), ("acos", (NAN,), None), ("acos", (-1.0000000000000002,), NAN),
    ("acos", (INF,), NAN),
    ("atan", (0.0,), None), ("atan", (-0.0,), None), ("atan", (INF,), None),
    ("atan", (-INF,), None), ("atan", (NAN,), None),
    ("atan2", (0.0, 0.0), None), ("atan2", (-0.0, 0.0), None), ("atan2", (0.0, -0.0), None),
    ("atan2", (-0.0, -0.0), None), ("atan2", (1.0, 0.0), None), ("atan2", (-1.0, -0.0), None),
    ("atan2", (INF, INF), None), ("atan2", (-INF, -INF), None), ("atan2", (1.0, -INF), None),
    ("atan2", (-1.0, -INF), None), ("atan2", (-1.0, INF), None), ("atan2", (NAN, 1.0), None),
    ("hypot", (INF, NAN), None), ("hypot", (NAN, -INF), None), ("hypot", (NAN, 1.0), None),
    ("hypot", (-0.0, 0.0), None), ("hypot", (1e308, 1e308), None),
    ("hypot", (3e-320, 4e-320), None),
]


def _same_double(a, b):
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return a == b and math.copysign(1.0, a) == math.copysign(1.0, b)


@pytest.mark.parametrize(("name", "args", "c99"), _SPECIAL)
def test_special_values_are_c99s(name, args, c99):
    want = getattr(math, name)(*args) if c99 is None else c99
    if c99 is not None:  # math raises here: check that it does (else the table is stale)
        with pytest.raises((ValueError, OverflowError)):
            getattr(math, name)(*args)
    got = _KERNELS[name](*args)
    assert _same_double(got, want), (name, args, got, want)


def _hash_inputs():
    """A fixed spread of arguments: log-uniform magnitudes of both signs and special values."""
    rng = np.random.default_rng(2024)
    base = np.concatenate([_log_uniform(rng, 1e-12, 1e3, 400), rng.uniform(-1.0, 1.0, 200),
                           [0.0, -0.0, INF, -INF, NAN, 5e-324, 1.0, -1.0, 22.0, 709.0],
                           [1e7, -3.3e9, 1e300, -1.7976931348623157e308]])  # Payne-Hanek
    return base, np.roll(base, 7)


def kernel_hashes():
    """sha256 of each kernel's outputs over _hash_inputs (two-argument kernels on pairs)."""
    first, second = _hash_inputs()
    digests = {}
    with np.errstate(all="ignore"):
        for name, kernel in sorted(_KERNELS.items()):
            if name in ("pow", "atan2", "hypot"):
                out = [kernel(a, b) for a, b in zip(first, second, strict=True)]
            else:
                out = [kernel(a) for a in first]
            digests[name] = hashlib.sha256(np.array(out, dtype=np.float64).tobytes()).hexdigest()
    return digests


def test_same_bits_when_compiled_for_a_generic_cpu(tmp_path):
    env = dict(os.environ, NUMBA_CPU_NAME="generic", NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    env["PYTHONPATH"] = os.pathsep.join([str(Path(fdlibm.__file__).parents[1]),
                                         env.get("PYTHONPATH", "")])
    done = subprocess.run([sys.executable, __file__], env=env, capture_output=True, text=True,
                          timeout=300, check=False)
    assert done.returncode == 0, done.stderr
    generic = json.loads(done.stdout)
    assert generic == kernel_hashes()
    assert len(set(generic.values())) == len(_KERNELS)  # each kernel's outputs hashed


if __name__ == "__main__":  # the generic-CPU subprocess of the test above
    print(json.dumps(kernel_hashes()))
