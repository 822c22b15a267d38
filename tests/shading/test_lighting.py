"""The lighting kernel against an independent NumPy evaluation of the contract's equation."""

import math

import numpy as np
import pytest

from lightref import VIEW, random_light, random_material, reference_color
from scanshade.raster.tasks import task_counter
from scanshade.scene.model import Light, Material
from scanshade.shading import plan
from scanshade.shading.lighting import VERTICES_PER_TASK, light_vertices, pack_lights, pack_material
from scanshade.shading.variants import call_variant


def kernel_colors(normals, points, mat, lights, view, global_ambient, local_viewer, phong_specular):
    """The general variant (every term compiled in), the local viewer a plan bit and the specular
    formula a switch in the light rows."""
    features = plan.kernel_bits(plan.ALL_FEATURES) & ~(0 if local_viewer else plan.LOCAL_VIEWER)
    out = np.empty((len(normals), 3))
    rows = pack_lights(lights, view, specular="phong" if phong_specular else "blinn")
    call_variant(light_vertices, 6, normals, points, pack_material(mat), np.zeros((0, 3)), rows,
                 np.array(global_ambient, float), features, out, task_counter())
    return out


@pytest.mark.parametrize("phong_specular", [False, True])
@pytest.mark.parametrize("local_viewer", [False, True])
@pytest.mark.parametrize("spot", [False, True])
def test_random_points_match_numpy_reference(phong_specular, local_viewer, spot):
    rng = np.random.default_rng(7 + 2 * phong_specular + 4 * local_viewer + 8 * spot)
    spread = []
    for sample in range(6):
        lights = [random_light(rng, spot) for _ in range(int(rng.integers(1, 9)))]
        mat = random_material(rng)
        n = 2 * VERTICES_PER_TASK + 77 if sample == 0 else 200      # the first over three of the kernel's tasks
        normals = rng.normal(size=(n, 3))
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        points = rng.normal(size=(n, 3)) + [0, 0, -4]
        got = kernel_colors(normals, points, mat, lights, VIEW, (0.2, 0.1, 0.3), local_viewer, phong_specular)
        want = np.array([reference_color(n, p, mat, lights, VIEW, (0.2, 0.1, 0.3), local_viewer, phong_specular)
                         for n, p in zip(normals, points)])
        np.testing.assert_allclose(got, want, atol=1e-5, rtol=0)
        spread.append(got.std(axis=0).max())
    assert max(spread) > 0.05   # the points really differ: the sample exercises the equation


def test_two_sided_back_face_is_the_negated_normal_with_the_back_material():
    rng = np.random.default_rng(3)
    lights = [random_light(rng) for _ in range(3)]
    front, back = random_material(rng), random_material(rng)
    n = np.array([[0.0, 0.0, -1.0]])        # facing away from the viewer
    p = np.array([[0.1, 0.2, -4.0]])
    got = kernel_colors(-n, p, back, lights, VIEW, (0.2, 0.2, 0.2), False, False)
    want = reference_color(-n[0], p[0], back, lights, VIEW, (0.2, 0.2, 0.2), False, False)
    np.testing.assert_allclose(got[0], want, atol=1e-5)
    assert not np.allclose(got[0], kernel_colors(n, p, front, lights, VIEW, (0.2, 0.2, 0.2), False, False)[0])


def spot_light(cutoff, exponent=0.0):
    # at the eye-space origin, pointing down -z; the test point's angle is set by its position
    return Light(position=(0.0, 0.0, 0.0, 1.0), space="eye", ambient=(0.0, 0.0, 0.0), diffuse=(1.0, 1.0, 1.0),
                 specular=(0.0, 0.0, 0.0), spot_direction=(0.0, 0.0, -1.0), spot_cutoff=cutoff, spot_exponent=exponent)


def point_at_angle(degrees):
    a = math.radians(degrees)
    return np.array([[math.sin(a), 0.0, -math.cos(a)]])


@pytest.mark.parametrize("angle, expected", [(20.0, 1.0), (40.0, 0.0)])
def test_spot_cone_inside_and_outside(angle, expected):
    mat = Material(ambient=(0, 0, 0), diffuse=(1, 1, 1))
    p = point_at_angle(angle)
    got = kernel_colors(-p, p, mat, [spot_light(30.0)], np.eye(4), (0, 0, 0), False, False)
    np.testing.assert_allclose(got[0], [expected] * 3, atol=1e-12)


