"""Independent references for the rasterizer tests: edge functions, not DDA walks."""

import numpy as np

from scanshade.raster.edges import SUBPIXEL, snap
from scanshade.raster.scanline import rasterize


def covered_reference(fixed, width, height):
    """Pixel centers inside the snapped triangle by exact integer edge functions.

    The tie rule written the other way round from the rasterizer: for a
    counter-clockwise triangle (y up) a center on an edge is in when the
    edge runs downward (a left edge) or is horizontal running +x (a bottom
    edge).
    """
    p = np.asarray(fixed, dtype=np.int64)
    area = (p[1, 0] - p[0, 0]) * (p[2, 1] - p[0, 1]) - (p[2, 0] - p[0, 0]) * (p[1, 1] - p[0, 1])
    if area == 0:
        return np.zeros((height, width), bool)
    if area < 0:
        p = p[[0, 2, 1]]
    yy, xx = np.mgrid[0:height, 0:width]
    cx, cy = xx * SUBPIXEL + SUBPIXEL // 2, yy * SUBPIXEL + SUBPIXEL // 2
    inside = np.ones((height, width), bool)
    for i in range(3):
        a, b = p[i], p[(i + 1) % 3]
        dx, dy = b[0] - a[0], b[1] - a[1]
        e = dx * (cy - a[1]) - dy * (cx - a[0])
        owns_ties = dy < 0 or (dy == 0 and dx > 0)
        inside &= (e > 0) | ((e == 0) & owns_ties)
    return inside


def barycentric(fixed, width, height):
    """(H, W, 3) barycentric coordinates of every pixel center w.r.t. the snapped vertices."""
    p = np.asarray(fixed, dtype=np.float64) / SUBPIXEL
    yy, xx = np.mgrid[0:height, 0:width] + 0.5
    t = np.array([[p[1, 0] - p[0, 0], p[2, 0] - p[0, 0]], [p[1, 1] - p[0, 1], p[2, 1] - p[0, 1]]])
    rhs = np.stack((xx - p[0, 0], yy - p[0, 1]), axis=-1)
    l12 = rhs @ np.linalg.inv(t).T
    return np.concatenate((1.0 - l12.sum(-1, keepdims=True), l12), axis=-1)


def raster_one(points, *, width, height, z=None, w=None, attrs=None, perspective=True):
    """Rasterize one triangle given in float window coordinates."""
    fixed = snap(np.asarray(points, dtype=np.float64))
    z = np.full(3, 0.5) if z is None else np.asarray(z, float)
    w = np.ones(3) if w is None else np.asarray(w, float)
    attrs = np.zeros((3, 0)) if attrs is None else np.asarray(attrs, float)
    depth, attr_buf, ids, frags = rasterize(fixed[:, 0], fixed[:, 1], z, 1.0 / w, attrs, np.array([[0, 1, 2]]),
                                            np.array([0]), width=width, height=height, perspective=perspective)
    return fixed, depth, attr_buf, ids >= 0, frags


def coverage_count(points, tris, width, height):
    """How many of the triangles cover each pixel (each rasterized on its own)."""
    fixed = snap(np.asarray(points, dtype=np.float64))
    count = np.zeros((height, width), np.int64)
    n = len(fixed)
    for i, tri in enumerate(np.asarray(tris)):
        _, _, ids, _ = rasterize(fixed[:, 0], fixed[:, 1], np.full(n, 0.5), np.ones(n), np.zeros((n, 0)),
                                 tri[None, :], np.array([i]), width=width, height=height)
        count += ids >= 0
    return count
