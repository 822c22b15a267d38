"""Textures: the packed texel set, the exact per-face derivatives of u and v, and the sampler.

The images and their mipmaps are assets.py's (the effect plan reads them too).

The contract's texture: the texel color multiplies the lit color
(GL_MODULATE), v = 0 is the image's bottom row, texel centers at
(i + 0.5) / width, repeat wrapping, no sRGB decoding, and a texel's alpha
multiplies the opacity. u and v reach every pixel through the rasterizer's
generic attributes, so they are perspective-correct (u/w, v/w and 1/w
stepped, divided per pixel) like every other attribute.

Filters are OpenGL's: `nearest` is GL_NEAREST and `bilinear` GL_LINEAR, both
on the image itself; `trilinear` is GL_LINEAR_MIPMAP_LINEAR on mipmaps made
by 2x2 box filtering, with GL_LINEAR for magnification. The level of detail
is OpenGL's lambda = log2(rho), rho the longer of the texel-space lengths of
(du/dx, dv/dx) and (du/dy, dv/dy). Those derivatives are exact, not finite
differences: over a triangle u/w, v/w and 1/w are affine in the window's
(x, y), with coefficients from the inverse of the clip-space [x y w]
matrix of the face's three vertices (homogeneous rasterization, so they
hold for faces that cross the near plane too); at each pixel
du/dx = (d(u/w)/dx - u d(1/w)/dx) / (1/w). So the level does not jump at
triangle edges, as neighbour differences of the uv buffer would make it.

Limits: no anisotropic filtering (a surface seen at a grazing angle blurs
along its short axis, as in OpenGL without the extension); an odd width or
height drops its last column or row when the next level is made (OpenGL's
mipmap builder rescales to a power of two first); `screen` interpolation
still takes its level of detail from the perspective derivatives.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from scanshade.assets import Texture
from scanshade.lanes import LANE_BLOCK, blocks, lanes, run_lanes

FILTERS = {"nearest": 0, "bilinear": 1, "trilinear": 2}
NO_TEXTURE = -1


_PACKED: dict = {}   # texture ids -> (the textures, their TextureSet)


@dataclass(frozen=True)
class TextureSet:
    """Every texture of a frame packed for the sampler: arrays and numbers only.

    texels: (total, 4) float32, every level of every texture, row by row;
    levels: (n_textures, max_levels, 3) int64 (offset, width, height);
    n_levels: (n_textures,) int64.
    """

    texels: np.ndarray
    levels: np.ndarray
    n_levels: np.ndarray

    @staticmethod
    def pack(textures: list[Texture]) -> TextureSet:
        """The set for these textures, packed once: the frames of one scene share it."""
        key = tuple(id(t) for t in textures)
        found = _PACKED.get(key)
        if found is not None and all(a is b for a, b in zip(found[0], textures)):
            return found[1]
        packed = TextureSet._packed(textures)
        _PACKED[key] = (list(textures), packed)
        if len(_PACKED) > 4:
            _PACKED.pop(next(iter(_PACKED)))
        return packed

    @staticmethod
    def _packed(textures: list[Texture]) -> TextureSet:
        chains = [t.levels() for t in textures] or [[np.ones((1, 1, 4), np.float32)]]
        depth = max(len(c) for c in chains)
        table = np.zeros((len(chains), depth, 3), np.int64)
        offset, flat = 0, []
        for t, chain in enumerate(chains):
            for k, level in enumerate(chain):
                table[t, k] = offset, level.shape[1], level.shape[0]
                flat.append(level.reshape(-1, 4))
                offset += level.shape[0] * level.shape[1]
        return TextureSet(np.ascontiguousarray(np.vstack(flat)), table,
                          np.array([len(c) for c in chains], np.int64))


def face_uv_planes(clip: np.ndarray, uvs: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(F, 9): per face, u/w, v/w and 1/w as rows (a, b, c) of a X + b Y + c, X and Y in NDC.

    With the face's clip-space vertices as the columns P0, P1, P2 of
    M = [x; y; w], (X, Y, 1) = M lambda / w for the face's barycentric
    lambda, so lambda / w = M^-1 (X, Y, 1), whose rows are the cross
    products P1 x P2, P2 x P0, P0 x P1 over det M. The common factor
    1 / det M cancels in every ratio the sampler takes, so it is left out
    (and a face seen edge-on, det M = 0, gives rows whose ratios the
    sampler finds non-finite and reads at level 0).
    """
    p = clip[faces][:, :, [0, 1, 3]]                  # (F, 3 vertices, [x y w])
    rows = np.stack([np.cross(p[:, 1], p[:, 2]), np.cross(p[:, 2], p[:, 0]), np.cross(p[:, 0], p[:, 1])], axis=1)
    uv = uvs[faces]                                   # (F, 3, 2)
    u_row = np.einsum("fi,fic->fc", uv[:, :, 0], rows)
    v_row = np.einsum("fi,fic->fc", uv[:, :, 1], rows)
    q_row = rows.sum(axis=1)
    return np.ascontiguousarray(np.hstack([u_row, v_row, q_row]))


# --- the sampler ------------------------------------------------------------------


@njit(cache=True, inline="always")
def _wrap(u):
    """GL_REPEAT: the fractional part, in [0, 1)."""
    f = u - math.floor(u)
    return f if f < 1.0 else 0.0


