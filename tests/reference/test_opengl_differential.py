"""scanshade's pictures against OpenGL's own (Mesa's OSMesa, llvmpipe inside).

The contract promises OpenGL 1.x fixed-function pictures, so OpenGL is
asked for the same frames and the two are compared pixel by pixel. Both
draw the same triangles (scanshade.pipeline.object_mesh), so what is tested
is everything after the mesh: matrices, normals, lighting, clipping,
snapping, the fill rule, interpolation, depth, culling, two-sided lighting.

Bounds, on the pixels both renderers cover:
- lit modes: PSNR >= 45 dB (linear values, peak 1) and at least 99.5 % of
  pixels within 2/255 per channel (8-bit values, floor(255 c + 0.5));
- unlit: equal 8-bit values on every pixel inside a face; on edges between
  colors in both pictures (ties at folds, see _edge_differences) on all but
  0.1 % of the pixels;
- coverage: the covered sets may differ only in a 1-px band along
  silhouettes, and by fewer than 1 % of the covered pixels.

Per-pixel `phong` and `specular = "phong"` have no fixed-function
counterpart; gl_reference evaluates them in a GLSL 1.20 program, which is
first checked against fixed-function OpenGL where both exist.

The frames are small (about 320 x 240) so the whole module runs in seconds.
docs/opengl-differences.md lists what was measured and every difference.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import gl_reference

_missing = gl_reference.unavailable()
if _missing is not None:
    pytest.skip(f"OpenGL reference not available: {_missing}. "
                f"Install it with: {gl_reference.INSTALL_HINT}", allow_module_level=True)

import scanshade  # noqa: E402  (after the skip: nothing to do without OpenGL)
from scanshade.scene.load import scene_from_dict  # noqa: E402

SCENES = Path(__file__).resolve().parents[2] / "scenes"
PIXELS = 320 * 240            # every frame is scaled to about this many pixels, aspect kept
PSNR_MIN = 45.0
NEAR = 2                      # /255 per channel
NEAR_SHARE_MIN = 0.995
BAND_SHARE_MAX = 0.01


# --- scenes ---------------------------------------------------------------

def _inline(data: dict):
    return scene_from_dict(data, "<inline>", Path("."))


def _inside_sphere():
    """Two-sided lighting seen from inside a sphere: its back faces, in their own material."""
    return _inline({
        "render": {"width": 320, "height": 240, "background": [0.05, 0.05, 0.05]},
        "camera": {"eye": [0.3, 0.2, 1.0], "target": [0.0, -0.2, -1.0], "fov_y": 70.0, "near": 0.1, "far": 20.0},
        "light_model": {"ambient": [0.2, 0.2, 0.2], "two_side": True, "local_viewer": True},
        "light": [
            # a lamp at the eye, inside the sphere, fading with distance
            {"position": [0.0, 0.0, 0.0, 1.0], "space": "eye", "diffuse": [0.9, 0.9, 0.8],
             "specular": [1.0, 1.0, 1.0], "attenuation": [0.4, 0.15, 0.03]},
            {"position": [0.5, 1.0, 0.5, 0.0], "diffuse": [0.2, 0.3, 0.5], "specular": [0.3, 0.3, 0.3]},
        ],
        "object": [
            {"mesh": {"primitive": "sphere", "radius": 3.0, "slices": 48, "stacks": 24}, "rotate": [-90.0, 0.0, 0.0],
             # the front material would be blue: never seen from inside
             "material": {"ambient": [0.1, 0.1, 0.4], "diffuse": [0.2, 0.3, 0.9], "specular": [0.5, 0.5, 0.5],
                          "shininess": 30.0},
             "back_material": {"ambient": [0.5, 0.3, 0.2], "diffuse": [0.9, 0.5, 0.3],
                               "specular": [0.4, 0.4, 0.4], "shininess": 12.0}},
            # and one object inside, whose front faces face the camera
            {"mesh": "teapot", "translate": [0.0, -0.4, -1.4], "rotate": [0.0, 30.0, 0.0], "scale": 0.6,
             "material": "gold"},
        ],
    })


def _eight_lights():
    """All eight lights in eight colors: directional, local, spot, attenuated, eye and world.

    The floor reaches behind the camera, so it crosses the near plane and
    is clipped; the objects float above it and do not touch each other.
    """
    return _inline({
        "render": {"width": 320, "height": 240, "background": [0.0, 0.0, 0.0]},
        "camera": {"eye": [0.0, 0.6, 4.0], "target": [0.0, -0.2, 0.0], "fov_y": 50.0, "near": 0.5, "far": 30.0},
        "light_model": {"ambient": [0.1, 0.1, 0.1], "local_viewer": True},
        "light": [
            {"position": [0.3, 1.0, 0.5, 0.0], "diffuse": [0.25, 0.25, 0.25], "specular": [0.3, 0.3, 0.3]},
            {"position": [-2.0, 1.5, 1.0, 1.0], "diffuse": [0.7, 0.1, 0.1], "specular": [0.6, 0.2, 0.2],
             "attenuation": [1.0, 0.1, 0.02]},
            {"position": [2.0, 1.5, 1.0, 1.0], "diffuse": [0.1, 0.6, 0.1], "specular": [0.2, 0.8, 0.2],
             "attenuation": [0.5, 0.2, 0.0]},
            {"position": [0.0, 3.0, 0.0, 1.0], "diffuse": [0.2, 0.3, 1.0], "specular": [0.5, 0.5, 1.0],
             "spot_direction": [0.0, -1.0, 0.0], "spot_cutoff": 30.0, "spot_exponent": 10.0},
            {"position": [0.0, 0.0, 0.0, 1.0], "space": "eye", "diffuse": [0.15, 0.12, 0.1],
             "specular": [0.3, 0.3, 0.3]},
            # a spotlight at infinity: spot_i is one constant factor for the whole scene
            {"position": [-1.0, 0.5, 1.0, 0.0], "diffuse": [0.3, 0.2, 0.4], "specular": [0.0, 0.0, 0.0],
             "spot_direction": [1.0, -0.6, -1.0], "spot_cutoff": 60.0, "spot_exponent": 2.0},
            # a hard-edged cone (exponent 0) fixed to the camera
            {"position": [1.0, 1.0, 0.0, 1.0], "space": "eye", "diffuse": [0.5, 0.1, 0.5],
             "specular": [0.4, 0.1, 0.4], "spot_direction": [-0.3, -0.5, -1.0], "spot_cutoff": 25.0},
            # ambient and a little diffuse from below
            {"position": [0.0, -1.0, 0.2, 0.0], "ambient": [0.05, 0.05, 0.1], "diffuse": [0.1, 0.1, 0.0],
             "specular": [0.0, 0.0, 0.0]},
        ],
        "object": [
            {"mesh": {"primitive": "plane", "size": 14.0, "divisions": 28}, "translate": [0.0, -1.0, 0.0],
             "material": {"ambient": [0.5, 0.5, 0.5], "diffuse": [0.6, 0.6, 0.6], "specular": [0.3, 0.3, 0.3],
                          "shininess": 16.0}},
            {"mesh": {"primitive": "sphere", "radius": 0.6, "slices": 40, "stacks": 20},
             "translate": [-1.2, -0.2, 0.0], "rotate": [-90.0, 0.0, 0.0], "material": "silver"},
            {"mesh": "teapot", "translate": [0.4, -0.35, -0.6], "rotate": [0.0, -20.0, 0.0], "scale": 0.55,
             "material": {"preset": "default", "specular": [0.8, 0.8, 0.8], "shininess": 60.0}},
            {"mesh": {"primitive": "torus", "inner": 0.15, "outer": 0.45}, "translate": [1.6, -0.1, 0.6],
             "rotate": [60.0, 0.0, 20.0], "material": "copper"},
        ],
    })


def _transforms():
    """Rotations about every axis, non-uniform and mirroring scales, clockwise front faces.

    The mirrored cube and the cylinder with front_face = "cw" turn their
    window-space winding around; culling and two-sided lighting must
    follow OpenGL's facing rule for them.
    """
    return _inline({
        "render": {"width": 320, "height": 240, "background": [0.2, 0.2, 0.25]},
        "camera": {"eye": [1.0, 1.5, 5.0], "target": [0.0, 0.0, 0.0], "up": [0.1, 1.0, 0.0], "fov_y": 40.0,
                   "near": 1.0, "far": 20.0},
        "light_model": {"two_side": True},
        "light": [
            {"position": [-2.0, 3.0, 4.0, 1.0], "specular": [1.0, 1.0, 1.0]},
            {"position": [1.0, -0.5, 1.0, 0.0], "diffuse": [0.3, 0.3, 0.5], "specular": [0.2, 0.2, 0.3]},
        ],
        "object": [
            {"mesh": "teapot", "translate": [-1.0, 0.6, 0.0], "rotate": [15.0, 40.0, -10.0],
             "scale": [1.0, 0.6, 0.8], "material": "brass"},
            {"mesh": "cube", "translate": [1.1, 0.7, 0.0], "rotate": [30.0, 20.0, 10.0],
             "scale": [-0.9, 0.7, 0.8], "material": "bronze", "back_material": "pewter"},
            {"mesh": {"primitive": "cylinder", "radius": 0.5, "height": 1.0}, "translate": [-0.9, -1.0, 0.5],
             "rotate": [-70.0, 0.0, 25.0], "front_face": "cw", "material": "chrome",
             "back_material": {"ambient": [0.1, 0.3, 0.1], "diffuse": [0.2, 0.8, 0.3]}},
            {"mesh": {"primitive": "cone", "base": 0.6, "height": 1.2}, "translate": [1.0, -1.0, 0.0],
             "rotate": [-100.0, 10.0, 0.0], "scale": [1.0, 1.0, -1.0], "front_face": "cw",
             "material": "polished_silver", "smooth": False},
        ],
    })


def _with_camera(scene, **changes):
    return dataclasses.replace(scene, camera=dataclasses.replace(scene.camera, **changes))


def _teapot_perspective():
    """The teapot program's scene through gluPerspective instead of glOrtho, turned and closer."""
    scene = scanshade.load_scene(SCENES / "teapot.toml")
    teapot = dataclasses.replace(scene.objects[0], rotate=(-10.0, 35.0, 0.0))
    return dataclasses.replace(_with_camera(scene, projection="perspective", fov_y=40.0, eye=(0.0, 1.0, 3.2)),
                               objects=(teapot,))


