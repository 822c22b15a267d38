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

Multisampled, the lists are per sample (collect_sample_fragments,
composite_samples): a transparent primitive lists one fragment per pixel,
shaded at the center, with the mask of the samples it covers in front of
each one's own opaque depth; each sample is its opaque color (the opaque
fragment it holds) with its mask's fragments composited over it, and the
pixel is the mean. The layers' order is the one at the pixel's center.

Cost: memory for every transparent fragment in front of the opaque depth
(depth, face, attributes), and a sort per pixel: insertion sort, fast for
the few layers a scene has, quadratic in a pixel's layer count.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from scanshade.kernelargs import lane_types, one_triangle, triangle_inputs
from scanshade.lanes import lanes, run_lanes
from scanshade.raster.multisample import ms_list_bands, pattern_reach, sample_pattern
from scanshade.raster.scanline import bin_triangles, list_kernel
from scanshade.raster.tasks import task_counter


def collect_fragments(xs, ys, zs, iws, attrs, tris, ids, opaque_depth, *, perspective=True, stepping="incremental"):
    """Every fragment of the triangles in front of opaque_depth (window rows), grouped by pixel.

    Takes what raster/scanline.rasterize takes. Returns (offsets, depth, face, attrs, pixel): pixel p's
    fragments are offsets[p]:offsets[p + 1], in submission order; pixel[k] = y * width + x of fragment k.
    """
    height, width = opaque_depth.shape
    xs, ys, zs, iws, attrs, tris, ids = inputs = triangle_inputs(xs, ys, zs, iws, attrs, tris, ids)
    bins = bin_triangles(ys, tris, height, 0, 0)
    list_bands = list_kernel(stepping)[0]

    def list_pass(write, cursor, *records):
        run_lanes(list_bands, lanes(len(bins[0]) - 1), *_list_args(inputs, bool(perspective), stepping, bins,
                                                                   opaque_depth, write, cursor, records,
                                                                   task_counter()))

    offsets, (depth, face, frag_attr), pixel = _two_passes(height * width, attrs.shape[1], list_pass, masked=False)
    return offsets, depth, face, frag_attr, pixel


def _list_args(inputs, perspective, stepping, bins, opaque_depth, write, cursor, records, counter):
    """The list kernel's arguments after (lane, lanes)."""
    return (*inputs, perspective, list_kernel(stepping)[1], *bins, opaque_depth, write, cursor, *records, counter)


def list_signature(stepping: str):
    """(kernel, argument types) of the list kernel collect_fragments runs in this way of stepping:
    the same for every scene (as raster/scanline.py: lane_signature), so compileahead.py can
    compile it before a transparent frame's triangles exist."""
    inputs, one = one_triangle()
    args = _list_args(inputs, True, stepping, (np.zeros(2, np.int64), one), np.ones((1, 1), np.float32), False, one,
                      _records(0, 3, masked=False), one)
    return list_kernel(stepping)[0], lane_types(args)


def collect_sample_fragments(xs, ys, zs, iws, attrs, tris, ids, sample_depth, *, samples, width, height,
                             perspective=True, stepping="incremental"):
    """collect_fragments multisampled: one fragment per pixel and primitive that covers a sample in
    front of that sample's opaque depth (sample_depth (height * width, S), window rows), its values
    and depth at the pixel's center (raster/multisample.py: list_write). Returns (offsets, depth,
    face, mask, attrs, pixel); mask[k] has bit s set for the samples fragment k is in front at."""
    pattern = sample_pattern(samples)
    xs, ys, zs, iws, attrs, tris, ids = triangle_inputs(xs, ys, zs, iws, attrs, tris, ids)
    band_start, band_tris = bin_triangles(ys, tris, height, *pattern_reach(pattern))

    def list_pass(write, cursor, depth, face, mask, frag_attr):
        run_lanes(ms_list_bands, lanes(len(band_start) - 1), xs, ys, zs, iws, attrs, tris, ids, bool(perspective),
                  stepping == "anchored", pattern, band_start, band_tris, sample_depth, width, write, cursor, depth,
                  face, mask, frag_attr, task_counter())

    offsets, (depth, face, mask, frag_attr), pixel = _two_passes(height * width, attrs.shape[1], list_pass,
                                                                 masked=True)
    return offsets, depth, face, mask, frag_attr, pixel


def _records(n, k_attr, masked):
    """Room for n fragments: depth, face[, mask], attributes."""
    mask = (np.empty(n, np.int32),) if masked else ()
    return (np.empty(n, np.float32), np.empty(n, np.int32), *mask, np.empty((n, k_attr), np.float32))


def _two_passes(n_pixels, k_attr, list_pass, masked):
    """The lists in two passes of one walk: the first counts each pixel's fragments, a prefix sum
    places them, the second records them. Returns (offsets, records, pixel of each fragment)."""
    counts = np.zeros(n_pixels, np.int64)
    list_pass(False, counts, *_records(0, k_attr, masked))
    offsets = np.concatenate(([0], np.cumsum(counts)))
    records = _records(int(offsets[-1]), k_attr, masked)
    list_pass(True, offsets[:-1].copy(), *records)
    return offsets, records, np.repeat(np.arange(n_pixels, dtype=np.int64), counts)


@njit(cache=True, inline="always")
def _nearer(i, j, depth, color, alpha):
    """Fragment i before j: nearer, or at the same depth, lower in (r, g, b, alpha)."""
    if depth[i] != depth[j]:
        return depth[i] < depth[j]
    for c in range(3):
        if color[i, c] != color[j, c]:
            return color[i, c] < color[j, c]
    return alpha[i] < alpha[j]


