"""x ** e and D / |D| in arithmetic the loop vectorizer can widen (Phong shading's per-pixel loop).

The PyPI builds of llvmlite have no vector math library (SVML), so a
`**` in a loop is a scalar call to libm's pow, which keeps LLVM from
vectorizing the loop and costs about 70 cycles. `power` is instead built
from multiplies, adds, one division and bit operations, all of which the
vectorizer turns into SIMD instructions:

    x ** e = 2 ** (e * log2 x),    x = m * 2**k,  m in [sqrt(1/2), sqrt(2))
    log m  = 2 atanh(z) = 2 (z + z^3/3 + z^5/5 + ...),  z = (m - 1) / (m + 1), |z| < 0.1716
    2 ** y = 2**j * exp(f ln 2),   j = round(y), |f| <= 1/2

Precision: the atanh series is summed to z^13 (what is left is below
6.5e-13 absolute in log2 x) and exp's Taylor series to t^10/10! (below
3.2e-13 of the result for |t| <= ln(2)/2). The error in log2 x is
multiplied by e: for the lighting equation's range (x in [0, 1], e up to
the contract's 128) a result above 1e-15 is good to 5e-11 of itself, and
to 6e-11 at worst (a result near 2**-64, x near sqrt(2) times a power of
two); every result to 1e-12 absolute. Measured against numpy.power over a
million random pairs and the worst case (tests/shading/test_vecmath.py).
That is a thousandth of the float32 frame's own rounding (6e-8), so a
frame's colors match those of libm's pow except where a value lies within
1e-11 of a float32 rounding boundary.

Edges, as C's pow where the lighting equation meets them: x ** 0 = 1 for
every x >= 0 (0 ** 0 included); 0 ** e = 0 for e > 0; subnormal x are
scaled by 2**64 first, so (1e-310) ** 0.5 is 1e-155 and not 0; a result
below about 2**-1022 is 0 (its absolute error is that small). Unlike C's
pow, a NaN in either argument gives NaN, even with e = 0. The domain is
x >= 0, e >= 0, with results up to 2**1023 (an x above 1 raised that far
is clamped there, not inf).

`direction` is the light vector s = D / |D| and the distance |D| without
the branch light_point takes for a D whose square under- or overflows:
D is always scaled by a power of two, exactly.

Both are ordinary functions, not inlined by Numba: compiled once, not
once per lighting variant that uses them (a second of compile time each
time), and LLVM still inlines them into the loop it vectorizes (the
compiled pixel kernel calls neither; tests/shading/test_pixels.py).
"""

from __future__ import annotations

import math

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

CONTRACT = {"contract"}   # a*b+c as one fused multiply-add; no flag that assumes NaN or inf away
_LN2 = 0.6931471805599453
_INV_LN2 = 1.4426950408889634
_SQRT2 = 1.4142135623730951
_ATANH_SERIES = tuple(1.0 / k for k in range(13, 0, -2))            # 1/13, 1/11, ..., 1/3, 1 (in z^2)
_EXP_SERIES = tuple(1.0 / math.factorial(k) for k in range(10, -1, -1))  # 1/10!, ..., 1/1!, 1
_MANTISSA = 0x000FFFFFFFFFFFFF
_ONE_BITS = 0x3FF0000000000000


@intrinsic
def _bits(typingctx, x):
    """The IEEE bits of a float64, as an int64 (a bitcast: no instruction)."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))
    return types.int64(types.float64), codegen


@intrinsic
def _from_bits(typingctx, i):
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())
    return types.float64(types.int64), codegen


@njit(cache=True, error_model="numpy", inline="always")
def _horner(coefficients, t):
    """The polynomial with these coefficients (highest power first) at t."""
    p = 0.0
    for c in coefficients:
        p = p * t + c
    return p


@njit(cache=True, error_model="numpy", inline="always")
def log2(x):
    """log2 of a positive, normal x (the caller handles 0 and subnormals)."""
    bits = _bits(x)
    k = ((bits >> 52) & 0x7FF) - 1023
    m = _from_bits((bits & _MANTISSA) | _ONE_BITS)
    high = m > _SQRT2
    m = m * 0.5 if high else m
    k = k + 1 if high else k
    z = (m - 1.0) / (m + 1.0)
    s = _horner(_ATANH_SERIES, z * z)
    return k + (2.0 * _INV_LN2) * z * s


@njit(cache=True, error_model="numpy", inline="always")
def exp2(y):
    """2 ** y for y <= 1023; 0 below 2 ** -1022."""
    yc = min(max(y, -1100.0), 1023.0)
    j = int(yc + 0.5 + 1100.0) - 1100      # round half up, through a positive int (truncation = floor)
    t = (yc - j) * _LN2
    p = _horner(_EXP_SERIES, t)
    scale = _from_bits((max(j, -1022) + 1023) << 52)
    return p * scale if j >= -1022 else 0.0


@njit(cache=True, error_model="numpy", fastmath=CONTRACT)
def power(x, e):
    """x ** e for x >= 0, e >= 0, branch-free (see the module's note on precision)."""
    tiny = x < 2.2250738585072014e-308
    xs = x * 1.8446744073709552e19 if tiny else x          # 2**64: subnormals become normal
    lg = log2(xs) - (64.0 if tiny else 0.0)
    r = exp2(e * lg)
    r = 0.0 if x == 0.0 else r
    r = 1.0 if e == 0.0 else r
    return x + e if (x != x) | (e != e) else r            # NaN stays NaN


@njit(cache=True, error_model="numpy", fastmath=CONTRACT)
def direction(dx, dy, dz):
    """(D / |D|, |D|) for any finite D, branch-free, with one square root and one division.

    D is first multiplied by the power of two that brings its largest
    component into [1, 2) (exact: only the exponent changes; a subnormal
    one comes to [2**-52, 1), one of 2**1023 or more to [2, 4)), so |D|^2
    neither under- nor overflows however small or large D is. D = 0 (or
    not finite) gives s = 0 and |D| = max |D_i|.
    """
    big = max(max(abs(dx), abs(dy)), abs(dz))
    finite = (big > 0.0) & (big < np.inf)
    # the biased exponent e of big, kept where 2**(1023-e) is a normal number (subnormal big: e = 1)
    exponent = max(min((_bits(big) >> 52) & 0x7FF, 2045), 1)
    down, up = _from_bits((2046 - exponent) << 52), _from_bits(exponent << 52)   # 2**(1023-e), 2**(e-1023)
    ux, uy, uz = dx * down, dy * down, dz * down
    length = math.sqrt(ux * ux + uy * uy + uz * uz)
    unit = 1.0 / length if finite else 0.0
    if not finite:
        ux, uy, uz = 0.0, 0.0, 0.0
    return ux * unit, uy * unit, uz * unit, (length * up if finite else big)
