"""One frame: scene -> geometry -> clip -> raster -> shade -> framebuffer.

Orchestration only: every per-vertex, per-triangle and per-pixel step is
vectorized NumPy or a Numba kernel; the Python loops here run over objects
and passes. The frame comes back as one float32 (height, width, 3) array
in image order (row 0 at the top), linear values in 0..1.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from dataclasses import dataclass, field

import numpy as np

from scanshade.geometry import transform
from scanshade.geometry.clip import clip_segments, clip_triangles
from scanshade.geometry.vertex import object_geometry
from scanshade.kernelargs import as_input
from scanshade.raster import framebuffer
from scanshade.raster.edges import window_coords
from scanshade.raster.scanline import rasterize
from scanshade.raster.tasks import lanes
from scanshade.shading import lighting
from scanshade.shading.faces import paint_faces
from scanshade.shading.lighting import lit_vertices
from scanshade.shading.pixels import shade_pixels
from scanshade.shading import plan
from scanshade.shading.plan import make_plan
from scanshade.shading.variants import call_variant

LIT_MODES = ("flat", "gouraud", "phong")
LINE_MODES = ("wireframe", "hidden-line")


@dataclass
class RenderStats:
    """Where a frame's time went (seconds) and how much it drew."""

    seconds: dict[str, float] = field(default_factory=dict)
    triangles: int = 0          # submitted, after culling
    clipped_triangles: int = 0  # handed to the rasterizer
    fragments: int = 0          # passed the depth test (or line fragments written)

    def add(self, stage: str, since: float) -> float:
        now = time.perf_counter()
        self.seconds[stage] = self.seconds.get(stage, 0.0) + now - since
        return now


@dataclass
class _Part:
    """One object's geometry in eye and clip space, after culling."""

    clip: np.ndarray          # (V, 4)
    eye: np.ndarray           # (V, 3) eye-space positions
    normals: np.ndarray       # (V, 3) unit eye-space normals
    faces: np.ndarray         # (F, 3)
    face_normals: np.ndarray  # (F, 3) unit, out of the front face
    back: np.ndarray          # (F,) True where a back face is lit as one (two-sided)
    colors: np.ndarray        # (V, 3) vertex colors, or (0, 3)
    material: np.ndarray      # packed front material
    back_material: np.ndarray


def object_mesh(obj, index, scene):
    """The object's mesh as the pipeline draws it: normals present, smooth or faceted."""
    stamp = _file_stamp(obj.mesh.path) if obj.mesh.path is not None else None
    return _prepared_mesh(obj.mesh, stamp, obj.smooth, obj.crease_angle, obj.front_face, scene.source, index)


def _file_stamp(path):
    try:
        info = path.stat()
        return info.st_mtime_ns, info.st_size
    except OSError:
        return None   # the loader reports the unreadable file


@functools.lru_cache(maxsize=32)
def _prepared_mesh(source, stamp, smooth, crease_angle, front_face, scene_file, index):
    """Built once per distinct mesh and options: frames of one scene (a bench, a turntable) share it.

    A mesh file's modification time and size are part of the key, so an
    edited file is read again.
    The arrays are made read-only, since every caller shares them.
    """
    from scanshade.geometry.meshes import load_mesh_file, prepare_mesh
    from scanshade.geometry.primitives import make_primitive

    if source.primitive is not None:
        mesh = make_primitive(source.primitive, **dict(source.params))
    else:
        mesh = load_mesh_file(source.path, source=scene_file, table=f"object.{index}")
    mesh = prepare_mesh(mesh, smooth=smooth, crease_angle=crease_angle, front_face=front_face)
    for array in (mesh.positions, mesh.faces, mesh.normals, mesh.uvs, mesh.colors, mesh.image):
        if array is not None:
            array.flags.writeable = False
    return mesh


