"""The scanline walk: bands of rows, active edges, spans, values stepped down the edges and across.

Every triangle is set up from its snapped vertices (raster/edges.py): its
edge table is the major edge eMaj (vMin -> vMax) and the two minor edges
eBot (vMin -> vMid) and eTop (vMid -> vMax). Each scanline's span runs from
the left edge's first pixel ql to the right edge's, both stepped exactly
in integers (the DDA). Every interpolated quantity (depth, 1/w, and K
attributes) is a plane over the window, and is carried in one of three
ways ([render] stepping):

  incremental (the default)
    down the edge:   C(y + 1) = C(y) + R(s)        s = ql(y + 1) - ql(y), step_q or step_q + 1
    across the span: c(x + 1) = c(x) + dcdx        in blocks of 8: c_j = c + j dcdx, then c += 8 dcdx
  anchored
    every row:       C(y) = (E0 c0 + E1 c1 + E2 c2) / det
    across the span: c(ql + k) = C(y) + k dcdx     (the closed form: one block)
  incremental-float32 (the textbook's stepper)
    as incremental, the attributes carried in float32 one pixel at a time;
    depth and 1/w as in incremental, so visibility is the same

with E0, E1, E2 the edge functions of a pixel center over the snapped
triangle: exact integers (raster/edges.py bounds them below 2^59) whose
sum is det, twice the triangle's area in 1/256 px units. R(s), the row
step, is made of the exact integer increments of the edge functions for
the move (s, 1), divided by det: sum of dE_i / det c_i. Never dcdy +
s dcdx, which would multiply a sliver's huge dcdx by the x advance.

Anchors, exactly where the structure forces them, and nowhere else:
- at a triangle's first row with pixels on screen in each 16-row band
  (bands run in parallel and must not depend on each other);
- after a row whose span was empty or off screen;
- at x_begin of a span clipped on the left (a guard-band span can start
  2^19 px off screen), while C(y) at ql goes on down the edge.

Precision (u = 2^-53, the unit roundoff of float64; M = max|c_i|; r the
range of a channel's vertex values; m the rows since the row's anchor,
m < 16; b the blocks and k the pixels since the span's first value):
- An anchor is a convex combination whose weights E_i / det are exact up
  to three roundings: |C - c| <= 6u M.
- dcdx errs by less than 5u (|d1| |e2y| + |d2| |e1y|) / |det| <=
  10u r h / |det| (d the value differences, e the edge vectors, h the
  triangle's height), while a row's span is a chord of the triangle, at
  most |det| / h long: k times the error of dcdx stays below 10u r,
  however long the span. A sliver's huge dcdx comes with a
  proportionally short span.
- A row step's weights dE_i / det change barycentric weights between two
  centers inside the triangle, each at most 1 in magnitude: R(s) errs by
  at most 6u M, and its addition by u M, 7u M a row.
- A block step c += 8 dcdx rounds once (8 dcdx is exact): u M a block.
So, screen-linear:
  anchored:             |c - exact| <= 12u (M + r)                      flat in k and m
  incremental:          |c - exact| <= u (14 + 7m + b) M + 10u r         b = k / 8
  incremental-float32:  |c - exact| <= u32 (2 + k + 2m) M + u32 r        u32 = 2^-24
At the far end of a 16384-px span the default's bound is about
2.3e-13 M (measured: 2e-14 M), far inside 1e-10; the float32 stepper's is
1e-3 M (measured: 3e-4 M), which an 8-bit picture shows on a faint ramp
(tests/robust/test_stepping.py; `scanshade bench --stepping all`). In
perspective c/w and 1/w each carry that error and their quotient about
w_max / w_min times it. The frame's buffers are float32, whose own
rounding, 2^-24 of the magnitude, is larger than the default's error at
every span length: in float32 frames the default and the anchored way
differ at one value in millions. Finally every channel, depth and 1/w
too, is clamped to its range over the three vertices, since a pixel
center inside the triangle is a convex combination of them: rounding can
never overshoot, and 1/w stays positive, in every way.

Perspective: with `perspective` the attributes are stepped as c/w with 1/w
beside them and divided per pixel (OpenGL's result); otherwise they are
stepped as given (the classic screen-linear Gouraud). Depth is window z,
affine in screen space either way; test LESS against a float32 buffer
(the candidate rounded to float32 first, so a surface drawn twice never
wins against itself).

One walk: the rows, spans and anchors above are found by one walk
(_walk) for every use of it, and what is done with a span's pixels is a
span writer (raster/spans.py) that the walk takes as an argument, compiled
into each band kernel: raster_lane draws with the depth-tested writer,
list_bands lists transparent fragments with the list writer. The walk
decides where the values are anchored and hands the writer the row's
values at the span's first pixel, so a fragment of a list has the bits
the depth-tested writer would draw, and how values are stepped is
decided in one place for every writer.

Parallelism: bands are disjoint sets of rows and a fixed size independent
of the thread count; each band walks its own list of triangles in
submission order, so no two threads write one pixel and the image is
bit-identical for any number of threads. Binning itself runs in chunks of
a fixed number of triangles, each chunk's entries placed after those of
every earlier chunk, so the lists do not depend on the threads either.

Speed and compile time: a band is drawn by one call (_draw_band,
_list_band), into which the walk, every helper and the span writer are
inlined. A call that passes an array counts references to it atomically,
and with two threads drawing into one frame that count would be
contended for at every triangle and span: once a band it costs nothing.
A lane (raster_lane, run on every thread at once: scanshade/lanes.py) is
serial code that takes bands from a shared counter: as the body of a
`parallel=True` loop of lanes the same code took 17 s to compile, as a
lane 10 s; and inlined into such a loop's body, Numba's parallel passes
went over the whole walk and doubled that again.
A triangle's channels and gradients are set up at its first pixel, not
when its rows are found: most triangles of a dense mesh cover no pixel
center at all, and their walk is only the exact integer edge steps.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from scanshade.kernelargs import as_input, lane_types, one_triangle, triangle_inputs
from scanshade.raster.edges import HALF, SUBPIXEL, edge_start, edge_step, first_row, row_range, sort_by_y
from scanshade.raster.framebuffer import fill_values, pixel_block
from scanshade.raster.spans import (A, BLOCK, IW, Z, depth_span, depth_span_f32, list_span, list_span_f32,
                                    settle_f32, settle_f64)
from scanshade.lanes import lanes, run_lanes
from scanshade.raster.tasks import take, task_counter

BAND = 16
POLYGON_OFFSET_UNITS = 2.0 ** -24   # glPolygonOffset's unit r: the smallest step of a 24-bit depth
_BIN_CHUNK = 4096   # triangles binned per lane's task: a fixed size, so the lists never depend on threads


@njit(cache=True, inline="always")
def _band_range(ys, tris, t, height, below, above):
    """Bands [first, end) whose rows triangle t's row range meets on screen (empty when none); the
    range taken `below` and `above` (1/256 px) wider, for samples off the pixel centers."""
    r0, r1 = row_range(ys, tris[t, 0], tris[t, 1], tris[t, 2], below, above)
    r0, r1 = max(r0, 0), min(r1, height)
    if r0 >= r1:
        return 0, 0
    return r0 // BAND, (r1 - 1) // BAND + 1


def bin_triangles(ys, tris, height, below, above):
    """Triangles per band, as CSR (band_start, band_tris), in submission order. below and above
    widen each triangle's rows (raster/multisample.py: its samples lie off the centers).

    Chunks of _BIN_CHUNK triangles count and then write their entries on
    lanes (_bin_lane); a chunk's entries for a band go after those of every
    earlier chunk, so each band's list is in submission order for any
    thread count.
    """
    n_bands = (height + BAND - 1) // BAND
    n_chunks = -(-len(tris) // _BIN_CHUNK)
    cursor = np.zeros((n_chunks, n_bands), np.int64)
    ys, tris = as_input(ys, np.int64), as_input(tris, np.int64)
    none = np.zeros(0, np.int64)
    run_lanes(_bin_lane, lanes(n_chunks), ys, tris, height, below, above, task_counter(), cursor, none, False)
    band_start = np.zeros(n_bands + 1, np.int64)
    np.cumsum(cursor.sum(axis=0), out=band_start[1:])
    first = band_start[:-1] + np.cumsum(cursor, axis=0) - cursor   # each chunk's first slot in each band
    band_tris = np.empty(int(band_start[-1]), np.int64)
    run_lanes(_bin_lane, lanes(n_chunks), ys, tris, height, below, above, task_counter(), first, band_tris, True)
    return band_start, band_tris


@njit(cache=True, nogil=True, error_model="numpy")
def _bin_lane(lane, lanes, ys, tris, height, below, above, chunks, cursor, band_tris, write):
    """One lane of binning: chunks taken from the counter `chunks`; each triangle's bands counted
    (cursor[chunk, band] += 1), or with write, its entries written at cursor, advancing it."""
    n_tris = tris.shape[0]
    c = take(chunks)
    while c < cursor.shape[0]:
        for t in range(c * _BIN_CHUNK, min((c + 1) * _BIN_CHUNK, n_tris)):
            b0, b1 = _band_range(ys, tris, t, height, below, above)
            for b in range(b0, b1):
                if write:
                    band_tris[cursor[c, b]] = t
                cursor[c, b] += 1
        c = take(chunks)


@njit(cache=True, inline="always")
def _plane(xs, ys, v0, v1, v2, vals, gx, gy):
    """Gradients of every channel over the snapped triangle; False when it has no area."""
    e1x, e1y = xs[v1] - xs[v0], ys[v1] - ys[v0]
    e2x, e2y = xs[v2] - xs[v0], ys[v2] - ys[v0]
    det_fixed = e1x * e2y - e2x * e1y
    if det_fixed == 0:
        return False
    s = 1.0 / SUBPIXEL
    det = det_fixed * s * s
    for c in range(vals.shape[1]):
        d1 = vals[1, c] - vals[0, c]
        d2 = vals[2, c] - vals[0, c]
        gx[c] = (d1 * e2y * s - d2 * e1y * s) / det
        gy[c] = (d2 * e1x * s - d1 * e2x * s) / det
    return True


@njit(cache=True, inline="always")
def _load_channels(zs, iws, attrs, verts, perspective, vals, lo, hi):
    """Per-vertex channel values: z, 1/w, then attributes (times 1/w in perspective).

    lo and hi get every channel's range over the three vertices, as the
    pixel sees it: depth, 1/w, then the attributes themselves (not times 1/w).
    """
    k_attr = attrs.shape[1]
    for i in range(3):
        v = verts[i]
        vals[i, Z] = zs[v]
        vals[i, IW] = iws[v] if perspective else 1.0
        for c in range(k_attr):
            vals[i, A + c] = attrs[v, c] * vals[i, IW]
    for c in range(A):
        lo[c] = min(vals[0, c], vals[1, c], vals[2, c])
        hi[c] = max(vals[0, c], vals[1, c], vals[2, c])
    for c in range(k_attr):
        lo[A + c] = min(attrs[verts[0], c], attrs[verts[1], c], attrs[verts[2], c])
        hi[A + c] = max(attrs[verts[0], c], attrs[verts[1], c], attrs[verts[2], c])


@njit(cache=True, inline="always")
def _anchor(xs, ys, v0, v1, v2, det, qx, y, vals, row):
    """The channels at the center of pixel (qx, y): a convex combination of the vertices' values.

    Its weights are the center's edge functions over the snapped triangle,
    exact integers (below 2^59, raster/edges.py) whose sum is det, so each
    weight is exact up to three roundings and nothing is carried over from
    another row or another pixel.
    """
    cx = qx * SUBPIXEL + HALF
    cy = y * SUBPIXEL + HALF
    w0 = (xs[v2] - xs[v1]) * (cy - ys[v1]) - (ys[v2] - ys[v1]) * (cx - xs[v1])
    w1 = (xs[v0] - xs[v2]) * (cy - ys[v2]) - (ys[v0] - ys[v2]) * (cx - xs[v2])
    w2 = det - w0 - w1
    l0, l1, l2 = w0 / det, w1 / det, w2 / det
    for c in range(vals.shape[1]):
        row[c] = l0 * vals[0, c] + l1 * vals[1, c] + l2 * vals[2, c]


@njit(cache=True, inline="always")
def _row_step(xs, ys, v0, v1, v2, det, s, vals, out):
    """out = the change of every channel from pixel (x, y) to (x + s, y + 1), any x and y.

    Made from the exact integer increments of the edge functions over the
    snapped triangle, divided by det: the changes of the barycentric
    weights, each at most 1 in magnitude between two centers inside the
    triangle. Not dc/dy + s dc/dx, which would multiply a sliver's huge
    dc/dx by the x advance.
    """
    dy = SUBPIXEL
    dx = s * SUBPIXEL
    w0 = (xs[v2] - xs[v1]) * dy - (ys[v2] - ys[v1]) * dx
    w1 = (xs[v0] - xs[v2]) * dy - (ys[v0] - ys[v2]) * dx
    w2 = -w0 - w1
    l0, l1, l2 = w0 / det, w1 / det, w2 / det
    for c in range(vals.shape[1]):
        out[c] = l0 * vals[0, c] + l1 * vals[1, c] + l2 * vals[2, c]


_NO_STEP = -(1 << 62)   # no x advance has this value: an empty entry of the row-step cache


@njit(cache=True, inline="always")
def _walk(t, band_y0, band_y1, xs, ys, zs, iws, attrs, tris, ids, offset_factor, perspective, flip, height, width,
          anchored, scratch, span, settle, target):
    """Triangle t's rows in [band_y0, band_y1), each row's pixels on screen handed to `span`.

    span is a writer of raster/spans.py, with its target; settle rounds a
    carried row as the way carries it (spans.settle_f64 or settle_f32).
    The walk decides where values are anchored. With `anchored`, every
    row at its first pixel ql (which may lie left of the screen). Otherwise
    the row's first value is the last row's plus a row step (_row_step:
    one for each x advance the left edge's DDA makes, step_q or
    step_q + 1, found again in a cache of two), anchored only at the
    triangle's first row with pixels on screen in this band and after a
    row without; a span clipped on the left starts from an anchor at
    x_begin of its own, while the row's value at ql goes on down the edge.
    The writer steps the span in blocks of BLOCK pixels, c += BLOCK dc/dx
    between them, or with `anchored` in one block, the closed form (the
    float32 writers carry their own steps). Window row
    y goes to buffer row y, or height - 1 - y with `flip` (image order,
    row 0 at the top).
    """
    vals, gx, gy, row, lo, hi, steps, base = scratch
    v0, v1, v2 = sort_by_y(xs, ys, tris[t, 0], tris[t, 1], tris[t, 2])
    r_begin = max(first_row(ys[v0]), band_y0)
    r_end = min(first_row(ys[v2]), band_y1)
    if r_begin >= r_end:
        return 0
    det = (xs[v1] - xs[v0]) * (ys[v2] - ys[v0]) - (xs[v2] - xs[v0]) * (ys[v1] - ys[v0])
    if det == 0:
        return 0
    n_chan = vals.shape[1]
    ready = False   # channels set up at the first pixel: most small triangles have none
    z_offset = 0.0
    carried = False     # row holds the last row's values at its ql
    ql_last = 0
    step0, step1, victim = _NO_STEP, _NO_STEP, 0   # the x advances whose row steps steps[0], steps[1] hold
    # The mid vertex right of eMaj (pointing up) puts eMaj on the left.
    major_left = det > 0
    r_mid = first_row(ys[v1])
    maj = edge_start(xs[v0], ys[v0], xs[v2], ys[v2], r_begin)
    q_maj, e_maj = maj[0], maj[1]
    written = 0
    y = r_begin
    for part in range(2):  # eBot below the mid vertex's row, eTop from it on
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
            x_begin, x_end = max(ql, 0), min(qr, width)
            if x_begin < x_end:
                if not ready:
                    _load_channels(zs, iws, attrs, (v0, v1, v2), perspective, vals, lo, hi)
                    _plane(xs, ys, v0, v1, v2, vals, gx, gy)
                    if offset_factor != 0.0:
                        z_offset = offset_factor * (max(abs(gx[Z]), abs(gy[Z])) + POLYGON_OFFSET_UNITS)
                    ready = True
                clipped = ql < x_begin and not anchored
                if carried and not anchored:   # C(y) = C(y - 1) + the step of this x advance
                    s = ql - ql_last
                    if s == step0:
                        k = 0
                    elif s == step1:
                        k = 1
                    else:   # the older entry makes room: the DDA's two advances, or a switch of edges
                        k = victim
                        _row_step(xs, ys, v0, v1, v2, det, s, vals, steps[k])
                        if k == 0:
                            step0 = s
                        else:
                            step1 = s
                        victim = 1 - k
                    for c in range(n_chan):
                        row[c] += steps[k, c]
                if anchored or not carried:   # the anchors this row needs: the row's at ql, the span's at x_begin
                    _anchor(xs, ys, v0, v1, v2, det, ql, y, vals, row)
                if clipped:
                    _anchor(xs, ys, v0, v1, v2, det, x_begin, y, vals, base)
                settle(row, n_chan)   # the row as the way carries it (a float32 writer rounds its own start)
                first = x_begin if clipped else ql
                if not clipped:
                    for c in range(n_chan):
                        base[c] = row[c]
                length = x_end - first if anchored else BLOCK
                yb = height - 1 - y if flip else y
                written += span(yb, first, x_begin, x_end, length, base, gx, z_offset, lo, hi, ids[t], perspective,
                                target)
                carried = True
                ql_last = ql
            else:
                carried = False
            q_maj, e_maj = edge_step(q_maj, e_maj, maj[2], maj[3], maj[4])
            q_mnr, e_mnr = edge_step(q_mnr, e_mnr, mnr[2], mnr[3], mnr[4])
            y += 1
    return written


@njit(cache=True, inline="always")
def _clear_band(y0, y1, flip, clear_depth, clear_ids, attr_block, depth, attr_flat, id_buf):
    """A band's rows cleared by the thread that draws them (first touch of fresh memory, in cache).

    Plain loops, not slice assignments: inside a parallel loop Numba
    hoisted a slice's view out of the branch that guards it.
    """
    height, width, k_attr = depth.shape[0], depth.shape[1], attr_block.shape[0] // 8
    for y in range(y0, y1):
        r = height - 1 - y if flip else y
        if clear_depth:
            for x in range(width):
                depth[r, x] = 1.0
        if clear_ids:
            for x in range(width):
                id_buf[r, x] = -1
        if k_attr > 0:
            fill_values(attr_flat, r * width * k_attr, (r + 1) * width * k_attr, attr_block)


@njit(cache=True, inline="always")
def _scratch(n_chan):
    """A lane's scratch rows for the walk: vertex values, gradients, the row, ranges, row steps, a span's."""
    return (np.empty((3, n_chan)), np.empty(n_chan), np.empty(n_chan), np.empty(n_chan), np.empty(n_chan),
            np.empty(n_chan), np.empty((2, n_chan)), np.empty(n_chan))


@njit(cache=True, error_model="numpy", _nrt=False)
def _draw_band(band, y0, y1, xs, ys, zs, iws, attrs, tris, ids, offset_factor, perspective, flip, anchored, scratch,
               target):
    """The triangles `band` drawn into rows [y0, y1) with the depth-tested writer: a function of its own,
    called once a band (the essay's compile time)."""
    depth = target[1]
    height, width = depth.shape[0], depth.shape[1]
    written = 0
    for t in band:
        written += _walk(t, y0, y1, xs, ys, zs, iws, attrs, tris, ids, offset_factor, perspective, flip, height,
                         width, anchored, scratch, depth_span, settle_f64, target)
    return written


@njit(cache=True, nogil=True, error_model="numpy")
def raster_lane(lane, lanes, xs, ys, zs, iws, attrs, tris, ids, offset_factor, perspective, flip, planar, anchored,
                band_start, band_tris, clear_depth, clear_ids, attr_clear, depth, attr_buf, id_buf, bands, written):
    """One lane of the frame (raster/tasks.py: run_lanes): bands taken from the counter `bands` until
    none are left, each drawn and its count of fragments that passed the depth test written to
    written[band]. Values stepped in float64: anchored or incremental (_walk).

    A band first clears its rows of the buffers asked for: depth to 1,
    ids to -1, attributes to attr_clear (an empty attr_clear leaves them;
    it must be empty for `planar` row planes, which rasterize checks).
    """
    attr_block = pixel_block(attr_clear, attr_buf.dtype)
    attr_flat = attr_buf.reshape(attr_buf.size)
    height = depth.shape[0]
    scratch = _scratch(attrs.shape[1] + A)
    target = (planar, depth, attr_buf, id_buf)
    b = take(bands)
    while b < written.shape[0]:
        y0, y1 = b * BAND, min((b + 1) * BAND, height)
        _clear_band(y0, y1, flip, clear_depth, clear_ids, attr_block, depth, attr_flat, id_buf)
        written[b] = _draw_band(band_tris[band_start[b]:band_start[b + 1]], y0, y1, xs, ys, zs, iws, attrs, tris,
                                ids, offset_factor, perspective, flip, anchored, scratch, target)
        b = take(bands)


@njit(cache=True, error_model="numpy", _nrt=False)
def _draw_band_f32(band, y0, y1, xs, ys, zs, iws, attrs, tris, ids, offset_factor, perspective, flip, scratch, target):
    """_draw_band with the attributes carried in float32."""
    depth = target[1]
    height, width = depth.shape[0], depth.shape[1]
    written = 0
    for t in band:
        written += _walk(t, y0, y1, xs, ys, zs, iws, attrs, tris, ids, offset_factor, perspective, flip, height,
                         width, False, scratch, depth_span_f32, settle_f32, target)
    return written


@njit(cache=True, nogil=True, error_model="numpy")
def raster_lane_f32(lane, lanes, xs, ys, zs, iws, attrs, tris, ids, offset_factor, perspective, flip, planar,
                    band_start, band_tris, clear_depth, clear_ids, attr_clear, depth, attr_buf, id_buf, bands,
                    written):
    """raster_lane with the attributes carried in float32 (stepping = "incremental-float32"): a
    kernel of its own, compiled only for a scene that asks for that way."""
    attr_block = pixel_block(attr_clear, attr_buf.dtype)
    attr_flat = attr_buf.reshape(attr_buf.size)
    height = depth.shape[0]
    scratch = _scratch(attrs.shape[1] + A)
    target = (planar, depth, attr_buf, id_buf, np.empty(attrs.shape[1] + A), np.empty(attrs.shape[1] + A))
    b = take(bands)
    while b < written.shape[0]:
        y0, y1 = b * BAND, min((b + 1) * BAND, height)
        _clear_band(y0, y1, flip, clear_depth, clear_ids, attr_block, depth, attr_flat, id_buf)
        written[b] = _draw_band_f32(band_tris[band_start[b]:band_start[b + 1]], y0, y1, xs, ys, zs, iws, attrs,
                                    tris, ids, offset_factor, perspective, flip, scratch, target)
        b = take(bands)


@njit(cache=True, error_model="numpy", _nrt=False)
def _list_band(band, y0, y1, xs, ys, zs, iws, attrs, tris, ids, perspective, anchored, scratch, target):
    """The triangles `band` listed in rows [y0, y1) (window rows, no offset): as _draw_band, a function
    of its own, called once a band."""
    opaque_depth = target[1]
    height, width = opaque_depth.shape[0], opaque_depth.shape[1]
    found = 0
    for t in band:
        found += _walk(t, y0, y1, xs, ys, zs, iws, attrs, tris, ids, 0.0, perspective, False, height, width,
                       anchored, scratch, list_span, settle_f64, target)
    return found


@njit(cache=True, error_model="numpy", _nrt=False)
def _list_band_f32(band, y0, y1, xs, ys, zs, iws, attrs, tris, ids, perspective, scratch, target):
    """_list_band with the attributes carried in float32."""
    opaque_depth = target[1]
    height, width = opaque_depth.shape[0], opaque_depth.shape[1]
    found = 0
    for t in band:
        found += _walk(t, y0, y1, xs, ys, zs, iws, attrs, tris, ids, 0.0, perspective, False, height, width,
                       False, scratch, list_span_f32, settle_f32, target)
    return found


@njit(cache=True, nogil=True, error_model="numpy")
def list_bands(lane, lanes, xs, ys, zs, iws, attrs, tris, ids, perspective, anchored, band_start, band_tris,
               opaque_depth, write, cursor, frag_depth, frag_face, frag_attr, bands):
    """The fragments in front of opaque_depth (window rows), listed per pixel by the same walk as
    raster_lane (raster/spans.py: list_span): write False counts them into cursor, write True
    records them at cursor, advancing it. A lane's bands, taken from the counter `bands`, as
    bin_triangles binned them: a band's pixels are written by one lane alone, in submission order.
    """
    height = opaque_depth.shape[0]
    scratch = _scratch(attrs.shape[1] + A)
    target = (write, opaque_depth, cursor, frag_depth, frag_face, frag_attr)
    b = take(bands)
    while b < band_start.shape[0] - 1:
        _list_band(band_tris[band_start[b]:band_start[b + 1]], b * BAND, min((b + 1) * BAND, height), xs, ys, zs,
                   iws, attrs, tris, ids, perspective, anchored, scratch, target)
        b = take(bands)


@njit(cache=True, nogil=True, error_model="numpy")
def list_bands_f32(lane, lanes, xs, ys, zs, iws, attrs, tris, ids, perspective, anchored, band_start, band_tris,
                   opaque_depth, write, cursor, frag_depth, frag_face, frag_attr, bands):
    """list_bands with the attributes carried in float32 (stepping = "incremental-float32")."""
    height = opaque_depth.shape[0]
    scratch = _scratch(attrs.shape[1] + A)
    target = (write, opaque_depth, cursor, frag_depth, frag_face, frag_attr, np.empty(attrs.shape[1] + A),
              np.empty(attrs.shape[1] + A))
    b = take(bands)
    while b < band_start.shape[0] - 1:
        _list_band_f32(band_tris[band_start[b]:band_start[b + 1]], b * BAND, min((b + 1) * BAND, height), xs, ys,
                       zs, iws, attrs, tris, ids, perspective, scratch, target)
        b = take(bands)


STEPPING = {"incremental": False, "anchored": True, "incremental-float32": False}   # way -> anchored


def list_kernel(stepping: str):
    """The list kernel of a way of stepping, and its `anchored` argument."""
    return (list_bands_f32 if stepping == "incremental-float32" else list_bands), STEPPING[stepping]


def rasterize(xs, ys, zs, iws, attrs, tris, ids, *, width, height, perspective=True,
              offset_factor=0.0, depth=None, attr_buf=None, id_buf=None, clear=False, clear_attrs=0.0,
              image_rows=False, planar=False, stepping="incremental"):
    """Fill triangles into depth, attribute and id buffers.

    xs, ys: (V,) int64 snapped window coordinates (raster/edges.py: snap);
    zs: (V,) window depth; iws: (V,) 1/w; attrs: (V, K) attributes to
    interpolate; tris: (T, 3) vertex indices; ids: (T,) int32 written to
    the id buffer where a triangle wins the depth test. Buffers may be
    passed in to draw over what is there; missing ones, and with `clear`
    the passed ones too (reused memory), start cleared: depth 1, id -1,
    attributes `clear_attrs` (a value, one per channel, or None to leave
    them unset where no triangle wins), each band by the thread that draws
    it. Buffer rows are window rows (y = 0 at the bottom), or image rows
    (row 0 at the top) with `image_rows`. The attribute buffer is
    (height, width, K), a pixel's channels side by side; with `planar` it is
    (height, K, width), a row's values of each channel side by side (row
    planes, which Phong's pixel loop reads as vectors), and is never cleared
    (clear_attrs=None). stepping: how values are carried down the edges and
    across the spans, one of STEPPING ([render] stepping; the module's essay).
    Returns (depth, attr_buf, id_buf, fragments).
    """
    if stepping not in STEPPING:
        raise ValueError(f"stepping must be one of {', '.join(STEPPING)}, got {stepping!r}")
    xs, ys, zs, iws, attrs, tris, ids = triangle_inputs(xs, ys, zs, iws, attrs, tris, ids)
    k_attr = attrs.shape[1]
    attr_clear = np.zeros(0, np.float32)
    if (attr_buf is None or clear) and clear_attrs is not None:
        if planar:
            raise ValueError("planar attribute buffers are not cleared: pass clear_attrs=None")
        attr_clear = np.broadcast_to(np.asarray(clear_attrs, np.float32), (k_attr,)).copy()
    shape = (height, k_attr, width) if planar else (height, width, k_attr)
    attr_buf = np.empty(shape, np.float32) if attr_buf is None else attr_buf
    if attr_buf.shape != shape or not attr_buf.flags.c_contiguous:
        raise ValueError(f"attr_buf must be a C-contiguous array of shape {shape}")
    clear_depth, clear_ids = depth is None or clear, id_buf is None or clear
    depth = np.empty((height, width), np.float32) if depth is None else depth
    id_buf = np.empty((height, width), np.int32) if id_buf is None else id_buf
    band_start, band_tris = bin_triangles(ys, tris, height, 0, 0)
    written = np.zeros(len(band_start) - 1, np.int64)
    kernel, args = _lane_call((xs, ys, zs, iws, attrs, tris, ids), (band_start, band_tris), attr_clear,
                              (depth, attr_buf, id_buf), (task_counter(), written), float(offset_factor),
                              bool(perspective), bool(image_rows), bool(planar), clear_depth, clear_ids, stepping)
    run_lanes(kernel, lanes(len(written)), *args)
    return depth, attr_buf, id_buf, int(written.sum())


def _lane_call(inputs, bins, attr_clear, buffers, tasks, offset_factor, perspective, image_rows, planar,
               clear_depth, clear_ids, stepping):
    """The lane kernel rasterize runs, and its arguments after (lane, lanes); tasks: (the bands'
    counter, each band's fragments)."""
    depth, attr_buf, id_buf = buffers
    head = (*inputs, offset_factor, perspective, image_rows, planar)
    tail = (*bins, clear_depth, clear_ids, attr_clear, depth, attr_buf, id_buf, *tasks)
    # without attributes the float32 way is the default one: depth and 1/w are float64 in both
    if stepping == "incremental-float32" and inputs[4].shape[1]:
        return raster_lane_f32, (*head, *tail)
    return raster_lane, (*head, STEPPING[stepping], *tail)


def lane_signature(stepping: str, channels: int = 3):
    """(kernel, argument types) of the lane kernel rasterize runs in this way of stepping, for every
    frame: rasterize hands it one type of each argument (kernelargs.py), whatever the scene. What
    scanshade/compileahead.py compiles before the frame's triangles exist."""
    inputs, one = one_triangle(channels)
    buffers = (np.empty((1, 1), np.float32), np.empty((1, 1, channels), np.float32), np.empty((1, 1), np.int32))
    kernel, args = _lane_call(inputs, (np.zeros(2, np.int64), one), np.zeros(0, np.float32), buffers, (one, one),
                              0.0, True, True, False, True, True, stepping)
    return kernel, lane_types(args)