@njit(cache=True)
def _nearest(texels, offset, w, h, u, v, out):
    i = min(int(_wrap(u) * w), w - 1)
    j = min(int(_wrap(v) * h), h - 1)
    base = offset + j * w + i
    for c in range(4):
        out[c] = texels[base, c]


@njit(cache=True)
def _bilinear(texels, offset, w, h, u, v, weight, out):
    """out += weight * the bilinear sample of one level at (u, v), texel centers at (i + 0.5) / w."""
    s = _wrap(u) * w - 0.5
    t = _wrap(v) * h - 0.5
    i0, j0 = math.floor(s), math.floor(t)
    a, b = s - i0, t - j0
    i0, j0 = int(i0) % w, int(j0) % h
    i1, j1 = (i0 + 1) % w, (j0 + 1) % h
    r0, r1 = offset + j0 * w, offset + j1 * w
    for c in range(4):
        bottom = (1.0 - a) * texels[r0 + i0, c] + a * texels[r0 + i1, c]
        top = (1.0 - a) * texels[r1 + i0, c] + a * texels[r1 + i1, c]
        out[c] += weight * ((1.0 - b) * bottom + b * top)


@njit(cache=True)
def _level_of_detail(plane, x, y, width, height, u, v, tex_w, tex_h):
    """OpenGL's lambda at pixel (x, y) from the face's exact u/w, v/w, 1/w planes."""
    X = 2.0 * (x + 0.5) / width - 1.0
    Y = 2.0 * (y + 0.5) / height - 1.0
    q = plane[6] * X + plane[7] * Y + plane[8]
    if not (q != 0.0 and math.isfinite(q)):
        return 0.0
    sx, sy = 2.0 / width, 2.0 / height   # NDC per pixel
    dudx = (plane[0] - u * plane[6]) / q * sx * tex_w
    dvdx = (plane[3] - v * plane[6]) / q * sx * tex_h
    dudy = (plane[1] - u * plane[7]) / q * sy * tex_w
    dvdy = (plane[4] - v * plane[7]) / q * sy * tex_h
    rho2 = max(dudx * dudx + dvdx * dvdx, dudy * dudy + dvdy * dvdy)
    if not (rho2 > 0.0 and math.isfinite(rho2)):
        return 0.0
    return 0.5 * math.log2(rho2)


@njit(cache=True, nogil=True, error_model="numpy")
def sample_fragments(lane, lanes, attrs, uv_col, faces, pixels, width, height, face_texture, face_filter, planes,
                     texels, levels, n_levels, out):
    """out[k] = the RGBA texel of fragment k, or (1, 1, 1, 1) where its face has no texture: a lane's
    fragments, every lanes-th block of LANE_BLOCK (_texel).

    attrs[k, uv_col:uv_col + 2] is the fragment's (u, v); pixels[k] its
    pixel, y * width + x in window rows; faces[k] its face.
    """
    n = attrs.shape[0]
    for start in range(lane * LANE_BLOCK, n, lanes * LANE_BLOCK):
        for k in range(start, min(start + LANE_BLOCK, n)):
            _texel(k, attrs, uv_col, faces, pixels, width, height, face_texture, face_filter, planes, texels,
                   levels, n_levels, out)


@njit(cache=True, inline="always")
def _texel(k, attrs, uv_col, faces, pixels, width, height, face_texture, face_filter, planes, texels, levels,
           n_levels, out):
    """Fragment k's texel into out[k]."""
    f = faces[k]
    t = face_texture[f]
    if t < 0:
        for c in range(4):
            out[k, c] = 1.0
        return
    u, v = float(attrs[k, uv_col]), float(attrs[k, uv_col + 1])
    w0, h0 = levels[t, 0, 1], levels[t, 0, 2]
    mode = face_filter[f]
    if mode == 0:
        _nearest(texels, levels[t, 0, 0], w0, h0, u, v, out[k])
        return
    for c in range(4):
        out[k, c] = 0.0
    lod = 0.0
    if mode == 2:
        x, y = pixels[k] % width, pixels[k] // width
        lod = min(_level_of_detail(planes[f], x, y, width, height, u, v, w0, h0), n_levels[t] - 1.0)
    if lod <= 0.0:   # magnification, or GL_LINEAR: the image itself
        _bilinear(texels, levels[t, 0, 0], w0, h0, u, v, 1.0, out[k])
        return
    d0 = int(math.floor(lod))
    d1 = min(d0 + 1, n_levels[t] - 1)
    frac = lod - d0
    _bilinear(texels, levels[t, d0, 0], levels[t, d0, 1], levels[t, d0, 2], u, v, 1.0 - frac, out[k])
    if frac > 0.0:
        _bilinear(texels, levels[t, d1, 0], levels[t, d1, 1], levels[t, d1, 2], u, v, frac, out[k])


def sample(attrs, uv_col, faces, pixels, width, height, face_texture, face_filter, planes, textures: TextureSet):
    """(N, 4) float32 texels of N fragments (see sample_fragments)."""
    out = np.empty((len(attrs), 4), np.float32)
    if len(attrs):
        run_lanes(sample_fragments, lanes(blocks(len(attrs), LANE_BLOCK)), attrs, int(uv_col), faces, pixels,
                  int(width), int(height), face_texture, face_filter, planes, textures.texels, textures.levels,
                  textures.n_levels, out)
    return out
