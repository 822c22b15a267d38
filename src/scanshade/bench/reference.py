"""The exact picture a shading mode is measured against.

A tessellated sphere lit per pixel is still a polyhedron, so no render of
ours can serve as ground truth. Here one ray goes through every pixel
center, (x + 0.5, y + 0.5) in window coordinates, through the scene's own
camera (perspective or ortho) and the object's model matrix, and meets the
surface the primitive stands for: the sphere, the plane and the torus in
closed form, the teapot on its 32 bicubic Bezier patches by Newton
iteration. At the hit the exact point and normal are lit by the renderer's
own kernel (``light_vertices``), with its lights, materials, local viewer and
specular variant, so the reference differs from a render in the geometry
only, never in the equation.

Rays are parametrized from the near plane (s = 0) to the far plane
(s = length), so the renderer's near and far clipping is the test
0 <= s <= length; the first hit that passes it and the scene's culling is
the visible one, lit like the renderer lights it: the outward normal, or
for a two-sided back face the normal negated and the back material.

Everything is vectorized over rays: the Python loops run over Newton
iterations, the 3 x 3 neighbours of a pixel and the teapot's passes.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from scanshade.errors import ScanshadeError
from scanshade.geometry import transform
from scanshade.geometry.primitives import teapot, teapot_control_patches
from scanshade.shading.lighting import M_EMI, lit_vertices, pack_lights, pack_material
from scanshade.shading.plan import make_plan

EXACT_PRIMITIVES = ("sphere", "plane", "torus", "teapot")

# The fine tessellation whose hits start the teapot's Newton iteration: a
# cell is 1/32 of a patch, well inside Newton's basin of convergence.
TEAPOT_START_GRID = 32
# A Newton solution counts as on the patch up to this far outside 0..1 in
# u or v (the neighbouring patch then holds the same point to ~1e-7 of a cell).
_DOMAIN_SLACK = 1e-7
# Neighbouring pixels whose normals differ by more than this straddle a crease.
CREASE_DEGREES = 30.0


class BenchError(ScanshadeError):
    """A scene the benchmark cannot measure: one line for the user."""


@dataclass(frozen=True)
class RaySetup:
    """The rays of every pixel center of a scene, in the first object's space.

    origin, direction (unit) and length are (M, 3), (M, 3), (M,) with M =
    width * height in image order (row 0 at the top); a ray's points are
    origin + s * direction, s = 0 on the near plane, s = length on the far.
    """

    width: int
    height: int
    view: np.ndarray
    proj: np.ndarray
    modelview: np.ndarray
    origin: np.ndarray
    direction: np.ndarray
    length: np.ndarray
    eye_direction: np.ndarray   # (M, 3) near -> far in eye space


@dataclass
class Reference:
    """The exact image and what it is made of, all in image order (row 0 at the top).

    color: (H, W, 3) float64, the scene's background where no ray hits;
    covered: (H, W) bool; specular: (H, W) the clamped specular term
    (largest channel), 0 off the object; points, normals: (H, W, 3) eye
    space, the normal as lit (negated on a two-sided back face), NaN off
    the object; edges: (H, W) bool, the discontinuities inside the outline
    (see discontinuities). detail holds the teapot's per-pixel patch, u, v
    and distance s along the ray from the near plane, in object units.
    """

    color: np.ndarray
    covered: np.ndarray
    specular: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    back: np.ndarray
    edges: np.ndarray
    detail: dict = field(default_factory=dict)
    seconds: float = 0.0


def measured_kind(scene) -> str:
    """The first object's primitive, if the reference knows its exact surface and its picture.

    The reference evaluates the lighting equation alone: a texture, a
    translucent material or shadows would change the render in ways it
    does not model, so such a scene is refused rather than mismeasured.
    """
    obj = scene.objects[0]
    mesh = obj.mesh
    if mesh.primitive not in EXACT_PRIMITIVES:
        what = f"primitive {mesh.primitive!r}" if mesh.primitive else f"mesh file {mesh.path.name!r}"
        raise BenchError(f"{scene.source}: [object.0] mesh: the benchmark needs an exact surface "
                         f"({', '.join(EXACT_PRIMITIVES)}) as the first object, got {what}")
    unmodelled = [("object.0", "texture", bool(getattr(obj, "texture", ""))),
                  ("object.0", "material", getattr(obj.material, "alpha", 1.0) < 1.0),
                  ("render", "shadows", bool(getattr(scene.render, "shadows", False)))]
    for table, key, present in unmodelled:
        if present:
            raise BenchError(f"{scene.source}: [{table}] {key}: the benchmark's reference is the lit surface "
                             "alone (no texture, transparency or shadows)")
    return mesh.primitive


# --- rays -----------------------------------------------------------------------


def pixel_rays(camera, width: int, height: int):
    """Eye-space points of each pixel center's ray on the near and far planes, (H, W, 3) each."""
    ndc_x = (np.arange(width) + 0.5) * (2.0 / width) - 1.0
    ndc_y = ((np.arange(height) + 0.5) * (2.0 / height) - 1.0)[::-1]   # image row 0 is the top
    x, y = np.meshgrid(ndc_x, ndc_y)
    return _unprojected(camera, width, height, x, y)


