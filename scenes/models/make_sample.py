"""Write sample.glb: a glTF of six parts, one of each kind of material docs/scene-notes.md maps.

    python scenes/models/make_sample.py
    scanshade render scenes/models/sample.glb -o sample.png

With trimesh's exporter, from the built-in primitives: a wooden board
(the desk lamp's wood texture as its base color, single-sided, so seen
from below it is culled), a gold sphere (metallic), a red plastic torus
(rough dielectric), a glowing cube (emissive), a leaf cut out of a quad by
an alpha mask (MASK, double-sided) and a glass sphere (BLEND). Factors
are glTF's linear values, as a glTF exporter writes them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh
from PIL import Image
from trimesh.transformations import rotation_matrix, translation_matrix
from trimesh.visual.material import PBRMaterial

from scanshade.geometry.primitives import make_primitive

HERE = Path(__file__).resolve().parent


def _mesh(primitive, **params):
    mesh = make_primitive(primitive, **params)
    return trimesh.Trimesh(mesh.positions, mesh.faces, vertex_normals=mesh.normals, process=False), mesh


def _material(color, metallic=0.0, roughness=0.5, **keys):
    return PBRMaterial(baseColorFactor=[int(round(255 * c)) for c in color], metallicFactor=metallic,
                       roughnessFactor=roughness, **keys)


def _leaf_texture(size=64):
    """A leaf's silhouette as alpha (an ellipse with a notch), green veins as color."""
    v, u = np.mgrid[0:size, 0:size] / (size - 1) * 2 - 1
    inside = (u / 0.55) ** 2 + (v / 0.95) ** 2 <= 1.0
    vein = (np.abs(u) < 0.04) | ((np.abs(np.abs(u) - (v + 1) * 0.25) < 0.03) & inside)
    rgba = np.zeros((size, size, 4), np.uint8)
    rgba[..., :3] = np.where(vein[..., None], [120, 190, 60], [40, 130, 30])
    rgba[..., 3] = np.where(inside, 255, 0)
    return Image.fromarray(rgba, "RGBA")


def build() -> trimesh.Scene:
    scene = trimesh.Scene()
    board, plane = _mesh("plane", size=4.0)
    board.visual = trimesh.visual.TextureVisuals(
        uv=plane.uvs, material=_material((1, 1, 1), roughness=0.8,
                                         baseColorTexture=Image.open(HERE.parent / "textures" / "wood.png")))
    scene.add_geometry(board, node_name="board")   # the plane lies in x, z, facing +y
    parts = [
        ("gold", _mesh("sphere", radius=0.45, slices=48, stacks=24)[0],
         _material((1.0, 0.766, 0.336), metallic=1.0, roughness=0.3), [-1.2, 0.45, 0.6]),
        ("plastic", _mesh("torus", inner=0.12, outer=0.4, sides=24, rings=48)[0],
         _material((0.8, 0.05, 0.05), roughness=0.4), [0.0, 0.12, 1.1]),
        ("glow", _mesh("cube", size=0.5)[0],
         _material((0.1, 0.1, 0.1), roughness=0.9, emissiveFactor=[1.0, 0.45, 0.1]), [1.2, 0.25, 0.6]),
        ("glass", _mesh("sphere", radius=0.4, slices=48, stacks=24)[0],
         _material((0.6, 0.8, 1.0, 0.35), roughness=0.1, alphaMode="BLEND"), [0.4, 0.4, -0.6]),
    ]
    for name, mesh, material, place in parts:
        mesh.visual = trimesh.visual.TextureVisuals(material=material)
        scene.add_geometry(mesh, node_name=name, transform=translation_matrix(place))
    leaf, quad = _mesh("plane", size=1.2)
    leaf.visual = trimesh.visual.TextureVisuals(
        uv=quad.uvs, material=_material((1, 1, 1), roughness=0.7, baseColorTexture=_leaf_texture(),
                                        alphaMode="MASK", alphaCutoff=0.5, doubleSided=True))
    scene.add_geometry(leaf, node_name="leaf",
                       transform=translation_matrix([-0.6, 0.65, -0.7]) @ rotation_matrix(0.3, [0, 1, 0])
                       @ rotation_matrix(np.pi / 2, [1, 0, 0]))   # stood up, facing +z
    return scene


if __name__ == "__main__":
    build().export(HERE / "sample.glb")
