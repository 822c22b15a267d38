"""The band calls of raster/scanline.py rely on Numba's `_nrt=False` option, a private one: it must
still take the reference counting out of a function that unpacks tuples of arrays."""

import numpy as np
from numba import njit

from scanshade.raster import scanline


def _unpacking(pair, n):
    total = 0.0
    for i in range(n):
        a, b = pair
        total += a[i % a.shape[0]] + b[i % b.shape[0]]
    return total


def _counts(function):
    function((np.ones(3), np.ones(2)), 5)
    ir = next(iter(function.inspect_llvm().values()))
    return ir.count("NRT_incref"), ir.count("NRT_decref")


def test_without_nrt_a_function_counts_no_references():
    with_nrt = _counts(njit(_unpacking))
    without = _counts(njit(_nrt=False)(_unpacking))
    assert with_nrt[0] > 0 and with_nrt[1] > 0   # what the option takes away is there by default
    assert without == (0, 0)


def test_the_band_calls_are_compiled_without_reference_counting():
    for function in (scanline._draw_band, scanline._draw_band_f32, scanline._list_band, scanline._list_band_f32):
        assert function.targetoptions["_nrt"] is False
        assert function.targetoptions["error_model"] == "numpy"