def _unprojected(camera, width, height, x, y):
    """Eye-space points of the rays through normalized device coordinates (x, y), near and far."""
    _, proj = transform.camera_matrices(camera, width, height)
    inverse = np.linalg.inv(proj)

    def unproject(z_ndc):
        h = np.stack([x, y, np.full_like(x, z_ndc), np.ones_like(x)], axis=-1) @ inverse.T
        return h[..., :3] / h[..., 3:]

    return unproject(-1.0), unproject(1.0)


def ray_setup(scene, points=None) -> RaySetup:
    """Every pixel center's ray, taken into the first object's space; or, with points ((M, 2) window
    x and image-order y, in pixels), the rays through those points."""
    r, obj = scene.render, scene.objects[0]
    view, proj = transform.camera_matrices(scene.camera, r.width, r.height)
    modelview = view @ transform.model_matrix(obj.translate, obj.rotate, obj.scale)
    if points is None:
        rays = pixel_rays(scene.camera, r.width, r.height)
    else:
        rays = _unprojected(scene.camera, r.width, r.height, points[:, 0] * (2.0 / r.width) - 1.0,
                            1.0 - points[:, 1] * (2.0 / r.height))
    near, far = (p.reshape(-1, 3) for p in rays)
    inverse = np.linalg.inv(modelview)
    origin = near @ inverse[:3, :3].T + inverse[:3, 3]
    span = (far - near) @ inverse[:3, :3].T
    length = np.linalg.norm(span, axis=1)
    return RaySetup(r.width, r.height, view, proj, modelview, origin, span / length[:, None],
                    length, far - near)


# --- closed-form surfaces ---------------------------------------------------------
# Each returns (s, normals): (M, K) distances along the ray (NaN: no root) and
# (M, K, 3) outward object-space normals (any length) of K candidate hits.


def _dot(a, b):
    return np.einsum("...i,...i->...", a, b)


def sphere_hits(o, d, radius):
    """|o + s d| = radius: both roots, the stable way (no cancellation of -b and the root)."""
    b = _dot(o, d)
    c = _dot(o, o) - radius * radius
    disc = b * b - c
    root = np.sqrt(np.where(disc >= 0.0, disc, np.nan))
    q = -(b + np.copysign(root, b))
    with np.errstate(divide="ignore", invalid="ignore"):
        other = np.where(q != 0.0, c / q, -b)
    s = np.sort(np.stack([q, other], axis=1), axis=1)
    return s, o[:, None, :] + s[..., None] * d[:, None, :]


