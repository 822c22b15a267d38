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
