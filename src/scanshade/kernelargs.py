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
