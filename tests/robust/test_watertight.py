"""Hard case 3: watertight under any transform.

Vertices are snapped to the contract's 1/256-px grid, so a shared edge is
the same pair of integer points from both of its triangles and is walked
identically. Planar tilings (jittered grids, fans, vertices on pixel
centers) under random similarity transforms cover every pixel center inside
them exactly once; closed convex meshes with cull = "back" (or "front")
under random cameras cover every pixel of their silhouette exactly once.
Counts come from one rasterizer call in which every fragment passes the
depth test (robusthelp.cover_once), and are checked against exact edge
functions.
"""

import math
import os
import tempfile
from pathlib import Path

import numpy as np
from hypothesis import assume, given, strategies as st
from scipy.spatial import ConvexHull

from robusthelp import cover_once, examples, exact_count, polygon_sides, snapped
from robusthelp import one_thread  # noqa: F401  (autouse: the module's kernels on one thread)

from scanshade import frame
from scanshade.geometry import transform
from scanshade.geometry.clip import clip_triangles
from scanshade.scene.load import scene_from_dict

W = H = 48


# --- planar tilings -------------------------------------------------------------

def grid(n, jitter, rng):
    """An n x n vertex grid on [0, 1]^2, inner vertices jittered, each cell split along a random diagonal."""
    g = np.stack(np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 1, n)), -1).reshape(-1, 2)
    inner = ((g > 0) & (g < 1)).all(axis=1)
    g[inner] += rng.uniform(-jitter, jitter, (inner.sum(), 2)) / (n - 1)
    tris = []
    for i in range(n - 1):
        for j in range(n - 1):
            a = i * n + j
            quad = [a, a + 1, a + n + 1, a + n]
            tris += ([[quad[0], quad[1], quad[2]], [quad[0], quad[2], quad[3]]] if rng.random() < 0.5
                     else [[quad[0], quad[1], quad[3]], [quad[1], quad[2], quad[3]]])
    ring = [k for k in range(n)] + [k * n + n - 1 for k in range(1, n)] \
        + [n * n - 1 - k for k in range(1, n)] + [(n - 1 - k) * n for k in range(1, n - 1)]
    return g, np.array(tris), np.array(ring)


def fan(k, rng):
    """A center and k ring vertices on the unit circle, no angular gap of pi or more (a convex ring)."""
    angles = np.sort(rng.uniform(0, 2 * np.pi, k))
    gaps = np.diff(np.concatenate((angles, [angles[0] + 2 * np.pi])))
    if gaps.max() >= 0.9 * np.pi:
        angles = np.linspace(0, 2 * np.pi, k, endpoint=False) + rng.uniform(0, 2 * np.pi)
    pts = np.vstack(([0.0, 0.0], np.column_stack((np.cos(angles), np.sin(angles)))))
    tris = np.array([[0, 1 + i, 1 + (i + 1) % k] for i in range(k)])
    return pts, tris, np.arange(1, k + 1)


@st.composite
def tilings(draw):
    kind = draw(st.sampled_from(["jittered grid", "fan", "grid on centers", "fan on a center"]))
    rng = np.random.default_rng(draw(st.integers(0, 2 ** 32 - 1)))
    theta = draw(st.floats(0.0, 2 * math.pi))
    size = draw(st.floats(10.0, 40.0))
    if kind.startswith("fan"):
        pts, tris, ring = fan(draw(st.integers(3, 40)), rng)
        pts = pts * (size / 2)
    else:
        n = draw(st.integers(2, 9))
        pts, tris, ring = grid(n, 0.0 if kind == "grid on centers" else draw(st.floats(0.0, 0.2)), rng)
        pts = (pts - 0.5) * size
        if kind == "grid on centers":
            theta = draw(st.sampled_from([0.0, 0.5, 1.0, 1.5])) * math.pi + (0.0 if n * 4 > size else theta)
    c, s = math.cos(theta), math.sin(theta)
    center = np.array([draw(st.floats(8.0, 40.0)), draw(st.floats(8.0, 40.0))])
    pts = pts @ np.array([[c, s], [-s, c]]) + center
    if kind == "grid on centers":
        pts = np.floor(pts) + 0.5
    elif kind == "fan on a center":
        pts[0] = np.floor(pts[0]) + 0.5
    return kind, pts, tris, ring


def orientations(fixed, tris):
    p = fixed[tris]
    return np.sign((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                   - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1]))