def plane_hits(o, d, size):
    """y = 0 inside |x|, |z| <= size / 2, normal +y (the primitive's front face is up)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(d[:, 1] != 0.0, -o[:, 1] / d[:, 1], np.nan)
    p = o + s[:, None] * d
    half = 0.5 * size
    s = np.where((np.abs(p[:, 0]) <= half) & (np.abs(p[:, 2]) <= half), s, np.nan)
    normals = np.broadcast_to(np.array([0.0, 1.0, 0.0]), (len(s), 1, 3))
    return s[:, None], normals


def torus_hits(o, d, inner, outer):
    """(|p|^2 + R^2 - r^2)^2 = 4 R^2 (x^2 + y^2): the quartic's real roots, Newton-polished.

    The ray is re-based at its closest point to the center first, which
    removes the cubic term and keeps the coefficients of order R^4 instead
    of (camera distance)^4. The roots are the eigenvalues of the companion
    matrix; a few Newton steps on the quartic bring them to rounding.
    """
    big, small = float(outer), float(inner)
    shift = -_dot(o, d)
    c = o + shift[:, None] * d
    s = np.full((len(o), 4), np.nan)
    near = np.flatnonzero(_dot(c, c) <= (big + small) ** 2 * (1.0 + 1e-9))
    if near.size:
        s[near] = shift[near, None] + _quartic_roots(c[near], d[near], big, small)
    p = o[:, None, :] + s[..., None] * d[:, None, :]
    ring = np.hypot(p[..., 0], p[..., 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        center = np.stack([p[..., 0], p[..., 1], np.zeros_like(ring)], axis=-1) * (big / ring)[..., None]
    return s, p - center


def _quartic_roots(c, d, big, small):
    """Real roots of s^4 + p2 s^2 + p1 s + p0 for rays c + s d with c . d = 0, (M, 4), NaN padded."""
    k = _dot(c, c) + big * big - small * small
    four_r2 = 4.0 * big * big
    p2 = 2.0 * k - four_r2 * (d[:, 0] ** 2 + d[:, 1] ** 2)
    p1 = -2.0 * four_r2 * (c[:, 0] * d[:, 0] + c[:, 1] * d[:, 1])
    p0 = k * k - four_r2 * (c[:, 0] ** 2 + c[:, 1] ** 2)
    companion = np.zeros((len(c), 4, 4))
    companion[:, 1, 0] = companion[:, 2, 1] = companion[:, 3, 2] = 1.0
    companion[:, 0, 3], companion[:, 1, 3], companion[:, 2, 3] = -p0, -p1, -p2
    roots = np.linalg.eigvals(companion)
    scale = big + small
    real = np.where(np.abs(roots.imag) <= 1e-6 * scale, roots.real, np.nan)
    for _ in range(4):
        value = ((real * real + p2[:, None]) * real + p1[:, None]) * real + p0[:, None]
        slope = (4.0 * real * real + 2.0 * p2[:, None]) * real + p1[:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where(slope != 0.0, value / slope, 0.0)
        real = real - np.where(np.abs(step) < 1e-3 * scale, step, 0.0)
    value = ((real * real + p2[:, None]) * real + p1[:, None]) * real + p0[:, None]
    # A root must make the quartic vanish to rounding (near misses of a tangent ray do not).
    return np.where(np.abs(value) <= 1e-9 * scale ** 4, real, np.nan)


# --- the teapot ---------------------------------------------------------------------


def _bernstein(t):
    s = 1.0 - t
    basis = np.stack([s ** 3, 3.0 * t * s * s, 3.0 * t * t * s, t ** 3], axis=-1)
    slope = np.stack([-3.0 * s * s, 3.0 * s * s - 6.0 * t * s, 6.0 * t * s - 3.0 * t * t, 3.0 * t * t], axis=-1)
    return basis, slope


def patch_eval(control, patch, u, v):
    """S, dS/du, dS/dv, d2S/dudv of patch[i] at (u[i], v[i]); control is (32, 4, 4, 3) [patch, v, u]."""
    bu, du = _bernstein(u)
    bv, dv = _bernstein(v)
    c = control[patch]
    along_u = np.einsum("ma,mbac->mbc", bu, c)
    slope_u = np.einsum("ma,mbac->mbc", du, c)
    return (np.einsum("mb,mbc->mc", bv, along_u), np.einsum("mb,mbc->mc", bv, slope_u),
            np.einsum("mb,mbc->mc", dv, along_u), np.einsum("mb,mbc->mc", dv, slope_u))


def patch_normals(su, sv, suv):
    """GL_AUTO_NORMAL's dS/du x dS/dv, and its limit where a row of control points is one point."""
    n = np.cross(su, sv)
    length = np.linalg.norm(n, axis=-1)
    scale = np.linalg.norm(su, axis=-1) + np.linalg.norm(sv, axis=-1)
    degenerate = length <= 1e-12 * scale * scale
    if np.any(degenerate):
        u_vanishes = np.linalg.norm(su, axis=-1) <= np.linalg.norm(sv, axis=-1)
        limit = np.where(u_vanishes[:, None], np.cross(suv, sv), np.cross(su, suv))
        n = np.where(degenerate[:, None], limit, n)
    return n


def newton_patch_hits(control, patch, u, v, s, o, d, iterations=40):
    """Solve S_patch(u, v) = o + s d for (u, v, s) from the given starts, all rays at once.

    Returns (ok, u, v, s): ok where the residual fell to rounding with
    (u, v) in the patch (up to _DOMAIN_SLACK). A step never moves u or v by
    more than a quarter patch, so a start in the wrong basin fails rather
    than jumping to some far part of the patch.
    """
    u, v, s = u.astype(np.float64).copy(), v.astype(np.float64).copy(), s.astype(np.float64).copy()
    tolerance = 1e-12 * np.abs(control).max()
    converged = np.zeros(len(u), bool)
    active = np.arange(len(u))
    for _ in range(iterations):
        if active.size == 0:
            break
        point, su, sv, _ = patch_eval(control, patch[active], u[active], v[active])
        residual = point - (o[active] + s[active, None] * d[active])
        done = np.linalg.norm(residual, axis=1) <= tolerance
        converged[active[done]] = True
        step_u, step_v, step_s, solvable = _solve3(su, sv, -d[active], -residual)
        factor = np.minimum(1.0, 0.25 / np.maximum(np.maximum(np.abs(step_u), np.abs(step_v)), 1e-300))
        go = ~done & solvable
        moving = active[go]
        u[moving] += factor[go] * step_u[go]
        v[moving] += factor[go] * step_v[go]
        s[moving] += factor[go] * step_s[go]
        inside = (u[moving] > -0.5) & (u[moving] < 1.5) & (v[moving] > -0.5) & (v[moving] < 1.5)
        active = moving[inside]
    lo, hi = -_DOMAIN_SLACK, 1.0 + _DOMAIN_SLACK
    ok = converged & (u >= lo) & (u <= hi) & (v >= lo) & (v <= hi)
    return ok, u, v, s


