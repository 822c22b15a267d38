"""A studio scene for a mesh file: what `scanshade render MODEL` draws.

The direct mode is a generated scene, not a second renderer: studio_dict
builds the TOML document a user could have written (--print-scene prints
it), and the loader reads it like any other. The model is framed by a
fitted camera ([camera] fit) from a three-quarter view, lit by three
lights fixed to the camera (a key, a fill and a dim rim), so that every
view reads the same way, in Phong with 4 samples a pixel on a dark neutral
background. Each part
of the file is drawn with its own material, texture, colors and alpha
(file_materials = true); a part the file gives no material is NEUTRAL.
"""

from __future__ import annotations

import math
from pathlib import Path

from ..errors import MeshFileError, SceneError
from .load import MESH_EXTENSIONS, is_mesh_file, scene_from_dict
from .model import Scene

VIEW = (35.0, 25.0)                 # azimuth and elevation in degrees, from the model's front
BACKGROUND = (0.16, 0.16, 0.17)
SIZE = (640, 480)
SAMPLES = 4                          # anti-aliased: OpenGL's 4-sample pattern
# The material of a part its file gives none: a light grey with a soft highlight.
NEUTRAL = {"diffuse": [0.7, 0.7, 0.7], "specular": [0.25, 0.25, 0.25], "shininess": 32.0}
UPS = {"+x": (1.0, 0.0, 0.0), "-x": (-1.0, 0.0, 0.0), "+y": (0.0, 1.0, 0.0), "-y": (0.0, -1.0, 0.0),
       "+z": (0.0, 0.0, 1.0), "-z": (0.0, 0.0, -1.0)}
# Directional lights in eye space (x right, y up, z toward the viewer).
LIGHTS = (
    {"space": "eye", "position": [0.45, 0.55, 0.7, 0.0], "diffuse": [0.8, 0.8, 0.78], "specular": [0.6, 0.6, 0.6]},
    {"space": "eye", "position": [-0.7, 0.1, 0.7, 0.0], "diffuse": [0.32, 0.33, 0.36], "specular": [0.0, 0.0, 0.0]},
    {"space": "eye", "position": [0.0, 0.6, -0.8, 0.0], "diffuse": [0.25, 0.25, 0.25], "specular": [0.2, 0.2, 0.2]},
)


def studio_dict(model: str, *, view=VIEW, up: str = "+y", material: str | None = None,
                background=BACKGROUND, size=SIZE, shading: str = "phong", samples: int = SAMPLES) -> dict:
    """The studio scene for mesh file `model` (a path as given: relative paths are the caller's)."""
    obj = {"mesh": str(model), "vertex_colors": True}
    if material is not None:   # one material for every part
        obj["material"] = material
    else:
        obj["material"] = dict(NEUTRAL)
        obj["file_materials"] = True
    return {
        "render": {"width": size[0], "height": size[1], "shading": shading, "background": list(background),
                   "samples": samples},
        "camera": {"fit": True, "azimuth": float(view[0]), "elevation": float(view[1]), "up": list(UPS[up]),
                   "fov_y": 30.0},
        "light_model": {"ambient": [0.12, 0.12, 0.12], "two_side": True, "separate_specular": True},
        "light": [dict(light) for light in LIGHTS],
        "object": [obj],
    }


def studio(model, **keys) -> Scene:
    """The studio scene of mesh file `model`, loaded (keys: studio_dict's); relative to the current folder.

        >>> scanshade.render(scanshade.studio("bunny.obj"))

    A file that is no mesh file, or cannot be opened, is a MeshFileError naming only it.
    """
    if not is_mesh_file(model):
        raise MeshFileError(str(model), f"not a mesh file (expected {' '.join(MESH_EXTENSIONS)}, or another "
                                        "format trimesh reads meshes from)")
    try:
        return scene_from_dict(studio_dict(str(model), **keys), str(model), Path.cwd())
    except SceneError as error:
        if (error.table, error.key) != ("object.0", "mesh"):
            raise
        raise MeshFileError(str(model), error.message) from None


def to_toml(data: dict) -> str:
    """A scene document as TOML: tables of scalars and lists, arrays of tables ([[light]], [[object]])."""
    lines = []
    for name, value in data.items():
        if isinstance(value, list):
            for table in value:
                lines += ["", f"[[{name}]]"] + [f"{k} = {_value(v)}" for k, v in table.items()]
        else:
            lines += ["", f"[{name}]"] + [f"{k} = {_value(v)}" for k, v in value.items()]
    return "\n".join(lines).lstrip("\n") + "\n"


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else str(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):   # an inline table, on one line as TOML 1.0 wants it
        return "{ " + ", ".join(f"{k} = {_value(x)}" for k, x in v.items()) + " }"
    return str(v)
