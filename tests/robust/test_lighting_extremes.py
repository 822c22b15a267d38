"""Hard case 6: the lighting equation at its edges.

A local light exactly at the surface point (D = 0) and k_c = 0 with D -> 0,
shininess 0 and 128, n.s exactly 0, points exactly on a spot cone's edge,
spot_exponent 128, sums above 1, back faces with and without two-sided
lighting. Every color is finite, in 0..1, and the contract's value: the
kernels run with every term compiled in (plan.ALL_FEATURES), one variant
for the whole file, and are compared with the equation written out here
in plain Python with the contract's guards. Phong's pixel kernel is held
to the vertex kernel's values at each of these points (where its float32
inputs are the same points), to its frame's rounding.
"""

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, strategies as st

from robusthelp import assert_finite_in_range, call_lighting, examples, general_features, render
from robusthelp import one_thread  # noqa: F401  (autouse: the module's kernels on one thread)
from scanshade.scene.load import scene_from_dict
from scanshade.scene.model import Light, Material
from scanshade.shading.lighting import light_vertices, pack_lights, pack_material
from scanshade.shading.pixels import row_planes, shade_pixels

GLOBAL = (0.2, 0.2, 0.2)


def kernel(normals, points, material, lights, global_ambient=GLOBAL, phong=False, local_viewer=False):
    """The vertex kernel's colors (eye-space lights, view = identity); Phong's pixel kernel, given the same
    normals and points, must agree with them to its float32 frame's rounding."""
    normals = np.atleast_2d(np.asarray(normals, float))
    points = np.atleast_2d(np.asarray(points, float))
    out = np.full((len(normals), 3), np.nan)
    call_lighting(light_vertices, normals, points, pack_material(material), np.zeros((0, 3)),
                  pack_lights(lights, np.eye(4), specular="blinn"), np.asarray(global_ambient, float), general_features(),
                  out, np.zeros(1, np.int64))   # the lanes' task counter
    assert_finite_in_range(out, 0.0, 1.0)
    exact = (points.astype(np.float32) == points).all() and (normals.astype(np.float32) == normals).all()
    if exact:   # pixels carry float32 normals and positions: the same inputs only where those are exact
        np.testing.assert_allclose(pixel_kernel(normals, points, material, lights, global_ambient), out,
                                   atol=1e-7, rtol=0)
    return out


def pixel_kernel(normals, points, material, lights, global_ambient):
    """shade_pixels over one row of pixels holding these normals and eye positions."""
    n = len(normals)
    attrs = np.zeros((1, n, 6), np.float32)
    attrs[0, :, :3], attrs[0, :, 3:] = normals, points
    out = np.full((1, n, 3), np.nan, np.float32)
    call_lighting(shade_pixels, row_planes(attrs), np.zeros((1, n), np.int32), np.zeros(1, np.int64),
                  np.zeros(1, bool), normals[:1].copy(), pack_material(material)[None, :],
                  pack_lights(lights, np.eye(4), specular="blinn"), np.asarray(global_ambient, float), general_features(),
                  np.zeros(3, np.float32), out, np.zeros(1, np.int64))   # the lanes' task counter
    assert_finite_in_range(out, 0.0, 1.0)
    return out[0]


