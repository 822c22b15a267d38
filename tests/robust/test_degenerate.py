"""Hard case 5: degenerate data in mesh files is rendered sensibly or refused by name.

Zero-area faces, duplicated and unreferenced vertices, zero-length, NaN,
infinite and unnormalized normals, normals that cancel when interpolated,
non-manifold meshes, huge and tiny coordinates: each renders with every
pixel finite and in 0..1, in every filled mode. Unnormalized normals give
the picture of the normalized ones (GL_NORMALIZE). What cannot be drawn
(NaN positions, indices out of range, no faces) is a SceneError naming the
object's mesh key, and exit status 2 from the command line.
"""

from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from robusthelp import assert_finite_in_range, call_lighting, general_features, render
from robusthelp import one_thread  # noqa: F401  (autouse: the module's kernels on one thread)
from scanshade.cli import main
from scanshade.errors import SceneError
from scanshade.scene.load import load_scene

FILLED = ("unlit", "flat", "gouraud", "phong")

SQUARE = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"

MESHES = {
    "zero-area faces": SQUARE + "v 2 2 0\nv 0.5 0.5 0\n"
                       "f 1 2 3\nf 1 3 4\nf 1 2 2\nf 1 3 5\nf 6 6 6\nf 1 6 3\n",
    "duplicated and unreferenced vertices": SQUARE + SQUARE + "v 9 9 9\nv nan 0 0\n" "f 1 2 3\nf 5 7 8\n",
    "bad normals": SQUARE + "vn 0 0 0\nvn nan nan nan\nvn 0 0 7\nvn inf 0 0\n"
                   "f 1//1 2//2 3//3\nf 1//1 3//3 4//4\n",
    "tiny and huge normals": SQUARE + "vn 0 0 1e-300\nvn 0 0 1e300\nvn 1e-20 1e-20 1e-20\nvn 1e200 1e200 1e200\n"
                             "f 1//1 2//2 3//3\nf 1//1 3//3 4//4\n",
    "cancelling normals": SQUARE + "vn 0 0 1\nvn 0 0 -1\nvn 1 0 0\nvn -1 0 0\n"
                          "f 1//1 2//2 3//3\nf 1//1 3//3 4//4\nf 2//1 4//2 1//4\n",
    "three faces on one edge": "v 0 0 0\nv 1 1 0\nv 1 0 0\nv 0 1 0\nv 0.5 0.5 1\n"
                               "f 1 3 2\nf 1 2 4\nf 1 2 5\n",
    "bowtie vertex": "v 0.5 0.5 0\nv 0 0 0\nv 1 0 0\nv 1 1 0.3\nv 0 1 -0.3\nf 1 2 3\nf 1 4 5\n",
    "inconsistent winding": SQUARE + "f 1 2 3\nf 1 4 3\n",
    "huge coordinates": "v 0 0 0\nv 1e200 0 0\nv 0 1e200 0\nv 0.2 0.2 0\nv 0.9 0.2 0\nv 0.2 0.9 0\n"
                        "f 1 2 3\nf 4 5 6\n",
    "tiny coordinates": "v 0.5 0.5 0\nv 0.5000000000000001 0.5 0\nv 0.5 0.5000000000000001 0\n"
                        "v 0.5 0.5 1e-300\nv 0.2 0.2 0\nv 0.9 0.2 0\nv 0.2 0.9 0\nf 1 2 3\nf 1 2 4\nf 5 6 7\n",
}

REFUSED = {
    "nan position": ("v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n", "NaN or infinite"),
    "infinite position": ("v 0 0 0\nv 1 0 0\nv 0 inf 0\nf 1 2 3\n", "NaN or infinite"),
    "index out of range": ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99\n", "mesh"),
    "no faces": ("v 0 0 0\nv 1 0 0\nv 0 1 0\n", "no faces"),
}


def scene_text(mesh, mode, smooth=True, two_side=False):
    return f"""
[render]
width = 32
height = 32
shading = "{mode}"
[camera]
eye = [0.5, 0.5, 3.0]
target = [0.5, 0.5, 0.0]
fov_y = 40.0
[light_model]
two_side = {str(two_side).lower()}
[[light]]
position = [0.5, 0.5, 0.0, 1.0]
attenuation = [0.0, 1.0, 1.0]
specular = [1.0, 1.0, 1.0]
[[light]]
position = [0.5, 0.5, 2.0, 1.0]
diffuse = [0.5, 0.5, 0.5]
spot_cutoff = 30.0
spot_exponent = 128.0
spot_direction = [0.0, 0.0, -1.0]
[[object]]
mesh = "{mesh}"
smooth = {str(smooth).lower()}
material = {{ specular = [1.0, 1.0, 1.0], shininess = 128.0 }}
"""


def write_scene(tmp_path, name, mesh_text, mode, **kw):
    mesh = tmp_path / f"{name.replace(' ', '_')}.obj"
    mesh.write_text(mesh_text)
    scene = tmp_path / f"{mesh.stem}_{mode}.toml"
    scene.write_text(scene_text(mesh.name, mode, **kw))
    return scene


@pytest.mark.filterwarnings("ignore:overflow encountered", "ignore:invalid value encountered")  # 1e200 on purpose
@pytest.mark.parametrize("name", sorted(MESHES))
def test_degenerate_meshes_render_without_a_nan_pixel(tmp_path, name):
    for mode in FILLED:
        for smooth, two_side in ((True, False), (False, True)):
            path = write_scene(tmp_path, name, MESHES[name], mode, smooth=smooth, two_side=two_side)
            img = render(load_scene(path))
            assert_finite_in_range(img, 0.0, 1.0)
    assert img.any(), "nothing of the mesh was drawn"


