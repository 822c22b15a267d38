"""Hard case 4: clipping extremes.

Vertices 1e6 to 1e9 px outside the viewport, triangles straddling the near
plane at grazing angles, a triangle through the eye point, the eye inside a
mesh, near/far ratios from 1:10 to 1:1e6, and the depth resolution of two
planes 1e-4 apart. Bounds: snapped coordinates stay below 2^28 (1/256 px),
the integer range raster/edges.py's int64 products are proved for; nothing
non-finite reaches a buffer; coverage stays within 1/64 px of the true
(unclipped) triangle, the clipped pieces tile it exactly once; the nearer
plane wins at least 99% of the pixels.
"""

import math

import numpy as np
import pytest
from hypothesis import assume, event, given, strategies as st

from robusthelp import assert_finite_in_range, cover_once, examples, polygon_sides, raster_fixed, render
from robusthelp import one_thread  # noqa: F401  (autouse: the module's kernels on one thread)

import scanshade
from scanshade import frame, plain
from scanshade.geometry import transform
from scanshade.geometry.clip import GUARD_PX, clip_triangles
from scanshade.pipeline import RenderStats
from scanshade.scene.load import scene_from_dict

W, H = 40, 32
TOL = 1.0 / 64          # px: snapping moves a vertex by at most 1/512 px, the guard-band cut by far less


def cross2(a, b):
    return a[0] * b[1] - a[1] * b[0]


def to_window(pos, tris):
    """Clip and divide as the pipeline does: snapped window x, y, and z, 1/w, with the clipped triangles."""
    pos, _, out, src = clip_triangles(pos, np.zeros((len(pos), 0)), tris, W, H)
    xs, ys, zs, iws = frame.window(pos, W, H)
    used = np.unique(out)
    if len(used):
        assert np.isfinite(zs[used]).all() and np.isfinite(iws[used]).all() and (iws[used] > 0).all()
        assert np.abs(xs[used]).max() < 2 ** 28 and np.abs(ys[used]).max() < 2 ** 28
        assert np.abs(xs[used] / 256 - W / 2).max() <= GUARD_PX + 1
    return np.column_stack((xs, ys)), zs, iws, out


def window_to_clip(xy, w):
    """Clip coordinates (x, y, z, w) of window points at clip-space w (z = 0: mid depth)."""
    xy = np.asarray(xy, dtype=np.float64)
    ndc = np.column_stack((2 * xy[:, 0] / W - 1, 2 * xy[:, 1] / H - 1))
    w = np.asarray(w, dtype=np.float64)
    return np.column_stack((ndc * w[:, None], np.zeros(len(xy)), w))


far_point = st.builds(
    lambda angle, exponent, cx, cy: [cx + 10.0 ** exponent * math.cos(angle), cy + 10.0 ** exponent * math.sin(angle)],
    st.floats(0.0, 2 * math.pi), st.floats(6.0, 9.0), st.floats(0.0, W), st.floats(0.0, H))
near_point = st.lists(st.floats(-4.0, W + 4.0), min_size=2, max_size=2)


@examples(80)
@given(points=st.lists(st.one_of(far_point, near_point), min_size=4, max_size=4),
       w=st.lists(st.floats(0.05, 20.0), min_size=4, max_size=4))
def test_far_vertices_are_clipped_into_the_guard_band_and_stay_watertight(points, w):
    # A quad (two triangles sharing the diagonal 0-2) with vertices up to 1e9 px away.
    pts = np.array(points)
    # No fold: 1 and 3 on opposite sides of the shared diagonal 0-2.
    assume(cross2(pts[1] - pts[0], pts[2] - pts[0]) * cross2(pts[2] - pts[0], pts[3] - pts[0]) > 0)
    quad = [[0, 1, 2], [0, 2, 3]]
    fixed, _, _, tris = to_window(window_to_clip(pts, w), np.array(quad))
    mask, frags = cover_once(fixed, tris, W, H)
    assert frags == mask.sum(), "the pieces of a clipped triangle, or the two triangles, overlap"
    ins = [polygon_sides(pts[q], W, H, TOL) for q in quad]
    for (inside, _), q in zip(ins, quad):
        area = cross2(pts[q[1]] - pts[q[0]], pts[q[2]] - pts[q[0]])
        if abs(area) > 1e-3 * np.abs(pts).max():     # not a needle whose own rounding exceeds TOL
            assert mask[inside].all()
    outside = ins[0][1] & ins[1][1]
    assert not mask[outside].any()


def test_a_triangle_a_billion_pixels_wide_covers_the_viewport_exactly():
    pts = np.array([[-1e9, -1e9], [1e9, -3.0], [-7.0, 1e9]])
    fixed, z, iw, tris = to_window(window_to_clip(pts, [1.0, 3.0, 0.5]), np.array([[0, 1, 2]]))
    assert len(tris) >= 1
    mask, frags = cover_once(fixed, tris, W, H)
    inside, outside = polygon_sides(pts, W, H, TOL)
    assert mask[inside].all() and not mask[outside].any() and frags == mask.sum()


# --- the near plane, through the pipeline's own matrices ---------------------------

