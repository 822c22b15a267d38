"""The built-in primitives against what GLUT/GLU and geometry say they are."""

from __future__ import annotations

import math

import numpy as np
import pytest

from scanshade.geometry.primitives import (
    PRIMITIVES,
    TEAPOT_CONTROL_POINTS,
    TEAPOT_PATCHES,
    cone,
    cube,
    cylinder,
    make_primitive,
    plane,
    sphere,
    teapot,
    torus,
)

CLOSED = ["sphere", "cube", "cylinder", "cone", "torus"]


def triangle_normals(mesh):
    p = mesh.positions[mesh.faces]
    return np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])


def signed_volume(mesh):
    p = mesh.positions[mesh.faces]
    return np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6.0


# --- every primitive --------------------------------------------------------------


@pytest.mark.parametrize(
    "name, vertices, faces",
    [
        ("teapot", 32 * 8 * 8, 32 * 7 * 7 * 2),
        ("sphere", 33 * 17 - 2, 2 * 32 * 15),
        ("cube", 24, 12),
        ("plane", 4, 2),
        ("cylinder", 2 * 33 + 2 * 33, 2 * 32 + 2 * 32),
        ("cone", 33 + 32 + 33, 32 + 32),
        ("torus", 33 * 17, 2 * 32 * 16),
    ],
)
def test_counts_at_default_parameters(name, vertices, faces):
    mesh = make_primitive(name)
    assert (mesh.n_vertices, mesh.n_faces) == (vertices, faces)


@pytest.mark.parametrize("name", sorted(PRIMITIVES))
def test_arrays_are_well_formed(name):
    mesh = make_primitive(name)
    assert mesh.positions.dtype == np.float64 and mesh.positions.shape[1] == 3
    assert mesh.faces.dtype == np.int64 and mesh.faces.shape[1] == 3
    assert mesh.faces.min() >= 0 and mesh.faces.max() < mesh.n_vertices
    assert np.unique(mesh.faces).size == mesh.n_vertices  # no unused vertex
    assert mesh.normals.shape == mesh.positions.shape
    assert mesh.uvs.shape == (mesh.n_vertices, 2)
    assert mesh.colors is None
    assert np.all(np.isfinite(mesh.normals))
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-12)
    assert np.all((mesh.uvs >= 0.0) & (mesh.uvs <= 1.0))


@pytest.mark.parametrize("name", ["sphere", "cube", "plane", "cylinder", "cone", "torus"])
def test_faces_are_counter_clockwise_about_their_normals(name):
    mesh = make_primitive(name)
    geometric = triangle_normals(mesh)
    assert np.all(np.linalg.norm(geometric, axis=1) > 1e-9)  # no zero-area face
    for corner in range(3):
        agreement = np.einsum("ij,ij->i", geometric, mesh.normals[mesh.faces[:, corner]])
        assert np.all(agreement > 0.0)


@pytest.mark.parametrize("name", CLOSED)
def test_closed_primitives_enclose_positive_volume(name):
    assert signed_volume(make_primitive(name)) > 0.0


@pytest.mark.parametrize(
    "name, params, volume",
    [
        ("sphere", dict(radius=2.0, slices=128, stacks=64), 4.0 / 3.0 * math.pi * 8.0),
        ("cube", dict(size=3.0), 27.0),
        ("cylinder", dict(radius=0.5, height=2.0, slices=128), math.pi * 0.25 * 2.0),
        ("cone", dict(base=1.5, height=2.0, slices=128, stacks=3), math.pi * 2.25 * 2.0 / 3.0),
        ("torus", dict(inner=0.3, outer=1.2, sides=64, rings=128), 2 * math.pi**2 * 1.2 * 0.09),
    ],
)
def test_fine_tessellations_approach_the_analytic_volume(name, params, volume):
    assert signed_volume(make_primitive(name, **params)) == pytest.approx(volume, rel=0.01)


def test_quads_split_keeping_the_last_vertex_the_provoking_one():
    # Mesa turns each quad of a strip into two triangles that end on the
    # quad's last vertex; flat shading lights that vertex.
    for mesh in (teapot(grid=3), torus(sides=5, rings=6), cube(), plane(divisions=2)):
        pairs = mesh.faces.reshape(-1, 2, 3)
        assert np.array_equal(pairs[:, 0, 2], pairs[:, 1, 2])


