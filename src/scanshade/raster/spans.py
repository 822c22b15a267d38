"""The span writers: what the scanline walk (raster/scanline.py) does with each row's pixels.

The walk finds a triangle's rows and, on each, its pixels [x_begin, x_end)
and the channels at the span's first pixel x_first; a span writer is the
per-pixel loop over them. Every writer takes the same arguments,

    span(y, x_first, x_begin, x_end, length, row, gx, z_offset, lo, hi, tri_id, perspective, target)

with `row` the channels at pixel x_first of buffer row y (a scratch row
the writer may step in place), gx their step per pixel, `length` the
pixels of a block, lo and hi their ranges, and `target` a tuple of what this
writer alone needs (its buffers and switches), and returns the number of
fragments it wrote or found. The walk takes the writer as an argument,
which Numba compiles for the very function passed: one walk, compiled
once for each writer with the writer inlined into it (as Mesa's swrast
makes its span functions from one template). A compile-time choice, not
a branch in the span loop, and unlike a closure or a factory it keeps
the kernels in the disk cache. Where values are anchored is the walk's
decision; a writer only steps from the values it is handed.

Stepping across the span: c(x + 1) = c(x) + dc/dx, carried in blocks of
length = BLOCK = 8 lanes. Within a block lane k's value is c + k dc/dx;
then c += 8 dc/dx (exact to one rounding: 8 dc/dx is exact) for the next
block, in registers that stay live across the blocks. The anchored way
asks for one block as long as the span: the closed form c(x_first) +
k dc/dx of every pixel. So the writers' loops are the same for both ways,
a block's lanes one flat loop that LLVM makes vector code of. The `_f32` writers are the textbook's stepper
(stepping = "incremental-float32"), handed whole spans: the attributes
carried in float32, c(x + 1) = f32(c(x) + f32(dc/dx)), one pixel at a
time, and depth and 1/w in float64 blocks of 8 as in the default way.

Writers:
    depth_span      the depth test LESS, writing depth, id and attributes (rasterize)
    depth_span_f32  the same, attributes carried in float32
    list_span       the fragments in front of an opaque depth, counted or recorded
                    in per-pixel lists (transparency: effects/blend.py)
    list_span_f32   the same, attributes carried in float32

Channel layout of `row`, `gx`, `lo` and `hi`: depth at Z, 1/w at IW, then
the attributes from A on.
"""

from __future__ import annotations

import numpy as np
from numba import njit

Z, IW, A = 0, 1, 2   # the channel layout: depth, 1/w, attributes...
BLOCK = 8            # lanes per block: fixed, not the host's vector width, so bits never depend on the machine


@njit(cache=True, inline="always")
def _span(y, x_first, x_begin, x_end, length, row, gx, z_offset, perspective, planar, lo, hi, tri_id,
          depth, attr_buf, id_buf):
    """Pixels [x_begin, x_end) of buffer row y; `row` holds the channels at pixel x_first.

    Every channel is clamped to its range over the vertices (lo, hi): a
    center inside the triangle is a convex combination of them, so the
    clamp only ever removes rounding, and 1/w stays positive. With
    `planar` the attributes go to row planes, attr_buf[y, c, x]: a branch
    whose outcome never changes within a frame, so it is always predicted;
    taken as a compile-time constant instead, it would compile raster_lane
    once more for each layout (12 s a signature). Phong's six channels in
    planes take _span6 instead.
    """
    k_attr = attr_buf.shape[1] if planar else attr_buf.shape[2]
    written = 0
    # Unsigned indices: Numba wraps a negative signed index (Python's a[-1]) with a compare
    # and a select on every access; x and y here are never negative.
    row_y = np.uint64(y)
    xb = x_first
    while xb < x_end:
        xe = min(xb + length, x_end)
        for x in range(max(xb, x_begin), xe):
            k = x - xb
            at = np.uint64(x)
            z = np.float32(min(max(row[Z] + k * gx[Z], lo[Z]), hi[Z]) + z_offset)
            if z < depth[row_y, at]:
                depth[row_y, at] = z
                id_buf[row_y, at] = tri_id
                scale = 1.0 / min(max(row[IW] + k * gx[IW], lo[IW]), hi[IW]) if perspective else 1.0
                for c in range(k_attr):
                    value = (row[A + c] + k * gx[A + c]) * scale
                    value = min(max(value, lo[A + c]), hi[A + c])
                    if planar:
                        attr_buf[row_y, np.uint64(c), at] = value
                    else:
                        attr_buf[row_y, at, np.uint64(c)] = value
                written += 1
        _next_block(row, gx, length, k_attr + A)
        xb = xe
    return written


@njit(cache=True, inline="always")
def _next_block(row, gx, length, n):
    """c += length dc/dx: the next block's first values."""
    for c in range(n):
        row[c] += length * gx[c]


