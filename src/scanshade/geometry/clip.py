"""Homogeneous clipping before the perspective divide.

A triangle is cut against six planes of clip space, each written as
``dot(plane, (x, y, z, w)) >= 0``: near (z >= -w), far (z <= w) and a guard
band at |x|, |y| <= G w whose G keeps every window coordinate within
``GUARD_PX`` pixels of the viewport's center. The near and far planes are
what keep w > 0 for everything that survives (w >= |z|), so the divide
cannot fail. The one exception, (0, 0, 0, 0), lies on all six planes at
once and is no point at all (no perspective camera produces it: at w = 0
its z is 2 f n / (n - f)); like a non-finite vertex it drops its triangle.
The guard band is what keeps the rasterizer's fixed-point products inside
int64 (see raster/edges.py). Nothing is clipped against the viewport itself:
the rasterizer's span clamping does that for free.

Why the cut cannot crack a shared edge: an edge's intersection with a plane
is always computed from its inside end toward its outside end,
``p = a + t (b - a)`` with ``t = d_a / (d_a - d_b)``, so two triangles that
share the edge compute the bit-identical point. ``d_a >= 0 > d_b`` makes the
denominator strictly positive and t in [0, 1): no division by zero.

The kernel runs twice over the triangles, in parallel: a first pass counts
what each triangle becomes (0, 1 or up to 7 triangles, and its new
vertices), a prefix sum places the pieces, and a second pass writes them.
Triangles keep their submission order, which is the order depth ties are
decided in.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from scanshade.kernelargs import as_attributes, as_input
from scanshade.lanes import LANE_BLOCK, blocks, lanes, run_lanes

GUARD_PX = 2.0 ** 19          # window coordinates stay within this many pixels of the center
_MAX_POLY = 12                # a triangle cut by 6 planes has at most 9 vertices


def clip_planes(width: int, height: int) -> np.ndarray:
    """The six planes (rows of a, b, c, d) for a viewport."""
    gx, gy = 2.0 * GUARD_PX / width, 2.0 * GUARD_PX / height
    return np.array([
        [0.0, 0.0, 1.0, 1.0],      # near:  z + w >= 0
        [0.0, 0.0, -1.0, 1.0],     # far:   w - z >= 0
        [1.0, 0.0, 0.0, gx],       # guard band, left
        [-1.0, 0.0, 0.0, gx],      # right
        [0.0, 1.0, 0.0, gy],       # bottom
        [0.0, -1.0, 0.0, gy],      # top
    ])


@njit(cache=True, inline="always")
def _dist(planes, p, pos, i):
    return (planes[p, 0] * pos[i, 0] + planes[p, 1] * pos[i, 1]
            + planes[p, 2] * pos[i, 2] + planes[p, 3] * pos[i, 3])


@njit(cache=True)
def _outcodes(planes, pos, v):
    """Bit p set when vertex v is outside plane p; all bits when not finite, or no point."""
    code = 0
    for p in range(6):
        d = _dist(planes, p, pos, v)
        if not (d >= 0.0):      # NaN counts as outside
            code |= 1 << p
    if code == 0 and not (pos[v, 3] > 0.0):   # the clip-space origin, on all six planes at once
        code = (1 << 6) - 1
    return code


# The kernels here copy rows value by value: a slice assignment (dpos[m, :] = spos[i, :]) is
# general broadcasting code that Numba compiles anew for each pair of array types; the four of them
# made the clipper compile in 8 s instead of 2.
@njit(cache=True)
def _cut(planes, p, src, spos, sattr, n, dst, dpos, dattr):
    """One Sutherland-Hodgman step: polygon (src, spos, sattr)[:n] against plane p."""
    m = 0
    k_attr = sattr.shape[1]
    for i in range(n):
        j = (i + 1) % n
        di = _dist(planes, p, spos, i)
        dj = _dist(planes, p, spos, j)
        if di >= 0.0:
            dst[m] = src[i]
            for c in range(4):
                dpos[m, c] = spos[i, c]
            for c in range(k_attr):
                dattr[m, c] = sattr[i, c]
            m += 1
        if (di >= 0.0) != (dj >= 0.0):
            a, b, da, db = (i, j, di, dj) if di >= 0.0 else (j, i, dj, di)
            t = da / (da - db)
            dst[m] = -1
            for c in range(4):
                dpos[m, c] = spos[a, c] + t * (spos[b, c] - spos[a, c])
            for c in range(k_attr):
                dattr[m, c] = sattr[a, c] + t * (sattr[b, c] - sattr[a, c])
            m += 1
    return m


@njit(cache=True)
def _clip_one(planes, pos, attr, tri, src, ppos, pattr, src2, ppos2, pattr2):
    """Clip triangle `tri`; the polygon ends in (src, ppos, pattr). Returns its size."""
    for c in range(3):
        v = tri[c]
        src[c] = v
        for k in range(4):
            ppos[c, k] = pos[v, k]
        for k in range(attr.shape[1]):
            pattr[c, k] = attr[v, k]
    n = 3
    for p in range(6):
        n = _cut(planes, p, src, ppos, pattr, n, src2, ppos2, pattr2)
        src, src2 = src2, src
        ppos, ppos2 = ppos2, ppos
        pattr, pattr2 = pattr2, pattr
        if n < 3:
            return 0, src, ppos, pattr
    for i in range(n):
        # A cut within rounding of the clip-space origin can leave w <= 0 (or overflow
        # from coordinates near 1e308): no point to divide by, so no polygon.
        if not (ppos[i, 3] > 0.0 and np.isfinite(ppos[i, 0]) and np.isfinite(ppos[i, 1])
                and np.isfinite(ppos[i, 2]) and np.isfinite(ppos[i, 3])):
            return 0, src, ppos, pattr
    return n, src, ppos, pattr


@njit(cache=True)
def _classify(planes, pos, tris, t):
    """0: drop, 1: keep whole, 2: needs cutting."""
    c0 = _outcodes(planes, pos, tris[t, 0])
    c1 = _outcodes(planes, pos, tris[t, 1])
    c2 = _outcodes(planes, pos, tris[t, 2])
    if (c0 | c1 | c2) == 0:
        return 1
    if (c0 & c1 & c2) != 0:
        return 0
    for v in range(3):  # a non-finite vertex, or one that is no point, poisons the whole triangle
        i = tris[t, v]
        for c in range(4):
            if not np.isfinite(pos[i, c]):
                return 0
        if pos[i, 0] == 0.0 and pos[i, 1] == 0.0 and pos[i, 2] == 0.0 and pos[i, 3] == 0.0:
            return 0
    return 2


@njit(cache=True, nogil=True, error_model="numpy")
def _count(lane, lanes, planes, pos, attr, tris, kind, n_tris, n_new):
    """Each of a lane's triangles (every lanes-th block of LANE_BLOCK) classified: its kind, the
    triangles its clipped polygon makes, and the new vertices it needs."""
    k_attr = attr.shape[1]
    bufs = _scratch(k_attr)
    n = tris.shape[0]
    for start in range(lane * LANE_BLOCK, n, lanes * LANE_BLOCK):
        for t in range(start, min(start + LANE_BLOCK, n)):
            kind[t] = _classify(planes, pos, tris, t)
            if kind[t] == 1:
                n_tris[t] = 1
            elif kind[t] == 2:
                count, src, _, _ = _clip_one(planes, pos, attr, tris[t], *bufs)
                n_tris[t] = max(count - 2, 0)
                new = 0
                for i in range(count):
                    if src[i] < 0:
                        new += 1
                n_new[t] = new


@njit(cache=True)
def _scratch(k_attr):
    return (np.empty(_MAX_POLY, np.int64), np.empty((_MAX_POLY, 4)), np.empty((_MAX_POLY, k_attr)),
            np.empty(_MAX_POLY, np.int64), np.empty((_MAX_POLY, 4)), np.empty((_MAX_POLY, k_attr)))


@njit(cache=True, nogil=True, error_model="numpy")
def _write(lane, lanes, planes, pos, attr, tris, kind, tri_start, new_start, n_vertices,
           out_tris, out_src, new_pos, new_attr):
    """A lane's triangles written at their places: whole, or as the fan of their clipped polygon."""
    k_attr = attr.shape[1]
    bufs = _scratch(k_attr)
    index = np.empty(_MAX_POLY, np.int64)
    n = tris.shape[0]
    for start in range(lane * LANE_BLOCK, n, lanes * LANE_BLOCK):
        for t in range(start, min(start + LANE_BLOCK, n)):
            o = tri_start[t]
            if kind[t] == 1:
                for c in range(3):
                    out_tris[o, c] = tris[t, c]
                out_src[o] = t
            elif kind[t] == 2:
                count, src, ppos, pattr = _clip_one(planes, pos, attr, tris[t], *bufs)
                nv = new_start[t]
                for i in range(count):
                    if src[i] >= 0:
                        index[i] = src[i]
                    else:
                        for c in range(4):
                            new_pos[nv, c] = ppos[i, c]
                        for c in range(k_attr):
                            new_attr[nv, c] = pattr[i, c]
                        index[i] = n_vertices + nv
                        nv += 1
                for i in range(count - 2):          # a fan from the first vertex
                    out_tris[o + i, 0] = index[0]
                    out_tris[o + i, 1] = index[i + 1]
                    out_tris[o + i, 2] = index[i + 2]
                    out_src[o + i] = t