def contract(n, p, mat, lights, global_ambient=GLOBAL):
    """The contract's color of one point, blinn, v = (0, 0, 1), in plain Python."""
    n, p = tuple(map(float, n)), tuple(map(float, p))
    c = [mat.emission[k] + global_ambient[k] * mat.ambient[k] for k in range(3)]
    for light in lights:
        x, y, z, w = light.position
        if w == 0:
            length = math.sqrt(x * x + y * y + z * z)
            s, atten = (x / length, y / length, z / length), 1.0
        else:
            d = (x - p[0], y - p[1], z - p[2])
            dist = math.sqrt(sum(v * v for v in d)) if max(map(abs, d)) > 1e-150 else \
                max(map(abs, d)) * math.sqrt(sum((v / max(map(abs, d))) ** 2 for v in d)) if any(d) else 0.0
            s = tuple(v / dist for v in d) if dist > 0 else (0.0, 0.0, 0.0)
            kc, kl, kq = light.attenuation
            den = kc + kl * dist + kq * dist * dist
            atten = 1.0 / den if den > 0 else math.inf
        spot = 1.0
        if light.spot_cutoff != 180:
            sd = light.spot_direction
            ls = math.sqrt(sum(v * v for v in sd))
            cos_angle = -sum(a * b / ls for a, b in zip(s, sd))
            cos_cut = 0.0 if light.spot_cutoff == 90 else math.cos(math.radians(light.spot_cutoff))
            spot = max(cos_angle, 0.0) ** light.spot_exponent if cos_angle >= cos_cut else 0.0
        ns = sum(a * b for a, b in zip(n, s))
        h = (s[0], s[1], s[2] + 1.0)
        lh = math.sqrt(sum(v * v for v in h))
        nh = sum(a * b for a, b in zip(n, h)) / lh if lh > 0 else 0.0
        spec = max(nh, 0.0) ** mat.shininess if ns > 0 else 0.0
        for k in range(3):
            term = light.ambient[k] * mat.ambient[k] + light.diffuse[k] * mat.diffuse[k] * max(ns, 0.0) \
                + light.specular[k] * mat.specular[k] * spec
            if term != 0 and spot != 0:       # a product with 0 is 0, even with infinite attenuation
                c[k] += atten * spot * term
    return [min(max(v, 0.0), 1.0) for v in c]


MAT = Material(ambient=(0.3, 0.0, 0.2), diffuse=(0.5, 0.4, 0.0), specular=(0.6, 0.0, 0.3),
               emission=(0.0, 0.05, 0.0), shininess=40.0)
UP = (0.0, 0.0, 1.0)


def test_a_light_exactly_at_the_point():
    p = (0.3, -0.2, -2.0)
    for att in ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (0.0, 0.5, 2.0)):
        light = Light(position=(*p, 1.0), space="eye", ambient=(0.1, 0.0, 0.0), attenuation=att)
        got = kernel([UP], [p], MAT, [light])[0]
        np.testing.assert_allclose(got, contract(UP, p, MAT, [light]), atol=1e-12)
    # k_c = 0: the ambient term 0.1 * 0.3 is infinite in red, clamped to 1; green and blue
    # have no ambient product: 0, not inf * 0 = NaN, so emission + global ambient remain.
    np.testing.assert_allclose(got, [1.0, 0.05, 0.2 * 0.2], atol=1e-15)