@njit(cache=True, inline="always")
def _span3(y, x_first, x_begin, x_end, length, row, gx, z_offset, lo, hi, tri_id, depth, attr_buf, id_buf):
    """_span for three attributes in perspective (a Gouraud color), every constant held in a register;
    its blocks as _span6's."""
    z0, dz, zlo, zhi = row[Z], gx[Z], lo[Z], hi[Z]
    w0, dw, wlo, whi = row[IW], gx[IW], lo[IW], hi[IW]
    a0, a1, a2 = row[A], row[A + 1], row[A + 2]
    d0, d1, d2 = gx[A], gx[A + 1], gx[A + 2]
    lo0, lo1, lo2 = lo[A], lo[A + 1], lo[A + 2]
    hi0, hi1, hi2 = hi[A], hi[A + 1], hi[A + 2]
    written = 0
    row_y = np.uint64(y)    # unsigned indices, as in _span
    xb = x_first
    while length == BLOCK and x_begin <= xb and xb + BLOCK <= x_end:   # whole blocks, a loop of a constant count
        for k in range(BLOCK):
            at = np.uint64(xb + k)
            z = np.float32(min(max(z0 + k * dz, zlo), zhi) + z_offset)
            if z < depth[row_y, at]:
                depth[row_y, at] = z
                id_buf[row_y, at] = tri_id
                scale = 1.0 / min(max(w0 + k * dw, wlo), whi)
                attr_buf[row_y, at, np.uint64(0)] = min(max((a0 + k * d0) * scale, lo0), hi0)
                attr_buf[row_y, at, np.uint64(1)] = min(max((a1 + k * d1) * scale, lo1), hi1)
                attr_buf[row_y, at, np.uint64(2)] = min(max((a2 + k * d2) * scale, lo2), hi2)
                written += 1
        z0, w0 = z0 + BLOCK * dz, w0 + BLOCK * dw
        a0, a1, a2 = a0 + BLOCK * d0, a1 + BLOCK * d1, a2 + BLOCK * d2
        xb += BLOCK
    for x in range(max(xb, x_begin), x_end):   # the last block, or the anchored way's whole span
        k = x - xb
        at = np.uint64(x)
        z = np.float32(min(max(z0 + k * dz, zlo), zhi) + z_offset)
        if z < depth[row_y, at]:
            depth[row_y, at] = z
            id_buf[row_y, at] = tri_id
            scale = 1.0 / min(max(w0 + k * dw, wlo), whi)
            attr_buf[row_y, at, np.uint64(0)] = min(max((a0 + k * d0) * scale, lo0), hi0)
            attr_buf[row_y, at, np.uint64(1)] = min(max((a1 + k * d1) * scale, lo1), hi1)
            attr_buf[row_y, at, np.uint64(2)] = min(max((a2 + k * d2) * scale, lo2), hi2)
            written += 1
    return written


