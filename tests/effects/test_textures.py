"""Textures: perspective-correct lines, the contract's sampling rules, mipmaps, GL_MODULATE.

The straight-line test compares the rendered texel boundaries with the
plane's projection computed here (gluLookAt and gluPerspective written out
again), and shows that screen-linear (affine) interpolation of the same
two triangles, also computed here in closed form, bends them at the
triangles' shared edge by several pixels.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

import scanshade
from scanshade import assets
from scanshade.effects import textures
from scanshade.errors import SceneError
from scanshade.geometry.primitives import make_primitive
from scanshade.scene.load import scene_from_dict

SIZE = 128
CELLS = 8


def _write_png(path: Path, rgb) -> Path:
    iio.imwrite(path, np.asarray(rgb, np.uint8))
    return path


def _cells_texture(tmp_path: Path) -> Path:
    """8 x 8 texels: red = the parity of the texel's column, green of its row (from the bottom), blue = their xor."""
    j, i = np.indices((CELLS, CELLS))
    row_from_bottom = CELLS - 1 - j
    rgb = np.stack([i % 2, row_from_bottom % 2, (i + row_from_bottom) % 2], axis=-1) * 255
    return _write_png(tmp_path / "cells.png", rgb)


CAMERA = {"eye": [0.25, 0.45, 1.7], "target": [0.0, 0.0, -0.4], "up": [0.0, 1.0, 0.0], "fov_y": 60.0,
          "near": 0.1, "far": 10.0}
PLANE = {"primitive": "plane", "size": 2.0, "divisions": 1}   # two triangles: the worst case for affine


def _plane_scene(tmp_path, texture, *, mode="unlit", filter="bilinear", camera=CAMERA, size=(SIZE, SIZE), **obj):
    data = {
        "render": {"width": size[0], "height": size[1], "shading": mode},
        "camera": camera,
        "object": [{"mesh": PLANE, "texture": str(texture), "texture_filter": filter,
                    "material": {"ambient": [1.0, 1.0, 1.0], "diffuse": [1.0, 1.0, 1.0]}, **obj}],
    }
    return scene_from_dict(data, str(tmp_path / "scene.toml"), tmp_path)


# --- the camera, written out again --------------------------------------------------------------

def _camera_matrix(camera, width, height):
    eye, target, up = (np.asarray(camera[k], float) for k in ("eye", "target", "up"))
    f = (target - eye) / np.linalg.norm(target - eye)
    s = np.cross(f, up)
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = s, u, -f
    view[:3, 3] = -view[:3, :3] @ eye
    c = 1 / math.tan(math.radians(camera["fov_y"]) / 2)
    n, fa = camera["near"], camera["far"]
    proj = np.array([[c * height / width, 0, 0, 0], [0, c, 0, 0],
                     [0, 0, (fa + n) / (n - fa), 2 * fa * n / (n - fa)], [0, 0, -1, 0]])
    return proj @ view


def _project(points, camera, size):
    """Window (x, y) in pixels, y up, and w, of world points."""
    clip = np.hstack([points, np.ones((len(points), 1))]) @ _camera_matrix(camera, *size).T
    xy = (clip[:, :2] / clip[:, 3:] + 1) * np.array(size) / 2
    return xy, clip[:, 3]


def _covered(scene):
    """Where the (white, untextured) object is: no texel can be mistaken for the background."""
    untextured = dataclasses.replace(scene, objects=tuple(dataclasses.replace(o, texture="") for o in scene.objects))
    return scanshade.render(untextured).sum(axis=-1) > 0


# --- boundaries in the image -------------------------------------------------------------------

