"""What `scanshade batch` is given, and where each picture goes.

Its inputs are scene files (.toml), mesh files (drawn in the studio scene
of `scanshade render MODEL`) and folders, searched recursively for mesh
files (hidden files and folders left out). A picture goes to
OUTPUT/STEM.png; a mesh file found in a folder keeps its path relative to
that folder (models/chairs/oak.obj -> OUTPUT/chairs/oak.png). Two mesh
files whose pictures would be one file get their full names instead
(chair.obj.png, chair.glb.png); what still collides is refused before
anything renders.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from scanshade.errors import SceneError
from scanshade.scene.load import MESH_EXTENSIONS, is_mesh_file

from .jobs import Job, scene_inputs


class InputError(Exception):
    """A batch whose inputs cannot be laid out: one line, exit status 2."""


@dataclass(frozen=True)
class Input:
    path: Path
    folder: Path        # where its picture's relative path starts (the output folder's root)
    model: bool         # a mesh file, not a scene file

    def output(self, out_dir: Path, full_name: bool) -> Path:
        relative = self.path.parent.relative_to(self.folder) if self.folder != self.path.parent else Path()
        name = self.path.name if full_name else self.path.stem
        return out_dir / relative / f"{name}.png"


def gather(paths) -> list[Input]:
    """The batch's inputs in the order given, each folder's mesh files sorted by path."""
    found = []
    for path in map(Path, paths):
        if path.is_dir():
            found += [Input(file, path, True) for file in _mesh_files(path)]
            continue
        model = is_mesh_file(path)
        if not model and path.suffix.lower() != ".toml":
            raise InputError(f"{path}: expected a scene file (.toml), a mesh file ({' '.join(MESH_EXTENSIONS)}) "
                             "or a folder")
        found.append(Input(path, path.parent, model))
    return found


def _mesh_files(folder: Path) -> list[Path]:
    files = []
    for root, dirs, names in os.walk(folder):
        dirs[:] = sorted(d for d in dirs if not d.startswith("."))
        files += [Path(root) / n for n in sorted(names)
                  if not n.startswith(".") and Path(n).suffix.lower() in MESH_EXTENSIONS]
    return files


def outputs(inputs: list[Input], out_dir: Path) -> list[Path]:
    """Each input's picture: STEM.png, or the full name where mesh files' stems collide."""
    chosen = [item.output(out_dir, False) for item in inputs]
    for output in {o for o in chosen if chosen.count(o) > 1}:
        for k, item in enumerate(inputs):
            if chosen[k] == output and item.model:
                chosen[k] = item.output(out_dir, True)
    seen: dict[Path, Path] = {}
    for item, output in zip(inputs, chosen):
        if output in seen:
            raise InputError(f"{item.path}: would overwrite the image of {seen[output]} ({output}); "
                             "inputs of one batch need different names")
        seen[output] = item.path
    return chosen


def batch_jobs(paths, out_dir: Path, keys: tuple = (), studio: dict | None = None) -> list[Job]:
    """One job per input; one that does not load is a failed job. keys: the jobs' overrides
    (jobs.overrides); studio: the studio scene's keys (view, up, material, background)."""
    inputs = gather(paths)
    return [_job(item, output, keys, studio or {}) for item, output in zip(inputs, outputs(inputs, out_dir))]


def _job(item: Input, output: Path, keys: tuple, studio: dict) -> Job:
    from scanshade.scene.load import load_scene
    from scanshade.scene.studio import studio as studio_scene

    try:
        scene = studio_scene(item.path, **studio) if item.model else load_scene(item.path)
    except SceneError as error:
        return Job(name=str(item.path), output=output, inputs=(item.path,), error=str(error))
    return Job(name=str(item.path), output=output, scene=scene, overrides=keys,
               inputs=(item.path, *scene_inputs(scene)))
