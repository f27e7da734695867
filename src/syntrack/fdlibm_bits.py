"""The two 32-bit words of a float64, as fdlibm reads and writes them (exact bit moves).

fdlibm's kernels branch on the high word of x (sign, exponent and the top 20 bits of the
mantissa) and build doubles from words, e.g. 2**k by its exponent field or a number whose low
word is cleared (its top 21 mantissa bits, so that products of two such are exact). These
intrinsics are LLVM bitcasts and integer ops: no rounding, the same on every CPU.

`high_word(x)`: bits 63..32 of x as a signed integer (negative iff x's sign bit is set), like
fdlibm's `int hx = __HI(x)`. `low_word(x)`: bits 31..0, in [0, 2**32). `from_words(hi, lo)`:
the double whose words are the low 32 bits of hi and of lo. `clear_low_word(x)`: x with its
low word zeroed (fdlibm's `SET_LOW_WORD(x, 0)`). Usable from compiled code only.
"""

from __future__ import annotations

from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

_I64 = ir.IntType(64)
_WORD_MASK = ir.Constant(_I64, 0xFFFFFFFF)
_SHIFT_32 = ir.Constant(_I64, 32)


def _word_intrinsic(name: str, take):
    """An intrinsic `name(x)`: the int64 take(builder, bits) of x's 64 bits (an int64, x a float
    or an integer converted to float64)."""

    def typer(typingctx, x):
        if not isinstance(x, (types.Float, types.Integer)):
            return None

        def codegen(context, builder, signature, args):
            as_float = context.cast(builder, args[0], signature.args[0], types.float64)
            return take(builder, builder.bitcast(as_float, _I64))

        return types.int64(x), codegen

    typer.__name__ = typer.__qualname__ = name
    return intrinsic(typer)


high_word = _word_intrinsic("high_word", lambda builder, bits: builder.ashr(bits, _SHIFT_32))
low_word = _word_intrinsic("low_word", lambda builder, bits: builder.and_(bits, _WORD_MASK))


@intrinsic
def from_words(typingctx, hi, lo):
    if not (isinstance(hi, types.Integer) and isinstance(lo, types.Integer)):
        return None

    def codegen(context, builder, signature, args):
        hi64 = context.cast(builder, args[0], signature.args[0], types.int64)
        lo64 = context.cast(builder, args[1], signature.args[1], types.int64)
        bits = builder.or_(builder.shl(builder.and_(hi64, _WORD_MASK), _SHIFT_32),
                           builder.and_(lo64, _WORD_MASK))
        return builder.bitcast(bits, ir.DoubleType())

    return types.float64(hi, lo), codegen


@njit(cache=True, inline="always")
def clear_low_word(x):
    return from_words(high_word(x), 0)
