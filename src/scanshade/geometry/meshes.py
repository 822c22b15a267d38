"""Mesh files in, and the vertex normals every shading mode needs.

A scene's ``mesh`` may be a file trimesh reads, of one part or many (a
glTF's nodes, an OBJ's ``usemtl`` groups), each a ``FilePart`` placed by
its node's transform. What OpenGL would be given is what the file holds:
its vertex normals only when it really stores them (trimesh makes up
normals on request, which must not pass for the file's), its texture
coordinates, the image its material names (an OBJ's map_Kd, a glTF's
base color texture), its vertex or face colors, and what its material
says (geometry/file_materials.py). Everything else is computed here the way the
scene format says: smooth normals that stay faceted
across edges sharper than ``crease_angle``, or face normals everywhere for
``smooth = false``.

trimesh is imported only when a file is loaded: a scene of primitives, or
``scanshade --help``, should not pay for it.
"""

from __future__ import annotations

import logging
import math
import warnings
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numba import njit

from scanshade.errors import ScanshadeWarning, SceneError
from scanshade.geometry.file_materials import Look, part_look, to_display
from scanshade.geometry.mesh import Mesh

# Where no face says which way a vertex faces (only zero-area faces meet
# there), any unit vector is as good as another; it must not be NaN.
FALLBACK_NORMAL = (0.0, 0.0, 1.0)

# Slack on the crease test, so that a face is always within 0 degrees of
# itself despite rounding.
_CREASE_SLACK = 1e-12

# A normal this close to unit length is left as it is.
_UNIT_SLACK = 1e-12


# A mesh file's triangles at most: the arrays drawn from 50 million take about 10 GB.
MAX_MESH_TRIANGLES = 50_000_000


def _too_many(n: int) -> str:
    return f"has {n:,} triangles, more than the {MAX_MESH_TRIANGLES:,} a mesh file may have"


def _declared_triangles(path: Path) -> int | None:
    """The face count a PLY header or a binary STL states, read without loading the file; else None."""
    try:
        with path.open("rb") as file:
            head = file.read(4096)
    except OSError:
        return None
    suffix = path.suffix.lower()
    if suffix == ".ply" and head.startswith(b"ply"):
        for line in head.split(b"end_header")[0].splitlines():
            words = line.split()
            if len(words) == 3 and words[:2] == [b"element", b"face"] and words[2].isdigit():
                return int(words[2])
    elif suffix == ".stl" and len(head) >= 84 and not head.lstrip().startswith(b"solid"):
        count = int.from_bytes(head[80:84], "little")
        if path.stat().st_size == 84 + 50 * count:   # only a file of exactly that many facets is binary
            return count
    return None


class _Collect(logging.Handler):
    def __init__(self):
        super().__init__(logging.WARNING)
        self.lines = []

    def emit(self, record):
        line = record.getMessage()
        if record.exc_info and record.exc_info[1] is not None:
            error = record.exc_info[1]
            line += f" ({type(error).__name__}: {error})"
        if line not in self.lines:
            self.lines.append(line)


@contextmanager
def _trimesh_log_as_warnings(label: str):
    """trimesh's own log of a load (a texture it could not find, with its traceback) as one
    ScanshadeWarning a message, naming the file, instead of text on stderr."""
    log = logging.getLogger("trimesh")
    handler, propagate = _Collect(), log.propagate
    log.addHandler(handler)
    log.propagate = False
    try:
        yield
    finally:
        log.removeHandler(handler)
        log.propagate = propagate
    for line in handler.lines:
        warnings.warn(f"{label}: {line}", ScanshadeWarning, stacklevel=3)


@dataclass(frozen=True)
class FilePart:
    """One drawable part of a mesh file: a glTF node's mesh, an OBJ's ``usemtl`` group, one body."""

    mesh: Mesh                # placed by the node's transform
    name: str                 # the node's (or the group's) name
    look: Look | None         # what the file's material says of it, or None: it gives none


