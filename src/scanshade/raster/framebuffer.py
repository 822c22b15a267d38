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
from numba import njit

from scanshade.lanes import lanes, run_lanes

_local = threading.local()


def scratch(slot: str, shape: tuple, dtype) -> np.ndarray:
    """This thread's buffer for `slot`, of the given shape; its contents are left from an earlier frame."""
    pool = _local.__dict__.setdefault("pool", {})
    buf = pool.get(slot)
    if buf is None or buf.shape != tuple(shape) or buf.dtype != np.dtype(dtype):
        pool[slot] = None   # let the old one go before the new one is made
        buf = pool[slot] = np.empty(shape, dtype)
    return buf


def color_target(height: int, width: int, out=None, channels: int = 3) -> np.ndarray:
    """The (height, width, channels) float32 array a frame ends in: `out` when given, else a new one."""
    shape = (height, width, channels)
    if out is None:
        return np.empty(shape, np.float32)
    if (not isinstance(out, np.ndarray) or out.shape != shape or out.dtype != np.float32
            or not out.flags.c_contiguous or not out.flags.writeable):
        raise ValueError(f"out must be a writable C-contiguous float32 array of shape {shape}")
    return out


def fill_color(out, rgb) -> None:
    """Every pixel of out set to rgb (a clear, glClear's color part)."""
    run_lanes(_fill_rows, lanes(out.shape[0]), out, rgb)


@njit(cache=True, nogil=True, error_model="numpy")
def _fill_rows(lane, lanes, out, rgb):
    """A lane's rows of fill_color: every lanes-th row."""
    block = pixel_block(rgb, out.dtype)
    flat = out.reshape(out.size)
    row = out.shape[1] * 3
    for y in range(lane, out.shape[0], lanes):
        fill_values(flat, y * row, (y + 1) * row, block)


# A plain function, called once per kernel call. Not inline="always": inlined ahead of a parallel
# loop (the rasterizer's, Numba 0.68), a helper with a loop silently broke the kernel (no fragment
# was drawn; tests/raster/test_buffers.py caught it).
@njit(cache=True)
def pixel_block(value, dtype):
    """One pixel's channels `value`, eight times over: what fill_values copies."""
    block = np.empty(8 * value.shape[0], dtype)
    for j in range(block.shape[0]):
        block[j] = value[j % value.shape[0]]
    return block


@njit(cache=True, inline="always")
def fill_values(flat, begin, end, block):
    """flat[begin:end] (whole pixels of K channels in a flattened C-contiguous buffer) set to a pixel's value.

    Copied eight pixels (8K values) at a time from `block` (pixel_block),
    the loop is wide vector stores; pixel by pixel and channel by channel,
    it would be K scalar stores a pixel. Flat indices, not a row's view:
    inside a parallel loop Numba may hoist a view out of the branch that
    guards it. The indices are unsigned: a signed one is wrapped if
    negative (Python's a[-1]), a select on every store that kept LLVM from
    vectorizing the loop (a 1920x1080 RGB frame filled in 2.5 ms, 0.9 ms
    unsigned).
    """
    size = block.shape[0]
    if size == 0:       # no channels: nothing to fill (and no step to take)
        return
    k = size // 8
    i = begin
    while i + size <= end:
        for j in range(size):
            flat[np.uint64(i + j)] = block[j]
        i += size
    while i < end:      # the last pixels, fewer than eight
        for j in range(k):
            flat[np.uint64(i + j)] = block[j]
        i += k


def flip_rows(src, out) -> None:
    """out = src upside down: window rows (y up) to image rows (row 0 at the top)."""
    run_lanes(_flip_rows, lanes(src.shape[0]), src, out)


@njit(cache=True, nogil=True, error_model="numpy")
def _flip_rows(lane, lanes, src, out):
    """A lane's rows of flip_rows: every lanes-th row."""
    height = src.shape[0]
    for y in range(lane, height, lanes):
        for x in range(src.shape[1]):
            for c in range(src.shape[2]):
                out[height - 1 - y, x, c] = src[y, x, c]
