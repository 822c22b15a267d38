"""A model straight to a picture, in Python: studio scenes of paths and trimesh objects, and a frame
that shows itself in a notebook.

    >>> import scanshade, trimesh
    >>> scanshade.picture(trimesh.creation.icosphere())      # shown as a PNG in Jupyter
    >>> image = scanshade.render(scanshade.studio("bunny.obj"))   # the float32 frame

`studio` is the scene `scanshade render MODEL` draws (scene/studio.py);
a trimesh object is drawn as a file of it would be, part by part with
its materials (geometry/meshes.py: trimesh_parts).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np


def studio(model, **keys):
    """The studio scene of a model: a mesh file's path, a ``trimesh.Trimesh`` or a ``trimesh.Scene``.

    keys: scene/studio.py's studio_dict (view, up, material, background, size, shading). A path is
    relative to the current folder; a file that cannot be read is a SceneError, a trimesh object
    with nothing to draw a ValueError.
    """
    from scanshade.scene import studio as scenes
    from scanshade.scene.load import scene_from_dict

    if isinstance(model, (str, Path)):
        return scenes.studio(model, **keys)
    from scanshade.assets import held_source

    name = type(model).__name__
    source = held_source(model, name)
    scene = scene_from_dict(scenes.studio_dict("sphere", **keys), name, Path.cwd())   # the mesh a stand-in
    obj = dataclasses.replace(scene.objects[0], mesh=source)
    return dataclasses.replace(scene, objects=(obj,), path=Path(f"<{name}>"))


class Picture:
    """A frame that a notebook shows: ``_repr_png_`` is the PNG `scanshade render` would write."""

    def __init__(self, image: np.ndarray, background=(0.0, 0.0, 0.0)):
        self.image = image   # (height, width, 3 or 4) float32, row 0 at the top, as render returns it
        self.background = background   # what a PNG of a frame with alpha takes out (output.py)

    def _repr_png_(self) -> bytes:
        from scanshade.output import encode

        return encode(self.image, ".png", self.background)

    def save(self, path) -> None:
        """Write it as PNG or .npy by the suffix, atomically (output.py: save)."""
        from scanshade.output import save

        save(self.image, path, self.background)

    def __array__(self, dtype=None, copy=None):
        return self.image if dtype is None else self.image.astype(dtype)

    def __repr__(self) -> str:
        height, width = self.image.shape[:2]
        return f"<scanshade.Picture {width}x{height}>"


def picture(model, **options) -> Picture:
    """Render a loaded scene, or a model in its studio scene, as a Picture.

    options: render's (shading, specular, stepping, size, samples, alpha) and, for a model, studio's keys.
    """
    from scanshade.pipeline import render
    from scanshade.scene.model import Scene

    render_keys = {k: options.pop(k) for k in ("shading", "specular", "stepping", "size", "samples", "alpha")
                   if k in options}
    if options and isinstance(model, Scene):
        raise TypeError(f"unexpected options for a loaded scene: {', '.join(options)}")
    scene = model if isinstance(model, Scene) else studio(model, **options)
    return Picture(render(scene, **render_keys), scene.render.background)
