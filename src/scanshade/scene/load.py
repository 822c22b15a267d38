"""Reading a scene file (docs/scene-format.md) into the objects of ``model``.

The loader is the only place that validates: the model and the kernels
trust what they get. So every mistake in a scene surfaces here, at load
time, as one line naming the file, the table and the key and saying what
was expected, rather than as a wrong picture or a traceback from deep
inside a kernel.

Each table is a spec, key -> check; a check turns a TOML value into the
model's type or raises. Only the keys a table has are checked; the rest
keep the model's dataclass defaults, which are the contract's (a test
holds the two together), so a default is written down in one place only.
What no single key can decide (eye != target, far > near) is a rule run
on the finished object.
"""

from __future__ import annotations

import difflib
import json
import math
import numbers
import os
import tomllib
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Callable

from ..errors import SceneError
from .materials import PRESETS
from .model import SAMPLE_COUNTS, STEPPING_WAYS, Camera, Light, LightModel, Material, MeshSource, Object, Render, Scene

MAX_LIGHTS = 8  # GL_LIGHT0 .. GL_LIGHT7
MESH_EXTENSIONS = (".obj", ".ply", ".stl", ".off", ".glb", ".gltf")
_BLACK = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class _Where:
    """A place in the scene, so any check can say where it failed."""

    file: str
    base_dir: Path  # the scene file's folder: relative paths start here
    table: str = ""
    key: str = ""

    def at(self, key: str) -> _Where:
        return replace(self, key=key)

    def into(self, name: str | int | None = None) -> _Where:
        """The table held by ``name`` (by default the current key): object.2 -> object.2.mesh."""
        name = self.key if name is None else str(name)
        return replace(self, table=f"{self.table}.{name}" if self.table else name, key="")

    def error(self, message: str) -> SceneError:
        return SceneError(self.file, self.table, self.key, message)


Check = Callable[[Any, _Where], Any]


# --- messages ---------------------------------------------------------------

def _show(value: Any) -> str:
    """A value as the user wrote it (JSON is close enough to TOML), kept short."""
    text = json.dumps(value, default=str)
    return text if len(text) <= 60 else text[:57] + "..."


def _listing(choices) -> str:
    return ", ".join(json.dumps(choice) for choice in choices)


def _hint(word: Any, choices) -> str:
    close = difflib.get_close_matches(word, list(choices), n=1) if isinstance(word, str) else []
    return f" (did you mean {json.dumps(close[0])}?)" if close else ""


# --- checks of single values ------------------------------------------------

def _is_number(value: Any) -> bool:
    # bool is an int to Python, but `width = true` is a mistake, not a 1.
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)


def _number(expected: str, ok: Callable[[float], bool] = lambda x: True) -> Check:
    def check(value, where):
        if _is_number(value) and ok(float(value)):
            return float(value)
        raise where.error(f"expected {expected}, got {_show(value)}")
    return check


def _between(lo: float, hi: float) -> Check:
    return _number(f"a number in {lo:g}..{hi:g}", lambda x: lo <= x <= hi)


def _integer(lo: int, hi: int | None = None) -> Check:
    expected = f"an integer in {lo}..{hi}" if hi is not None else f"an integer >= {lo}"

    def check(value, where):
        if (isinstance(value, numbers.Integral) and not isinstance(value, bool)
                and lo <= value and (hi is None or value <= hi)):
            return int(value)
        raise where.error(f"expected {expected}, got {_show(value)}")
    return check


def _count_of(counts) -> Check:
    def check(value, where):
        if isinstance(value, numbers.Integral) and not isinstance(value, bool) and value in counts:
            return int(value)
        raise where.error(f"expected one of {', '.join(map(str, counts))}, got {_show(value)}")
    return check


def _boolean(value, where) -> bool:
    if isinstance(value, bool):
        return value
    raise where.error(f"expected true or false, got {_show(value)}")


def _choice(*options: str) -> Check:
    def check(value, where):
        if isinstance(value, str) and value in options:
            return value
        raise where.error(f"expected one of {_listing(options)}, got {_show(value)}{_hint(value, options)}")
    return check


def _vector(expected: str, sizes=(3,), ok=lambda v: True, scalar: bool = False) -> Check:
    """A list of numbers; ``scalar``: a lone number stands for all components."""
    def check(value, where):
        items = [value] * sizes[0] if scalar and _is_number(value) else value
        if (isinstance(items, (list, tuple)) and len(items) in sizes
                and all(_is_number(x) for x in items)):
            vector = tuple(float(x) for x in items)
            if ok(vector):
                return vector
        raise where.error(f"expected {expected}, got {_show(value)}")
    return check


