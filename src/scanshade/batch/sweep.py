"""Parameter sweeps: one base scene, some of its keys varied, one image per point.

A sweep file names its base scene and the keys to vary::

    [base]
    scene = "../teapot.toml"     # relative to the sweep file; or an inline [scene] table

    [sweep]
    "object.0.material.shininess" = [1, 8, 32, 128]
    "object.0.material.specular" = [[0.1, 0.1, 0.1], [1.0, 1.0, 1.0]]

A key is any scene key by its dotted path, arrays of tables indexed from
0 (the paths of SceneError's messages). Quoted, so TOML keeps the dots; an
unquoted dotted key nests tables, and is read the same way. Setting a key
inside a material or mesh that the base names by a string (``material =
"gold"``, ``mesh = "sphere"``) first turns that string into the
equivalent table (``{ preset = "gold" }``, ``{ primitive = "sphere" }``).

The grid: the first key varies fastest and runs along the sheet's
columns, the second down its rows; a third or later key makes the sheet a
flat grid with every cell labeled. Every point is built and validated
before anything renders, so a typo in a key fails at once, naming it.
"""

from __future__ import annotations

import copy
import itertools
import json
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from scanshade.errors import SceneError
from scanshade.scene.load import PRIMITIVES, scene_from_dict

from .jobs import Job, scene_inputs
from .sheet import columns_for

_TABLES = ("base", "scene", "sweep")


@dataclass(frozen=True)
class Axis:
    key: str
    values: tuple[Any, ...]

    @property
    def short(self) -> str:
        """The key's last name, with an index that ends it: shininess, eye.0."""
        parts = self.key.split(".")
        return ".".join(parts[-2:]) if parts[-1].isdigit() and len(parts) > 1 else parts[-1]


@dataclass(frozen=True)
class Point:
    index: int
    values: tuple[Any, ...]   # one per axis, in the axes' order
    scene: Any


def format_value(value: Any) -> str:
    """A value as short as it reads: 8, 0.25, true, [0.4,0.4,0.4], gold."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(format_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ",".join(f"{k}={format_value(v)}" for k, v in value.items()) + "}"
    return str(value)


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9.,=+_-]", "", text.replace(" ", ""))[:80]


# --- keys by dotted path ------------------------------------------------------

class _KeyError(Exception):
    """A key path that does not lead into the scene; the message says where it stops."""


def _as_table(parent: dict, name: str, value: Any) -> dict:
    """A string the scene format allows in place of a table, as that table."""
    if name in ("material", "back_material") and isinstance(value, str):
        if value == "same":   # the front material, whatever it is
            front = parent.get("material", {})
            return copy.deepcopy(front) if isinstance(front, dict) else {"preset": front}
        return {"preset": value}
    if name == "mesh" and isinstance(value, str) and value in PRIMITIVES:
        return {"primitive": value}
    raise _KeyError(f"{name} is {json.dumps(value)}, which has no keys to set")


def _index(part: str, items: list, name: str) -> int:
    if not part.isdigit():
        raise _KeyError(f"{name} is an array: expected an index 0..{len(items) - 1}, got {part!r}")
    if int(part) >= len(items):
        raise _KeyError(f"index {part} is past the end: {name} has {len(items)}")
    return int(part)


def _child(node, part: str, following: str, name: str):
    """Step from ``node`` into ``part``, making the step possible when the format allows."""
    if isinstance(node, list):
        return node[_index(part, node, name)]
    if not isinstance(node, dict):
        raise _KeyError(f"{name} is {json.dumps(node)}, not a table")
    if part not in node:
        if following.isdigit():
            raise _KeyError(f"the scene has no [[{part}]] tables" if not name else f"{name} has no {part}")
        node[part] = {}
    elif not isinstance(node[part], (dict, list)):
        node[part] = _as_table(node, part, node[part])
    return node[part]


def set_key(data: dict, key: str, value: Any) -> None:
    """data[key] = value for a dotted key, in place; raises _KeyError."""
    parts = key.split(".")
    if not all(parts):
        raise _KeyError("empty name in the dotted path")
    node, name = data, ""
    for part, following in zip(parts[:-1], parts[1:]):
        node = _child(node, part, following, name)
        name = f"{name}.{part}" if name else part
    last = parts[-1]
    if isinstance(node, list):
        node[_index(last, node, name)] = copy.deepcopy(value)
    elif isinstance(node, dict):
        node[last] = copy.deepcopy(value)
    else:
        raise _KeyError(f"{name} is {json.dumps(node)}, not a table")


# --- the sweep file -----------------------------------------------------------

def _read_toml(path: Path, what: str) -> dict:
    try:
        return tomllib.loads(path.read_bytes().decode("utf-8"))
    except OSError as error:
        raise SceneError(str(path), "", "", f"cannot read the {what}: {error.strerror or error}") from None
    except UnicodeDecodeError:
        raise SceneError(str(path), "", "", "invalid TOML: the file is not UTF-8 text") from None
    except tomllib.TOMLDecodeError as error:
        raise SceneError(str(path), "", "", f"invalid TOML: {error}") from None


def _flatten(table: dict, prefix: str = ""):
    """(dotted key, values) from [sweep]; unquoted dotted keys arrive as nested tables."""
    for name, value in table.items():
        key = f"{prefix}.{name}" if prefix else name
        if isinstance(value, dict):
            yield from _flatten(value, key)
        else:
            yield key, value


def _axes(path: Path, doc: dict) -> tuple[Axis, ...]:
    table = doc.get("sweep")
    if not isinstance(table, dict) or not table:
        raise SceneError(str(path), "sweep", "", "expected a [sweep] table of dotted keys = [values]")
    axes = []
    for key, values in _flatten(table):
        if not isinstance(values, list) or not values:
            raise SceneError(str(path), "sweep", json.dumps(key),
                             f"expected a non-empty list of values, got {json.dumps(values, default=str)}")
        axes.append(Axis(key, tuple(values)))
    return tuple(axes)


def _base(path: Path, doc: dict) -> tuple[dict, str, Path, tuple[Path, ...]]:
    """The base scene's TOML dict, its name for messages, its folder, and its file if any."""
    has_base, has_scene = "base" in doc, "scene" in doc
    if has_base == has_scene:
        raise SceneError(str(path), "", "", "expected exactly one of [base] scene = \"file.toml\" "
                         "or an inline [scene] table")
    if has_scene:
        if not isinstance(doc["scene"], dict):
            raise SceneError(str(path), "", "scene", "expected a table [scene]")
        return doc["scene"], str(path), path.parent, ()
    base = doc["base"]
    if not isinstance(base, dict) or set(base) != {"scene"} or not isinstance(base["scene"], str):
        raise SceneError(str(path), "base", "scene", "expected [base] with one key, scene = \"file.toml\"")
    file = path.parent / base["scene"]
    return _read_toml(file, "base scene"), str(file), file.parent, (file,)


