"""Frame buffers: the color target a frame is drawn into, and scratch buffers reused between frames.

A frame's depth and id buffers (and Phong's attribute buffer) never leave
the pipeline, so each thread keeps the last ones it used and the next
frame of the same size draws into them again: fresh memory costs a page
fault per 4 KiB on first touch, more than the clear itself. The bands of
raster/scanline.py clear them, each band its own rows.
"""

from __future__ import annotations

import threading

import numpy as np
from numba import njit, prange

_local = threading.local()


def scratch(slot: str, shape: tuple, dtype) -> np.ndarray:
    """This thread's buffer for `slot`, of the given shape; its contents are left from an earlier frame."""
    pool = _local.__dict__.setdefault("pool", {})
    buf = pool.get(slot)
    if buf is None or buf.shape != tuple(shape) or buf.dtype != np.dtype(dtype):
        pool[slot] = None   # let the old one go before the new one is made
        buf = pool[slot] = np.empty(shape, dtype)
    return buf


def color_target(height: int, width: int, out=None) -> np.ndarray:
    """The (height, width, 3) float32 array a frame ends in: `out` when given, else a new one."""
    if out is None:
        return np.empty((height, width, 3), np.float32)
    if (not isinstance(out, np.ndarray) or out.shape != (height, width, 3) or out.dtype != np.float32
            or not out.flags.c_contiguous or not out.flags.writeable):
        raise ValueError(f"out must be a writable C-contiguous float32 array of shape {(height, width, 3)}")
    return out


@njit(cache=True, parallel=True)
def fill_color(out, rgb):
    """Every pixel of out set to rgb (a clear, glClear's color part)."""
    for y in prange(out.shape[0]):
        for x in range(out.shape[1]):
            out[y, x, 0] = rgb[0]
            out[y, x, 1] = rgb[1]
            out[y, x, 2] = rgb[2]


@njit(cache=True, parallel=True)
def flip_rows(src, out):
    """out = src upside down: window rows (y up) to image rows (row 0 at the top)."""
    height = src.shape[0]
    for y in prange(height):
        for x in range(src.shape[1]):
            for c in range(src.shape[2]):
                out[height - 1 - y, x, c] = src[y, x, c]