def test_unnormalized_normals_give_the_normalized_picture(tmp_path):
    normals = np.array([[0.1, 0.2, 1.0], [-0.3, 0.1, 1.0], [0.2, -0.2, 1.0], [0.0, 0.3, 1.0]])
    unit = normals / np.linalg.norm(normals, axis=1, keepdims=True)

    def obj(ns):
        return SQUARE + "".join(f"vn {x!r} {y!r} {z!r}\n" for x, y, z in ns.tolist()) + \
            "f 1//1 2//2 3//3\nf 1//1 3//3 4//4\n"

    for mode in ("gouraud", "phong", "flat"):
        ref = render(load_scene(write_scene(tmp_path, "unit", obj(unit), mode)))
        for k, scale in enumerate((1e-12, 7.0, 1e12)):
            img = render(load_scene(write_scene(tmp_path, f"scaled{k}", obj(unit * scale), mode)))
            np.testing.assert_allclose(img, ref, atol=1e-6)
        assert ref.any()


def test_normals_that_cancel_fall_back_to_the_face_normal():
    # Phong: interpolated normals of exactly zero length (and denormal ones) at some pixels.
    from scanshade.scene.model import Light, Material
    from scanshade.shading.lighting import pack_lights, pack_material
    from scanshade.shading.pixels import row_planes, shade_pixels

    lights = pack_lights([Light(position=(0.0, 0.0, 1.0, 0.0), space="eye")], np.eye(4), specular="blinn")
    mat = pack_material(Material(specular=(1.0, 1.0, 1.0), shininess=128.0))[None, :]
    attr = np.zeros((1, 4, 6), np.float32)
    attr[0, 1, :3] = [1e-45, 0.0, 0.0]            # the smallest float32: renormalizes to +x
    attr[0, 2, :3] = [np.float32(1e-30)] * 3
    attr[0, 3, :3] = [0.0, 0.0, 1.0]
    attr[0, :, 3:] = [0.0, 0.0, -3.0]
    face_normal = np.array([[0.0, 0.0, 1.0]])
    out = np.full((1, 4, 3), np.nan, np.float32)
    call_lighting(shade_pixels, row_planes(attr), np.zeros((1, 4), np.int32), np.zeros(1, np.int64),
                  np.zeros(1, bool), face_normal, mat, lights, np.array([0.2, 0.2, 0.2]), general_features(),
                  np.zeros(3, np.float32), out, np.zeros(1, np.int64))   # the lanes' task counter
    assert_finite_in_range(out, 0.0, 1.0)
    np.testing.assert_allclose(out[0, 0], out[0, 3])      # the zero normal took the face's (0, 0, 1)
    # 1e-45 renormalizes to +x, at right angles to the light: the ambient part alone, 0.2 * 0.2
    np.testing.assert_allclose(out[0, 1], [0.04] * 3, atol=1e-7)
    # (1e-30, 1e-30, 1e-30) to (1, 1, 1) / sqrt(3): diffuse 0.8 / sqrt(3) besides (n.h)^128 = 3e-31
    np.testing.assert_allclose(out[0, 2], [0.04 + 0.8 / np.sqrt(3.0)] * 3, atol=1e-7)


@pytest.mark.parametrize("name", sorted(REFUSED))
def test_meshes_that_cannot_be_drawn_are_refused_by_name(tmp_path, name):
    text, words = REFUSED[name]
    path = write_scene(tmp_path, name, text, "gouraud")
    with pytest.raises(SceneError) as caught:
        render(load_scene(path))
    assert caught.value.key == "mesh" and caught.value.table == "object.0"
    assert words in str(caught.value)
    result = CliRunner().invoke(main, ["render", str(path), "-o", str(tmp_path / "out.png")])
    assert result.exit_code == 2
    assert "[object.0] mesh" in result.stderr and words in result.stderr
    assert not (tmp_path / "out.png").exists()


@pytest.mark.parametrize("fmt", ["stl", "ply"])
def test_degenerate_stl_and_ply_files_render(tmp_path, fmt):
    if fmt == "stl":
        text = ("solid x\n"
                "facet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 2 0 0\nendloop\nendfacet\n"
                "facet normal nan nan nan\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 1 1 0\nendloop\nendfacet\n"
                "facet normal 0 0 5\nouter loop\nvertex 0 0 0\nvertex 1 1 0\nvertex 0 1 0\nendloop\nendfacet\n"
                "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0 0 0\nvertex 0 0 0\nendloop\nendfacet\n"
                "endsolid x\n")
    else:
        text = ("ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\n"
                "property float nx\nproperty float ny\nproperty float nz\nelement face 3\n"
                "property list uchar int vertex_indices\nend_header\n"
                "0 0 0 nan nan nan\n1 0 0 0 0 0\n1 1 0 0 0 5\n0 1 0 inf 0 0\n0.5 0.5 0 0 0 -1\n"
                "3 0 1 2\n3 0 2 3\n3 0 0 4\n")
    mesh = tmp_path / f"mesh.{fmt}"
    mesh.write_text(text)
    for mode in FILLED:
        scene = tmp_path / f"{fmt}_{mode}.toml"
        scene.write_text(scene_text(mesh.name, mode))
        img = render(load_scene(scene))
        assert_finite_in_range(img, 0.0, 1.0)
        assert img.any()
