"""Hard case 8 (scenes): random valid scene files render; random invalid ones are refused by name.

Valid scenes (every shading mode, lights of every kind, primitives with
small parameters, random cameras, cull and winding) render to a frame with
every pixel finite and in 0..1, through the general lighting path so that
random lights never compile a kernel variant of their own. The viewer and
specular choices, which are part of a variant, stay at their defaults here
(one variant for the whole file; tests/shading holds them against the
equation); the invalid scenes below fuzz their keys. Invalid scenes
(one key made wrong: a type, a range, an unknown key or table, a rule
across keys) always give exit status 2 from `scanshade render` and one line
on stderr naming the table and the key, and never a traceback.
"""

import json
import math

import numpy as np
from click.testing import CliRunner
from hypothesis import assume, given, strategies as st

from robusthelp import assert_finite_in_range, examples, render
from robusthelp import one_thread  # noqa: F401  (autouse: the module's kernels on one thread)

from scanshade.cli import main
from scanshade.scene.load import load_scene

MODES = ["wireframe", "hidden-line", "unlit", "flat", "gouraud", "phong"]
PRESETS = ["default", "black_plastic", "brass", "bronze", "chrome", "copper", "gold", "pewter", "silver",
           "polished_silver"]


# --- TOML out -----------------------------------------------------------------------

def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else "-inf" if v == -math.inf else repr(v))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(v)


def toml_text(data):
    lines = []
    for name, table in data.items():
        if isinstance(table, list):
            for item in table:
                lines.append(f"[[{name}]]")
                lines += [f"{k} = {toml_value(v)}" for k, v in item.items()]
        elif isinstance(table, dict):
            lines.append(f"[{name}]")
            lines += [f"{k} = {toml_value(v)}" for k, v in table.items()]
        else:
            lines.insert(0, f"{name} = {toml_value(table)}")
    return "\n".join(lines) + "\n"


# --- valid scenes ---------------------------------------------------------------------

unit = st.floats(0.0, 1.0)
color = st.lists(unit, min_size=3, max_size=3)
bright = st.lists(st.floats(0.0, 4.0), min_size=3, max_size=3)
coord = st.floats(-3.0, 3.0)
vec3 = st.lists(coord, min_size=3, max_size=3)

primitives = st.one_of(
    st.just("cube"),
    st.builds(lambda s, t: {"primitive": "sphere", "slices": s, "stacks": t}, st.integers(3, 8), st.integers(2, 6)),
    st.builds(lambda s, k: {"primitive": s, "slices": k, "stacks": 1}, st.sampled_from(["cylinder", "cone"]),
              st.integers(3, 8)),
    st.builds(lambda a, b: {"primitive": "torus", "sides": a, "rings": b}, st.integers(3, 6), st.integers(3, 8)),
    st.builds(lambda d: {"primitive": "plane", "divisions": d, "size": 2.0}, st.integers(1, 3)),
    st.just({"primitive": "teapot", "grid": 1}),
)

materials = st.one_of(
    st.sampled_from(PRESETS),
    st.fixed_dictionaries({}, optional={"preset": st.sampled_from(PRESETS), "ambient": color, "diffuse": color,
                                        "specular": color, "emission": color, "shininess": st.floats(0.0, 128.0)}))


@st.composite
def lights(draw):
    light = {"position": draw(st.one_of(
        st.builds(lambda p: [*p, 1.0], vec3),
        st.builds(lambda p: [*p, 0.0], vec3.filter(any))))}
    light |= draw(st.fixed_dictionaries({}, optional={
        "space": st.sampled_from(["world", "eye"]), "ambient": color, "diffuse": bright, "specular": bright,
        "attenuation": st.lists(st.floats(0.0, 2.0), min_size=3, max_size=3).filter(any),
        "spot_exponent": st.sampled_from([0.0, 1.0, 12.5, 128.0])}))
    if draw(st.booleans()):
        light["spot_cutoff"] = draw(st.one_of(st.sampled_from([0.0, 90.0]), st.floats(0.0, 90.0)))
        light["spot_direction"] = draw(vec3.filter(any))
    return light


