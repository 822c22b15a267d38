"""The example scenes in scenes/: each renders in every mode, covers the part
of the picture its geometry says it should, and shows what it was made to
show (the spot's pool of light, k_d rising along a row, highlights growing
with k_s).

Where a picture is located or bounded, the numbers come from the scene's
geometry through gluLookAt / gluPerspective / glOrtho written out again
here, not from the renderer's own transform code, so a mistake there
cannot cancel itself out.
"""

from __future__ import annotations

import functools
import itertools
import math
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import ConvexHull

import scanshade

SCENES_DIR = Path(__file__).resolve().parents[1] / "scenes"
MODES = ("wireframe", "hidden-line", "unlit", "flat", "gouraud", "phong")
FILLED = ("unlit", "flat", "gouraud", "phong")
LIT = ("flat", "gouraud", "phong")
LINES = ("wireframe", "hidden-line")

# Small, to keep the suite fast, and in each scene's own aspect ratio, so an
# ortho scene's spheres stay round and a perspective scene keeps its framing.
SIZES = {
    "diffuse_spheres": (192, 48),
    "specular_grid": (100, 80),
    "two_lights": (96, 72),
    "desk_lamp": (96, 72),
    "teapot": (96, 72),
    "gouraud_triangle": (40, 30),
}
DEFAULT_SIZE = (96, 72)   # for a scene not listed yet


# --- the camera, once more ------------------------------------------------------

def _look_at(eye, target, up):
    eye, target, up = (np.asarray(v, float) for v in (eye, target, up))
    f = (target - eye) / np.linalg.norm(target - eye)
    s = np.cross(f, up)
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = s, u, -f
    view[:3, 3] = -view[:3, :3] @ eye
    return view


def _projection(camera, width, height):
    n, f = camera.near, camera.far
    if camera.projection == "ortho":
        l, r, b, t = camera.ortho
        return np.array([[2 / (r - l), 0, 0, -(r + l) / (r - l)],
                         [0, 2 / (t - b), 0, -(t + b) / (t - b)],
                         [0, 0, -2 / (f - n), -(f + n) / (f - n)],
                         [0, 0, 0, 1]])
    c = 1 / math.tan(math.radians(camera.fov_y) / 2)
    return np.array([[c * height / width, 0, 0, 0], [0, c, 0, 0],
                     [0, 0, (f + n) / (n - f), 2 * f * n / (n - f)], [0, 0, -1, 0]])


def _model(obj):
    def rot(axis, degrees):
        c, s = math.cos(math.radians(degrees)), math.sin(math.radians(degrees))
        i, j = [(1, 2), (2, 0), (0, 1)][axis]
        m = np.eye(4)
        m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
        return m

    t = np.eye(4)
    t[:3, 3] = obj.translate
    return t @ rot(2, obj.rotate[2]) @ rot(1, obj.rotate[1]) @ rot(0, obj.rotate[0]) @ np.diag([*obj.scale, 1])


def to_window(scene, size, points, model=np.eye(4)):
    """Window coordinates (x right, y up, in pixels) of object-space points."""
    pts = np.asarray(points, float)
    clip = np.hstack([pts, np.ones((len(pts), 1))]) @ (
        _projection(scene.camera, *size) @ _look_at(scene.camera.eye, scene.camera.target, scene.camera.up)
        @ model).T
    assert (clip[:, 3] > 0).all(), "every point in front of the camera"
    ndc = clip[:, :2] / clip[:, 3:]
    return (ndc + 1) * np.array(size) / 2


def pixel_of(scene, size, point):
    """(row, column) of the image, row 0 at the top, of the pixel holding a world point."""
    x, y = to_window(scene, size, [point])[0]
    return size[1] - 1 - int(math.floor(y)), int(math.floor(x))


# --- silhouettes of spheres -----------------------------------------------------

def sphere_vertices(mesh):
    """gluSphere's vertices: r (sin p sin t, sin p cos t, cos p), t = 2 pi i / slices, p = pi j / stacks."""
    r, slices, stacks = mesh.param("radius"), mesh.param("slices"), mesh.param("stacks")
    t = 2 * np.pi * np.arange(slices) / slices
    p = np.pi * np.arange(stacks + 1) / stacks
    sp, cp = np.sin(p)[:, None], np.cos(p)[:, None] * np.ones_like(t)
    return r * np.stack([sp * np.sin(t), sp * np.cos(t), cp], axis=-1).reshape(-1, 3)


