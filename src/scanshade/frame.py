"""What every pass of one frame starts from: the objects' parts, the lights, the window, the cleared frame.

The plain passes (plain.py) and the effect passes (effects/passes.py)
both draw from these, and neither reaches into the other or into
pipeline.py, which only chooses the passes and runs them. A part is one
object's geometry in eye and clip space after culling, with its packed
materials; `Lighting` is the frame's packed lights and its effect plan's
feature bits; `window` is the divide and viewport of the clipped
vertices; `cleared_frame` the frame cleared to the background.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from scanshade.assets import file_part_scene, object_mesh
from scanshade.errors import SceneError
from scanshade.geometry import transform
from scanshade.geometry.vertex import object_geometry
from scanshade.kernelargs import as_input
from scanshade.lanes import LANE_BLOCK, blocks, lanes, run_lanes
from scanshade.raster import framebuffer
from scanshade.raster.edges import window_coords
from scanshade.shading import lighting, plan
from scanshade.shading.lighting import lit_vertices


@dataclass
class Part:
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


def object_part(obj, index, scene, view, proj) -> Part:
    """Object `index` of the scene through the camera (view, proj), culled as [render] cull says."""
    mesh = object_mesh(obj, index, scene)
    modelview = view @ transform.model_matrix(obj.translate, obj.rotate, obj.scale)
    clockwise = obj.front_face == "cw"
    flip = clockwise != (np.linalg.det(modelview[:3, :3]) < 0)   # the face normal points out of front faces
    eye, clip, normals, face_normals, front = object_geometry(
        mesh.positions, mesh.normals, mesh.faces, modelview, proj, -1.0 if flip else 1.0, clockwise)
    cull = object_cull(obj, scene)
    keep = None if cull == "none" else (front if cull == "back" else ~front)
    two_side = object_two_side(obj, scene)
    colors = mesh.colors if (obj.vertex_colors and mesh.colors is not None) else np.zeros((0, 3))
    material = lighting.pack_material(obj.material)
    back_material = lighting.pack_material(obj.back_material or obj.material) if two_side else material
    pick = (lambda a: a) if keep is None else (lambda a: a[keep])
    back = ~pick(front) & two_side
    return Part(clip=clip, eye=eye, normals=normals, faces=pick(mesh.faces), face_normals=pick(face_normals),
                back=back, colors=np.ascontiguousarray(colors, dtype=np.float64),
                material=material, back_material=back_material)


def object_cull(obj, scene) -> str:
    """The faces culled for this object: its file's choice (a glTF part's doubleSided), else the scene's."""
    return obj.cull if obj.cull is not None else scene.render.cull


def object_two_side(obj, scene) -> bool:
    """Whether this object's back faces are lit as such: its file's choice, else the light model's."""
    return obj.two_side if obj.two_side is not None else scene.light_model.two_side


def scene_parts(scene, view, proj) -> list[Part]:
    """Every object's part, in the scene's order."""
    return [object_part(o, i, scene, view, proj) for i, o in enumerate(scene.objects)]


class Lighting:
    """The per-frame constants the shading of every part needs: packed lights, ambient, feature bits."""

    def __init__(self, scene, view, features=None):
        self.scene = scene
        self.lights = lighting.pack_lights(scene.lights, view, specular=scene.render.specular)
        self.ambient = np.asarray(scene.light_model.ambient, dtype=np.float64)
        if features is None:
            self.features = plan.make_plan(scene).features
        else:   # an explicit variant (the general path in tests); the scene's options still hold
            self.features = (features & ~plan.CHOICES) | plan.scene_choices(scene)

    def light(self, normals, points, material, colors):
        """Colors of points lit by the frame's lights (shading/lighting.py: lit_vertices)."""
        return lit_vertices(normals, points, material, colors, self.lights, self.ambient, self.features)


def flat_inputs(part: Part, flat_at: str):
    """Per face, the (points, normals, colors) that flat shading lights once.

    `centroid`: the face's centroid and its face normal (the textbook's);
    otherwise GL_FLAT's provoking (last) vertex with its own normal. Back
    faces lit as such get the normal reversed.
    """
    sign = np.where(part.back, -1.0, 1.0)[:, None]
    if flat_at == "centroid":
        points, normals = part.eye[part.faces].mean(axis=1), part.face_normals * sign
        colors = part.colors[part.faces].mean(axis=1) if len(part.colors) else part.colors
    else:
        last = part.faces[:, 2]
        points, normals = part.eye[last], part.normals[last] * sign
        colors = part.colors[last] if len(part.colors) else part.colors
    return points, normals, colors