@examples(120)
@given(tiling=tilings())
def test_planar_tilings_cover_every_inside_pixel_exactly_once(tiling):
    kind, pts, tris, ring = tiling
    fixed = snapped(pts)
    signs = orientations(fixed, tris)
    assume((signs >= 0).all() or (signs <= 0).all())      # no fold (rounding to centers could make one)
    mask, frags = cover_once(fixed, tris, W, H)
    assert frags == mask.sum(), "a pixel is covered twice"
    count = exact_count(fixed, tris, W, H)
    assert count.max() <= 1
    np.testing.assert_array_equal(mask, count == 1)
    inside, outside = polygon_sides(fixed[ring] / 256.0, W, H, 1.0 / 64)
    assert mask[inside].all(), "a pixel inside the tiling is not covered"
    assert not mask[outside].any()


# --- closed convex meshes through the pipeline ------------------------------------

def convex_obj(points):
    """OBJ text of the convex hull of points, faces counter-clockwise seen from outside."""
    hull = ConvexHull(points)
    center = points.mean(axis=0)
    faces = []
    for f in hull.simplices:
        a, b, c = points[f]
        if np.cross(b - a, c - a) @ (a - center) < 0:
            f = f[[0, 2, 1]]
        faces.append(f)
    lines = [f"v {float(x)!r} {float(y)!r} {float(z)!r}" for x, y, z in points]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    return "\n".join(lines) + "\n"


def unit(v):
    return v / np.linalg.norm(v)


@st.composite
def convex_scenes(draw, folder):
    rng = np.random.default_rng(draw(st.integers(0, 2 ** 32 - 1)))
    source = draw(st.sampled_from(["hull", "hull", "cube", "sphere", "cylinder", "cone"]))
    if source == "hull":
        n = draw(st.integers(4, 40))
        points = rng.normal(size=(n, 3))
        points /= np.linalg.norm(points, axis=1, keepdims=True)
        handle, name = tempfile.mkstemp(suffix=".obj", dir=folder)   # a new name: no mesh cache can mix them up
        os.close(handle)
        path = Path(name)
        path.write_text(convex_obj(points))
        mesh = path.name
    elif source == "sphere":
        mesh = {"primitive": "sphere", "slices": draw(st.integers(3, 12)), "stacks": draw(st.integers(2, 8))}
    elif source in ("cylinder", "cone"):
        mesh = {"primitive": source, "slices": draw(st.integers(3, 12))}
    else:
        mesh = "cube"
    scale = [draw(st.floats(0.3, 2.0)) for _ in range(3)]
    rotate = [draw(st.floats(-180.0, 180.0)) for _ in range(3)]
    radius = 2.0 * max(scale)                      # bounds every primitive and hull above
    direction = unit(rng.normal(size=3))
    distance = draw(st.floats(1.5, 6.0)) * radius
    target = rng.normal(size=3) * 0.1 * radius
    up = rng.normal(size=3)
    assume(np.linalg.norm(np.cross(direction, up)) > 1e-3 * np.linalg.norm(up))
    perspective = draw(st.booleans())
    camera = {"eye": (target + direction * distance).tolist(), "target": target.tolist(), "up": up.tolist(),
              "projection": "perspective" if perspective else "ortho",
              "fov_y": draw(st.floats(30.0, 90.0)), "ortho": [-radius, radius, -radius, radius],
              "near": (distance - radius) * 0.5, "far": (distance + radius) * 2.0}
    return {"render": {"width": W, "height": H, "shading": "unlit"}, "camera": camera,
            "object": [{"mesh": mesh, "scale": scale, "rotate": rotate,
                        "front_face": draw(st.sampled_from(["ccw", "cw"]))}]}


def window_triangles(data, folder, cull):
    data = dict(data, render=dict(data["render"], cull=cull))
    scene = scene_from_dict(data, str(Path(folder) / "scene.toml"), Path(folder))
    view, proj = transform.camera_matrices(scene.camera, W, H)
    part = frame.object_part(scene.objects[0], 0, scene, view, proj)
    pos, _, tris, _ = clip_triangles(part.clip, np.zeros((len(part.clip), 0)), part.faces, W, H)
    xs, ys, _, _ = frame.window(pos, W, H)
    return np.column_stack((xs, ys)), tris


FOLDER = tempfile.TemporaryDirectory(prefix="scanshade-watertight-")


@examples(60)
@given(data=convex_scenes(FOLDER.name), cull=st.sampled_from(["back", "front"]))
def test_convex_meshes_cover_their_silhouette_exactly_once(data, cull):
    # With front_face = "cw" the other half of the faces is culled: still one layer.
    fixed_all, tris_all = window_triangles(data, FOLDER.name, "none")
    silhouette = exact_count(fixed_all, tris_all, W, H) > 0
    assume(silhouette.any())
    fixed, tris = window_triangles(data, FOLDER.name, cull)
    mask, frags = cover_once(fixed, tris, W, H)
    assert frags == mask.sum(), f"{frags - mask.sum()} pixels covered twice"
    np.testing.assert_array_equal(mask, silhouette)
