"""Multisampling: coverage and depth per sample, one color per pixel per primitive, resolved per band.

OpenGL's multisample rasterization, as Mesa's llvmpipe does it: each pixel
has S samples at fixed positions; a triangle covers a sample by the same
rule a single-sampled triangle covers a pixel center, the depth test is
made per sample, and the fragment's color is computed once per pixel per
primitive, at the pixel's center, and written to the samples it covers
and wins. The picture is the mean of a pixel's samples.

Patterns (SAMPLE_PATTERNS, in 1/256 px from the pixel's lower left
corner, window coordinates, y up):
- 4: OpenGL's standard positions, llvmpipe's: (0.375, 0.125),
  (0.875, 0.375), (0.125, 0.625), (0.625, 0.875);
- 8 and 16: Direct3D 11's standard patterns, given there in 1/16 px from
  the center with y down, turned to y up so that they look the same on
  the screen (a D3D offset of -8/16 in y lies on the pixel's top edge).
Every position is a multiple of 1/16 px, so exact on the snapping grid.

Coverage, exactly: sample s of the pixels of row y lies on the line
Y = 256 y + oy_s, and a pixel's sample is in the triangle when it lies in
[q_left, q_right) of that line. Each edge crosses each sample's line at an
exact rational, stepped row by row by the same integer DDA as the centers'
(raster/edges.py: sample_edge_start, edge_step), with the same ties: a
sample on a left edge is in, on a right or a top edge out. A row's span is
the union of its samples' spans; a pixel in it has a coverage mask, one
bit a sample, from integer comparisons only. So two triangles that share
an edge cover each sample of it exactly once.

Values: at a row's first pixel (its leftmost covered sample's) the
channels are the closed form at that pixel's center (a center may lie
outside the triangle: the weights are exact all the same), then stepped
across the span as the scene's way steps spans (c += 8 dc/dx a block, or
the closed form with `anchored`). Depth is stepped at the center and each
sample adds its constant offset dz/dx ox + dz/dy oy, clamped to the
vertices' range (a covered sample lies inside the triangle). The
attributes are taken at the center as they are, extrapolated where the
center lies outside the triangle, as llvmpipe's are (measured: its
4-sample colors at edge pixels are the unclamped center values to 2e-7);
only a channel equal at the three vertices is that value exactly, and
1/w is held to its range, so that it stays positive.

Phong's fragments are lit after rasterizing, so each pixel's samples are
listed as fragments instead (ms_fragment_bands): one per pixel and
primitive, with the attributes at the pixel's center and the count of
samples it holds, each pixel's fragments side by side in the order its
samples show them. Bands reserve their slots of the list from a shared
counter, so where a band's fragments lie depends on the threads, but not
what a pixel's are nor their order: the resolve (resolve_fragments) sums
each pixel's fragments in that order, and frames are the same on any
number of threads. The list is laid out as rows of the frame's width in
row planes, as a single-sampled Phong frame is, so the same vector kernel
lights it (shading/pixels.py: shade_pixels). It has room for 1.25
fragments a pixel (every pixel once, a quarter more for the edges); a
frame of more is drawn again with room for all. A fragment is K float32
attributes, its face and its count: 32 bytes for Phong's six, 83 MB at
1920x1080, 330 MB at 3840x2160.

Transparency's fragments are listed by the same walk with another
writer (list_write, ms_list_bands): one per pixel and primitive that
covers a sample in front of that sample's opaque depth, with the mask of
those samples, counted in a first pass and recorded in a second.

Memory: a band's samples are band-local, BAND rows x width x S of depth
(float32), id (int32) and the color (C float32), one set a lane: 16 x 1920
x 4 x 20 bytes = 2.5 MB at 1920 px and 4 samples, 9.8 MB at 16. A band is
resolved (its samples averaged into the frame) by the lane that drew it,
while it is still in cache, so a frame needs no full-screen sample buffer.
Each row of a band keeps the range of pixels its triangles' spans touched:
only those are cleared for the next band and resolved from their samples;
the rest of the row is the background, written straight to the frame.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from scanshade.kernelargs import as_input, lane_types, one_triangle, triangle_inputs
from scanshade.lanes import lanes, run_lanes
from scanshade.raster.edges import HALF, SUBPIXEL, edge_step, sample_edge_start, sample_first_row, sort_by_y
from scanshade.raster.framebuffer import scratch
from scanshade.raster.scanline import (BAND, POLYGON_OFFSET_UNITS, _anchor, _load_channels, _plane, _scratch,
                                      bin_triangles)
from scanshade.raster.spans import A, BLOCK, IW, Z
from scanshade.raster.tasks import reserve, take, task_counter


def _d3d(offsets):
    """Direct3D's offsets (1/16 px from the center, y down) in 1/256 px from the corner, y up."""
    return tuple((HALF + 16 * dx, HALF - 16 * dy) for dx, dy in offsets)


