"""Calling kernels through shading/variants.py: compiled on a thread of their own, errors raised to the caller."""

import threading

import numba
import numpy as np
import pytest
from numba import literally, njit
from numba.core import event

from scanshade.shading.variants import call_variant, compiled_variants


# Not cached: every test process compiles them, so the compile itself can be watched.
@njit
def _scaled(values, factor):
    literally(factor)
    return values.sum() * factor


@njit
def _ill_typed(values, factor):
    literally(factor)
    return values + "not a number"


class _CompileThreads(event.Listener):
    def __init__(self):
        self.names = []

    def on_start(self, ev):
        self.names.append(threading.current_thread().name)

    def on_end(self, ev):
        pass


def _watched(call):
    listener = _CompileThreads()
    with event.install_listener("numba:compile", listener):
        result = call()
    return result, listener.names


def test_a_variant_compiles_on_the_compile_thread_and_returns_its_value():
    values = np.arange(5.0)
    result, threads = _watched(lambda: call_variant(_scaled, 1, values, 3))
    assert result == 30.0
    assert threads and set(threads) == {"scanshade-compile"}
    assert threading.current_thread().name not in threads
    assert compiled_variants(_scaled) == [3]
    again, threads = _watched(lambda: call_variant(_scaled, 1, values, 3))
    assert again == 30.0 and threads == []      # compiled once, then called directly


def test_a_failed_compile_raises_on_the_callers_thread():
    with pytest.raises(numba.TypingError, match="not a number"):
        call_variant(_ill_typed, 1, np.arange(3.0), 2)


@njit
def _first(values, factor):
    literally(factor)
    return values[0] * factor


def test_a_found_variant_is_only_reused_for_the_same_literal_and_argument_types():
    # The lookup keys on the literal and on each argument's type as Numba tells them apart:
    # dtype, dimensions, layout, writability. Each of these calls needs a variant of its own.
    values = np.array([1.5, 2.0, 3.0])
    read_only = values.view()
    read_only.flags.writeable = False
    calls = [(values, 2, 3.0), (values, 4, 6.0), (values.astype(np.float32), 2, 3.0), (read_only, 2, 3.0),
             (values[::2], 2, 3.0), (np.array([7, 8]), 2, 14)]
    for array, factor, expected in calls:
        result, threads = _watched(lambda: call_variant(_first, 1, array, factor))
        assert result == expected and threads and set(threads) == {"scanshade-compile"}
    for array, factor, expected in calls:      # every one found again, none compiled
        result, threads = _watched(lambda: call_variant(_first, 1, array, factor))
        assert result == expected and threads == []
    assert len(_first.overloads) == len(calls)
    assert compiled_variants(_first) == [2, 4]


@njit
def _pair(n, factor):
    literally(factor)
    return n, factor


def test_what_the_fingerprints_leave_out_is_typed_the_slow_way():
    # A big-endian array fingerprints like a native one and an int past int64 like any int;
    # found by fingerprint they would reuse the native and the int64 variant.
    native = np.array([1.5, 2.0])
    assert call_variant(_first, 1, native, 2) == 3.0
    with pytest.raises(numba.core.errors.NumbaValueError, match="Unsupported array dtype: >f8"):
        call_variant(_first, 1, native.astype(">f8"), 2)
    assert call_variant(_pair, 1, 3, 1) == (3, 1)
    assert call_variant(_pair, 1, 2**63, 1) == (2**63, 1)      # a uint64 variant of its own
    assert len(_pair.overloads) == 2


def test_numbas_private_fingerprint_is_there_and_tells_types_apart():
    # call_variant's fast lookup rests on numba._dispatcher.compute_fingerprint (private).
    from scanshade.shading import variants

    assert variants.compute_fingerprint is not None
    a, b = np.zeros(3), np.ones(5)
    fp = variants.compute_fingerprint
    assert fp(a) == fp(b)
    assert len({fp(a), fp(a.astype(np.float32)), fp(a[::2]), fp(np.zeros((2, 2))), fp(3), fp(3.0)}) == 6