@njit(cache=True, inline="always")
def _span6(y, x_first, x_begin, x_end, length, row, gx, z_offset, lo, hi, tri_id, depth, attr_buf, id_buf):
    """_span for Phong's six attributes (normal, eye position) in perspective and in row planes,
    every constant held in a register.

    _span reloads a channel's value, step and range from memory for every
    fragment, since a store to attr_buf might change them as far as LLVM
    knows. Held here in registers, the loop is vector code with the depth
    test as a store mask: the teapot's Phong rasterizer at 1920x1080 took
    9.3 against 11.3 ms on one thread (benchmarks/README.md). The same
    operations in the same order as _span, so the values are bit-identical.

    Whole blocks are a loop of the constant count BLOCK, which LLVM unrolls
    into vector code; the last block (and the anchored way's whole span)
    is a loop of its own. The pixel's code is written out in both: a loop
    of a variable count inside the loop over blocks took the 200k-triangle
    sphere's Phong rasterizer 1.3 to 1.5 times as long, in either way of
    stepping, and so did the pixel as an inlined helper taking tuples.
    """
    z0, dz, zlo, zhi = row[Z], gx[Z], lo[Z], hi[Z]
    w0, dw, wlo, whi = row[IW], gx[IW], lo[IW], hi[IW]
    a0, a1, a2, a3, a4, a5 = row[A], row[A + 1], row[A + 2], row[A + 3], row[A + 4], row[A + 5]
    d0, d1, d2, d3, d4, d5 = gx[A], gx[A + 1], gx[A + 2], gx[A + 3], gx[A + 4], gx[A + 5]
    lo0, lo1, lo2, lo3, lo4, lo5 = lo[A], lo[A + 1], lo[A + 2], lo[A + 3], lo[A + 4], lo[A + 5]
    hi0, hi1, hi2, hi3, hi4, hi5 = hi[A], hi[A + 1], hi[A + 2], hi[A + 3], hi[A + 4], hi[A + 5]
    written = 0
    row_y = np.uint64(y)    # unsigned indices, as in _span
    xb = x_first
    while length == BLOCK and x_begin <= xb and xb + BLOCK <= x_end:   # whole blocks, a loop of a constant count
        for k in range(BLOCK):
            at = np.uint64(xb + k)
            z = np.float32(min(max(z0 + k * dz, zlo), zhi) + z_offset)
            if z < depth[row_y, at]:
                depth[row_y, at] = z
                id_buf[row_y, at] = tri_id
                scale = 1.0 / min(max(w0 + k * dw, wlo), whi)
                attr_buf[row_y, np.uint64(0), at] = min(max((a0 + k * d0) * scale, lo0), hi0)
                attr_buf[row_y, np.uint64(1), at] = min(max((a1 + k * d1) * scale, lo1), hi1)
                attr_buf[row_y, np.uint64(2), at] = min(max((a2 + k * d2) * scale, lo2), hi2)
                attr_buf[row_y, np.uint64(3), at] = min(max((a3 + k * d3) * scale, lo3), hi3)
                attr_buf[row_y, np.uint64(4), at] = min(max((a4 + k * d4) * scale, lo4), hi4)
                attr_buf[row_y, np.uint64(5), at] = min(max((a5 + k * d5) * scale, lo5), hi5)
                written += 1
        z0, w0 = z0 + BLOCK * dz, w0 + BLOCK * dw
        a0, a1, a2 = a0 + BLOCK * d0, a1 + BLOCK * d1, a2 + BLOCK * d2
        a3, a4, a5 = a3 + BLOCK * d3, a4 + BLOCK * d4, a5 + BLOCK * d5
        xb += BLOCK
    for x in range(max(xb, x_begin), x_end):   # the last block, or the anchored way's whole span
        k = x - xb
        at = np.uint64(x)
        z = np.float32(min(max(z0 + k * dz, zlo), zhi) + z_offset)
        if z < depth[row_y, at]:
            depth[row_y, at] = z
            id_buf[row_y, at] = tri_id
            scale = 1.0 / min(max(w0 + k * dw, wlo), whi)
            attr_buf[row_y, np.uint64(0), at] = min(max((a0 + k * d0) * scale, lo0), hi0)
            attr_buf[row_y, np.uint64(1), at] = min(max((a1 + k * d1) * scale, lo1), hi1)
            attr_buf[row_y, np.uint64(2), at] = min(max((a2 + k * d2) * scale, lo2), hi2)
            attr_buf[row_y, np.uint64(3), at] = min(max((a3 + k * d3) * scale, lo3), hi3)
            attr_buf[row_y, np.uint64(4), at] = min(max((a4 + k * d4) * scale, lo4), hi4)
            attr_buf[row_y, np.uint64(5), at] = min(max((a5 + k * d5) * scale, lo5), hi5)
            written += 1
    return written


@njit(cache=True, inline="always")
def depth_span(y, x_first, x_begin, x_end, length, row, gx, z_offset, lo, hi, tri_id, perspective, target):
    """The depth-tested span writer; target = (planar, depth, attr_buf, id_buf).

    Gouraud's three channels and Phong's six in planes, the frames' common
    cases, take loops of their own with every constant in a register.
    """
    planar, depth, attr_buf, id_buf = target
    k_attr = attr_buf.shape[1] if planar else attr_buf.shape[2]
    if k_attr == 3 and perspective and not planar:
        return _span3(y, x_first, x_begin, x_end, length, row, gx, z_offset, lo, hi, tri_id, depth, attr_buf, id_buf)
    if k_attr == 6 and perspective and planar:
        return _span6(y, x_first, x_begin, x_end, length, row, gx, z_offset, lo, hi, tri_id, depth, attr_buf, id_buf)
    return _span(y, x_first, x_begin, x_end, length, row, gx, z_offset, perspective, planar,
                 lo, hi, tri_id, depth, attr_buf, id_buf)


@njit(cache=True, inline="always")
def list_span(y, x_first, x_begin, x_end, length, row, gx, z_offset, lo, hi, tri_id, perspective, target):
    """The list writer; target = (write, opaque_depth, cursor, frag_depth, frag_face, frag_attr).

    Keeps the fragments in front of opaque_depth (window rows), without
    depth writes and without polygon offset (z_offset is not used). With
    write False it counts them, cursor[y * width + x] += 1; with write True
    it records fragment i = cursor[pixel] (advancing it): depth, face
    (tri_id) and attributes. Two passes with the same walk find the same
    fragments, so the counts place the records exactly.
    """
    write, opaque_depth, cursor, frag_depth, frag_face, frag_attr = target
    width = opaque_depth.shape[1]
    k_attr = frag_attr.shape[1]
    found = 0
    xb = x_first
    while xb < x_end:
        xe = min(xb + length, x_end)
        for x in range(max(xb, x_begin), xe):
            k = x - xb
            z = np.float32(min(max(row[Z] + k * gx[Z], lo[Z]), hi[Z]))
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
            frag_face[i] = tri_id
            scale = 1.0 / min(max(row[IW] + k * gx[IW], lo[IW]), hi[IW]) if perspective else 1.0
            for c in range(k_attr):
                value = (row[A + c] + k * gx[A + c]) * scale
                frag_attr[i, c] = min(max(value, lo[A + c]), hi[A + c])
        _next_block(row, gx, length, k_attr + A)
        xb = xe
    return found


