"""Transparency: every transparent fragment in front of the opaque depth, sorted per pixel, composited.

The contract: opaque surfaces are drawn first with depth writes; then the
transparent fragments that lie in front of the opaque depth are kept,
without depth writes, in a list per pixel, sorted by depth and composited
back to front over the opaque color, c = alpha c_front + (1 - alpha)
c_behind. Sorting per pixel, not per object, is what makes the picture
independent of the order of the objects in the file, and right for
surfaces that pass through each other.

The lists are built in two passes of the scanline walk over the
transparent triangles (the same edge walk and per-row anchoring as
raster/scanline.py, so a fragment has the depth and attributes the opaque
pass would give it): a first pass counts each pixel's fragments, a prefix
sum places the lists, and a second pass writes depth, face and
attributes. Both run in parallel over the same bands of rows as the
rasterizer, so no two threads write one pixel's count or list, and each
list is in submission order. The fragments are shaded like opaque pixels
(effects/passes.py); then each pixel's list is sorted by depth, ties by
the shaded color and alpha, so that even two fragments at the very same
depth come out the same whichever was listed first.

Cost: memory for every transparent fragment in front of the opaque depth
(depth, face, attributes), and a sort per pixel: insertion sort, fast for
the few layers a scene has, quadratic in a pixel's layer count.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from scanshade.kernelargs import as_attributes, as_input
from scanshade.raster.edges import edge_start, edge_step, first_row, sort_by_y
from scanshade.raster.scanline import _A, _IW, _Z, BAND, _anchor, _load_channels, _plane, bin_triangles


@njit(cache=True)
def _list_span(y, x_first, x_begin, x_end, row, gx, perspective, lo, hi, face, opaque_depth, write,
               cursor, frag_depth, frag_face, frag_attr):
    """Pixels [x_begin, x_end) of row y: count (write = False) or record the fragments in front."""
    width = opaque_depth.shape[1]
    k_attr = frag_attr.shape[1]
    found = 0
    for x in range(x_begin, x_end):
        k = x - x_first
        z = np.float32(min(max(row[_Z] + k * gx[_Z], lo[_Z]), hi[_Z]))
        if not z < opaque_depth[y, x]:
            continue
        found += 1
        pixel = y * width + x
        if not write:
            cursor[pixel] += 1
            continue
        i = cursor[pixel]
        cursor[pixel] = i + 1
        frag_depth[i] = z
        frag_face[i] = face
        scale = 1.0 / min(max(row[_IW] + k * gx[_IW], lo[_IW]), hi[_IW]) if perspective else 1.0
        for c in range(k_attr):
            value = (row[_A + c] + k * gx[_A + c]) * scale
            frag_attr[i, c] = min(max(value, lo[_A + c]), hi[_A + c])
    return found


@njit(cache=True)
def _list_triangle(t, band_y0, band_y1, xs, ys, zs, iws, attrs, tris, ids, perspective, vals, gx, gy, row,
                   lo, hi, opaque_depth, write, cursor, frag_depth, frag_face, frag_attr):
    """raster/scanline.py's _triangle, listing fragments instead of testing and writing depth."""
    width = opaque_depth.shape[1]
    v0, v1, v2 = sort_by_y(xs, ys, tris[t, 0], tris[t, 1], tris[t, 2])
    r_begin = max(first_row(ys[v0]), band_y0)
    r_end = min(first_row(ys[v2]), band_y1)
    if r_begin >= r_end:
        return 0
    verts = (v0, v1, v2)
    _load_channels(zs, iws, attrs, verts, perspective, vals, lo, hi)
    if not _plane(xs, ys, v0, v1, v2, vals, gx, gy):
        return 0
    det = (xs[v1] - xs[v0]) * (ys[v2] - ys[v0]) - (xs[v2] - xs[v0]) * (ys[v1] - ys[v0])
    major_left = det > 0
    r_mid = first_row(ys[v1])
    maj = edge_start(xs[v0], ys[v0], xs[v2], ys[v2], r_begin)
    q_maj, e_maj = maj[0], maj[1]
    found = 0
    y = r_begin
    for part in range(2):
        if part == 0:
            a, b, stop = v0, v1, min(r_mid, r_end)
        else:
            a, b, stop = v1, v2, r_end
        if y >= stop:
            continue
        mnr = edge_start(xs[a], ys[a], xs[b], ys[b], y)
        q_mnr, e_mnr = mnr[0], mnr[1]
        while y < stop:
            ql, qr = (q_maj, q_mnr) if major_left else (q_mnr, q_maj)
            if ql < qr:
                _anchor(xs, ys, v0, v1, v2, det, ql, y, vals, row)
                found += _list_span(y, ql, max(ql, 0), min(qr, width), row, gx, perspective, lo, hi, ids[t],
                                    opaque_depth, write, cursor, frag_depth, frag_face, frag_attr)
            q_maj, e_maj = edge_step(q_maj, e_maj, maj[2], maj[3], maj[4])
            q_mnr, e_mnr = edge_step(q_mnr, e_mnr, mnr[2], mnr[3], mnr[4])
            y += 1
    return found


@njit(cache=True, parallel=True)
def list_bands(xs, ys, zs, iws, attrs, tris, ids, perspective, band_start, band_tris, opaque_depth, write,
               cursor, frag_depth, frag_face, frag_attr):
    """Every band in parallel: count into cursor, or write at cursor (advancing it). Returns the fragments."""
    height = opaque_depth.shape[0]
    n_bands = band_start.shape[0] - 1
    n_chan = attrs.shape[1] + _A
    found = np.zeros(n_bands, np.int64)
    for b in prange(n_bands):
        vals = np.empty((3, n_chan))
        gx = np.empty(n_chan)
        gy = np.empty(n_chan)
        row = np.empty(n_chan)
        lo = np.empty(n_chan)
        hi = np.empty(n_chan)
        y0 = b * BAND
        y1 = min(y0 + BAND, height)
        for j in range(band_start[b], band_start[b + 1]):
            found[b] += _list_triangle(band_tris[j], y0, y1, xs, ys, zs, iws, attrs, tris, ids, perspective,
                                       vals, gx, gy, row, lo, hi, opaque_depth, write, cursor, frag_depth,
                                       frag_face, frag_attr)
    return found.sum()


def collect_fragments(xs, ys, zs, iws, attrs, tris, ids, opaque_depth, *, perspective=True):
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
    band_start, band_tris = bin_triangles(ys, tris, height)
    counts = np.zeros(height * width, np.int64)
    k_attr = attrs.shape[1]
    none_f, none_i, none_a = np.zeros(0, np.float32), np.zeros(0, np.int32), np.zeros((0, k_attr), np.float32)
    list_bands(xs, ys, zs, iws, attrs, tris, ids, bool(perspective), band_start, band_tris, opaque_depth, False,
               counts, none_f, none_i, none_a)
    offsets = np.concatenate(([0], np.cumsum(counts)))
    total = int(offsets[-1])
    depth, face, frag_attr = np.empty(total, np.float32), np.empty(total, np.int32), np.empty((total, k_attr), np.float32)
    cursor = offsets[:-1].copy()
    list_bands(xs, ys, zs, iws, attrs, tris, ids, bool(perspective), band_start, band_tris, opaque_depth, True,
               cursor, depth, face, frag_attr)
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
