"""One frame: scene -> geometry -> clip -> raster -> shade -> framebuffer.

This module only chooses the passes and runs them: the objects' parts and
the frame's lighting come from frame.py, the plain passes from plain.py,
the passes of shadows, textures and transparency from effects/passes.py.
Every per-vertex, per-triangle and per-pixel step is vectorized NumPy or
a Numba kernel; the Python loops run over objects and passes. The frame
comes back as one float32 (height, width, 3) array in image order (row 0
at the top), linear values in 0..1.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np

from scanshade import compileahead, compiletime
from scanshade.frame import Lighting, check_frame_memory, drawn_scene, scene_parts
from scanshade.geometry import transform
from scanshade.plain import draw_filled, draw_lines_mode
from scanshade.raster import framebuffer
from scanshade.shading import plan

LINE_MODES = ("wireframe", "hidden-line")
compiletime.watch()   # before the first kernel is called: its compile or cache load is measured


@dataclass
class RenderStats:
    """Where a frame's time went (seconds) and how much it drew. A stage's seconds are its drawing:
    the kernels compiled or loaded from the cache meanwhile are left out (compiletime.between
    tells them)."""

    seconds: dict[str, float] = field(default_factory=dict)
    triangles: int = 0          # submitted, after culling
    clipped_triangles: int = 0  # handed to the rasterizer
    fragments: int = 0          # passed the depth test (or line fragments written)

    def add(self, stage: str, since: float) -> float:
        now = time.perf_counter()
        spent = compiletime.between(since, now)
        self.seconds[stage] = self.seconds.get(stage, 0.0) + (now - since) - spent.compiled - spent.loaded
        return now


def _filled(mode, parts, scene, view, features, stats, color, cover):
    """The filled modes, drawn into color (image rows); or, with effects, a new frame in window rows.

    Returns (frame, image_rows).
    """
    t = time.perf_counter()
    lighting = Lighting(scene, view, features)
    # Phong's plain kernel takes vertex colors for every part or for none: parts of both kinds (a
    # file's) are lit as fragments, each face knowing whether its part has colors.
    mixed = mode == "phong" and len({len(p.colors) > 0 for p in parts}) > 1
    if lighting.features & plan.EFFECTS or mixed:   # shadows, textures, transparency: passes of their own
        from scanshade.effects.passes import render_effects

        if mixed or plan.wants_effects(mode, lighting.features):
            stats.add("shade", t)
            return render_effects(mode, parts, lighting, stats, cover), False
        lighting.features &= ~plan.EFFECTS   # none this mode draws: the plain kernels, as without them
    stats.add("shade", t)
    return draw_filled(mode, parts, lighting, stats, color, cover), True


def _takes_effects(scene, features) -> tuple[bool, bool]:
    """Whether the frame goes through the effect passes, as _filled decides it (a mixed Phong frame
    does too, and draws the same lane as Phong's plain path), and whether they list transparency."""
    bits = plan.make_plan(scene).features if features is None else features
    effects = plan.wants_effects(scene.render.shading, bits)
    return effects, effects and bool(bits & plan.TRANSPARENCY)


def render_frame(scene, stats: RenderStats | None = None, features: int | None = None,
                 out: np.ndarray | None = None) -> np.ndarray:
    """Render a loaded scene; returns (height, width, 3) float32, row 0 at the top.

    features: the lighting kernels' variant; None is the scene's own plan
    (shading/plan.py), plan.ALL_FEATURES the general path. out: an array
    to draw the frame into (and return), instead of a new one.
    """
    stats = stats if stats is not None else RenderStats()
    scene = drawn_scene(scene)
    if compileahead.armed():   # a command line's frame: the lane a helper may compile meanwhile
        compileahead.expect(scene, *_takes_effects(scene, features))
    r = scene.render
    if out is None:   # a frame drawn into the caller's array has been drawn at that size before
        check_frame_memory(scene)
    target = framebuffer.color_target(r.height, r.width, out, channels=4 if r.alpha else 3)
    # with alpha the color is drawn on its own and set beside the coverage at the end
    color_target = np.empty((r.height, r.width, 3), np.float32) if r.alpha else target
    cover = np.empty((r.height, r.width), np.float32) if r.alpha else None
    t = time.perf_counter()
    view, proj = transform.camera_matrices(scene.camera, r.width, r.height)
    parts = scene_parts(scene, view, proj)
    stats.add("geometry", t)
    mode = r.shading
    if mode in LINE_MODES:
        color, image_rows = draw_lines_mode(mode, parts, scene, stats, cover), False
    else:
        color, image_rows = _filled(mode, parts, scene, view, features, stats, color_target, cover)
    if not image_rows:
        framebuffer.flip_rows(color, color_target)
        if cover is not None:
            cover[:] = cover[::-1].copy()
    if r.alpha:   # the coverage beside the color: (height, width, 4)
        target[..., :3] = color_target
        target[..., 3] = cover
    return target


def with_overrides(scene, *, shading=None, specular=None, stepping=None, size=None, samples=None, alpha=None):
    """The scene with [render] keys replaced (the CLI's --shading, --specular, --stepping, --size,
    --samples, --alpha).

    None keeps the scene's own value; size is (width, height).
    """
    changes = {key: value for key, value in (("shading", shading), ("specular", specular), ("stepping", stepping),
                                             ("samples", samples), ("alpha", alpha))
               if value is not None}
    if size is not None:
        changes["width"], changes["height"] = size
    return dataclasses.replace(scene, render=dataclasses.replace(scene.render, **changes)) if changes else scene


def render(scene, *, shading=None, specular=None, stepping=None, size=None, samples=None, alpha=None,
           stats: RenderStats | None = None, features: int | None = None, out: np.ndarray | None = None) -> np.ndarray:
    """Render a scene (from :func:`scanshade.load_scene`) to a (height, width, 3) float32 array, or
    (height, width, 4) with [render] alpha: the covered fraction of each pixel beside its color.

    ``shading``, ``specular``, ``stepping``, ``size=(width, height)``,
    ``samples`` and ``alpha`` override the scene's [render] keys. Pass a :class:`RenderStats` to
    learn where the time went, and ``out`` (a C-contiguous float32 array
    of the frame's shape) to draw into it and save allocating a frame: a
    loop over frames then reuses one buffer, as an OpenGL framebuffer is.
    """
    scene = with_overrides(scene, shading=shading, specular=specular, stepping=stepping, size=size, samples=samples,
                           alpha=alpha)
    return render_frame(scene, stats, features, out)
