"""Work handed out as threads come free: a shared counter each thread takes the next task from.

A fixed range of rows (or bands) for each thread, as Numba's `prange`
schedules them, makes a frame wait on a machine whose cores are shared
with other work: one thread is often slowed, and the frame waits for its
range while the others sit idle. Here each lane (scanshade/lanes.py)
takes tasks from a counter, by an atomic add, until none are left: a
slowed lane takes fewer, as OpenGL's llvmpipe hands out its tiles. The
rasterizer's bands, Phong's rows and the vertex lighting's blocks are
handed out this way.

Which lane draws a task never changes what is drawn in it: a task (a row
of pixels, a band of rows) writes only its own pixels, computed the same
way whoever takes it, so frames stay bit-identical for any thread count.

Numba does not see the atomic add as a write to the counter: a kernel
must not read the counter itself to learn what was done (Numba may move
the read). What a lane or a task needs to say, it writes to an array of
its own.
"""

from __future__ import annotations

import numpy as np
from numba import njit, types
from numba.extending import intrinsic


@intrinsic
def _fetch_add(typingctx, counter):
    """counter[0] += 1, atomically; returns the value before the add."""
    if not (isinstance(counter, types.Array) and counter.dtype == types.int64 and counter.ndim == 1):
        return None

    def codegen(context, builder, signature, args):
        array = context.make_array(signature.args[0])(context, builder, args[0])
        one = context.get_constant(types.int64, 1)
        return builder.atomic_rmw("add", array.data, one, "monotonic")

    return types.int64(counter), codegen


@intrinsic
def _fetch_add_n(typingctx, counter, n):
    """counter[0] += n, atomically; returns the value before the add."""
    if not (isinstance(counter, types.Array) and counter.dtype == types.int64 and counter.ndim == 1
            and isinstance(n, types.Integer)):
        return None

    def codegen(context, builder, signature, args):
        array = context.make_array(signature.args[0])(context, builder, args[0])
        amount = context.cast(builder, args[1], signature.args[1], types.int64)
        return builder.atomic_rmw("add", array.data, amount, "monotonic")

    return types.int64(counter, n), codegen


@njit(cache=True)
def reserve(counter, n):
    """Slots [start, start + n) of a list that lanes fill side by side: start, never given twice."""
    return _fetch_add_n(counter, n)


@njit(cache=True)
def task_counter():
    """A fresh counter: the first task taken from it is 0."""
    return np.zeros(1, np.int64)


@njit(cache=True)
def take(counter):
    """The next task of counter's (0, 1, 2, ...), never the same one twice, whichever lane asks."""
    return _fetch_add(counter)