def test_spot_cone_edge_is_inside_and_exponent_applies():
    # a point exactly on the cone's edge: -s.d == cos(cutoff) is inside (the contract's >=)
    cutoff = 60.0                                  # cos(60) = 0.5, exact in binary
    mat = Material(ambient=(0, 0, 0), diffuse=(1, 1, 1))
    p = np.array([[math.sqrt(3.0) / 2.0 * 2.0, 0.0, -1.0]])  # angle 60 deg, distance 2
    s = -p[0] / np.linalg.norm(p[0])
    cos_angle = -s @ np.array([0.0, 0.0, -1.0])
    light = spot_light(cutoff, exponent=2.0)
    got = kernel_colors(s[None, :], p, mat, [light], np.eye(4), (0, 0, 0), False, False)
    if cos_angle >= 0.5:
        np.testing.assert_allclose(got[0], [cos_angle ** 2] * 3, atol=1e-12)
    else:  # the rounding of p put it a hair outside: then it must be dark, not half-lit
        np.testing.assert_allclose(got[0], [0.0] * 3)
    assert cos_angle == pytest.approx(0.5, abs=1e-15)


def test_attenuation_halves_at_the_right_distance():
    light = Light(position=(0.0, 0.0, 0.0, 1.0), space="eye", diffuse=(1, 1, 1), specular=(0, 0, 0),
                  attenuation=(0.0, 0.0, 0.25))            # 1 / (0.25 D^2): 1 at D = 2
    mat = Material(ambient=(0, 0, 0), diffuse=(0.5, 0.5, 0.5))
    p = np.array([[0.0, 0.0, -2.0], [0.0, 0.0, -4.0]])
    got = kernel_colors(np.array([[0, 0, 1.0], [0, 0, 1.0]]), p, mat, [light], np.eye(4), (0, 0, 0), False, False)
    np.testing.assert_allclose(got[:, 0], [0.5, 0.125], atol=1e-15)


def test_point_at_the_light_with_no_constant_attenuation_gives_clamped_ambient_not_nan():
    light = Light(position=(0.0, 0.0, -3.0, 1.0), space="eye", ambient=(0.1, 0.0, 0.0),
                  diffuse=(1, 1, 1), attenuation=(0.0, 1.0, 0.0))
    mat = Material(ambient=(0.5, 0.5, 0.5), diffuse=(1, 1, 1), specular=(1, 1, 1), shininess=0.0)
    got = kernel_colors(np.array([[0, 0, 1.0]]), np.array([[0, 0, -3.0]]), mat, [light], np.eye(4),
                        (0, 0, 0), False, False)
    # red: ambient 0.05 times an infinite attenuation, clamped to 1; green/blue: 0 * inf counts as 0
    np.testing.assert_array_equal(got[0], [1.0, 0.0, 0.0])


def test_shininess_zero_makes_specular_one_wherever_n_dot_s_is_positive():
    light = Light(position=(1.0, 0.0, 1.0, 0.0), space="eye", diffuse=(0, 0, 0), specular=(1, 1, 1))
    mat = Material(ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(0.25, 0.5, 1.0), shininess=0.0)
    normals = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]])   # n.s > 0, then n.s < 0
    got = kernel_colors(normals, np.array([[0, 0, -3.0]] * 2), mat, [light], np.eye(4), (0, 0, 0), False, False)
    np.testing.assert_array_equal(got, [[0.25, 0.5, 1.0], [0.0, 0.0, 0.0]])


def test_no_lights_is_emission_plus_global_ambient():
    mat = Material(ambient=(0.5, 0.25, 1.0), emission=(0.1, 0.0, 0.0))
    got = kernel_colors(np.array([[0, 0, 1.0]]), np.array([[0, 0, -1.0]]), mat, [], np.eye(4), (0.2, 0.2, 0.2), False, False)
    np.testing.assert_allclose(got[0], [0.2, 0.05, 0.2], atol=1e-15)
