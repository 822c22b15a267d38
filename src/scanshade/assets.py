"""What an object's files bring, prepared once: the mesh as drawn, and the texture with its mipmaps.

Every stage above asks here: the effect plan (does an object's OBJ bring
a map_Kd image? is any texel transparent?), the passes (the faces and the
texture coordinates) and the shadow maps (the casters' faces). Meshes
and textures are built once per distinct source and options, and shared
read-only by the frames of one scene (a bench, a turntable, a sweep).
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from scanshade.errors import MeshFileError, SceneError
from scanshade.scene.images import read_image


def object_mesh(obj, index, scene):
    """The object's mesh as every pass draws it: normals present, smooth or faceted; arrays read-only."""
    stamp = _file_stamp(obj.mesh.path) if obj.mesh.path is not None and obj.mesh.held is None else None
    return _prepared_mesh(obj.mesh, stamp, obj.smooth, obj.crease_angle, obj.front_face, scene.source, index)


def _file_stamp(path):
    try:
        info = path.stat()
        return info.st_mtime_ns, info.st_size
    except OSError:
        return None   # the loader reports the unreadable file


@functools.lru_cache(maxsize=32)
def _prepared_mesh(source, stamp, smooth, crease_angle, front_face, scene_file, index):
    """Built once per distinct mesh and options: frames of one scene (a bench, a turntable) share it.

    A mesh file's modification time and size are part of the key, so an
    edited file is read again.
    The arrays are made read-only, since every caller shares them.
    """
    from scanshade.geometry.meshes import join_parts, prepare_mesh   # trimesh only for a mesh file
    from scanshade.geometry.primitives import make_primitive

    if source.primitive is not None:
        mesh = make_primitive(source.primitive, **dict(source.params))
    else:
        parts = _source_parts(source, scene_file, index)
        mesh = join_parts(parts, label=str(source.path)) if source.part is None else parts[source.part].mesh
    mesh = prepare_mesh(mesh, smooth=smooth, crease_angle=crease_angle, front_face=front_face)
    for array in (mesh.positions, mesh.faces, mesh.normals, mesh.uvs, mesh.colors, mesh.image):
        if array is not None:
            array.flags.writeable = False
    return mesh


def _source_parts(source, scene_file, index):
    """The parts of a mesh source: the model held in memory, or its file's."""
    if source.held is not None:
        return source.held
    return _file_parts(source.path, _file_stamp(source.path), scene_file, index)


_TOKENS = itertools.count(1)


def held_source(loaded, name: str = "model"):
    """A MeshSource of a model in memory (a trimesh.Trimesh or trimesh.Scene), as a file of it would be.

    Raises ValueError, naming it, if it has nothing to draw.
    """
    from scanshade.geometry.meshes import check_parts, trimesh_parts
    from scanshade.scene.model import MeshSource

    parts = trimesh_parts(loaded, name)
    problem = check_parts(parts)
    if problem:
        raise ValueError(f"{name}: {problem}")
    return MeshSource(primitive=None, path=Path(name), held=parts, token=next(_TOKENS))


def _file_parts(path, stamp, scene_file, index):
    """A mesh file's parts (geometry/meshes.py: load_mesh_parts); a problem names object `index`."""
    try:
        return _read_parts(path, stamp)
    except SceneError as error:
        if os.path.abspath(scene_file) == str(path):   # a studio scene: the file is all the user gave
            raise MeshFileError(scene_file, error.message.removeprefix(f"{path}: ")) from None
        raise SceneError(scene_file, f"object.{index}", error.key, error.message) from None


@functools.lru_cache(maxsize=8)
def _read_parts(path, stamp):
    """Read once per file and version: every part of it, and the joined mesh, come from here."""
    from scanshade.geometry.meshes import load_mesh_parts

    return load_mesh_parts(path, source="", table="")


