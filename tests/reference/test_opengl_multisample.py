"""scanshade's 4-sample frames against OpenGL's 4-sample framebuffer (Mesa's llvmpipe).

OpenGL draws the same scene into a multisample framebuffer object of 4
samples (GL_RGBA32F, cleared to alpha 0; every fragment writes alpha 1),
resolved by glBlitFramebuffer, so its alpha is the fraction of each
pixel's samples covered; scanshade draws with [render] samples = 4 and
alpha = true. Bounds:
- coverage exact: the two alphas equal on at least 99.95 % of the pixels
  (OpenGL's taken to the nearest k/4: each fragment writes its vertices'
  alpha of 1 interpolated, which perspective rounds to 0.99999994);
- the whole frame, silhouettes included: PSNR >= 40 dB;
- pixels covered by every sample in both: PSNR >= 45 dB, as single-sampled;
- silhouette pixels (partly covered in either): at least 95 % within 2/255.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import gl_reference

_missing = gl_reference.unavailable()
if _missing is not None:
    pytest.skip(f"OpenGL reference not available: {_missing}. "
                f"Install it with: {gl_reference.INSTALL_HINT}", allow_module_level=True)

import scanshade  # noqa: E402
from test_opengl_differential import SCENE_MAKERS, _bytes, _sized  # noqa: E402

ALPHA_SHARE_MIN = 0.9995
FRAME_PSNR_MIN = 40.0
INTERIOR_PSNR_MIN = 45.0
EDGE_NEAR_SHARE_MIN = 0.95

CASES = [
    ("teapot", "gouraud"),               # the teapot program
    ("diffuse_spheres", "gouraud"),
    ("two_lights", "gouraud"),
    ("teapot_perspective", "gouraud"),
    ("teapot", "flat"),
    ("teapot_perspective", "phong"),     # per pixel: the GLSL program, lit once per pixel per primitive
]


def _psnr(diff) -> float:
    mse = float(np.mean(diff ** 2)) if diff.size else 0.0
    return float("inf") if mse == 0.0 else 10.0 * np.log10(1.0 / mse)


@pytest.mark.parametrize("name, shading", CASES)
def test_four_samples_match_opengls_multisample_framebuffer(name, shading):
    scene = _sized(SCENE_MAKERS[name](), shading=shading, samples=4)
    theirs, their_alpha = gl_reference.render_gl(scene)
    # a fragment's alpha is its vertices' 1 interpolated: perspective leaves 0.99999994 for 1
    their_alpha = np.round(their_alpha * 4) / 4
    ours = scanshade.render(dataclasses.replace(scene, render=dataclasses.replace(scene.render, alpha=True)))
    our_alpha = ours[..., 3]
    assert (their_alpha > 0).sum() > 1000, "nothing drawn: the comparison would prove nothing"
    alpha_share = float(np.mean(our_alpha == their_alpha))
    assert alpha_share >= ALPHA_SHARE_MIN, f"alpha equal on {100 * alpha_share:.3f} % of the pixels"
    diff = ours[..., :3].astype(np.float64) - theirs.astype(np.float64)
    assert _psnr(diff) >= FRAME_PSNR_MIN, f"whole frame {_psnr(diff):.1f} dB"
    interior = (our_alpha == 1.0) & (their_alpha == 1.0)
    assert _psnr(diff[interior]) >= INTERIOR_PSNR_MIN, f"interior {_psnr(diff[interior]):.1f} dB"
    edge = ((our_alpha > 0) & (our_alpha < 1)) | ((their_alpha > 0) & (their_alpha < 1))
    near = np.abs(_bytes(ours[..., :3]) - _bytes(theirs)).max(axis=2) <= 2
    share = float(near[edge].mean())
    assert share >= EDGE_NEAR_SHARE_MIN, f"{100 * share:.2f} % of {edge.sum()} silhouette pixels within 2/255"


def test_the_reference_offers_opengls_four_samples():
    scene = _sized(SCENE_MAKERS["teapot"](), samples=4)
    _, alpha = gl_reference.render_gl(scene)
    # a resolved alpha of 4 samples is k / 4: the framebuffer really had four
    assert set(np.unique(alpha)) == {0.0, 0.25, 0.5, 0.75, 1.0}


# llvmpipe's lines leave out some covered samples in the last column and the last row of its
# 64-px tiles (a sample up to 0.47 px inside the line's rectangle, found sample by sample with
# glSampleMaski): there scanshade's pixels must hold at least OpenGL's samples, and the covered
# pixels' 45 dB is measured off those rows and columns. Everywhere the share of pixels holding
# OpenGL's samples is the filled modes' alpha bound.
LLVMPIPE_TILE = 64


def _tile_edges(height, width):
    """Image-order mask of the pixels in the last row or column of llvmpipe's tiles (window rows)."""
    window_y = (height - 1 - np.arange(height))[:, None]
    return (window_y % LLVMPIPE_TILE == LLVMPIPE_TILE - 1) | (np.arange(width)[None, :] % LLVMPIPE_TILE == LLVMPIPE_TILE - 1)