SAMPLE_PATTERNS = {
    1: ((HALF, HALF),),
    4: ((96, 32), (224, 96), (32, 160), (160, 224)),
    8: _d3d(((1, -3), (-1, 3), (5, 1), (-3, -5), (-5, 5), (-7, -1), (3, 7), (7, -7))),
    16: _d3d(((1, 1), (-1, -3), (-3, 2), (4, -1), (-5, -2), (2, 5), (5, 3), (3, -5),
              (-2, 6), (0, -7), (-4, -6), (-6, 4), (-8, 0), (7, -4), (6, 7), (-7, -8))),
}
SAMPLE_COUNTS = tuple(SAMPLE_PATTERNS)


def sample_pattern(samples: int) -> np.ndarray:
    """(S, 2) int64: the positions of a pattern's samples, in 1/256 px from the pixel's corner, y up."""
    if samples not in SAMPLE_PATTERNS:
        raise ValueError(f"samples must be one of {', '.join(map(str, SAMPLE_COUNTS))}, got {samples!r}")
    return np.array(SAMPLE_PATTERNS[samples], dtype=np.int64)


def pattern_reach(pattern) -> tuple[int, int]:
    """How far (1/256 px) a pattern's samples lie below and above their pixels' centers: a triangle
    is binned to the bands whose samples it may cover."""
    return int(pattern[:, 1].max()) - HALF, HALF - int(pattern[:, 1].min())


@njit(cache=True, inline="always")
def _ms_scratch(n_samples):
    """A lane's per-sample rows: first, end and mid rows; the major and minor edges' DDA states;
    a row's sample spans; the samples' depth offsets."""
    return (np.empty(n_samples, np.int64), np.empty(n_samples, np.int64), np.empty(n_samples, np.int64),
            np.empty(n_samples, np.int64), np.empty(n_samples, np.int64), np.empty(n_samples, np.int64),
            np.empty(n_samples, np.int64), np.empty(n_samples, np.int64), np.empty(n_samples, np.int64),
            np.empty(n_samples))


@njit(cache=True, inline="always")
def _sample_rows(t, band_y0, band_y1, xs, ys, v0, v1, v2, pattern, ms):
    """Each sample's rows [first, end) in the band and its mid vertex's row; the union's [first, end)."""
    rb, re, rm = ms[0], ms[1], ms[2]
    r_begin, r_end = band_y1, band_y0
    for s in range(pattern.shape[0]):
        oy = pattern[s, 1]
        rb[s] = max(sample_first_row(ys[v0], oy), band_y0)
        re[s] = min(sample_first_row(ys[v2], oy), band_y1)
        rm[s] = sample_first_row(ys[v1], oy)
        if rb[s] < re[s]:
            r_begin = min(r_begin, rb[s])
            r_end = max(r_end, re[s])
    return r_begin, r_end


@njit(cache=True, inline="always")
def _sample_spans(y, xs, ys, v0, v1, v2, major_left, pattern, ms, width):
    """Each sample's span [ql, qr) on row y, from its edges' DDA states (started at its first row,
    the minor edge restarted at the mid vertex's); returns the union's [first, end) on screen."""
    rb, re, rm, mq, me, nq, ne, ql, qr = ms[0], ms[1], ms[2], ms[3], ms[4], ms[5], ms[6], ms[7], ms[8]
    lo_x, hi_x = width, 0
    for s in range(pattern.shape[0]):
        if y < rb[s] or y >= re[s]:
            ql[s], qr[s] = 0, 0
            continue
        ox, oy = pattern[s, 0], pattern[s, 1]
        if y == rb[s]:
            e = sample_edge_start(xs[v0], ys[v0], xs[v2], ys[v2], y, ox, oy)
            mq[s], me[s] = e[0], e[1]
        if y < rm[s]:
            if y == rb[s]:
                e = sample_edge_start(xs[v0], ys[v0], xs[v1], ys[v1], y, ox, oy)
                nq[s], ne[s] = e[0], e[1]
        elif y == max(rm[s], rb[s]):
            e = sample_edge_start(xs[v1], ys[v1], xs[v2], ys[v2], y, ox, oy)
            nq[s], ne[s] = e[0], e[1]
        left, right = (mq[s], nq[s]) if major_left else (nq[s], mq[s])
        ql[s], qr[s] = left, right
        if left < right:
            lo_x = min(lo_x, left)
            hi_x = max(hi_x, right)
    return max(lo_x, 0), min(hi_x, width)


@njit(cache=True, inline="always")
def _edge_steps(xa, ya, xb, yb):
    """(step_q, step_r, d) of edge a -> b for the DDA, or zeros for an edge of no height (never stepped)."""
    if yb <= ya:
        return 0, 0, 1
    e = sample_edge_start(xa, ya, xb, yb, 0, 0, 0)
    return e[2], e[3], e[4]