def _crossings(channel, covered, axis):
    """Sub-pixel points (x, y), window coordinates, where channel crosses 0.5 between neighbours along axis.

    axis 1: between horizontal neighbours (boundaries of u, near vertical);
    axis 0: between vertical neighbours (boundaries of v). Only where both
    neighbours and their neighbours lie on the plane.
    """
    image = channel[::-1]            # window rows: y up
    inside = covered[::-1]
    if axis == 0:
        image, inside = image.T, inside.T
    a, b = image[:, :-1], image[:, 1:]
    safe = inside[:, :-1] & inside[:, 1:]
    safe[:, 1:] &= inside[:, :-2]
    safe[:, :-1] &= inside[:, 2:]
    hit = safe & ((a - 0.5) * (b - 0.5) < 0)
    rows, cols = np.nonzero(hit)
    t = (0.5 - a[rows, cols]) / (b[rows, cols] - a[rows, cols])
    along = cols + 0.5 + t          # between the two pixel centers
    across = rows + 0.5
    return np.column_stack([along, across]) if axis == 1 else np.column_stack([across, along])


def _line_residual(points, axis):
    """Largest distance (px, along the crossing axis) from a least-squares line through the points."""
    along, across = (points[:, 0], points[:, 1]) if axis == 1 else (points[:, 1], points[:, 0])
    coef = np.polyfit(across, along, 1)
    return float(np.abs(np.polyval(coef, across) - along).max())


def _boundary_points(points, k, axis, camera, size):
    """The crossings that belong to boundary u = k/8 (axis 1) or v = k/8 (axis 0): nearest its projection."""
    line = _boundary_world(k, axis)
    xy, _ = _project(line, camera, size)
    lines = []
    for kk in range(1, CELLS):
        lxy, _ = _project(_boundary_world(kk, axis), camera, size)
        lines.append(lxy)
    distance = np.stack([_distance_to_polyline(points, lxy) for lxy in lines])
    mine = np.argmin(distance, axis=0) == k - 1
    return points[mine], _distance_to_polyline(points[mine], xy)


def _boundary_world(k, axis, samples=400):
    t = np.linspace(-1.0, 1.0, samples)
    if axis == 1:   # u = k/8: x = -1 + 2k/8, along z
        return np.column_stack([np.full(samples, -1 + 2 * k / CELLS), np.zeros(samples), t])
    return np.column_stack([t, np.zeros(samples), np.full(samples, 1 - 2 * k / CELLS)])   # v = k/8


def _distance_to_polyline(points, line):
    a, b = line[:-1], line[1:]
    ab = b - a
    ap = points[:, None, :] - a[None]
    t = np.clip(np.sum(ap * ab, axis=-1) / np.sum(ab * ab, axis=-1), 0, 1)
    nearest = a[None] + t[..., None] * ab[None]
    return np.linalg.norm(points[:, None, :] - nearest, axis=-1).min(axis=1)


def _affine_boundary(k, axis, camera, size):
    """Where u (or v) = k/8 crosses each row (or column) if u, v were screen-linear on each triangle."""
    mesh = make_primitive("plane", size=2.0, divisions=1)
    xy, _ = _project(mesh.positions, camera, size)
    value = mesh.uvs[:, 0 if axis == 1 else 1]
    target = k / CELLS
    found = []
    for face in mesh.faces:
        p, c = xy[face], value[face]
        # value = alpha x + beta y + gamma on this triangle (screen-linear)
        alpha, beta, gamma = np.linalg.solve(np.column_stack([p, np.ones(3)]), c)
        lo, hi = p[:, 1 if axis == 1 else 0].min(), p[:, 1 if axis == 1 else 0].max()
        for across in np.arange(math.floor(lo) + 0.5, hi, 1.0):
            if axis == 1:
                if alpha == 0:
                    continue
                q = np.array([(target - beta * across - gamma) / alpha, across])
            else:
                if beta == 0:
                    continue
                q = np.array([across, (target - alpha * across - gamma) / beta])
            m = np.linalg.solve(np.column_stack([p, np.ones(3)]).T, np.append(q, 1.0))   # barycentric
            if (m > 1e-9).all():
                found.append(q)
    return np.array(found)


