"""Explicit fused multiply-adds for the ideal loop's hot arithmetic.

``fma(a, b, c)`` is ``a·b + c`` rounded once (IEEE 754 ``fusedMultiplyAdd``), compiled to
LLVM's ``llvm.fma`` intrinsic: one instruction on every CPU with FMA (x86-64 since 2013,
every 64-bit ARM), a correctly rounded library call elsewhere. Unlike ``fastmath``'s
``contract`` flag, which lets LLVM choose where to fuse (and it chose differently in a fresh
compile and a cached one, see :mod:`aeroguide._jit`), an explicit ``fma`` is the same
operation wherever and however it is compiled: the same bits compiled or loaded from the
cache, scalar or in SIMD lanes, on any machine.

The ideal loop's single run (:mod:`aeroguide.sim.kernel`) and its SIMD lanes
(:mod:`aeroguide.sim.lanes`) use these in the same places (their bits are compared); the
other loops (realistic, SIL plant, node) keep the plain products of :mod:`aeroguide.model`.

Examples
--------
>>> x = fma_axpy((1.0,) * 12, 0.1, (-10.0,) * 12)  # 1 + 0.1·(−10), rounded once
>>> x[0] == 1.0 + 0.1 * -10.0, x[0]  # the two roundings give 0; one shows 0.1's error
(False, -5.551115123125783e-17)
>>> fma(0.1, -10.0, 1.0) == x[0]  # the Python body (numba disabled) rounds the same way
True
"""

from __future__ import annotations

import math
from fractions import Fraction

from llvmlite import ir
from numba.core import types
from numba.extending import intrinsic, overload

from aeroguide._jit import inner, unrolled_tuple
from aeroguide.state import NX

__all__ = ["fma", "fma_axpy", "fma_mat3_vec", "is_diagonal", "mat3_vec_of"]


@intrinsic
def _llvm_fma(typingctx, a, b, c):
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        d = ir.DoubleType()
        fn = builder.module.declare_intrinsic("llvm.fma", [d], ir.FunctionType(d, [d, d, d]))
        return builder.call(fn, args)

    return sig, codegen


def fma(a: float, b: float, c: float) -> float:
    """``a·b + c`` with one rounding.

    Compiled code calls LLVM's ``llvm.fma``; this Python body (run where numba is disabled,
    ``NUMBA_DISABLE_JIT=1``) computes the same correctly rounded result exactly, with
    fractions.
    """
    a, b, c = float(a), float(b), float(c)
    if not all(math.isfinite(v) for v in (a, b, c)):
        return a * b + c
    exact = Fraction(a) * Fraction(b) + Fraction(c)
    if exact == 0:  # then a·b is a float and this sum is exact, with IEEE's sign of zero
        return a * b + c
    try:
        return float(exact)  # int / int: correctly rounded
    except OverflowError:
        return math.inf if exact > 0 else -math.inf


@overload(fma, jit_options={"cache": True})
def _fma_compiled(a, b, c):
    def impl(a, b, c):
        return _llvm_fma(float(a), float(b), float(c))

    return impl


@inner
def fma_mat3_vec(a, o, vx, vy, vz):
    """``A v`` for the row-major 3×3 matrix ``a[o:o + 9]`` (as
    :func:`aeroguide.model.layout.mat3_vec`), each row ``fma(a_2, v_z, fma(a_1, v_y,
    a_0 v_x))``."""
    return (
        fma(a[o + 2], vz, fma(a[o + 1], vy, a[o] * vx)),
        fma(a[o + 5], vz, fma(a[o + 4], vy, a[o + 3] * vx)),
        fma(a[o + 8], vz, fma(a[o + 7], vy, a[o + 6] * vx)),
    )


@inner
def is_diagonal(a, o):
    """Whether the row-major 3×3 matrix ``a[o:o + 9]`` is diagonal (its six other entries
    are zero)."""
    return (
        a[o + 1] == 0.0 and a[o + 2] == 0.0 and a[o + 3] == 0.0
        and a[o + 5] == 0.0 and a[o + 6] == 0.0 and a[o + 7] == 0.0
    )  # fmt: skip


@inner
def mat3_vec_of(diagonal, a, o, vx, vy, vz):
    """:func:`fma_mat3_vec`, or, if ``diagonal`` (the caller has checked the matrix with
    :func:`is_diagonal`), the three products of its diagonal alone.

    The two give the same numbers for a diagonal matrix and finite ``v`` (a row's zero
    products add nothing, up to the sign of a zero result); the diagonal form is three
    multiplications instead of nine and six additions. Callers pass a ``diagonal`` that is
    constant over their loop, so the branch is predicted (or hoisted out of the loop).
    """
    if diagonal:
        return a[o] * vx, a[o + 4] * vy, a[o + 8] * vz
    return fma_mat3_vec(a, o, vx, vy, vz)


fma_axpy = unrolled_tuple("fma_axpy", "x, h, k", "fma(h, k[{i}], x[{i}])", NX)
"""``x + h·k`` for state tuples (12 entries), each entry one :func:`fma`."""
getattr(fma_axpy, "py_func", fma_axpy).__globals__["fma"] = fma  # plain with NUMBA_DISABLE_JIT