def _turned_light(scene, degrees):
    """The scene's first light turned about the vertical axis (see _KNIFE_EDGE)."""
    light = scene.lights[0]
    c, s = np.cos(np.radians(degrees)), np.sin(np.radians(degrees))
    x, y, z, w = light.position
    moved = dataclasses.replace(light, position=(c * x + s * z, y, -s * x + c * z, w))
    return dataclasses.replace(scene, lights=(moved, *scene.lights[1:]))


def _file(name):
    def load():
        path = SCENES / f"{name}.toml"
        if not path.exists():
            pytest.skip(f"scenes/{name}.toml is not there")
        return scanshade.load_scene(path)
    return load


def _without_effects(load):
    """The scene with its shadows, textures and transparency switched off: OpenGL here draws none of them."""
    def plain():
        scene = load()
        objects = tuple(dataclasses.replace(o, texture="", material=dataclasses.replace(o.material, alpha=1.0))
                        for o in scene.objects)
        return dataclasses.replace(scene, objects=objects,
                                   render=dataclasses.replace(scene.render, shadows=False),
                                   light_model=dataclasses.replace(scene.light_model, separate_specular=False))
    return plain


SCENE_MAKERS = {
    "teapot": _file("teapot"),                           # the teapot program: ortho, eye-space light
    "diffuse_spheres": _file("diffuse_spheres"),
    "specular_grid": _file("specular_grid"),
    "specular_grid_turned": lambda: _turned_light(_file("specular_grid")(), 1.0),
    "two_lights": _file("two_lights"),                   # perspective, local viewer
    "desk_lamp": _without_effects(_file("desk_lamp")),   # spotlight with attenuation, perspective
    "teapot_perspective": _teapot_perspective,
    "inside_sphere": _inside_sphere,                     # two-sided, distinct back material
    "eight_lights": _eight_lights,                       # all 8 lights; near-plane clipping
    "transforms": _transforms,                           # mirroring, cw, non-uniform scale
}

