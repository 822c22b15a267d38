"""Shadow maps: depth seen from each shadow-casting light, and the per-pixel test.

Each map is drawn by the same scanline rasterizer as the frame
(raster/scanline.py, no attributes: depth only, test LESS), from the
light: a spotlight gets a perspective map fit to its cone, a directional
light an orthographic map fit to the scene's bounds, a local point light
(or a spotlight wider than plan.WIDEST_SPOT_MAP) a cube map of six 90
degree faces. Every view is set up in eye space, so a pixel's eye-space
position goes to a map with one matrix.

Depth is compared linearly: a perspective map's window z is turned back
into view distance once per map, so every map holds d = (-z - near) /
(far - near), 0..1 over its own depth range, and the bias means the same
at every distance. A point is in shadow where its own d, less the bias,
lies behind the map's: bias = shadow_bias + slope, the slope term the
depth the receiving face climbs, at its angle to the light (tan capped
at MAX_SLOPE), across the diagonal of the lookup's footprint, which
reaches (1 + softness) texels each way. That is what keeps a lit surface
free of acne at grazing angles, at the cost of a shadow that starts a
little past a contact.

Precision: the map's window z is float32, 2^-24 near 1; turned linear it
errs by up to far / near times that, and near >= far / 1000 keeps this
below 6e-5 of the depth range, thirty times under the default bias. A
fragment's eye-space position comes from the float32 attribute buffer,
2^-24 of its magnitude. The constant bias covers both; the slope term
covers the depth a face climbs between the point and the texel centers
read (tests/effects/test_shadows.py: no shadowed pixel on a lit plane at
10 to 89 degrees, softness 0 to 3).

Softness is percentage-closer filtering: the test is made at a grid of
(2m + 1)^2 points, m = ceil(softness), spaced softness / m texels, each
test bilinearly weighted between its four texels, and the visibility is
their mean. softness = 0 is one nearest-texel test: a hard edge.

What is drawn: every opaque object, both faces (no culling); transparent
objects cast no shadow (a shadow map holds one depth per texel, no
coverage). Taps past the edge of a map read its border texel, so a cube
map's seams may show a texel's error; a point outside every map (beyond
a directional map, which covers the whole scene, or behind a spotlight)
is lit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from scanshade.geometry import transform
from scanshade.geometry.clip import clip_triangles
from scanshade.lanes import LANE_BLOCK, blocks, lanes, run_lanes
from scanshade.raster.edges import snap
from scanshade.raster.scanline import rasterize
from scanshade.shading.lighting import L_DIR, L_POS
from scanshade.shading.plan import shadow_map_kind

MAX_SLOPE = 10.0          # tan of the steepest receiver angle the slope bias follows (84 degrees)
_MARGIN_TEXELS = 2.0      # a fitted map reaches this far past what it must cover (PCF taps)
_NEAR_FRACTION = 1e-3     # a perspective map's near plane is never closer than far * this
_FOOTPRINT = math.sqrt(2.0)   # the farthest texel center a lookup reads: a diagonal, per texel of reach

# Packed view row: where the map is, how to get there from eye space, and how it projects.
V_OFFSET, V_SIZE, V_ORTHO, V_MAT = 0, 1, 2, 3          # V_MAT .. V_MAT + 15: eye -> light view, row-major
V_SX, V_SY, V_CX, V_CY, V_NEAR, V_FAR = 19, 20, 21, 22, 23, 24
VIEW_WIDTH = 25
# Packed slot row (one per shadow-casting light).
S_FIRST, S_COUNT, S_BIAS, S_SOFT, S_LOCAL, S_LX, S_LY, S_LZ = 0, 1, 2, 3, 4, 5, 6, 7
SLOT_WIDTH = 8


@dataclass(frozen=True)
class ShadowMaps:
    """Every map of a frame: arrays and numbers only.

    depth: every view's map, flat float32 (size * size each), linear 0..1;
    views: (n_views, VIEW_WIDTH); slots: (n_slots, SLOT_WIDTH);
    light_slot: (n_lights,) int64, the slot of each light or -1.
    """

    depth: np.ndarray
    views: np.ndarray
    slots: np.ndarray
    light_slot: np.ndarray

    @property
    def n_slots(self) -> int:
        return int(self.slots.shape[0])


@dataclass(frozen=True)
class _View:
    view: np.ndarray      # eye -> light view (4 x 4)
    proj: np.ndarray      # light view -> light clip (4 x 4)
    ortho: bool
    near: float
    far: float


# --- fitting the views -----------------------------------------------------------------

def _perpendicular(direction: np.ndarray) -> np.ndarray:
    """An up vector not parallel to direction."""
    axis = np.zeros(3)
    axis[int(np.argmin(np.abs(direction)))] = 1.0
    return axis


def _depth_range(view: np.ndarray, points: np.ndarray, perspective: bool):
    """(near, far) of the points in front of a view, with a margin."""
    depth = -(points @ view[:3, :3].T + view[:3, 3])[:, 2]
    if perspective:
        depth = depth[depth > 0.0]
        if depth.size == 0:
            return 1.0, 2.0
        far = float(depth.max()) * 1.01
        near = max(float(depth.min()) * 0.99, far * _NEAR_FRACTION)
        return near, max(far, near * 1.01)
    lo, hi = float(depth.min()), float(depth.max())
    pad = max(hi - lo, 1e-6) * 0.01
    return lo - pad, hi + pad


def _perspective_view(position, direction, half_angle_deg, points, size) -> _View:
    view = transform.look_at(position, position + direction, _perpendicular(direction))
    near, far = _depth_range(view, points, perspective=True)
    # Widened so that PCF taps at the cone's rim stay inside the map.
    half = math.radians(half_angle_deg)
    half = math.atan(math.tan(half) * (1.0 + 2.0 * _MARGIN_TEXELS / size))
    proj = transform.perspective(math.degrees(2.0 * half), 1.0, near, far)
    return _View(view, proj, False, near, far)


def _orthographic_view(direction_to_light, points, size) -> _View:
    center = 0.5 * (points.min(axis=0) + points.max(axis=0))
    radius = float(np.linalg.norm(points - center, axis=1).max()) + 1e-6
    position = center + direction_to_light * 2.0 * radius
    view = transform.look_at(position, center, _perpendicular(direction_to_light))
    local = points @ view[:3, :3].T + view[:3, 3]
    lo, hi = local[:, :2].min(axis=0), local[:, :2].max(axis=0)
    pad = np.maximum(hi - lo, 1e-6) * (_MARGIN_TEXELS / size) + 1e-6
    lo, hi = lo - pad, hi + pad
    near, far = _depth_range(view, points, perspective=False)
    proj = transform.ortho(lo[0], hi[0], lo[1], hi[1], near, far)
    return _View(view, proj, True, near, far)


_CUBE_AXES = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], np.float64)


def light_views(light_row_position, light_row_direction, light, points, size) -> list[_View]:
    """The views of one light, in eye space: position (4,) and unit spot direction (3,) as packed."""
    kind = shadow_map_kind(light)
    position = np.asarray(light_row_position[:3], dtype=np.float64)
    if kind == "orthographic":
        return [_orthographic_view(position / np.linalg.norm(position), points, size)]
    if kind == "perspective":
        return [_perspective_view(position, np.asarray(light_row_direction, np.float64), light.spot_cutoff,
                                  points, size)]
    return [_perspective_view(position, axis, 45.0, points, size) for axis in _CUBE_AXES]


# --- drawing the maps --------------------------------------------------------------------

def _draw_depth(view: _View, eye_points: np.ndarray, faces: np.ndarray, size: int, stepping: str) -> np.ndarray:
    """The view's map: window depth from the rasterizer, made linear 0..1 over near..far."""
    clip = np.hstack([eye_points, np.ones((len(eye_points), 1))]) @ (view.proj @ view.view).T
    none = np.zeros((len(clip), 0))
    pos, _, tris, src = clip_triangles(clip, none, faces, size, size)
    xs, ys, zs, iws = _window(pos, tris, size)
    depth, _, _, _ = rasterize(xs, ys, zs, iws, np.zeros((len(pos), 0)), tris, src.astype(np.int32),
                               width=size, height=size, perspective=False, stepping=stepping)
    if view.ortho:
        return depth   # glOrtho's window z is (d - near) / (far - near) already
    n, f = view.near, view.far
    z_ndc = 2.0 * depth.astype(np.float64) - 1.0
    distance = 2.0 * f * n / ((f + n) - z_ndc * (f - n))
    return ((distance - n) / (f - n)).astype(np.float32)


