"""Vertex snapping and the edge table: what each triangle hands the scanline walk.

Window coordinates are snapped to 1/256 px (round to nearest) and held as
int64. Coverage is then decided with integers only, so the same edge seen
from its two triangles gives the same pixels, and a shared edge neither
cracks nor draws twice.

An edge from (xa, ya) to (xb, yb), ya < yb in 1/256 px, crosses the center
of scanline y (Yc = 256 y + 128) at X = xa + (Yc - ya) dx / dy. The first
pixel center at or right of it, ceil((X - 128) / 256), is the exact rational
``ceil(N / D)`` with

    N(y) = xa dy + (Yc - ya) dx - 128 dy,     D = 256 dy > 0,

and N(y + 1) = N(y) + 256 dx. The walk keeps q = ceil(N / D) and the
remainder e = q D - N in [0, D) and steps them like Bresenham's DDA, so
x_left(y + 1) = x_left(y) + dx/dy is exact at every row, however tall the
edge: no error to accumulate. The span of a row is [q_left, q_right): a
center exactly on a left edge is in, on a right edge out; rows are the
half-open [y_min, y_max) of centers, so a center on a bottom edge is in and
on a top edge out (the contract's rule; Mesa's llvmpipe's).

Magnitudes: clipping keeps |window coordinates| below 2^19 px + the
viewport, i.e. |x|, |y| < 2^28 in 1/256 px, so |dx|, |dy| < 2^29, and every
product in N stays below 2^59: int64 never overflows. The same holds for
the edge functions dx (Yc - ya) - dy (Xc - xa) of a pixel center inside the
triangle, with which raster/scanline.py anchors each row's values.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from scanshade.lanes import LANE_BLOCK

SUBPIXEL_BITS = 8
SUBPIXEL = 1 << SUBPIXEL_BITS      # 256: the snapping grid, 1/256 px
HALF = SUBPIXEL // 2


def snap(window_xy: np.ndarray) -> np.ndarray:
    """Window coordinates (float) -> int64 in 1/256 px, rounded to nearest."""
    return np.floor(window_xy * SUBPIXEL + 0.5).astype(np.int64)


@njit(cache=True, nogil=True, error_model="numpy")
def window_coords(lane, lanes, pos, width, height, xs, ys, zs, iws):
    """Clip coordinates (V, 4) -> snapped window x, y, window depth z and 1/w, per vertex: a lane's
    blocks (scanshade/lanes.py).

    The arithmetic of `snap` on the viewport transform, per vertex. A
    vertex no clipped triangle uses may have w <= 0 or lie far outside
    the guard band: it gets zeros, never an overflowing conversion.
    """
    limit = 2.0 ** 40
    n = pos.shape[0]
    for start in range(lane * LANE_BLOCK, n, lanes * LANE_BLOCK):
        for v in range(start, min(start + LANE_BLOCK, n)):
            w = pos[v, 3]
            x = (pos[v, 0] / w + 1.0) * (width / 2.0)
            y = (pos[v, 1] / w + 1.0) * (height / 2.0)
            if w > 0.0 and abs(x) < limit and abs(y) < limit:
                xs[v] = np.int64(math.floor(x * SUBPIXEL + 0.5))
                ys[v] = np.int64(math.floor(y * SUBPIXEL + 0.5))
                zs[v] = (pos[v, 2] / w + 1.0) * 0.5
                iws[v] = 1.0 / w
            else:
                xs[v], ys[v], zs[v], iws[v] = 0, 0, 0.0, 0.0


@njit(cache=True, inline="always")
def ceil_div(n, d):
    """ceil(n / d) for integers, d > 0."""
    return -((-n) // d)


@njit(cache=True, inline="always")
def first_row(y_fixed):
    """The lowest row whose center lies at or above y_fixed."""
    return ceil_div(y_fixed - HALF, SUBPIXEL)


@njit(cache=True, inline="always")
def edge_start(xa, ya, xb, yb, row):
    """DDA state of edge a->b (ya < yb) at scanline `row`: (q, e, step_q, step_r, d)."""
    return sample_edge_start(xa, ya, xb, yb, row, HALF, HALF)


@njit(cache=True, inline="always")
def sample_edge_start(xa, ya, xb, yb, row, ox, oy):
    """edge_start for one sample of each pixel, at (ox, oy) in 1/256 px from the pixel's corner:
    q is the first pixel of `row` whose sample lies at or right of the edge, by the same exact
    rule as a center's (edge_start is this at the center, ox = oy = HALF)."""
    dx = xb - xa
    dy = yb - ya
    d = SUBPIXEL * dy
    n = xa * dy + (row * SUBPIXEL + oy - ya) * dx - ox * dy
    q = ceil_div(n, d)
    e = q * d - n
    step = SUBPIXEL * dx
    step_q = step // d
    step_r = step - step_q * d
    return q, e, step_q, step_r, d


@njit(cache=True, inline="always")
def sample_first_row(y_fixed, oy):
    """The lowest row whose sample at height oy (1/256 px above the pixel's bottom) lies at or above y_fixed."""
    return ceil_div(y_fixed - oy, SUBPIXEL)


@njit(cache=True, inline="always")
def edge_step(q, e, step_q, step_r, d):
    """The same edge one scanline up: x_left(y + 1) from x_left(y), exactly."""
    if step_r > e:
        return q + step_q + 1, e + d - step_r
    return q + step_q, e - step_r


@njit(cache=True, inline="always")
def sort_by_y(xs, ys, a, b, c):
    """Vertices a, b, c ordered by y (ties by x): vMin, vMid, vMax.

    Indices come as numbers, not a row of the triangle array: a row view
    would count references to the shared array on every triangle, an
    atomic operation both threads contend for.
    """
    if (ys[b], xs[b]) < (ys[a], xs[a]):
        a, b = b, a
    if (ys[c], xs[c]) < (ys[b], xs[b]):
        b, c = c, b
        if (ys[b], xs[b]) < (ys[a], xs[a]):
            a, b = b, a
    return a, b, c


@njit(cache=True, inline="always")
def row_range(ys, a, b, c, below, above):
    """Rows [first, end) whose centers triangle (a, b, c) spans, unclamped; with below and above
    (1/256 px) the rows of a triangle that much taller, as samples off the centers need."""
    y_min = min(ys[a], ys[b], ys[c]) - below
    y_max = max(ys[a], ys[b], ys[c]) + above
    return first_row(y_min), first_row(y_max)