def _object_part(obj, index, scene, view, proj) -> _Part:
    mesh = object_mesh(obj, index, scene)
    modelview = view @ transform.model_matrix(obj.translate, obj.rotate, obj.scale)
    clockwise = obj.front_face == "cw"
    flip = clockwise != (np.linalg.det(modelview[:3, :3]) < 0)   # the face normal points out of front faces
    eye, clip, normals, face_normals, front = object_geometry(
        mesh.positions, mesh.normals, mesh.faces, modelview, proj, -1.0 if flip else 1.0, clockwise)
    cull = scene.render.cull
    keep = None if cull == "none" else (front if cull == "back" else ~front)
    two_side = scene.light_model.two_side
    colors = mesh.colors if (obj.vertex_colors and mesh.colors is not None) else np.zeros((0, 3))
    material = lighting.pack_material(obj.material)
    back_material = lighting.pack_material(obj.back_material or obj.material) if two_side else material
    pick = (lambda a: a) if keep is None else (lambda a: a[keep])
    back = ~pick(front) & two_side
    return _Part(clip=clip, eye=eye, normals=normals, faces=pick(mesh.faces), face_normals=pick(face_normals),
                 back=back, colors=np.ascontiguousarray(colors, dtype=np.float64),
                 material=material, back_material=back_material)


class _Frame:
    """The per-frame constants the shading of every part needs."""

    def __init__(self, scene, view, features=None):
        self.scene = scene
        self.lights = lighting.pack_lights(scene.lights, view, specular=scene.render.specular)
        self.ambient = np.asarray(scene.light_model.ambient, dtype=np.float64)
        if features is None:
            self.features = make_plan(scene).features
        else:   # an explicit variant (the general path in tests); the scene's options still hold
            self.features = (features & ~plan.CHOICES) | plan.scene_choices(scene)

    def light(self, normals, points, material, colors):
        return lit_vertices(normals, points, material, colors, self.lights, self.ambient, self.features)


def _gouraud(part: _Part, frame: _Frame):
    """Vertex colors, and a second, back-lit copy of the vertices for back faces."""
    front = frame.light(part.normals, part.eye, part.material, part.colors)
    if not part.back.any():
        return part.clip, front, part.faces
    back = frame.light(-part.normals, part.eye, part.back_material, part.colors)
    faces = np.where(part.back[:, None], part.faces + len(part.clip), part.faces)
    return np.vstack((part.clip, part.clip)), np.vstack((front, back)), faces


def _flat_colors(part: _Part, frame: _Frame) -> np.ndarray:
    """One color per face, computed before clipping so every clipped piece shares it."""
    sign = np.where(part.back, -1.0, 1.0)[:, None]
    colors = part.colors[part.faces].mean(axis=1) if len(part.colors) else part.colors
    if frame.scene.render.flat_at == "centroid":
        points = part.eye[part.faces].mean(axis=1)
        normals = part.face_normals * sign
    else:   # GL_FLAT: the provoking (last) vertex, lit with its own normal
        last = part.faces[:, 2]
        points, normals = part.eye[last], part.normals[last] * sign
        colors = part.colors[last] if len(part.colors) else part.colors
    front = frame.light(normals, points, part.material, colors)
    if not part.back.any():
        return front
    back = frame.light(normals, points, part.back_material, colors)
    return np.where(part.back[:, None], back, front)


def _unlit_colors(part: _Part) -> np.ndarray:
    if len(part.colors):
        return part.colors[part.faces[:, 2]]
    diffuse = np.where(part.back[:, None], part.back_material[3:6], part.material[3:6])
    return np.broadcast_to(diffuse, (len(part.faces), 3))


def _phong_attributes(part: _Part):
    return np.hstack((part.normals, part.eye, part.colors)) if len(part.colors) else np.hstack((part.normals, part.eye))


def _window(pos: np.ndarray, width: int, height: int):
    """Divide and viewport: snapped x, y; z; 1/w (raster/edges.py: window_coords)."""
    n = len(pos)
    xs, ys, zs, iws = np.empty(n, np.int64), np.empty(n, np.int64), np.empty(n), np.empty(n)
    window_coords(as_input(pos, np.float64), float(width), float(height), xs, ys, zs, iws)
    return xs, ys, zs, iws


def _concat(items):
    """Concatenate per-part (pos, attrs, faces) with vertex offsets."""
    if len(items) == 1:
        return items[0]
    offset, faces = 0, []
    for pos, _, f in items:
        faces.append(f + offset)
        offset += len(pos)
    pos = np.vstack([i[0] for i in items])
    attrs = np.vstack([i[1] for i in items])
    return pos, attrs, np.vstack(faces) if faces else np.zeros((0, 3), np.int64)