@pytest.mark.parametrize("axis", [1, 0], ids=["u", "v"])
def test_texel_boundaries_stay_straight_lines_in_perspective(tmp_path, axis):
    scene = _plane_scene(tmp_path, _cells_texture(tmp_path))
    image = scanshade.render(scene)
    covered = _covered(scene)
    assert covered.mean() > 0.3
    points = _crossings(image[..., 0 if axis == 1 else 1], covered, axis)
    rendered, affine, off_projection = {}, {}, {}
    for k in range(1, CELLS):
        mine, distance = _boundary_points(points, k, axis, CAMERA, (SIZE, SIZE))
        if len(mine) >= 10:
            rendered[k], off_projection[k] = _line_residual(mine, axis), float(distance.max())
        # The same two triangles with u, v linear in screen space, in closed form.
        bent = _affine_boundary(k, axis, CAMERA, (SIZE, SIZE))
        if len(bent) >= 10:
            affine[k] = _line_residual(bent, axis)
    assert len(rendered) >= 5
    assert max(rendered.values()) < 0.5, rendered           # every boundary a straight line
    assert max(off_projection.values()) < 0.5, off_projection   # and it is the plane's own line
    assert max(affine.values()) > 0.5, affine               # affine interpolation would fail the test
    assert sum(r > 0.5 for r in affine.values()) >= 3, affine


# --- the sampler's rules -------------------------------------------------------------------------

def _sample(pixels, u, v, mode="bilinear"):
    tex = assets.Texture(np.ascontiguousarray(pixels, np.float32), "t")
    packed = textures.TextureSet.pack([tex])
    uv = np.array([[u, v]], np.float32)
    return textures.sample(uv, 0, np.zeros(1, np.int32), np.zeros(1, np.int64), 1, 1, np.zeros(1, np.int64),
                           np.array([textures.FILTERS[mode]]), np.zeros((1, 9)), packed)[0]


def test_texel_centers_bottom_row_and_repeat():
    # 4 x 2 texels, bottom row first (as read from a file): row 0 = v in 0..0.5.
    pixels = np.zeros((2, 4, 4), np.float32)
    pixels[..., 0] = np.arange(4)[None, :] / 4
    pixels[..., 1] = np.arange(2)[:, None]
    pixels[..., 3] = 1
    for i in range(4):
        for j in range(2):
            for mode in ("nearest", "bilinear"):
                got = _sample(pixels, (i + 0.5) / 4, (j + 0.5) / 2, mode)
                np.testing.assert_allclose(got, [i / 4, j, 0, 1], atol=1e-7)
    # repeat wrapping: whole periods change nothing, and half-way past the last texel blends with the first
    np.testing.assert_allclose(_sample(pixels, 1.125 - 3, 0.25 + 2), _sample(pixels, 0.125, 0.25), atol=1e-6)
    np.testing.assert_allclose(_sample(pixels, 1.0, 0.25)[0], 0.5 * (3 / 4 + 0), atol=1e-6)


def test_bottom_row_of_the_file_is_v_0(tmp_path):
    rgb = np.zeros((2, 1, 3), np.uint8)
    rgb[1] = 255      # the file's last row: the image's bottom
    scene = _plane_scene(tmp_path, _write_png(tmp_path / "b.png", rgb), filter="nearest",
                         camera={"eye": [0, 3, 0.001], "target": [0, 0, 0], "up": [0, 0, -1], "fov_y": 30.0,
                                 "near": 0.5, "far": 10.0}, size=(32, 32))
    image = scanshade.render(scene)
    # Seen from above with -z up, the plane's v = 0 edge (z = +1) is at the image's bottom.
    assert image[-8, 16, 0] == 1.0 and image[8, 16, 0] == 0.0