# specular_grid's light direction (-1, 1, 1) is exactly perpendicular to the
# normal (0, -1/sqrt 2, 1/sqrt 2) of a vertex of its 32 x 16 spheres. There
# n.s = 0 and the contract's [n.s > 0] switches the highlight off; OpenGL's
# float32 arithmetic finds a tiny positive n.s and switches on a highlight of
# max(n.h, 0)^1 = 0.4 (shininess 1). Gouraud and GL_FLAT spread that vertex
# over its triangles. scanshade is right by the contract; the difference is
# the reference's rounding at a discontinuity of the equation, so those two
# cases are expected to miss the bounds, and "specular_grid_turned" (the
# light turned 1 degree) checks the same spheres with all bounds.
_KNIFE_EDGE = pytest.mark.xfail(strict=True, reason="a vertex exactly on the terminator: OpenGL's rounding "
                                "lights a highlight the contract switches off (docs/opengl-differences.md)")


def _sized(scene, **render_changes):
    """The scene at about PIXELS pixels, its aspect ratio kept, with [render] keys changed."""
    r = scene.render
    k = (PIXELS / (r.width * r.height)) ** 0.5
    size = {"width": max(1, round(r.width * k)), "height": max(1, round(r.height * k))}
    return dataclasses.replace(scene, render=dataclasses.replace(r, **size, **render_changes))