def outlines(scene, size):
    """Each sphere's outline in window coordinates, as a convex polygon (counter-clockwise).

    The mesh is convex, so its picture is the convex hull of its projected
    vertices: for gluSphere's 32 slices seen side on, an inscribed 32-gon.
    """
    polygons = []
    for obj in scene.objects:
        assert obj.mesh.primitive == "sphere"
        xy = to_window(scene, size, sphere_vertices(obj.mesh), _model(obj))
        polygons.append(xy[ConvexHull(xy).vertices])
    return polygons


def _inside(polygon, size):
    """Pixels whose center lies inside a convex counter-clockwise polygon, image order."""
    w, h = size
    x, y = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
    inside = np.ones((h, w), bool)
    for a, b in zip(polygon, np.roll(polygon, -1, axis=0)):
        inside &= (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0]) >= 0
    return inside[::-1]


def _area_and_perimeter(polygon):
    hull = ConvexHull(polygon)
    return hull.volume, hull.area  # in 2-D, scipy's "volume" is the area and "area" the perimeter


def _band(parts_lower, parts_upper, size):
    """A coverage band from polygons that lie inside / contain the picture.

    Coverage is decided at pixel centers, so a pixel can be in while the
    shape covers less of it, or out while it covers more: half a pixel
    along each outline is the allowance either way.
    """
    n = size[0] * size[1]
    lo = sum(a - 0.5 * p for a, p in map(_area_and_perimeter, parts_lower))
    hi = sum(a + 0.5 * p for a, p in map(_area_and_perimeter, parts_upper))
    return lo / n, hi / n


def _box(lo, hi):
    return list(itertools.product(*zip(lo, hi)))


# --- the expected coverage of each scene ----------------------------------------

def _spheres_band(scene, size):
    # The six discs (diffuse_spheres), the 20 (specular_grid), the one
    # (two_lights): each exactly the hull of its projected vertices.
    polygons = outlines(scene, size)
    return _band(polygons, polygons, size)


def _corners(mesh):
    """The corners of a primitive's box in its own coordinates (the contract's table)."""
    if mesh.primitive == "cube":
        h = mesh.param("size") / 2
        return _box((-h, -h, -h), (h, h, h))
    if mesh.primitive == "plane":   # in the x-z plane
        h = mesh.param("size") / 2
        return _box((-h, 0.0, -h), (h, 0.0, h))
    if mesh.primitive == "cylinder":
        r = mesh.param("radius")
        return _box((-r, -r, 0.0), (r, r, mesh.param("height")))
    if mesh.primitive == "cone":
        r = mesh.param("base")
        return _box((-r, -r, 0.0), (r, r, mesh.param("height")))
    if mesh.primitive == "sphere":
        r = mesh.param("radius")
        return _box((-r, -r, -r), (r, r, r))
    raise AssertionError(f"no box for {mesh.primitive}")


def _desk_lamp_band(scene, size):
    # At least the table top (the plane, a convex quadrilateral on screen);
    # at most the hull of the top (plane and slab) plus the hull of the box
    # of each other part (legs, the lamp's parts, the paperweight, the
    # glass), the union being no larger than the sum.
    pictures = {}
    for obj in scene.objects:
        pictures.setdefault(obj.mesh.primitive, []).append(to_window(scene, size, _corners(obj.mesh), _model(obj)))
    (plane,) = pictures["plane"]
    top = np.vstack(pictures["plane"] + pictures["cube"])
    parts = [box for kind, boxes in pictures.items() if kind not in ("plane", "cube") for box in boxes]
    return _band([plane[ConvexHull(plane).vertices]], [top] + parts, size)


def _teapot_band(scene, size):
    # glutSolidTeapot(1.0) lies in the box x -1.5..1.75, y -0.75..0.825,
    # z -1..1 (Newell's patches halved and moved down 0.75), which bounds it
    # from above. Its body is a surface of revolution about y whose radius
    # is at least 0.7 from the base (y = -0.75) to the rim (y = 0.45), so
    # that cylinder's picture bounds it from below.
    box = to_window(scene, size, _box((-1.5, -0.75, -1.0), (1.75, 0.825, 1.0)))
    a = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    rim = np.column_stack([0.7 * np.cos(a), np.zeros_like(a), 0.7 * np.sin(a)])
    cylinder = to_window(scene, size, np.vstack([rim + (0, -0.75, 0), rim + (0, 0.45, 0)]))
    return _band([cylinder[ConvexHull(cylinder).vertices]], [box], size)


