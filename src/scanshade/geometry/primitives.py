"""The built-in primitives of the scene format, as GLUT and GLU draw them.

A scene that names ``teapot`` or ``sphere`` means the picture OpenGL's
utility libraries give (Mesa is the reference), so every primitive here
follows its GLUT 3.7 / GLU routine: the same vertex positions, the same
normals (GL_AUTO_NORMAL for the teapot's patches, the quadric's analytic
normals elsewhere), the same texture coordinates where the library makes
them, and the same split of each quad into two triangles as Mesa's
primitive decomposition (so the provoking vertex of flat shading is the
one OpenGL uses).

Two things differ on purpose. Every face runs counter-clockwise seen from
outside (GLUT draws the teapot clockwise), and the quadrics' faces that
GLU leaves with zero area (the quad strips reaching a pole or an apex)
are dropped rather than drawn invisibly. The teapot keeps GLUT's
2 * grid^2 triangles per patch, the collapsed ones at the lid's knob and
the bottom's center included. Where GLUT gives no texture
coordinates (cube, torus, caps) the ones here are documented at each
function.

Everything is built with array arithmetic on index grids: the only loop is
over the teapot's patches.
"""

from __future__ import annotations

import inspect
import math

import numpy as np

from scanshade.geometry.mesh import Mesh
from scanshade.scene.load import too_many_triangles

# Newell's teapot as GLUT 3.7 stores it: each of the 10 patches lists 16
# indices into the control points, row-major as p[j][k] (j runs along the
# map's v, k along its u). The rim, body, lid and bottom patches are also
# mirrored in x and y; the handle and spout only in y.
TEAPOT_PATCHES = np.array(
    [
        # rim
        [102, 103, 104, 105, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15],
        # body
        [12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27],
        [24, 25, 26, 27, 29, 30, 31, 32, 33, 34, 35, 36, 37, 38, 39, 40],
        # lid
        [96, 96, 96, 96, 97, 98, 99, 100, 101, 101, 101, 101, 0, 1, 2, 3],
        [0, 1, 2, 3, 106, 107, 108, 109, 110, 111, 112, 113, 114, 115, 116, 117],
        # bottom
        [118, 118, 118, 118, 124, 122, 119, 121, 123, 126, 125, 120, 40, 39, 38, 37],
        # handle
        [41, 42, 43, 44, 45, 46, 47, 48, 49, 50, 51, 52, 53, 54, 55, 56],
        [53, 54, 55, 56, 57, 58, 59, 60, 61, 62, 63, 64, 28, 65, 66, 67],
        # spout
        [68, 69, 70, 71, 72, 73, 74, 75, 76, 77, 78, 79, 80, 81, 82, 83],
        [80, 81, 82, 83, 84, 85, 86, 87, 88, 89, 90, 91, 92, 93, 94, 95],
    ],
    dtype=np.int64,
)

# The patches mirrored in both x and y (GLUT's `i < 6`).
_FOUR_WAY_PATCHES = 6

