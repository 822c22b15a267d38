"""Calling a kernel variant: one argument made a compile-time constant, the work spread over lanes.

The lighting kernels take the effect plan's feature bits as a Numba
literal (`literally(features)`), so each plan compiles its own machine
code with the switched-off terms absent. Called the ordinary way, Numba
first types such an argument as a plain int64 on every call and only then
retries with the literal, which costs a full type inference (about a
second) per call. Here the literal signature is built once, compiled or
loaded from the disk cache once, and its entry point called directly:
a few microseconds per call.

Lanes: a kernel whose first two parameters are ``lane, lanes`` is serial,
GIL-free code over its share of the work: every lanes-th block of a fixed
size, or tasks from a shared counter (raster/tasks.py), so what each
block computes never depends on the lane count. All lanes run at once,
one on the calling thread and the others on a pool of threads
(scanshade/lanes.py), as many lanes as Numba has threads. Every kernel of
a frame is built this way: a serial kernel compiles in about 40 % of the
time of a `parallel=True` one, whose parallel-loop machinery is compiled
for every variant. (Lanes beside Numba's own threads, while some kernels
were still `parallel=True`, measured a third slower: the two pools took
the cores from each other. With every kernel laned there are no others.)

Compiling: on a thread of its own (_on_compile_thread), at the same
shallow call depth whoever asks, so that a variant compiles as fast from
a test or a notebook as from a script.
"""

from __future__ import annotations

import gc
import inspect
import threading
from contextlib import contextmanager

import numba
import numpy as np
from numba.core import types

from scanshade.lanes import lanes, run_lanes, thread_count

# Numba's private C helper, used because it pays: it is how Numba's own dispatcher tells argument
# types apart, in 4 us a call where typing them with numba.typeof takes 80 us.
# tests/shading/test_variants.py fails if it goes or stops telling types apart.
try:
    from numba._dispatcher import compute_fingerprint
except ImportError:     # every call typed with numba.typeof, as correct and slower
    compute_fingerprint = None

_laned: dict[int, bool] = {}
# Variants already found, by kernel, literal and the arguments' fingerprints: typing a call's
# dozen arguments with numba.typeof takes some 80 us, a tenth of a small Phong frame's shading.
_known: dict[tuple, object] = {}


def call_variant(kernel, literal_index: int, *args, work: int | None = None):
    """kernel(*args), with args[literal_index] (an int) compiled in as a constant.

    A laned kernel runs on min(threads, work) lanes; `work` is its number
    of blocks (None: as many lanes as threads).
    """
    if not _is_laned(kernel):
        return _compiled(kernel, literal_index, args).entry_point(*args)
    n_lanes = thread_count() if work is None else lanes(work)
    run_lanes(_compiled(kernel, literal_index + 2, (0, 1) + args).entry_point, n_lanes, *args)
    return None


def _compiled(kernel, literal_index, args):
    try:
        key = (kernel, literal_index, int(args[literal_index])) + tuple(map(_type_key, args))
    except (TypeError, ValueError, NotImplementedError):    # a value with no fingerprint (or none at all)
        key = None
    compiled = _known.get(key)
    if compiled is not None:
        return compiled
    signature = tuple(types.literal(int(a)) if i == literal_index else numba.typeof(a) for i, a in enumerate(args))
    compiled = kernel.overloads.get(signature)
    if compiled is None:
        _on_compile_thread(kernel, signature)      # from the disk cache when it is there
        compiled = kernel.overloads[signature]
    if key is not None:
        _known[key] = compiled
    return compiled


def _type_key(value):
    """The argument's type as Numba's dispatcher tells types apart, in a microsecond. The
    fingerprint leaves out two things numba.typeof sees: an array's byte order (typeof refuses a
    non-native one) and an int beyond int64 (typed uint64); those go the slow way."""
    if isinstance(value, np.ndarray) and not value.dtype.isnative:
        raise ValueError("non-native byte order")
    if type(value) is int and not -2**63 <= value < 2**63:
        raise ValueError("beyond int64")
    return compute_fingerprint(value)


def _on_compile_thread(kernel, signature):
    """kernel.compile(signature) on a fresh thread, the collector paused; its error is raised here.

    CPython keeps a thread's frames in chunks of 16 KB: a call whose frame
    does not fit in the current chunk gets a new one, mapped on the call
    and unmapped on its return. Which of the compiler's calls land on a
    chunk boundary depends on how deep its caller already is, and when one
    in a hot loop does, every pass maps and unmaps 16 KB. Called from a
    test in pytest (about 30 frames down), two Phong variants made 388,000
    such munmap calls and the second compiled in 4.4 s; on a fresh thread,
    17,000 calls and 3.0 s. A fresh thread starts at the same shallow
    depth whoever calls.
    """
    failure = []

    def run():
        try:
            with _collector_paused():
                kernel.compile(signature)
        except BaseException as error:     # raised again on the caller's thread
            failure.append(error)

    worker = threading.Thread(target=run, name="scanshade-compile", daemon=True)
    worker.start()
    worker.join()
    if failure:
        raise failure[0]


@contextmanager
def _collector_paused():
    """Python's cyclic garbage collector off while a variant compiles.

    A compile allocates hundreds of thousands of objects, most of which
    outlive it (typing and IR caches), so the collector's passes keep
    walking them; in a large process (a test session, a notebook) those
    passes cost a fifth of a variant's compile time. The garbage left is
    collected when the collector runs again.
    """
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()


def _is_laned(kernel) -> bool:
    key = id(kernel)
    if key not in _laned:
        names = list(inspect.signature(kernel.py_func).parameters)[:2]
        _laned[key] = names == ["lane", "lanes"]
    return _laned[key]


def compiled_variants(kernel) -> list[int]:
    """The literal values a kernel has been specialized on in this process."""
    found = []
    for signature in kernel.signatures:
        for t in signature:
            if isinstance(t, types.IntegerLiteral):
                found.append(t.literal_value)
    return sorted(set(found))