@njit(cache=True, inline="always")
def _step_samples(y, ms, n_samples, maj, bot, top):
    """Every sample's edges one row up, where the sample still has a row there."""
    rb, re, rm, mq, me, nq, ne = ms[0], ms[1], ms[2], ms[3], ms[4], ms[5], ms[6]
    for s in range(n_samples):
        if y < rb[s] or y + 1 >= re[s]:
            continue
        mq[s], me[s] = edge_step(mq[s], me[s], maj[0], maj[1], maj[2])
        if y + 1 < rm[s]:
            nq[s], ne[s] = edge_step(nq[s], ne[s], bot[0], bot[1], bot[2])
        elif y + 1 > rm[s]:   # at rm itself the top edge starts afresh
            nq[s], ne[s] = edge_step(nq[s], ne[s], top[0], top[1], top[2])


@njit(cache=True, inline="always")
def _center_values(row, gx, k, lo, hi, perspective, out, n):
    """The n attributes at the center of the span's k-th pixel, as OpenGL takes them: extrapolated
    where the center lies outside the triangle; a channel equal at the three vertices is that value."""
    scale = 1.0 / min(max(row[IW] + k * gx[IW], lo[IW]), hi[IW]) if perspective else 1.0
    for c in range(n):
        out[c] = lo[A + c] if lo[A + c] == hi[A + c] else (row[A + c] + k * gx[A + c]) * scale


@njit(cache=True, inline="always")
def depth_write(y, yy, x, k, row, gx, lo, hi, dz, z_offset, ql, qr, tri_id, perspective, pix, target):
    """The sample writer: target = (touched, sdepth, sid, scolor), the band's sample buffers. Each
    covered sample of the pixel depth-tested and, where it wins, given the fragment's depth, id and
    values (computed once, at the center, when a first sample wins); returns the samples written."""
    sdepth, sid, scolor = target[1], target[2], target[3]
    zc = row[Z] + k * gx[Z]
    lit = False
    written = 0
    for s in range(ql.shape[0]):
        if x < ql[s] or x >= qr[s]:
            continue
        z = np.float32(min(max(zc + dz[s], lo[Z]), hi[Z]) + z_offset)
        if z >= sdepth[yy, x, s]:
            continue
        if not lit:
            _center_values(row, gx, k, lo, hi, perspective, pix, scolor.shape[3])
            lit = True
        sdepth[yy, x, s] = z
        sid[yy, x, s] = tri_id
        for c in range(scolor.shape[3]):
            scolor[yy, x, s, c] = pix[c]
        written += 1
    return written


@njit(cache=True, inline="always")
def list_write(y, yy, x, k, row, gx, lo, hi, dz, z_offset, ql, qr, tri_id, perspective, pix, target):
    """The list writer: target = (touched, sample_depth, write, cursor, frag_depth, frag_face,
    frag_mask, frag_attr, width). The pixel's fragment, if it covers a sample in front of that sample's
    opaque depth (sample_depth[y width + x, s]), without depth writes or offset: with write False
    counted (cursor[pixel] += 1), with write True recorded at cursor[pixel]: its depth at the
    center, its face, the mask of those samples (bit s) and its values at the center."""
    sample_depth, write, cursor, width = target[1], target[2], target[3], target[8]
    p = y * width + x
    zc = row[Z] + k * gx[Z]
    mask = 0
    for s in range(ql.shape[0]):
        if x >= ql[s] and x < qr[s] and np.float32(min(max(zc + dz[s], lo[Z]), hi[Z])) < sample_depth[p, s]:
            mask |= 1 << s
    if mask == 0:
        return 0
    i = cursor[p]
    cursor[p] = i + 1
    if write:
        frag_attr = target[7]
        target[4][i] = np.float32(min(max(zc, lo[Z]), hi[Z]))
        target[5][i] = tri_id
        target[6][i] = mask
        _center_values(row, gx, k, lo, hi, perspective, pix, frag_attr.shape[1])
        for c in range(frag_attr.shape[1]):
            frag_attr[i, c] = pix[c]
    return 1