def _lines(parts, scene, stats, depth=None):
    from scanshade.raster.lines import draw_lines, triangle_edges

    r = scene.render
    color = _background(scene)
    for part in parts:
        a, b = triangle_edges(part.faces)
        p0, p1 = clip_segments(part.clip[a], part.clip[b], r.width, r.height)
        e0, e1 = p0[:, :3] / p0[:, 3:], p1[:, :3] / p1[:, 3:]
        sx, sy = r.width / 2.0, r.height / 2.0
        stats.fragments += draw_lines((e0[:, 0] + 1) * sx, (e0[:, 1] + 1) * sy, (e0[:, 2] + 1) * 0.5,
                                      (e1[:, 0] + 1) * sx, (e1[:, 1] + 1) * sy, (e1[:, 2] + 1) * 0.5,
                                      color, depth if depth is not None else np.ones((1, 1), np.float32),
                                      np.clip(np.asarray(r.line_color, dtype=np.float64), 0.0, 1.0), depth is not None)
    return color


def _background_rgb(scene) -> np.ndarray:
    return np.clip(np.asarray(scene.render.background, np.float32), 0.0, 1.0)   # glClearColor clamps


def _background(scene) -> np.ndarray:
    """A frame cleared to the background."""
    r = scene.render
    frame = np.empty((r.height, r.width, 3), np.float32)
    framebuffer.fill_color(frame, _background_rgb(scene))
    return frame


def _fill(items, scene, stats, *, perspective, offset_factor=0.0, attr_buf=None, clear_attrs=0.0, image_rows=True,
          planar=False):
    """Clip, set up and rasterize the items into this thread's scratch depth and id buffers.

    The buffers come back in image rows (row 0 at the top), or window rows;
    attr_buf is the given one, or scratch too (in row planes with `planar`:
    raster/scanline.py, rasterize).
    """
    r = scene.render
    pos, attrs, faces = _concat(items)
    stats.triangles += len(faces)
    t = time.perf_counter()
    pos, attrs, tris, src = clip_triangles(pos, attrs, faces, r.width, r.height)
    xs, ys, zs, iws = _window(pos, r.width, r.height)
    t = stats.add("geometry", t)
    stats.clipped_triangles += len(tris)
    shape = (r.height, r.width)
    if attr_buf is None:
        if planar:
            attr_buf = framebuffer.scratch("attr_planes", (r.height, attrs.shape[1], r.width), np.float32)
        else:
            attr_buf = framebuffer.scratch("attrs", shape + (attrs.shape[1],), np.float32)
    depth, attr_buf, id_buf, fragments = rasterize(
        xs, ys, zs, iws, attrs, tris, src.astype(np.int32), width=r.width, height=r.height,
        perspective=perspective, offset_factor=offset_factor, attr_buf=attr_buf,
        depth=framebuffer.scratch("depth", shape, np.float32), id_buf=framebuffer.scratch("ids", shape, np.int32),
        clear=True, clear_attrs=clear_attrs, image_rows=image_rows, planar=planar)
    stats.add("raster", t)
    stats.fragments += fragments
    return depth, attr_buf, id_buf


def _shade_phong(parts, frame, attr_buf, id_buf, color, stats):
    t = time.perf_counter()
    materials = np.vstack([np.vstack((p.material, p.back_material)) for p in parts])
    face_material = np.concatenate([np.where(p.back, 2 * i + 1, 2 * i) for i, p in enumerate(parts)])
    call_variant(shade_pixels, 8, attr_buf, id_buf, face_material, np.concatenate([p.back for p in parts]),
                 np.vstack([p.face_normals for p in parts]), materials, frame.lights, frame.ambient,
                 plan.kernel_bits(frame.features), _background_rgb(frame.scene), color, lanes(len(color)))
    stats.add("shade", t)
    return color


