"""The material presets are the lecture's table, value for value.

The table is typed out again here rather than derived from the module, so
a slip in either copy shows up as a difference.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from scanshade.scene.load import scene_from_dict
from scanshade.scene.materials import PRESETS, preset
from scanshade.scene.model import Material

# name: ambient, diffuse, specular, exponent
TABLE = {
    "default": ((0.2, 0.2, 0.2), (0.8, 0.8, 0.8), (0.0, 0.0, 0.0), 0.0),
    "black_plastic": ((0.0, 0.0, 0.0), (0.01, 0.01, 0.01), (0.50, 0.50, 0.50), 32.0),
    "brass": ((0.329412, 0.223529, 0.027451), (0.780392, 0.568627, 0.113725),
              (0.992157, 0.941176, 0.807843), 27.8974),
    "bronze": ((0.2125, 0.1275, 0.054), (0.714, 0.4284, 0.18144),
               (0.393548, 0.271906, 0.166721), 25.6),
    "chrome": ((0.25, 0.25, 0.25), (0.4, 0.4, 0.4), (0.774597, 0.774597, 0.774597), 76.8),
    "copper": ((0.19125, 0.0735, 0.0225), (0.7038, 0.27048, 0.0828),
               (0.256777, 0.137622, 0.086014), 12.8),
    "gold": ((0.24725, 0.1995, 0.0745), (0.75164, 0.60648, 0.22648),
             (0.628281, 0.555802, 0.366065), 51.2),
    "pewter": ((0.10588, 0.058824, 0.113725), (0.427451, 0.470588, 0.541176),
               (0.3333, 0.3333, 0.521569), 9.84615),
    "silver": ((0.19225, 0.19225, 0.19225), (0.50754, 0.50754, 0.50754),
               (0.508273, 0.508273, 0.508273), 51.2),
    "polished_silver": ((0.23125, 0.23125, 0.23125), (0.2775, 0.2775, 0.2775),
                        (0.773911, 0.773911, 0.773911), 89.6),
}


def test_presets_are_the_table_in_order():
    assert list(PRESETS) == list(TABLE)


@pytest.mark.parametrize("name", list(TABLE))
def test_preset_values(name):
    ambient, diffuse, specular, exponent = TABLE[name]
    assert preset(name) == Material(ambient=ambient, diffuse=diffuse, specular=specular,
                                    emission=(0.0, 0.0, 0.0), shininess=exponent, alpha=1.0, name=name)


def test_default_is_the_models_default():
    assert preset("default") == Material()


def test_unknown_preset_lists_the_presets():
    with pytest.raises(KeyError, match="polished_silver"):
        preset("platinum")


def _material(value):
    scene = scene_from_dict({"object": [{"material": value}]}, "s.toml", Path("."))
    return scene.objects[0].material


def test_named_preset_in_a_scene():
    assert _material("brass") is PRESETS["brass"]


def test_inline_table_overrides_its_preset():
    material = _material({"preset": "gold", "shininess": 10, "emission": [0.1, 0, 0]})
    assert material.ambient == TABLE["gold"][0] and material.diffuse == TABLE["gold"][1]
    assert material.shininess == 10.0 and material.emission == (0.1, 0.0, 0.0)
    assert material.name == "custom"


def test_inline_table_starts_from_default():
    material = _material({"diffuse": [1, 0, 0]})
    assert material.ambient == (0.2, 0.2, 0.2) and material.diffuse == (1.0, 0.0, 0.0)


def test_inline_table_with_only_a_preset_is_that_preset():
    assert _material({"preset": "chrome"}) == PRESETS["chrome"]


def test_opaque_rgba_diffuse_splits_into_color_and_alpha():
    material = _material({"preset": "copper", "diffuse": [0.5, 0.25, 0.125, 1.0]})
    assert material.diffuse == (0.5, 0.25, 0.125) and material.alpha == 1.0
