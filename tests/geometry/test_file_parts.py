"""A mesh file of several parts is drawn part by part, each with what its file says of it.

The files are made with trimesh's own exporters. The pictures are looked
at through an orthographic camera 16 pixels to the unit, so that a point
of a part is a known pixel, and the colors expected are worked out here
from the file's numbers with the mapping of docs/scene-notes.md
("Materials from a mesh file"), not taken from the renderer.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import trimesh
from PIL import Image
from trimesh.visual.material import PBRMaterial

import scanshade
from scanshade.errors import SceneError

QUAD = np.array([[-0.5, -0.5, 0.0], [0.5, -0.5, 0.0], [0.5, 0.5, 0.0], [-0.5, 0.5, 0.0]])
QUAD_FACES = np.array([[0, 1, 2], [0, 2, 3]])
QUAD_UV = QUAD[:, :2] + 0.5

# An orthographic camera on +z over [-2, 2] x [-2, 2]; a light from the eye; no ambient light.
SCENE = """
[render]
width = 64
height = 64
shading = "{shading}"
background = [0.2, 0.4, 0.6]
[camera]
projection = "ortho"
ortho = [-2.0, 2.0, -2.0, 2.0]
eye = [0.0, 0.0, 5.0]
[light_model]
ambient = [{ambient}, {ambient}, {ambient}]
[[light]]
space = "eye"
position = [0.0, 0.0, 1.0, 0.0]
[[object]]
mesh = "{mesh}"
file_materials = {file_materials}
vertex_colors = true
{extra}
"""


def _render(folder, mesh, shading="unlit", ambient=0.0, file_materials="true", extra=""):
    path = folder / f"{mesh}.toml"
    path.write_text(SCENE.format(mesh=mesh, shading=shading, ambient=ambient, file_materials=file_materials,
                                 extra=extra))
    return scanshade.render(scanshade.load_scene(path))


def _at(frame, x, y):
    """The pixel over world point (x, y)."""
    return frame[int((2.0 - y) / 4.0 * 64), int((x + 2.0) / 4.0 * 64)]


def _display(linear):
    """sRGB's encoding, written out here from its definition."""
    c = np.asarray(linear, dtype=np.float64)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055)


def _quad(material=None, uv=False):
    visual = trimesh.visual.TextureVisuals(uv=QUAD_UV if uv else None, material=material)
    return trimesh.Trimesh(QUAD, QUAD_FACES, visual=visual, process=False)


def _texture(left, right):
    """An 8 x 1 RGBA image: four texels of `left`, four of `right` (bytes)."""
    return Image.fromarray(np.array([[left] * 4 + [right] * 4], dtype=np.uint8), "RGBA")


def _place(scene, mesh, name, geometry, x, y, z=0.0, turn=False):
    matrix = trimesh.transformations.translation_matrix([x, y, z])
    if turn:   # its back to the camera
        matrix = matrix @ trimesh.transformations.rotation_matrix(np.pi, [0, 1, 0])
    scene.add_geometry(mesh, node_name=name, geom_name=geometry, transform=matrix)


# --- glTF -------------------------------------------------------------------------------------

def _instanced_gltf(path):
    """A textured quad, and one untextured geometry instanced by two nodes."""
    scene = trimesh.Scene()
    textured = _quad(PBRMaterial(baseColorTexture=_texture([255, 0, 0, 60], [0, 0, 255, 60]),
                                 baseColorFactor=[255, 255, 255, 255], metallicFactor=0.0), uv=True)
    plain = _quad(PBRMaterial(baseColorFactor=[128, 64, 255, 255], metallicFactor=0.0, roughnessFactor=1.0))
    _place(scene, textured, "textured", "textured", -1.0, 0.0)
    _place(scene, plain, "up", "plain", 1.0, 1.0)
    _place(scene, plain, "down", "plain", 1.0, -1.0)
    scene.export(path)