def load_mesh_parts(path, *, source: str, table: str) -> tuple[FilePart, ...]:
    """The parts of a mesh file, each with its own vertex data and material.

    Any problem is a SceneError on key ``mesh`` of ``table`` in ``source``.
    """
    label = str(path)

    def fail(message: str) -> SceneError:
        return SceneError(source, table, "mesh", f"{label}: {message}")

    if not Path(path).is_file():
        raise fail("no such file")
    declared = _declared_triangles(Path(path))
    if declared is not None and declared > MAX_MESH_TRIANGLES:   # said before trimesh reads it all
        raise fail(_too_many(declared))
    import trimesh

    try:
        with _trimesh_log_as_warnings(label):
            loaded = trimesh.load(str(path), process=False)
    except Exception as error:  # trimesh's loaders raise whatever their parser does
        raise fail(f"cannot be read as a mesh ({type(error).__name__}: {error})") from None

    parts = trimesh_parts(loaded, label)
    message = check_parts(parts)
    if message:
        raise fail(message)
    return parts


def trimesh_parts(loaded, label: str) -> tuple[FilePart, ...]:
    """The parts of what trimesh loaded (a Trimesh or a Scene), named `label` in warnings; those
    with faces only."""
    parts = [_file_part(geometry, transform, name, label) for name, geometry, transform in _triangle_parts(loaded)]
    return tuple(part for part in parts if part.mesh.n_faces > 0)


def check_parts(parts) -> str | None:
    """What makes these parts undrawable, in a few words, or None."""
    if not parts:
        return "has no faces (expected a triangle mesh)"
    total = sum(part.mesh.n_faces for part in parts)
    if total > MAX_MESH_TRIANGLES:
        return _too_many(total)
    for part in parts:
        mesh = part.mesh
        if not np.all(np.isfinite(mesh.positions)):
            return "has vertex coordinates that are NaN or infinite"
        if mesh.faces.min() < 0 or mesh.faces.max() >= mesh.n_vertices:
            return f"has faces that index vertices outside 0..{mesh.n_vertices - 1}"
    return None


def load_mesh_file(path, *, source: str, table: str) -> Mesh:
    """The triangles of a mesh file as one mesh (join_parts of load_mesh_parts)."""
    return join_parts(load_mesh_parts(path, source=source, table=table), label=str(path))


def join_parts(parts, *, label: str = "") -> Mesh:
    """A file's parts as one mesh, each placed by its transform.

    normals, uvs and colors are kept only where every part has them; the
    texture only where every part has texture coordinates and one image,
    which then covers them all (else the file is drawn untextured, with a
    warning: each part's own texture needs ``file_materials = true``).
    """
    meshes = [part.mesh for part in parts]
    offsets = np.cumsum([0] + [mesh.n_vertices for mesh in meshes[:-1]])

    def every(key):
        arrays = [getattr(mesh, key) for mesh in meshes]
        return None if any(a is None for a in arrays) else np.concatenate(arrays)

    uvs = every("uvs")
    images = [mesh.image for mesh in meshes if mesh.image is not None]
    image = images[0] if images else None
    if image is not None and (uvs is None or len(images) < len(meshes)
                              or any(other is not image and not np.array_equal(other, image) for other in images)):
        warnings.warn(f"{label}: its parts have different textures, or some none; drawn untextured "
                      "(file_materials = true draws each part with its own)", ScanshadeWarning, stacklevel=3)
        image = None
    return Mesh(
        positions=np.concatenate([mesh.positions for mesh in meshes]),
        faces=np.concatenate([mesh.faces + offset for mesh, offset in zip(meshes, offsets)]),
        normals=every("normals"),
        uvs=uvs,
        colors=every("colors"),
        image=image,
    )