_ANY = _number("a number")
_POSITIVE = _number("a number > 0", lambda x: x > 0)
_VEC3 = _vector("3 numbers [x, y, z]")
_COLOR = _vector("a color: 3 numbers >= 0 [r, g, b]", ok=lambda v: min(v) >= 0)
_RGBA = _vector("a color: 3 or 4 numbers >= 0 [r, g, b] or [r, g, b, alpha], alpha in 0..1",
                sizes=(3, 4), ok=lambda v: min(v) >= 0 and (len(v) == 3 or v[3] <= 1))


def _texture(value, where) -> str:
    """The image file, absolute; decoded now, so a bad image is reported with the scene."""
    if not isinstance(value, str):
        raise where.error(f"expected an image path (a string), got {_show(value)}")
    if not value:
        return value
    from scanshade.scene.images import read_image

    path = Path(os.path.abspath(where.base_dir / value))
    try:
        read_image(path)
    except (OSError, ValueError) as error:
        reason = getattr(error, "strerror", None) or str(error)
        raise where.error(f"cannot read texture {_show(value)} ({path}): {reason}") from None
    return str(path)


# --- materials --------------------------------------------------------------

_PRESET = _choice(*PRESETS)
_BACK_PRESET = _choice("same", *PRESETS)
_MATERIAL = {
    "preset": _PRESET,
    "ambient": _COLOR,
    "diffuse": _RGBA,
    "specular": _COLOR,
    "emission": _COLOR,
    "shininess": _between(0, 128),
}


def _material(value, where) -> Material:
    if isinstance(value, str):
        return PRESETS[_PRESET(value, where)]
    if isinstance(value, dict):
        return _inline_material(value, where.into())
    raise where.error(f"expected a preset name or an inline table {{ preset = ..., ... }}, got {_show(value)}")


def _inline_material(table: dict, where: _Where) -> Material:
    fields = _read_table(table, _MATERIAL, where)
    base = PRESETS[fields.pop("preset", "default")]
    if not fields:
        return base
    if "diffuse" in fields:
        rgba = fields["diffuse"]
        fields["diffuse"], fields["alpha"] = rgba[:3], rgba[3] if len(rgba) == 4 else base.alpha
    return replace(base, name="custom", **fields)


def _back_material(value, where) -> Material | None:
    # Checked against "same" + the presets first so a typo's message offers "same" too.
    if isinstance(value, str) and _BACK_PRESET(value, where) == "same":
        return None
    return _material(value, where)


# --- meshes -----------------------------------------------------------------

# GLUT's parameters with the contract's defaults; counts below GLUT's minimums
# give degenerate shapes, so they are refused here rather than drawn wrong.
_PRIMITIVES: dict[str, dict[str, tuple[float | int, Check]]] = {
    "teapot": {"size": (1.0, _POSITIVE), "grid": (7, _integer(1))},
    "sphere": {"radius": (1.0, _POSITIVE), "slices": (32, _integer(3)), "stacks": (16, _integer(2))},
    "cube": {"size": (1.0, _POSITIVE)},
    "plane": {"size": (1.0, _POSITIVE), "divisions": (1, _integer(1))},
    "cylinder": {"radius": (1.0, _POSITIVE), "height": (1.0, _POSITIVE),
                 "slices": (32, _integer(3)), "stacks": (1, _integer(1))},
    "cone": {"base": (1.0, _POSITIVE), "height": (1.0, _POSITIVE),
             "slices": (32, _integer(3)), "stacks": (1, _integer(1))},
    "torus": {"inner": (0.25, _POSITIVE), "outer": (1.0, _POSITIVE),
              "sides": (16, _integer(3)), "rings": (32, _integer(3))},
}
PRIMITIVES = tuple(_PRIMITIVES)
_PRIMITIVE = _choice(*PRIMITIVES)

# A primitive's triangles at most: a sphere of slices = stacks = 3000 has 18 million, and its
# arrays take about 2 GB before a frame is drawn. Past it the scene is refused before anything
# is built (the product of counts as given could not be allocated at all).
MAX_PRIMITIVE_TRIANGLES = 20_000_000