TEAPOT_CONTROL_POINTS = np.array(
    [
        [0.2, 0, 2.7], [0.2, -0.112, 2.7], [0.112, -0.2, 2.7], [0, -0.2, 2.7],
        [1.3375, 0, 2.53125], [1.3375, -0.749, 2.53125], [0.749, -1.3375, 2.53125],
        [0, -1.3375, 2.53125], [1.4375, 0, 2.53125], [1.4375, -0.805, 2.53125],
        [0.805, -1.4375, 2.53125], [0, -1.4375, 2.53125], [1.5, 0, 2.4],
        [1.5, -0.84, 2.4], [0.84, -1.5, 2.4], [0, -1.5, 2.4], [1.75, 0, 1.875],
        [1.75, -0.98, 1.875], [0.98, -1.75, 1.875], [0, -1.75, 1.875], [2, 0, 1.35],
        [2, -1.12, 1.35], [1.12, -2, 1.35], [0, -2, 1.35], [2, 0, 0.9],
        [2, -1.12, 0.9], [1.12, -2, 0.9], [0, -2, 0.9], [-2, 0, 0.9], [2, 0, 0.45],
        [2, -1.12, 0.45], [1.12, -2, 0.45], [0, -2, 0.45], [1.5, 0, 0.225],
        [1.5, -0.84, 0.225], [0.84, -1.5, 0.225], [0, -1.5, 0.225], [1.5, 0, 0.15],
        [1.5, -0.84, 0.15], [0.84, -1.5, 0.15], [0, -1.5, 0.15], [-1.6, 0, 2.025],
        [-1.6, -0.3, 2.025], [-1.5, -0.3, 2.25], [-1.5, 0, 2.25], [-2.3, 0, 2.025],
        [-2.3, -0.3, 2.025], [-2.5, -0.3, 2.25], [-2.5, 0, 2.25], [-2.7, 0, 2.025],
        [-2.7, -0.3, 2.025], [-3, -0.3, 2.25], [-3, 0, 2.25], [-2.7, 0, 1.8],
        [-2.7, -0.3, 1.8], [-3, -0.3, 1.8], [-3, 0, 1.8], [-2.7, 0, 1.575],
        [-2.7, -0.3, 1.575], [-3, -0.3, 1.35], [-3, 0, 1.35], [-2.5, 0, 1.125],
        [-2.5, -0.3, 1.125], [-2.65, -0.3, 0.9375], [-2.65, 0, 0.9375],
        [-2, -0.3, 0.9], [-1.9, -0.3, 0.6], [-1.9, 0, 0.6], [1.7, 0, 1.425],
        [1.7, -0.66, 1.425], [1.7, -0.66, 0.6], [1.7, 0, 0.6], [2.6, 0, 1.425],
        [2.6, -0.66, 1.425], [3.1, -0.66, 0.825], [3.1, 0, 0.825], [2.3, 0, 2.1],
        [2.3, -0.25, 2.1], [2.4, -0.25, 2.025], [2.4, 0, 2.025], [2.7, 0, 2.4],
        [2.7, -0.25, 2.4], [3.3, -0.25, 2.4], [3.3, 0, 2.4], [2.8, 0, 2.475],
        [2.8, -0.25, 2.475], [3.525, -0.25, 2.49375], [3.525, 0, 2.49375],
        [2.9, 0, 2.475], [2.9, -0.15, 2.475], [3.45, -0.15, 2.5125],
        [3.45, 0, 2.5125], [2.8, 0, 2.4], [2.8, -0.15, 2.4], [3.2, -0.15, 2.4],
        [3.2, 0, 2.4], [0, 0, 3.15], [0.8, 0, 3.15], [0.8, -0.45, 3.15],
        [0.45, -0.8, 3.15], [0, -0.8, 3.15], [0, 0, 2.85], [1.4, 0, 2.4],
        [1.4, -0.784, 2.4], [0.784, -1.4, 2.4], [0, -1.4, 2.4], [0.4, 0, 2.55],
        [0.4, -0.224, 2.55], [0.224, -0.4, 2.55], [0, -0.4, 2.55], [1.3, 0, 2.55],
        [1.3, -0.728, 2.55], [0.728, -1.3, 2.55], [0, -1.3, 2.55], [1.3, 0, 2.4],
        [1.3, -0.728, 2.4], [0.728, -1.3, 2.4], [0, -1.3, 2.4], [0, 0, 0],
        [1.425, -0.798, 0], [1.5, 0, 0.075], [1.425, 0, 0], [0.798, -1.425, 0],
        [0, -1.5, 0.075], [0, -1.425, 0], [1.5, -0.84, 0.075], [0.84, -1.5, 0.075],
    ],
    dtype=np.float64,
)


def make_primitive(name: str, **params) -> Mesh:
    """The built-in primitive ``name`` with GLUT's parameters (see PRIMITIVES).

    Raises ValueError for an unknown name, an unknown parameter or a value
    out of range; the scene loader turns it into a SceneError.
    """
    try:
        build = _BUILDERS[name]
    except KeyError:
        known = ", ".join(sorted(_BUILDERS))
        raise ValueError(f"unknown primitive {name!r} (expected one of {known})") from None
    unknown = sorted(set(params) - set(PRIMITIVES[name]))
    if unknown:
        allowed = ", ".join(PRIMITIVES[name])
        raise ValueError(f"{name} has no parameter {unknown[0]!r} (its parameters: {allowed})")
    counts = {key: value for key, value in params.items() if isinstance(value, int)}
    refused = too_many_triangles(name, counts)
    if refused:
        raise ValueError(refused)
    return build(**params)


# --- teapot -------------------------------------------------------------------