def test_make_primitive_passes_parameters():
    mesh = make_primitive("sphere", radius=3.0, slices=8, stacks=4)
    np.testing.assert_allclose(np.linalg.norm(mesh.positions, axis=1), 3.0)
    assert mesh.n_faces == 2 * 8 * 3


@pytest.mark.parametrize(
    "name, params, fragment",
    [
        ("dodecahedron", {}, "unknown primitive"),
        ("sphere", {"segments": 3}, "no parameter 'segments'"),
        ("sphere", {"slices": 2}, "slices must be >= 3"),
        ("sphere", {"stacks": 1}, "stacks must be >= 2"),
        ("sphere", {"slices": 8.5}, "slices must be an integer"),
        ("cube", {"size": 0.0}, "size must be a finite number > 0"),
        ("cube", {"size": True}, "size must be a number"),
        ("teapot", {"grid": 0}, "grid must be >= 1"),
        ("torus", {"inner": -1.0}, "inner must be"),
    ],
)
def test_bad_requests_are_value_errors(name, params, fragment):
    with pytest.raises(ValueError, match=fragment):
        make_primitive(name, **params)


def test_parameter_table_follows_the_contract():
    assert PRIMITIVES == {
        "teapot": {"size": 1.0, "grid": 7},
        "sphere": {"radius": 1.0, "slices": 32, "stacks": 16},
        "cube": {"size": 1.0},
        "plane": {"size": 1.0, "divisions": 1},
        "cylinder": {"radius": 1.0, "height": 1.0, "slices": 32, "stacks": 1},
        "cone": {"base": 1.0, "height": 1.0, "slices": 32, "stacks": 1},
        "torus": {"inner": 0.25, "outer": 1.0, "sides": 16, "rings": 32},
    }


# --- sphere ---------------------------------------------------------------------


def test_sphere_points_and_normals_are_radial():
    mesh = sphere(radius=1.7, slices=12, stacks=7)
    np.testing.assert_allclose(np.linalg.norm(mesh.positions, axis=1), 1.7, rtol=1e-14)
    np.testing.assert_allclose(mesh.normals, mesh.positions / 1.7, atol=1e-15)


def test_sphere_texture_coordinates_are_glus():
    slices, stacks = 12, 6
    mesh = sphere(radius=2.0, slices=slices, stacks=stacks)
    x, y, z = mesh.positions.T
    # GLU: slice i at angle 2 pi i / slices from +y toward +x, u = 1 - i / slices.
    np.testing.assert_allclose(mesh.uvs[:, 1], 1.0 - np.arccos(np.clip(z / 2.0, -1, 1)) / np.pi,
                               atol=1e-12)
    away = np.hypot(x, y) > 1e-9
    turn = np.arctan2(x[away], y[away]) / (2 * np.pi)
    wrapped = np.mod(1.0 - turn - mesh.uvs[away, 0] + 0.5, 1.0) - 0.5
    np.testing.assert_allclose(wrapped, 0.0, atol=1e-12)
    # The seam has two columns, u = 0 and u = 1, at the same points.
    on_seam = away & (np.abs(x) < 1e-12) & (y > 0)
    assert set(np.round(mesh.uvs[on_seam, 0], 12)) == {0.0, 1.0}


def test_sphere_poles_have_one_vertex_per_slice():
    slices = 10
    mesh = sphere(slices=slices, stacks=5)
    for pole in (1.0, -1.0):
        at_pole = np.isclose(mesh.positions[:, 2], pole)
        assert at_pole.sum() == slices
        np.testing.assert_allclose(mesh.normals[at_pole], [[0, 0, pole]] * slices, atol=1e-15)


# --- cylinder and cone ----------------------------------------------------------


