"""The exact reference: pixels computed by hand, and the teapot's ray-patch hits.

The hand computations below repeat the contract's equation with plain
math for a point and normal known in closed form, so a mistake in the
reference's rays (pixel centers, row order, unprojection) or in how it
calls the lighting cannot cancel itself out.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from scanshade.bench import reference as ref
from scanshade.geometry.primitives import teapot_control_patches
from scanshade.scene.load import load_scene, scene_from_dict

BENCH_TEAPOT = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_teapot.toml"

AMBIENT = (0.25, 0.2, 0.07)
DIFFUSE = (0.75, 0.6, 0.23)
SPECULAR = (0.63, 0.56, 0.37)
SHININESS = 51.2
LIGHT = (-1.0, 1.0, 1.5)
GLOBAL = 0.2


def sphere_scene(width, height, camera, **light_model):
    return scene_from_dict({
        "render": {"width": width, "height": height, "background": [0.1, 0.1, 0.1]},
        "camera": camera,
        "light_model": {"ambient": [GLOBAL] * 3, **light_model},
        "light": [{"position": [*LIGHT, 0.0]}],
        "object": [{"mesh": "sphere", "material": {"ambient": list(AMBIENT), "diffuse": list(DIFFUSE),
                                                    "specular": list(SPECULAR), "shininess": SHININESS}}],
    }, "test.toml", Path("."))


def hand_color(n, v=(0.0, 0.0, 1.0)):
    """e + a_g rho_a + d rho_d (n.s) + sp rho_s (n.h)^f for one white light at infinity."""
    length = math.sqrt(sum(c * c for c in LIGHT))
    s = [c / length for c in LIGHT]
    n_dot_s = sum(a * b for a, b in zip(n, s))
    h = [a + b for a, b in zip(s, v)]
    h_length = math.sqrt(sum(c * c for c in h))
    n_dot_h = sum(a * b for a, b in zip(n, h)) / h_length
    spec = max(n_dot_h, 0.0) ** SHININESS if n_dot_s > 0 else 0.0
    return [min(GLOBAL * a + d * max(n_dot_s, 0.0) + sp * spec, 1.0)
            for a, d, sp in zip(AMBIENT, DIFFUSE, SPECULAR)]


@pytest.mark.parametrize("local_viewer", [False, True])
def test_sphere_center_pixel_is_the_hand_computed_color(local_viewer):
    # An odd size puts a pixel center on the axis: the ray meets the sphere at (0, 0, 1), normal +z.
    scene = sphere_scene(33, 25, {"eye": [0, 0, 4]}, local_viewer=local_viewer)
    image = ref.reference_image(scene)
    np.testing.assert_allclose(image.color[12, 16], hand_color((0.0, 0.0, 1.0)), atol=1e-6)
    np.testing.assert_allclose(image.points[12, 16], (0.0, 0.0, -3.0), atol=1e-9)
    assert image.covered.sum() > 0 and not image.covered[0, 0]
    np.testing.assert_allclose(image.color[0, 0], (0.1, 0.1, 0.1))


def test_ortho_pixel_centers_and_row_order():
    # Ortho 4 x 3 units on 40 x 30 px: pixel (column x, window row y) has its center at
    # x_e = -2 + 0.1 (x + 0.5), y_e = -1.5 + 0.1 (y + 0.5); image row 0 is window row 29.
    scene = sphere_scene(40, 30, {"eye": [0, 0, 4], "projection": "ortho", "ortho": [-2, 2, -1.5, 1.5]})
    image = ref.reference_image(scene)
    for x, y in [(25, 20), (12, 9), (20, 15)]:
        px, py = -2 + 0.1 * (x + 0.5), -1.5 + 0.1 * (y + 0.5)
        normal = (px, py, math.sqrt(1 - px * px - py * py))
        np.testing.assert_allclose(image.color[29 - y, x], hand_color(normal), atol=1e-6)
        np.testing.assert_allclose(image.normals[29 - y, x], normal, atol=1e-9)


def test_model_matrix_and_clipping_follow_the_renderer():
    # A sphere scaled into an ellipsoid and moved: its exact outline is an ellipse in an
    # ortho view; and a near plane cutting the sphere shows its inside, lit like the outside.
    scene = scene_from_dict({
        "render": {"width": 41, "height": 41},
        "camera": {"eye": [0, 0, 5], "projection": "ortho", "ortho": [-2, 2, -2, 2], "near": 4.5, "far": 20},
        "light": [{"position": [0, 0, 1, 0]}],
        "object": [{"mesh": "sphere", "scale": [1.5, 0.5, 1.0], "translate": [0.2, 0.0, 0.0]}],
    }, "test.toml", Path("."))
    image = ref.reference_image(scene)
    x = -2 + (np.arange(41) + 0.5) * 4 / 41
    xx, yy = np.meshgrid(x, x[::-1])
    inside = ((xx - 0.2) / 1.5) ** 2 + (yy / 0.5) ** 2 < 1
    assert np.array_equal(image.covered, inside)
    # The near plane z_e = -4.5 is 0.5 in front of the sphere's far side: pixels near the center see the
    # inside of the back half, facing away from the eye, at z_e = -(5 + sqrt(...)).
    center = image.points[20, 20]
    assert center[2] < -5.0
    assert image.normals[20, 20, 2] < 0   # one-sided lighting: the outward normal, facing away


def _chord_errors(control, mesh, grid):
    """Per face of the grid x grid teapot: the largest distance between patch and triangle at samples."""
    faces = mesh.faces
    patch = np.arange(len(faces)) // (2 * grid * grid)
    samples = [(1 / 3, 1 / 3), (0.5, 0.0), (0.0, 0.5), (0.5, 0.5), (0.25, 0.25), (0.5, 0.25), (0.25, 0.5)]
    worst = np.zeros(len(faces))
    for b1, b2 in samples:
        weights = np.array([1 - b1 - b2, b1, b2])
        uv = np.einsum("k,fkc->fc", weights, mesh.uvs[faces])
        on_triangle = np.einsum("k,fkc->fc", weights, mesh.positions[faces])
        on_patch = ref.patch_eval(control, patch, uv[:, 0], uv[:, 1])[0]
        worst = np.maximum(worst, np.linalg.norm(on_patch - on_triangle, axis=1))
    return worst


@pytest.fixture(scope="module")
def teapot_reference():
    scene = _resized(load_scene(BENCH_TEAPOT), 96, 72)
    return scene, ref.ray_setup(scene), ref.reference_image(scene)


def _resized(scene, width, height):
    return dataclasses.replace(scene, render=dataclasses.replace(scene.render, width=width, height=height))


def test_teapot_hits_lie_on_their_patch(teapot_reference):
    scene, rays, image = teapot_reference
    hit = image.covered.reshape(-1)
    assert hit.sum() > 1000
    d = image.detail
    patch = d["patch"].reshape(-1)[hit].astype(int)
    u, v, s = (d[k].reshape(-1)[hit] for k in ("u", "v", "s"))
    assert (u >= -1e-7).all() and (u <= 1 + 1e-7).all() and (v >= -1e-7).all() and (v <= 1 + 1e-7).all()
    on_patch = ref.patch_eval(teapot_control_patches(1.0), patch, u, v)[0]
    on_ray = rays.origin[hit] + s[:, None] * rays.direction[hit]
    assert np.linalg.norm(on_patch - on_ray, axis=1).max() <= 1e-9


def test_teapot_hits_agree_with_a_fine_tessellation_within_its_chord_error(teapot_reference):
    scene, rays, image = teapot_reference
    grid = 16
    tess = ref.teapot_tessellation_hits(scene, rays, grid)
    chord = _chord_errors(teapot_control_patches(1.0), tess.mesh, grid)
    exact = image.detail["patch"].reshape(-1)
    # Away from the outline and the creases, the tessellation and the surface see the same patch...
    from scanshade.bench.metrics import silhouette_mask

    interior = (image.covered & ~silhouette_mask(image.covered, (tess.face >= 0).reshape(image.covered.shape),
                                                 image.edges)).reshape(-1)
    same = interior & (tess.patch == exact)
    assert same.sum() >= 0.95 * interior.sum()
    # ...and the two hits differ, along the surface normal, by no more than the triangle's chord error.
    p_exact = rays.origin[same] + image.detail["s"].reshape(-1)[same, None] * rays.direction[same]
    p_tess = rays.origin[same] + tess.s[same, None] * rays.direction[same]
    to_object = np.linalg.inv(rays.modelview[:3, :3])   # a rotation here: normals map like points
    normals = image.normals.reshape(-1, 3)[same] @ to_object.T
    offset = np.abs(np.einsum("ij,ij->i", p_exact - p_tess, normals))
    assert (offset <= 1.5 * chord[tess.face[same]] + 1e-12).all()
    assert np.linalg.norm(p_exact - p_tess, axis=1).max() > 1e-6   # the comparison is not vacuous


def test_torus_pixels_are_the_hand_computed_color():
    # Ortho, looking down -z at the torus in the x-y plane: the ray through (x, y) at distance
    # rho = hypot(x, y) from the axis meets the tube at z = sqrt(r^2 - (rho - R)^2), with the
    # normal ((rho - R) x / rho, (rho - R) y / rho, z) / r.
    scene = scene_from_dict({
        "render": {"width": 40, "height": 40},
        "camera": {"eye": [0, 0, 5], "projection": "ortho", "ortho": [-2, 2, -2, 2]},
        "light_model": {"ambient": [GLOBAL] * 3},
        "light": [{"position": [*LIGHT, 0.0]}],
        "object": [{"mesh": {"primitive": "torus", "inner": 0.25, "outer": 1.0},
                    "material": {"ambient": list(AMBIENT), "diffuse": list(DIFFUSE),
                                 "specular": list(SPECULAR), "shininess": SHININESS}}],
    }, "test.toml", Path("."))
    image = ref.reference_image(scene)
    y = 0.05                      # image row 19 is window row 20, whose centers are at y = 0.05
    for column in (29, 30, 31):   # centers at x = -2 + 0.1 (column + 0.5): 0.95, 1.05, 1.15
        x = -2 + 0.1 * (column + 0.5)
        rho = math.hypot(x, y)
        t = rho - 1.0
        z = math.sqrt(0.25 ** 2 - t * t)
        normal = (t * x / rho / 0.25, t * y / rho / 0.25, z / 0.25)
        np.testing.assert_allclose(image.normals[19, column], normal, atol=1e-9)
        np.testing.assert_allclose(image.color[19, column], hand_color(normal), atol=1e-6)
    assert not image.covered[19, 20]   # the hole