def _triangle_band(scene, size):
    # The one triangle of meshes/gouraud_triangle.ply, its corners written out here again.
    corners = to_window(scene, size, [[3.3, 2.6, 0.0], [36.7, 9.2, 0.0], [12.5, 27.8, 0.0]])
    return _band([corners], [corners], size)


# scene -> (scene, size) -> (lowest, highest) fraction of pixels that differ
# from the background in the filled modes (unlit, flat, gouraud, phong).
COVERAGE = {
    # six discs of radius 0.8 in a 12 x 3 window: 0.333, 0.307..0.359 with the allowance
    "diffuse_spheres": _spheres_band,
    # twenty discs of radius 0.8 in 10 x 8: 0.499, 0.437..0.562
    "specular_grid": _spheres_band,
    # a unit sphere seen from 4.95 with fov_y 45: 0.146, 0.137..0.154
    "two_lights": _spheres_band,
    # 0.07..0.20: the top alone .. the top and the boxes of the legs and the lamp's parts
    "desk_lamp": _desk_lamp_band,
    # 0.12..0.45: a cylinder inside the teapot .. its bounding box
    "teapot": _teapot_band,
    # one triangle of 390 px^2 in 40 x 30: 0.325, 0.287..0.363 with the allowance
    "gouraud_triangle": _triangle_band,
}

# The line modes draw the mesh's edges: at these sizes the edges are denser
# than the pixels, so they cover at least this fraction of the filled
# picture (hidden-line keeps only the visible edges).
LINE_FILL = {"diffuse_spheres": 0.6, "specular_grid": 0.6, "two_lights": 0.6, "desk_lamp": 0.5, "teapot": 0.5,
             "gouraud_triangle": 0.15}   # one triangle: its outline against its area


# --- rendering, once per scene and mode -------------------------------------------

@functools.cache
def scene(name):
    return scanshade.load_scene(SCENES_DIR / f"{name}.toml")


@functools.cache
def image(name, mode):
    return scanshade.render(scene(name), shading=mode, size=SIZES.get(name, DEFAULT_SIZE))


def covered(name, mode):
    """Where the picture differs from the background."""
    background = np.asarray(scene(name).render.background, np.float32)
    return np.any(image(name, mode) != background, axis=-1)


SCENE_NAMES = sorted(p.stem for p in SCENES_DIR.glob("*.toml"))
EVERY = [pytest.param(s, m, id=f"{s}-{m}") for s in SCENE_NAMES for m in MODES]
# A scene without a band still gets the checks that need none; the test below names it.
BANDED = [p for p in EVERY if p.values[0] in COVERAGE]


def test_every_scene_has_its_size_and_bands():
    unlisted = [name for name in SCENE_NAMES if name not in SIZES.keys() & COVERAGE.keys() & LINE_FILL.keys()]
    assert not unlisted, f"add a size and coverage bands for {unlisted} to this file"


@pytest.mark.parametrize("name", SCENE_NAMES)
def test_scene_starts_with_a_comment_saying_what_it_shows(name):
    lines = (SCENES_DIR / f"{name}.toml").read_text(encoding="utf-8").splitlines()
    assert len(list(itertools.takewhile(lambda line: line.startswith("#"), lines))) >= 3


@pytest.mark.parametrize("name, mode", EVERY)
def test_renders_finite_values_in_range(name, mode):
    img = image(name, mode)
    w, h = SIZES.get(name, DEFAULT_SIZE)
    assert img.shape == (h, w, 3) and img.dtype == np.float32
    assert np.isfinite(img).all()
    assert img.min() >= 0.0 and img.max() <= 1.0


@pytest.mark.parametrize("name, mode", [p for p in BANDED if p.values[1] in FILLED])
def test_coverage_within_the_band_of_the_geometry(name, mode):
    lo, hi = COVERAGE[name](scene(name), SIZES[name])
    assert lo <= covered(name, mode).mean() <= hi


