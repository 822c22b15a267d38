"""Per-vertex and per-face geometry of one object, as kernels run on lanes.

The same arithmetic as the NumPy one-liners it replaces (p_eye = MV p,
p_clip = P p_eye, n_eye = normalize(N n)), done in one pass per vertex
and one per face without the temporaries that dominate a large mesh's
frame in NumPy. Each is serial code over every lanes-th block of
LANE_BLOCK items, run on all lanes at once (raster/tasks.py:
run_lanes).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from scanshade.lanes import LANE_BLOCK, blocks, lanes, run_lanes


@njit(cache=True, nogil=True, error_model="numpy")
def transform_vertices(lane, lanes, positions, normals, modelview, proj, nmat, eye, clip, eye_normals):
    """eye = MV p, clip = P eye, eye_normals = normalize(N n) (zero or non-finite becomes zero)."""
    n = positions.shape[0]
    for start in range(lane * LANE_BLOCK, n, lanes * LANE_BLOCK):
        for v in range(start, min(start + LANE_BLOCK, n)):
            x, y, z = positions[v, 0], positions[v, 1], positions[v, 2]
            for r in range(3):
                eye[v, r] = modelview[r, 0] * x + modelview[r, 1] * y + modelview[r, 2] * z + modelview[r, 3]
            for r in range(4):
                clip[v, r] = proj[r, 0] * eye[v, 0] + proj[r, 1] * eye[v, 1] + proj[r, 2] * eye[v, 2] + proj[r, 3]
            nx, ny, nz = normals[v, 0], normals[v, 1], normals[v, 2]
            ex = nmat[0, 0] * nx + nmat[0, 1] * ny + nmat[0, 2] * nz
            ey = nmat[1, 0] * nx + nmat[1, 1] * ny + nmat[1, 2] * nz
            ez = nmat[2, 0] * nx + nmat[2, 1] * ny + nmat[2, 2] * nz
            length = math.sqrt(ex * ex + ey * ey + ez * ez)
            if length > 0.0 and math.isfinite(length):
                eye_normals[v, 0], eye_normals[v, 1], eye_normals[v, 2] = ex / length, ey / length, ez / length
            else:   # zero, or overflowed: no direction (lit by its ambient only), never NaN
                eye_normals[v, 0], eye_normals[v, 1], eye_normals[v, 2] = 0.0, 0.0, 0.0


@njit(cache=True, nogil=True, error_model="numpy")
def face_setup(lane, lanes, positions, faces, nmat, clip, sign, clockwise, face_normals, front):
    """Face normals (normalize(N cross(v1 - v0, v2 - v0)) * sign) and front-facing flags.

    A face is front when its clip-space [x y w] rows have a positive
    determinant (counter-clockwise in window coordinates, also for faces
    crossing the near plane), inverted for clockwise front faces.
    """
    n = faces.shape[0]
    for start in range(lane * LANE_BLOCK, n, lanes * LANE_BLOCK):
        for f in range(start, min(start + LANE_BLOCK, n)):
            a, b, c = faces[f, 0], faces[f, 1], faces[f, 2]
            e1x, e1y, e1z = positions[b, 0] - positions[a, 0], positions[b, 1] - positions[a, 1], positions[b, 2] - positions[a, 2]
            e2x, e2y, e2z = positions[c, 0] - positions[a, 0], positions[c, 1] - positions[a, 1], positions[c, 2] - positions[a, 2]
            cx, cy, cz = e1y * e2z - e1z * e2y, e1z * e2x - e1x * e2z, e1x * e2y - e1y * e2x
            nx = nmat[0, 0] * cx + nmat[0, 1] * cy + nmat[0, 2] * cz
            ny = nmat[1, 0] * cx + nmat[1, 1] * cy + nmat[1, 2] * cz
            nz = nmat[2, 0] * cx + nmat[2, 1] * cy + nmat[2, 2] * cz
            length = math.sqrt(nx * nx + ny * ny + nz * nz)
            if length > 0.0 and math.isfinite(length):
                face_normals[f, 0], face_normals[f, 1], face_normals[f, 2] = sign * nx / length, sign * ny / length, sign * nz / length
            else:
                face_normals[f, 0], face_normals[f, 1], face_normals[f, 2] = 0.0, 0.0, 0.0
            det = (clip[a, 0] * (clip[b, 1] * clip[c, 3] - clip[b, 3] * clip[c, 1])
                   - clip[a, 1] * (clip[b, 0] * clip[c, 3] - clip[b, 3] * clip[c, 0])
                   + clip[a, 3] * (clip[b, 0] * clip[c, 1] - clip[b, 1] * clip[c, 0]))
            front[f] = (det > 0.0) != clockwise


def object_geometry(positions, normals, faces, modelview, proj, sign, clockwise):
    """(eye, clip, eye_normals, face_normals, front) for one object's mesh."""
    n_v, n_f = len(positions), len(faces)
    nmat = np.ascontiguousarray(np.linalg.inv(modelview[:3, :3]).T)
    eye, clip, eye_normals = np.empty((n_v, 3)), np.empty((n_v, 4)), np.empty((n_v, 3))
    run_lanes(transform_vertices, lanes(blocks(n_v, LANE_BLOCK)), positions, normals,
              np.ascontiguousarray(modelview), np.ascontiguousarray(proj), nmat, eye, clip, eye_normals)
    face_normals, front = np.empty((n_f, 3)), np.empty(n_f, np.bool_)
    run_lanes(face_setup, lanes(blocks(n_f, LANE_BLOCK)), positions, faces, nmat, clip, float(sign),
              bool(clockwise), face_normals, front)
    return eye, clip, eye_normals, face_normals, front
