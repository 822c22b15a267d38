"""The matrices OpenGL builds, built the same way (column vectors, p' = A @ p).

gluLookAt, gluPerspective and glOrtho are reproduced from their
specifications, so that a point lands on the same window coordinates as in
OpenGL; the model matrix is the contract's M = T * Rz * Ry * Rx * S.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np


def look_at(eye, target, up) -> np.ndarray:
    """gluLookAt: eye to the origin, looking down -z, with +y up."""
    eye = np.asarray(eye, dtype=np.float64)
    f = np.asarray(target, dtype=np.float64) - eye
    f /= np.linalg.norm(f)
    s = np.cross(f, np.asarray(up, dtype=np.float64))
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = s, u, -f
    view[:3, 3] = -view[:3, :3] @ eye
    return view


def perspective(fov_y_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    """gluPerspective, in float64 whatever the numbers' type (np.float32 too)."""
    fov_y_deg, aspect, near, far = float(fov_y_deg), float(aspect), float(near), float(far)
    f = 1.0 / np.tan(np.radians(fov_y_deg) / 2.0)
    proj = np.zeros((4, 4))
    proj[0, 0] = f / aspect
    proj[1, 1] = f
    proj[2, 2] = (far + near) / (near - far)
    proj[2, 3] = 2.0 * far * near / (near - far)
    proj[3, 2] = -1.0
    return proj


def ortho(left: float, right: float, bottom: float, top: float, near: float, far: float) -> np.ndarray:
    """glOrtho, in float64 whatever the numbers' type."""
    left, right, bottom, top, near, far = (float(v) for v in (left, right, bottom, top, near, far))
    proj = np.eye(4)
    proj[0, 0] = 2.0 / (right - left)
    proj[1, 1] = 2.0 / (top - bottom)
    proj[2, 2] = -2.0 / (far - near)
    proj[0, 3] = -(right + left) / (right - left)
    proj[1, 3] = -(top + bottom) / (top - bottom)
    proj[2, 3] = -(far + near) / (far - near)
    return proj


def _rotation(axis: int, degrees: float) -> np.ndarray:
    degrees = float(degrees)    # np.float32 degrees would keep the sines in float32
    c, s = np.cos(np.radians(degrees)), np.sin(np.radians(degrees))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    rot = np.eye(4)
    rot[i, i], rot[i, j], rot[j, i], rot[j, j] = c, -s, s, c
    return rot


def model_matrix(translate, rotate, scale) -> np.ndarray:
    """M = T * Rz * Ry * Rx * S: scale, then rotate about x, y, z, then translate (read-only)."""
    return _remembered(_model_matrix, translate, rotate, scale)


def _model_matrix(translate, rotate, scale) -> np.ndarray:
    t = np.eye(4)
    t[:3, 3] = translate
    s = np.diag([*np.broadcast_to(np.asarray(scale, dtype=np.float64), (3,)), 1.0])
    return t @ _rotation(2, rotate[2]) @ _rotation(1, rotate[1]) @ _rotation(0, rotate[0]) @ s


def normal_matrix(modelview: np.ndarray) -> np.ndarray:
    """The inverse transpose of the upper 3x3, as OpenGL transforms normals."""
    return np.linalg.inv(modelview[:3, :3]).T


def camera_matrices(camera, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """(view, projection) for a scene's camera and viewport (read-only)."""
    return _remembered(_camera_matrices, camera, width, height)


def _remembered(build, *key):
    """build(*key), made once per key: a frame of a small mesh spends more time building its
    matrices in NumPy (some 60 us for the camera's and an object's) than in its smaller kernels.
    The results are shared, so they are read-only. An unhashable key (a list where the scene
    model has a tuple) is built each time. Keys that compare equal (30 and np.float32(30.0))
    build the same matrix: every builder computes in float64 whatever its numbers' type."""
    try:
        return _remembered_build(build, key)
    except TypeError:
        return _frozen(build(*key))


@lru_cache(maxsize=256)
def _remembered_build(build, key):
    return _frozen(build(*key))


def _frozen(result):
    for array in result if isinstance(result, tuple) else (result,):
        array.flags.writeable = False
    return result


def _camera_matrices(camera, width, height):
    view = look_at(camera.eye, camera.target, camera.up)
    if camera.projection == "ortho":
        proj = ortho(*camera.ortho, camera.near, camera.far)
    else:
        proj = perspective(camera.fov_y, width / height, camera.near, camera.far)
    return view, proj


def transform_points(matrix: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(N, 3) points -> (N, 4) homogeneous, w = 1 in."""
    return points @ matrix[:3, :3].T + matrix[:3, 3]
