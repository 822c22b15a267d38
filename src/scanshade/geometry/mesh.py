"""The one mesh type every stage after loading sees: flat NumPy arrays."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Mesh:
    """A triangle mesh in object space.

    positions: (V, 3) float64
    faces:     (F, 3) int64, vertex indices; front faces counter-clockwise
               seen from outside unless the object says ``front_face = "cw"``
    normals:   (V, 3) float64 unit vertex normals, or None (then computed)
    uvs:       (V, 2) float64 texture coordinates, or None
    colors:    (V, 3) float64 vertex colors in 0..1, or None
    image:     (H, W, 4) float32 RGBA, bottom row first: the texture the
               file's material names (an OBJ's map_Kd), or None
    """

    positions: np.ndarray
    faces: np.ndarray
    normals: np.ndarray | None = None
    uvs: np.ndarray | None = None
    colors: np.ndarray | None = None
    image: np.ndarray | None = None

    @property
    def n_vertices(self) -> int:
        return int(self.positions.shape[0])

    @property
    def n_faces(self) -> int:
        return int(self.faces.shape[0])