@st.composite
def valid_scenes(draw):
    eye_dir = draw(vec3.filter(lambda v: np.linalg.norm(v) > 0.1))
    eye = (np.array(eye_dir) / np.linalg.norm(eye_dir) * draw(st.floats(1.0, 8.0))).tolist()
    up = draw(vec3.filter(lambda u: np.linalg.norm(np.cross(u, eye)) > 1e-3 * np.linalg.norm(u) * np.linalg.norm(eye)))
    near = draw(st.floats(1e-3, 1.0))
    data = {
        "render": {"width": draw(st.integers(1, 24)), "height": draw(st.integers(1, 24)),
                   "shading": draw(st.sampled_from(MODES)), "specular": "blinn",
                   "interpolation": draw(st.sampled_from(["perspective", "screen"])),
                   "flat_at": draw(st.sampled_from(["provoking_vertex", "centroid"])),
                   "cull": draw(st.sampled_from(["none", "back", "front"])), "background": draw(color)},
        "camera": {"eye": eye, "target": [0.0, 0.0, 0.0], "up": up,
                   "projection": draw(st.sampled_from(["perspective", "ortho"])),
                   "fov_y": draw(st.floats(1.0, 179.0)), "near": near,
                   "far": near * draw(st.sampled_from([10.0, 1e3, 1e6]))},
        "light_model": {"ambient": draw(color), "local_viewer": False, "two_side": draw(st.booleans())},
        "light": draw(st.lists(lights(), max_size=3)),
        "object": [draw(st.fixed_dictionaries(
            {"mesh": primitives},
            optional={"material": materials, "back_material": materials, "translate": vec3,
                      "rotate": st.lists(st.floats(-360.0, 360.0), min_size=3, max_size=3),
                      "scale": st.one_of(st.floats(0.1, 3.0), st.lists(st.sampled_from([-2.0, -0.5, 0.3, 1.0, 1.7]),
                                                                        min_size=3, max_size=3)),
                      "smooth": st.booleans(), "crease_angle": st.floats(0.0, 180.0),
                      "front_face": st.sampled_from(["ccw", "cw"])}))
            for _ in range(draw(st.integers(1, 2)))],
    }
    return data


@examples(60)
@given(data=valid_scenes())
def test_random_valid_scenes_render_finite_frames(tmp_path_factory, data):
    path = tmp_path_factory.mktemp("scene") / "scene.toml"
    path.write_text(toml_text(data))
    scene = load_scene(path)
    img = render(scene)
    assert img.shape == (data["render"]["height"], data["render"]["width"], 3)
    assert_finite_in_range(img, 0.0, 1.0)


def test_a_few_valid_scenes_through_the_command_line(tmp_path):
    # Modes without lighting: the command line picks the scene's own kernel variant (its
    # plan), which the general-path renders above would not share.
    scenes = [
        {"render": {"shading": "unlit"}, "object": [{"mesh": "cube"}]},
        {"render": {"width": 9, "height": 7, "shading": "hidden-line"},
         "object": [{"mesh": {"primitive": "sphere", "slices": 5, "stacks": 3}}]},
        {"render": {"width": 5, "height": 5, "shading": "wireframe"}, "object": [{"mesh": "teapot"}]},
    ]
    for i, data in enumerate(scenes):
        path = tmp_path / f"s{i}.toml"
        path.write_text(toml_text(data))
        result = CliRunner().invoke(main, ["render", str(path), "-o", str(tmp_path / f"s{i}.png"),
                                           "--size", "12x10"])
        assert result.exit_code == 0, (result.output, result.exception)


# --- invalid scenes -------------------------------------------------------------------

BASE = {"render": {"width": 8, "height": 6},
        "camera": {"eye": [0.0, 0.0, 5.0]},
        "light_model": {"ambient": [0.2, 0.2, 0.2]},
        "light": [{"position": [1.0, 1.0, 1.0, 0.0]}, {"position": [0.0, 2.0, 0.0, 1.0]}],
        "object": [{"mesh": "cube", "material": {"preset": "gold"}}, {"mesh": {"primitive": "sphere"}}]}

