"""Mesh files and computed normals, on small files written for each test."""

from __future__ import annotations

import time

import numpy as np
import pytest

from scanshade.errors import SceneError
from scanshade.geometry.mesh import Mesh
from scanshade.geometry.meshes import (
    FALLBACK_NORMAL,
    compute_normals,
    face_normals,
    load_mesh_file,
    prepare_mesh,
)
from scanshade.geometry.primitives import cube, sphere

TRIANGLE_OBJ = "v 0 0 0\nv 1 0 0\nv 0 1 0\n"


def load(path):
    return load_mesh_file(path, source="scene.toml", table="object.0")


def write_binary_stl(path, triangles):
    """A binary STL of (F, 3, 3) corners: every triangle its own three points."""
    record = np.dtype([("normal", "<f4", 3), ("corners", "<f4", (3, 3)), ("attribute", "<u2")])
    data = np.zeros(len(triangles), dtype=record)
    data["corners"] = triangles
    with open(path, "wb") as out:
        out.write(b"\0" * 80)
        out.write(np.uint32(len(triangles)).tobytes())
        out.write(data.tobytes())
    return path


def write_ply(path, vertex_columns, rows, faces):
    header = ["ply", "format ascii 1.0", f"element vertex {len(rows)}"]
    header += [f"property {kind} {name}" for name, kind in vertex_columns]
    header += [f"element face {len(faces)}", "property list uchar int vertex_indices", "end_header"]
    lines = [" ".join(map(str, row)) for row in rows]
    lines += [" ".join(map(str, [len(face), *face])) for face in faces]
    path.write_text("\n".join(header + lines) + "\n")
    return path


def soup_of(mesh):
    """The mesh as a triangle soup: positions repeated per face, as in STL."""
    corners = mesh.positions[mesh.faces]
    return corners.reshape(-1, 3), np.arange(corners.shape[0] * 3).reshape(-1, 3)


def angle_degrees(a, b):
    cosine = np.einsum("ij,ij->i", a, b) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
    return np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0)))


# --- files ----------------------------------------------------------------------


def test_stl_sphere_soup_comes_out_smooth(tmp_path):
    source = sphere(radius=2.0, slices=64, stacks=32)
    path = write_binary_stl(tmp_path / "ball.stl", source.positions[source.faces])
    loaded = load(path)
    assert loaded.normals is None  # STL stores face normals only
    mesh = prepare_mesh(loaded, smooth=True, crease_angle=60.0)
    assert angle_degrees(mesh.normals, mesh.positions).max() < 2.0
    # Welded: every point of the sphere but the poles' one per slice is one vertex.
    assert mesh.n_vertices == 64 * 31 + 2


def test_stl_cube_stays_faceted(tmp_path):
    source = cube(size=2.0)
    path = write_binary_stl(tmp_path / "box.stl", source.positions[source.faces])
    mesh = prepare_mesh(load(path), smooth=True, crease_angle=60.0)
    per_face = face_normals(mesh.positions, mesh.faces)
    for corner in range(3):
        np.testing.assert_array_equal(mesh.normals[mesh.faces[:, corner]], per_face)
    assert mesh.n_vertices == 24


def test_obj_normals_are_kept_exactly(tmp_path):
    path = tmp_path / "tri.obj"
    path.write_text(TRIANGLE_OBJ + "vn 0 0 1\nvn 0.6 0.8 0\nvn 0 -1 0\nf 1//1 2//2 3//3\n")
    loaded = load(path)
    expected = [[0, 0, 1], [0.6, 0.8, 0], [0, -1, 0]]
    np.testing.assert_array_equal(loaded.normals, expected)
    prepared = prepare_mesh(loaded, smooth=True, crease_angle=60.0)
    np.testing.assert_array_equal(prepared.normals, expected)


def test_obj_without_normals_gets_computed_ones(tmp_path):
    path = tmp_path / "tri.obj"
    path.write_text(TRIANGLE_OBJ + "v 0 0 1\nf 1 2 3\nf 1 2 4\n")
    loaded = load(path)
    assert loaded.normals is None
    mesh = prepare_mesh(loaded, smooth=True, crease_angle=60.0)
    # The two faces meet at 90 degrees: faceted, so the shared edge's two vertices split.
    assert mesh.n_vertices == 6
    np.testing.assert_allclose(mesh.normals[mesh.faces[0]], [[0, 0, 1]] * 3)
    np.testing.assert_allclose(mesh.normals[mesh.faces[1]], [[0, -1, 0]] * 3)
    smooth = prepare_mesh(loaded, smooth=True, crease_angle=120.0)
    assert smooth.n_vertices == 4


