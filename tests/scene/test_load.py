"""Loading scene files: what is accepted, what it becomes, and how each
mistake is reported (file, dotted table path, key, what was expected)."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest

from scanshade.errors import SceneError
from scanshade.scene.load import load_scene, scene_from_dict

OBJ = "[[object]]\n"


def _write(tmp_path: Path, text: str, name: str = "scene.toml") -> Path:
    path = tmp_path / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


def _load(tmp_path: Path, text: str):
    return load_scene(_write(tmp_path, text))


def _case(id, text, table, key, word):
    return pytest.param(text, table, key, word, id=id)


ERRORS = [
    # unknown keys and tables, with the closest valid one suggested
    _case("typo-render", "[render]\nwidht = 10\n" + OBJ, "render", "widht", 'did you mean "width"'),
    _case("typo-camera", "[camera]\nfov = 30\n" + OBJ, "camera", "fov", "fov_y"),
    _case("typo-light-model", "[light_model]\ntwo_sided = true\n" + OBJ, "light_model", "two_sided",
          'did you mean "two_side"'),
    _case("typo-light-1", "[[light]]\n[[light]]\nposiiton = [0, 0, 1, 0]\n" + OBJ, "light.1",
          "posiiton", 'did you mean "position"'),
    _case("typo-object-2", OBJ * 2 + "[[object]]\nmateral = 'gold'\n", "object.2", "materal",
          'did you mean "material"'),
    _case("typo-material", OBJ + "material = { shinyness = 3 }\n", "object.0.material", "shinyness",
          'did you mean "shininess"'),
    _case("typo-mesh", OBJ + "mesh = { primitive = 'sphere', slice = 8 }\n", "object.0.mesh", "slice",
          'did you mean "slices"'),
    _case("unknown-key-lists-valid", "[render]\nfoo = 1\n" + OBJ, "render", "foo", "line_color"),
    _case("unknown-table", "[rendr]\n" + OBJ, "", "rendr", 'did you mean "render"'),
    _case("table-not-a-table", "render = 5\n" + OBJ, "", "render", "expected a table"),
    _case("light-not-an-array", "[light]\n" + OBJ, "", "light", "[[light]]"),
    _case("no-object", "[render]\n", "", "object", "at least one"),
    _case("empty-object-array", "object = []\n", "", "object", "at least one"),
    _case("nine-lights", "[[light]]\n" * 9 + OBJ, "", "light", "at most 8"),
    # types
    _case("width-string", "[render]\nwidth = '640'\n" + OBJ, "render", "width", "integer"),
    _case("width-float", "[render]\nwidth = 640.0\n" + OBJ, "render", "width", "integer"),
    _case("width-bool", "[render]\nwidth = true\n" + OBJ, "render", "width", "integer"),
    _case("fov-bool", "[camera]\nfov_y = true\n" + OBJ, "camera", "fov_y", "number"),
    _case("near-string", "[camera]\nnear = 'close'\n" + OBJ, "camera", "near", "number"),
    _case("far-inf", "[camera]\nfar = inf\n" + OBJ, "camera", "far", "number"),
    _case("bool-int", "[light_model]\nlocal_viewer = 1\n" + OBJ, "light_model", "local_viewer",
          "true or false"),
    _case("smooth-string", OBJ + "smooth = 'yes'\n", "object.0", "smooth", "true or false"),
    _case("eye-short", "[camera]\neye = [0, 0]\n" + OBJ, "camera", "eye", "3 numbers"),
    _case("eye-bool-component", "[camera]\neye = [0, true, 5]\n" + OBJ, "camera", "eye", "3 numbers"),
    _case("translate-scalar", OBJ + "translate = 1.0\n", "object.0", "translate", "3 numbers"),
    _case("background-string", "[render]\nbackground = [0, 'a', 0]\n" + OBJ, "render", "background",
          "color"),
    _case("texture-number", OBJ + "texture = 5\n", "object.0", "texture", "string"),
    _case("texture-missing", OBJ + "texture = 'wood.png'\n", "object.0", "texture", "cannot read texture"),
    _case("shadows-string", "[render]\nshadows = 'yes'\n" + OBJ, "render", "shadows", "true or false"),
    _case("cast-shadows-int", "[[light]]\ncast_shadows = 1\n" + OBJ, "light.0", "cast_shadows",
          "true or false"),
    _case("separate-specular-string", "[light_model]\nseparate_specular = 'on'\n" + OBJ, "light_model",
          "separate_specular", "true or false"),
    _case("shadow-map-size-15", "[[light]]\nshadow_map_size = 15\n" + OBJ, "light.0", "shadow_map_size",
          "16..8192"),
    _case("shadow-map-size-8193", "[[light]]\nshadow_map_size = 8193\n" + OBJ, "light.0", "shadow_map_size",
          "16..8192"),
    _case("shadow-map-size-float", "[[light]]\nshadow_map_size = 512.0\n" + OBJ, "light.0", "shadow_map_size",
          "an integer"),
    _case("shadow-softness-9", "[[light]]\nshadow_softness = 9\n" + OBJ, "light.0", "shadow_softness", "0..8"),
    _case("shadow-softness-negative", "[[light]]\nshadow_softness = -1\n" + OBJ, "light.0", "shadow_softness",
          "0..8"),
    _case("shadow-bias-negative", "[[light]]\nshadow_bias = -0.001\n" + OBJ, "light.0", "shadow_bias", "0..1"),
    _case("typo-shadow-key", "[[light]]\nshadow_size = 512\n" + OBJ, "light.0", "shadow_size",
          'did you mean "shadow_map_size"'),
    # ranges
    _case("width-0", "[render]\nwidth = 0\n" + OBJ, "render", "width", "1..16384"),
    _case("width-16385", "[render]\nwidth = 16385\n" + OBJ, "render", "width", "1..16384"),
    _case("height-negative", "[render]\nheight = -1\n" + OBJ, "render", "height", "1..16384"),
    _case("background-negative", "[render]\nbackground = [-0.1, 0, 0]\n" + OBJ, "render",
          "background", ">= 0"),
    _case("line-color-4", "[render]\nline_color = [1, 1, 1, 1]\n" + OBJ, "render", "line_color",
          "3 numbers"),
    _case("global-ambient-negative", "[light_model]\nambient = [0, -1, 0]\n" + OBJ, "light_model",
          "ambient", ">= 0"),
    _case("light-diffuse-negative", "[[light]]\ndiffuse = [1, 1, -1]\n" + OBJ, "light.0", "diffuse",
          ">= 0"),
    _case("light-specular-rgba", "[[light]]\nspecular = [1, 1, 1, 1]\n" + OBJ, "light.0", "specular",
          "3 numbers"),
    _case("material-ambient-negative", OBJ + "material = { ambient = [-1, 0, 0] }\n",
          "object.0.material", "ambient", ">= 0"),
    _case("material-diffuse-5", OBJ + "material = { diffuse = [1, 1, 1, 1, 1] }\n",
          "object.0.material", "diffuse", "3 or 4"),
    _case("material-alpha-above-1", OBJ + "material = { diffuse = [1, 1, 1, 1.5] }\n",
          "object.0.material", "diffuse", "alpha in 0..1"),
    _case("shininess-129", OBJ + "material = { shininess = 129 }\n", "object.0.material", "shininess",
          "0..128"),
    _case("shininess-negative", OBJ + "material = { shininess = -1 }\n", "object.0.material",
          "shininess", "0..128"),
    _case("spot-cutoff-91", "[[light]]\nspot_cutoff = 91\n" + OBJ, "light.0", "spot_cutoff", "180"),
    _case("spot-cutoff-179", "[[light]]\nspot_cutoff = 179.9\n" + OBJ, "light.0", "spot_cutoff",
          "0..90"),
    _case("spot-cutoff-negative", "[[light]]\nspot_cutoff = -1\n" + OBJ, "light.0", "spot_cutoff",
          "0..90"),
    _case("spot-exponent-129", "[[light]]\nspot_exponent = 129\n" + OBJ, "light.0", "spot_exponent",
          "0..128"),
    _case("spot-direction-zero", "[[light]]\nspot_cutoff = 30\nspot_direction = [0, 0, 0]\n" + OBJ,
          "light.0", "spot_direction", "non-zero"),
    _case("attenuation-negative", "[[light]]\nattenuation = [1, -0.1, 0]\n" + OBJ, "light.0",
          "attenuation", ">= 0"),
    _case("attenuation-zero", "[[light]]\nattenuation = [0, 0, 0]\n" + OBJ, "light.0", "attenuation",
          "not all 0"),
    _case("position-w-half", "[[light]]\nposition = [0, 0, 1, 0.5]\n" + OBJ, "light.0", "position",
          "w = 1"),
    _case("position-direction-zero", "[[light]]\nposition = [0, 0, 0, 0]\n" + OBJ, "light.0",
          "position", "not all 0"),
    _case("position-3", "[[light]]\nposition = [0, 0, 1]\n" + OBJ, "light.0", "position", "[x, y, z, w]"),
    # enums
    _case("shading", "[render]\nshading = 'smooth'\n" + OBJ, "render", "shading", '"gouraud"'),
    _case("specular-enum", "[render]\nspecular = 'cook'\n" + OBJ, "render", "specular", '"blinn"'),
    _case("interpolation", "[render]\ninterpolation = 'linear'\n" + OBJ, "render", "interpolation",
          '"screen"'),
    _case("flat-at", "[render]\nflat_at = 'center'\n" + OBJ, "render", "flat_at", '"centroid"'),
    _case("cull", "[render]\ncull = 'bakc'\n" + OBJ, "render", "cull", 'did you mean "back"'),
    _case("projection", "[camera]\nprojection = 'orthographic'\n" + OBJ, "camera", "projection",
          '"ortho"'),
    _case("space", "[[light]]\nspace = 'object'\n" + OBJ, "light.0", "space", '"eye"'),
    _case("front-face", OBJ + "front_face = 'CCW'\n", "object.0", "front_face", '"ccw"'),
    _case("texture-filter", OBJ + "texture_filter = 'linear'\n", "object.0", "texture_filter",
          '"bilinear"'),
    # camera
    _case("near-0", "[camera]\nnear = 0\n" + OBJ, "camera", "near", "near > 0"),
    _case("near-negative", "[camera]\nnear = -1\n" + OBJ, "camera", "near", "perspective"),
    _case("far-below-near", "[camera]\nnear = 1\nfar = 0.5\n" + OBJ, "camera", "far", "far > near"),
    _case("far-equals-near-ortho", "[camera]\nprojection = 'ortho'\nnear = 2\nfar = 2\n" + OBJ,
          "camera", "far", "far > near"),
    _case("fov-0", "[camera]\nfov_y = 0\n" + OBJ, "camera", "fov_y", "(0, 180)"),
    _case("fov-180", "[camera]\nfov_y = 180\n" + OBJ, "camera", "fov_y", "(0, 180)"),
    _case("ortho-left-right", "[camera]\northo = [1, 1, -1, 1]\n" + OBJ, "camera", "ortho",
          "left != right"),
    _case("ortho-bottom-top", "[camera]\northo = [-1, 1, 2, 2]\n" + OBJ, "camera", "ortho",
          "bottom != top"),
    _case("ortho-3", "[camera]\northo = [-1, 1, 2]\n" + OBJ, "camera", "ortho", "[left, right"),
    _case("eye-is-target", "[camera]\neye = [1, 2, 3]\ntarget = [1, 2, 3]\n" + OBJ, "camera", "target",
          "target != eye"),
    _case("up-zero", "[camera]\nup = [0, 0, 0]\n" + OBJ, "camera", "up", "non-zero"),
    _case("up-parallel", "[camera]\nup = [0, 0, 2]\n" + OBJ, "camera", "up", "not parallel"),
    _case("up-antiparallel", "[camera]\neye = [0, 3, 0]\nup = [0, -1, 0]\n" + OBJ, "camera", "up",
          "not parallel"),
    # objects
    _case("scale-0", OBJ + "scale = 0\n", "object.0", "scale", "non-zero"),
    _case("scale-component-0", OBJ + "scale = [1, 0, 1]\n", "object.0", "scale", "no component 0"),
    _case("scale-2", OBJ + "scale = [1, 2]\n", "object.0", "scale", "[sx, sy, sz]"),
    _case("scale-string", OBJ + "scale = 'big'\n", "object.0", "scale", "number"),
    _case("crease-181", OBJ + "crease_angle = 181\n", "object.0", "crease_angle", "0..180"),
    _case("crease-negative", OBJ + "crease_angle = -1\n", "object.0", "crease_angle", "0..180"),
    _case("unknown-preset", OBJ + "material = 'gld'\n", "object.0", "material", 'did you mean "gold"'),
    _case("unknown-preset-lists", OBJ + "material = 'platinum'\n", "object.0", "material",
          "polished_silver"),
    _case("material-number", OBJ + "material = 3\n", "object.0", "material", "inline table"),
    _case("inline-unknown-preset", OBJ + "material = { preset = 'platinum' }\n", "object.0.material",
          "preset", "black_plastic"),
    _case("back-material-name", OBJ + "back_material = 'other'\n", "object.0", "back_material",
          '"same"'),
    _case("back-material-number", OBJ + "back_material = 1\n", "object.0", "back_material",
          "inline table"),
    _case("back-material-inline", OBJ + "back_material = { shininess = 200 }\n",
          "object.0.back_material", "shininess", "0..128"),
    # meshes
    _case("mesh-typo", OBJ + "mesh = 'shpere'\n", "object.0", "mesh", 'did you mean "sphere"'),
    _case("mesh-extension", OBJ + "mesh = 'model.fbx'\n", "object.0", "mesh", ".obj"),
    _case("mesh-number", OBJ + "mesh = 3\n", "object.0", "mesh", "primitive"),
    _case("mesh-missing-file", OBJ + "mesh = 'meshes/missing.obj'\n", "object.0", "mesh",
          "meshes/missing.obj"),
    _case("mesh-no-primitive", OBJ + "mesh = { slices = 8 }\n", "object.0.mesh", "primitive", "missing"),
    _case("mesh-bad-primitive", OBJ + "mesh = { primitive = 'blob' }\n", "object.0.mesh", "primitive",
          '"teapot"'),
    _case("mesh-param-of-other-shape", OBJ + "mesh = { primitive = 'cube', radius = 1 }\n",
          "object.0.mesh", "radius", "size"),
    _case("sphere-slices-2", OBJ + "mesh = { primitive = 'sphere', slices = 2 }\n", "object.0.mesh",
          "slices", ">= 3"),
    _case("sphere-stacks-1", OBJ + "mesh = { primitive = 'sphere', stacks = 1 }\n", "object.0.mesh",
          "stacks", ">= 2"),
    _case("sphere-slices-float", OBJ + "mesh = { primitive = 'sphere', slices = 8.0 }\n",
          "object.0.mesh", "slices", "integer"),
    _case("sphere-radius-0", OBJ + "mesh = { primitive = 'sphere', radius = 0 }\n", "object.0.mesh",
          "radius", "> 0"),
    _case("cylinder-height", OBJ + "mesh = { primitive = 'cylinder', height = -1 }\n", "object.0.mesh",
          "height", "> 0"),
    _case("cylinder-stacks-0", OBJ + "mesh = { primitive = 'cylinder', stacks = 0 }\n",
          "object.0.mesh", "stacks", ">= 1"),
    _case("cone-base", OBJ + "mesh = { primitive = 'cone', base = 0 }\n", "object.0.mesh", "base", "> 0"),
    _case("cone-slices", OBJ + "mesh = { primitive = 'cone', slices = 2 }\n", "object.0.mesh", "slices",
          ">= 3"),
    _case("torus-sides", OBJ + "mesh = { primitive = 'torus', sides = 2 }\n", "object.0.mesh", "sides",
          ">= 3"),
    _case("torus-rings", OBJ + "mesh = { primitive = 'torus', rings = 2 }\n", "object.0.mesh", "rings",
          ">= 3"),
    _case("torus-inner", OBJ + "mesh = { primitive = 'torus', inner = -0.25 }\n", "object.0.mesh",
          "inner", "> 0"),
    _case("teapot-grid", OBJ + "mesh = { primitive = 'teapot', grid = 0 }\n", "object.0.mesh", "grid",
          ">= 1"),
    _case("teapot-size", OBJ + "mesh = { primitive = 'teapot', size = 0 }\n", "object.0.mesh", "size",
          "> 0"),
    _case("plane-divisions", OBJ + "mesh = { primitive = 'plane', divisions = 0 }\n", "object.0.mesh",
          "divisions", ">= 1"),
    _case("cube-size", OBJ + "mesh = { primitive = 'cube', size = -1 }\n", "object.0.mesh", "size",
          "> 0"),
]


@pytest.mark.parametrize("text, table, key, word", ERRORS)
def test_validation_error(tmp_path, text, table, key, word):
    with pytest.raises(SceneError) as caught:
        _load(tmp_path, text)
    error = caught.value
    message = str(error)
    assert (error.table, error.key) == (table, key)
    assert "scene.toml" in message
    assert (f"[{table}] {key}:" if table else f"(top level) {key}:") in message
    assert word in message
    assert "\n" not in message


def test_effect_keys_and_their_defaults(tmp_path):
    scene = _load(tmp_path, "[render]\nshadows = false\n[[light]]\ncast_shadows = false\n"
                            "[[object]]\ntexture = ''\nmaterial = { diffuse = [1, 1, 1, 1] }\n")
    assert scene.render.shadows is False and scene.lights[0].cast_shadows is False
    assert scene.objects[0].texture == "" and scene.objects[0].material.alpha == 1.0
    light = scene.lights[0]
    assert (light.shadow_map_size, light.shadow_softness, light.shadow_bias) == (1024, 1.0, 0.002)
    assert scene.light_model.separate_specular is False


def test_effect_keys_are_read(tmp_path):
    import imageio.v3 as iio

    (tmp_path / "maps").mkdir()
    iio.imwrite(tmp_path / "maps" / "wood.png", np.zeros((2, 3, 3), np.uint8))
    scene = _load(tmp_path, "[render]\nshadows = true\n[light_model]\nseparate_specular = true\n"
                            "[[light]]\ncast_shadows = true\nshadow_map_size = 512\nshadow_softness = 0\n"
                            "shadow_bias = 0.01\n[[object]]\ntexture = 'maps/wood.png'\n"
                            "texture_filter = 'nearest'\nmaterial = { diffuse = [1, 1, 1, 0.25] }\n"
                            "back_material = { diffuse = [1, 1, 1, 0] }\n")
    light, obj = scene.lights[0], scene.objects[0]
    assert scene.render.shadows and light.cast_shadows and scene.light_model.separate_specular
    assert (light.shadow_map_size, light.shadow_softness, light.shadow_bias) == (512, 0.0, 0.01)
    assert obj.texture == str(tmp_path / "maps" / "wood.png") and obj.texture_filter == "nearest"
    assert obj.material.alpha == 0.25 and obj.back_material.alpha == 0.0


def test_a_texture_that_is_not_an_image_names_the_key(tmp_path):
    (tmp_path / "notes.png").write_text("not an image", encoding="utf-8")
    with pytest.raises(SceneError) as caught:
        _load(tmp_path, OBJ + "texture = 'notes.png'\n")
    assert (caught.value.table, caught.value.key) == ("object.0", "texture")
    assert "notes.png" in str(caught.value) and "\n" not in str(caught.value)


def test_toml_syntax_error(tmp_path):
    with pytest.raises(SceneError) as caught:
        _load(tmp_path, "[render\nwidth = 3\n")
    assert (caught.value.table, caught.value.key) == ("", "")
    assert str(caught.value).startswith(str(tmp_path / "scene.toml") + ": (top level): invalid TOML: ")
    assert "line 1" in str(caught.value)


def test_not_utf8(tmp_path):
    path = tmp_path / "scene.toml"
    path.write_bytes(b"[[object]]\nmesh = '\xff'\n")
    with pytest.raises(SceneError, match="invalid TOML"):
        load_scene(path)


def test_missing_scene_file(tmp_path):
    with pytest.raises(SceneError) as caught:
        load_scene(tmp_path / "nowhere.toml")
    assert "nowhere.toml" in str(caught.value) and "No such file" in str(caught.value)


# --- what valid input becomes -------------------------------------------------

def test_no_light_table_means_no_lights(tmp_path):
    assert _load(tmp_path, OBJ).lights == ()


def test_later_lights_default_to_black(tmp_path):
    lights = _load(tmp_path, "[[light]]\n[[light]]\n[[light]]\nambient = [0.1, 0.1, 0.1]\n" + OBJ).lights
    assert (lights[0].diffuse, lights[0].specular) == ((1.0, 1.0, 1.0), (1.0, 1.0, 1.0))
    for light in lights[1:]:
        assert (light.diffuse, light.specular) == ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    assert lights[2].ambient == (0.1, 0.1, 0.1)


def test_later_light_keeps_given_colors_and_black_for_the_rest(tmp_path):
    lights = _load(tmp_path, "[[light]]\nspecular = [0, 0, 0]\n[[light]]\ndiffuse = [2, 1, 0]\n" + OBJ).lights
    assert (lights[0].diffuse, lights[0].specular) == ((1.0, 1.0, 1.0), (0.0, 0.0, 0.0))
    assert (lights[1].diffuse, lights[1].specular) == ((2.0, 1.0, 0.0), (0.0, 0.0, 0.0))


def test_eight_lights_are_allowed(tmp_path):
    assert len(_load(tmp_path, "[[light]]\n" * 8 + OBJ).lights) == 8


def test_ints_are_accepted_as_floats(tmp_path):
    scene = _load(tmp_path, "[render]\nbackground = [0, 1, 0]\n[camera]\nfov_y = 60\n" + OBJ)
    assert scene.camera.fov_y == 60.0 and type(scene.camera.fov_y) is float
    assert scene.render.background == (0.0, 1.0, 0.0)
    assert all(type(c) is float for c in scene.render.background)


def test_values_are_taken_from_the_file(tmp_path):
    scene = _load(tmp_path, """
