"""Transparency: every transparent fragment in front of the opaque depth, sorted per pixel, composited.

The contract: opaque surfaces are drawn first with depth writes; then the
transparent fragments that lie in front of the opaque depth are kept,
without depth writes, in a list per pixel, sorted by depth and composited
back to front over the opaque color, c = alpha c_front + (1 - alpha)
c_behind. Sorting per pixel, not per object, is what makes the picture
independent of the order of the objects in the file, and right for
surfaces that pass through each other.

The lists are built in two passes of the rasterizer's own scanline walk
over the transparent triangles (raster/scanline.py: list_bands, the walk
with raster/spans.py's list writer), so a fragment has the depth and
attributes the opaque pass would give it: a first pass counts each
pixel's fragments, a prefix sum places the lists, and a second pass
writes depth, face and attributes. Both run in parallel over the same
bands of rows as the rasterizer, so no two threads write one pixel's
count or list, and each list is in submission order. The fragments are
shaded like opaque pixels (effects/passes.py); then each pixel's list is
sorted by depth, ties by the shaded color and alpha, so that even two
fragments at the very same depth come out the same whichever was listed
first.

Cost: memory for every transparent fragment in front of the opaque depth
(depth, face, attributes), and a sort per pixel: insertion sort, fast for
the few layers a scene has, quadratic in a pixel's layer count.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from scanshade.kernelargs import as_attributes, as_input
from scanshade.raster.scanline import bin_triangles, list_kernel


def collect_fragments(xs, ys, zs, iws, attrs, tris, ids, opaque_depth, *, perspective=True, stepping="incremental"):
    """Every fragment of the triangles in front of opaque_depth (window rows), grouped by pixel.

    Takes what raster/scanline.rasterize takes. Returns (offsets, depth,
    face, attrs, pixel): pixel p's fragments are offsets[p]:offsets[p + 1],
    in submission order; pixel[k] = y * width + x of fragment k.
    """
    height, width = opaque_depth.shape
    attrs = as_attributes(attrs, len(xs))
    tris = as_input(np.reshape(tris, (-1, 3)), np.int64)
    xs, ys, ids = as_input(xs, np.int64), as_input(ys, np.int64), as_input(ids, np.int32)
    zs, iws = as_input(zs, np.float64), as_input(iws, np.float64)
    band_start, band_tris = bin_triangles(ys, tris, height, 0, 0)
    list_bands, anchored = list_kernel(stepping)
    counts = np.zeros(height * width, np.int64)
    k_attr = attrs.shape[1]
    none_f, none_i, none_a = np.zeros(0, np.float32), np.zeros(0, np.int32), np.zeros((0, k_attr), np.float32)
    list_bands(xs, ys, zs, iws, attrs, tris, ids, bool(perspective), anchored, band_start, band_tris, opaque_depth,
               False, counts, none_f, none_i, none_a)
    offsets = np.concatenate(([0], np.cumsum(counts)))
    total = int(offsets[-1])
    depth, face, frag_attr = np.empty(total, np.float32), np.empty(total, np.int32), np.empty((total, k_attr), np.float32)
    cursor = offsets[:-1].copy()
    list_bands(xs, ys, zs, iws, attrs, tris, ids, bool(perspective), anchored, band_start, band_tris, opaque_depth,
               True, cursor, depth, face, frag_attr)
    pixel = np.repeat(np.arange(height * width, dtype=np.int64), counts)
    return offsets, depth, face, frag_attr, pixel


@njit(cache=True, inline="always")
def _nearer(i, j, depth, color, alpha):
    """Fragment i before j: nearer, or at the same depth, lower in (r, g, b, alpha)."""
    if depth[i] != depth[j]:
        return depth[i] < depth[j]
    for c in range(3):
        if color[i, c] != color[j, c]:
            return color[i, c] < color[j, c]
    return alpha[i] < alpha[j]


@njit(cache=True, parallel=True)
def composite_lists(offsets, depth, color, alpha, longest, frame):
    """frame[y, x] = its fragments composited back to front over it: c = a c_front + (1 - a) c_behind.

    longest: the most fragments any pixel has (the sort's scratch size).
    """
    height, width = frame.shape[0], frame.shape[1]
    for y in prange(height):
        order = np.empty(longest, np.int64)
        for x in range(width):
            p = y * width + x
            start, n = offsets[p], offsets[p + 1] - offsets[p]
            if n == 0:
                continue
            for i in range(n):   # insertion sort, nearest first
                k = start + i
                j = i
                while j > 0 and _nearer(k, order[j - 1], depth, color, alpha):
                    order[j] = order[j - 1]
                    j -= 1
                order[j] = k
            r, g, b = float(frame[y, x, 0]), float(frame[y, x, 1]), float(frame[y, x, 2])
            for i in range(n - 1, -1, -1):
                k = order[i]
                a = float(alpha[k])
                r = a * color[k, 0] + (1.0 - a) * r
                g = a * color[k, 1] + (1.0 - a) * g
                b = a * color[k, 2] + (1.0 - a) * b
            frame[y, x, 0], frame[y, x, 1], frame[y, x, 2] = r, g, b


def composite(offsets, depth, color, alpha, frame) -> None:
    """Composite the pixel lists (collect_fragments' offsets) over frame, in place."""
    if len(depth):
        composite_lists(offsets, depth, np.ascontiguousarray(color, dtype=np.float32),
                        np.ascontiguousarray(alpha, dtype=np.float32), int(np.diff(offsets).max()), frame)
