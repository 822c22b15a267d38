"""The effect plan: what each scene computes, that skipping is exact, and that skipped code is absent."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import scanshade
from scanshade.shading import plan
from scanshade.shading.plan import ALL_FEATURES, make_plan

SCENES = Path(__file__).resolve().parents[2] / "scenes"

# Read off each scene file by hand: which terms its lights and materials make non-zero.
EXPECTED = {
    "teapot.toml": {"local lights", "specular", "global ambient"},          # one local eye light, gold
    "diffuse_spheres.toml": {"global ambient"},                             # a directional light, no specular
    "specular_grid.toml": {"specular", "global ambient"},                   # a directional light, shiny spheres
    "two_lights.toml": {"local lights", "specular", "local viewer", "global ambient"},
    # a local spotlight and a directional light, both casting shadows; the bulb emits; a wood
    # texture, a glass, and the varnish's highlight added after the texture
    "desk_lamp.toml": {"local lights", "attenuation", "spotlights", "specular", "global ambient", "emission",
                       "shadows", "textures", "transparency", "separate specular"},
    "gouraud_triangle.toml": {"global ambient"},                            # no light: the vertex colors
}


def feature_names(bits):
    return {name for bit, name in plan.FEATURE_NAMES.items() if bits & bit}


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_plan_of_each_example_scene(name):
    assert feature_names(make_plan(scanshade.load_scene(SCENES / name)).features) == EXPECTED[name]


def test_every_example_scene_has_an_expected_plan():
    assert {p.name for p in SCENES.glob("*.toml")} == set(EXPECTED)


@pytest.mark.parametrize("mode", ["flat", "gouraud", "phong"])
@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_specialized_and_general_paths_give_the_same_image(name, mode):
    scene = scanshade.load_scene(SCENES / name)
    size = (scene.render.width // 8, scene.render.height // 8)
    special = scanshade.render(scene, shading=mode, size=size)
    general = scanshade.render(scene, shading=mode, size=size, features=ALL_FEATURES)
    np.testing.assert_allclose(special, general, atol=1e-6, rtol=0)


def test_plan_switches_follow_the_scene():
    from scanshade.scene.load import scene_from_dict

    def bits(**light):
        s = scene_from_dict({"object": [{"material": "chrome"}],
                             "light": [{"position": [1.0, 2.0, 3.0, 1.0], **light}]}, "t.toml", Path("."))
        return feature_names(make_plan(s).features)

    assert "attenuation" not in bits(attenuation=[1.0, 0.0, 0.0])
    assert "attenuation" in bits(attenuation=[1.0, 0.5, 0.0])
    assert "spotlights" in bits(spot_cutoff=45.0)
    assert "specular" not in bits(specular=[0.0, 0.0, 0.0])
    assert "light ambient" in bits(ambient=[0.1, 0.0, 0.0])


IR_PROBE = textwrap.dedent("""
    import numpy as np, numba
    from numba.core import types
    from scanshade.scene.model import Light, Material
    from scanshade.shading import plan
    from scanshade.shading.lighting import light_vertices, pack_lights, pack_material
    from scanshade.shading.variants import call_variant

    lights = pack_lights([Light(position=(1.0, 1.0, 1.0, 0.0))], np.eye(4), specular="blinn")
    for features in (0, plan.kernel_bits(plan.ALL_FEATURES)):    # the full variant the pipeline runs
        args = (np.ones((4, 3)), np.ones((4, 3)), pack_material(Material()), np.zeros((0, 3)), lights,
                np.ones(3), features, np.empty((4, 3)), np.zeros(1, np.int64))
        call_variant(light_vertices, 6, *args)
        # a lane: (lane, lanes) first
        sig = (types.int64, types.int64) + tuple(types.literal(a) if i == 6 else numba.typeof(a)
                                                 for i, a in enumerate(args))
        ir = light_vertices.inspect_llvm(sig)
        print(features, ir.count("llvm.pow"), ir.count("llvm.sqrt"), ir.count(" fdiv "))
""")


def test_the_diffuse_only_variant_has_no_pow_sqrt_or_division(tmp_path):
    # Numba does not keep the IR of cached code: compile afresh in a cache of its own.
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    out = subprocess.run([sys.executable, "-c", IR_PROBE], env=env, capture_output=True, text=True, check=True)
    rows = {int(r.split()[0]): [int(v) for v in r.split()[1:]] for r in out.stdout.strip().splitlines()}
    # diffuse only, a directional light: no power (specular, spot exponent), no square root
    # (light distance, halfway vector, local viewer), no division (attenuation, normalizing)
    assert rows[0] == [0, 0, 0]
    pow_full, sqrt_full, div_full = rows[plan.kernel_bits(ALL_FEATURES)]
    assert pow_full >= 2 and sqrt_full >= 2 and div_full >= 2


def test_explain_shows_each_effect_per_light_and_per_object():
    from scanshade.shading.plan import explain

    text = explain(scanshade.load_scene(SCENES / "desk_lamp.toml"))
    lines = text.splitlines()
    assert "not in this release" not in text
    effects = next(line for line in lines if line.startswith("effects:"))
    assert "shadows of light 0, 1" in effects and "textures on object 0" in effects and "transparency" in effects
    light0 = next(line for line in lines if line.startswith("light 0:"))
    light1 = next(line for line in lines if line.startswith("light 1:"))
    assert "perspective map fit to the cone" in light0 and "PCF radius 1.5 texel" in light0
    assert "orthographic map fit to the scene" in light1
    top = next(line for line in lines if line.startswith("object 0:"))
    assert "texture wood.png 256x256 (trilinear)" in top
    glass = lines[-1]
    assert glass.startswith("object 13:") and "blended (opacity 0.35)" in glass
    plain = explain(scanshade.load_scene(SCENES / "teapot.toml"))
    assert "effects: none" in plain


def test_effect_bits_follow_the_scene_even_on_the_general_path():
    scene = scanshade.load_scene(SCENES / "desk_lamp.toml")
    bits = plan.general_features(scene)
    assert bits & plan.EFFECTS == make_plan(scene).features & plan.EFFECTS == plan.EFFECTS
    assert plan.general_features(scanshade.load_scene(SCENES / "teapot.toml")) & plan.EFFECTS == 0


@pytest.mark.parametrize("mode, kernel", [("gouraud", "light_vertices"), ("phong", "shade_pixels")])
def test_both_specular_formulas_run_in_one_variant(mode, kernel):
    """The reflection vector is a switch in the light rows, not a compiled bit: the halfway and
    the reflection vector draw different pictures with the same machine code."""
    from scanshade.pipeline import with_overrides
    from scanshade.shading import lighting, pixels
    from scanshade.shading.variants import compiled_variants

    scene = scanshade.load_scene(SCENES / "specular_grid.toml")
    size = (scene.render.width // 8, scene.render.height // 8)
    blinn = scanshade.render(scene, shading=mode, specular="blinn", size=size)
    phong = scanshade.render(scene, shading=mode, specular="phong", size=size)
    bits = make_plan(scene).features
    assert plan.kernel_bits(bits) == bits & ~plan.REFLECTION and not bits & plan.REFLECTION
    compiled = compiled_variants(getattr(lighting if kernel == "light_vertices" else pixels, kernel))
    assert bits in compiled and bits | plan.REFLECTION not in compiled
    assert np.abs(blinn - phong).max() > 0.05       # the highlights moved
    phong_scene = with_overrides(scene, specular="phong")
    assert make_plan(phong_scene).variant.endswith(
        f"compiled as {bits:#05x}, reflection-vector specular read from the light rows)")