[render]
width = 320
shading = "phong"
[camera]
projection = "ortho"
near = -1.0
far = 1
[[light]]
position = [1, 2, 3, 1]
spot_cutoff = 90
spot_exponent = 128
[[object]]
translate = [1, 2, 3]
rotate = [0, 90, 0]
front_face = "cw"
back_material = "gold"
""")
    assert (scene.render.width, scene.render.height, scene.render.shading) == (320, 480, "phong")
    assert (scene.camera.projection, scene.camera.near, scene.camera.far) == ("ortho", -1.0, 1.0)
    light = scene.lights[0]
    assert (light.position, light.spot_cutoff, light.spot_exponent) == ((1.0, 2.0, 3.0, 1.0), 90.0, 128.0)
    obj = scene.objects[0]
    assert (obj.translate, obj.rotate, obj.front_face) == ((1.0, 2.0, 3.0), (0.0, 90.0, 0.0), "cw")
    assert obj.back_material.name == "gold" and obj.back_material.shininess == 51.2


def test_local_light_at_origin_is_allowed(tmp_path):
    assert _load(tmp_path, "[[light]]\nposition = [0, 0, 0, 1]\n" + OBJ).lights[0].position == (0, 0, 0, 1)


@pytest.mark.parametrize("cutoff", [0, 45.5, 90, 180])
def test_spot_cutoff_accepted(tmp_path, cutoff):
    assert _load(tmp_path, f"[[light]]\nspot_cutoff = {cutoff}\n" + OBJ).lights[0].spot_cutoff == cutoff


@pytest.mark.parametrize("text, expected", [
    ("2", (2.0, 2.0, 2.0)),
    ("-0.5", (-0.5, -0.5, -0.5)),
    ("[1, -1, 2.5]", (1.0, -1.0, 2.5)),
])
def test_scale(tmp_path, text, expected):
    assert _load(tmp_path, OBJ + f"scale = {text}\n").objects[0].scale == expected


def test_back_material_same_is_none(tmp_path):
    assert _load(tmp_path, OBJ + "back_material = 'same'\n").objects[0].back_material is None


def test_primitive_table_fills_in_the_rest(tmp_path):
    mesh = _load(tmp_path, OBJ + "mesh = { primitive = 'sphere', slices = 64, radius = 2 }\n").objects[0].mesh
    assert mesh.primitive == "sphere" and mesh.path is None
    assert mesh.params == (("radius", 2.0), ("slices", 64), ("stacks", 16))
    assert type(mesh.param("radius")) is float


def test_torus_params(tmp_path):
    mesh = _load(tmp_path, OBJ + "mesh = { primitive = 'torus', rings = 8 }\n").objects[0].mesh
    assert mesh.params == (("inner", 0.25), ("outer", 1.0), ("rings", 8), ("sides", 16))


def test_error_names_the_right_object(tmp_path):
    with pytest.raises(SceneError, match=r"\[object\.1\] crease_angle:"):
        _load(tmp_path, OBJ + "[[object]]\ncrease_angle = 200\n" + OBJ)


# --- mesh files ---------------------------------------------------------------

def test_mesh_path_is_relative_to_the_scene_file(tmp_path, monkeypatch):
    mesh_file = tmp_path / "scenes" / "meshes" / "bunny.obj"
    mesh_file.parent.mkdir(parents=True)
    mesh_file.write_text("v 0 0 0\n")
    scene_file = _write(tmp_path, OBJ + "mesh = 'meshes/bunny.obj'\n", "scenes/scene.toml")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    mesh = load_scene(scene_file).objects[0].mesh
    assert mesh.primitive is None and mesh.params == ()
    assert mesh.path == mesh_file and mesh.path.is_absolute()


def test_relative_scene_path_and_parent_folder(tmp_path, monkeypatch):
    (tmp_path / "shared.PLY").write_text("ply\n")
    _write(tmp_path, OBJ + "mesh = '../shared.PLY'\n", "scenes/scene.toml")
    monkeypatch.chdir(tmp_path)
    mesh = load_scene(Path("scenes/scene.toml")).objects[0].mesh
    assert mesh.path == tmp_path / "shared.PLY"


def test_mesh_file_is_looked_for_beside_the_scene_not_the_cwd(tmp_path, monkeypatch):
    (tmp_path / "model.stl").write_text("solid\n")
    scene_file = _write(tmp_path, OBJ + "mesh = 'model.stl'\n", "scenes/scene.toml")
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SceneError, match=r"\[object\.0\] mesh: cannot read mesh file \"model.stl\""):
        load_scene(scene_file)


def test_mesh_directory_is_an_error(tmp_path):
    (tmp_path / "dir.obj").mkdir()
    with pytest.raises(SceneError, match=r"\[object\.0\] mesh: .*dir\.obj"):
        _load(tmp_path, OBJ + "mesh = 'dir.obj'\n")


def test_scene_from_dict_uses_base_dir_and_leaves_data_alone(tmp_path):
    (tmp_path / "a.off").write_text("OFF\n")
    data = {"object": [{"mesh": "a.off", "scale": [1, 2, 3]}], "light": [{}, {}]}
    before = copy.deepcopy(data)
    scene = scene_from_dict(data, "sweep.toml", tmp_path)
    assert data == before
    assert scene.objects[0].mesh.path == tmp_path / "a.off"
    assert scene.objects[0].scale == (1.0, 2.0, 3.0)
    assert scene.lights[1].diffuse == (0.0, 0.0, 0.0)
    assert scene.source == "sweep.toml"


def test_scene_from_dict_errors_name_the_source(tmp_path):
    with pytest.raises(SceneError, match=r"^sweep\.toml\[3\]: \[camera\] far:"):
        scene_from_dict({"camera": {"far": 0.01}, "object": [{}]}, "sweep.toml[3]", tmp_path)


def test_scene_notes_document_the_added_keys_with_their_defaults(tmp_path):
    import re
    import tomllib

    notes = (Path(__file__).resolve().parents[2] / "docs" / "scene-notes.md").read_text(encoding="utf-8")
    (block,) = [b for b in re.findall(r"```toml\n(.*?)```", notes, flags=re.S) if "shadow_map_size" in b]
    documented = tomllib.loads(block)
    scene = _load(tmp_path, "[[light]]\n" + OBJ)
    for key, value in documented["light_model"].items():
        assert getattr(scene.light_model, key) == value, key
    for key, value in documented["light"][0].items():
        assert getattr(scene.lights[0], key) == value, key
    for key, value in documented["render"].items():
        assert getattr(scene.render, key) == value, key
    for key, value in documented["object"][0].items():
        assert getattr(scene.objects[0], key) == value, key