def file_part_scene(scene):
    """The scene with each object of ``file_materials = true`` on a mesh file replaced by one object
    per part of the file, each with the file's material for it (the object's own where the file has
    none), its texture, its sidedness and its alpha mode (geometry/file_materials.py). A scene
    without such an object is returned as it is."""
    if not any(obj.file_materials and obj.mesh.path is not None and obj.mesh.part is None
               for obj in scene.objects):
        return scene
    objects = []
    for index, obj in enumerate(scene.objects):
        if not (obj.file_materials and obj.mesh.path is not None and obj.mesh.part is None):
            objects.append(obj)
            continue
        parts = _source_parts(obj.mesh, scene.source, index)
        if obj.texture:
            bare = [part.name for part in parts if part.mesh.uvs is None]
            if bare:
                raise SceneError(scene.source, f"object.{index}", "texture",
                                 f"part {bare[0]!r} of {obj.mesh.path.name} has no texture coordinates, "
                                 "which a texture needs")
        objects.extend(_part_object(obj, k, part) for k, part in enumerate(parts))
    return dataclasses.replace(scene, objects=tuple(objects))


def _part_object(obj, k, part):
    changes = {"mesh": dataclasses.replace(obj.mesh, part=k)}
    look = part.look
    if look is not None:
        changes.update(material=look.material, back_material=None)
        if look.double_sided is not None:
            changes.update(two_side=look.double_sided, cull="none" if look.double_sided else "back")
        if look.alpha_mode == "MASK":
            changes["alpha_cutoff"] = look.alpha_cutoff
    return dataclasses.replace(obj, **changes)


@dataclass(eq=False)
class Texture:
    """One image as the samplers see it, with its mipmaps made on first use."""

    pixels: np.ndarray           # (H, W, 4) float32, bottom row first
    label: str                   # for --explain: the file's name
    _levels: list = field(default=None, repr=False)
    _min_alpha: float = field(default=None, repr=False)

    @property
    def width(self) -> int:
        return int(self.pixels.shape[1])

    @property
    def height(self) -> int:
        return int(self.pixels.shape[0])

    @property
    def min_alpha(self) -> float:
        if self._min_alpha is None:
            self._min_alpha = float(self.pixels[..., 3].min())
        return self._min_alpha

    def levels(self) -> list[np.ndarray]:
        if self._levels is None:
            self._levels = mipmaps(self.pixels)
        return self._levels


_TEXTURES: dict = {}   # (id of the pixels, label) -> Texture: mipmaps made once per image


def _texture(pixels: np.ndarray, label: str) -> Texture:
    key = (id(pixels), label)
    found = _TEXTURES.get(key)
    if found is None or found.pixels is not pixels:
        found = _TEXTURES[key] = Texture(pixels, label)
        if len(_TEXTURES) > 32:
            _TEXTURES.pop(next(iter(_TEXTURES)))
    return found


def object_texture(obj, index: int, scene) -> Texture | None:
    """The object's texture: its `texture` key, else the image its file's material names (an OBJ's
    map_Kd, a glTF's base color texture)."""
    if obj.texture:
        try:
            pixels = read_image(obj.texture)
        except (OSError, ValueError) as error:   # changed on disk since the scene was loaded
            raise SceneError(scene.source, f"object.{index}", "texture", f"cannot read {obj.texture}: {error}") from None
        return _texture(pixels, Path(obj.texture).name)
    if obj.mesh.path is None:
        return None
    mesh = object_mesh(obj, index, scene)
    if mesh.image is None:
        return None
    part = f" part {obj.mesh.part}" if obj.mesh.part is not None else ""
    return _texture(mesh.image, f"{obj.mesh.path.name}{part}'s own texture")


def mipmaps(pixels: np.ndarray) -> list[np.ndarray]:
    """The image and its mipmap chain down to 1 x 1, each level the 2 x 2 box filter of the one before."""
    levels = [np.ascontiguousarray(pixels, dtype=np.float32)]
    while levels[-1].shape[0] > 1 or levels[-1].shape[1] > 1:
        levels.append(_halve(levels[-1]))
    return levels


def _halve(level: np.ndarray) -> np.ndarray:
    h, w = level.shape[:2]
    fy, fx = (2 if h > 1 else 1), (2 if w > 1 else 1)
    h2, w2 = h // fy, w // fx
    blocks = level[:h2 * fy, :w2 * fx].astype(np.float64).reshape(h2, fy, w2, fx, 4)
    return np.ascontiguousarray(blocks.mean(axis=(1, 3)), dtype=np.float32)