@pytest.mark.parametrize("att", [(0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (0.0, 1e-3, 1e3)])
def test_kc_zero_as_the_light_comes_to_the_point(att):
    # The light on the normal at distance D = 10^-k down to 1e-318: the lit terms grow
    # without bound and clamp to 1. D below 1e-154, whose square underflows, must not lose
    # s. (The point is at the origin so that every such D is representable.)
    p = np.zeros(3)
    distances = np.concatenate((10.0 ** -np.arange(0.0, 310.0, 3.0), [1e-310, 5e-324]))
    light = lambda d: Light(position=(0.0, 0.0, float(d), 1.0), space="eye", attenuation=att)
    colors = np.vstack([kernel([UP], [p], MAT, [light(d)]) for d in distances])
    for d, got in zip(distances, colors):
        np.testing.assert_allclose(got, contract(UP, p, MAT, [light(d)]), atol=1e-12, err_msg=f"D = {d:g}")
    lit = np.array(MAT.diffuse) > 0
    assert (np.diff(colors[:, lit], axis=0) >= 0).all()          # never darker as the light comes closer
    assert (colors[-60:, lit] == 1.0).all()
    # At D = 0 itself s is 0 (no direction): only the (here black) light ambient would remain.
    np.testing.assert_allclose(kernel([UP], [p], MAT, [light(0.0)])[0], [0.06, 0.05, 0.04], atol=1e-15)


def test_shininess_0_and_128_and_n_dot_s_exactly_0():
    mat0 = Material(ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(1, 1, 1), shininess=0.0)
    mat128 = Material(ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(1, 1, 1), shininess=128.0)
    light = Light(position=(0.0, 0.0, 1.0, 0.0), space="eye")
    zero = (0.0, 0.0, 0.0)
    # s = v = (0, 0, 1): h = s, n.h = n.s. Shininess 0: x^0 = 1 whenever n.s > 0, even n.h -> 0.
    assert kernel([(0.0, 0.0, 1.0)], [(0, 0, -1)], mat0, [light], zero)[0].tolist() == [1.0, 1.0, 1.0]
    tilted = (math.sin(1.5), 0.0, math.cos(1.5))            # n.s = cos(1.5) > 0, n.h small
    assert kernel([tilted], [(0, 0, -1)], mat0, [light], zero)[0].tolist() == [1.0, 1.0, 1.0]
    # n.s exactly 0: no diffuse and no specular, not even 0^0 = 1.
    for mat in (mat0, mat128, MAT):
        got = kernel([(1.0, 0.0, 0.0)], [(0, 0, -1)], mat, [light], zero)[0]
        np.testing.assert_allclose(got, np.array(mat.emission), atol=0)
    # Shininess 128: n.h^128 exactly as the contract says, and 1 at the mirror direction.
    for angle in (0.0, 0.01, 0.1, 0.3):
        n = (math.sin(angle), 0.0, math.cos(angle))
        got = kernel([n], [(0, 0, -1)], mat128, [light], zero)[0]
        np.testing.assert_allclose(got, contract(n, (0, 0, -1), mat128, [light], zero), rtol=1e-12, atol=1e-300)
    assert kernel([UP], [(0, 0, -1)], mat128, [light], zero)[0].tolist() == [1.0, 1.0, 1.0]


@pytest.mark.parametrize("exponent", [0.0, 1.0, 128.0])
def test_points_exactly_on_the_spot_cones_edge(exponent):
    mat = Material(ambient=(0, 0, 0), diffuse=(1, 1, 1), specular=(0, 0, 0))
    zero = (0.0, 0.0, 0.0)
    # A directional spot along -z with cutoff 90: s = (1, 0, 0) lies exactly on the cone's
    # edge (-s.d = 0 = cos 90), inside by the contract's >=: spot = 0^e (1 for e = 0).
    # n = s so that the diffuse term is 1.
    spot90 = Light(position=(1.0, 0.0, 0.0, 0.0), space="eye", spot_cutoff=90.0, spot_exponent=exponent)
    got = kernel([(1.0, 0.0, 0.0)], [(0, 0, -1)], mat, [spot90], zero)[0]
    assert got.tolist() == [1.0 if exponent == 0 else 0.0] * 3
    # Cutoff 0: only the axis itself is inside, with spot = 1^e = 1.
    spot0 = Light(position=(0.0, 0.0, 1.0, 0.0), space="eye", spot_cutoff=0.0, spot_exponent=exponent)
    assert kernel([UP], [(0, 0, -1)], mat, [spot0], zero)[0].tolist() == [1.0] * 3
    # A local spot: points just inside and just outside its 30 degree cone.
    for delta, inside in ((1e-9, True), (-1e-9, False)):
        angle = math.radians(30.0) - delta
        p = (3.0 * math.sin(angle), 0.0, -3.0 * math.cos(angle))
        spot = Light(position=(0.0, 0.0, 0.0, 1.0), space="eye", spot_cutoff=30.0, spot_exponent=exponent)
        n = tuple(-v / 3.0 for v in p)
        got = kernel([n], [p], mat, [spot], zero)[0]
        expected = math.cos(angle) ** exponent if inside else 0.0
        np.testing.assert_allclose(got, [expected] * 3, rtol=1e-9)


@examples(60)
@given(exponent=st.sampled_from([0.0, 1.0, 128.0]), cutoff=st.floats(0.0, 90.0),
       k=st.tuples(st.floats(0.0, 2.0), st.floats(0.0, 2.0), st.floats(0.0, 2.0)).filter(any),
       offset=st.floats(-1e-3, 1e-3), strength=st.floats(0.0, 1e6))
def test_random_spots_and_sums_far_above_1_clamp_and_match_the_contract(exponent, cutoff, k, offset, strength):
    angle = min(max(math.radians(cutoff) + offset, 0.0), math.pi / 2)
    p = (2.0 * math.sin(angle), 0.0, -2.0 * math.cos(angle) - 1.0)
    light = Light(position=(0.0, 0.0, -1.0, 1.0), space="eye", spot_cutoff=cutoff, spot_exponent=exponent,
                  attenuation=k, ambient=(strength, 0, 0), diffuse=(strength, strength, 0),
                  specular=(0, strength, strength))
    n = (0.0, 0.0, 1.0)
    got = kernel([n], [p], MAT, [light, light])[0]
    np.testing.assert_allclose(got, contract(n, p, MAT, [light, light]), atol=1e-9)


def test_back_faces_with_and_without_two_sided_lighting():
    # A plane facing away from the camera (normal -z in eye space), lit from the camera.
    def frame(two_side, mode):
        data = {"render": {"width": 16, "height": 16, "shading": mode},
                "camera": {"eye": [0.0, 0.0, 3.0], "projection": "ortho", "ortho": [-1, 1, -1, 1], "near": 1, "far": 5},
                "light_model": {"two_side": two_side, "ambient": [0.0, 0.0, 0.0]},
                "light": [{"position": [0.0, 0.0, 1.0, 0.0], "space": "eye"}],
                "object": [{"mesh": {"primitive": "plane", "size": 4.0}, "rotate": [-90.0, 0.0, 0.0],
                            "material": {"ambient": [0, 0, 0], "diffuse": [0.8, 0.6, 0.4]},
                            "back_material": {"ambient": [0, 0, 0], "diffuse": [0.1, 0.9, 0.5]}}]}
        img = render(scene_from_dict(data, "robust.toml", Path(".")))
        assert_finite_in_range(img, 0.0, 1.0)
        return img
    for mode in ("flat", "gouraud", "phong"):
        one = frame(False, mode)
        two = frame(True, mode)
        # One-sided: lit like a front face with its own normal, away from the light: black.
        assert (one == 0.0).all()
        # Two-sided: the back material with the normal negated, facing the light head on.
        np.testing.assert_allclose(two, np.broadcast_to([0.1, 0.9, 0.5], two.shape), atol=1e-6)


@pytest.mark.parametrize("scale", [6.9e-225, 1e-160, 1.0, 1e160, 1e300])
def test_directions_of_any_magnitude_pack_to_unit_vectors(scale):
    # |v|^2 underflows below 1e-154 and overflows above 1e154: the direction must survive both.
    light = Light(position=(0.0, 3.0 * scale, 4.0 * scale, 0.0), space="eye", spot_cutoff=30.0,
                  spot_direction=(0.0, -3.0 * scale, -4.0 * scale))
    row = pack_lights([light], np.eye(4), specular="blinn")[0]
    np.testing.assert_allclose(row[0:3], [0.0, 0.6, 0.8], rtol=1e-15)
    np.testing.assert_allclose(row[13:16], [0.0, -0.6, -0.8], rtol=1e-15)
    # lit head-on along that direction: the diffuse n.s = 1, inside the spot's cone
    color = kernel([[0.0, 0.6, 0.8]], [[0.0, 0.0, 0.0]], Material(ambient=(0, 0, 0), diffuse=(0.5, 0.5, 0.5)),
                   [light], global_ambient=(0.0, 0.0, 0.0))
    np.testing.assert_allclose(color[0], [0.5, 0.5, 0.5], rtol=1e-12)
