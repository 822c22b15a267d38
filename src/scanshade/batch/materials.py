"""The material table on spheres: one scene per material, in the table's order.

Every material is shown the same way, so that the pictures differ only
by the material: one smooth sphere (poles up, as a globe) in front of a
dark background, a white key light at infinity up and to the left, a dim
fill light from the lower right with no highlight of its own, and
OpenGL's global ambient. Phong shading by default, as a highlight of
exponent 90 is a few pixels wide and Gouraud would miss it.

User materials come from a TOML file of ``[material.NAME]`` tables, each
an inline material of the scene format (``preset`` plus overrides), and
follow the presets.
"""

from __future__ import annotations

import copy
import re
import tomllib
from pathlib import Path

from scanshade.errors import SceneError
from scanshade.scene.load import scene_from_dict
from scanshade.scene.materials import PRESETS

from .jobs import Job
from .sheet import SHEET_NAME

_NAME = re.compile(r"[A-Za-z0-9_-]+")

STAGE = {
    "render": {"width": 256, "height": 256, "background": [0.1, 0.1, 0.12], "shading": "phong", "samples": 4},
    "camera": {"eye": [0.0, 0.0, 4.2], "target": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0],
               "fov_y": 32.0, "near": 1.0, "far": 10.0},
    "light_model": {"ambient": [0.2, 0.2, 0.2]},
    "light": [
        {"position": [-2.0, 2.5, 3.0, 0.0], "diffuse": [1.0, 1.0, 1.0], "specular": [1.0, 1.0, 1.0]},
        {"position": [2.5, -1.0, 1.5, 0.0], "diffuse": [0.25, 0.25, 0.25], "specular": [0.0, 0.0, 0.0]},
    ],
    "object": [{"mesh": {"primitive": "sphere", "slices": 64, "stacks": 32}, "rotate": [-90.0, 0.0, 0.0]}],
}


def stage(material, *, size=None, shading=None, specular=None, stepping=None, samples=None, alpha=None) -> dict:
    """The scene (as a TOML dict) of one material on the standard sphere."""
    data = copy.deepcopy(STAGE)
    data["object"][0]["material"] = copy.deepcopy(material)
    if size is not None:
        data["render"]["width"], data["render"]["height"] = size
    if shading is not None:
        data["render"]["shading"] = shading
    if specular is not None:
        data["render"]["specular"] = specular
    for key, value in (("stepping", stepping), ("samples", samples), ("alpha", alpha)):
        if value is not None:
            data["render"][key] = value
    return data


def _read_toml(path: Path) -> dict:
    try:
        return tomllib.loads(path.read_bytes().decode("utf-8"))
    except OSError as error:
        raise SceneError(str(path), "", "", f"cannot read the materials file: {error.strerror or error}") from None
    except UnicodeDecodeError:
        raise SceneError(str(path), "", "", "invalid TOML: the file is not UTF-8 text") from None
    except tomllib.TOMLDecodeError as error:
        raise SceneError(str(path), "", "", f"invalid TOML: {error}") from None


def _check_name(name: str, path: Path) -> None:
    where = (str(path), "material", name)
    if not _NAME.fullmatch(name):
        raise SceneError(*where, "a material name is its file name: letters, digits, '_' and '-' only")
    if name in PRESETS:
        raise SceneError(*where, "a preset has this name; give the material a name of its own")
    if f"{name}.png" == SHEET_NAME:
        raise SceneError(*where, f"the contact sheet is {SHEET_NAME}; give the material another name")


def _checked(name: str, table, path: Path) -> dict:
    """The table, validated as a scene's material; errors name the materials file's table."""
    if not isinstance(table, dict):
        raise SceneError(str(path), "material", name, "expected a table [material.NAME] of material keys")
    try:
        scene_from_dict(stage(table), str(path), path.parent)
    except SceneError as error:
        inner = error.table.replace("object.0.material", f"material.{name}", 1)
        raise SceneError(str(path), inner, error.key, error.message) from None
    return table


def read_materials(path: str | Path) -> dict[str, dict]:
    """The ``[material.NAME]`` tables of a user's file, in file order, validated."""
    path = Path(path)
    data = _read_toml(path)
    for key in data:
        if key != "material":
            raise SceneError(str(path), "", key, "unknown table; expected [material.NAME] tables only")
    tables = data.get("material", {})
    if not isinstance(tables, dict) or not tables:
        raise SceneError(str(path), "material", "", "expected at least one [material.NAME] table")
    for name in tables:
        _check_name(name, path)
    return {name: _checked(name, table, path) for name, table in tables.items()}


def material_jobs(out_dir: Path, *, extra: str | Path | None = None, size=(256, 256),
                  shading="phong", specular=None, stepping=None, samples=None, alpha=None) -> list[Job]:
    """One job per preset, in the table's order, then one per user material."""
    materials: dict[str, object] = {name: name for name in PRESETS}
    inputs: tuple[Path, ...] = ()
    if extra is not None:
        materials |= read_materials(extra)
        inputs = (Path(extra),)
    jobs = []
    for name, material in materials.items():
        data = stage(material, size=size, shading=shading, specular=specular, stepping=stepping, samples=samples,
                     alpha=alpha)
        scene = scene_from_dict(data, f"<material {name}>", Path("."))
        jobs.append(Job(name=name, output=Path(out_dir) / f"{name}.png", scene=scene,
                        inputs=inputs if name not in PRESETS else ()))
    return jobs
