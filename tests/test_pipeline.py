"""Whole frames through the pipeline: clipping, line modes, phong, flat, two-sided, overrides."""

from pathlib import Path

import numpy as np
import pytest

import scanshade
from scanshade.pipeline import RenderStats
from scanshade.raster.tasks import task_counter
from scanshade.scene.load import scene_from_dict


def scene(data):
    return scene_from_dict(data, "test.toml", Path("."))


# A unit cube seen along its main diagonal, orthographic, 24x24: the literal masks
# below are the top row first (image order). The hidden-line mask keeps the hexagon
# outline, the three front faces' edges meeting at the near corner (the center) and
# the diagonals that split those faces into triangles; the wireframe adds the three
# back edges from the far corner (hidden behind the center) and the back faces' diagonals.
WIREFRAME_MASK = """
........................
........................
........................
........................
..........####..........
........##.##.##........
.......#..#.##..#.......
.....##############.....
....###..#..#.#..###....
....#..##...#..##..#....
....#...##..#.##...#....
....#..#..####..#..#....
....#.#...####...#.#....
....#.#..#..#.#..#.#....
....##.##...#..##.##....
....###.....#....###....
.....##.....#....##.....
.......#....#...#.......
........##..#.##........
..........####..........
........................
........................
........................
........................
"""

HIDDEN_LINE_MASK = """
........................
........................
........................
........................
..........####..........
........##....##........
.......#........#.......
.....##############.....
....###..........###....
....#..##......##..#....
....#....#....#....#....
....#.....####.....#....
....#.....####.....#....
....#....#..#.#....#....
....#..##...#..##..#....
....###.....#....###....
.....##.....#....##.....
.......#....#...#.......
........##..#.##........
..........####..........
........................
........................
........................
........................
"""


def parse_mask(text):
    return np.array([[c == "#" for c in row] for row in text.strip().splitlines()])


def cube_scene(mode, **render):
    return scene({"render": {"width": 24, "height": 24, "shading": mode, **render},
                  "camera": {"eye": [3.0, 3.0, 3.0], "projection": "ortho", "ortho": [-1.2, 1.2, -1.2, 1.2],
                             "near": 0.1, "far": 10.0},
                  "object": [{"mesh": "cube"}]})


@pytest.mark.parametrize("mode, expected", [("wireframe", WIREFRAME_MASK), ("hidden-line", HIDDEN_LINE_MASK)])
def test_line_modes_match_the_literal_mask(mode, expected):
    img = scanshade.render(cube_scene(mode))
    np.testing.assert_array_equal(img[..., 0] > 0.5, parse_mask(expected))
    lit = img[parse_mask(expected)]
    np.testing.assert_array_equal(lit, 1.0)                     # line_color, default white
    np.testing.assert_array_equal(img[~parse_mask(expected)], 0.0)  # background, default black


def test_hidden_line_hides_a_subset_of_the_wireframe():
    wire, hidden = parse_mask(WIREFRAME_MASK), parse_mask(HIDDEN_LINE_MASK)
    assert not (hidden & ~wire).any()
    assert (wire & ~hidden).sum() >= 12          # the back edges and diagonals are gone
    # the silhouette is the same in both: the outermost lit pixel of every row
    for w_row, h_row in zip(wire, hidden):
        if w_row.any():
            assert np.flatnonzero(w_row)[[0, -1]].tolist() == np.flatnonzero(h_row)[[0, -1]].tolist()


def test_line_color_and_background_are_used():
    img = scanshade.render(cube_scene("wireframe", line_color=[0.0, 0.5, 1.0], background=[0.25, 0.25, 0.25]))
    mask = parse_mask(WIREFRAME_MASK)
    np.testing.assert_array_equal(img[mask], np.broadcast_to([0.0, 0.5, 1.0], (mask.sum(), 3)))
    np.testing.assert_array_equal(img[~mask], 0.25)


def ground_scene(**camera):
    # A 200 x 200 ground plane at y = -1; the eye stands on it, so it crosses the near
    # plane and reaches far behind the eye.
    return scene({"render": {"width": 64, "height": 48, "shading": "unlit"},
                  "camera": {"eye": [0.0, 0.0, 0.0], "target": [0.0, 0.0, -1.0], "fov_y": 60.0, **camera},
                  "object": [{"mesh": {"primitive": "plane", "size": 200.0, "divisions": 4}, "translate": [0, -1, 0],
                              "material": {"diffuse": [1.0, 0.5, 0.25]}}]})


def test_a_plane_crossing_the_near_plane_renders_its_visible_part():
    img = scanshade.render(ground_scene())
    covered = (img != 0).any(axis=2)
    # The plane's far edge at z = -100 projects to ndc y = -(1 / 100) cot(30 deg): window
    # y = 24 (1 - 0.01732) = 23.58, so rows (from the bottom) whose centers lie below it,
    # 0..23, are covered in every column and the rest is sky. The near-plane cut
    # must not drop the triangles that reach behind the eye, nor wrap them around.
    rows_from_bottom = covered[::-1]
    assert rows_from_bottom[:24].all()
    assert not rows_from_bottom[24:].any()
    np.testing.assert_allclose(img[covered], np.broadcast_to([1.0, 0.5, 0.25], (covered.sum(), 3)))