def _solve3(a, b, c, r):
    """x a + y b + z c = r by Cramer's rule, row-wise; solvable where the determinant is not ~0."""
    bc = np.cross(b, c)
    det = _dot(a, bc)
    scale = np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1) * np.linalg.norm(c, axis=1)
    solvable = np.abs(det) > 1e-14 * scale
    safe = np.where(solvable, det, 1.0)
    x = _dot(r, bc) / safe
    y = _dot(a, np.cross(r, c)) / safe
    z = _dot(a, np.cross(b, r)) / safe
    return x, y, z, solvable


@dataclass
class TessellationHits:
    """The first triangle of a grid x grid teapot each pixel center's ray meets (face -1: none).

    patch, u, v are where the ray meets the triangle, in its patch's
    parameters (interpolated from the vertices); s is the distance along
    the ray; all (M,) in image order.
    """

    face: np.ndarray
    patch: np.ndarray
    u: np.ndarray
    v: np.ndarray
    s: np.ndarray
    mesh: object


def teapot_tessellation_hits(scene, rays: RaySetup, grid: int) -> TessellationHits:
    """Rasterize a grid x grid teapot into an id buffer and meet each pixel's ray with its triangle.

    The rasterizer samples exactly the pixel centers, with the scene's
    clipping and culling, so its id buffer is the tessellation's first hit
    per ray; only the starting points of Newton's iteration come from here.
    """
    obj = scene.objects[0]
    mesh = teapot(obj.mesh.param("size"), grid)
    face = _id_buffer(mesh, scene, rays).reshape(-1)
    hit = face >= 0
    tri = mesh.faces[face[hit]]
    b1, b2, s_hit = _triangle_hits(mesh.positions[tri], rays.origin[hit], rays.direction[hit])
    b1, b2 = np.clip(b1, 0.0, 1.0), np.clip(b2, 0.0, 1.0)
    over = b1 + b2 > 1.0
    b1, b2 = np.where(over, b1 / (b1 + b2), b1), np.where(over, b2 / (b1 + b2), b2)
    uv = mesh.uvs[tri]
    uv_hit = (1.0 - b1 - b2)[:, None] * uv[:, 0] + b1[:, None] * uv[:, 1] + b2[:, None] * uv[:, 2]
    n = len(face)
    patch, u, v, s = np.full(n, -1), np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan)
    patch[hit] = face[hit] // (2 * grid * grid)   # faces run patch by patch, 2 per grid cell
    u[hit], v[hit], s[hit] = uv_hit[:, 0], uv_hit[:, 1], s_hit
    return TessellationHits(face, patch, u, v, s, mesh)


def _id_buffer(mesh, scene, rays: RaySetup) -> np.ndarray:
    """(H, W) int: the visible face at each pixel center, -1 for none; image order."""
    from scanshade.geometry.clip import clip_triangles
    from scanshade.raster.edges import snap
    from scanshade.raster.scanline import rasterize

    width, height = rays.width, rays.height
    eye = transform.transform_points(rays.modelview, mesh.positions)
    clip = np.hstack((eye, np.ones((len(eye), 1)))) @ rays.proj.T
    ccw = np.linalg.det(clip[mesh.faces][:, :, [0, 1, 3]]) > 0
    front = ~ccw if scene.objects[0].front_face == "cw" else ccw
    kept = np.flatnonzero({"none": np.ones_like(front), "back": front, "front": ~front}[scene.render.cull])
    pos, _, tris, src = clip_triangles(clip, np.zeros((len(clip), 0)), mesh.faces[kept], width, height)
    used = np.zeros(len(pos), bool)
    used[tris.ravel()] = True
    w = np.where(used, pos[:, 3], 1.0)
    ndc = pos[:, :3] / w[:, None]
    fixed = snap(np.column_stack(((ndc[:, 0] + 1.0) * (width / 2.0), (ndc[:, 1] + 1.0) * (height / 2.0))))
    _, _, ids, _ = rasterize(fixed[:, 0].copy(), fixed[:, 1].copy(), (ndc[:, 2] + 1.0) * 0.5, 1.0 / w,
                             np.zeros((len(pos), 0)), tris, kept[src].astype(np.int32),
                             width=width, height=height, perspective=False)
    return ids[::-1]