def primitive_triangles(name: str, params: dict) -> int:
    """How many triangles primitive `name` builds with `params` (its defaults filled in), at most."""
    p = {key: default for key, (default, _) in _PRIMITIVES[name].items()} | dict(params)
    if name == "teapot":
        return 32 * 2 * p["grid"] ** 2   # 32 Bezier patches of grid x grid quads
    if name == "sphere":
        return 2 * p["slices"] * p["stacks"]
    if name == "plane":
        return 2 * p["divisions"] ** 2
    if name in ("cylinder", "cone"):
        return 2 * p["slices"] * p["stacks"] + 2 * p["slices"]
    if name == "torus":
        return 2 * p["sides"] * p["rings"]
    return 12   # the cube


def too_many_triangles(name: str, params: dict) -> str | None:
    """Why primitive `name` with `params` is refused (one line with the numbers), or None."""
    n = primitive_triangles(name, params)
    if n <= MAX_PRIMITIVE_TRIANGLES:
        return None
    given = ", ".join(f"{key} = {value}" for key, value in params.items())
    return (f"{name} with {given} would make {n:,} triangles, more than the {MAX_PRIMITIVE_TRIANGLES:,} "
            f"a primitive may have")


def _mesh(value, where) -> MeshSource:
    if isinstance(value, dict):
        return _primitive_table(value, where.into())
    if isinstance(value, str) and value in _PRIMITIVES:
        return _primitive(value, {})
    if isinstance(value, str) and is_mesh_file(value):
        return MeshSource(primitive=None, path=_mesh_file(value, where))
    raise where.error(
        f"expected a built-in primitive ({', '.join(PRIMITIVES)}), a mesh file "
        f"({' '.join(MESH_EXTENSIONS)}) or a primitive table, got {_show(value)}{_hint(value, PRIMITIVES)}")


def is_mesh_file(name) -> bool:
    """Whether a file of this name is a mesh file: one of MESH_EXTENSIONS, or another format this
    install of trimesh reads meshes from (it is asked only for a name that is neither)."""
    suffix = Path(name).suffix.lower()
    if suffix in MESH_EXTENSIONS:
        return True
    if not suffix or suffix == ".toml":
        return False
    try:
        from trimesh.exchange.load import mesh_formats
    except ImportError:
        return False
    return suffix[1:] in mesh_formats()


def _primitive(name: str, given: dict) -> MeshSource:
    # Every parameter filled in, so the mesh builder and caches see one spelling per shape.
    params = {key: default for key, (default, _) in _PRIMITIVES[name].items()} | given
    return MeshSource(primitive=name, params=tuple(sorted(params.items())))


def _primitive_table(table: dict, where: _Where) -> MeshSource:
    if "primitive" not in table:
        raise where.at("primitive").error(f"missing; expected one of {_listing(PRIMITIVES)}")
    name = _PRIMITIVE(table["primitive"], where.at("primitive"))
    spec = {"primitive": _PRIMITIVE} | {key: check for key, (_, check) in _PRIMITIVES[name].items()}
    given = _read_table(table, spec, where)
    del given["primitive"]
    refused = too_many_triangles(name, given)
    if refused:
        raise where.error(refused)
    return _primitive(name, given)


def _mesh_file(name: str, where: _Where) -> Path:
    # Opened now so a wrong path is reported with the scene, not after a long setup.
    # abspath, not resolve: a symlink keeps the name (and extension) it was given.
    path = Path(os.path.abspath(where.base_dir / name))
    try:
        path.open("rb").close()
    except OSError as error:
        reason = error.strerror or str(error)
        raise where.error(f"cannot read mesh file {_show(name)} ({path}): {reason}") from None
    return path


# --- tables -----------------------------------------------------------------

_RENDER = {
    "width": _integer(1, 16384),
    "height": _integer(1, 16384),
    "background": _COLOR,
    "shading": _choice("wireframe", "hidden-line", "unlit", "flat", "gouraud", "phong"),
    "specular": _choice("blinn", "phong"),
    "interpolation": _choice("perspective", "screen"),
    "flat_at": _choice("provoking_vertex", "centroid"),
    "cull": _choice("none", "back", "front"),
    "shadows": _boolean,
    "line_color": _COLOR,
    "stepping": _choice(*STEPPING_WAYS),
    "samples": _count_of(SAMPLE_COUNTS),
    "alpha": _boolean,
}

