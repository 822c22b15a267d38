"""One-pixel lines for the ``wireframe`` and ``hidden-line`` modes.

Edges are drawn by their own rasterizer rather than as thin triangles
because a triangle narrower than a pixel covers almost no pixel centers:
its edges would break up into dashes. The rule below lights exactly one
fragment per column (or row) instead.

Conventions and precision
-------------------------

Coordinates are window coordinates: origin at the bottom-left, y up,
pixel (i, j) is column i, row j, centered at (i + 0.5, j + 0.5) and stored
at ``buf[j, i]``. The caller has clipped every segment to the view volume
and a guard band, so every coordinate is below 2**21 in magnitude.

*Major axis.* A segment is x-major when |dx| >= |dy| (so a 45-degree
diagonal steps by columns), else y-major. What follows is said for
x-major; y-major is the same with the axes swapped.

*Which columns.* The fragments are the columns i whose center i + 0.5
lies in the half-open interval [min(x0, x1), max(x0, x1)). This is the
exit-rule approximation of OpenGL's diamond-exit rule (section 3.4.1 of
the 1.x specifications): a segment never claims the column of both of its
ends, so two segments that meet end to end, both moving the same way
along the same major axis, share no fragment and leave no gap. Because
the interval does not depend on the direction, a segment drawn either way
gives the same fragments, bit for bit: an edge shared by two triangles is
drawn identically by both. The price, which OpenGL's own rule shares in
other forms, is at a vertex where the outline turns back along its major
axis: there both edges claim the vertex's column (a fragment may be
written twice) or neither does (the tip may lose a pixel). A zero-length
segment draws nothing.

*Which row.* In column i the row is j = floor(y(i + 0.5)), y(.) being the
segment's y at that x. A segment exactly on a row boundary therefore
lights the row above it, as a polygon edge would under the top-left rule.
The first and last column are found with ceil(lo - 0.5) and
ceil(hi - 0.5), exact in float64 below 2**52, so which columns are lit
never suffers rounding.

*Stepping.* y is anchored at the first column drawn (after clipping) from
the exact endpoint, y = y_lo + (i + 0.5 - x_lo) * dy/dx, then stepped,
y += dy/dx, in float64. Each step adds at most half an ulp of |y| < 2**21
(2**-32 px) plus the slope's own rounding (below 2**-53 px per step), so
after n columns y is off by less than n * 2**-31 px: a row differs from
the exact one only where the true y is that close to an integer. Anchoring
after clipping keeps n to the columns actually drawn.

*Depth.* z is linear in screen space along the major axis, stepped the
same way, and compared after rounding to float32, the depth buffer's own
precision: a fragment with the depth test passes when
float32(z) <= depth_buf[j, i] (LEQUAL, so an edge at exactly the depth
its face left behind is drawn). Lines read the depth buffer, never write
it.

*Robustness.* A segment with a NaN or infinite coordinate is skipped.
Columns are clipped to [0, W) by range before the loop, on the float
interval so that no huge coordinate overflows an integer; rows are
checked per fragment, in float, before any conversion. No index outside
the buffers is ever formed, with or without NUMBA_BOUNDSCHECK.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["draw_lines", "triangle_edges"]


@numba.njit(cache=True)
def _first_and_end(lo, hi, extent):
    """Indices [first, end) whose centers lie in [lo, hi), clipped to [0, extent)."""
    # Clamping the float bounds first keeps the int conversion in range.
    lo = min(max(lo, 0.0), float(extent))
    hi = min(max(hi, 0.0), float(extent))
    return int(math.ceil(lo - 0.5)), int(math.ceil(hi - 0.5))


@numba.njit(cache=True)
def _plot(color_buf, depth_buf, row, col, z, color, depth_test):
    """Write one fragment if it passes the depth test; 1 if written."""
    if depth_test and not (np.float32(z) <= depth_buf[row, col]):
        return 0
    color_buf[row, col, 0] = color[0]
    color_buf[row, col, 1] = color[1]
    color_buf[row, col, 2] = color[2]
    return 1


@numba.njit(cache=True)
def _walk(ma, na, za, mb, nb, zb, y_major, color_buf, depth_buf, color, depth_test):
    """Draw one segment along its major axis m; n is the minor axis.

    For an x-major segment (m, n) = (x, y); for a y-major one (y, x), and
    y_major tells which buffer axis is which.
    """
    if mb < ma:  # walk from the low end, so both directions agree bit for bit
        ma, na, za, mb, nb, zb = mb, nb, zb, ma, na, za
    major_extent = color_buf.shape[0] if y_major else color_buf.shape[1]
    minor_extent = color_buf.shape[1] if y_major else color_buf.shape[0]
    first, end = _first_and_end(ma, mb, major_extent)
    if first >= end:
        return 0
    dn = (nb - na) / (mb - ma)
    dz = (zb - za) / (mb - ma)
    offset = (first + 0.5) - ma
    n = na + offset * dn
    z = za + offset * dz
    written = 0
    for m in range(first, end):
        if 0.0 <= n < minor_extent:  # in float: n may be far outside int range
            k = int(n)  # floor, since n >= 0
            if y_major:
                written += _plot(color_buf, depth_buf, m, k, z, color, depth_test)
            else:
                written += _plot(color_buf, depth_buf, k, m, z, color, depth_test)
        n += dn
        z += dz
    return written


@numba.njit(cache=True)
def _draw_segment(xa, ya, za, xb, yb, zb, color_buf, depth_buf, color, depth_test):
    """Draw one segment; the number of fragments written."""
    if not (np.isfinite(xa) and np.isfinite(ya) and np.isfinite(za)
            and np.isfinite(xb) and np.isfinite(yb) and np.isfinite(zb)):
        return 0
    dx = xb - xa
    dy = yb - ya
    if dx == 0.0 and dy == 0.0:
        return 0
    if abs(dx) >= abs(dy):
        return _walk(xa, ya, za, xb, yb, zb, False, color_buf, depth_buf, color, depth_test)
    return _walk(ya, xa, za, yb, xb, zb, True, color_buf, depth_buf, color, depth_test)


@numba.njit(cache=True)
def _draw_segments(x0, y0, z0, x1, y1, z1, color_buf, depth_buf, color, depth_test):
    written = 0
    for s in range(x0.shape[0]):
        written += _draw_segment(x0[s], y0[s], z0[s], x1[s], y1[s], z1[s],
                                 color_buf, depth_buf, color, depth_test)
    return written


def _endpoint_array(values, name: str) -> np.ndarray:
    array = np.ascontiguousarray(values, dtype=np.float64)
    if array.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional, got shape {array.shape}")
    return array


def draw_lines(x0, y0, z0, x1, y1, z1, color_buf, depth_buf, color, depth_test: bool) -> int:
    """Draw segments (x0, y0, z0)-(x1, y1, z1) into ``color_buf``, in place.

    x0 .. z1: equal-length 1-D arrays of window coordinates, one entry per
        segment, already clipped by the caller (|coordinate| < 2**21).
    color_buf: (H, W, 3) float32, written in place, row 0 at the bottom.
    depth_buf: (H, W) float32, only read and only when ``depth_test``;
        may be None without the depth test.
    color: the 3 components written to every fragment.
    depth_test: draw only fragments with float32(z) <= depth_buf (LEQUAL).

    Returns the number of fragments written. The rule deciding which
    pixels are lit is described at the top of this module.
    """
    ends = [_endpoint_array(v, n) for v, n in
            ((x0, "x0"), (y0, "y0"), (z0, "z0"), (x1, "x1"), (y1, "y1"), (z1, "z1"))]
    if len({e.shape for e in ends}) != 1:
        raise ValueError("x0, y0, z0, x1, y1, z1 must have the same length")
    if not isinstance(color_buf, np.ndarray) or color_buf.dtype != np.float32:
        raise TypeError("color_buf must be a float32 numpy array (it is written in place)")
    if color_buf.ndim != 3 or color_buf.shape[2] != 3:
        raise ValueError(f"color_buf must have shape (H, W, 3), got {color_buf.shape}")
    if depth_test:
        if depth_buf is None:
            raise ValueError("the depth test needs a depth buffer")
        depth_buf = np.asarray(depth_buf)
        if depth_buf.dtype != np.float32 or depth_buf.shape != color_buf.shape[:2]:
            raise ValueError(
                f"depth_buf must be float32 of shape {color_buf.shape[:2]}, "
                f"got {depth_buf.dtype} {depth_buf.shape}")
    else:
        # Never read; a fixed stand-in keeps one compiled signature.
        depth_buf = np.empty((0, 0), dtype=np.float32)
    rgb = np.ascontiguousarray(color, dtype=np.float32)
    if rgb.shape != (3,):
        raise ValueError(f"color must have 3 components, got shape {rgb.shape}")
    return int(_draw_segments(*ends, color_buf, depth_buf, rgb, bool(depth_test)))


def triangle_edges(tris) -> tuple[np.ndarray, np.ndarray]:
    """The 3T edges of (T, 3) triangles as vertex-index arrays (a, b).

    Edge 3t + e of triangle t joins a[3t + e] to b[3t + e]: v0v1, v1v2,
    v2v0, in that order. Edges shared by two triangles appear twice; the
    rule of :func:`draw_lines` does not depend on a segment's direction,
    so both copies light the same pixels and no deduplication is needed.
    """
    tris = np.asarray(tris)
    if tris.ndim != 2 or tris.shape[1] != 3:
        raise ValueError(f"tris must have shape (T, 3), got {tris.shape}")
    if tris.size and not np.issubdtype(tris.dtype, np.integer):
        raise TypeError(f"tris must hold integer vertex indices, got {tris.dtype}")
    tris = tris.astype(np.int64, copy=False)
    return tris.reshape(-1).copy(), np.roll(tris, -1, axis=1).reshape(-1)
