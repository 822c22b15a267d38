"""Shadow maps against analytic shadows: a sphere over a plane, and a plane with nothing over it.

The camera looks straight down on the plane y = 0 through glOrtho, so a
pixel center is a known point of the plane. That point is in the sphere's
shadow exactly when the ray from it toward the light meets the sphere:
the truth here is that closed form, not another render. A tessellated
sphere (64 x 32) differs from the true one by r (1 - cos(pi / 64)) =
0.0006 units, a hundredth of a pixel at this scale.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import scanshade
from scanshade.scene.load import scene_from_dict

SIZE = 128
HALF = 3.0                      # the view shows x, z in -3..3
CENTER, RADIUS = np.array([0.0, 1.0, 0.0]), 0.5
AMBIENT_LIGHT, GLOBAL = 0.1, 0.2
MATERIAL = {"ambient": [0.2, 0.2, 0.2], "diffuse": [0.8, 0.8, 0.8]}
IN_SHADOW = (GLOBAL + AMBIENT_LIGHT) * 0.2   # the light keeps its ambient term there, and only it


def _scene(light, *, mode="phong", softness=0.0, sphere=True, plane=True, plane_divisions=1, camera=None,
           size=SIZE, map_size=512, shadows=True):
    light = {"ambient": [AMBIENT_LIGHT] * 3, "specular": [0.0] * 3, "cast_shadows": True,
             "shadow_softness": softness, "shadow_map_size": map_size, **light}
    objects = []
    if plane:
        objects.append({"mesh": {"primitive": "plane", "size": 2 * HALF, "divisions": plane_divisions},
                        "material": MATERIAL})
    if sphere:
        objects.append({"mesh": {"primitive": "sphere", "radius": RADIUS, "slices": 64, "stacks": 32},
                        "translate": CENTER.tolist(), "material": MATERIAL})
    data = {
        "render": {"width": size, "height": size, "shading": mode, "shadows": shadows},
        "camera": camera or {"projection": "ortho", "eye": [0.0, 10.0, 0.0], "target": [0.0, 0.0, 0.0],
                             "up": [0.0, 0.0, -1.0], "ortho": [-HALF, HALF, -HALF, HALF], "near": 1.0, "far": 20.0},
        "light_model": {"ambient": [GLOBAL] * 3},
        "light": [light],
        "object": objects,
    }
    return scene_from_dict(data, "shadow.toml", Path("."))


def _plane_points(shape, offsets=(0.0, 0.0), rows=None, cols=None):
    """World (x, z) of pixel centers (image rows top down; all, or those at rows, cols), shifted in pixels."""
    if rows is None:
        rows, cols = np.indices(shape, dtype=np.float64)
    px = 2 * HALF / shape[1]
    x = -HALF + (cols + 0.5 + offsets[0]) * px
    z = -HALF + (rows + 0.5 + offsets[1]) * px      # image up is world -z
    return x, z


def _analytic_shadow(x, z, light_position):
    """Whether plane point (x, 0, z) sees the light through the sphere: the exact answer."""
    p = np.stack([x, np.zeros_like(x), z], axis=-1)
    if light_position[3] == 0.0:
        s = np.broadcast_to(np.asarray(light_position[:3]) / np.linalg.norm(light_position[:3]), p.shape)
        reach = np.inf
    else:
        to_light = np.asarray(light_position[:3]) - p
        reach = np.linalg.norm(to_light, axis=-1)
        s = to_light / reach[..., None]
    v = CENTER - p
    t = np.sum(v * s, axis=-1)
    closest = np.sum(v * v, axis=-1) - t * t
    return (closest < RADIUS ** 2) & (t > 0) & (t < reach)


def _edge_distance(rows, cols, shape, light_position, reach=3.0, step=0.05):
    """For each pixel, the distance (px) from its center to the analytic shadow's edge (up to reach).

    The smallest circle around the center, in steps of `step`, on which
    the exact answer changes.
    """
    rows, cols = np.asarray(rows, np.float64), np.asarray(cols, np.float64)
    here = _analytic_shadow(*_plane_points(shape, rows=rows, cols=cols), light_position)
    found = np.full(len(rows), np.inf)
    angles = np.linspace(0, 2 * np.pi, 96, endpoint=False)
    for radius in np.arange(step, reach + step, step):
        for a in angles:
            x, z = _plane_points(shape, (radius * math.cos(a), radius * math.sin(a)), rows, cols)
            other = _analytic_shadow(x, z, light_position)
            found = np.where((other != here) & ~np.isfinite(found), radius, found)
        if np.isfinite(found).all():
            break
    return found


def _under_sphere(shape, margin_px=1.5):
    x, z = _plane_points(shape)
    px = 2 * HALF / shape[1]
    return np.hypot(x - CENTER[0], z - CENTER[2]) < RADIUS + margin_px * px


def _shadow_mismatch(scene, light_position, region):
    """(rendered shadow mask, analytic mask, worst distance in px of a mismatched pixel from the edge)."""
    image = scanshade.render(scene)[..., 0]
    shadowed = image < 0.5 * (IN_SHADOW + image[region].max())
    truth = _analytic_shadow(*_plane_points(image.shape), light_position)
    wrong = (shadowed != truth) & region
    rows, cols = np.nonzero(wrong)
    worst = float(_edge_distance(rows, cols, image.shape, light_position).max()) if len(rows) else 0.0
    return image, shadowed, truth, worst, int(wrong.sum())


DIRECTIONAL = [1.0, 1.0, 0.5, 0.0]


@pytest.mark.parametrize("mode", ["phong", "gouraud", "flat"])
@pytest.mark.parametrize("softness", [0.0, 1.0])
def test_directional_shadow_of_a_sphere_is_its_projection_within_a_pixel(mode, softness):
    # The plane is two triangles: in gouraud and flat the shadow edge crosses them,
    # so it can only be right if the test is made per pixel.
    scene = _scene({"position": DIRECTIONAL}, mode=mode, softness=softness)
    region = ~_under_sphere((SIZE, SIZE))
    image, shadowed, truth, worst, wrong = _shadow_mismatch(scene, DIRECTIONAL, region)
    assert (truth & region).sum() > 300            # a real shadow, most of it beside the sphere
    assert worst <= 1.0, (worst, wrong)
    # Inside the shadow, the light keeps only its ambient term.
    np.testing.assert_allclose(image[truth & region & _far_from_edge(truth, 3)], IN_SHADOW, atol=1e-6)


def _far_from_edge(mask, pixels):
    """Pixels whose whole (2 pixels + 1)^2 neighbourhood has the same value of mask."""
    from scipy.ndimage import binary_dilation, binary_erosion

    structure = np.ones((2 * pixels + 1, 2 * pixels + 1), bool)
    return binary_erosion(mask, structure) | ~binary_dilation(mask, structure)


@pytest.mark.parametrize("kind, light", [
    ("perspective", {"position": [0.4, 3.0, 0.3, 1.0], "spot_direction": [0.0, -1.0, 0.0], "spot_cutoff": 50.0}),
    ("cube", {"position": [0.4, 3.0, 0.3, 1.0]}),
])
def test_local_light_shadow_is_the_sphere_seen_from_the_light_within_a_pixel(kind, light):
    from scanshade.shading.plan import shadow_map_kind

    scene = _scene(light)
    assert shadow_map_kind(scene.lights[0]) == kind
    x, z = _plane_points((SIZE, SIZE))
    inside_cone = np.ones((SIZE, SIZE), bool)
    if "spot_cutoff" in light:   # and a pixel's margin inside the cone's edge
        lx, ly, lz = light["position"][:3]
        angle = np.degrees(np.arctan2(np.hypot(x - lx, z - lz), ly))
        inside_cone = angle < light["spot_cutoff"] - 1.0
    region = ~_under_sphere((SIZE, SIZE)) & inside_cone
    _, _, truth, worst, wrong = _shadow_mismatch(scene, light["position"], region)
    assert (truth & region).sum() > 100
    assert worst <= 1.0, (worst, wrong)


LIT_ALONE = 0.5   # a lit plane's color stays well above IN_SHADOW at every angle below


@pytest.mark.parametrize("elevation", [10.0, 15.0, 30.0, 60.0, 89.0])
@pytest.mark.parametrize("mode", ["phong", "gouraud"])
def test_a_lit_plane_without_occluder_has_no_shadowed_pixel(elevation, mode):
    e, a = math.radians(elevation), math.radians(30.0)
    light = {"position": [math.cos(e) * math.cos(a), math.sin(e), math.cos(e) * math.sin(a), 0.0]}
    camera = {"eye": [0.0, 1.2, 4.5], "target": [0.0, 0.0, -0.5], "fov_y": 50.0, "near": 0.5, "far": 20.0}
    for softness in (0.0, 1.0, 3.0):
        with_shadows = scanshade.render(_scene(light, mode=mode, softness=softness, sphere=False, camera=camera,
                                               plane_divisions=4))
        without = scanshade.render(_scene(light, mode=mode, sphere=False, camera=camera, plane_divisions=4,
                                          shadows=False))
        covered = without.sum(axis=-1) > 0
        assert covered.mean() > 0.3
        darker = (without - with_shadows).max(axis=-1) > 1e-5
        assert darker.sum() == 0, (elevation, softness, darker.sum())


def test_shadows_off_or_no_caster_is_the_plain_frame():
    light = {"position": DIRECTIONAL}
    plain = scanshade.render(_scene(light, shadows=False))
    off = _scene(light, shadows=False)
    from scanshade.shading.plan import SHADOWS, make_plan

    assert not make_plan(off).has(SHADOWS)
    assert make_plan(_scene(light)).has(SHADOWS)
    np.testing.assert_array_equal(plain, scanshade.render(off))


def test_lit_side_of_a_sphere_has_no_acne():
    light = {"position": DIRECTIONAL}
    camera = {"eye": [2.0, 3.0, 4.0], "target": CENTER.tolist(), "fov_y": 20.0, "near": 1.0, "far": 20.0}
    shaded = scanshade.render(_scene(light, camera=camera, softness=1.0, plane=False))
    plain = scanshade.render(_scene(light, camera=camera, shadows=False, plane=False))
    # Where the sphere's lambert term is clearly positive (plain well above the ambient), nothing is lost.
    lit = plain[..., 0] > IN_SHADOW + 0.8 * 0.25
    assert lit.sum() > 500
    assert np.abs(plain - shaded)[lit].max() < 1e-5