def _window(pos, tris, size):
    used = np.zeros(len(pos), bool)
    used[tris.ravel()] = True
    w = np.where(used, pos[:, 3], 1.0)
    ndc = np.where(used[:, None], pos[:, :3] / w[:, None], 0.0)
    fixed = snap((ndc[:, :2] + 1.0) * (size / 2.0))
    return fixed[:, 0].copy(), fixed[:, 1].copy(), (ndc[:, 2] + 1.0) * 0.5, 1.0 / w


def _view_row(view: _View, offset: int, size: int) -> np.ndarray:
    row = np.zeros(VIEW_WIDTH)
    row[V_OFFSET], row[V_SIZE], row[V_ORTHO] = offset, size, 1.0 if view.ortho else 0.0
    row[V_MAT:V_MAT + 16] = view.view.reshape(-1)
    p = view.proj
    # x_ndc = sx * x + cx (orthographic) or sx * x / -z (perspective; cx = cy = 0)
    row[V_SX], row[V_SY] = p[0, 0], p[1, 1]
    row[V_CX], row[V_CY] = (p[0, 3], p[1, 3]) if view.ortho else (0.0, 0.0)
    row[V_NEAR], row[V_FAR] = view.near, view.far
    return row


def build_maps(scene, packed_lights, slots_of_lights, casters, receivers) -> ShadowMaps:
    """Every shadow-casting light's maps.

    packed_lights: lighting.pack_lights rows (eye space); slots_of_lights:
    the indices of the shadow-casting lights (plan.shadow_lights); casters:
    (eye points (V, 3), faces (F, 3)) per opaque object; receivers: (M, 3)
    eye-space points of every object, which the maps are fit to.
    """
    caster_points = np.vstack([p for p, _ in casters]) if casters else np.zeros((0, 3))
    offsets = np.cumsum([0] + [len(p) for p, _ in casters])
    caster_faces = np.vstack([f + o for (_, f), o in zip(casters, offsets)]) if casters else np.zeros((0, 3), np.int64)
    fit_points = np.vstack([receivers, caster_points])
    maps, views, slots = [], [], []
    light_slot = np.full(len(scene.lights), -1, np.int64)
    offset = 0
    for slot, index in enumerate(slots_of_lights):
        light = scene.lights[index]
        size = light.shadow_map_size
        row = packed_lights[index]
        first = len(views)
        for view in light_views(row[L_POS:L_POS + 4], row[L_DIR:L_DIR + 3], light, fit_points, size):
            maps.append(_draw_depth(view, caster_points, caster_faces, size, scene.render.stepping).reshape(-1))
            views.append(_view_row(view, offset, size))
            offset += size * size
        local = row[L_POS + 3] != 0.0
        slots.append([first, len(views) - first, light.shadow_bias, light.shadow_softness, 1.0 if local else 0.0,
                      *row[L_POS:L_POS + 3]])
        light_slot[index] = slot
    return ShadowMaps(np.ascontiguousarray(np.concatenate(maps)) if maps else np.ones(1, np.float32),
                      np.array(views, np.float64).reshape(-1, VIEW_WIDTH),
                      np.array(slots, np.float64).reshape(-1, SLOT_WIDTH), light_slot)


