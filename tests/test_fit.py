"""[camera] fit = true: every object in view and filling the frame, whatever its size or place."""

from __future__ import annotations

import numpy as np
import pytest

import scanshade
from scanshade.errors import SceneError
from scanshade.scene.load import scene_from_dict

W, H = 96, 64
MODELS = {   # an object table: mesh, and where and how large it is placed
    "long thin": {"mesh": "cube", "scale": [40.0, 1.0, 1.0]},
    "flat": {"mesh": "plane", "scale": [3.0, 3.0, 1.0], "rotate": [-90.0, 0.0, 0.0]},
    "tiny": {"mesh": {"primitive": "sphere", "radius": 1e-4}},
    "huge offset": {"mesh": "teapot", "translate": [1e6, -2e6, 1e6]},
}


def _covered(obj, **camera):
    scene = scene_from_dict({"render": {"width": W, "height": H, "shading": "unlit", "background": [0, 0, 0]},
                             "camera": {"fit": True, **camera},
                             "object": [dict(obj, material={"preset": "gold", "emission": [1, 1, 1]})]},
                            "<fit>", ".")
    return scanshade.render(scene).max(axis=-1) > 0.0


@pytest.mark.parametrize("camera", [{}, {"azimuth": 35.0, "elevation": 25.0}, {"projection": "ortho"}])
@pytest.mark.parametrize("name", list(MODELS))
def test_a_fitted_model_is_whole_in_view_and_fills_the_frame(name, camera):
    covered = _covered(MODELS[name], **camera)
    rows, cols = np.nonzero(covered)
    assert rows.size > 0
    # nothing on the frame's border: the model ends inside the picture
    assert not covered[0].any() and not covered[-1].any() and not covered[:, 0].any() and not covered[:, -1].any()
    width, height = cols.max() - cols.min() + 1, rows.max() - rows.min() + 1
    assert width >= 0.6 * W or height >= 0.6 * H, (width, height)


def _box(covered):
    rows, cols = np.nonzero(covered)
    return cols.max() - cols.min() + 1, rows.max() - rows.min() + 1


def test_a_fitted_camera_keeps_the_direction_it_is_given():
    # the 40 x 1 x 1 cube: from the front a wide bar, from +x its 1 x 1 end, a square (in perspective
    # its near face, the far one hidden behind it)
    width, height = _box(_covered(MODELS["long thin"]))
    assert width > 5 * height
    width, height = _box(_covered(MODELS["long thin"], eye=[5.0, 0.0, 0.0]))
    assert abs(width - height) <= 2 and height >= 0.6 * H


@pytest.mark.parametrize("camera, key, words", [
    ({"fit": True, "near": 0.5}, "near", "fit = true"),
    ({"fit": True, "far": 50.0}, "far", "fit = true"),
    ({"azimuth": 10.0}, "azimuth", "fit = true"),
    ({"fit": True, "eye": [0, 0, 3], "elevation": 10.0}, "elevation", "eye"),
])
def test_keys_that_collide_with_fit_are_refused_naming_both(camera, key, words):
    with pytest.raises(SceneError) as caught:
        scene_from_dict({"camera": camera, "object": [{"mesh": "cube"}]}, "s.toml", ".")
    assert caught.value.table == "camera" and caught.value.key == key
    assert words in str(caught.value)


def test_a_turntable_orbits_the_fitted_camera():
    from scanshade.batch.turntable import frame_scenes
    scene = scene_from_dict({"camera": {"fit": True, "azimuth": 90.0}, "object": [{"mesh": "teapot"}]}, "<t>", ".")
    first, quarter = (s.camera for s in frame_scenes(scene, 4)[:2])
    assert not first.fit and first.eye[0] > 0 and abs(first.eye[2] - first.target[2]) < 1e-9   # from +x
    assert abs(quarter.eye[0] - quarter.target[0]) < 1e-9   # a quarter turn on: from the side of z
    assert first.target == quarter.target