@njit(cache=True, inline="always")
def _walk_ms(t, band_y0, band_y1, xs, ys, zs, iws, attrs, tris, ids, offsets, perspective, width, anchored, pattern,
             scratch, ms, write_pixel, target):
    """Triangle t's samples in rows [band_y0, band_y1), each pixel of each row's span handed to
    write_pixel (depth_write or list_write) with target, the span added to the row's touched range
    (target[0]); returns what the writer counted."""
    vals, gx, gy, row, lo, hi, steps, pix = scratch
    ql, qr, dz = ms[7], ms[8], ms[9]
    touched = target[0]
    v0, v1, v2 = sort_by_y(xs, ys, tris[t, 0], tris[t, 1], tris[t, 2])
    det = (xs[v1] - xs[v0]) * (ys[v2] - ys[v0]) - (xs[v2] - xs[v0]) * (ys[v1] - ys[v0])
    if det == 0:
        return 0
    r_begin, r_end = _sample_rows(t, band_y0, band_y1, xs, ys, v0, v1, v2, pattern, ms)
    n_samples, n_chan = pattern.shape[0], vals.shape[1]
    major_left = det > 0
    z_offset = 0.0
    maj = _edge_steps(xs[v0], ys[v0], xs[v2], ys[v2])
    bot = _edge_steps(xs[v0], ys[v0], xs[v1], ys[v1])
    top = _edge_steps(xs[v1], ys[v1], xs[v2], ys[v2])
    ready = False
    written = 0
    for y in range(r_begin, r_end):
        x_begin, x_end = _sample_spans(y, xs, ys, v0, v1, v2, major_left, pattern, ms, width)
        if x_begin < x_end:
            if not ready:
                _load_channels(zs, iws, attrs, (v0, v1, v2), perspective, vals, lo, hi)
                _plane(xs, ys, v0, v1, v2, vals, gx, gy)
                for s in range(n_samples):
                    dz[s] = (gx[Z] * (pattern[s, 0] - HALF) + gy[Z] * (pattern[s, 1] - HALF)) / SUBPIXEL
                if offsets.shape[0] > 0 and offsets[t] != 0.0:   # glPolygonOffset(factor, 1), as single-sampled
                    z_offset = offsets[t] * (max(abs(gx[Z]), abs(gy[Z])) + POLYGON_OFFSET_UNITS)
                ready = True
            _anchor(xs, ys, v0, v1, v2, det, x_begin, y, vals, row)
            yy = y - band_y0
            touched[yy, 0] = min(touched[yy, 0], x_begin)
            touched[yy, 1] = max(touched[yy, 1], x_end)
            length = x_end - x_begin if anchored else BLOCK
            xb = x_begin
            while xb < x_end:
                xe = min(xb + length, x_end)
                for x in range(xb, xe):
                    written += write_pixel(y, yy, x, x - xb, row, gx, lo, hi, dz, z_offset, ql, qr, ids[t],
                                           perspective, pix, target)
                for c in range(n_chan):
                    row[c] += length * gx[c]
                xb = xe
        _step_samples(y, ms, n_samples, maj, bot, top)
    return written


@njit(cache=True, error_model="numpy", _nrt=False)
def _draw_band_ms(band, y0, y1, xs, ys, zs, iws, attrs, tris, ids, offsets, perspective, anchored, pattern, scratch,
                  ms, sdepth, sid, scolor, touched):
    """The triangles `band` drawn into the band's sample buffers: one call a band (raster/scanline.py).
    offsets: each triangle's polygon offset factor, or empty for none."""
    width = sdepth.shape[1]
    written = 0
    for t in band:
        written += _walk_ms(t, y0, y1, xs, ys, zs, iws, attrs, tris, ids, offsets, perspective, width, anchored,
                            pattern, scratch, ms, depth_write, (touched, sdepth, sid, scolor))
    return written


@njit(cache=True, error_model="numpy", _nrt=False)
def _list_band_ms(band, y0, y1, xs, ys, zs, iws, attrs, tris, ids, no_offsets, perspective, anchored, pattern,
                  scratch, ms, target):
    """The triangles `band` listed (list_write): one call a band, as _draw_band_ms."""
    found = 0
    for t in band:
        found += _walk_ms(t, y0, y1, xs, ys, zs, iws, attrs, tris, ids, no_offsets, perspective, target[8],
                          anchored, pattern, scratch, ms, list_write, target)
    return found


@njit(cache=True, nogil=True, error_model="numpy")
def ms_list_bands(lane, lanes, xs, ys, zs, iws, attrs, tris, ids, perspective, anchored, pattern, band_start,
                  band_tris, sample_depth, width, write, cursor, frag_depth, frag_face, frag_mask, frag_attr, bands):
    """The fragments in front of the opaque samples (sample_depth, (pixels, S), window rows), one
    per pixel and primitive with the mask of its samples in front: counted into cursor (write
    False) or recorded at cursor (write True), advancing it. A lane's bands, taken from the counter
    `bands`: a band's pixels are written by one lane, in submission order."""
    height = cursor.shape[0] // width
    no_offsets = np.zeros(0)
    touched = np.empty((BAND, 2), np.int64)   # the walk's record of spans, not read here
    target = (touched, sample_depth, write, cursor, frag_depth, frag_face, frag_mask, frag_attr, width)
    scratch, ms = _scratch(attrs.shape[1] + A), _ms_scratch(pattern.shape[0])
    b = take(bands)
    while b < band_start.shape[0] - 1:
        _list_band_ms(band_tris[band_start[b]:band_start[b + 1]], b * BAND, min((b + 1) * BAND, height), xs, ys, zs,
                      iws, attrs, tris, ids, no_offsets, perspective, anchored, pattern, scratch, ms, target)
        b = take(bands)