def _triangle_hits(corners, o, d):
    """Moller-Trumbore on the triangles' planes: barycentrics (b1, b2) and distance s."""
    e1, e2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    pvec = np.cross(d, e2)
    det = _dot(e1, pvec)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(det != 0.0, 1.0 / det, 0.0)
    tvec = o - corners[:, 0]
    qvec = np.cross(tvec, e1)
    return _dot(tvec, pvec) * inv, _dot(d, qvec) * inv, _dot(e2, qvec) * inv


# The 3 x 3 neighbourhood, the pixel itself first.
_NEIGHBOURS = [(0, 0)] + [(dy, dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1) if (dy, dx) != (0, 0)]
# Growing the exact hits pixel by pixel past the tessellation's outline ends here.
_GROW_ROUNDS = 16
# Starts per patch, per side, of the search where no nearby start reached the surface.
_SEARCH_STARTS = 4
# Newton runs on this many candidates at a time (each holds a patch's 48 control values).
_CHUNK = 65536


def _shifted(a, dy, dx, fill):
    """a[y + dy, x + dx], fill outside the image."""
    h, w = a.shape
    out = np.full_like(a, fill)
    out[max(-dy, 0):h - max(dy, 0), max(-dx, 0):w - max(dx, 0)] = \
        a[max(dy, 0):h - max(-dy, 0), max(dx, 0):w - max(-dx, 0)]
    return out


class _Nearest:
    """The nearest acceptable patch hit found so far, per ray."""

    def __init__(self, n):
        self.s = np.full(n, np.inf)
        self.patch = np.full(n, -1)
        self.u = np.full(n, np.nan)
        self.v = np.full(n, np.nan)

    @property
    def covered(self):
        return np.isfinite(self.s)

    def offer(self, ray, patch, u, v, s):
        """Keep the hits nearer than what each ray has; returns the rays that improved."""
        order = np.lexsort((s, ray))
        ray, patch, u, v, s = ray[order], patch[order], u[order], v[order], s[order]
        first = np.r_[True, ray[1:] != ray[:-1]] if len(ray) else np.zeros(0, bool)
        ray, patch, u, v, s = ray[first], patch[first], u[first], v[first], s[first]
        better = s < self.s[ray]
        ray = ray[better]
        self.s[ray], self.patch[ray], self.u[ray], self.v[ray] = s[better], patch[better], u[better], v[better]
        return ray


def _try_starts(scene, rays, control, nearest, ray, patch, u, v, s):
    """Newton from every start; the solutions the ray's range and culling accept are offered."""
    improved = []
    for lo in range(0, len(ray), _CHUNK):
        part = slice(lo, lo + _CHUNK)
        r, p = ray[part], patch[part]
        ok, uu, vv, ss = newton_patch_hits(control, p, u[part], v[part], s[part], rays.origin[r], rays.direction[r])
        r, p, uu, vv, ss = r[ok], p[ok], uu[ok], vv[ok], ss[ok]
        _, su, sv, suv = patch_eval(control, p, uu, vv)
        keep = _acceptable(scene, rays, r, ss, patch_normals(su, sv, suv))
        improved.append(nearest.offer(r[keep], p[keep], uu[keep], vv[keep], ss[keep]))
    return np.concatenate(improved) if improved else np.zeros(0, np.int64)


def _neighbour_starts(shape, patch, u, v, s, targets):
    """Starts for the target rays: their own hit and their 8 neighbours', one per patch."""
    grids = {"patch": patch.reshape(shape), "u": u.reshape(shape), "v": v.reshape(shape), "s": s.reshape(shape)}
    slots = [{name: _shifted(g, dy, dx, -1 if name == "patch" else np.nan) for name, g in grids.items()}
             for dy, dx in _NEIGHBOURS]
    for k, slot in enumerate(slots):   # a patch once: the pixel's own start, else the first neighbour's
        for earlier in slots[:k]:
            slot["patch"] = np.where(slot["patch"] == earlier["patch"], -1, slot["patch"])
    stacked = {name: np.stack([slot[name].reshape(-1) for slot in slots], axis=1) for name in grids}
    ray, slot = np.nonzero((stacked["patch"] >= 0) & targets[:, None])
    return (ray, *(stacked[name][ray, slot] for name in ("patch", "u", "v", "s")))