def test_obj_texture_coordinates_become_uvs(tmp_path):
    path = tmp_path / "tri.obj"
    path.write_text(TRIANGLE_OBJ + "vt 0 0\nvt 1 0\nvt 0.25 1\nf 1/1 2/2 3/3\n")
    loaded = load(path)
    np.testing.assert_allclose(loaded.uvs, [[0, 0], [1, 0], [0.25, 1]])
    assert loaded.colors is None
    # Computing normals carries the uvs along.
    mesh = prepare_mesh(loaded, smooth=True, crease_angle=60.0)
    np.testing.assert_allclose(mesh.uvs[mesh.faces[0]], [[0, 0], [1, 0], [0.25, 1]])


def test_ply_vertex_colors_become_colors(tmp_path):
    columns = [("x", "float"), ("y", "float"), ("z", "float"),
               ("red", "uchar"), ("green", "uchar"), ("blue", "uchar")]
    rows = [(0, 0, 0, 255, 0, 0), (1, 0, 0, 0, 255, 0), (0, 1, 0, 0, 0, 51)]
    loaded = load(write_ply(tmp_path / "c.ply", columns, rows, [(0, 1, 2)]))
    np.testing.assert_allclose(loaded.colors, [[1, 0, 0], [0, 1, 0], [0, 0, 0.2]])
    assert loaded.uvs is None and loaded.normals is None
    flat = prepare_mesh(loaded, smooth=False, crease_angle=60.0)
    np.testing.assert_allclose(flat.colors, loaded.colors)


def test_ply_normals_that_are_zero_nan_or_long_are_repaired(tmp_path):
    columns = [("x", "float"), ("y", "float"), ("z", "float"),
               ("nx", "float"), ("ny", "float"), ("nz", "float")]
    rows = [(0, 0, 0, 0, 0, 0), (1, 0, 0, 0, 0, 3), (0, 1, 0, "nan", 0, 1)]
    loaded = load(write_ply(tmp_path / "n.ply", columns, rows, [(0, 1, 2)]))
    np.testing.assert_allclose(loaded.normals, [[0, 0, 1]] * 3)