@njit(cache=True, inline="always")
def _clear_samples(sdepth, sid, touched):
    """The samples the last band touched cleared (a fresh buffer's touched range is every pixel),
    and the touched ranges emptied for the next band. A sample's values are not: they are read
    only where a primitive holds the sample (sid >= 0), and then it has written them."""
    width = sdepth.shape[1]
    for yy in range(sdepth.shape[0]):
        for x in range(touched[yy, 0], touched[yy, 1]):
            for s in range(sdepth.shape[2]):
                sdepth[yy, x, s] = 1.0
                sid[yy, x, s] = -1
        touched[yy, 0], touched[yy, 1] = width, 0


@njit(cache=True, inline="always")
def _fresh_touched(width):
    """Touched ranges of a new lane's buffers: every pixel, since np.empty holds anything."""
    touched = np.empty((BAND, 2), np.int64)
    for yy in range(BAND):
        touched[yy, 0], touched[yy, 1] = 0, width
    return touched


@njit(cache=True, inline="always")
def _resolve(y0, y1, flip, sid, scolor, background, touched, color, cover):
    """The band's pixels: the mean of their samples (float64 sums in sample order), and the fraction
    of their samples covered; a pixel no triangle touched is the background."""
    height, width, n_samples = color.shape[0], color.shape[1], sid.shape[2]
    for y in range(y0, y1):
        yy = y - y0
        r = height - 1 - y if flip else y
        for x in range(width):
            if x < touched[yy, 0] or x >= touched[yy, 1]:
                for c in range(color.shape[2]):
                    color[r, x, c] = background[c]
                if cover.shape[0] > 0:
                    cover[r, x] = 0.0
                continue
            if _whole(sid, yy, x, n_samples):   # S equal values: their mean is the value, exactly
                for c in range(color.shape[2]):
                    color[r, x, c] = scolor[yy, x, 0, c] + 0.0   # + 0: a -0 comes out 0, as from the sum
                if cover.shape[0] > 0:
                    cover[r, x] = 1.0
                continue
            for c in range(color.shape[2]):
                total = 0.0
                for s in range(n_samples):
                    total += scolor[yy, x, s, c] if sid[yy, x, s] >= 0 else background[c]
                color[r, x, c] = total / n_samples
            if cover.shape[0] > 0:
                n = 0
                for s in range(n_samples):
                    if sid[yy, x, s] >= 0:
                        n += 1
                cover[r, x] = n / n_samples


@njit(cache=True, nogil=True, error_model="numpy")
def ms_bands(lane, lanes, xs, ys, zs, iws, attrs, tris, ids, offsets, perspective, flip, anchored, pattern,
             band_start, band_tris, background, color, cover, bands, written):
    """A lane (scanshade/lanes.py) of the frame: bands taken from the counter `bands`, each one's
    samples drawn into the lane's band-local buffers, then resolved into color (and the coverage
    into cover, unless it is empty); written[band] = the samples it wrote."""
    height, width, n_samples = color.shape[0], color.shape[1], pattern.shape[0]
    scratch = _scratch(attrs.shape[1] + A)
    ms = _ms_scratch(n_samples)
    sdepth = np.empty((BAND, width, n_samples), np.float32)
    sid = np.empty((BAND, width, n_samples), np.int32)
    scolor = np.empty((BAND, width, n_samples, color.shape[2]), np.float32)
    touched = _fresh_touched(width)
    b = take(bands)
    while b < written.shape[0]:
        y0, y1 = b * BAND, min((b + 1) * BAND, height)
        _clear_samples(sdepth, sid, touched)
        written[b] = _draw_band_ms(band_tris[band_start[b]:band_start[b + 1]], y0, y1, xs, ys, zs, iws, attrs, tris,
                                   ids, offsets, perspective, anchored, pattern, scratch, ms, sdepth, sid, scolor,
                                   touched)
        _resolve(y0, y1, flip, sid, scolor, background, touched, color, cover)
        b = take(bands)


@njit(cache=True, inline="always")
def _whole(sid, yy, x, n_samples):
    """Whether one primitive holds every sample of the pixel: most of a frame's covered pixels."""
    first = sid[yy, x, 0]
    if first < 0:
        return False
    for s in range(1, n_samples):
        if sid[yy, x, s] != first:
            return False
    return True


@njit(cache=True, inline="always")
def _slots(sid, yy, x, n_samples, slot):
    """slot[s] = which of the pixel's primitives sample s holds, in the order the samples first show
    them (-1 for an uncovered sample); returns how many primitives the pixel holds."""
    n = 0
    for s in range(n_samples):
        slot[s] = -1
        t = sid[yy, x, s]
        if t < 0:
            continue
        for r in range(s):
            if sid[yy, x, r] == t:
                slot[s] = slot[r]
                break
        if slot[s] < 0:
            slot[s] = n
            n += 1
    return n