def teapot(size: float = 1.0, grid: int = 7) -> Mesh:
    """glutSolidTeapot(size): 32 bicubic patches, each on a grid x grid mesh.

    Vertices on the borders between patches are repeated, one copy per
    patch, as GLUT evaluates them. Texture coordinates are each patch's
    (u, v) in 0..1 (GLUT's linear texture map).
    """
    size = _length("size", size)
    grid = _count("grid", grid, 1)
    control = teapot_control_patches(size)
    t = np.arange(grid + 1, dtype=np.float64) / grid
    positions, du, dv, duv = _bezier_surface(control, t)
    normals = _teapot_normals(du, dv, duv)

    n_patches, side = control.shape[0], grid + 1
    ids = np.arange(n_patches * side * side, dtype=np.int64).reshape(n_patches, side, side)
    # GLUT's strips run along u at fixed v rows: vertex 2i is (u_i, v_j), 2i+1 is (u_i, v_j+1).
    # Their order is clockwise about the outward normal, hence reversed.
    faces = _quad_strip_faces(ids[:, :-1, :], ids[:, 1:, :], reverse=True)

    u, v = np.meshgrid(t, t)  # [j, i]: v along rows, u along columns
    uvs = np.broadcast_to(np.stack([u, v], axis=-1), (n_patches, side, side, 2))
    return Mesh(
        positions=positions.reshape(-1, 3),
        faces=faces,
        normals=normals.reshape(-1, 3),
        uvs=np.ascontiguousarray(uvs.reshape(-1, 2)),
    )


def teapot_control_patches(size: float = 1.0) -> np.ndarray:
    """The 32 patches' control points (32, 4, 4, 3), [patch, v row, u column].

    As GLUT's teapot(): each patch p, its copy q mirrored in y with the u
    order reversed (so it keeps the orientation of p) and, for the first six,
    r mirrored in x (u reversed) and s mirrored in x and y; then the
    modelview of GLUT, rotate 270 degrees about x, scale 0.5 * size,
    translate (0, 0, -1.5), applied to the points (a Bezier patch follows
    its control points under any affine map).
    """
    patches = []
    for index, patch in enumerate(TEAPOT_PATCHES):
        p = TEAPOT_CONTROL_POINTS[patch].reshape(4, 4, 3)
        patches.append(p)
        patches.append(p[:, ::-1] * (1.0, -1.0, 1.0))
        if index < _FOUR_WAY_PATCHES:
            patches.append(p[:, ::-1] * (-1.0, 1.0, 1.0))
            patches.append(p * (-1.0, -1.0, 1.0))
    points = np.stack(patches)
    half = 0.5 * size
    # Rotating 270 degrees about x takes (x, y, z) to (x, z, -y), exactly.
    x, y, z = points[..., 0], points[..., 1], points[..., 2] - 1.5
    return np.stack([half * x, half * z, -half * y], axis=-1)


