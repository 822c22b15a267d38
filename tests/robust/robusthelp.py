"""Shared by the robustness tests: hypothesis profiles, exact references, one-call raster helpers.

The references here never walk edges: coverage is decided by exact integer
edge functions over the snapped triangle and values by exact rational
barycentric weights, so a mistake in the DDA or in the stepping cannot
cancel itself out.
"""

from __future__ import annotations

import os
from fractions import Fraction

import numba
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, settings, strategies as st

from scanshade.raster.edges import SUBPIXEL, snap
from scanshade.raster.scanline import rasterize

# --- hypothesis profiles ------------------------------------------------------
# "robust-ci" keeps tests/robust well inside CI's time, also in the bounds-checked
# pass (which compiles every kernel afresh); "robust-deep" is for a long local
# hunt: SCANSHADE_ROBUST_PROFILE=robust-deep pytest tests/robust.
# A deadline makes no sense where the first example compiles kernels.

settings.register_profile(
    "robust-ci", deadline=None, max_examples=30, print_blob=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
settings.register_profile(
    "robust-deep", deadline=None, max_examples=1500, print_blob=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
PROFILE = os.environ.get("SCANSHADE_ROBUST_PROFILE", "robust-ci")
_SCALE = {"robust-ci": 1, "robust-deep": 50}.get(PROFILE, 1)


def examples(n: int) -> settings:
    """The active profile with n examples per test (times 50 in the deep profile)."""
    return settings(settings.get_profile(PROFILE), max_examples=n * _SCALE)


@pytest.fixture(autouse=True, scope="module")
def one_thread():
    """Kernels on one thread for these tiny frames (each test module imports this fixture).

    Thousands of kernel calls on frames of a few hundred pixels: a parallel
    launch costs more than the work, and on a busy machine waiting for the
    other threads costs far more. The image is the same for any thread
    count (raster/scanline.py: bands of a fixed size; tests/test_threads.py).
    """
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(before)


# --- exact references ---------------------------------------------------------

def edge_values(fixed, tri, cx, cy):
    """The three integer edge functions of centers (cx, cy) over triangle tri, oriented by det > 0."""
    p = np.asarray(fixed, dtype=np.int64)[list(tri)]
    det = (p[1, 0] - p[0, 0]) * (p[2, 1] - p[0, 1]) - (p[2, 0] - p[0, 0]) * (p[1, 1] - p[0, 1])
    if det < 0:
        p = p[[0, 2, 1]]
    out = []
    for i in range(3):
        a, b = p[i], p[(i + 1) % 3]
        out.append(((b[0] - a[0]) * (cy - a[1]) - (b[1] - a[1]) * (cx - a[0]), b[0] - a[0], b[1] - a[1]))
    return det, out


def covered_exact(fixed, tri, width, height):
    """Pixel centers inside snapped triangle tri: exact edge functions and the left/bottom tie rule.

    For a counter-clockwise triangle (y up) a center exactly on an edge is in
    when that edge runs downward (a left edge) or runs +x horizontally (a
    bottom edge). Zero area covers nothing.
    """
    yy, xx = np.mgrid[0:height, 0:width].astype(np.int64)
    cx, cy = xx * SUBPIXEL + SUBPIXEL // 2, yy * SUBPIXEL + SUBPIXEL // 2
    det, edges = edge_values(fixed, tri, cx, cy)
    if det == 0:
        return np.zeros((height, width), bool)
    inside = np.ones((height, width), bool)
    for e, dx, dy in edges:
        owns_ties = dy < 0 or (dy == 0 and dx > 0)
        inside &= (e > 0) | ((e == 0) & owns_ties)
    return inside


def exact_count(fixed, tris, width, height):
    """How many of the snapped triangles cover each pixel center, by covered_exact."""
    count = np.zeros((height, width), np.int64)
    for tri in np.asarray(tris).reshape(-1, 3):
        count += covered_exact(fixed, tri, width, height)
    return count


def exact_barycentric(fixed, tri, x, y):
    """Exact rational barycentric weights of the center of pixel (x, y) over snapped triangle tri."""
    p = [(int(a), int(b)) for a, b in np.asarray(fixed, dtype=np.int64)[list(tri)]]
    c = (int(x) * SUBPIXEL + SUBPIXEL // 2, int(y) * SUBPIXEL + SUBPIXEL // 2)

    def cross(a, b, q):
        return (b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0])

    det = cross(p[0], p[1], p[2])
    return [Fraction(cross(p[1], p[2], c), det), Fraction(cross(p[2], p[0], c), det),
            Fraction(cross(p[0], p[1], c), det)]


def barycentric_grid(fixed, width, height):
    """(H, W, 3) float64 barycentric weights of every pixel center over one snapped triangle.

    Computed from the exact integer edge functions (one rounding each), so it
    is accurate to about 1e-16 for any triangle, long or thin.
    """
    p = np.asarray(fixed, dtype=np.int64)
    yy, xx = np.mgrid[0:height, 0:width].astype(np.int64)
    cx, cy = xx * SUBPIXEL + SUBPIXEL // 2, yy * SUBPIXEL + SUBPIXEL // 2

    def cross(a, b):
        return (b[0] - a[0]) * (cy - a[1]) - (b[1] - a[1]) * (cx - a[0])

    det = float((p[1, 0] - p[0, 0]) * (p[2, 1] - p[0, 1]) - (p[2, 0] - p[0, 0]) * (p[1, 1] - p[0, 1]))
    return np.stack([cross(p[1], p[2]) / det, cross(p[2], p[0]) / det, cross(p[0], p[1]) / det], axis=-1)


# --- the rasterizer, called once ------------------------------------------------

def raster_fixed(fixed, tris, width, height, *, z=None, iw=None, attrs=None, perspective=True,
                 attr_buf=None, stepping="incremental"):
    """rasterize() on already snapped vertices; defaults: z = 0.5, 1/w = 1, no attributes."""
    fixed = np.asarray(fixed, dtype=np.int64)
    n = len(fixed)
    tris = np.asarray(tris, dtype=np.int64).reshape(-1, 3)
    z = np.full(n, 0.5) if z is None else np.asarray(z, float)
    iw = np.ones(n) if iw is None else np.asarray(iw, float)
    attrs = np.zeros((n, 0)) if attrs is None else np.asarray(attrs, float).reshape(n, -1)
    return rasterize(fixed[:, 0].copy(), fixed[:, 1].copy(), z, iw, attrs, tris,
                     np.arange(len(tris), dtype=np.int32), width=width, height=height,
                     perspective=perspective, attr_buf=attr_buf, stepping=stepping)


def cover_once(fixed, tris, width, height):
    """(covered mask, fragments) with every fragment passing the depth test.

    Each triangle gets its own depth, nearer than every triangle before it,
    so a pixel covered k times writes k fragments: fragments equal to the
    number of covered pixels means no pixel is covered twice, all in one
    rasterizer call (the DDA walk for all triangles together, in bands).
    """
    fixed = np.asarray(fixed, dtype=np.int64)
    tris = np.asarray(tris, dtype=np.int64).reshape(-1, 3)
    n = len(tris)
    if n == 0:
        return np.zeros((height, width), bool), 0
    own = fixed[tris.reshape(-1)]
    z = np.repeat(1.0 - (np.arange(n) + 1.0) / (n + 2.0), 3)
    _, _, ids, frags = raster_fixed(own, np.arange(3 * n).reshape(-1, 3), width, height, z=z)
    return ids >= 0, frags


def assert_finite_in_range(values, lo, hi):
    """Every value finite and inside [lo, hi] as float32 can hold them (rounding is monotonic)."""
    values = np.asarray(values)
    assert np.isfinite(values).all(), "NaN or inf in a buffer"
    lo32, hi32 = np.float32(lo), np.float32(hi)
    assert (values >= lo32).all() and (values <= hi32).all(), (values.min(), values.max(), lo, hi)


def snapped(points):
    return snap(np.asarray(points, dtype=np.float64))


# --- strategies: hard triangles ------------------------------------------------

def egcd(a: int, b: int):
    """Extended Euclid: (g, x, y) with a x + b y = g = gcd(a, b)."""
    if b == 0:
        return a, 1, 0
    g, x, y = egcd(b, a % b)
    return g, y, x - (a // b) * y


@st.composite
def lattice_slivers(draw, width=32, height=32, reach=2 ** 25):
    """Snapped triangles of doubled area 1..3 (1/256 px units) with a vertex on a pixel center.

    The other two vertices may lie far out in the guard band: the thinnest
    triangles there are, long, with gradients near 2^33 per pixel, which
    still cover the pixel center at their vertex (or on an edge).
    """
    cx = SUBPIXEL * draw(st.integers(0, width - 1)) + SUBPIXEL // 2
    cy = SUBPIXEL * draw(st.integers(0, height - 1)) + SUBPIXEL // 2
    dx = draw(st.integers(1, reach)) * draw(st.sampled_from([1, -1]))
    dy = draw(st.integers(-reach, reach))
    g = int(np.gcd(dx, dy))
    dx, dy = dx // g, dy // g
    _, x, y = egcd(abs(dx), abs(dy))              # |dx| x + |dy| y = 1
    k = draw(st.sampled_from([1, 2, 3, -1, -2, -3]))
    u, v = -y * (1 if dy >= 0 else -1) * k, x * (1 if dx >= 0 else -1) * k   # dx v - dy u = k
    t = draw(st.integers(-3, 3))
    pts = np.array([[cx + dx, cy + dy], [cx + u + t * dx, cy + v + t * dy], [cx, cy]], dtype=np.int64)
    pts = pts[draw(st.permutations([0, 1, 2]))]
    assume(np.abs(pts).max() < 2 ** 28)
    return pts


@st.composite
def thin_triangles(draw, width=32, height=32):
    """Float window triangles thinner than a pixel: tiny areas, near-collinear, sub-pixel spans."""
    kind = draw(st.sampled_from(["area", "collinear", "needle", "centers", "point"]))
    coord = st.floats(-8.0, max(width, height) + 8.0, allow_nan=False)
    a = np.array([draw(coord), draw(coord)])
    b = np.array([draw(coord), draw(coord)])
    if kind == "centers":
        a, b = np.floor(a) + 0.5, np.floor(b) + 0.5
    d = b - a
    length = float(np.hypot(*d))
    assume(length > 1e-3)
    normal = np.array([-d[1], d[0]]) / length
    t = draw(st.floats(-0.5, 1.5))
    if kind == "area":            # doubled input area 1e-12 .. 1 px^2
        area = 10.0 ** draw(st.floats(-12.0, 0.0))
        c = a + t * d + normal * area / length
    elif kind == "collinear":
        c = a + t * d + normal * 10.0 ** draw(st.floats(-9.0, -1.0)) * draw(st.sampled_from([-1.0, 1.0]))
    elif kind == "needle":        # one edge shorter than a pixel: spans of width < 1 px
        c = b + np.array([draw(st.floats(-0.9, 0.9)), draw(st.floats(-0.9, 0.9))])
    elif kind == "centers":       # on pixel centers and the 1/256 grid around them
        c = a + np.round(t * 4) / 4 * d + draw(st.sampled_from([-1.0, 0.0, 1.0])) * normal / SUBPIXEL
    else:                         # all three vertices within 1e-6 px
        b = a + np.array([draw(st.floats(-1e-6, 1e-6)), draw(st.floats(-1e-6, 1e-6))])
        c = a + np.array([draw(st.floats(-1e-6, 1e-6)), draw(st.floats(-1e-6, 1e-6))])
    return np.array([a, b, c])


# --- polygons ---------------------------------------------------------------------

def polygon_sides(ring, width, height, margin):
    """(inside, outside): pixel centers inside / outside the simple polygon `ring` by more than margin px."""
    ring = np.asarray(ring, dtype=np.float64)
    yy, xx = np.mgrid[0:height, 0:width] + 0.5
    crossings = np.zeros((height, width), bool)
    dist = np.full((height, width), np.inf)
    for a, b in zip(ring, np.roll(ring, -1, axis=0)):
        straddles = (a[1] > yy) != (b[1] > yy)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):   # used only where it straddles
            x_cross = a[0] + (yy - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
        crossings ^= straddles & (xx < x_cross)
        d = b - a
        t = np.clip(((xx - a[0]) * d[0] + (yy - a[1]) * d[1]) / max(d @ d, 1e-300), 0.0, 1.0)
        dist = np.minimum(dist, np.hypot(xx - (a[0] + t * d[0]), yy - (a[1] + t * d[1])))
    far = dist > margin
    return crossings & far, ~crossings & far


# --- one lighting kernel variant ------------------------------------------------

def general_features(scene=None, *, local_viewer=False) -> int:
    """Every lighting term compiled in, the scene's own choice of v kept.

    The kernels specialize on these bits (shading/plan.py); rendering every
    test scene with its general path keeps the variants to two, one per
    local viewer setting, however the lights are set up. The specular
    formula is not a compiled bit: the light rows carry it
    (lighting.pack_lights), and a render packs the scene's own.
    """
    from scanshade.shading import plan

    if scene is not None:
        local_viewer = scene.light_model.local_viewer
    return (plan.kernel_bits(plan.ALL_FEATURES) & ~plan.LOCAL_VIEWER) | (plan.LOCAL_VIEWER if local_viewer else 0)


def render(scene):
    """A frame of a loaded scene through its general lighting path (general_features)."""
    import scanshade

    return scanshade.render(scene, features=general_features(scene))


FEATURES_ARG = {"light_vertices": 6, "shade_pixels": 8}   # where each kernel takes its feature bits


def call_lighting(kernel, *args):
    """A lighting kernel called with its feature bits as a compile-time constant.

    Through the pipeline's own entry (shading/variants.py) when it is there,
    which looks the specialized variant up once instead of letting Numba
    retry the generic signature on every call.
    """
    try:
        from scanshade.shading.variants import call_variant
    except ImportError:
        return kernel(*args)
    return call_variant(kernel, FEATURES_ARG[kernel.__name__], *args)