def prepare_mesh(
    mesh: Mesh, *, smooth: bool, crease_angle: float, front_face: str = "ccw"
) -> Mesh:
    """A mesh that has unit normals at every vertex, as the object asks.

    smooth: the mesh's own normals when it has them, else smooth normals
    computed with crease_angle (degrees). Not smooth: every face gets its
    own three vertices, all with the face's normal. Computed normals point
    out of front faces, so for front_face = "cw" they are negated; normals
    the mesh brings are never changed but for normalizing.
    """
    sign = _front_sign(front_face)
    if smooth and mesh.normals is not None:
        normals = repair_normals(mesh.positions, mesh.faces, mesh.normals, sign=sign)
        return _with(mesh, normals=normals)
    if smooth:
        attributes = [a for a in (mesh.uvs, mesh.colors) if a is not None]
        source, faces, normals = _crease_split(
            mesh.positions, mesh.faces, crease_angle, attributes
        )
    else:
        source = mesh.faces.reshape(-1)
        faces = np.arange(source.shape[0], dtype=np.int64).reshape(-1, 3)
        normals = np.repeat(face_normals(mesh.positions, mesh.faces), 3, axis=0)
    return Mesh(
        positions=mesh.positions[source],
        faces=faces,
        normals=sign * normals,
        uvs=None if mesh.uvs is None else mesh.uvs[source],
        colors=None if mesh.colors is None else mesh.colors[source],
        image=mesh.image,
    )