@njit(cache=True, inline="always")
def _band_fragments(y0, y1, sdepth, sid, sattr, slot, touched, counter, f_attr, f_face, f_weight, pix_start,
                    pix_count, sample_depth, sample_slot):
    """The band's fragments, one per pixel and primitive, listed in slots reserved from counter:
    each with the attributes of the first sample it holds (in row planes: fragment k's channel c
    at f_attr[k // W, c, k % W]), its primitive and its sample count, and
    each pixel's list contiguous, in the order of its samples. Returns the fragments found (none
    is written when the list would overflow; the caller then draws again with room for them all).
    sample_depth and sample_slot, unless empty, get each pixel's samples: depth (1 where uncovered)
    and which of the pixel's fragments holds each (-1 for none), for the transparent pass."""
    width, n_samples, k_attr = sid.shape[1], sid.shape[2], sattr.shape[3]
    total = 0
    for y in range(y0, y1):
        for x in range(touched[y - y0, 0], touched[y - y0, 1]):
            total += 1 if _whole(sid, y - y0, x, n_samples) else _slots(sid, y - y0, x, n_samples, slot)
    start = reserve(counter, total)
    if start + total > f_face.shape[0]:
        return total
    planes = f_attr.shape[2]
    k = start
    for y in range(y0, y1):
        yy = y - y0
        for x in range(width):
            p = y * width + x
            if x < touched[yy, 0] or x >= touched[yy, 1]:   # no triangle came near
                pix_start[p], pix_count[p] = k, 0
                if sample_depth.shape[0] > 0:
                    for s in range(n_samples):
                        sample_depth[p, s], sample_slot[p, s] = 1.0, -1
                continue
            if _whole(sid, yy, x, n_samples):   # one fragment holding every sample
                if sample_depth.shape[0] > 0:
                    for s in range(n_samples):
                        sample_depth[p, s], sample_slot[p, s] = sdepth[yy, x, s], 0
                pix_start[p], pix_count[p] = k, 1
                f_face[k], f_weight[k] = sid[yy, x, 0], n_samples
                plane_row, plane_col = k // planes, k % planes
                for c in range(k_attr):
                    f_attr[plane_row, c, plane_col] = sattr[yy, x, 0, c]
                k += 1
                continue
            n = _slots(sid, yy, x, n_samples, slot)
            if sample_depth.shape[0] > 0:
                for s in range(n_samples):
                    sample_depth[p, s], sample_slot[p, s] = sdepth[yy, x, s], slot[s]
            pix_start[p] = k
            pix_count[p] = n
            for r in range(n):
                f_weight[k + r] = 0
            for s in range(n_samples):
                r = slot[s]
                if r < 0:
                    continue
                if f_weight[k + r] == 0:
                    f_face[k + r] = sid[yy, x, s]
                    plane_row, plane_col = (k + r) // planes, (k + r) % planes   # once a fragment, not a channel
                    for c in range(k_attr):
                        f_attr[plane_row, c, plane_col] = sattr[yy, x, s, c]
                f_weight[k + r] += 1
            k += n
    return total


@njit(cache=True, nogil=True, error_model="numpy")
def ms_fragment_bands(lane, lanes, xs, ys, zs, iws, attrs, tris, ids, no_offsets, perspective, anchored, pattern,
                      band_start, band_tris, width, counter, f_attr, f_face, f_weight, pix_start, pix_count,
                      sample_depth, sample_slot, bands, found):
    """ms_bands for fragments shaded after rasterizing (Phong): each band's samples drawn as there,
    then listed as one fragment per pixel and primitive (_band_fragments); pixels p = y width + x
    in window rows. found[band] = the fragments the band has. no_offsets: an empty read-only
    array, as ms_bands' offsets are typed, so that both compile one _draw_band_ms."""
    n_samples, k_attr = pattern.shape[0], attrs.shape[1]
    height = pix_count.shape[0] // width
    scratch = _scratch(k_attr + A)
    ms = _ms_scratch(n_samples)
    slot = np.empty(n_samples, np.int64)
    sdepth = np.empty((BAND, width, n_samples), np.float32)
    sid = np.empty((BAND, width, n_samples), np.int32)
    sattr = np.empty((BAND, width, n_samples, k_attr), np.float32)
    touched = _fresh_touched(width)
    b = take(bands)
    while b < found.shape[0]:
        y0, y1 = b * BAND, min((b + 1) * BAND, height)
        _clear_samples(sdepth, sid, touched)
        _draw_band_ms(band_tris[band_start[b]:band_start[b + 1]], y0, y1, xs, ys, zs, iws, attrs, tris, ids,
                      no_offsets, perspective, anchored, pattern, scratch, ms, sdepth, sid, sattr, touched)
        found[b] = _band_fragments(y0, y1, sdepth, sid, sattr, slot, touched, counter, f_attr, f_face, f_weight,
                                   pix_start, pix_count, sample_depth, sample_slot)
        b = take(bands)