# --- the comparison ---------------------------------------------------------

@functools.lru_cache(maxsize=None)
def _coverage(scene):
    """Where scanshade draws: the pixels through which neither of two backgrounds shows.

    Coverage does not depend on how the pixels are shaded, so it is found
    once per scene, size and cull, from the cheapest mode. Were a lit mode
    to miss pixels, they would still count as covered and fail on color.
    """
    plain = dataclasses.replace(scene.render, shading="unlit", specular="blinn")
    first = scanshade.render(dataclasses.replace(scene, render=plain))
    other = tuple(1.0 if c < 0.5 else 0.0 for c in scene.render.background)   # differs in every channel
    second = scanshade.render(dataclasses.replace(scene, render=dataclasses.replace(plain, background=other)))
    covered = np.all(first == second, axis=2)
    covered.flags.writeable = False
    return covered


def scanshade_frame(scene):
    """scanshade's frame and its coverage mask."""
    unshaded = dataclasses.replace(scene, render=dataclasses.replace(scene.render, shading="unlit",
                                                                     specular="blinn"))
    return scanshade.render(scene), _coverage(unshaded)


def _bytes(color):
    return np.floor(255.0 * np.clip(color, 0.0, 1.0) + 0.5).astype(np.int16)


def _grow(mask):
    """mask and its 8-neighbourhood."""
    h, w = mask.shape
    padded = np.pad(mask, 1)
    out = np.zeros_like(mask)
    for dy in range(3):
        for dx in range(3):
            out |= padded[dy:dy + h, dx:dx + w]
    return out


def _silhouette(mask):
    """Covered pixels with an uncovered 8-neighbour (outside the image counts as uncovered)."""
    return mask & _grow(~np.pad(mask, 1, constant_values=False))[1:-1, 1:-1]


@dataclass
class Comparison:
    covered: int          # pixels both renderers cover
    psnr: float           # dB over those pixels, linear values, peak 1
    near_share: float     # share of them within NEAR/255 in every channel
    exact_share: float    # share of them with equal 8-bit values
    max_diff: int         # /255, the largest channel difference
    worst_at: tuple       # (row, column) of that difference, image order
    only_one: int         # pixels one renderer covers and the other does not
    off_band: int         # of those, pixels not within 1 px of the other's silhouette

    def __str__(self):
        return (f"covered {self.covered}, PSNR {self.psnr:.1f} dB, {100 * self.near_share:.3f} % within "
                f"{NEAR}/255, {100 * self.exact_share:.2f} % exact, max {self.max_diff}/255 at row, column "
                f"{self.worst_at}, coverage differs on {self.only_one} px ({self.off_band} off the silhouette band)")


def compare(scene, **gl_options) -> Comparison:
    ours, ours_covered = scanshade_frame(scene)
    theirs, theirs_covered = gl_reference.render_gl(scene, **gl_options)
    return measure(ours, ours_covered, theirs, theirs_covered)


def measure(ours, ours_covered, theirs, theirs_covered) -> Comparison:
    both = ours_covered & theirs_covered
    diff = ours.astype(np.float64) - theirs.astype(np.float64)
    mse = float(np.mean(diff[both] ** 2)) if both.any() else 0.0
    psnr = float("inf") if mse == 0.0 else 10.0 * np.log10(1.0 / mse)
    byte_diff = np.abs(_bytes(ours) - _bytes(theirs)).max(axis=2) * both
    worst = np.unravel_index(np.argmax(byte_diff), byte_diff.shape)
    only_ours = ours_covered & ~theirs_covered
    only_theirs = theirs_covered & ~ours_covered
    off_band = (only_ours & ~_grow(_silhouette(theirs_covered))) | (only_theirs & ~_grow(_silhouette(ours_covered)))
    n = max(int(both.sum()), 1)
    return Comparison(covered=int(both.sum()), psnr=psnr,
                      near_share=float(np.sum((byte_diff <= NEAR) & both)) / n,
                      exact_share=float(np.sum((byte_diff == 0) & both)) / n,
                      max_diff=int(byte_diff.max()), worst_at=(int(worst[0]), int(worst[1])),
                      only_one=int(only_ours.sum() + only_theirs.sum()), off_band=int(off_band.sum()))