def compute_normals(
    positions: np.ndarray, faces: np.ndarray, crease_angle_deg: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Smooth vertex normals that keep edges sharper than the crease angle.

    Vertices are welded by exact position first (an STL file is a soup of
    unconnected triangles). At each face corner the normal is the
    normalized sum of the area-weighted normals of the faces around that
    point whose unit normal is within crease_angle_deg of this face's.
    Returns (positions, faces, normals) with one vertex per distinct
    (position, normal) pair: welded where smooth, split where a crease is.
    """
    source, new_faces, normals = _crease_split(positions, faces, crease_angle_deg)
    return np.asarray(positions, dtype=np.float64)[source], new_faces, normals


def face_normals(positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Unit normals normalize(cross(v1 - v0, v2 - v0)), (F, 3).

    A zero-area face has no direction; it gets FALLBACK_NORMAL.
    """
    return _unit_rows(_area_normals(positions, faces))


def repair_normals(
    positions: np.ndarray, faces: np.ndarray, normals: np.ndarray, *, sign: float = 1.0
) -> np.ndarray:
    """The given normals as unit vectors; zero-length or NaN ones replaced.

    A replaced normal is the area-weighted mean of the faces around that
    vertex (times sign, so it points out of front faces), else
    FALLBACK_NORMAL.
    """
    normals = np.asarray(normals, dtype=np.float64)
    with np.errstate(invalid="ignore", over="ignore"):
        length = np.linalg.norm(normals, axis=1)
    usable = np.isfinite(length) & (length > 1e-30)
    # Unit normals stay bit for bit what the file or primitive said.
    rescale = usable & (np.abs(length - 1.0) > _UNIT_SLACK)
    repaired = normals.copy()
    repaired[rescale] = normals[rescale] / length[rescale, None]
    if not np.all(usable):
        computed = sign * _vertex_normals(positions, faces)
        repaired[~usable] = computed[~usable]
    return repaired


# --- normals ------------------------------------------------------------------


def _crease_split(positions, faces, crease_angle_deg, attributes=()):
    """(source vertex per output vertex, output faces, output normals).

    Output vertices are shared by corners that agree on position, normal
    and every array in attributes (per input vertex: uvs, colors).
    """
    angle = float(crease_angle_deg)
    if not (0.0 <= angle <= 180.0):
        raise ValueError(f"crease_angle must be in 0..180 degrees, not {crease_angle_deg!r}")
    positions = np.asarray(positions, dtype=np.float64)
    faces = np.ascontiguousarray(faces, dtype=np.int64)
    if faces.shape[0] == 0:
        return np.zeros(0, np.int64), faces.reshape(0, 3), np.zeros((0, 3))

    corners = faces.reshape(-1)
    point = _weld_rows(positions)
    if attributes:
        vertex_key = _weld_rows(np.hstack([positions, *attributes]))
    else:
        vertex_key = point
    corner_point = point[corners]
    order = np.argsort(corner_point, kind="stable")
    starts = np.searchsorted(corner_point[order], np.arange(corner_point.max() + 2))

    area = _area_normals(positions, faces)
    length = np.linalg.norm(area, axis=1)
    degenerate = ~(length > 0.0)  # NaN lengths too
    unit = area / np.where(degenerate, 1.0, length)[:, None]
    cos_crease = math.cos(math.radians(angle)) - _CREASE_SLACK

    output_id, first_corner, normals = _crease_kernel(
        corner_point, vertex_key[corners], order, starts, area, unit, degenerate, cos_crease,
        np.array(FALLBACK_NORMAL),
    )
    return corners[first_corner], output_id.reshape(-1, 3), normals[first_corner]


def _weld_rows(rows: np.ndarray) -> np.ndarray:
    """An id per row, equal for exactly equal rows (-0.0 equal to 0.0).

    A lexsort of the columns: several times faster than np.unique(axis=0).
    """
    rows = np.asarray(rows, dtype=np.float64) + 0.0
    order = np.lexsort(rows.T[::-1])
    ranked = rows[order]
    changes = np.ones(rows.shape[0], dtype=bool)
    changes[1:] = np.any(ranked[1:] != ranked[:-1], axis=1)
    ids = np.empty(rows.shape[0], dtype=np.int64)
    ids[order] = np.cumsum(changes) - 1
    return ids


@njit(cache=True)
def _crease_kernel(
    corner_point, corner_key, order, starts, area, unit, degenerate, cos_crease, fallback
):
    """Per face corner: the output vertex it maps to and its normal.

    Also returns, per output vertex, the first corner that made it.

    corner_point: the welded point of each corner; order and starts list
    the corners around each point (CSR, ascending corner order). A corner
    reuses an earlier corner's output vertex when both have the same
    vertex key (position and attributes) and bit-identical normals (the sums run over the same
    faces in the same order, so equal sets give equal bits).
    """
    n_corners = corner_point.shape[0]
    normals = np.empty((n_corners, 3))
    output_id = np.empty(n_corners, dtype=np.int64)
    first_corner = np.empty(n_corners, dtype=np.int64)
    next_id = 0
    for corner in range(n_corners):
        face = corner // 3
        point = corner_point[corner]
        sx = 0.0
        sy = 0.0
        sz = 0.0
        for k in range(starts[point], starts[point + 1]):
            other = order[k] // 3
            close = (
                unit[other, 0] * unit[face, 0]
                + unit[other, 1] * unit[face, 1]
                + unit[other, 2] * unit[face, 2]
            )
            # A zero-area face has no direction to compare: it takes all its neighbors.
            if degenerate[face] or close >= cos_crease:
                sx += area[other, 0]
                sy += area[other, 1]
                sz += area[other, 2]
        length = math.sqrt(sx * sx + sy * sy + sz * sz)
        unit_ok = math.isfinite(unit[face, 0]) and math.isfinite(unit[face, 1]) and math.isfinite(unit[face, 2])
        if length > 0.0 and math.isfinite(length):
            normals[corner, 0] = sx / length
            normals[corner, 1] = sy / length
            normals[corner, 2] = sz / length
        elif not degenerate[face] and unit_ok:
            for c in range(3):
                normals[corner, c] = unit[face, c]
        else:   # no area, or an area too large for float64 (coordinates near 1e200): never NaN
            for c in range(3):
                normals[corner, c] = fallback[c]

        output_id[corner] = -1
        for k in range(starts[point], starts[point + 1]):
            earlier = order[k]
            if earlier >= corner:
                break
            if (
                corner_key[earlier] == corner_key[corner]
                and normals[earlier, 0] == normals[corner, 0]
                and normals[earlier, 1] == normals[corner, 1]
                and normals[earlier, 2] == normals[corner, 2]
            ):
                output_id[corner] = output_id[earlier]
                break
        if output_id[corner] < 0:
            output_id[corner] = next_id
            first_corner[next_id] = corner
            next_id += 1
    return output_id, first_corner[:next_id], normals


def _area_normals(positions, faces) -> np.ndarray:
    """cross(v1 - v0, v2 - v0) per face: twice the area, along the normal."""
    p = np.asarray(positions, dtype=np.float64)[np.asarray(faces, dtype=np.int64)]
    return np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])