NEAR, FAR, FOV = 0.1, 100.0, 60.0
PROJ = transform.perspective(FOV, W / H, NEAR, FAR)


def eye_reference(tri_eye):
    """Window polygon of the eye-space triangle clipped to near <= -z <= far, by an independent clipper."""
    poly = [np.asarray(p, float) for p in tri_eye]
    for keep in (lambda p: -p[2] - NEAR, lambda p: FAR + p[2]):
        out = []
        for a, b in zip(poly, poly[1:] + poly[:1]):
            da, db = keep(a), keep(b)
            if da >= 0:
                out.append(a)
            if (da >= 0) != (db >= 0):
                out.append(a + (b - a) * (da / (da - db)))
        poly = out
        if len(poly) < 3:
            return None
    f = 1.0 / math.tan(math.radians(FOV) / 2)
    return np.array([[(f / (W / H) * p[0] / -p[2] + 1) * W / 2, (f * p[1] / -p[2] + 1) * H / 2] for p in poly])


def render_eye_triangle(tri_eye, depth_too=True):
    clip = np.hstack((tri_eye, np.ones((3, 1)))) @ PROJ.T
    fixed, z, iw, tris = to_window(clip, np.array([[0, 1, 2]]))
    mask, frags = cover_once(fixed, tris, W, H)
    assert frags == mask.sum(), "the clipped pieces overlap"
    if len(tris) and depth_too:
        depth, _, ids, _ = raster_fixed(fixed, tris, W, H, z=z, iw=iw)
        assert_finite_in_range(depth[ids >= 0], 0.0, 1.0)
    return mask


coordinate = st.floats(-3.0, 3.0)
depth_coordinate = st.floats(-4.0, 1.0)


def check_eye_triangle(tri, depth_too=True):
    """Render one eye-space triangle and hold it to the independent reference; True when it drew."""
    mask = render_eye_triangle(tri, depth_too)
    ref = eye_reference(list(tri))
    if ref is None:
        assert not mask.any()
        return False
    inside, outside = polygon_sides(ref, W, H, TOL)
    assert not mask[outside].any(), "a pixel outside the visible part of the triangle"
    # Seen nearly edge-on, a triangle is thinner than the snapping grid can hold.
    edge_on = abs(cross2(ref[1] - ref[0], ref[-1] - ref[0])) < 1.0 and len(ref) == 3
    if not edge_on:
        assert mask[inside].all(), "a pixel inside the visible part of the triangle is missing"
    return bool(mask.any())


# Vertices spread over the view cone (x, y in units of their depth), some behind the eye.
cone_vertex = st.builds(lambda x, y, z: (x * (abs(z) + 0.05), y * (abs(z) + 0.05), z),
                        st.floats(-1.2, 1.2), st.floats(-1.2, 1.2), depth_coordinate)


@examples(80)
@given(tri=st.lists(st.one_of(cone_vertex, cone_vertex, st.tuples(coordinate, coordinate, depth_coordinate)),
                    min_size=3, max_size=3),
       graze=st.one_of(st.just(1.0), st.just(1.0), st.floats(0.0, 1.0), st.sampled_from([1e-2, 1e-4, 0.0])),
       through_eye=st.booleans())
def test_triangles_straddling_the_near_plane_cover_their_visible_part(tri, graze, through_eye):
    tri = np.array(tri)
    tri[:, 1] *= graze                 # toward the plane y = 0 through the eye: grazing, edge-on at 0
    if through_eye:
        tri[0] = 0.0                   # a vertex exactly at the eye: clip w = 0
    assume(np.linalg.norm(np.cross(tri[1] - tri[0], tri[2] - tri[0])) > 1e-9)
    event("crosses the near plane" if (tri[:, 2] > -NEAR).any() and (tri[:, 2] < -NEAR).any() else "does not cross")
    event("draws pixels" if check_eye_triangle(tri) else "draws nothing")


def test_many_random_triangles_across_the_near_plane():
    # The same check on 200 seeded triangles that all cross the near plane, a third of
    # them grazing: most must draw, so the check above is not vacuous.
    rng = np.random.default_rng(7)
    drew = 0
    for i in range(200):
        z = np.array([rng.uniform(-4.0, -NEAR), rng.uniform(-NEAR, 1.0), rng.uniform(-4.0, 1.0)])
        xy = rng.uniform(-1.0, 1.0, (3, 2)) * (np.abs(z)[:, None] + 0.05)
        tri = np.column_stack((xy, z))
        if i % 3 == 0:
            tri[:, 1] *= 10.0 ** rng.uniform(-6, -1)
        drew += check_eye_triangle(tri, depth_too=False)
    assert drew > 100


def test_a_triangle_through_the_eye_point_in_its_plane_draws_nothing_and_does_not_fail():
    for tri in ([[0, 0, 0], [1, 0, -1], [-1, 0, -1]], [[0, 0, 0], [0, 1, -2], [0, -1, -2]]):
        assert not render_eye_triangle(np.array(tri, float)).any()


# --- whole frames ---------------------------------------------------------------

def scene(data):
    from pathlib import Path
    return scene_from_dict(data, "robust.toml", Path("."))