def unlit_colors(part: Part) -> np.ndarray:
    """(F, 3) colors of the unlit mode: the provoking vertex's color, else the material's diffuse."""
    if len(part.colors):
        return part.colors[part.faces[:, 2]]
    diffuse = np.where(part.back[:, None], part.back_material[3:6], part.material[3:6])
    return np.broadcast_to(diffuse, (len(part.faces), 3))


def window(pos: np.ndarray, width: int, height: int):
    """Divide and viewport of clipped vertices: snapped x, y; z; 1/w (raster/edges.py: window_coords)."""
    n = len(pos)
    xs, ys, zs, iws = np.empty(n, np.int64), np.empty(n, np.int64), np.empty(n), np.empty(n)
    run_lanes(window_coords, lanes(blocks(n, LANE_BLOCK)), as_input(pos, np.float64), float(width),
              float(height), xs, ys, zs, iws)
    return xs, ys, zs, iws


def background_rgb(scene) -> np.ndarray:
    """The clear color, clamped as glClearColor clamps it."""
    return np.clip(np.asarray(scene.render.background, np.float32), 0.0, 1.0)


def cleared_frame(scene) -> np.ndarray:
    """A new (height, width, 3) float32 frame cleared to the background."""
    r = scene.render
    frame = np.empty((r.height, r.width, 3), np.float32)
    framebuffer.fill_color(frame, background_rgb(scene))
    return frame


# What a pixel of a frame holds at most while it is drawn: depth and id (8 bytes), up to eight
# float32 attributes (32), the float32 color (12) and the shading's own rows (12).
FRAME_BYTES_PER_PIXEL = 64
# A sample of a band's multisample buffers: depth, id and a float32 color.
SAMPLE_BYTES = 20
# Multisampled fragments shaded after rasterizing (Phong, the effects): 1.25 a pixel of up to
# eleven float32 attributes, a face and a count (raster/multisample.py).
FRAGMENT_BYTES_PER_PIXEL = 68
# A sample of the opaque pass kept for a transparent pass (effects/passes.py: OpaqueSamples): depth, slot.
SAMPLE_BEHIND_BYTES = 5


def _has_effects(scene) -> bool:
    return scene.render.shadows or any(o.texture or o.mesh.path is not None or o.material.alpha < 1
                                       for o in scene.objects)


def check_frame_memory(scene) -> None:
    """Refuse, in one line with the numbers, a frame whose buffers would not fit in the memory
    available to this process (physical memory, or the cgroup's limit where there is one)."""
    r = scene.render
    need = r.width * r.height * FRAME_BYTES_PER_PIXEL
    if r.samples > 1:   # a lane's band-local samples (raster/multisample.py), one set a thread
        from scanshade.lanes import thread_count

        need += thread_count() * 16 * r.width * r.samples * SAMPLE_BYTES
        effects = _has_effects(scene)
        if r.shading == "phong" or effects:   # the fragment list: 1.25 fragments a pixel
            need += r.width * r.height * FRAGMENT_BYTES_PER_PIXEL
        if effects:   # what transparency is tested against: each sample's depth and slot
            need += r.width * r.height * r.samples * SAMPLE_BEHIND_BYTES
    available = _available_bytes()
    if available is not None and need > available:
        raise SceneError(scene.source, "render", "width",
                         f"a {r.width}x{r.height} frame needs about {_size(need)} for its buffers; "
                         f"{_size(available)} are available")


def _size(n: int) -> str:
    return f"{n / 1e9:.1f} GB" if n >= 1e9 else f"{n / 1e6:.0f} MB"


def _available_bytes() -> int | None:
    """Memory this process may still take, or None where it cannot be told (not Linux)."""
    free = None
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                free = int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    for limit_file, used_file in (("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory.current"),
                                  ("/sys/fs/cgroup/memory/memory.limit_in_bytes",
                                   "/sys/fs/cgroup/memory/memory.usage_in_bytes")):
        try:
            limit = Path(limit_file).read_text().strip()
            if limit != "max":
                left = int(limit) - int(Path(used_file).read_text())
                free = left if free is None else min(free, left)
            break
        except (OSError, ValueError):
            continue
    return free