@pytest.mark.parametrize("name, mode", [p for p in BANDED if p.values[1] in LINES])
def test_lines_lie_on_the_object(name, mode):
    lines, filled = covered(name, mode), covered(name, "unlit")
    # An edge's 1-px line may step one pixel past the filled silhouette, no more.
    near = filled.copy()
    near[1:] |= filled[:-1]
    near[:-1] |= filled[1:]
    near[:, 1:] |= near[:, :-1].copy()
    near[:, :-1] |= near[:, 1:].copy()
    assert not (lines & ~near).any()
    assert lines.sum() >= LINE_FILL[name] * filled.sum()


@pytest.mark.parametrize("name", ["diffuse_spheres", "specular_grid", "two_lights"])
@pytest.mark.parametrize("mode", FILLED)
def test_sphere_silhouettes_follow_the_pixel_center_rule(name, mode):
    # Exactly the pixels whose centers the projected outlines hold, up to the
    # vertices' snapping to 1/256 px: a pixel or two per sphere.
    polygons = outlines(scene(name), SIZES[name])
    expected = np.zeros(SIZES[name][::-1], bool)
    for polygon in polygons:
        expected |= _inside(polygon, SIZES[name])
    assert (covered(name, mode) ^ expected).sum() <= 2 * len(polygons)


# --- what each scene is for ---------------------------------------------------------

def _brightness(pixel):
    return float(np.sum(pixel))


def _sphere_centers(name):
    """(row, column) of each sphere's center pixel, in the scene's order."""
    s = scene(name)
    return [pixel_of(s, SIZES[name], obj.translate) for obj in s.objects]


@pytest.mark.parametrize("mode", LIT)
def test_diffuse_spheres_brighten_left_to_right(mode):
    objects = scene("diffuse_spheres").objects
    assert [o.material.diffuse[0] for o in objects] == [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]
    assert [o.translate[0] for o in objects] == sorted(o.translate[0] for o in objects)
    img = image("diffuse_spheres", mode)
    values = [_brightness(img[r, c]) for r, c in _sphere_centers("diffuse_spheres")]
    assert all(a < b for a, b in zip(values, values[1:])), values


@pytest.mark.parametrize("mode", LIT)
def test_black_diffuse_sphere_shows_ambient_only(mode):
    # k_d = 0 and no specular leave a_global * rho_a (the light's ambient is
    # black): 0.2 * 0.5 in every channel, over the whole disc.
    ambient_only = 0.2 * 0.5
    r, c = _sphere_centers("diffuse_spheres")[0]
    np.testing.assert_allclose(image("diffuse_spheres", mode)[r, c], [ambient_only] * 3, atol=1e-6)


@pytest.mark.parametrize("mode", LIT)
def test_specular_highlights_peak_higher_down_each_column(mode):
    s, size = scene("specular_grid"), SIZES["specular_grid"]
    img = image("specular_grid", mode)
    peak = {}
    for obj, outline in zip(s.objects, outlines(s, size)):
        disc = _inside(outline, size)
        peak[obj.translate[0], -obj.translate[1]] = (obj.material.specular[0], img[disc].sum(axis=-1).max())
    for x in sorted({x for x, _ in peak}):
        column = [peak[key] for key in sorted(peak) if key[0] == x]   # top to bottom
        k_s = [k for k, _ in column]
        assert k_s == sorted(k_s) and len(set(k_s)) == 4
        values = [float(v) for _, v in column]
        assert all(a < b for a, b in zip(values, values[1:])), (x, values)


@pytest.mark.parametrize("mode", LIT)
def test_desk_lamp_pool_is_brighter_than_the_rest_of_the_top(mode):
    s, size = scene("desk_lamp"), SIZES["desk_lamp"]
    lamp = s.lights[0]
    x, y, z, _ = lamp.position
    (top,) = [obj.translate[1] for obj in s.objects if obj.mesh.primitive == "plane"]  # the grid on the top
    pool_radius = (y - top) * math.tan(math.radians(lamp.spot_cutoff))
    outside = (1.3, top, 0.75)   # near the top's front right corner
    assert math.hypot(outside[0] - x, outside[2] - z) > pool_radius + 0.3
    img = image("desk_lamp", mode)
    center = img[pixel_of(s, size, (x, top, z))]
    edge = img[pixel_of(s, size, outside)]
    assert _brightness(center) > 2 * _brightness(edge) > 0, (center, edge)


def test_builtin_scene_is_the_scenes_teapot():
    builtin = resources.files("scanshade").joinpath("data", "teapot.toml").read_bytes()
    assert builtin == (SCENES_DIR / "teapot.toml").read_bytes()