def assert_coverage(c: Comparison):
    assert c.covered > 0, "nothing covered: the comparison would prove nothing"
    assert c.off_band == 0, f"coverage differs away from the silhouettes: {c}"
    assert c.only_one < BAND_SHARE_MAX * c.covered, f"coverage differs on too many pixels: {c}"


def _on_color_edge(colors):
    """Pixels with an 8-neighbour of another color (or outside the image)."""
    h, w, _ = colors.shape
    padded = np.pad(colors, ((1, 1), (1, 1), (0, 0)), constant_values=-1)
    edge = np.zeros((h, w), bool)
    for dy in range(3):
        for dx in range(3):
            edge |= np.any(padded[dy:dy + h, dx:dx + w] != colors, axis=2)
    return edge


def _edge_differences(ours, theirs, both):
    """Pixels whose 8-bit colors differ, and those of them that lie inside a face in either picture.

    Where two faces meet at a fold, a pixel can go to either: its center is
    within 1/256 px of their common edge, where the two depth planes cross,
    and llvmpipe evaluates its planes from the unsnapped vertices where
    scanshade uses the snapped ones (docs/opengl-differences.md). Such a
    pixel lies on an edge between colors in both pictures. A wrong color
    inside a face, where all 8 neighbours share it, has no such excuse.
    """
    a, b = _bytes(ours), _bytes(theirs)
    differ = np.any(a != b, axis=2) & both
    return differ, differ & ~(_on_color_edge(a) & _on_color_edge(b))


UNLIT_SHIFT_SHARE_MAX = 0.001


def assert_unlit(ours, ours_covered, theirs, theirs_covered):
    c = measure(ours, ours_covered, theirs, theirs_covered)
    assert_coverage(c)
    differ, wrong = _edge_differences(ours, theirs, ours_covered & theirs_covered)
    where = [tuple(int(i) for i in p) for p in np.argwhere(wrong)[:5]]
    assert not wrong.any(), f"unlit colors differ inside faces, {int(wrong.sum())} px, first at {where}: {c}"
    assert differ.sum() <= UNLIT_SHIFT_SHARE_MAX * c.covered, f"unlit colors differ on too many edge pixels: {c}"


def assert_close(c: Comparison):
    assert_coverage(c)
    assert c.psnr >= PSNR_MIN, f"PSNR below {PSNR_MIN} dB: {c}"
    assert c.near_share >= NEAR_SHARE_MIN, f"fewer than {100 * NEAR_SHARE_MIN} % within {NEAR}/255: {c}"


# --- the cases ----------------------------------------------------------------

# (shading, specular): fixed-function OpenGL for the first two, the GLSL program for the rest
LIT_MODES = [("gouraud", "blinn"), ("flat", "blinn"), ("phong", "blinn"), ("phong", "phong"),
             ("gouraud", "phong"), ("flat", "phong")]


def _cases():
    for name in SCENE_MAKERS:
        for shading, specular in LIT_MODES:
            knife_edge = specular == "blinn" and shading != "phong"
            if name == "specular_grid_turned" and not knife_edge:
                continue   # specular_grid itself takes these
            marks = [_KNIFE_EDGE] if name == "specular_grid" and knife_edge else []
            yield pytest.param(name, shading, specular, id=f"{name}-{shading}-{specular}", marks=marks)


@pytest.mark.parametrize("name, shading, specular", list(_cases()))
def test_lit_modes_match_opengl(name, shading, specular):
    scene = _sized(SCENE_MAKERS[name](), shading=shading, specular=specular)
    assert_close(compare(scene))


@pytest.mark.parametrize("name", [n for n in SCENE_MAKERS if n != "specular_grid_turned"])
def test_unlit_is_exactly_opengl(name):
    scene = _sized(SCENE_MAKERS[name](), shading="unlit")
    assert_unlit(*scanshade_frame(scene), *gl_reference.render_gl(scene))