def _bernstein(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cubic Bernstein basis at t (n,) and its derivative: two (n, 4) arrays."""
    s = 1.0 - t
    basis = np.stack([s**3, 3.0 * t * s**2, 3.0 * t**2 * s, t**3], axis=-1)
    slope = np.stack(
        [-3.0 * s**2, 3.0 * s**2 - 6.0 * t * s, 6.0 * t * s - 3.0 * t**2, 3.0 * t**2], axis=-1
    )
    return basis, slope


def _bezier_surface(control: np.ndarray, t: np.ndarray):
    """Positions and derivatives of bicubic patches on the tensor grid t x t.

    control is (P, 4, 4, 3) indexed [patch, v row, u column]; each result is
    (P, n, n, 3) indexed [patch, v index, u index]: P, dP/du, dP/dv, d2P/dudv.
    """
    basis, slope = _bernstein(t)

    def evaluate(along_v, along_u):
        return np.einsum("jb,ia,pbac->pjic", along_v, along_u, control)

    return (
        evaluate(basis, basis),
        evaluate(basis, slope),
        evaluate(slope, basis),
        evaluate(slope, slope),
    )


def _teapot_normals(du: np.ndarray, dv: np.ndarray, duv: np.ndarray) -> np.ndarray:
    """GL_AUTO_NORMAL's normalize(dP/du x dP/dv), also where it vanishes.

    At the lid's knob and the bottom's center a whole row of control points
    is one point, so dP/du = 0 there and the cross product is zero (OpenGL
    then lights those vertices with a zero normal). Near such a row dP/du
    grows like v * d2P/dudv, so the limit of the normal is the direction of
    d2P/dudv x dP/dv; likewise dP/du x d2P/dudv where dP/dv vanishes.
    """
    normals = np.cross(du, dv)
    scale = np.max(np.abs(du)) * np.max(np.abs(dv))
    tiny = 1e-12 * scale
    degenerate = np.linalg.norm(normals, axis=-1) <= tiny
    if np.any(degenerate):
        u_vanishes = np.linalg.norm(du, axis=-1) <= np.linalg.norm(dv, axis=-1)
        limit = np.where(
            u_vanishes[..., None], np.cross(duv, dv), np.cross(du, duv)
        )
        normals = np.where(degenerate[..., None], limit, normals)
    return _unit(normals, fallback=(0.0, 1.0, 0.0))


# --- quadrics -------------------------------------------------------------------


def sphere(radius: float = 1.0, slices: int = 32, stacks: int = 16) -> Mesh:
    """gluSphere with texture coordinates: poles on +z (stack 0) and -z.

    As GLU: x = r sin(phi) sin(theta), y = r sin(phi) cos(theta),
    z = r cos(phi), theta = 2 pi i / slices, phi = pi j / stacks, texture
    (1 - i / slices, 1 - j / stacks); the seam column i = slices repeats
    i = 0 with its own u. At the poles each slice keeps its own pole vertex
    (its u differs) and the quad strip's zero-area half is dropped.
    """
    radius = _length("radius", radius)
    slices = _count("slices", slices, 3)
    stacks = _count("stacks", stacks, 2)
    sin_t, cos_t = _slice_circle(slices)
    phi = np.pi * np.arange(stacks + 1) / stacks
    sin_p, cos_p = np.sin(phi), np.cos(phi)
    sin_p[[0, -1]] = 0.0  # GLU's "make sure it comes to a point"

    normals = np.stack(
        np.broadcast_arrays(
            sin_p[:, None] * sin_t[None, :], sin_p[:, None] * cos_t[None, :], cos_p[:, None]
        ),
        axis=-1,
    )
    ids = _grid_ids(stacks + 1, slices + 1)
    uvs = _grid_uvs(1.0 - np.arange(slices + 1) / slices, 1.0 - np.arange(stacks + 1) / stacks)
    # GLU_OUTSIDE strips: vertex 2i on the lower ring j + 1, 2i + 1 on ring j.
    faces = _quad_strip_faces(ids[1:], ids[:-1])
    return _compact(
        Mesh(
            positions=radius * normals.reshape(-1, 3),
            faces=faces,
            normals=normals.reshape(-1, 3),
            uvs=uvs,
        )
    )


def cylinder(radius: float = 1.0, height: float = 1.0, slices: int = 32, stacks: int = 1) -> Mesh:
    """gluCylinder(radius, radius, height) capped by gluDisk at both ends.

    The side is GLU's (smooth radial normals, texture (1 - i / slices,
    j / stacks)); the caps are discs with flat normals -z at z = 0 and +z
    at z = height and gluDisk's texture (0.5 + x / 2r, 0.5 + y / 2r).
    """
    radius = _length("radius", radius)
    height = _length("height", height)
    slices = _count("slices", slices, 3)
    stacks = _count("stacks", stacks, 1)
    return _concatenate(
        [
            _glu_cylinder_side(radius, radius, height, slices, stacks),
            _glu_disk(radius, 0.0, slices, facing_up=False),
            _glu_disk(radius, height, slices, facing_up=True),
        ]
    )


def cone(base: float = 1.0, height: float = 1.0, slices: int = 32, stacks: int = 1) -> Mesh:
    """glutSolidCone: gluCylinder(base, 0, height) plus a base disc at z = 0.

    Side normals are GLU's, (height sin t, height cos t, base) normalized
    with t the vertex's slice angle, the apex included: each side triangle
    reaching the apex has an apex vertex of its own, the one GLU's quad
    strip keeps (slice i + 1's). GLUT 3.7's cone has no base; the disc
    (normal -z, gluDisk's texture) closes it as freeglut's does.
    """
    base = _length("base", base)
    height = _length("height", height)
    slices = _count("slices", slices, 3)
    stacks = _count("stacks", stacks, 1)
    return _concatenate(
        [
            _glu_cylinder_side(base, 0.0, height, slices, stacks),
            _glu_disk(base, 0.0, slices, facing_up=False),
        ]
    )


def _glu_cylinder_side(bottom: float, top: float, height: float, slices: int, stacks: int) -> Mesh:
    sin_t, cos_t = _slice_circle(slices)
    fraction = np.arange(stacks + 1) / stacks
    ring_radius = bottom - (bottom - top) * fraction
    z = height * fraction
    positions = np.stack(
        np.broadcast_arrays(
            ring_radius[:, None] * sin_t, ring_radius[:, None] * cos_t, z[:, None]
        ),
        axis=-1,
    )
    slant = math.hypot(bottom - top, height)
    across, along = height / slant, (bottom - top) / slant
    normals = np.broadcast_to(
        np.stack([across * sin_t, across * cos_t, np.full_like(sin_t, along)], axis=-1),
        positions.shape,
    )
    ids = _grid_ids(stacks + 1, slices + 1)
    uvs = _grid_uvs(1.0 - np.arange(slices + 1) / slices, fraction)
    # GLU_OUTSIDE strips: vertex 2i on ring j (lower z), 2i + 1 on ring j + 1.
    faces = _quad_strip_faces(ids[:-1], ids[1:])
    return _compact(
        Mesh(
            positions=positions.reshape(-1, 3),
            faces=faces,
            normals=np.ascontiguousarray(normals.reshape(-1, 3)),
            uvs=uvs,
        )
    )


def _glu_disk(radius: float, z: float, slices: int, *, facing_up: bool) -> Mesh:
    """gluDisk(0, radius, slices, 1) at height z as a triangle fan.

    Facing up it is GLU_OUTSIDE (normal +z, the fan runs i = slices .. 0);
    facing down GLU_INSIDE (normal -z, i = 0 .. slices). Either way the
    fan's triangles are (center, previous, next), counter-clockwise seen
    from the side the normal points to.
    """
    sin_t, cos_t = _slice_circle(slices)
    sin_t, cos_t = sin_t[:slices], cos_t[:slices]
    positions = np.concatenate(
        [[[0.0, 0.0, z]], np.stack([radius * sin_t, radius * cos_t, np.full(slices, z)], axis=-1)]
    )
    uvs = np.concatenate([[[0.5, 0.5]], np.stack([0.5 + 0.5 * sin_t, 0.5 + 0.5 * cos_t], axis=-1)])
    normals = np.tile([0.0, 0.0, 1.0 if facing_up else -1.0], (slices + 1, 1))
    ring = 1 + np.arange(slices)
    following = 1 + (np.arange(slices) + 1) % slices
    center = np.zeros(slices, dtype=np.int64)
    if facing_up:
        faces = np.stack([center, following, ring], axis=-1)[::-1]
    else:
        faces = np.stack([center, ring, following], axis=-1)
    return Mesh(positions=positions, faces=np.ascontiguousarray(faces), normals=normals, uvs=uvs)


def torus(inner: float = 0.25, outer: float = 1.0, sides: int = 16, rings: int = 32) -> Mesh:
    """glutSolidTorus(inner, outer, sides, rings) in the x-y plane.

    As GLUT's doughnut(): ring angle theta, tube angle phi, the point
    ((R + r cos phi) cos theta, -(R + r cos phi) sin theta, r sin phi) with
    normal (cos phi cos theta, -cos phi sin theta, sin phi). GLUT gives no
    texture coordinates; here u = ring / rings, v = side / sides, with the
    seam rows repeated.
    """
    inner = _length("inner", inner)
    outer = _length("outer", outer)
    sides = _count("sides", sides, 3)
    rings = _count("rings", rings, 3)
    sin_ring, cos_ring = _slice_circle(rings)
    sin_side, cos_side = _slice_circle(sides)
    distance = outer + inner * cos_side  # from the axis, per side
    positions = np.stack(
        np.broadcast_arrays(
            cos_ring[:, None] * distance, -sin_ring[:, None] * distance, inner * sin_side
        ),
        axis=-1,
    )
    normals = np.stack(
        np.broadcast_arrays(
            cos_ring[:, None] * cos_side, -sin_ring[:, None] * cos_side, sin_side
        ),
        axis=-1,
    )
    ids = _grid_ids(rings + 1, sides + 1)
    uvs = _grid_uvs(np.arange(sides + 1) / sides, np.arange(rings + 1) / rings)[:, ::-1]
    # GLUT's strips: vertex 2m on ring k + 1, 2m + 1 on ring k.
    faces = _quad_strip_faces(ids[1:], ids[:-1])
    return Mesh(
        positions=positions.reshape(-1, 3),
        faces=faces,
        normals=normals.reshape(-1, 3),
        uvs=np.ascontiguousarray(uvs),
    )


# --- flat shapes ----------------------------------------------------------------

# glutSolidCube's corners (signs of x, y, z) and its quads with their normals.
_CUBE_CORNERS = np.array(
    [[-1, -1, -1], [-1, -1, 1], [-1, 1, 1], [-1, 1, -1],
     [1, -1, -1], [1, -1, 1], [1, 1, 1], [1, 1, -1]],
    dtype=np.float64,
)
_CUBE_QUADS = np.array(
    [[0, 1, 2, 3], [3, 2, 6, 7], [7, 6, 5, 4], [4, 5, 1, 0], [5, 6, 2, 1], [7, 4, 0, 3]],
    dtype=np.int64,
)
_CUBE_NORMALS = np.array(
    [[-1, 0, 0], [0, 1, 0], [1, 0, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=np.float64
)


def cube(size: float = 1.0) -> Mesh:
    """glutSolidCube(size): six quads drawn last to first, as GLUT does.

    Each face has its own four vertices (flat normals). GLUT gives no
    texture coordinates; here each face maps 0..1 upright as seen from
    outside: +y up on the four sides, -z up on the top (as the plane), +z
    up on the bottom.
    """
    size = _length("size", size)
    quads = _CUBE_QUADS[::-1]
    face_normals = _CUBE_NORMALS[::-1]
    corners = 0.5 * size * _CUBE_CORNERS[quads]  # (6, 4, 3)
    normals = np.repeat(face_normals[:, None, :], 4, axis=1)

    up = np.where(
        np.abs(face_normals[:, 1:2]) > 0.5,
        np.array([0.0, 0.0, -1.0]) * face_normals[:, 1:2],
        np.array([0.0, 1.0, 0.0]),
    )
    right = np.cross(up, face_normals)
    u = 0.5 + np.einsum("fvc,fc->fv", corners, right) / size
    v = 0.5 + np.einsum("fvc,fc->fv", corners, up) / size

    ids = np.arange(24, dtype=np.int64).reshape(6, 4)
    return Mesh(
        positions=corners.reshape(-1, 3),
        faces=_quad_faces(ids),
        normals=normals.reshape(-1, 3),
        uvs=np.stack([u, v], axis=-1).reshape(-1, 2),
    )


def plane(size: float = 1.0, divisions: int = 1) -> Mesh:
    """A size x size square in the x-z plane, normal +y, front face up.

    Texture u runs along +x and v along -z, so seen from above with +z
    toward the viewer the image is upright. Each of the divisions^2 quads
    is split as GL_QUADS splits (v0, v1, v3), (v1, v2, v3).
    """
    size = _length("size", size)
    divisions = _count("divisions", divisions, 1)
    steps = np.arange(divisions + 1) / divisions
    u, v = np.meshgrid(steps, steps)  # [row j along v, column i along u]
    positions = np.stack([size * (u - 0.5), np.zeros_like(u), size * (0.5 - v)], axis=-1)
    ids = _grid_ids(divisions + 1, divisions + 1)
    quads = np.stack([ids[:-1, :-1], ids[:-1, 1:], ids[1:, 1:], ids[1:, :-1]], axis=-1)
    n = (divisions + 1) ** 2
    return Mesh(
        positions=positions.reshape(-1, 3),
        faces=_quad_faces(quads.reshape(-1, 4)),
        normals=np.tile([0.0, 1.0, 0.0], (n, 1)),
        uvs=np.stack([u, v], axis=-1).reshape(-1, 2),
    )


# --- helpers --------------------------------------------------------------------


def _quad_strip_faces(first: np.ndarray, second: np.ndarray, *, reverse: bool = False) -> np.ndarray:
    """Triangles of GL_QUAD_STRIPs as Mesa decomposes them.

    first[..., i] and second[..., i] are strip vertices 2i and 2i + 1 (one
    strip per leading index). Quad i becomes (s2, s0, s3), (s0, s1, s3)
    with s0, s1, s2, s3 = first[i], second[i], first[i + 1], second[i + 1]:
    the quad's last vertex stays last, GL's provoking vertex for flat
    shading. reverse swaps the first two vertices, flipping the winding and
    keeping the provoking vertex.
    """
    s0, s1 = first[..., :-1], second[..., :-1]
    s2, s3 = first[..., 1:], second[..., 1:]
    if reverse:
        pair = (np.stack([s0, s2, s3], -1), np.stack([s1, s0, s3], -1))
    else:
        pair = (np.stack([s2, s0, s3], -1), np.stack([s0, s1, s3], -1))
    return np.ascontiguousarray(np.stack(pair, axis=-2).reshape(-1, 3), dtype=np.int64)


def _quad_faces(quads: np.ndarray) -> np.ndarray:
    """GL_QUADS (v0, v1, v2, v3) as Mesa splits them: (v0, v1, v3), (v1, v2, v3)."""
    pair = np.stack([quads[:, [0, 1, 3]], quads[:, [1, 2, 3]]], axis=1)
    return np.ascontiguousarray(pair.reshape(-1, 3), dtype=np.int64)


def _grid_ids(rows: int, columns: int) -> np.ndarray:
    return np.arange(rows * columns, dtype=np.int64).reshape(rows, columns)


def _grid_uvs(u_per_column: np.ndarray, v_per_row: np.ndarray) -> np.ndarray:
    u, v = np.meshgrid(u_per_column, v_per_row)
    return np.stack([u, v], axis=-1).reshape(-1, 2)


def _slice_circle(slices: int) -> tuple[np.ndarray, np.ndarray]:
    """GLU's sin and cos of 2 pi i / slices for i = 0..slices, the last = the first."""
    angle = 2.0 * np.pi * np.arange(slices + 1) / slices
    sin, cos = np.sin(angle), np.cos(angle)
    sin[-1], cos[-1] = sin[0], cos[0]
    return sin, cos


def _compact(mesh: Mesh) -> Mesh:
    """Drop zero-area faces (two corners at one point) and unused vertices."""
    p = mesh.positions[mesh.faces]
    collapsed = (
        np.all(p[:, 0] == p[:, 1], axis=1)
        | np.all(p[:, 1] == p[:, 2], axis=1)
        | np.all(p[:, 2] == p[:, 0], axis=1)
    )
    faces = mesh.faces[~collapsed]
    used = np.zeros(mesh.n_vertices, dtype=bool)
    used[faces.ravel()] = True
    new_index = np.cumsum(used) - 1
    return Mesh(
        positions=mesh.positions[used],
        faces=new_index[faces].astype(np.int64),
        normals=None if mesh.normals is None else mesh.normals[used],
        uvs=None if mesh.uvs is None else mesh.uvs[used],
    )


def _concatenate(parts: list[Mesh]) -> Mesh:
    offsets = np.cumsum([0] + [part.n_vertices for part in parts[:-1]])
    return Mesh(
        positions=np.concatenate([part.positions for part in parts]),
        faces=np.concatenate([part.faces + offset for part, offset in zip(parts, offsets)]),
        normals=np.concatenate([part.normals for part in parts]),
        uvs=np.concatenate([part.uvs for part in parts]),
    )


def _unit(vectors: np.ndarray, fallback) -> np.ndarray:
    length = np.linalg.norm(vectors, axis=-1, keepdims=True)
    safe = np.where(length > 0.0, length, 1.0)
    return np.where(length > 0.0, vectors / safe, np.asarray(fallback, dtype=np.float64))


def _length(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{name} must be a number, not {value!r}")
    value = float(value)
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f"{name} must be a finite number > 0, not {value!r}")
    return value


def _count(name: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an integer, not {value!r}")
    if value < minimum:
        raise ValueError(f"{name} must be >= {minimum}, not {value}")
    return int(value)


_BUILDERS = {
    "teapot": teapot,
    "sphere": sphere,
    "cube": cube,
    "plane": plane,
    "cylinder": cylinder,
    "cone": cone,
    "torus": torus,
}

# Each primitive's parameters and their defaults, in the contract's order.
PRIMITIVES: dict[str, dict[str, float | int]] = {
    name: {key: p.default for key, p in inspect.signature(build).parameters.items()}
    for name, build in _BUILDERS.items()
}