def test_a_triangle_entirely_behind_the_eye_renders_nothing():
    stats = RenderStats()
    img = scanshade.render(ground_scene(eye=[0.0, 0.0, -150.0], target=[0.0, 0.0, -151.0]), stats=stats)
    assert stats.triangles == 32 and stats.clipped_triangles == 0
    assert not img.any()


def sphere_scene(mode, slices=16, stacks=8, **render):
    # Orthographic unit sphere lit by a white directional light along the view axis
    # (eye space): with no ambient, the color is the diffuse times n_z = sqrt(1 - x^2 - y^2).
    return scene({"render": {"width": 64, "height": 64, "shading": mode, **render},
                  "camera": {"projection": "ortho", "ortho": [-1.0, 1.0, -1.0, 1.0], "near": 1.0, "far": 10.0},
                  "light_model": {"ambient": [0.0, 0.0, 0.0]},
                  "light": [{"position": [0.0, 0.0, 1.0, 0.0], "space": "eye"}],
                  "object": [{"mesh": {"primitive": "sphere", "slices": slices, "stacks": stacks},
                              "material": {"ambient": [0, 0, 0], "diffuse": [1.0, 1.0, 1.0]}}]})


def analytic_nz(size=64):
    c = (np.arange(size) + 0.5) / size * 2 - 1
    x, y = np.meshgrid(c, -c)
    return np.sqrt(np.clip(1 - x * x - y * y, 0, None)), (x * x + y * y) < 1


def test_phong_renormalizes_the_interpolated_normal():
    nz, inside = analytic_nz()
    img = scanshade.render(sphere_scene("phong", slices=32, stacks=16))
    core = inside & (nz > 0.3)            # away from the silhouette, where tessellation dominates
    # Renormalized, the color is the true n_z up to the tessellation's error in the
    # normal's direction and the flat triangle's position (about 0.03 on this mesh); the
    # kernel test below shows the renormalization itself.
    err_phong = np.abs(img[..., 0] - nz)[core]
    img_g = scanshade.render(sphere_scene("gouraud", slices=32, stacks=16))
    err_gouraud = np.abs(img_g[..., 0] - nz)[core]
    assert err_phong.max() < 0.04
    assert err_phong.mean() < err_gouraud.mean()


def test_phong_shading_kernel_normalizes_any_length():
    from scanshade.shading.lighting import pack_lights, pack_material
    from scanshade.shading.pixels import row_planes, shade_pixels
    from scanshade.shading.plan import ALL_FEATURES, LOCAL_VIEWER, REFLECTION
    from scanshade.shading.variants import call_variant
    from scanshade.scene.model import Light, Material

    lights = pack_lights([Light(position=(0.3, 0.4, 1.0, 0.0), space="eye")], np.eye(4), specular="blinn")
    mat = pack_material(Material(specular=(1.0, 1.0, 1.0), shininess=20.0))[None, :]
    n = np.array([0.2, -0.3, 0.9])
    attr = np.zeros((1, 3, 6), np.float32)
    for i, length in enumerate([1.0 / np.linalg.norm(n), 0.01, 40.0]):
        attr[0, i, :3] = n * length
        attr[0, i, 3:] = [0.1, 0.2, -3.0]
    out = np.zeros((1, 3, 3), np.float32)
    call_variant(shade_pixels, 8, row_planes(attr), np.zeros((1, 3), np.int32), np.zeros(1, np.int64),
                 np.zeros(1, bool), np.zeros((1, 3)), mat, lights, np.array([0.2, 0.2, 0.2]),
                 ALL_FEATURES & ~LOCAL_VIEWER & ~REFLECTION, np.zeros(3, np.float32), out, task_counter())
    np.testing.assert_allclose(out[0, 1], out[0, 0], atol=1e-6)
    np.testing.assert_allclose(out[0, 2], out[0, 0], atol=1e-6)
    assert out[0, 0, 0] > 0.5


def test_flat_centroid_lights_each_face_at_its_face_normal():
    nz, inside = analytic_nz()
    img = scanshade.render(sphere_scene("flat", flat_at="centroid"))
    # every face is one color, the diffuse times its face normal's z: a value that no
    # pixel of a face can exceed, and each distinct value is the cosine of a real face.
    from scanshade.geometry.primitives import sphere

    mesh = sphere(slices=16, stacks=8)
    p = mesh.positions[mesh.faces]
    normal = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    face_nz = np.clip(normal[:, 2] / np.linalg.norm(normal, axis=1), 0, 1)   # the eye looks down -z
    seen = img[..., 0][inside]
    nearest = np.abs(seen[:, None] - face_nz[None, :]).min(axis=1)
    assert nearest.max() < 1e-6                    # every pixel is some face's own n_z
    assert len(np.unique(np.round(seen, 5))) == 5  # the 4 front stacks (rings about the view axis), and 0 at the rim