def _search_starts(lost, s):
    """Starts on a grid over every patch, for rays nothing nearby led to the surface."""
    g = (np.arange(_SEARCH_STARTS) + 0.5) / _SEARCH_STARTS
    u, v = (a.ravel() for a in np.meshgrid(g, g))
    per_ray = 32 * len(u)
    ray = np.repeat(lost, per_ray)
    patch = np.tile(np.repeat(np.arange(32), len(u)), len(lost))
    return ray, patch, np.tile(u, 32 * len(lost)), np.tile(v, 32 * len(lost)), np.repeat(s[lost], per_ray)


def _dilate(mask):
    out = mask.copy()
    for dy, dx in _NEIGHBOURS[1:]:
        out |= _shifted(mask, dy, dx, False)
    return out


def teapot_hits(scene, rays: RaySetup, start_grid: int = TEAPOT_START_GRID):
    """The nearest hit per ray on the exact patches: (s, normals, extra), K = 1.

    Three passes. Every ray starts Newton from its own tessellation hit and
    from its 8 neighbours' on other patches: near a patch border, or where
    the spout meets the body, the exact first hit may lie on a patch its
    own triangle does not belong to. Then the exact hits grow outward, a
    pixel at a time, to rays the tessellation missed (a convex outline lies
    outside its chords). Last, rays the tessellation hit but no start led
    to the surface are searched from a grid of starts on every patch (a
    concave part lies inside its chords, so some of them truly miss).
    """
    obj = scene.objects[0]
    control = teapot_control_patches(obj.mesh.param("size"))
    starts = teapot_tessellation_hits(scene, rays, start_grid)
    shape, n = (rays.height, rays.width), len(rays.origin)
    nearest = _Nearest(n)
    everyone = np.ones(n, bool)
    improved = _try_starts(scene, rays, control, nearest,
                           *_neighbour_starts(shape, starts.patch, starts.u, starts.v, starts.s, everyone))
    for _ in range(_GROW_ROUNDS):
        fresh = np.zeros(n, bool)
        fresh[improved] = True
        targets = ~nearest.covered & _dilate(fresh.reshape(shape)).reshape(-1)
        if not targets.any():
            break
        improved = _try_starts(scene, rays, control, nearest,
                               *_neighbour_starts(shape, nearest.patch, nearest.u, nearest.v, nearest.s, targets))
    lost = np.flatnonzero((starts.face >= 0) & ~nearest.covered)
    if lost.size:
        _try_starts(scene, rays, control, nearest, *_search_starts(lost, starts.s))
    hit = nearest.covered
    normals = np.full((n, 1, 3), np.nan)
    _, su, sv, suv = patch_eval(control, nearest.patch[hit], nearest.u[hit], nearest.v[hit])
    normals[hit, 0] = patch_normals(su, sv, suv)
    extra = {"patch": nearest.patch[:, None].astype(np.float64), "u": nearest.u[:, None], "v": nearest.v[:, None]}
    return np.where(hit, nearest.s, np.nan)[:, None], normals, extra


# --- the visible hit, and its color -----------------------------------------------


def _facing(scene, rays: RaySetup, ray, normals):
    """Unit eye-space normals of hits on the given rays, and whether each is on a front face."""
    nmat = transform.normal_matrix(rays.modelview)
    with np.errstate(invalid="ignore", divide="ignore"):
        n_eye = normals @ nmat.T
        n_eye = n_eye / np.linalg.norm(n_eye, axis=-1, keepdims=True)
    # Outward and toward the viewer is a counter-clockwise face in the window,
    # unless the object says cw or its model matrix mirrors (each flips it).
    flip = (scene.objects[0].front_face == "cw") != (np.linalg.det(rays.modelview[:3, :3]) < 0)
    front = (_dot(n_eye, rays.eye_direction[ray]) < 0) != flip
    return n_eye, front


def _acceptable(scene, rays: RaySetup, ray, s, normals):
    """Hits the renderer would draw: between the near and far planes, not culled."""
    n_eye, front = _facing(scene, rays, ray, normals)
    ok = np.isfinite(s) & (s >= 0.0) & (s <= rays.length[ray]) & np.all(np.isfinite(n_eye), axis=-1)
    cull = scene.render.cull
    if cull != "none":
        ok &= front if cull == "back" else ~front
    return ok


@dataclass
class _Hits:
    covered: np.ndarray     # (M,)
    s: np.ndarray           # (M,)
    points: np.ndarray      # (M, 3) eye space
    normals: np.ndarray     # (M, 3) eye space, unit, outward
    front: np.ndarray       # (M,) a front face (the renderer's winding rule)
    slot: np.ndarray        # (M,) which candidate won