def _vertex_normals(positions, faces) -> np.ndarray:
    """Area-weighted mean face normal per input vertex (no welding, no crease)."""
    faces = np.asarray(faces, dtype=np.int64)
    area = _area_normals(positions, faces)
    total = np.zeros((np.asarray(positions).shape[0], 3))
    for axis in range(3):
        total[:, axis] = np.bincount(
            faces.reshape(-1), weights=np.repeat(area[:, axis], 3), minlength=total.shape[0]
        )
    return _unit_rows(total)


def _unit_rows(vectors: np.ndarray) -> np.ndarray:
    length = np.linalg.norm(vectors, axis=1, keepdims=True)
    usable = np.isfinite(length) & (length > 0.0)
    return np.where(usable, vectors / np.where(usable, length, 1.0), np.array(FALLBACK_NORMAL))


def _front_sign(front_face: str) -> float:
    if front_face == "ccw":
        return 1.0
    if front_face == "cw":
        return -1.0
    raise ValueError(f'front_face must be "ccw" or "cw", not {front_face!r}')


# --- files --------------------------------------------------------------------


def _triangle_parts(loaded):
    """(name, Trimesh, 4x4 transform) of each triangle part of what trimesh.load returned."""
    import trimesh

    if isinstance(loaded, trimesh.Trimesh):
        return [("mesh", loaded, np.eye(4))]
    if isinstance(loaded, trimesh.Scene):
        parts = []
        for node in loaded.graph.nodes_geometry:
            transform, geometry_name = loaded.graph[node]
            geometry = loaded.geometry.get(geometry_name)
            if isinstance(geometry, trimesh.Trimesh):
                parts.append((str(node), geometry, np.asarray(transform, dtype=np.float64)))
        return parts
    return []  # point clouds, paths: nothing to shade


def _file_part(geometry, transform: np.ndarray, name: str, label: str) -> FilePart:
    """Positions, faces, the file's own vertex data and the material of one part, placed.

    Must run before anything asks trimesh for vertex_normals: it computes
    them on request and caches them where loaded ones are kept.
    """
    # trimesh keeps a file's own normals only in its private cache, beside the ones it computes
    # on request: the one place to tell them apart (tests/geometry/test_meshes.py,
    # test_obj_normals_are_kept_exactly, fails if that changes).
    had_normals = "vertex_normals" in geometry._cache
    positions = np.asarray(geometry.vertices, dtype=np.float64)
    faces = np.asarray(geometry.faces, dtype=np.int64).reshape(-1, 3)
    n = positions.shape[0]

    normals = None
    if had_normals:
        normals = np.asarray(geometry._cache["vertex_normals"], dtype=np.float64)
        if normals.shape != (n, 3):
            normals = None

    linear, offset = transform[:3, :3], transform[:3, 3]
    if not np.array_equal(transform, np.eye(4)):
        positions = positions @ linear.T + offset
        if normals is not None:
            normals = normals @ np.linalg.inv(linear)  # rows times the inverse: the inverse transpose
        if np.linalg.det(linear) < 0.0:
            faces = faces[:, [1, 0, 2]]  # a mirroring placement turns front faces around
    visual = geometry.visual
    look = part_look(visual, name)
    image = _file_image(visual, label)
    if image is not None and look is not None and look.alpha_mode == "OPAQUE":
        image = image.copy()
        image[..., 3] = 1.0   # glTF's OPAQUE: the texture's alpha is not used
    gltf = label.lower().endswith((".glb", ".gltf"))   # whose COLOR_0 is linear, with a material or without
    mesh = Mesh(positions=positions, faces=faces, normals=normals, uvs=_file_uvs(visual, n),
                colors=_file_colors(visual, n, look, gltf), image=image)
    face_colors = _file_face_colors(visual, len(faces))
    if face_colors is not None:   # a color per face: the face gets corners of its own
        mesh = _unshared(mesh, face_colors)
    if mesh.normals is not None:
        mesh = _with(mesh, normals=repair_normals(mesh.positions, mesh.faces, mesh.normals))
    return FilePart(mesh=mesh, name=name, look=look)