@pytest.mark.parametrize("suffix", [".glb", ".gltf"])
def test_a_gltf_draws_each_node_with_its_material_and_texture(tmp_path, suffix):
    _instanced_gltf(tmp_path / f"parts{suffix}")
    frame = _render(tmp_path, f"parts{suffix}")
    # OPAQUE: the texture's alpha (60) is not used; the base color factor is white
    np.testing.assert_allclose(_at(frame, -1.25, 0.0), [1.0, 0.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(_at(frame, -0.75, 0.0), [0.0, 0.0, 1.0], atol=1e-6)
    plain = _display(np.array([128, 64, 255]) / 255.0)
    for y in (1.0, -1.0):   # both instances, at their own places
        np.testing.assert_allclose(_at(frame, 1.0, y), plain, atol=1e-6)
    np.testing.assert_allclose(_at(frame, 1.0, 0.0), [0.2, 0.4, 0.6], atol=1e-6)   # between them


def test_a_gltf_material_is_lit_as_the_mapping_says(tmp_path):
    scene = trimesh.Scene()
    metal = PBRMaterial(baseColorFactor=[200, 100, 50, 255], metallicFactor=0.6, roughnessFactor=0.7,
                        emissiveFactor=[0.1, 0.05, 0.0])
    _place(scene, _quad(metal), "metal", "metal", 0.0, 0.0)
    scene.export(tmp_path / "metal.glb")
    frame = _render(tmp_path, "metal.glb", shading="phong")
    base = _display(np.array([200, 100, 50]) / 255.0)
    diffuse = base * (1.0 - 0.5 * 0.6)
    specular = 0.04 * (1.0 - 0.6) + base * 0.6
    emission = _display([0.1, 0.05, 0.0])
    # light and viewer both along the normal: n.l = n.h = 1, whatever the shininess
    np.testing.assert_allclose(_at(frame, 0.0, 0.0), np.clip(emission + diffuse + specular, 0, 1), atol=2e-6)


def test_roughness_becomes_the_blinn_phong_exponent_of_the_same_width():
    from scanshade.geometry.file_materials import part_look

    def shininess(roughness):
        return part_look(_quad(PBRMaterial(roughnessFactor=roughness)).visual, "q").material.shininess

    assert shininess(0.5) == pytest.approx(30.0)   # 2 / 0.5^4 - 2
    assert shininess(1.0) == 0.0
    assert shininess(0.1) == 128.0                 # capped at OpenGL's largest


def test_mask_is_an_alpha_test_and_blend_blends(tmp_path):
    scene = trimesh.Scene()
    texture = _texture([255, 255, 255, 51], [0, 255, 0, 230])   # alpha 0.2 | 0.9
    masked = _quad(PBRMaterial(baseColorTexture=texture, metallicFactor=0.0, alphaMode="MASK", alphaCutoff=0.5),
                   uv=True)
    blended = _quad(PBRMaterial(baseColorTexture=texture, metallicFactor=0.0, alphaMode="BLEND"), uv=True)
    behind = _quad(PBRMaterial(baseColorFactor=[255, 0, 0, 255], metallicFactor=0.0))
    _place(scene, masked, "masked", "masked", -1.0, 0.0)
    _place(scene, behind, "behind", "behind", -1.0, 0.0, z=-1.0)
    _place(scene, blended, "blended", "blended", 1.0, 0.0)
    scene.export(tmp_path / "alpha.glb")
    frame = _render(tmp_path, "alpha.glb")
    np.testing.assert_allclose(_at(frame, -1.25, 0.0), [1.0, 0.0, 0.0], atol=1e-6)   # failed: the quad behind
    np.testing.assert_allclose(_at(frame, -0.75, 0.0), [0.0, 1.0, 0.0], atol=1e-6)   # passed: opaque
    background = np.array([0.2, 0.4, 0.6])
    a_left, a_right = 51 / 255, 230 / 255
    np.testing.assert_allclose(_at(frame, 0.75, 0.0), a_left + (1 - a_left) * background, atol=1e-5)
    np.testing.assert_allclose(_at(frame, 1.25, 0.0), a_right * np.array([0, 1, 0]) + (1 - a_right) * background,
                               atol=1e-5)


def test_a_single_sided_part_is_culled_from_behind_a_double_sided_one_is_not(tmp_path):
    scene = trimesh.Scene()
    for name, x, sides in (("one", -1.0, False), ("two", 1.0, True)):
        quad = _quad(PBRMaterial(baseColorFactor=[255, 255, 0, 255], metallicFactor=0.0, doubleSided=sides))
        _place(scene, quad, name, name, x, 0.0, turn=True)
    scene.export(tmp_path / "sides.glb")
    frame = _render(tmp_path, "sides.glb", shading="phong")
    np.testing.assert_allclose(_at(frame, -1.0, 0.0), [0.2, 0.4, 0.6], atol=1e-6)
    # two-sided lighting: the back face is lit with its normal turned to the light
    np.testing.assert_allclose(_at(frame, 1.0, 0.0), [1.0, 1.0, 0.04 * 1.0], atol=1e-6)


def test_without_file_materials_the_scenes_material_covers_every_part(tmp_path):
    _instanced_gltf(tmp_path / "parts.glb")
    with pytest.warns(UserWarning, match="different textures, or some none"):
        frame = _render(tmp_path, "parts.glb", file_materials="false",
                        extra='material = { diffuse = [0.3, 0.6, 0.9] }')
    for x, y in ((-1.25, 0.0), (-0.75, 0.0), (1.0, 1.0), (1.0, -1.0)):
        np.testing.assert_allclose(_at(frame, x, y), [0.3, 0.6, 0.9], atol=1e-6)


def test_a_scene_texture_on_a_file_with_a_part_without_coordinates_is_refused(tmp_path):
    _instanced_gltf(tmp_path / "parts.glb")
    Image.new("RGB", (2, 2), (9, 9, 9)).save(tmp_path / "wood.png")
    with pytest.raises(SceneError, match=r"\[object.0\] texture: part '(up|down)' of parts.glb has no texture coordinates"):
        _render(tmp_path, "parts.glb", extra='texture = "wood.png"')


# --- OBJ and PLY ------------------------------------------------------------------------------

OBJ = """mtllib two.mtl
v -1.5 -0.5 0
v -0.5 -0.5 0
v -0.5 0.5 0
v -1.5 0.5 0
v 0.5 -0.5 0
v 1.5 -0.5 0
v 1.5 0.5 0
v 0.5 0.5 0
usemtl red
f 1 2 3
f 1 3 4
usemtl blue
f 5 6 7
f 5 7 8
"""
MTL = "newmtl red\nKd 1 0 0\nnewmtl blue\nKd 0 0 1\nKs 0.5 0.5 0.5\nNs 200\n"


def test_an_obj_with_two_usemtl_materials_draws_each_with_its_kd(tmp_path):
    (tmp_path / "two.obj").write_text(OBJ)
    (tmp_path / "two.mtl").write_text(MTL)
    frame = _render(tmp_path, "two.obj", shading="phong", ambient=0.2)
    # no Ka: OpenGL's 0.2, lit by the global ambient 0.2; Kd at n.l = 1; blue's Ks at n.h = 1
    np.testing.assert_allclose(_at(frame, -1.0, 0.0), [1.0, 0.04, 0.04], atol=1e-6)
    np.testing.assert_allclose(_at(frame, 1.0, 0.0), [0.54, 0.54, 1.0], atol=1e-6)
    np.testing.assert_allclose(_at(frame, 0.0, 0.0), [0.2, 0.4, 0.6], atol=1e-6)


def test_a_plys_face_colors_color_its_faces(tmp_path):
    mesh = trimesh.Trimesh(QUAD * 2.0, QUAD_FACES, process=False,
                           face_colors=np.array([[255, 0, 0, 255], [0, 0, 255, 255]], dtype=np.uint8))
    (tmp_path / "faces.ply").write_bytes(trimesh.exchange.ply.export_ply(mesh, encoding="ascii"))
    frame = _render(tmp_path, "faces.ply")
    np.testing.assert_allclose(_at(frame, 0.5, -0.5), [1.0, 0.0, 0.0], atol=1e-6)   # below the diagonal: face 0
    np.testing.assert_allclose(_at(frame, -0.5, 0.5), [0.0, 0.0, 1.0], atol=1e-6)


def test_a_ply_with_vertex_colors_is_drawn_in_them_by_the_direct_mode(tmp_path):
    sphere = trimesh.creation.icosphere(subdivisions=2)
    sphere.visual.vertex_colors = np.tile([200, 100, 50, 255], (len(sphere.vertices), 1)).astype(np.uint8)
    (tmp_path / "ball.ply").write_bytes(trimesh.exchange.ply.export_ply(sphere))
    done = subprocess.run([sys.executable, "-m", "scanshade", "render", "ball.ply", "-o", "ball.npy",
                           "--shading", "unlit", "--size", "40x30"], cwd=tmp_path, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    frame = np.load(tmp_path / "ball.npy")
    np.testing.assert_allclose(frame[15, 20], np.array([200, 100, 50]) / 255.0, atol=1e-6)


# --- the Python API ---------------------------------------------------------------------------

def test_a_trimesh_scene_in_memory_draws_as_its_file_does(tmp_path):
    _instanced_gltf(tmp_path / "parts.glb")
    from_file = scanshade.render(scanshade.studio(tmp_path / "parts.glb", size=(48, 36)))
    in_memory = scanshade.render(scanshade.studio(trimesh.load(tmp_path / "parts.glb"), size=(48, 36)))
    assert from_file.max() > 0.3
    np.testing.assert_array_equal(in_memory, from_file)


def test_a_picture_shows_in_a_notebook_as_the_png_the_writer_makes(tmp_path):
    import imageio.v3 as iio

    picture = scanshade.picture(trimesh.creation.icosphere(subdivisions=2), size=(40, 30))
    png = picture._repr_png_()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    picture.save(tmp_path / "ball.png")
    assert (tmp_path / "ball.png").read_bytes() == png
    expected = np.floor(np.clip(np.asarray(picture), 0, 1) * 255 + 0.5).astype(np.uint8)
    np.testing.assert_array_equal(iio.imread(png), expected)
    assert repr(picture) == "<scanshade.Picture 40x30>"


def test_a_trimesh_object_with_nothing_to_draw_is_named(tmp_path):
    with pytest.raises(ValueError, match="Trimesh: has no faces"):
        scanshade.studio(trimesh.Trimesh(np.zeros((3, 3)), np.zeros((0, 3), dtype=np.int64)))


def test_the_gltf_sample_has_a_part_of_each_kind():
    from pathlib import Path

    from scanshade.shading.plan import explain

    sample = Path(__file__).resolve().parents[2] / "scenes" / "models" / "sample.glb"
    text = explain(scanshade.studio(sample, size=(64, 48)))
    parts = [line for line in text.splitlines() if line.startswith("object ")]
    assert len(parts) == 6
    assert sum("alpha test (drawn where alpha >= 0.5" in p for p in parts) == 1
    assert sum("blended (opacity 0.34902)" in p for p in parts) == 1
    assert sum("texture" in p for p in parts) == 2
    assert sum("two-sided" in p for p in parts) == 1   # the leaf; the others cull their back faces
    assert scanshade.render(scanshade.studio(sample, size=(64, 48))).max() > 0.5


@pytest.mark.parametrize("samples", [1, 4])
def test_a_part_with_vertex_colors_beside_one_without_is_lit_by_each_ones_own(tmp_path, samples):
    scene = trimesh.Scene()
    colored = trimesh.Trimesh(QUAD, QUAD_FACES, process=False,
                              vertex_colors=np.tile([51, 204, 77, 255], (4, 1)).astype(np.uint8))
    plain = _quad(PBRMaterial(baseColorFactor=[128, 64, 255, 255], metallicFactor=0.0, roughnessFactor=1.0))
    _place(scene, colored, "colored", "colored", -1.0, 0.0)
    _place(scene, plain, "plain", "plain", 1.0, 0.0)
    scene.export(tmp_path / "mixed.glb")
    _render(tmp_path, "mixed.glb", shading="phong")   # writes mixed.glb.toml
    frame = scanshade.render(scanshade.load_scene(tmp_path / "mixed.glb.toml"), samples=samples)
    # COLOR_0 is linear: shown as its display value, the whole diffuse color (n.l = 1, no ambient)
    np.testing.assert_allclose(_at(frame, -1.0, 0.0), _display(np.array([51, 204, 77]) / 255.0), atol=2e-6)
    # the other part's own material: its base color, and the dielectric's 0.04 highlight at n.h = 1
    np.testing.assert_allclose(_at(frame, 1.0, 0.0), np.clip(_display(np.array([128, 64, 255]) / 255.0) + 0.04, 0, 1),
                               atol=2e-6)