def test_scene_files_are_joined_with_their_transforms(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    scene = trimesh.Scene()
    box = trimesh.creation.box()
    box.visual.vertex_colors = [10, 20, 30, 255]
    scene.add_geometry(box, transform=trimesh.transformations.translation_matrix([5, 0, 0]))
    ball = trimesh.creation.icosphere(subdivisions=1)
    ball.visual.vertex_colors = [255, 255, 255, 255]
    scene.add_geometry(ball)
    path = tmp_path / "two.glb"
    path.write_bytes(trimesh.exchange.gltf.export_glb(scene, include_normals=True))
    loaded = load(path)
    assert loaded.n_vertices == len(box.vertices) + len(ball.vertices)
    assert loaded.n_faces == len(box.faces) + len(ball.faces)
    assert loaded.positions[:, 0].max() == pytest.approx(5.5)
    assert loaded.normals is not None
    np.testing.assert_allclose(np.linalg.norm(loaded.normals, axis=1), 1.0)
    assert loaded.colors is not None and loaded.colors.shape == (loaded.n_vertices, 3)


@pytest.mark.parametrize(
    "name, text, fragment",
    [
        ("nan.obj", "v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "NaN or infinite"),
        ("inf.obj", "v 0 0 inf\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "NaN or infinite"),
        ("points.obj", TRIANGLE_OBJ, "has no faces"),
        ("empty.obj", "", "has no faces"),
        ("noise.stl", "this is not a mesh", "has no faces"),
        ("past.obj", TRIANGLE_OBJ + "f 1 2 7\n", "cannot be read"),
    ],
)
def test_bad_files_are_scene_errors_on_the_mesh_key(tmp_path, name, text, fragment):
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(SceneError) as caught:
        load(path)
    error = caught.value
    assert (error.file, error.table, error.key) == ("scene.toml", "object.0", "mesh")
    assert str(path) in error.message and fragment in error.message
    assert str(error).startswith("scene.toml: [object.0] mesh: ")


def test_faces_past_the_vertices_are_rejected(tmp_path):
    columns = [("x", "float"), ("y", "float"), ("z", "float")]
    path = write_ply(tmp_path / "far.ply", columns, [(0, 0, 0), (1, 0, 0), (0, 1, 0)], [(0, 1, 5)])
    with pytest.raises(SceneError, match="index vertices outside 0..2"):
        load(path)


def test_missing_and_unknown_files_are_scene_errors(tmp_path):
    with pytest.raises(SceneError, match="no such file"):
        load(tmp_path / "absent.obj")
    (tmp_path / "mesh.xyz1").write_text("1 2 3\n")
    with pytest.raises(SceneError, match="mesh.xyz1: cannot be read"):
        load(tmp_path / "mesh.xyz1")


# --- normals --------------------------------------------------------------------


def test_flat_preparation_unwelds_every_face():
    source = sphere(slices=6, stacks=4)
    bare = Mesh(source.positions, source.faces, uvs=source.uvs)
    mesh = prepare_mesh(bare, smooth=False, crease_angle=60.0)
    assert mesh.n_vertices == 3 * source.n_faces
    np.testing.assert_array_equal(mesh.faces.reshape(-1), np.arange(mesh.n_vertices))
    per_face = face_normals(mesh.positions, mesh.faces)
    for corner in range(3):
        np.testing.assert_array_equal(mesh.normals[mesh.faces[:, corner]], per_face)
    np.testing.assert_array_equal(mesh.uvs, source.uvs[source.faces.reshape(-1)])
    # A mesh's own normals are not used when it asks for flat shading.
    assert not np.allclose(prepare_mesh(source, smooth=False, crease_angle=60).normals,
                           source.normals[source.faces.reshape(-1)])


def test_smooth_preparation_keeps_a_meshs_own_normals():
    source = sphere(slices=6, stacks=4)
    mesh = prepare_mesh(source, smooth=True, crease_angle=10.0)
    assert mesh.n_vertices == source.n_vertices
    np.testing.assert_array_equal(mesh.normals, source.normals)


def test_clockwise_meshes_get_normals_out_of_their_front_faces():
    source = cube()
    clockwise = Mesh(source.positions, source.faces[:, ::-1].copy())
    for smooth in (True, False):
        mesh = prepare_mesh(clockwise, smooth=smooth, crease_angle=60.0, front_face="cw")
        centers = mesh.positions[mesh.faces].mean(axis=1)
        for corner in range(3):
            assert np.all(np.einsum("ij,ij->i", mesh.normals[mesh.faces[:, corner]], centers) > 0)
    with pytest.raises(ValueError):
        prepare_mesh(clockwise, smooth=True, crease_angle=60.0, front_face="left")


def test_crease_angle_decides_what_stays_sharp():
    positions, faces = soup_of(cube())
    _, sharp_faces, sharp = compute_normals(positions, faces, 60.0)
    _, round_faces, rounded = compute_normals(positions, faces, 120.0)
    assert sharp.shape[0] == 24 and rounded.shape[0] == 8
    # Rounded corners point out along the diagonal's octant.
    corners = positions[faces.reshape(-1)]
    normal_at_corner = rounded[round_faces.reshape(-1)]
    assert np.all(np.sign(normal_at_corner) == np.sign(corners))
    with pytest.raises(ValueError):
        compute_normals(positions, faces, 200.0)


def test_zero_area_faces_never_give_nan():
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [5, 5, 5], [6, 6, 6], [7, 7, 7.0]])
    faces = np.array([[0, 1, 2], [0, 1, 1], [3, 4, 5]])
    new_positions, new_faces, normals = compute_normals(positions, faces, 60.0)
    assert np.all(np.isfinite(normals))
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0)
    by_corner = normals[new_faces]
    np.testing.assert_allclose(by_corner[0], [[0, 0, 1]] * 3)
    np.testing.assert_allclose(by_corner[1], [[0, 0, 1]] * 3)  # takes its neighbors' normal
    np.testing.assert_allclose(by_corner[2], [FALLBACK_NORMAL] * 3)  # only zero-area faces
    np.testing.assert_array_equal(new_positions[new_faces], positions[faces])
    np.testing.assert_allclose(face_normals(positions, faces)[1:], [FALLBACK_NORMAL] * 2)


def test_a_large_triangle_soup_is_fast():
    positions, faces = soup_of(sphere(slices=256, stacks=200))
    assert faces.shape[0] > 100_000
    compute_normals(positions[:30], faces[:10], 60.0)  # compiled or read from the cache first
    start = time.perf_counter()
    new_positions, new_faces, normals = compute_normals(positions, faces, 60.0)
    assert time.perf_counter() - start < 1.0
    assert new_positions.shape[0] < positions.shape[0] / 5  # welded
    assert angle_degrees(normals, new_positions).max() < 1.0
