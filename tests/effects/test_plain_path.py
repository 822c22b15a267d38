"""A scene that asks for no effect never reaches the effect passes, and one that does always does."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import scanshade
from scanshade.effects import passes

SCENES = Path(__file__).resolve().parents[2] / "scenes"
MODES = ("unlit", "flat", "gouraud", "phong")


@pytest.fixture
def no_effect_passes(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("the effect passes ran")
    monkeypatch.setattr(passes, "render_effects", refuse)


@pytest.mark.parametrize("name", ["teapot", "two_lights", "specular_grid", "diffuse_spheres"])
def test_scenes_without_effects_take_the_plain_path(no_effect_passes, name):
    scene = scanshade.load_scene(SCENES / f"{name}.toml")
    for mode in MODES:
        scanshade.render(scene, shading=mode, size=(32, 24))


def test_options_that_change_nothing_in_a_mode_keep_the_plain_path(no_effect_passes):
    scene = scanshade.load_scene(SCENES / "teapot.toml")
    # separate specular without a texture: clamp(clamp(p) + clamp(s)) = clamp(p + s) in flat and phong
    separate = dataclasses.replace(scene, light_model=dataclasses.replace(scene.light_model, separate_specular=True))
    for mode in ("unlit", "flat", "phong"):
        np.testing.assert_array_equal(scanshade.render(separate, shading=mode, size=(32, 24)),
                                      scanshade.render(scene, shading=mode, size=(32, 24)))
    # shadows asked for, but no light casts any
    asked = dataclasses.replace(scene, render=dataclasses.replace(scene.render, shadows=True))
    np.testing.assert_array_equal(scanshade.render(asked, size=(32, 24)), scanshade.render(scene, size=(32, 24)))


def test_the_desk_lamp_takes_the_effect_passes_in_every_filled_mode(monkeypatch):
    called = []
    real = passes.render_effects
    monkeypatch.setattr(passes, "render_effects", lambda mode, *a: called.append(mode) or real(mode, *a))
    scene = scanshade.load_scene(SCENES / "desk_lamp.toml")
    for mode in MODES:
        scanshade.render(scene, shading=mode, size=(32, 24))
    assert called == list(MODES)
