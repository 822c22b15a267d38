"""The loader's defaults are the contract's.

docs/scene-format.md is the contract; its first ```toml block spells out
every key with its default. These tests read the defaults from the docs
themselves, so changing a default in the model or the loader, or in the
docs alone, fails here instead of silently changing pictures.
"""

from __future__ import annotations

import re
import tomllib
from dataclasses import fields, replace
from pathlib import Path

import pytest

from scanshade.errors import SceneError
from scanshade.scene.load import load_scene, scene_from_dict
from scanshade.scene.materials import PRESETS
from scanshade.scene.model import Camera, Light, LightModel, Object, Render

CHECKOUT = Path(__file__).resolve().parents[2]
DOCS = CHECKOUT / "docs" / "scene-format.md"
SHARED = CHECKOUT.parent / "shared" / "scene-format.md"

DOC_TEXT = DOCS.read_text(encoding="utf-8")
TOML_BLOCKS = re.findall(r"```toml\n(.*?)```", DOC_TEXT, flags=re.S)
DOC_SCENE = tomllib.loads(TOML_BLOCKS[0])


def _primitive_table() -> dict[str, dict[str, float | int]]:
    """The built-in primitives table of the docs: name -> {parameter: default}."""
    rows = re.findall(r"^\| `(\w+)` \| (.*?) \|", DOC_TEXT, flags=re.M)
    return {
        name: {key: tomllib.loads(f"v = {value}")["v"]
               for key, value in re.findall(r"`(\w+) = ([-\d.]+)`", params)}
        for name, params in rows
    }


DOC_PRIMITIVES = _primitive_table()
MINIMUMS = re.findall(r"`(\w+) = [\d.]+` \(>= (\d+)\)", DOC_TEXT)


def _load(tmp_path: Path, text: str):
    path = tmp_path / "scene.toml"
    path.write_text(text, encoding="utf-8")
    return load_scene(path)


@pytest.fixture
def empty_scene(tmp_path):
    return _load(tmp_path, "[[light]]\n[[object]]\n")


def test_docs_blocks_were_found():
    assert set(DOC_SCENE) == {"render", "camera", "light_model", "light", "object"}
    assert len(DOC_SCENE["light"]) == 1 and len(DOC_SCENE["object"]) == 1
    assert set(DOC_PRIMITIVES) == {"teapot", "sphere", "cube", "plane", "cylinder", "cone", "torus"}


def test_docs_copy_is_the_shared_contract():
    if not SHARED.exists():
        pytest.skip("the shared contract is not next to this checkout; nothing to compare with")
    assert DOCS.read_bytes() == SHARED.read_bytes()


def test_documented_scene_equals_the_empty_scene(tmp_path, empty_scene):
    documented = _load(tmp_path, TOML_BLOCKS[0])
    assert documented.render == empty_scene.render
    assert documented.camera == empty_scene.camera
    assert documented.light_model == empty_scene.light_model
    assert documented.lights == empty_scene.lights
    assert documented.objects == empty_scene.objects


def _expected(key: str, value):
    """A documented TOML value as the model holds it."""
    if key == "mesh":
        return value, tuple(sorted(DOC_PRIMITIVES[value].items()))
    if key == "material":
        return PRESETS[value]
    if key == "back_material":
        assert value == "same"
        return None
    if key == "scale":
        return (float(value),) * 3
    if isinstance(value, list):
        return tuple(float(x) for x in value)
    return value


def _documented_keys():
    for table in ("render", "camera", "light_model"):
        for key, value in DOC_SCENE[table].items():
            yield pytest.param(table, key, value, id=f"{table}.{key}")
    for table in ("light", "object"):
        for key, value in DOC_SCENE[table][0].items():
            yield pytest.param(table, key, value, id=f"{table}.0.{key}")


@pytest.mark.parametrize("table, key, value", list(_documented_keys()))
def test_each_documented_default(empty_scene, table, key, value):
    holder = {"light": empty_scene.lights[0], "object": empty_scene.objects[0]}.get(table)
    actual = getattr(holder if holder is not None else getattr(empty_scene, table), key)
    if key == "mesh":
        actual = actual.primitive, actual.params
    expected = _expected(key, value)
    assert actual == expected
    assert type(actual) is type(expected)


@pytest.mark.parametrize("cls, table", [
    (Render, DOC_SCENE["render"]), (Camera, DOC_SCENE["camera"]),
    (LightModel, DOC_SCENE["light_model"]), (Light, DOC_SCENE["light"][0]),
    (Object, DOC_SCENE["object"][0]),
], ids=["render", "camera", "light_model", "light", "object"])
def test_model_has_every_documented_key(cls, table):
    assert set(table) <= {f.name for f in fields(cls)}


@pytest.mark.parametrize("name", sorted(DOC_PRIMITIVES))
def test_primitive_defaults(tmp_path, name):
    mesh = _load(tmp_path, f'[[object]]\nmesh = "{name}"\n').objects[0].mesh
    assert mesh.primitive == name and mesh.path is None
    assert dict(mesh.params) == DOC_PRIMITIVES[name]
    assert {k: type(v) for k, v in mesh.params} == {k: type(v) for k, v in DOC_PRIMITIVES[name].items()}


@pytest.mark.parametrize("param, minimum", MINIMUMS)
def test_documented_minimums(param, minimum):
    table = {"primitive": "sphere", param: int(minimum)}
    scene = scene_from_dict({"object": [{"mesh": table}]}, "s.toml", Path("."))
    assert scene.objects[0].mesh.param(param) == int(minimum)
    with pytest.raises(SceneError, match=param):
        scene_from_dict({"object": [{"mesh": dict(table, **{param: int(minimum) - 1})}]}, "s.toml", Path("."))


def test_documented_inline_material_is_the_default_preset(tmp_path):
    # The docs wrap the inline table for reading; TOML 1.0 wants it on one line.
    material = tomllib.loads(" ".join(TOML_BLOCKS[1].split()))["material"]
    scene = scene_from_dict({"object": [{"material": material}]}, "s.toml", tmp_path)
    assert replace(scene.objects[0].material, name="default") == PRESETS["default"]