@dataclass(frozen=True)
class Sweep:
    path: Path
    axes: tuple[Axis, ...]
    points: tuple[Point, ...]
    inputs: tuple[Path, ...]   # the sweep file and the base scene's file

    @property
    def shape(self) -> tuple[int, ...]:
        """The grid, slowest key first: (rows, columns) for two keys, (columns,) for one."""
        return tuple(len(axis.values) for axis in reversed(self.axes))

    def label(self, point: Point) -> str:
        return " ".join(f"{a.short}={format_value(v)}" for a, v in zip(self.axes, point.values))

    def output_name(self, point: Point) -> str:
        digits = max(3, len(str(len(self.points) - 1)))
        slug = _slug("_".join(f"{a.short}={format_value(v)}" for a, v in zip(self.axes, point.values)))
        return f"{point.index:0{digits}d}_{slug}.png"


def _scene(base: dict, settings, source: str, base_dir: Path):
    data = copy.deepcopy(base)
    for key, value in settings:
        set_key(data, key, value)
    return scene_from_dict(data, source, base_dir)


def _where(error: SceneError) -> str:
    where = f"[{error.table}]" if error.table else "(top level)"
    return f"{where} {error.key}".rstrip()


def _check_axes(path, base, axes, source, base_dir) -> None:
    """Each key with each of its values alone: a bad key is named by itself."""
    for axis in axes:
        for value in axis.values:
            try:
                _scene(base, [(axis.key, value)], source, base_dir)
            except _KeyError as error:
                raise SceneError(str(path), "sweep", json.dumps(axis.key), str(error)) from None
            except SceneError as error:
                raise SceneError(str(path), "sweep", json.dumps(axis.key),
                                 f"= {format_value(value)}: {_where(error)}: {error.message}") from None


def load_sweep(path: str | Path) -> Sweep:
    """Read, expand and validate a sweep file; any problem is a SceneError before any rendering."""
    path = Path(path)
    doc = _read_toml(path, "sweep file")
    for key in doc:
        if key not in _TABLES:
            raise SceneError(str(path), "", key, f"unknown table; expected {', '.join(_TABLES)}")
    base, source, base_dir, base_file = _base(path, doc)
    axes = _axes(path, doc)
    scene_from_dict(base, source, base_dir)   # the base's own mistakes, named in its own file
    _check_axes(path, base, axes, source, base_dir)
    points = []
    for index, reversed_values in enumerate(itertools.product(*(a.values for a in reversed(axes)))):
        values = tuple(reversed(reversed_values))
        try:
            scene = _scene(base, [(a.key, v) for a, v in zip(axes, values)], source, base_dir)
        except SceneError as error:   # keys that are fine alone but not together
            keys = ", ".join(json.dumps(a.key) for a in axes)
            shown = ", ".join(format_value(v) for v in values)
            raise SceneError(str(path), "sweep", keys, f"= {shown}: {_where(error)}: {error.message}") from None
        points.append(Point(index, values, scene))
    return Sweep(path=path, axes=axes, points=tuple(points), inputs=(path, *base_file))


def sweep_jobs(sweep: Sweep, out_dir: Path, keys: tuple = ()) -> list[Job]:
    """One job per point of the sweep; keys: the jobs' overrides (jobs.overrides)."""
    return [Job(name=f"{sweep.path.name} {sweep.label(p)}", output=Path(out_dir) / sweep.output_name(p),
                scene=p.scene, overrides=keys,
                inputs=sweep.inputs + scene_inputs(p.scene))
            for p in sweep.points]


def sheet_labels(sweep: Sweep) -> dict:
    """The contact sheet's arguments: values on the axes for one or two keys, on every cell beyond."""
    x = sweep.axes[0]
    if len(sweep.axes) == 1:
        return {"columns": len(x.values), "column_labels": [format_value(v) for v in x.values],
                "title": [f"columns: {x.key}"]}
    if len(sweep.axes) == 2:
        y = sweep.axes[1]
        return {"columns": len(x.values), "column_labels": [format_value(v) for v in x.values],
                "row_labels": [format_value(v) for v in y.values],
                "title": [f"columns: {x.key}", f"rows: {y.key}"]}
    return {"columns": columns_for(len(sweep.points)),
            "labels": [" ".join(format_value(v) for v in p.values) for p in sweep.points],
            "title": ["cells: " + ", ".join(a.key for a in sweep.axes)]}