@njit(cache=True, inline="always")
def _f32(value):
    """A value rounded to float32 and held in float64: float64 arithmetic on such values, rounded to
    float32 after each operation, is float32 arithmetic exactly (53 >= 2 * 24 + 2 bits)."""
    return np.float64(np.float32(value))


@njit(cache=True, inline="always")
def settle_f32(row, n):
    """The attributes of a carried row as float32 values (the textbook's stepper); depth, 1/w stay."""
    for c in range(A, n):
        row[c] = _f32(row[c])


@njit(cache=True, inline="always")
def settle_f64(row, n):
    """Float64 rows are carried as they are."""


@njit(cache=True, inline="always")
def _f32_start(row, gx, base, step, n):
    """base: the span's float32 attribute accumulators; step: their float32 steps."""
    for c in range(A, n):
        base[c] = _f32(row[c])
        step[c] = _f32(gx[c])


@njit(cache=True, inline="always")
def depth_span_f32(y, x_first, x_begin, x_end, length, row, gx, z_offset, lo, hi, tri_id, perspective, target):
    """depth_span with the attributes carried in float32, one pixel at a time; target as depth_span's,
    plus two scratch rows: the float32 accumulators and their steps."""
    planar, depth, attr_buf, id_buf, base, step = target
    k_attr = attr_buf.shape[1] if planar else attr_buf.shape[2]
    n = k_attr + A
    _f32_start(row, gx, base, step, n)
    z0, dz, w0, dw = row[Z], gx[Z], row[IW], gx[IW]
    written = 0
    row_y = np.uint64(y)
    for x in range(x_begin, x_end):
        k = x - x_first
        at = np.uint64(x)
        j = k % BLOCK                  # depth and 1/w in blocks, as the default way
        if j == 0 and k > 0:
            z0, w0 = z0 + BLOCK * dz, w0 + BLOCK * dw
        z = np.float32(min(max(z0 + j * dz, lo[Z]), hi[Z]) + z_offset)
        if z < depth[row_y, at]:
            depth[row_y, at] = z
            id_buf[row_y, at] = tri_id
            scale = 1.0 / min(max(w0 + j * dw, lo[IW]), hi[IW]) if perspective else 1.0
            for c in range(k_attr):
                value = min(max(base[A + c] * scale, lo[A + c]), hi[A + c])
                if planar:
                    attr_buf[row_y, np.uint64(c), at] = value
                else:
                    attr_buf[row_y, at, np.uint64(c)] = value
            written += 1
        for c in range(A, n):
            base[c] = _f32(base[c] + step[c])
    return written


@njit(cache=True, inline="always")
def list_span_f32(y, x_first, x_begin, x_end, length, row, gx, z_offset, lo, hi, tri_id, perspective, target):
    """list_span with the attributes carried in float32, one pixel at a time; target as list_span's,
    plus two scratch rows: the float32 accumulators and their steps."""
    write, opaque_depth, cursor, frag_depth, frag_face, frag_attr, base, step = target
    width = opaque_depth.shape[1]
    k_attr = frag_attr.shape[1]
    n = k_attr + A
    _f32_start(row, gx, base, step, n)
    z0, dz, w0, dw = row[Z], gx[Z], row[IW], gx[IW]
    found = 0
    for x in range(x_begin, x_end):
        k = x - x_first
        j = k % BLOCK
        if j == 0 and k > 0:
            z0, w0 = z0 + BLOCK * dz, w0 + BLOCK * dw
        z = np.float32(min(max(z0 + j * dz, lo[Z]), hi[Z]))
        if z < opaque_depth[y, x]:
            found += 1
            pixel = y * width + x
            if not write:
                cursor[pixel] += 1
            else:
                i = cursor[pixel]
                cursor[pixel] = i + 1
                frag_depth[i] = z
                frag_face[i] = tri_id
                scale = 1.0 / min(max(w0 + j * dw, lo[IW]), hi[IW]) if perspective else 1.0
                for c in range(k_attr):
                    frag_attr[i, c] = min(max(base[A + c] * scale, lo[A + c]), hi[A + c])
        for c in range(A, n):
            base[c] = _f32(base[c] + step[c])
    return found