def resolve_fragments(pix_start, pix_count, f_weight, f_color, n_samples, background, flip, color, cover) -> None:
    """color[y, x] = the mean of the pixel's samples: each fragment's color times its samples, the
    background for the samples none covers, summed in the pixel's order; cover (unless empty) the
    fraction covered. Rows are image rows with flip, else window rows."""
    run_lanes(_resolve_rows, lanes(color.shape[0]), pix_start, pix_count, f_weight, f_color, n_samples, background,
              flip, color, cover)


@njit(cache=True, nogil=True, error_model="numpy")
def _resolve_rows(lane, lanes, pix_start, pix_count, f_weight, f_color, n_samples, background, flip, color, cover):
    """A lane's rows of resolve_fragments: every lanes-th row."""
    height, width = color.shape[0], color.shape[1]
    total = np.zeros(3)
    for y in range(lane, height, lanes):
        r = height - 1 - y if flip else y
        for x in range(width):
            p = y * width + x
            if pix_count[p] == 0 or (pix_count[p] == 1 and f_weight[pix_start[p]] == n_samples):
                # the background alone, or one fragment alone: that color, exactly as the sums give it
                whole = pix_count[p] == 1
                for c in range(3):   # + 0: a -0 comes out 0, as from the sums
                    color[r, x, c] = (f_color[pix_start[p], c] if whole else background[c]) + 0.0
                if cover.shape[0] > 0:
                    cover[r, x] = 1.0 if whole else 0.0
                continue
            covered = 0
            for c in range(3):
                total[c] = 0.0
            for k in range(pix_start[p], pix_start[p] + pix_count[p]):
                covered += f_weight[k]
                for c in range(3):
                    total[c] += f_weight[k] * f_color[k, c]
            for c in range(3):
                color[r, x, c] = (total[c] + (n_samples - covered) * background[c]) / n_samples
            if cover.shape[0] > 0:
                cover[r, x] = covered / n_samples


def fragment_pixels(pix_start, pix_count, n: int) -> np.ndarray:
    """The pixel (y width + x, window rows) of each of the n fragments of multisample_fragments' lists."""
    pixels = np.empty(n, np.int64)
    held = np.flatnonzero(pix_count)
    counts = pix_count[held].astype(np.int64)
    first = np.repeat(pix_start[held], counts) + (np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts,
                                                                                       counts))
    pixels[first] = np.repeat(held, counts)
    return pixels