def test_mipmaps_are_2x2_box_filters_down_to_one_texel():
    rng = np.random.default_rng(7)
    pixels = rng.random((8, 4, 4)).astype(np.float32)
    levels = assets.mipmaps(pixels)
    assert [lv.shape[:2] for lv in levels] == [(8, 4), (4, 2), (2, 1), (1, 1)]
    np.testing.assert_allclose(levels[1][1, 0], pixels[2:4, 0:2].mean(axis=(0, 1)), atol=1e-6)
    np.testing.assert_allclose(levels[2][0, 0], pixels[0:4, 0:4].mean(axis=(0, 1)), atol=1e-6)
    np.testing.assert_allclose(levels[-1][0, 0], pixels.mean(axis=(0, 1)), atol=1e-6)


def _checker(tmp_path, n=64):
    c = (np.indices((n, n)).sum(axis=0) % 2) * 255
    return _write_png(tmp_path / "fine.png", np.repeat(c[..., None], 3, axis=-1))


GRAZING = {"eye": [0.0, 0.25, 1.2], "target": [0.0, 0.0, -1.0], "up": [0.0, 1.0, 0.0], "fov_y": 40.0,
           "near": 0.1, "far": 10.0}


def test_trilinear_does_not_shimmer_where_nearest_does(tmp_path):
    # A 64 x 64 checkerboard receding to the horizon: far away many texels fall in a pixel.
    texture = _checker(tmp_path)
    moved = dict(GRAZING, eye=[0.013, 0.25, 1.2])   # a fraction of a texel sideways

    def far(filter, camera):
        image = scanshade.render(_plane_scene(tmp_path, texture, filter=filter, camera=camera))
        band = image[:, :, 0]
        rows = np.nonzero((image.sum(axis=-1) > 0).mean(axis=1) > 0.5)[0]
        return band[rows[:6]]   # the six farthest rows of the plane

    tri_a, tri_b = far("trilinear", GRAZING), far("trilinear", moved)
    near_a, near_b = far("nearest", GRAZING), far("nearest", moved)
    assert abs(tri_a.mean() - 0.5) < 0.05 and tri_a.std() < 0.1         # the average gray
    assert near_a.std() > 0.3                                         # black and white noise
    assert np.abs(tri_a - tri_b).mean() < 0.05                          # steady as the camera moves
    assert np.abs(near_a - near_b).mean() > 0.2                         # nearest shimmers


# --- how a texture meets the lighting ------------------------------------------------------------

def _lit_scene(tmp_path, texture=None, *, specular=0.0, separate=False, mode="phong"):
    obj = {"mesh": PLANE, "material": {"ambient": [0.2, 0.2, 0.2], "diffuse": [0.8, 0.8, 0.8],
                                       "specular": [specular] * 3, "shininess": 20.0}}
    if texture is not None:
        obj["texture"] = str(texture)
    data = {"render": {"width": 64, "height": 64, "shading": mode}, "camera": CAMERA,
            "light_model": {"separate_specular": separate},
            "light": [{"position": [0.0, 0.5, -1.4, 1.0]}], "object": [obj]}   # a highlight on the far half
    return scene_from_dict(data, str(tmp_path / "scene.toml"), tmp_path)


def _uniform(tmp_path, rgb, name="u.png"):
    return _write_png(tmp_path / name, np.broadcast_to(np.asarray(rgb, np.uint8), (4, 4, 3)))


@pytest.mark.parametrize("mode", ["flat", "gouraud", "phong"])
def test_the_texel_multiplies_the_lit_color(tmp_path, mode):
    texel = np.array([255, 128, 51]) / 255
    plain = scanshade.render(_lit_scene(tmp_path, mode=mode))
    textured = scanshade.render(_lit_scene(tmp_path, _uniform(tmp_path, [255, 128, 51]), mode=mode))
    covered = plain.sum(axis=-1) > 0
    np.testing.assert_allclose(textured[covered], plain[covered] * texel, atol=2e-6)