def buffers(sc):
    """The depth and id buffers of an unlit frame, through the pipeline's own stages."""
    view, proj = transform.camera_matrices(sc.camera, sc.render.width, sc.render.height)
    parts = [frame.object_part(o, i, sc, view, proj) for i, o in enumerate(sc.objects)]
    items = [(p.clip, np.zeros((len(p.clip), 0)), p.faces) for p in parts]
    depth, _, ids = plain.fill(items, sc, RenderStats(), perspective=True)
    return depth, ids


@pytest.mark.parametrize("mode", ["unlit", "flat", "gouraud", "phong"])
def test_the_eye_inside_a_sphere_sees_it_all_around(mode):
    # Radius 0.2, near 0.1: the triangles to the side are cut by the near plane, yet every
    # view ray within the 60 degree frustum meets the sphere beyond it.
    data = {"render": {"width": W, "height": H, "shading": mode},
            "camera": {"eye": [0.0, 0.0, 0.0], "target": [0.3, 0.2, -1.0], "near": 0.1, "far": 10.0, "fov_y": 60.0},
            "light_model": {"two_side": True},
            "light": [{"position": [0.0, 0.0, 0.0, 1.0], "attenuation": [0.0, 0.0, 1.0]}],
            "object": [{"mesh": {"primitive": "sphere", "radius": 0.2, "slices": 24, "stacks": 12}}]}
    sc = scene(data)
    depth, ids = buffers(sc)
    assert (ids >= 0).all()
    assert_finite_in_range(depth, 0.0, 1.0)
    img = render(sc)
    assert_finite_in_range(img, 0.0, 1.0)


@pytest.mark.parametrize("near, far", [(1.0, 10.0), (0.1, 100.0), (0.01, 1000.0), (1e-3, 1e3), (1e-4, 100.0)])
def test_near_far_ratios_up_to_1e6_keep_the_sphere_in_front_of_the_wall(near, far):
    data = {"render": {"width": W, "height": H, "shading": "unlit"},
            "camera": {"eye": [0.0, 0.0, 5.0], "near": near, "far": far},
            "object": [{"mesh": {"primitive": "plane", "size": 8.0}, "rotate": [90.0, 0.0, 0.0],
                        "translate": [0.0, 0.0, -1.0], "material": {"diffuse": [0.0, 1.0, 0.0]}},
                       {"mesh": {"primitive": "sphere", "slices": 24, "stacks": 12},
                        "material": {"diffuse": [1.0, 0.0, 0.0]}}]}
    sc = scene(data)
    depth, ids = buffers(sc)
    assert_finite_in_range(depth, 0.0, 1.0)
    img = scanshade.render(sc)
    assert_finite_in_range(img, 0.0, 1.0)
    # The sphere's disc (radius 1 at distance 5, fov 45): every pixel well inside it is red.
    f = 1.0 / math.tan(math.radians(22.5))
    yy, xx = np.mgrid[0:H, 0:W] + 0.5
    ndc_x, ndc_y = (2 * xx / W - 1) * (W / H) / f, (1 - 2 * yy / H) / f     # image rows: top first
    disc = np.hypot(ndc_x, ndc_y) < 0.9 / math.sqrt(24)
    assert disc.sum() > 20
    assert (img[disc] == [1.0, 0.0, 0.0]).all()
    assert (img[~disc & (np.hypot(ndc_x, ndc_y) > 1.1 / math.sqrt(24)) & (np.abs(ndc_x) < 0.7)
               & (np.abs(ndc_y) < 0.7)] == [0.0, 1.0, 0.0]).all()


@pytest.mark.parametrize("tilt", [0.0, 30.0, 50.0])
@pytest.mark.parametrize("nearer_first", [True, False])
def test_planes_1e4_apart_at_3_units_resolve_to_the_nearer_one(tilt, nearer_first):
    # near/far 0.1/100: window depth moves by about 1.1e-6 per 1e-4 at 3 units, about 18
    # float32 steps, so LESS on the float32 buffer must pick the nearer plane.
    def wall(offset, color):
        n = np.array([math.sin(math.radians(tilt)), 0.0, math.cos(math.radians(tilt))])
        return {"mesh": {"primitive": "plane", "size": 60.0, "divisions": 6},
                "rotate": [90.0, tilt, 0.0], "translate": (n * offset + [0.0, 0.0, -3.0]).tolist(),
                "material": {"diffuse": color}}
    walls = [wall(0.0, [1.0, 0.0, 0.0]), wall(-1e-4, [0.0, 0.0, 1.0])]     # red is the nearer
    data = {"render": {"width": 64, "height": 48, "shading": "unlit"},
            "camera": {"eye": [0.0, 0.0, 0.0], "target": [0.0, 0.0, -1.0], "near": 0.1, "far": 100.0},
            "object": walls if nearer_first else walls[::-1]}
    img = scanshade.render(scene(data))
    covered = img.any(axis=2)
    assert covered.all()
    red = (img == [1.0, 0.0, 0.0]).all(axis=2)
    assert red.sum() >= 0.99 * covered.sum(), f"{covered.sum() - red.sum()} pixels show the farther plane"