# --- the test per pixel ------------------------------------------------------------------

@njit(cache=True, inline="always")
def _to_view(view, px, py, pz):
    m = V_MAT
    x = view[m + 0] * px + view[m + 1] * py + view[m + 2] * pz + view[m + 3]
    y = view[m + 4] * px + view[m + 5] * py + view[m + 6] * pz + view[m + 7]
    z = view[m + 8] * px + view[m + 9] * py + view[m + 10] * pz + view[m + 11]
    return x, y, z


@njit(cache=True)
def _map_coordinates(view, px, py, pz):
    """(texel x, texel y, linear depth, texel size in world units) of p in a view; inside = depth >= 0."""
    x, y, z = _to_view(view, px, py, pz)
    distance = -z
    size = view[V_SIZE]
    if view[V_ORTHO] != 0.0:
        nx, ny = view[V_SX] * x + view[V_CX], view[V_SY] * y + view[V_CY]
        texel = 2.0 / (view[V_SX] * size)
    else:
        if distance <= 0.0:
            return 0.0, 0.0, -1.0, 0.0
        nx, ny = view[V_SX] * x / distance, view[V_SY] * y / distance
        texel = 2.0 * distance / (view[V_SX] * size)
    if not (abs(nx) <= 1.0 and abs(ny) <= 1.0):
        return 0.0, 0.0, -1.0, 0.0
    depth = (distance - view[V_NEAR]) / (view[V_FAR] - view[V_NEAR])
    if depth > 1.0:
        return 0.0, 0.0, -1.0, 0.0
    return (nx + 1.0) * 0.5 * size, (ny + 1.0) * 0.5 * size, depth, texel


@njit(cache=True, inline="always")
def _texel(depth, offset, size, i, j):
    i = min(max(i, 0), size - 1)
    j = min(max(j, 0), size - 1)
    return depth[offset + j * size + i]


