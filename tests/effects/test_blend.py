"""Transparency: back-to-front compositing per pixel, whatever the order of the objects.

The quads face the camera (or cross each other), so which one is in front
at a pixel is known from the geometry, and the expected color is the
contract's c = alpha c_front + (1 - alpha) c_behind written out by hand.
In the lit modes the quads only emit (black ambient and diffuse), so
their color is their emission; in unlit mode it is their diffuse.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

import scanshade
from scanshade.output import encode
from scanshade.scene.load import scene_from_dict

BACKGROUND = np.array([0.1, 0.2, 0.3])
RED, GREEN, BLUE = np.array([1.0, 0.2, 0.0]), np.array([0.0, 0.9, 0.3]), np.array([0.2, 0.3, 1.0])
SIZE = 64


def _quad(color, alpha, mode, *, translate=(0.0, 0.0, 0.0), rotate=(90.0, 0.0, 0.0), size=2.0):
    """A square facing +z (the plane primitive turned up), of the given color and opacity."""
    if mode == "unlit":
        material = {"ambient": [0.0] * 3, "diffuse": [*color, alpha]}
    else:
        material = {"ambient": [0.0] * 3, "diffuse": [0.0, 0.0, 0.0, alpha], "emission": list(color)}
    return {"mesh": {"primitive": "plane", "size": size}, "material": material,
            "translate": list(translate), "rotate": list(rotate)}


def _render(objects, mode):
    data = {"render": {"width": SIZE, "height": SIZE, "shading": mode, "background": BACKGROUND.tolist()},
            "camera": {"eye": [0.0, 0.0, 6.0], "fov_y": 40.0},
            "light": [{"position": [0.3, 0.5, 1.0, 0.0]}],
            "object": objects}
    return scanshade.render(scene_from_dict(data, "blend.toml", Path(".")))


def over(front, alpha, behind):
    return alpha * front + (1.0 - alpha) * behind


def _pixel(x, y):
    """(row, column) of the image pixel at world (x, y) on the plane z = 0 (near enough for these quads)."""
    # fov 40 at distance 6: half the view is 6 tan(20) = 2.184 units
    half = 6.0 * np.tan(np.radians(20.0))
    return int((1 - (y / half + 1) / 2) * SIZE), int((x / half + 1) / 2 * SIZE)


MODES = ["unlit", "flat", "gouraud", "phong"]


@pytest.mark.parametrize("mode", MODES)
def test_overlapping_quads_composite_back_to_front_in_either_order(mode):
    near = _quad(RED, 0.4, mode, translate=(-0.5, 0.3, 0.5))
    far = _quad(GREEN, 0.7, mode, translate=(0.5, -0.3, 0.0))
    images = [_render(list(order), mode) for order in itertools.permutations([near, far])]
    assert np.array_equal(images[0], images[1])
    assert encode(images[0], ".png") == encode(images[1], ".png")
    image = images[0]
    np.testing.assert_allclose(image[_pixel(0.0, 0.0)], over(RED, 0.4, over(GREEN, 0.7, BACKGROUND)), atol=1e-6)
    np.testing.assert_allclose(image[_pixel(-1.2, 1.0)], over(RED, 0.4, BACKGROUND), atol=1e-6)
    np.testing.assert_allclose(image[_pixel(1.2, -1.0)], over(GREEN, 0.7, BACKGROUND), atol=1e-6)
    np.testing.assert_allclose(image[_pixel(1.5, 1.7)], BACKGROUND, atol=1e-6)


@pytest.mark.parametrize("mode", MODES)
def test_interpenetrating_quads_swap_at_their_crossing_in_either_order(mode):
    # Both through the origin, turned +-35 degrees about y: they cross along the y axis.
    a = _quad(RED, 0.5, mode, rotate=(90.0, 35.0, 0.0))
    b = _quad(BLUE, 0.6, mode, rotate=(90.0, -35.0, 0.0))
    images = [_render(list(order), mode) for order in itertools.permutations([a, b])]
    assert np.array_equal(images[0], images[1])
    image = images[0]
    # turned +35 about y, a quad's left half (x < 0) comes toward the camera (z = -x tan 35 > 0)
    left, right = image[_pixel(-0.4, 0.0)], image[_pixel(0.4, 0.0)]
    np.testing.assert_allclose(left, over(RED, 0.5, over(BLUE, 0.6, BACKGROUND)), atol=1e-6)
    np.testing.assert_allclose(right, over(BLUE, 0.6, over(RED, 0.5, BACKGROUND)), atol=1e-6)


def test_three_layers_and_an_opaque_wall_in_every_order():
    mode = "unlit"
    wall = {"mesh": {"primitive": "plane", "size": 2.0}, "rotate": [90.0, 0.0, 0.0], "translate": [0.0, 0.0, -0.5],
            "material": {"ambient": [0.0] * 3, "diffuse": [0.5, 0.5, 0.5]}}
    behind_wall = _quad(GREEN, 0.5, mode, translate=(0.0, 0.0, -1.0), size=4.0)
    layers = [_quad(RED, 0.3, mode, translate=(0.0, 0.0, 0.4)), _quad(BLUE, 0.8, mode, translate=(0.0, 0.0, 0.0)),
              behind_wall, wall]
    images = [_render(list(order), mode) for order in itertools.permutations(layers)]
    assert all(np.array_equal(images[0], other) for other in images[1:])
    expected = over(RED, 0.3, over(BLUE, 0.8, np.array([0.5, 0.5, 0.5])))   # the green is behind the wall
    np.testing.assert_allclose(images[0][_pixel(0.0, 0.0)], expected, atol=1e-6)
    # around the wall the green layer is seen over the background
    np.testing.assert_allclose(images[0][_pixel(1.6, 1.6)], over(GREEN, 0.5, BACKGROUND), atol=1e-6)


def test_coplanar_transparent_quads_do_not_depend_on_the_order():
    mode = "phong"
    a, b = _quad(RED, 0.5, mode), _quad(GREEN, 0.5, mode)
    first, second = _render([a, b], mode), _render([b, a], mode)
    assert np.array_equal(first, second)


def test_an_opaque_scene_takes_the_plain_path():
    from scanshade.shading.plan import TRANSPARENCY, make_plan

    data = {"object": [_quad(RED, 1.0, "unlit")]}
    assert not make_plan(scene_from_dict(data, "s.toml", Path("."))).has(TRANSPARENCY)
    data = {"object": [_quad(RED, 0.99, "unlit")]}
    assert make_plan(scene_from_dict(data, "s.toml", Path("."))).has(TRANSPARENCY)