@njit(cache=True, nogil=True, error_model="numpy")
def _count_outside(lane, lanes, planes, pos, outside):
    """outside[lane] = how many of the lane's vertices lie outside some plane (or are no point)."""
    n = pos.shape[0]
    for start in range(lane * LANE_BLOCK, n, lanes * LANE_BLOCK):
        for v in range(start, min(start + LANE_BLOCK, n)):
            if _outcodes(planes, pos, v) != 0:
                outside[lane] += 1


def _any_outside(planes, pos) -> bool:
    n_lanes = lanes(blocks(len(pos), LANE_BLOCK))
    outside = np.zeros(n_lanes, np.int64)
    run_lanes(_count_outside, n_lanes, planes, pos, outside)
    return bool(outside.any())


def clip_triangles(pos: np.ndarray, attr: np.ndarray, tris: np.ndarray, width: int, height: int):
    """Clip triangles in homogeneous space.

    pos (V, 4) clip coordinates, attr (V, K) per-vertex attributes (linear
    in clip space, so a cut interpolates them exactly), tris (T, 3).
    Returns (pos', attr', tris', src): the input vertices followed by the
    new ones, the surviving triangles in submission order, and for each the
    index of the input triangle it came from.
    """
    planes = clip_planes(width, height)
    pos = as_input(pos, np.float64)
    attr = as_attributes(attr, len(pos))
    tris = as_input(np.reshape(tris, (-1, 3)), np.int64)
    n = tris.shape[0]
    if not _any_outside(planes, pos):   # all in view, the usual case: every triangle kept whole
        return pos, attr, tris, np.arange(n)
    kind = np.zeros(n, np.int64)
    n_tris = np.zeros(n, np.int64)
    n_new = np.zeros(n, np.int64)
    n_lanes = lanes(blocks(n, LANE_BLOCK))
    run_lanes(_count, n_lanes, planes, pos, attr, tris, kind, n_tris, n_new)
    tri_start = np.concatenate(([0], np.cumsum(n_tris)))
    new_start = np.concatenate(([0], np.cumsum(n_new)))
    out_tris = np.empty((tri_start[-1], 3), np.int64)
    out_src = np.empty(tri_start[-1], np.int64)
    new_pos = np.empty((new_start[-1], 4))
    new_attr = np.empty((new_start[-1], attr.shape[1]))
    run_lanes(_write, n_lanes, planes, pos, attr, tris, kind, tri_start, new_start, pos.shape[0],
              out_tris, out_src, new_pos, new_attr)
    if not len(new_pos):
        return pos, attr, out_tris, out_src
    return np.vstack((pos, new_pos)), np.vstack((attr, new_attr)), out_tris, out_src


def clip_segments(p0: np.ndarray, p1: np.ndarray, width: int, height: int):
    """Clip segments (N, 4) -> (N', 4) x 2 against the same six planes (Liang-Barsky).

    Vectorized NumPy: each plane narrows the parameter interval [t0, t1] of
    every segment at once; a segment whose interval empties is dropped.
    """
    planes = clip_planes(width, height)
    d0 = p0 @ planes.T          # (N, 6) signed distances of the two ends
    d1 = p1 @ planes.T
    finite = np.isfinite(d0).all(axis=1) & np.isfinite(d1).all(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_cross = d0 / (d0 - d1)
    t0 = np.max(np.where((d0 < 0) & (d1 >= 0), t_cross, 0.0), axis=1)
    t1 = np.min(np.where((d1 < 0) & (d0 >= 0), t_cross, 1.0), axis=1)
    keep = finite & ~((d0 < 0) & (d1 < 0)).any(axis=1) & (t0 <= t1)
    a, b, t0, t1 = p0[keep], p1[keep], t0[keep, None], t1[keep, None]
    return a + t0 * (b - a), a + t1 * (b - a)