def test_cylinder_sides_are_smooth_and_caps_flat():
    mesh = cylinder(radius=0.5, height=2.0, slices=16, stacks=3)
    x, y, z = mesh.positions.T
    side = np.isclose(np.abs(mesh.normals[:, 2]), 0.0)
    np.testing.assert_allclose(np.hypot(x[side], y[side]), 0.5)
    np.testing.assert_allclose(mesh.normals[side, :2], mesh.positions[side, :2] / 0.5, atol=1e-15)
    np.testing.assert_allclose(mesh.uvs[side, 1], z[side] / 2.0)
    bottom, top = mesh.normals[:, 2] == -1.0, mesh.normals[:, 2] == 1.0
    assert np.all(z[bottom] == 0.0) and np.all(z[top] == 2.0)
    assert bottom.sum() == top.sum() == 17  # the ring and the center
    for cap in (bottom, top):
        np.testing.assert_allclose(mesh.uvs[cap], 0.5 + mesh.positions[cap, :2] / (2 * 0.5))
    faces_on_caps = np.all(bottom[mesh.faces], axis=1) | np.all(top[mesh.faces], axis=1)
    assert faces_on_caps.sum() == 2 * 16


def test_cone_normals_are_glus_and_the_apex_has_a_vertex_per_slice():
    base, height, slices = 1.5, 2.0, 9
    mesh = cone(base=base, height=height, slices=slices, stacks=2)
    side = mesh.normals[:, 2] > -1.0
    apex = np.isclose(mesh.positions[:, 2], height)
    assert apex.sum() == slices
    np.testing.assert_allclose(mesh.positions[apex], [[0.0, 0.0, height]] * slices, atol=1e-15)
    # Every side normal is (height sin t, height cos t, base) normalized, t its slice angle.
    rim = side & np.isclose(mesh.positions[:, 2], 0.0)
    t = np.arctan2(mesh.positions[rim, 0], mesh.positions[rim, 1])
    expected = np.stack([height * np.sin(t), height * np.cos(t), np.full_like(t, base)], axis=1)
    expected /= np.linalg.norm(expected, axis=1, keepdims=True)
    np.testing.assert_allclose(mesh.normals[rim], expected, atol=1e-14)
    assert np.allclose(mesh.normals[apex, 2], base / math.hypot(base, height))
    base_cap = mesh.normals[:, 2] == -1.0
    assert np.all(mesh.positions[base_cap, 2] == 0.0) and base_cap.sum() == slices + 1


# --- torus, cube, plane ----------------------------------------------------------


def test_torus_lies_on_its_implicit_surface():
    inner, outer = 0.3, 1.2
    mesh = torus(inner=inner, outer=outer, sides=7, rings=11)
    x, y, z = mesh.positions.T
    np.testing.assert_allclose((np.hypot(x, y) - outer) ** 2 + z**2, inner**2, atol=1e-14)
    # The normal points from the tube's center line to the point.
    ring = np.stack([x, y, np.zeros_like(z)], axis=1)
    center = outer * ring / np.linalg.norm(ring, axis=1, keepdims=True)
    np.testing.assert_allclose(mesh.normals, (mesh.positions - center) / inner, atol=1e-13)


def test_torus_texture_coordinates_follow_rings_and_sides():
    mesh = torus(sides=4, rings=8)
    x, y, z = mesh.positions.T
    # GLUT's rings run clockwise seen from +z: y = -sin(theta) (R + r cos phi).
    theta = np.mod(np.arctan2(-y, x), 2 * np.pi) / (2 * np.pi)
    wrapped = np.mod(theta - mesh.uvs[:, 0] + 0.5, 1.0) - 0.5
    np.testing.assert_allclose(wrapped, 0.0, atol=1e-12)


def test_cube_is_flat_per_face():
    mesh = cube(size=2.0)
    geometric = triangle_normals(mesh)
    geometric /= np.linalg.norm(geometric, axis=1, keepdims=True)
    for corner in range(3):
        np.testing.assert_allclose(mesh.normals[mesh.faces[:, corner]], geometric, atol=1e-15)
    assert np.all(np.abs(mesh.positions) == 1.0)
    assert np.unique(mesh.normals, axis=0).shape[0] == 6