def _lit_or_unlit(mode, parts, scene, view, features, stats, color):
    """The filled modes, drawn into color (image rows); or, with effects, a new frame in window rows.

    Returns (frame, image_rows).
    """
    r = scene.render
    t = time.perf_counter()
    frame = _Frame(scene, view, features)
    if frame.features & plan.EFFECTS:   # shadows, textures, transparency: passes of their own
        from scanshade.effects.passes import render_effects, wants_effects

        if wants_effects(mode, frame.features):
            stats.add("shade", t)
            return render_effects(mode, parts, scene, frame, stats), False
        frame.features &= ~plan.EFFECTS   # none this mode draws: the plain kernels, as without them
    perspective = r.interpolation == "perspective"
    if mode == "gouraud":   # the attribute buffer is the frame: interpolated colors over the background
        items = [_gouraud(p, frame) for p in parts]
        stats.add("shade", t)
        _fill(items, scene, stats, perspective=perspective, attr_buf=color, clear_attrs=_background_rgb(scene))
        return color, True
    if mode == "phong":
        items = [(p.clip, _phong_attributes(p), p.faces) for p in parts]
        stats.add("shade", t)
        _, attr_buf, id_buf = _fill(items, scene, stats, perspective=perspective, clear_attrs=None, planar=True)
        return _shade_phong(parts, frame, attr_buf, id_buf, color, stats), True
    colors = [_flat_colors(p, frame) if mode == "flat" else _unlit_colors(p) for p in parts]
    face_colors = np.vstack(colors) if colors else np.zeros((0, 3))
    items = [(p.clip, np.zeros((len(p.clip), 0)), p.faces) for p in parts]
    t = stats.add("shade", t)
    _, _, id_buf = _fill(items, scene, stats, perspective=perspective)
    t = time.perf_counter()
    paint_faces(id_buf, np.ascontiguousarray(face_colors, dtype=np.float32), _background_rgb(scene), color)
    stats.add("shade", t)
    return color, True


def render_frame(scene, stats: RenderStats | None = None, features: int | None = None,
                 out: np.ndarray | None = None) -> np.ndarray:
    """Render a loaded scene; returns (height, width, 3) float32, row 0 at the top.

    features: the lighting kernels' variant; None is the scene's own plan
    (shading/plan.py), plan.ALL_FEATURES the general path. out: an array
    to draw the frame into (and return), instead of a new one.
    """
    stats = stats if stats is not None else RenderStats()
    r = scene.render
    target = framebuffer.color_target(r.height, r.width, out)
    t = time.perf_counter()
    view, proj = transform.camera_matrices(scene.camera, r.width, r.height)
    parts = [_object_part(o, i, scene, view, proj) for i, o in enumerate(scene.objects)]
    t = stats.add("geometry", t)
    mode = r.shading
    image_rows = False
    if mode == "wireframe":
        color = _lines(parts, scene, stats)
    elif mode == "hidden-line":
        empty = [(p.clip, np.zeros((len(p.clip), 0)), p.faces) for p in parts]
        depth, _, _ = _fill(empty, scene, stats, perspective=False, offset_factor=1.0, image_rows=False)
        t = time.perf_counter()
        color = _lines(parts, scene, stats, depth)
        stats.add("raster", t)
    else:
        color, image_rows = _lit_or_unlit(mode, parts, scene, view, features, stats, target)
    if not image_rows:
        framebuffer.flip_rows(color, target)
    return target


def with_overrides(scene, *, shading=None, specular=None, size=None):
    """The scene with [render] keys replaced (the CLI's --shading, --specular, --size)."""
    changes = {}
    if shading is not None:
        changes["shading"] = shading
    if specular is not None:
        changes["specular"] = specular
    if size is not None:
        changes["width"], changes["height"] = size
    return dataclasses.replace(scene, render=dataclasses.replace(scene.render, **changes)) if changes else scene


def render(scene, *, shading=None, specular=None, size=None, stats: RenderStats | None = None,
           features: int | None = None, out: np.ndarray | None = None) -> np.ndarray:
    """Render a scene (from :func:`scanshade.load_scene`) to a (height, width, 3) float32 array.

    ``shading``, ``specular`` and ``size=(width, height)`` override the
    scene's [render] keys. Pass a :class:`RenderStats` to learn where the
    time went, and ``out`` (a C-contiguous float32 array of the frame's
    shape) to draw into it and save allocating a frame: a loop over frames
    then reuses one buffer, as an OpenGL framebuffer is.
    """
    return render_frame(with_overrides(scene, shading=shading, specular=specular, size=size), stats, features, out)