_CAMERA = {
    "eye": _VEC3,
    "target": _VEC3,
    "up": _VEC3,
    "projection": _choice("perspective", "ortho"),
    "fov_y": _number("a number of degrees in (0, 180), both excluded", lambda x: 0 < x < 180),
    "ortho": _vector("[left, right, bottom, top] with left != right and bottom != top",
                     sizes=(4,), ok=lambda o: o[0] != o[1] and o[2] != o[3]),
    "near": _ANY,
    "far": _ANY,
    "fit": _boolean,
    "azimuth": _ANY,
    "elevation": _number("a number of degrees in (-90, 90), both excluded (90 looks along up)",
                         lambda x: -90 < x < 90),
}

# Keys that fit = true sets itself, and what they may not be given with.
_FIT_SETS = ("near", "far")
_DIRECTION_KEYS = ("azimuth", "elevation")


def _check_fit_keys(table: dict, where: _Where) -> None:
    """A fitted camera's own keys, each refused with the key it collides with."""
    fit = table.get("fit") is True
    for key in _FIT_SETS:
        if fit and key in table:
            raise where.at(key).error(f"cannot be given with fit = true, which sets near and far itself")
    for key in _DIRECTION_KEYS:
        if key in table and not fit:
            raise where.at(key).error("is a fitted camera's view direction: give it with fit = true")
        if key in table and "eye" in table:
            raise where.at(key).error("cannot be given with eye: both set the direction the camera looks from")

_LIGHT_MODEL = {
    "ambient": _COLOR,
    "local_viewer": _boolean,
    "two_side": _boolean,
    "separate_specular": _boolean,
}

_LIGHT = {
    "position": _vector("[x, y, z, w] with w = 1 (a point) or w = 0 (a direction, x, y, z not all 0)",
                        sizes=(4,), ok=lambda p: p[3] == 1 or (p[3] == 0 and any(p[:3]))),
    "space": _choice("world", "eye"),
    "ambient": _COLOR,
    "diffuse": _COLOR,
    "specular": _COLOR,
    "spot_direction": _VEC3,
    "spot_cutoff": _number("0..90 degrees, or 180 (no spotlight)", lambda x: 0 <= x <= 90 or x == 180),
    "spot_exponent": _between(0, 128),
    "attenuation": _vector("3 numbers >= 0, not all 0 [k_c, k_l, k_q]",
                           ok=lambda v: min(v) >= 0 and any(v)),
    "cast_shadows": _boolean,
    "shadow_map_size": _integer(16, 8192),
    "shadow_softness": _between(0, 8),
    "shadow_bias": _between(0, 1),
}

_OBJECT = {
    "mesh": _mesh,
    "material": _material,
    "back_material": _back_material,
    "translate": _VEC3,
    "rotate": _VEC3,
    "scale": _vector("a non-zero number or [sx, sy, sz] with no component 0",
                     ok=lambda v: all(v), scalar=True),
    "smooth": _boolean,
    "crease_angle": _between(0, 180),
    "front_face": _choice("ccw", "cw"),
    "vertex_colors": _boolean,
    "texture": _texture,
    "texture_filter": _choice("nearest", "bilinear", "trilinear"),
    "file_materials": _boolean,
}

_TABLES = ("render", "camera", "light_model", "light", "object")


def _reject_unknown(table: dict, valid, where: _Where, what: str = "key") -> None:
    for key in table:
        if key not in valid:
            raise where.at(key).error(f"unknown {what}; expected one of {', '.join(valid)}{_hint(key, valid)}")


def _read_table(table: dict, spec: dict[str, Check], where: _Where) -> dict[str, Any]:
    """The keys the table has, checked and converted."""
    _reject_unknown(table, spec, where)
    return {key: spec[key](value, where.at(key)) for key, value in table.items()}


def _build(base, table: dict, spec: dict[str, Check], where: _Where, rules=()):
    built = replace(base, **_read_table(table, spec, where))
    for rule in rules:
        rule(built, where)
    return built


# --- rules across keys --------------------------------------------------------

def _cross(a, b) -> tuple[float, float, float]:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _camera(table: dict, where: _Where) -> Camera:
    _check_fit_keys(table, where)
    return _build(Camera(), table, _CAMERA, where, rules=(_check_camera,))