@njit(cache=True, inline="always")
def _sorted_layers(p, offsets, depth, color, alpha, order):
    """How many fragments pixel p has; order[:n] = them, nearest first (insertion sort)."""
    start, n = offsets[p], offsets[p + 1] - offsets[p]
    for i in range(n):
        k = start + i
        j = i
        while j > 0 and _nearer(k, order[j - 1], depth, color, alpha):
            order[j] = order[j - 1]
            j -= 1
        order[j] = k
    return n


@njit(cache=True, inline="always")
def _over(k, color, alpha, r, g, b, covered):
    """Fragment k over (r, g, b) of coverage `covered`: c = a c_k + (1 - a) c, likewise the coverage."""
    a = float(alpha[k])
    return (a * color[k, 0] + (1.0 - a) * r, a * color[k, 1] + (1.0 - a) * g, a * color[k, 2] + (1.0 - a) * b,
            a + (1.0 - a) * covered)


@njit(cache=True, nogil=True, error_model="numpy")
def composite_lists(lane, lanes, offsets, depth, color, alpha, longest, frame, cover):
    """frame[y, x] = its fragments composited back to front over it: c = a c_front + (1 - a) c_behind;
    cover[y, x] (unless cover is empty) likewise, a_out = a + (1 - a) a_behind. A lane's rows:
    every lanes-th.

    longest: the most fragments any pixel has (the sort's scratch size).
    """
    height, width = frame.shape[0], frame.shape[1]
    order = np.empty(longest, np.int64)
    for y in range(lane, height, lanes):
        for x in range(width):
            n = _sorted_layers(y * width + x, offsets, depth, color, alpha, order)
            if n == 0:
                continue
            r, g, b = float(frame[y, x, 0]), float(frame[y, x, 1]), float(frame[y, x, 2])
            covered = float(cover[y, x]) if cover.shape[0] > 0 else 0.0
            for i in range(n - 1, -1, -1):
                r, g, b, covered = _over(order[i], color, alpha, r, g, b, covered)
            frame[y, x, 0], frame[y, x, 1], frame[y, x, 2] = r, g, b
            if cover.shape[0] > 0:
                cover[y, x] = covered


@njit(cache=True, nogil=True, error_model="numpy")
def composite_samples(lane, lanes, offsets, depth, mask, color, alpha, longest, opaque_start, sample_slot,
                      opaque_color, background, frame, cover):
    """composite_lists per sample: each sample of a pixel with fragments is its opaque color (the
    opaque fragment it holds, sample_slot; else the background) with the fragments in front of it
    (mask) composited back to front, in the pixel's order; frame[y, x] is the samples' mean, cover
    (unless empty) the mean of their alphas (1 opaque, 0 background). A pixel without fragments
    keeps what the opaque resolve gave it. A lane's rows: every lanes-th."""
    height, width, n_samples = frame.shape[0], frame.shape[1], sample_slot.shape[1]
    order = np.empty(longest, np.int64)
    for y in range(lane, height, lanes):
        for x in range(width):
            p = y * width + x
            n = _sorted_layers(p, offsets, depth, color, alpha, order)
            if n == 0:
                continue
            total_r, total_g, total_b, total_a = 0.0, 0.0, 0.0, 0.0
            for s in range(n_samples):
                slot = sample_slot[p, s]
                if slot >= 0:
                    o = opaque_start[p] + slot
                    r, g, b = float(opaque_color[o, 0]), float(opaque_color[o, 1]), float(opaque_color[o, 2])
                    covered = 1.0
                else:
                    r, g, b, covered = float(background[0]), float(background[1]), float(background[2]), 0.0
                for i in range(n - 1, -1, -1):
                    if (mask[order[i]] >> s) & 1:
                        r, g, b, covered = _over(order[i], color, alpha, r, g, b, covered)
                total_r, total_g, total_b, total_a = total_r + r, total_g + g, total_b + b, total_a + covered
            frame[y, x, 0] = total_r / n_samples
            frame[y, x, 1] = total_g / n_samples
            frame[y, x, 2] = total_b / n_samples
            if cover.shape[0] > 0:
                cover[y, x] = total_a / n_samples


_NO_COVER = np.zeros((0, 0), np.float32)


def composite(offsets, depth, color, alpha, frame, cover=None) -> None:
    """Composite the pixel lists (collect_fragments' offsets) over frame, in place; and over cover,
    the covered fraction of each pixel (window rows), unless None."""
    if len(depth):
        run_lanes(composite_lists, lanes(frame.shape[0]), offsets, depth,
                  np.ascontiguousarray(color, dtype=np.float32), np.ascontiguousarray(alpha, dtype=np.float32),
                  int(np.diff(offsets).max()), frame, _NO_COVER if cover is None else cover)


def composite_multisampled(offsets, depth, mask, color, alpha, opaque, frame, cover=None) -> None:
    """Composite collect_sample_fragments' lists per sample over the opaque samples, in place:
    opaque = (pix_start, sample_slot, shaded colors, background) of the opaque pass's fragments."""
    if len(depth):
        start, slots, opaque_color, background = opaque
        run_lanes(composite_samples, lanes(frame.shape[0]), offsets, depth, mask,
                  np.ascontiguousarray(color, dtype=np.float32), np.ascontiguousarray(alpha, dtype=np.float32),
                  int(np.diff(offsets).max()), start, slots, np.ascontiguousarray(opaque_color, dtype=np.float32),
                  background, frame, _NO_COVER if cover is None else cover)
