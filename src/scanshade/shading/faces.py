"""Flat and unlit modes: one color per face, painted through the id buffer."""

from __future__ import annotations

from numba import njit, prange


@njit(cache=True, parallel=True)
def paint_faces(id_buf, face_colors, background, out):
    """out[y, x] = face_colors[id] wherever a face won the pixel, the background elsewhere."""
    for y in prange(id_buf.shape[0]):
        for x in range(id_buf.shape[1]):
            f = id_buf[y, x]
            if f >= 0:
                out[y, x, 0] = face_colors[f, 0]
                out[y, x, 1] = face_colors[f, 1]
                out[y, x, 2] = face_colors[f, 2]
            else:
                out[y, x, 0] = background[0]
                out[y, x, 1] = background[1]
                out[y, x, 2] = background[2]