def test_separate_specular_adds_the_highlight_after_the_texture(tmp_path):
    dark = _uniform(tmp_path, [51, 51, 51])
    t = 51 / 255
    diffuse_only = scanshade.render(_lit_scene(tmp_path))
    full = scanshade.render(_lit_scene(tmp_path, specular=1.0))
    modulated = scanshade.render(_lit_scene(tmp_path, dark, specular=1.0))
    separate = scanshade.render(_lit_scene(tmp_path, dark, specular=1.0, separate=True))
    highlight = full - diffuse_only                 # the specular term where nothing saturates
    ok = (full.max(axis=-1) < 0.999) & (diffuse_only.sum(axis=-1) > 0)
    assert highlight[ok].max() > 0.3
    np.testing.assert_allclose(modulated[ok], full[ok] * t, atol=2e-6)                      # OpenGL's default
    np.testing.assert_allclose(separate[ok], diffuse_only[ok] * t + highlight[ok], atol=2e-6)


def test_texel_alpha_multiplies_the_opacity(tmp_path):
    rgba = np.broadcast_to(np.array([255, 0, 0, 128], np.uint8), (4, 4, 4))
    texture = tmp_path / "half.png"
    iio.imwrite(texture, np.ascontiguousarray(rgba))
    data = {"render": {"width": 32, "height": 32, "shading": "unlit", "background": [0.0, 0.0, 1.0]},
            "camera": {"eye": [0, 3, 0.001], "target": [0, 0, 0], "up": [0, 0, -1], "fov_y": 30.0},
            "object": [{"mesh": PLANE, "texture": str(texture), "material": {"diffuse": [1.0, 1.0, 1.0]}}]}
    image = scanshade.render(scene_from_dict(data, str(tmp_path / "s.toml"), tmp_path))
    a = 128 / 255
    np.testing.assert_allclose(image[16, 16], [a, 0.0, 1 - a], atol=1e-6)


def test_an_obj_brings_its_own_map_kd(tmp_path):
    _uniform(tmp_path, [0, 255, 0], "green.png")
    (tmp_path / "m.mtl").write_text("newmtl m\nKd 1 1 1\nmap_Kd green.png\n")
    (tmp_path / "quad.obj").write_text("mtllib m.mtl\nusemtl m\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n"
                                       "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n")
    data = {"render": {"width": 16, "height": 16, "shading": "unlit"},
            "object": [{"mesh": "quad.obj", "material": {"diffuse": [1.0, 0.5, 1.0]}}]}
    scene = scene_from_dict(data, str(tmp_path / "s.toml"), tmp_path)
    np.testing.assert_allclose(scanshade.render(scene)[8, 8], [0.0, 0.5, 0.0], atol=1e-6)


def test_a_texture_on_a_mesh_without_uvs_is_an_error_naming_the_key(tmp_path):
    (tmp_path / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    data = {"object": [{"mesh": "tri.obj", "texture": str(_uniform(tmp_path, [9, 9, 9]))}],
            "render": {"width": 8, "height": 8}}
    scene = scene_from_dict(data, str(tmp_path / "s.toml"), tmp_path)
    with pytest.raises(SceneError) as caught:
        scanshade.render(scene)
    assert (caught.value.table, caught.value.key) == ("object.0", "texture")
    assert "texture coordinates" in str(caught.value)


@pytest.mark.parametrize("primitive", ["teapot", "sphere", "cube", "plane", "cylinder", "cone", "torus"])
def test_every_primitive_takes_a_texture(tmp_path, primitive):
    data = {"render": {"width": 48, "height": 48, "shading": "unlit"},
            "object": [{"mesh": primitive, "texture": str(_cells_texture(tmp_path)), "texture_filter": "nearest",
                        "material": {"diffuse": [1.0, 1.0, 1.0]}, "rotate": [30.0, 40.0, 0.0]}]}
    image = scanshade.render(scene_from_dict(data, str(tmp_path / "s.toml"), tmp_path))
    covered = image.sum(axis=-1) > 0
    # nearest texels of the cells texture: every covered pixel is one of its colors, and several show
    colors = {tuple(c) for c in image[covered].round(6)}
    assert colors <= {(r, g, float(int(r) ^ int(g))) for r in (0.0, 1.0) for g in (0.0, 1.0)}
    assert len(colors) >= 3