def test_cube_textures_are_upright_seen_from_outside():
    mesh = cube(size=2.0)
    for normal in np.eye(3).tolist() + (-np.eye(3)).tolist():
        on_face = np.all(mesh.normals == normal, axis=1)
        p, uv = mesh.positions[on_face], mesh.uvs[on_face]
        assert sorted(map(tuple, uv)) == [(0, 0), (0, 1), (1, 0), (1, 1)]
        # u and v axes make a right-handed frame with the outward normal: not mirrored.
        right = np.linalg.lstsq(np.c_[uv, np.ones(4)], p, rcond=None)[0]
        assert np.dot(np.cross(right[0], right[1]), normal) > 0
    on_front = np.all(mesh.normals == [0, 0, 1], axis=1)
    np.testing.assert_allclose(mesh.uvs[on_front], 0.5 + mesh.positions[on_front, :2] / 2.0)


def test_plane_faces_up_with_an_upright_texture():
    mesh = plane(size=4.0, divisions=3)
    assert (mesh.n_vertices, mesh.n_faces) == (16, 18)
    assert np.all(mesh.positions[:, 1] == 0.0)
    assert np.all(mesh.normals == [0.0, 1.0, 0.0])
    geometric = triangle_normals(mesh)
    assert np.all(geometric[:, 1] > 0) and np.allclose(geometric[:, [0, 2]], 0.0)
    np.testing.assert_allclose(mesh.uvs[:, 0], mesh.positions[:, 0] / 4.0 + 0.5)
    np.testing.assert_allclose(mesh.uvs[:, 1], 0.5 - mesh.positions[:, 2] / 4.0)
    assert mesh.positions.min() == -2.0 and mesh.positions.max() == 2.0


# --- teapot ---------------------------------------------------------------------


def glut_patches_and_modelview(size):
    """GLUT's teapot() done plainly: its p, q, r, s copies and its 4x4 modelview."""
    patches = []
    for i, indices in enumerate(TEAPOT_PATCHES):
        p = np.empty((4, 4, 3))
        q, r, s = np.empty_like(p), np.empty_like(p), np.empty_like(p)
        for j in range(4):
            for k in range(4):
                p[j, k] = TEAPOT_CONTROL_POINTS[indices[j * 4 + k]]
                q[j, k] = TEAPOT_CONTROL_POINTS[indices[j * 4 + (3 - k)]] * [1, -1, 1]
                r[j, k] = TEAPOT_CONTROL_POINTS[indices[j * 4 + (3 - k)]] * [-1, 1, 1]
                s[j, k] = TEAPOT_CONTROL_POINTS[indices[j * 4 + k]] * [-1, -1, 1]
        patches += [p, q] + ([r, s] if i < 6 else [])
    angle = math.radians(270.0)
    rotate = np.array([[1, 0, 0, 0], [0, math.cos(angle), -math.sin(angle), 0],
                       [0, math.sin(angle), math.cos(angle), 0], [0, 0, 0, 1]])
    scale = np.diag([0.5 * size] * 3 + [1.0])
    translate = np.eye(4)
    translate[2, 3] = -1.5
    return np.array(patches), rotate @ scale @ translate


def transformed(points, modelview):
    return points @ modelview[:3, :3].T + modelview[:3, 3]


def test_teapot_counts_follow_the_grid():
    for grid in (1, 3, 7):
        mesh = teapot(grid=grid)
        assert mesh.n_faces == 32 * grid * grid * 2
        assert mesh.n_vertices == 32 * (grid + 1) ** 2


def test_teapot_patch_corners_are_the_corner_control_points():
    size, grid = 1.3, 5
    patches, modelview = glut_patches_and_modelview(size)
    mesh = teapot(size=size, grid=grid)
    grid_points = mesh.positions.reshape(32, grid + 1, grid + 1, 3)
    for corner_row, corner_column in [(0, 0), (0, 3), (3, 0), (3, 3)]:
        expected = transformed(patches[:, corner_row, corner_column], modelview)
        got = grid_points[:, corner_row // 3 * grid, corner_column // 3 * grid]
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)