@pytest.mark.parametrize("name", ["teapot", "diffuse_spheres"])
@pytest.mark.parametrize("shading", ["wireframe", "hidden-line"])
def test_four_sample_lines_match_opengls(name, shading):
    """OpenGL's multisampled lines are rectangles 1 px wide (glPolygonMode GL_LINE; hidden-line's faces
    first, in the background color, behind glPolygonOffset(1, 1)); scanshade's are drawn the same way.
    A pixel's color is the fraction of its samples the lines hold, so the share compared is exact;
    the alpha counts the samples drawn, lines and hidden-line's faces, as OpenGL's does."""
    scene = _sized(SCENE_MAKERS[name](), shading=shading, samples=4)
    theirs, their_alpha = gl_reference.render_gl(scene)
    ours = scanshade.render(scene, alpha=True)
    back = np.asarray(scene.render.background)
    line = np.asarray(scene.render.line_color)
    channel = int(np.argmax(np.abs(line - back)))

    def held(image):   # samples a pixel's lines hold, 0..4
        return np.round((image[..., channel] - back[channel]) / (line[channel] - back[channel]) * 4)

    assert (held(theirs) > 0).sum() > 2000, "no lines drawn: the comparison would prove nothing"
    same = held(ours) == held(theirs)
    assert float(same.mean()) >= ALPHA_SHARE_MIN, f"{100 * same.mean():.3f} % of pixels hold OpenGL's line samples"
    tile_edge = _tile_edges(*same.shape)
    assert (held(ours) >= held(theirs))[tile_edge].all(), "fewer samples than OpenGL's at a tile's edge"
    our_alpha, their_alpha = ours[..., 3], np.round(their_alpha * 4) / 4
    alpha_share = float(np.mean(our_alpha == their_alpha))
    assert alpha_share >= ALPHA_SHARE_MIN, f"alpha equal on {100 * alpha_share:.3f} % of the pixels"
    diff = ours[..., :3].astype(np.float64) - theirs
    assert _psnr(diff) >= FRAME_PSNR_MIN, f"whole frame {_psnr(diff):.1f} dB"
    interior = (our_alpha == 1.0) & (their_alpha == 1.0) & ~tile_edge
    assert _psnr(diff[interior]) >= INTERIOR_PSNR_MIN, f"covered pixels {_psnr(diff[interior]):.1f} dB"
    edge = ((our_alpha > 0) & (our_alpha < 1)) | ((their_alpha > 0) & (their_alpha < 1))
    near = np.abs(_bytes(ours[..., :3]) - _bytes(theirs)).max(axis=2) <= 2
    assert float(near[edge].mean()) >= EDGE_NEAR_SHARE_MIN
