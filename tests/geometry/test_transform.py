"""The matrices of geometry/transform.py: gluLookAt's and gluPerspective's values, made once per camera."""

import math

import numpy as np
import pytest

from scanshade.geometry import transform
from scanshade.scene.model import Camera


def test_camera_matrices_are_glulookat_and_gluperspective():
    camera = Camera(eye=(0.0, 3.0, 4.0), target=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0), fov_y=60.0, near=0.5, far=20.0)
    view, proj = transform.camera_matrices(camera, 800, 400)
    # looking down -z' = (0, -3, -4) / 5 from (0, 3, 4): s = (1, 0, 0), u = s x f = (0, 4, -3) / 5
    expected_view = np.array([[1.0, 0.0, 0.0, 0.0],
                              [0.0, 0.8, -0.6, 0.0],
                              [0.0, 0.6, 0.8, -5.0],
                              [0.0, 0.0, 0.0, 1.0]])
    np.testing.assert_allclose(view, expected_view, atol=1e-15)
    f = 1.0 / math.tan(math.radians(30.0))
    expected_proj = np.array([[f / 2.0, 0.0, 0.0, 0.0],
                              [0.0, f, 0.0, 0.0],
                              [0.0, 0.0, -20.5 / 19.5, -20.0 / 19.5],
                              [0.0, 0.0, -1.0, 0.0]])
    np.testing.assert_allclose(proj, expected_proj, rtol=1e-15)


def test_matrices_are_made_once_per_camera_and_shared_read_only():
    camera = Camera(eye=(1.0, 2.0, 6.0))
    view, proj = transform.camera_matrices(camera, 640, 480)
    again = transform.camera_matrices(Camera(eye=(1.0, 2.0, 6.0)), 640, 480)     # an equal camera
    assert again[0] is view and again[1] is proj
    assert transform.camera_matrices(camera, 320, 480)[1][0, 0] == pytest.approx(2.0 * proj[0, 0])
    with pytest.raises(ValueError, match="read-only"):
        view[0, 3] = 1.0
    model = transform.model_matrix((1.0, 2.0, 3.0), (0.0, 90.0, 0.0), 2.0)
    assert transform.model_matrix((1.0, 2.0, 3.0), (0.0, 90.0, 0.0), 2.0) is model
    np.testing.assert_allclose(model @ [1.0, 0.0, 0.0, 1.0], [1.0, 2.0, 1.0, 1.0], atol=1e-15)   # x -> -z, twice
    with pytest.raises(ValueError, match="read-only"):
        model[0, 0] = 0.0


def test_a_camera_built_with_lists_is_not_remembered_but_drawn_the_same():
    listed = Camera(eye=[1.0, 2.0, 6.0], target=[0.0, 0.5, 0.0])
    view, proj = transform.camera_matrices(listed, 640, 480)
    tupled = transform.camera_matrices(Camera(eye=(1.0, 2.0, 6.0), target=(0.0, 0.5, 0.0)), 640, 480)
    np.testing.assert_array_equal(view, tupled[0])
    np.testing.assert_array_equal(proj, tupled[1])
    assert transform.camera_matrices(listed, 640, 480)[0] is not view
    assert not view.flags.writeable


def test_numbers_of_another_type_that_compare_equal_make_the_same_float64_matrices():
    # np.float32(30) == 30.0 as keys; whichever is asked first, both get the float64 matrix.
    first = transform.model_matrix((0.0, 0.0, 0.0), (np.float32(30.0), 0.0, 0.0), 1.0)
    np.testing.assert_array_equal(transform.model_matrix((0.0, 0.0, 0.0), (30.0, 0.0, 0.0), 1.0), first)
    assert first[1, 1] == math.cos(math.radians(30.0)) and first[2, 1] == math.sin(math.radians(30.0))
    view, proj = transform.camera_matrices(Camera(fov_y=np.float32(45.0), near=np.float32(0.5)), 640, 480)
    assert proj.dtype == np.float64
    assert proj[1, 1] == 1.0 / math.tan(math.radians(45.0) / 2.0)
    assert proj[2, 3] == 2.0 * 100.0 * 0.5 / (0.5 - 100.0)