def test_teapot_lies_in_its_control_hull_and_spans_the_known_box():
    patches, modelview = glut_patches_and_modelview(1.0)
    hull = transformed(patches.reshape(-1, 3), modelview)
    lowest, highest = hull.min(axis=0), hull.max(axis=0)
    # The extremes of the control points that are patch corners are reached.
    np.testing.assert_allclose(lowest, [-1.5, -0.75, -1.0], atol=1e-12)
    np.testing.assert_allclose(highest[1:], [0.825, 1.0], atol=1e-12)
    assert highest[0] == pytest.approx(1.7625)  # the spout's lip overhangs its own edge

    # The spout's lip edge u = 1 of the last patch: x(v) = sum B_j(v) b_j; its maximum
    # is the teapot's largest x.
    edge = TEAPOT_CONTROL_POINTS[TEAPOT_PATCHES[9].reshape(4, 4)[:, 3], 0]
    bernstein_to_power = np.array([[1, 0, 0, 0], [-3, 3, 0, 0], [3, -6, 3, 0], [-1, 3, -3, 1]])
    power = bernstein_to_power @ edge  # x(v) = sum power[n] v^n
    critical = np.roots([3 * power[3], 2 * power[2], power[1]])
    candidates = [0.0, 1.0] + [c.real for c in critical if abs(c.imag) < 1e-12 and 0 < c.real < 1]
    x_max = 0.5 * max(np.polyval(power[::-1], c) for c in candidates)
    assert x_max == pytest.approx(1.7170375627, abs=1e-9)

    for grid, slack in ((7, 2e-4), (64, 1e-5)):
        mesh = teapot(grid=grid)
        assert np.all(mesh.positions >= lowest - 1e-12)
        assert np.all(mesh.positions <= highest + 1e-12)
        low, high = mesh.positions.min(axis=0), mesh.positions.max(axis=0)
        np.testing.assert_allclose(low, [-1.5, -0.75, -1.0], atol=1e-12)
        np.testing.assert_allclose(high[1:], [0.825, 1.0], atol=1e-12)
        assert x_max - slack <= high[0] <= x_max + 1e-12


def test_teapot_scales_with_size():
    np.testing.assert_allclose(teapot(size=2.5).positions, 2.5 * teapot().positions, atol=1e-12)
    np.testing.assert_allclose(teapot(size=2.5).normals, teapot().normals, atol=1e-12)


def test_teapot_normals_agree_with_the_winding_and_point_outward():
    mesh = teapot()
    geometric = triangle_normals(mesh)
    solid = np.linalg.norm(geometric, axis=1) > 1e-12
    assert solid.mean() > 0.98  # only triangles at the lid knob and bottom center collapse
    for corner in range(3):
        agreement = np.einsum("ij,ij->i", geometric[solid], mesh.normals[mesh.faces[solid, corner]])
        assert (agreement > 0).mean() > 0.99

    side = 8 * 8
    body = slice(4 * side, 12 * side)  # the two body patches, four copies each
    p, n = mesh.positions[body], mesh.normals[body]
    assert np.all(p[:, 0] * n[:, 0] + p[:, 2] * n[:, 2] > 0.0)


def test_teapot_degenerate_points_get_the_axis_as_normal():
    mesh = teapot()
    on_axis = (np.abs(mesh.positions[:, 0]) < 1e-12) & (np.abs(mesh.positions[:, 2]) < 1e-12)
    knob = on_axis & np.isclose(mesh.positions[:, 1], 0.825)
    bottom = on_axis & np.isclose(mesh.positions[:, 1], -0.75)
    assert knob.sum() == bottom.sum() == 4 * 8  # a row of each of the four copies
    np.testing.assert_allclose(mesh.normals[knob], [[0, 1, 0]] * 32, atol=1e-12)
    np.testing.assert_allclose(mesh.normals[bottom], [[0, -1, 0]] * 32, atol=1e-12)


def test_teapot_texture_coordinates_are_each_patchs_parameters():
    grid = 4
    uv = teapot(grid=grid).uvs.reshape(32, grid + 1, grid + 1, 2)
    steps = np.arange(grid + 1) / grid
    np.testing.assert_allclose(uv[:, :, :, 0], np.broadcast_to(steps, (32, grid + 1, grid + 1)))
    np.testing.assert_allclose(uv[:, :, :, 1],
                               np.broadcast_to(steps[:, None], (32, grid + 1, grid + 1)))