def _unshared(mesh: Mesh, face_colors: np.ndarray) -> Mesh:
    corners = mesh.faces.reshape(-1)
    pick = lambda a: None if a is None else a[corners]   # noqa: E731
    return Mesh(positions=mesh.positions[corners], faces=np.arange(len(corners), dtype=np.int64).reshape(-1, 3),
                normals=pick(mesh.normals), uvs=pick(mesh.uvs), colors=np.repeat(face_colors, 3, axis=0),
                image=mesh.image)


def _file_uvs(visual, n_vertices: int):
    uv = getattr(visual, "uv", None) if getattr(visual, "kind", None) == "texture" else None
    if uv is None:
        return None
    uv = np.asarray(uv, dtype=np.float64)
    return uv if uv.shape == (n_vertices, 2) else None


# What trimesh gives a part with texture coordinates and no material of its own
# (trimesh.visual.material.color_image): a made-up 2x2 grey that would dim the
# part to 100/255 of its light. An image of a file has the format it was read in.
_PLACEHOLDER_PIXEL = (100, 100, 100, 255)


def _is_placeholder(image) -> bool:
    if getattr(image, "format", None) is not None or getattr(image, "size", None) != (2, 2):
        return False
    pixels = np.asarray(image)
    return pixels.shape == (2, 2, 4) and bool((pixels == _PLACEHOLDER_PIXEL).all())


def _file_image(visual, label: str):
    """The texture image of a textured part's material (an OBJ's map_Kd), as the samplers read it."""
    if getattr(visual, "kind", None) != "texture":
        return None
    material = getattr(visual, "material", None)
    image = getattr(material, "image", None) if material is not None else None
    if image is None:
        image = getattr(material, "baseColorTexture", None)   # a glTF material
    if image is None or _is_placeholder(image):
        return None
    from scanshade.scene.images import image_pixels

    try:
        return image_pixels(image)
    except (ValueError, OSError) as error:   # an image the file names but Pillow cannot use
        warnings.warn(f"{label}: its texture image cannot be used ({error}); drawn untextured", ScanshadeWarning,
                      stacklevel=2)
        return None


def _file_colors(visual, n_vertices: int, look, linear: bool = False):
    """The part's vertex colors in 0..1 as the equation takes them: a glTF's COLOR_0 (kept by trimesh
    beside a material) converted from linear, and scaled as its material says; None without them."""
    kind = getattr(visual, "kind", None)
    if kind == "vertex":
        colors = visual.vertex_colors
    elif kind == "texture":
        colors = (getattr(visual, "vertex_attributes", None) or {}).get("color")
    else:
        return None
    colors = _unit_colors(colors, n_vertices)
    if colors is None:
        return None
    if linear or (look is not None and look.linear_colors):
        colors = to_display(colors)
    return colors if look is None else colors * np.asarray(look.color_scale)


def _file_face_colors(visual, n_faces: int):
    if getattr(visual, "kind", None) != "face":
        return None
    return _unit_colors(visual.face_colors, n_faces)


def _unit_colors(colors, n: int):
    """RGB in 0..1 of n rows of bytes, 16-bit integers or floats; None if the shape is not that."""
    if colors is None:
        return None
    colors = np.asarray(colors)
    if colors.ndim != 2 or colors.shape[0] != n or colors.shape[1] < 3:
        return None
    rgb = colors[:, :3]
    if rgb.dtype.kind in "ui":
        return rgb.astype(np.float64) / float(np.iinfo(rgb.dtype).max)
    return np.clip(np.nan_to_num(rgb.astype(np.float64)), 0.0, 1.0)


def _with(mesh: Mesh, **changes) -> Mesh:
    fields = dict(
        positions=mesh.positions, faces=mesh.faces, normals=mesh.normals,
        uvs=mesh.uvs, colors=mesh.colors, image=mesh.image,
    )
    fields.update(changes)
    return Mesh(**fields)