def drawn_scene(scene):
    """The scene as its frames draw it: a mesh file's parts as objects of their own where the
    object asks for its file's materials (assets.file_part_scene), then the fitted camera made
    concrete (fitted_scene)."""
    return fitted_scene(file_part_scene(scene))


# A fitted camera leaves this much room around the model on its tightest side.
FIT_MARGIN = 1.1


def fitted_scene(scene):
    """The scene with a fitted camera ([camera] fit = true) made concrete: eye, target, near and far
    (and the ortho box) set so that every vertex of every object is in view with FIT_MARGIN to
    spare, seen from the camera's direction and aimed at the center of the objects' box; near and
    far hug the model, so that a tiny or a far-off model keeps its depth precision. A scene
    without fit is returned as it is."""
    cam = scene.camera
    if not cam.fit:
        return scene
    points = _world_points(scene)
    center = (points.min(axis=0) + points.max(axis=0)) / 2.0
    radius = max(float(np.sqrt(((points - center) ** 2).sum(axis=1).max())),
                 1e-12 * max(1.0, float(np.abs(center).max())))   # a model of one point still gets a view
    back = _view_direction(cam)                                  # from the target toward the eye
    right = np.cross(np.asarray(cam.up, dtype=np.float64), back)
    right /= np.linalg.norm(right)
    up = np.cross(back, right)
    aspect = scene.render.width / scene.render.height
    perspective = cam.projection == "perspective"
    tan_y = math.tan(math.radians(cam.fov_y) / 2.0) if perspective else 1.0
    for _ in range(3):   # aim between the model's extremes as seen, then fit again
        rel = points - center
        x, y, z = rel @ right, rel @ up, rel @ back              # z: toward the eye
        if perspective:
            # every point inside the frustum with the margin: |x| m / (d - z) <= tan_x, and so for y
            distance = float(max((z + FIT_MARGIN * np.abs(x) / (tan_y * aspect)).max(),
                                 (z + FIT_MARGIN * np.abs(y) / tan_y).max(), z.max() + 0.05 * radius))
            depth = distance - z
            x, y = x / depth * distance, y / depth * distance    # as seen, at the target's depth
        center = center + right * (x.max() + x.min()) / 2.0 + up * (y.max() + y.min()) / 2.0
    rel = points - center
    x, y, z = np.abs(rel @ right), np.abs(rel @ up), rel @ back
    if perspective:
        distance = float(max((z + FIT_MARGIN * x / (tan_y * aspect)).max(), (z + FIT_MARGIN * y / tan_y).max(),
                             z.max() + 0.05 * radius))
        ortho = cam.ortho
    else:
        half_height = FIT_MARGIN * max(float(y.max()), float(x.max()) / aspect, 1e-3 * radius)
        ortho = (-half_height * aspect, half_height * aspect, -half_height, half_height)
        distance = float(z.max()) + radius
    slack = 0.01 * radius
    eye = center + back * distance
    camera = dataclasses.replace(cam, eye=tuple(float(v) for v in eye), target=tuple(float(v) for v in center),
                                 near=distance - float(z.max()) - slack, far=distance - float(z.min()) + slack,
                                 ortho=ortho, fit=False, azimuth=None, elevation=None)
    return dataclasses.replace(scene, camera=camera)


def _world_points(scene) -> np.ndarray:
    """Every object's vertices as placed in the world."""
    points = []
    for index, obj in enumerate(scene.objects):
        model = transform.model_matrix(obj.translate, obj.rotate, obj.scale)
        points.append(object_mesh(obj, index, scene).positions @ model[:3, :3].T + model[:3, 3])
    return np.concatenate(points)


def _view_direction(cam) -> np.ndarray:
    """Unit vector from the target toward the eye: eye - target, or the azimuth and elevation."""
    if cam.azimuth is None and cam.elevation is None:
        d = np.subtract(cam.eye, cam.target, dtype=np.float64)
        return d / np.linalg.norm(d)
    up = np.asarray(cam.up, dtype=np.float64)
    up = up / np.linalg.norm(up)
    front = np.array([0.0, 0.0, 1.0]) if abs(up[2]) < 0.9 else np.array([0.0, -1.0, 0.0])   # +z, or -y for z up
    front = front - up * (front @ up)
    front = front / np.linalg.norm(front)
    right = np.cross(up, front)
    az, el = math.radians(cam.azimuth or 0.0), math.radians(cam.elevation or 0.0)
    return math.cos(el) * (math.cos(az) * front + math.sin(az) * right) + math.sin(el) * up