def _check_camera(camera: Camera, where: _Where) -> None:
    if camera.azimuth is not None or camera.elevation is not None:   # fit's direction, not eye's
        if not any(camera.up):
            raise where.at("up").error(f"expected up non-zero, got {_show(camera.up)}")
        return _check_depth_range(camera, where)
    forward = tuple(t - e for t, e in zip(camera.target, camera.eye))
    if not any(forward):
        raise where.at("target").error(f"expected target != eye, both are {_show(camera.eye)}")
    # gluLookAt builds its frame from cross(forward, up): it must not vanish.
    if math.hypot(*_cross(forward, camera.up)) <= 1e-12 * math.hypot(*forward) * math.hypot(*camera.up):
        raise where.at("up").error(f"expected up non-zero and not parallel to target - eye, got {_show(camera.up)}")
    _check_depth_range(camera, where)


def _check_depth_range(camera: Camera, where: _Where) -> None:
    if camera.projection == "perspective" and camera.near <= 0:
        raise where.at("near").error(f"expected near > 0 for a perspective projection, got {camera.near:g}")
    if camera.far <= camera.near:
        raise where.at("far").error(f"expected far > near = {camera.near:g}, got {camera.far:g}")


def _check_spot(light: Light, where: _Where) -> None:
    # Only a spotlight normalizes its direction; OpenGL ignores it otherwise.
    if light.spot_cutoff != 180 and not any(light.spot_direction):
        raise where.at("spot_direction").error("expected a non-zero direction for a spotlight (spot_cutoff < 180)")


# --- the scene --------------------------------------------------------------

def _section(data: dict, name: str, where: _Where) -> dict:
    table = data.get(name, {})
    if not isinstance(table, dict):
        raise where.at(name).error(f"expected a table [{name}], got {_show(table)}")
    return table


def _array(data: dict, name: str, where: _Where) -> list[dict]:
    tables = data.get(name, [])
    if isinstance(tables, (list, tuple)) and all(isinstance(t, dict) for t in tables):
        return list(tables)
    got = f"a single table [{name}]" if isinstance(tables, dict) else _show(tables)
    raise where.at(name).error(f"expected an array of tables [[{name}]], got {got}")


def _light(table: dict, index: int, where: _Where) -> Light:
    # OpenGL's initial state: only GL_LIGHT0 is white, GL_LIGHT1..7 start black.
    base = Light() if index == 0 else Light(diffuse=_BLACK, specular=_BLACK)
    return _build(base, table, _LIGHT, where, rules=(_check_spot,))


def _lights(data: dict, where: _Where) -> tuple[Light, ...]:
    tables = _array(data, "light", where)
    if len(tables) > MAX_LIGHTS:
        raise where.at("light").error(f"expected at most {MAX_LIGHTS} [[light]] tables, got {len(tables)}")
    return tuple(_light(t, i, where.into("light").into(i)) for i, t in enumerate(tables))


def _objects(data: dict, where: _Where) -> tuple[Object, ...]:
    tables = _array(data, "object", where)
    if not tables:
        raise where.at("object").error("expected at least one [[object]] table, got none")
    # The model's default mesh names its primitive only; the loader fills in its parameters.
    base = Object(mesh=_primitive(Object().mesh.primitive, {}))
    return tuple(_build(base, t, _OBJECT, where.into("object").into(i)) for i, t in enumerate(tables))


def scene_from_dict(data: dict, source: str, base_dir: Path) -> Scene:
    """The scene a parsed TOML document describes.

    ``source`` names the scene in messages; ``base_dir`` is where relative
    paths (mesh files, textures) start. ``data`` is not modified.
    """
    where = _Where(str(source), Path(base_dir))
    if not isinstance(data, dict):
        raise where.error(f"expected a table of tables, got {_show(data)}")
    _reject_unknown(data, _TABLES, where, what="table")
    return Scene(
        render=_build(Render(), _section(data, "render", where), _RENDER, where.into("render")),
        camera=_camera(_section(data, "camera", where), where.into("camera")),
        light_model=_build(LightModel(), _section(data, "light_model", where), _LIGHT_MODEL,
                           where.into("light_model")),
        lights=_lights(data, where),
        objects=_objects(data, where),
        path=Path(source),
    )


def load_scene(path: str | os.PathLike) -> Scene:
    """The scene in the TOML file ``path``; any problem is a SceneError."""
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8")
    except OSError as error:
        raise SceneError(str(path), "", "", f"cannot read the scene file: {error.strerror or error}") from None
    except UnicodeDecodeError:
        raise SceneError(str(path), "", "", "invalid TOML: the file is not UTF-8 text") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise SceneError(str(path), "", "", f"invalid TOML: {error}") from None
    return scene_from_dict(data, str(path), path.parent)