def _first_visible(scene, rays: RaySetup, s, normals) -> _Hits:
    """Of K candidates per ray, the nearest one the renderer would draw."""
    m, k = s.shape
    ray = np.repeat(np.arange(m), k)
    flat_normals = normals.reshape(-1, 3)
    ok = _acceptable(scene, rays, ray, s.reshape(-1), flat_normals).reshape(m, k)
    key = np.where(ok, s, np.inf)
    slot = np.argmin(key, axis=1)
    rows = np.arange(m)
    covered = np.isfinite(key[rows, slot])
    s_hit = np.where(covered, key[rows, slot], np.nan)
    n_eye, front = _facing(scene, rays, rows, normals[rows, slot])
    p_obj = rays.origin + s_hit[:, None] * rays.direction
    return _Hits(covered, s_hit, transform.transform_points(rays.modelview, p_obj), n_eye,
                 front & covered, slot)


def _light(scene, rays: RaySetup, normals, points, material, colors):
    """light_vertices, called as the pipeline calls it: the same kernel, the same plan of terms."""
    lights = pack_lights(scene.lights, rays.view, specular=scene.render.specular)
    return lit_vertices(normals, points, material, colors, lights,
                        np.asarray(scene.light_model.ambient, dtype=np.float64), make_plan(scene).features)


def _shade(scene, rays: RaySetup, hits: _Hits):
    """Colors (M, 3) and specular terms (M,) of the covered rays, the lit normals and back flags.

    The specular term is the same call with black standing in for the
    ambient and diffuse colors (GL_COLOR_MATERIAL's slot) and no emission:
    what remains is the specular sum, clamped as the color is.
    """
    obj = scene.objects[0]
    two_side = scene.light_model.two_side
    back = hits.covered & ~hits.front & two_side
    normals = np.where(back[:, None], -hits.normals, hits.normals)
    color = np.zeros((len(normals), 3))
    specular = np.zeros((len(normals), 3))
    for side, material in ((False, obj.material), (True, obj.back_material or obj.material)):
        idx = np.flatnonzero(hits.covered & (back == side))
        if idx.size == 0:
            continue
        packed = pack_material(material)
        color[idx] = _light(scene, rays, normals[idx], hits.points[idx], packed, np.zeros((0, 3)))
        packed[M_EMI:M_EMI + 3] = 0.0
        specular[idx] = _light(scene, rays, normals[idx], hits.points[idx], packed, np.zeros((idx.size, 3)))
    idx = np.flatnonzero(hits.covered)
    return idx, color[idx], specular[idx].max(axis=1), normals, back


def _candidates(scene, rays: RaySetup, start_grid: int):
    kind = measured_kind(scene)
    mesh = scene.objects[0].mesh
    o, d = rays.origin, rays.direction
    if kind == "sphere":
        return (*sphere_hits(o, d, mesh.param("radius")), {})
    if kind == "plane":
        return (*plane_hits(o, d, mesh.param("size")), {})
    if kind == "torus":
        return (*torus_hits(o, d, mesh.param("inner"), mesh.param("outer")), {})
    return teapot_hits(scene, rays, start_grid)


def reference_image(scene, *, start_grid: int = TEAPOT_START_GRID) -> Reference:
    """The exact image of the scene's first object at the scene's [render] size."""
    t0 = time.perf_counter()
    rays = ray_setup(scene)
    s, normals, extra = _candidates(scene, rays, start_grid)
    hits = _first_visible(scene, rays, s, normals)
    idx, color, specular, lit_normals, back = _shade(scene, rays, hits)
    shape = (rays.height, rays.width)
    image = np.empty((len(s), 3))
    image[:] = scene.render.background
    image[idx] = color
    spec = np.zeros(len(s))
    spec[idx] = specular
    nan3 = np.where(hits.covered[:, None], 1.0, np.nan)
    rows = np.arange(len(s))
    detail = {name: np.where(hits.covered, a[rows, hits.slot], np.nan).reshape(shape) for name, a in extra.items()}
    if extra:
        detail["s"] = hits.s.reshape(shape)
    covered = hits.covered.reshape(shape)
    points = (hits.points * nan3).reshape(*shape, 3)
    edges = discontinuities(points, (hits.normals * nan3).reshape(*shape, 3), covered,
                            rays.eye_direction.reshape(*shape, 3))
    return Reference(color=image.reshape(*shape, 3), covered=covered, specular=spec.reshape(shape),
                     points=points, normals=(lit_normals * nan3).reshape(*shape, 3), back=back.reshape(shape),
                     edges=edges, detail=detail, seconds=time.perf_counter() - t0)