@pytest.mark.parametrize("cull", ["back", "front"])
@pytest.mark.parametrize("name, shading", [(n, "gouraud") for n in SCENE_MAKERS if not n.startswith("specular_grid")]
                         + [("transforms", "flat"), ("transforms", "phong"), ("inside_sphere", "phong"),
                            ("transforms", "unlit")])
def test_culling_matches_opengl(name, shading, cull):
    scene = _sized(SCENE_MAKERS[name](), shading=shading, cull=cull)
    if shading == "unlit":
        assert_unlit(*scanshade_frame(scene), *gl_reference.render_gl(scene))
    else:
        assert_close(compare(scene))


@pytest.mark.parametrize("name", ["teapot", "inside_sphere", "eight_lights", "transforms", "desk_lamp"])
@pytest.mark.parametrize("shading", ["gouraud", "flat"])
def test_glsl_program_is_fixed_function_opengl(name, shading):
    """The per-vertex GLSL program against OpenGL's own lighting: the reference for phong is sound."""
    scene = _sized(SCENE_MAKERS[name](), shading=shading)
    program, program_covered = gl_reference.render_gl(scene, glsl=True)
    fixed, fixed_covered = gl_reference.render_gl(scene, glsl=False)
    c = measure(program, program_covered, fixed, fixed_covered)
    assert c.only_one == 0, f"the program changes coverage: {c}"
    assert_close(c)


def test_the_coverage_band_check_sees_a_shifted_silhouette():
    """The band check itself: a disc moved by 1 px passes, by 3 px it fails."""
    yy, xx = np.mgrid[0:64, 0:64]
    disc = (yy - 32.0) ** 2 + (xx - 32.0) ** 2 < 20.0 ** 2
    color = np.zeros((64, 64, 3), np.float32)
    assert measure(color, disc, color, np.roll(disc, 1, axis=1)).off_band == 0
    assert measure(color, disc, color, np.roll(disc, 3, axis=1)).off_band > 0


# --- differences that are known, pinned so that a change shows ----------------

def _one_light_sphere(light: dict, material: dict):
    return _inline({
        "render": {"width": 96, "height": 96, "shading": "gouraud"},
        "camera": {"projection": "ortho", "ortho": [-1.2, 1.2, -1.2, 1.2]},
        "light_model": {"ambient": [0.2, 0.2, 0.2]},
        "light": [light],
        "object": [{"mesh": {"primitive": "sphere", "slices": 32, "stacks": 16}, "material": material}],
    })


def test_known_difference_mesa_spot_cone_is_strict():
    """At -s.d = cos(cutoff) exactly the contract lights the point; Mesa's test is strict (>) and does not.

    A spotlight at infinity along -z with cutoff 0: s and d are exact
    axis vectors, -s.d = 1 = cos(0) at every point.
    """
    scene = _one_light_sphere({"position": [0.0, 0.0, 1.0, 0.0], "space": "eye", "spot_direction": [0.0, 0.0, -1.0],
                               "spot_cutoff": 0.0}, {"diffuse": [0.8, 0.8, 0.8]})
    ours, ours_covered = scanshade_frame(scene)
    theirs, theirs_covered = gl_reference.render_gl(scene)
    center = (48, 48)
    assert ours[center][0] > 0.8                                             # lit: spot_i = 1
    covered = theirs[theirs_covered]
    assert np.allclose(covered, 0.2 * 0.2, atol=1e-6)                       # Mesa: spot_i = 0, ambient only
    assert np.array_equal(ours_covered, theirs_covered)
    glsl, _ = gl_reference.render_gl(scene, glsl=True)                      # the program follows the contract
    assert measure(ours, ours_covered, glsl, theirs_covered).near_share == 1.0