# (table path in BASE, key, bad values): each one alone makes the scene invalid.
BAD = [
    ("render", "width", [0, 16385, -3, 1.5, "640", True, math.nan]),
    ("render", "height", [0, 100000, [1]]),
    ("render", "background", [[-0.1, 0.0, 0.0], [0.0, 0.0], [math.nan, 0.0, 0.0], "black", [0.0, math.inf, 0.0]]),
    ("render", "shading", ["gourand", "", 3, "PHONG"]),
    ("render", "specular", ["phongg"]),
    ("render", "cull", ["both", True]),
    ("render", "interpolation", ["linear"]),
    ("render", "flat_at", ["center"]),
    ("render", "line_color", [[2.0, -1.0, 0.0]]),
    ("camera", "fov_y", [0.0, 180.0, -10.0, 1e9, "wide"]),
    ("camera", "near", [0.0, -1.0]),
    ("camera", "far", [0.05, -100.0]),
    ("camera", "projection", ["orthographic"]),
    ("camera", "ortho", [[1.0, 1.0, -1.0, 1.0], [0.0, 1.0, 0.0]]),
    ("camera", "target", [[0.0, 0.0, 5.0]]),
    ("camera", "up", [[0.0, 0.0, 1.0], [0.0, 0.0, 0.0]]),
    ("light_model", "local_viewer", [1, "yes"]),
    ("light_model", "ambient", [[0.1, -0.2, 0.0]]),
    ("light.1", "position", [[0.0, 0.0, 0.0, 0.0], [1.0, 2.0, 3.0, 0.5], [1.0, 2.0, 3.0]]),
    ("light.1", "spot_cutoff", [90.5, -1.0, 179.0, 360.0]),
    ("light.1", "spot_exponent", [128.5, -0.1]),
    ("light.1", "attenuation", [[0.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [1.0, 2.0]]),
    ("light.1", "space", ["object"]),
    ("light.0", "diffuse", [[1.0, 1.0, -1.0]]),
    ("object.0", "scale", [0.0, [1.0, 0.0, 1.0], "big"]),
    ("object.0", "crease_angle", [181.0, -1.0]),
    ("object.0", "front_face", ["clockwise"]),
    ("object.0", "mesh", ["dodecahedron", "missing.obj", 5]),
    ("object.1", "smooth", ["true"]),
    ("object.0.material", "shininess", [129.0, -1.0]),
    ("object.0.material", "preset", ["platinum"]),
    ("object.0.material", "specular", [[0.0, 0.0, -0.5]]),
    ("object.1.mesh", "slices", [2, 0, 3.5]),
    ("object.1.mesh", "radius", [0.0, -1.0]),
]


def table_at(data, path):
    """The table BASE's dotted path names (arrays indexed from 0), inside data."""
    node = data
    for part in path.split("."):
        node = node[int(part)] if part.isdigit() else node[part]
    return node


mutations = st.one_of(
    st.sampled_from(BAD).flatmap(lambda b: st.tuples(st.just(b[0]), st.just(b[1]), st.sampled_from(b[2]))),
    st.tuples(st.sampled_from(["render", "camera", "light_model", "light.0", "object.1", "object.0.material"]),
              st.sampled_from(["colour", "widht", "fov", "shinyness", "Eye", "x"]), st.just("unknown")),
)


@examples(80)
@given(mutation=mutations)
def test_random_invalid_scenes_exit_2_naming_the_key(tmp_path_factory, mutation):
    table, key, value = mutation
    data = json.loads(json.dumps(BASE))
    if value == "unknown":
        value = 1.0
        assume(key not in table_at(data, table))
    if table == "object.1.mesh":
        data["object"][1]["mesh"] = {"primitive": "sphere"}
    table_at(data, table)[key] = value
    folder = tmp_path_factory.mktemp("bad")
    path = folder / "bad.toml"
    path.write_text(toml_text(data))
    result = CliRunner().invoke(main, ["render", str(path), "-o", str(folder / "out.png")])
    assert result.exit_code == 2, (result.output, result.exception)
    assert isinstance(result.exception, SystemExit) and "Traceback" not in result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, lines
    assert f"[{table}] {key}" in lines[0], lines[0]
    assert not (folder / "out.png").exists()


@examples(20)
@given(name=st.sampled_from(["renderer", "lights", "objects", "camera2", "Render"]),
       broken=st.sampled_from(["", "[[object]]\nmesh = ", "width = = 3", "[render\n"]))
def test_unknown_tables_and_broken_toml_exit_2(tmp_path_factory, name, broken):
    folder = tmp_path_factory.mktemp("bad")
    for i, text in enumerate([toml_text(BASE) + f"[{name}]\nx = 1\n", toml_text(BASE) + broken,
                              toml_text({"render": BASE["render"]}), toml_text(dict(BASE, light=BASE["light"] * 5))]):
        if text == toml_text(BASE):
            continue
        path = folder / f"bad{i}.toml"
        path.write_text(text)
        result = CliRunner().invoke(main, ["render", str(path), "-o", str(folder / "out.png")])
        assert result.exit_code == 2, (text, result.output, result.exception)
        line = result.stderr.strip()
        assert "\n" not in line and "Traceback" not in result.output
        expected = {0: f"(top level) {name}", 1: "invalid TOML", 2: "(top level) object", 3: "(top level) light"}[i]
        assert expected in line, line