def discontinuities(points, normals, covered, directions):
    """Pixels on either side of a jump in depth or a crease between 8-neighbours' hits.

    Inside the outline, too, a tessellation moves edges that no shading
    mode can: where the near part of a torus passes over the far part (the
    hit jumps along the ray) and where the spout pierces the body (the
    normal turns abruptly). Such pairs are told apart from a smooth surface
    without any scale: the step between the two hits runs within
    atan(1/16) = 3.6 degrees of the ray, or their normals differ by more
    than CREASE_DEGREES.
    """
    unit = directions / np.linalg.norm(directions, axis=-1, keepdims=True)
    edges = np.zeros(covered.shape, bool)
    cos_crease = np.cos(np.radians(CREASE_DEGREES))
    for dy, dx in ((0, 1), (1, 0), (1, 1), (1, -1)):   # each unordered pair of neighbours once
        other = np.stack([_shifted(points[..., c], dy, dx, np.nan) for c in range(3)], axis=-1)
        other_n = np.stack([_shifted(normals[..., c], dy, dx, np.nan) for c in range(3)], axis=-1)
        both = covered & _shifted(covered, dy, dx, False)
        step = other - points
        along = _dot(step, unit)
        across = np.linalg.norm(step - along[..., None] * unit, axis=-1)
        with np.errstate(invalid="ignore"):
            pair = both & ((np.abs(along) > 16.0 * across) | (_dot(normals, other_n) < cos_crease))
        edges |= pair | _shifted(pair, -dy, -dx, False)
    return edges


# --- the exact picture of the edges: area coverage ------------------------------------

AREA_SUBPIXELS = 16   # 16 x 16 rays a pixel: coverage in steps of 1/256, the 8-bit quantization's


def area_points(n: int = AREA_SUBPIXELS) -> np.ndarray:
    """(n * n, 2) positions in the unit pixel: the n x n grid's cells, each point moved within its
    cell so that no two points share an x or a y (an n-rooks pattern): a straight edge along either
    axis is then resolved in steps of 1/n^2, not 1/n."""
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    x = (i + (j + 0.5) / n) / n
    y = (j + (i + 0.5) / n) / n
    return np.column_stack((x.reshape(-1), y.reshape(-1)))


@dataclass
class EdgeReference:
    """The exact picture where the outline crosses pixels: each pixel's color the mean over its area.

    mask: (H, W) the pixels the outline covers in part (0 < coverage < 1);
    color: (H, W, 3) their exact colors (elsewhere the point reference's);
    coverage: (H, W) the covered fraction of every pixel near the outline.
    """

    mask: np.ndarray
    color: np.ndarray
    coverage: np.ndarray
    seconds: float = 0.0


def edge_reference(scene, reference: Reference, n: int = AREA_SUBPIXELS) -> EdgeReference | None:
    """The area-exact colors of the outline's pixels, by n x n rays a pixel (area_points) over the
    pixels within two of the point reference's outline; None for the teapot, whose hits are
    searched, not solved."""
    if measured_kind(scene) not in ("sphere", "torus", "plane"):
        return None
    t0 = time.perf_counter()
    near_outline = _dilate(_dilate(_outline(reference.covered)))
    ys, xs = np.nonzero(near_outline)
    sub = area_points(n)
    px = xs[:, None] + sub[None, :, 0]
    py = ys[:, None] + sub[None, :, 1]
    rays = ray_setup(scene, np.column_stack((px.reshape(-1), py.reshape(-1))))
    s, normals, _ = _candidates(scene, rays, TEAPOT_START_GRID)
    hits = _first_visible(scene, rays, s, normals)
    idx, color, _, _, _ = _shade(scene, rays, hits)
    rgb = np.empty((len(hits.covered), 3))
    rgb[:] = scene.render.background
    rgb[idx] = color
    per_pixel = rgb.reshape(len(xs), n * n, 3).mean(axis=1)
    fraction = hits.covered.reshape(len(xs), n * n).mean(axis=1)
    coverage = reference.covered.astype(np.float64)
    coverage[ys, xs] = fraction
    exact = reference.color.copy()
    exact[ys, xs] = per_pixel
    mask = (coverage > 0.0) & (coverage < 1.0)
    return EdgeReference(mask=mask, color=exact, coverage=coverage, seconds=time.perf_counter() - t0)


def _outline(covered):
    """Pixels with a 4-neighbour of the other coverage."""
    edge = np.zeros_like(covered)
    edge[1:] |= covered[1:] != covered[:-1]
    edge[:-1] |= covered[1:] != covered[:-1]
    edge[:, 1:] |= covered[:, 1:] != covered[:, :-1]
    edge[:, :-1] |= covered[:, 1:] != covered[:, :-1]
    return edge