def multisample_fragments(xs, ys, zs, iws, attrs, tris, ids, *, samples, width, height, perspective=True,
                          stepping="incremental", samples_into=None):
    """The fragments of triangles drawn multisampled, one per pixel and primitive, to be shaded and
    resolved (resolve_fragments), in this thread's scratch buffers (raster/framebuffer.py: the next
    frame of the size reuses them): (attrs in row planes (rows, K, width) float32, fragment k at
    [k // width, :, k % width], as a frame's planes are (Phong's vector kernel shades them as
    one); faces (rows * width,) int32, -1 past the N fragments; weights, samples held; pix_start,
    pix_count (height * width) of each pixel's fragments, window rows; N). samples_into, unless
    None, is (depth, slot), (height * width, S) float32 and int8 arrays for each pixel's samples:
    their depth and which of the pixel's fragments each holds (-1 for none), what transparency's
    lists are tested and composited against (collect_sample_fragments)."""
    pattern = sample_pattern(samples)
    xs, ys, zs, iws, attrs, tris, ids = inputs = triangle_inputs(xs, ys, zs, iws, attrs, tris, ids)
    bins = bin_triangles(ys, tris, height, *pattern_reach(pattern))
    # This thread's buffers from its last frame of the size: fresh pages would cost a page fault each.
    pix_start = scratch("ms_pix_start", (height * width,), np.int64)
    pix_count = scratch("ms_pix_count", (height * width,), np.int32)
    if samples_into is None:
        samples_into = (np.zeros((0, samples), np.float32), np.zeros((0, samples), np.int8))
    rows = height + height // 4   # every pixel once, and a quarter more for edges
    while True:
        counter = np.zeros(1, np.int64)
        f_attr = scratch("ms_attr", (rows, attrs.shape[1], width), np.float32)
        f_face, f_weight = scratch("ms_face", (rows * width,), np.int32), scratch("ms_weight", (rows * width,), np.int32)
        found = np.zeros(len(bins[0]) - 1, np.int64)
        run_lanes(ms_fragment_bands, lanes(len(found)),
                  *_fragment_args(inputs, bool(perspective), stepping, pattern, bins, width, counter,
                                  (f_attr, f_face, f_weight, pix_start, pix_count), samples_into,
                                  (task_counter(), found)))
        n = int(found.sum())
        if n <= rows * width:
            f_face[n:] = -1   # the rows' tail: no fragment
            return f_attr, f_face, f_weight, pix_start, pix_count, n
        rows = -(-n // width)   # a frame of more edges than room: drawn again, with room for them all


def _fragment_args(inputs, perspective, stepping, pattern, bins, width, counter, lists, samples_into, tasks):
    """ms_fragment_bands' arguments after (lane, lanes); tasks: (the bands' counter, each band's count)."""
    return (*inputs, as_input(np.zeros(0), np.float64), perspective, stepping == "anchored", pattern, *bins, width,
            counter, *lists, *samples_into, *tasks)


def _ms_args(inputs, offsets, perspective, image_rows, stepping, pattern, bins, background, color, cover, tasks):
    """ms_bands' arguments after (lane, lanes); tasks as _fragment_args'."""
    return (*inputs, offsets, perspective, image_rows, stepping == "anchored", pattern, *bins,
            np.asarray(background, np.float32).reshape(-1), color, cover, *tasks)


def lane_signatures(stepping: str = "incremental"):
    """[(kernel, argument types)] of the two multisampled lane kernels, ms_bands (rasterize_ms) and
    ms_fragment_bands (multisample_fragments), as they run for every frame (the types are the
    same for any scene, as scanline.lane_signature says of the single-sampled lane)."""
    inputs, one = one_triangle()
    pattern, bins = sample_pattern(4), (np.zeros(2, np.int64), one)
    lists = (np.empty((1, 3, 1), np.float32), np.empty(1, np.int32), np.empty(1, np.int32), np.empty(1, np.int64),
             np.empty(1, np.int32))
    samples_into = (np.zeros((0, 4), np.float32), np.zeros((0, 4), np.int8))
    fragments = _fragment_args(inputs, True, stepping, pattern, bins, 1, one, lists, samples_into, (one, one))
    ms = _ms_args(inputs, as_input(np.zeros(0), np.float64), True, True, stepping, pattern, bins, (0, 0, 0),
                  np.empty((1, 1, 3), np.float32), np.zeros((0, 0), np.float32), (one, one))
    return [(ms_bands, lane_types(ms)), (ms_fragment_bands, lane_types(fragments))]


def fragment_rows(f_attr, n: int) -> np.ndarray:
    """(n, K) float32: the attributes of multisample_fragments' n fragments, one row each."""
    if f_attr.shape[1] == 0:   # an unlit frame without texture carries nothing
        return np.zeros((n, 0), np.float32)
    return np.ascontiguousarray(f_attr.transpose(0, 2, 1).reshape(-1, f_attr.shape[1])[:n])


def rasterize_ms(xs, ys, zs, iws, colors, tris, ids, *, samples, color, background, cover=None,
                 perspective=True, image_rows=True, stepping="incremental", offsets=None):
    """Draw triangles of per-vertex colors multisampled into color (height, width, C) float32.

    Takes what raster/scanline.rasterize takes, with colors as the
    attributes (C of them, the frame's channels); samples: one of
    SAMPLE_COUNTS; background: the color of samples no triangle covers;
    cover: a (height, width) float32 array for the fraction of each
    pixel's samples covered, or None. Rows are image rows with image_rows.
    offsets: each triangle's polygon offset factor (hidden-line's faces), or None.
    A sample records which triangle holds it, by its index, whatever the
    ids: a pixel one triangle holds whole is resolved as its value, and the
    pieces of one clipped face, each with its own values, are told apart.
    Returns the samples written.
    """
    pattern = sample_pattern(samples)
    xs, ys, zs, iws, colors, tris, ids = triangle_inputs(xs, ys, zs, iws, colors, tris, ids)
    ids = as_input(np.arange(len(tris)), np.int32)   # read-only, as every input: one signature
    height, width = color.shape[0], color.shape[1]
    if colors.shape[1] != color.shape[2]:
        raise ValueError(f"{colors.shape[1]} color channels for a frame of {color.shape[2]}")
    bins = bin_triangles(ys, tris, height, *pattern_reach(pattern))
    cover = np.zeros((0, 0), np.float32) if cover is None else cover
    offsets = as_input(np.zeros(0) if offsets is None else offsets, np.float64)   # one signature either way
    written = np.zeros(len(bins[0]) - 1, np.int64)
    run_lanes(ms_bands, lanes(len(written)), *_ms_args((xs, ys, zs, iws, colors, tris, ids), offsets, bool(perspective),
                                                       bool(image_rows), stepping, pattern, bins, background, color,
                                                       cover, (task_counter(), written)))
    return int(written.sum())