def test_known_difference_mesa_shininess_zero_under_a_spotlight():
    """Shininess 0 with a spotlight (or distance attenuation): Mesa's highlight is max(n.s, 0)^(n.s).

    The contract (and OpenGL's specification) has x^0 = 1: the full
    specular color wherever n.s > 0. When the front and back shininess are
    both 0, Mesa's fixed-function vertex program computes only n.s and
    copies it into the exponent's slot as well, which is harmless without
    attenuation but feeds LIT an exponent of n.s when the light has one.
    The GLSL program follows the contract and agrees with scanshade.
    """
    light = {"position": [0.4, 0.7, 3.1, 0.0], "space": "eye", "spot_direction": [-0.4, -0.7, -3.1],
             "spot_cutoff": 80.0}
    scene = _sized(_one_light_sphere(light, {"diffuse": [0.3, 0.3, 0.3], "specular": [0.5, 0.5, 0.5],
                                             "shininess": 0.0}))
    ours, ours_covered = scanshade_frame(scene)
    fixed, fixed_covered = gl_reference.render_gl(scene, glsl=False)
    program, program_covered = gl_reference.render_gl(scene, glsl=True)
    assert_close(measure(ours, ours_covered, program, program_covered))
    c = measure(ours, ours_covered, fixed, fixed_covered)
    assert c.near_share < 0.5, f"Mesa's shininess-0 highlight now follows the contract: {c}"


def _colored_sphere_ply(path: Path, slices=24, stacks=12):
    """A UV sphere whose vertex colors are 0.5 + 0.5 n, as an ASCII PLY without normals."""
    theta = np.linspace(0.0, np.pi, stacks + 1)
    phi = np.linspace(0.0, 2.0 * np.pi, slices, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    points = np.stack((np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)), axis=-1).reshape(-1, 3)
    colors = np.floor(255.0 * (0.5 + 0.5 * points) + 0.5).astype(int)
    faces = []
    for i in range(stacks):
        for j in range(slices):
            a, b = i * slices + j, i * slices + (j + 1) % slices
            c, d = a + slices, b + slices
            faces += [(a, c, d), (a, d, b)]   # counter-clockwise seen from outside
    lines = ["ply", "format ascii 1.0", f"element vertex {len(points)}", "property float x", "property float y",
             "property float z", "property uchar red", "property uchar green", "property uchar blue",
             f"element face {len(faces)}", "property list uchar int vertex_indices", "end_header"]
    lines += [f"{x:.9g} {y:.9g} {z:.9g} {r} {g} {b}" for (x, y, z), (r, g, b) in zip(points, colors)]
    lines += [f"3 {a} {b} {c}" for a, b, c in faces]
    path.write_text("\n".join(lines) + "\n")


@pytest.mark.parametrize("shading", ["gouraud", "flat", "phong", "unlit"])
def test_vertex_colors_are_color_material(tmp_path, shading):
    """vertex_colors = true: the file's colors as ambient and diffuse (GL_COLOR_MATERIAL)."""
    _colored_sphere_ply(tmp_path / "colored.ply")
    scene = scene_from_dict({
        "render": {"width": 320, "height": 240, "shading": shading},
        "camera": {"eye": [0.5, 1.0, 3.5], "fov_y": 45.0, "near": 1.0, "far": 10.0},
        "light_model": {"ambient": [0.3, 0.3, 0.3], "local_viewer": True},
        "light": [{"position": [2.0, 2.0, 3.0, 1.0], "specular": [0.6, 0.6, 0.6]},
                  {"position": [-1.0, 0.2, 0.5, 0.0], "diffuse": [0.3, 0.3, 0.3]}],
        "object": [{"mesh": "colored.ply", "vertex_colors": True, "rotate": [-70.0, 0.0, 15.0],
                    "material": {"specular": [0.5, 0.5, 0.5], "shininess": 20.0}}],
    }, str(tmp_path / "colored.toml"), tmp_path)
    ours, ours_covered = scanshade_frame(scene)
    assert not np.allclose(ours[ours_covered], ours[ours_covered][0])   # the colors are really there
    if shading == "unlit":
        assert_unlit(ours, ours_covered, *gl_reference.render_gl(scene))
    else:
        assert_close(measure(ours, ours_covered, *gl_reference.render_gl(scene)))


def test_the_reference_is_mesa_llvmpipe_on_the_chosen_platform():
    import os

    ref = gl_reference
    expected = os.environ.get("SCANSHADE_GL_PLATFORM") or ref.PLATFORM
    assert ref.PLATFORM == expected and os.environ["PYOPENGL_PLATFORM"] == expected
    GL = ref._gl[0]
    with ref._Context(4, 4):
        renderer = GL.glGetString(GL.GL_RENDERER).decode()
        version = GL.glGetString(GL.GL_VERSION).decode()
    assert "llvmpipe" in renderer and "Mesa" in version
