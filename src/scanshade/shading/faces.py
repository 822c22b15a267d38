"""Flat and unlit modes: one color per face, painted through the id buffer."""

from __future__ import annotations

from numba import njit

from scanshade.lanes import lanes, run_lanes


def paint_faces(id_buf, face_colors, background, out):
    """out[y, x] = face_colors[id] wherever a face won the pixel, the background elsewhere; returns out."""
    run_lanes(_paint_rows, lanes(id_buf.shape[0]), id_buf, face_colors, background, out)
    return out


@njit(cache=True, nogil=True, error_model="numpy")
def _paint_rows(lane, lanes, id_buf, face_colors, background, out):
    """A lane's rows of paint_faces: every lanes-th row."""
    for y in range(lane, id_buf.shape[0], lanes):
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
