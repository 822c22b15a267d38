"""Arguments as kernels see them: one Numba type for every array a kernel only reads."""

from __future__ import annotations

import numpy as np


def as_input(array, dtype) -> np.ndarray:
    """A C-contiguous, read-only view of an array a kernel only reads.

    Numba compiles a kernel once per argument type, and layout and
    writability are part of the type: a mesh's cached (read-only) faces and
    a fresh array would otherwise each compile the rasterizer, some 10 s.
    """
    view = np.ascontiguousarray(array, dtype=dtype).view()
    view.flags.writeable = False
    return view


def as_attributes(attrs, n_vertices: int) -> np.ndarray:
    """Per-vertex attributes as a read-only (n_vertices, K) float64 view (as_input).

    reshape(0, -1) is ambiguous to NumPy: with no vertices the channel
    count given is kept.
    """
    attrs = np.asarray(attrs, dtype=np.float64)
    if n_vertices:
        return as_input(attrs.reshape(n_vertices, -1), np.float64)
    return as_input(attrs.reshape(0, attrs.shape[-1] if attrs.ndim == 2 else 0), np.float64)


def one_triangle(channels: int = 3):
    """triangle_inputs of one triangle with `channels` attributes, and a counter: what the
    rasterizer's kernels are typed with when their signatures are built before a frame exists
    (compileahead.py). Its values are never drawn."""
    inputs = triangle_inputs(np.zeros(3), np.zeros(3), np.zeros(3), np.ones(3), np.zeros((3, channels)),
                             np.arange(3), np.zeros(1))
    return inputs, np.zeros(1, np.int64)   # a counter's type (tasks.task_counter, not called: nothing compiles)


def lane_types(args) -> tuple:
    """The Numba types of a lane kernel's arguments (lane, lanes, *args), as its dispatcher types them."""
    from numba import typeof

    return tuple(typeof(a) for a in (0, 1, *args))


def triangle_inputs(xs, ys, zs, iws, attrs, tris, ids):
    """The rasterizer's inputs (raster/scanline.py: rasterize) as every kernel of it takes them:
    snapped x, y int64; z, 1/w float64; attributes (as_attributes); (T, 3) int64 triangles; int32 ids."""
    return (as_input(xs, np.int64), as_input(ys, np.int64), as_input(zs, np.float64), as_input(iws, np.float64),
            as_attributes(attrs, len(xs)), as_input(np.reshape(tris, (-1, 3)), np.int64), as_input(ids, np.int32))