@njit(cache=True)
def _lit_bilinear(depth, offset, size, tx, ty, receiver):
    """The fraction of the four texels around (tx, ty) that do not hide the receiver, bilinearly weighted."""
    s, t = tx - 0.5, ty - 0.5
    i0, j0 = math.floor(s), math.floor(t)
    a, b = s - i0, t - j0
    i0, j0 = int(i0), int(j0)
    l00 = 1.0 if receiver <= _texel(depth, offset, size, i0, j0) else 0.0
    l10 = 1.0 if receiver <= _texel(depth, offset, size, i0 + 1, j0) else 0.0
    l01 = 1.0 if receiver <= _texel(depth, offset, size, i0, j0 + 1) else 0.0
    l11 = 1.0 if receiver <= _texel(depth, offset, size, i0 + 1, j0 + 1) else 0.0
    if l00 == l10 and l00 == l01 and l00 == l11:   # exact 0 or 1, whatever the weights' rounding
        return l00
    return (1.0 - b) * ((1.0 - a) * l00 + a * l10) + b * ((1.0 - a) * l01 + a * l11)


@njit(cache=True)
def _visibility(depth, views, slot, px, py, pz, fnx, fny, fnz):
    """How much of one light reaches eye-space point p on a face with unit normal fn: 0..1."""
    first, count = int(slot[S_FIRST]), int(slot[S_COUNT])
    for v in range(first, first + count):
        view = views[v]
        tx, ty, d, texel = _map_coordinates(view, px, py, pz)
        if d < 0.0:
            continue
        if slot[S_LOCAL] != 0.0:
            lx, ly, lz = slot[S_LX] - px, slot[S_LY] - py, slot[S_LZ] - pz
            length = math.sqrt(lx * lx + ly * ly + lz * lz)
            cosine = abs(fnx * lx + fny * ly + fnz * lz) / length if length > 0.0 else 1.0
        else:
            cosine = abs(fnx * slot[S_LX] + fny * slot[S_LY] + fnz * slot[S_LZ])
        tangent = math.sqrt(max(1.0 - cosine * cosine, 0.0)) / cosine if cosine > 0.0 else MAX_SLOPE
        softness = slot[S_SOFT]
        climb = _FOOTPRINT * (1.0 + softness) * texel * min(tangent, MAX_SLOPE) / (view[V_FAR] - view[V_NEAR])
        receiver = d - slot[S_BIAS] - climb
        offset, size = int(view[V_OFFSET]), int(view[V_SIZE])
        if softness <= 0.0:
            stored = _texel(depth, offset, size, int(math.floor(tx)), int(math.floor(ty)))
            return 1.0 if receiver <= stored else 0.0
        m = int(math.ceil(softness))
        step = softness / m
        total = 0.0
        for a in range(-m, m + 1):
            for b in range(-m, m + 1):
                total += _lit_bilinear(depth, offset, size, tx + a * step, ty + b * step, receiver)
        return total / ((2 * m + 1) * (2 * m + 1))
    return 1.0


@njit(cache=True, nogil=True, error_model="numpy")
def visibility_kernel(lane, lanes, attrs, pos_col, faces, face_normal, depth, views, slots, out):
    """out[k, j] = how much of shadow slot j's light reaches fragment k (0 shadowed .. 1 lit), for a
    lane's every lanes-th block of LANE_BLOCK fragments.

    attrs[k, pos_col:pos_col + 3] is the fragment's eye-space position;
    the bias follows the angle of its face (face_normal[faces[k]]) to the light.
    """
    n = attrs.shape[0]
    for start in range(lane * LANE_BLOCK, n, lanes * LANE_BLOCK):
        for k in range(start, min(start + LANE_BLOCK, n)):
            f = faces[k]
            px, py, pz = float(attrs[k, pos_col]), float(attrs[k, pos_col + 1]), float(attrs[k, pos_col + 2])
            for j in range(slots.shape[0]):
                out[k, j] = _visibility(depth, views, slots[j], px, py, pz,
                                        face_normal[f, 0], face_normal[f, 1], face_normal[f, 2])


def visibility(attrs, pos_col, faces, face_normal, maps: ShadowMaps) -> np.ndarray:
    """(N, n_slots) float32: the visibility of every shadow-casting light at N fragments."""
    out = np.ones((len(attrs), max(maps.n_slots, 1)), np.float32)
    if len(attrs) and maps.n_slots:
        run_lanes(visibility_kernel, lanes(blocks(len(attrs), LANE_BLOCK)), attrs, int(pos_col), faces,
                  np.ascontiguousarray(face_normal, dtype=np.float64), maps.depth, maps.views, maps.slots, out)
    return out