def test_flat_provoking_vertex_differs_from_centroid():
    a = scanshade.render(sphere_scene("flat"))
    b = scanshade.render(sphere_scene("flat", flat_at="centroid"))
    assert np.abs(a - b).max() > 0.05


def test_cull_back_and_front_split_a_closed_sphere():
    base = {"projection": "ortho", "ortho": [-1.0, 1.0, -1.0, 1.0], "near": 1.0, "far": 10.0}

    def count(cull):
        s = scene({"render": {"width": 32, "height": 32, "shading": "unlit", "cull": cull}, "camera": base,
                   "object": [{"mesh": "sphere", "material": {"diffuse": [1.0, 1.0, 1.0]}}]})
        stats = RenderStats()
        img = scanshade.render(s, stats=stats)
        return (img[..., 0] > 0).sum(), stats.triangles

    none, t_none = count("none")
    back, t_back = count("back")
    front, t_front = count("front")
    assert none == back == front > 600        # both halves of a closed sphere cover the disc
    assert t_back + t_front == t_none         # every face is front or back, never both


def test_two_sided_lighting_uses_the_back_material_inside():
    # The eye inside a sphere sees only back faces.
    def inside(two_side):
        return scanshade.render(scene({
            "render": {"width": 16, "height": 16, "shading": "gouraud"},
            "camera": {"eye": [0.0, 0.0, 0.0], "target": [0.0, 0.0, -1.0], "near": 0.01},
            "light_model": {"two_side": two_side},
            "light": [{"position": [0.0, 0.0, 1.0, 0.0], "space": "eye"}],   # from behind the eye
            "object": [{"mesh": {"primitive": "sphere", "radius": 3.0},
                        "material": {"preset": "default", "diffuse": [1.0, 0.0, 0.0], "ambient": [0, 0, 0]},
                        "back_material": {"diffuse": [0.0, 0.0, 1.0], "ambient": [0, 0, 0]}}]}))

    one_sided = inside(False)
    two_sided = inside(True)
    # One-sided: the front material and the outward normal, facing away from the light and the eye.
    np.testing.assert_allclose(one_sided, 0.0, atol=1e-6)
    # Two-sided: the blue back material, normal flipped toward the light: n.s = 1 at the view's center.
    assert two_sided[8, 8, 2] > 0.99 and two_sided[..., 0].max() == 0.0


def test_overrides_change_mode_and_size():
    s = cube_scene("wireframe")
    img = scanshade.render(s, shading="unlit", size=(40, 30))
    assert img.shape == (30, 40, 3) and img.dtype == np.float32
    assert (img[..., 0] == 0.8).sum() > 100   # default material's diffuse


@pytest.mark.parametrize("mode", ["unlit", "flat", "gouraud", "phong", "wireframe", "hidden-line"])
def test_out_is_drawn_into_and_returned(mode):
    s = sphere_scene(mode, background=[0.1, 0.2, 0.3])
    nz, inside = analytic_nz()
    out = np.full((64, 64, 3), np.nan, np.float32)     # stale content must not show through
    img = scanshade.render(s, out=out)
    assert img is out
    assert np.isfinite(out).all()
    corner = out[0, 0]
    np.testing.assert_allclose(corner, [0.1, 0.2, 0.3], atol=1e-7)
    if mode in ("gouraud", "phong"):
        # the sphere's shading follows n_z; the polygon's rim lies inside the true outline
        interior = inside & (nz > 0.5)
        assert np.abs(out[interior, 0] - nz[interior]).max() < 0.08


def test_out_of_the_wrong_shape_or_type_is_refused_by_name():
    s = sphere_scene("gouraud")
    for bad in (np.zeros((64, 64, 3)), np.zeros((32, 64, 3), np.float32), np.zeros((64, 64, 3), np.float32)[:, ::2]):
        with pytest.raises(ValueError, match=r"out must be a writable C-contiguous float32 array of shape \(64, 64, 3\)"):
            scanshade.render(s, out=bad)


def test_frames_of_changing_size_do_not_see_each_others_buffers():
    # Depth and id buffers are reused between frames of one size: a frame after one of
    # another size, and the same frame again, must be exactly the first frame.
    s = sphere_scene("phong")
    first = scanshade.render(s)
    small = scanshade.render(s, size=(16, 24))
    again = scanshade.render(s)
    np.testing.assert_array_equal(again, first)
    assert small.shape == (24, 16, 3)
    ortho_small = scanshade.render(sphere_scene("phong", width=16, height=24))
    np.testing.assert_array_equal(small, ortho_small)
