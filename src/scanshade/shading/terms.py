"""The lighting equation taken apart, for the effects that need its parts.

lighting.light_point sums every light into one clamped color, which is
all a plain frame needs. The effects need more:

- shadows: a shadowed point keeps light i's ambient term and loses its
  diffuse and specular terms, so light i's diffuse + specular is scaled
  by its visibility (0 in shadow, 1 lit, between under PCF) before it is
  added;
- the separate specular color (GL_SEPARATE_SPECULAR_COLOR): the specular
  terms form a secondary color, added after the texture has modulated the
  primary one; each color is clamped to 0..1 on its own, as in OpenGL;
- Gouraud with shadows: the shadow test is per pixel, so each
  shadow-casting light's diffuse and specular are interpolated on their
  own, multiplied per pixel by that light's visibility, and only then
  added to the rest and clamped. The vertices then hand over unclamped
  terms (light_vertex_terms), and combine_terms sums and clamps them per
  pixel. Without a shadow-casting light the vertex colors are clamped at
  the vertices, as OpenGL's Gouraud does.

The loop over lights is light_point's own (lighting._loop_over_lights),
with each term scaled by atten * spot apart (sum_parts for the fragments,
sum_terms for the vertices' terms) where light_point scales their sum: the effect
passes round as they always have, and a product with 0 stays 0 under
infinite attenuation.
"""

from __future__ import annotations

import numpy as np
from numba import literally, njit

from scanshade.shading.folding import PlanCompiler
from scanshade.shading.lighting import _clamp01, _scaled, material_colors, pixel_normal, sum_parts, sum_terms
from scanshade.shading.plan import SEPARATE_SPECULAR, SHADOWS, TEXTURE

# Unclamped per-vertex terms are capped here, so that an infinite attenuation (a
# vertex at a light with k_c = 0) interpolates as a large number, never as inf - inf.
TERM_CAP = 1e30
# Lanes (shading/variants.py, scanshade/lanes.py): serial code run on every thread at once, as
# every kernel of a frame is; each effect plan compiles these anew.
VERTEX_BLOCK = 2048     # vertices per block of a lane
FRAGMENT_BLOCK = 4096   # fragments per block of a lane


# --- Gouraud and flat: terms at the vertices, summed per pixel --------------------------

def term_layout(features: int, n_slots: int) -> tuple[int, int, int]:
    """(base width, width per shadow slot, total) of the per-vertex terms.

    base: the primary color (3) and, with SEPARATE_SPECULAR, the secondary
    (3); then per shadow-casting light its diffuse + specular (3), or its
    diffuse (3) and specular (3) apart with SEPARATE_SPECULAR.
    """
    base = 6 if features & SEPARATE_SPECULAR else 3
    per_slot = (6 if features & SEPARATE_SPECULAR else 3) if features & SHADOWS else 0
    return base, per_slot, base + per_slot * n_slots


@njit(cache=True, error_model="numpy")
def _cap(x):
    return min(max(x, 0.0), TERM_CAP)


@njit(cache=True, nogil=True, error_model="numpy", pipeline_class=PlanCompiler)
def light_vertex_terms(lane, lanes, normals, positions, mat, vertex_colors, lights, global_ambient, shadow_slot,
                       n_slots, features, out):
    """out[v] = the terms of vertex v in term_layout's order.

    The base holds the emission, the global ambient, every light that casts
    no shadow, and the ambient term of every light that does. With no
    shadow slot (n_slots = 0) the colors are clamped here, at the vertex,
    as OpenGL's Gouraud; otherwise everything stays unclamped (capped at
    TERM_CAP) until combine_terms has added the visible terms. This lane
    takes every lanes-th block of VERTEX_BLOCK vertices (shading/variants.py).
    """
    literally(features)
    use_colors = vertex_colors.shape[0] > 0
    separate = (features & SEPARATE_SPECULAR) != 0
    base = 6 if separate else 3
    for start in range(lane * VERTEX_BLOCK, normals.shape[0], lanes * VERTEX_BLOCK):
        for v in range(start, min(start + VERTEX_BLOCK, normals.shape[0])):
            amb_r, amb_g, amb_b, dif_r, dif_g, dif_b = material_colors(vertex_colors, v, 0, use_colors, mat)
            for c in range(base, out.shape[1]):
                out[v, c] = 0.0
            r, g, b, sr, sg, sb = sum_terms(normals[v, 0], normals[v, 1], normals[v, 2],
                                            positions[v, 0], positions[v, 1], positions[v, 2], mat,
                                            amb_r, amb_g, amb_b, dif_r, dif_g, dif_b, lights, global_ambient,
                                            shadow_slot, out, v, features)
            for c in range(base, out.shape[1]):     # the shadow-casting lights' terms, as sum_terms stored them
                out[v, c] = _cap(out[v, c])
            if n_slots == 0:
                out[v, 0], out[v, 1], out[v, 2] = _clamp01(r), _clamp01(g), _clamp01(b)
                if separate:
                    out[v, 3], out[v, 4], out[v, 5] = _clamp01(sr), _clamp01(sg), _clamp01(sb)
            else:
                out[v, 0], out[v, 1], out[v, 2] = _cap(r), _cap(g), _cap(b)
                if separate:
                    out[v, 3], out[v, 4], out[v, 5] = _cap(sr), _cap(sg), _cap(sb)


@njit(cache=True, nogil=True, error_model="numpy", pipeline_class=PlanCompiler)
def combine_terms(lane, lanes, attrs, n_slots, visibility, texel, features, out):
    """Per fragment: primary = base + sum of visible terms, likewise the secondary; each clamped;
    then times the texel (TEXTURE), plus the secondary, clamped. A lane's every lanes-th block
    of FRAGMENT_BLOCK fragments.

    attrs[k] starts with the terms of term_layout; visibility[k, j] is
    shadow slot j's (unused without SHADOWS); texel[k] the RGBA texel
    (unused without TEXTURE).
    """
    literally(features)
    separate = (features & SEPARATE_SPECULAR) != 0
    base = 6 if separate else 3
    per_slot = 6 if separate else 3
    for start in range(lane * FRAGMENT_BLOCK, attrs.shape[0], lanes * FRAGMENT_BLOCK):
        for k in range(start, min(start + FRAGMENT_BLOCK, attrs.shape[0])):
            for c in range(3):
                p = float(attrs[k, c])
                s = float(attrs[k, 3 + c]) if separate else 0.0
                if (features & SHADOWS) != 0:
                    for j in range(n_slots):
                        vis = float(visibility[k, j])
                        o = base + j * per_slot
                        p += _scaled(vis, float(attrs[k, o + c]))
                        if separate:
                            s += _scaled(vis, float(attrs[k, o + 3 + c]))
                p, s = _clamp01(p), _clamp01(s)
                if (features & TEXTURE) != 0:
                    p *= texel[k, c]
                out[k, c] = _clamp01(p + s)


# --- Phong: every fragment lit -----------------------------------------------------------

@njit(cache=True, nogil=True, error_model="numpy", pipeline_class=PlanCompiler)
def shade_fragments(lane, lanes, attrs, faces, face_material, face_back, face_normal, face_colored, materials,
                    color_col, lights, global_ambient, shadow_slot, visibility, texel, features, out):
    """Phong shading of a list of fragments, with the effects: out[k] = fragment k's color.

    attrs[k] holds (n, p) and, from color_col on, the vertex color, which
    stands in for the material's ambient and diffuse where the face's
    object has vertex colors (face_colored); the normal is renormalized here (the face's own where
    interpolation cancelled it), negated for back faces lit as such, as
    pixels.shade_pixels does. The texel (TEXTURE) multiplies the primary
    color, the secondary is added after it, and the sum is clamped. This
    lane takes every lanes-th block of FRAGMENT_BLOCK fragments.
    """
    literally(features)
    for start in range(lane * FRAGMENT_BLOCK, attrs.shape[0], lanes * FRAGMENT_BLOCK):
        for k in range(start, min(start + FRAGMENT_BLOCK, attrs.shape[0])):
            f = faces[k]
            nx, ny, nz = pixel_normal(float(attrs[k, 0]), float(attrs[k, 1]), float(attrs[k, 2]),
                                      f, face_normal, face_back)
            mat = materials[face_material[f]]
            amb_r, amb_g, amb_b, dif_r, dif_g, dif_b = material_colors(attrs, k, color_col, face_colored[f], mat)
            r, g, b, sr, sg, sb = sum_parts(nx, ny, nz, float(attrs[k, 3]), float(attrs[k, 4]), float(attrs[k, 5]),
                                            mat, amb_r, amb_g, amb_b, dif_r, dif_g, dif_b, lights, global_ambient,
                                            shadow_slot, visibility, k, features)
            r, g, b, sr, sg, sb = _clamp01(r), _clamp01(g), _clamp01(b), _clamp01(sr), _clamp01(sg), _clamp01(sb)
            if (features & TEXTURE) != 0:
                r, g, b = r * texel[k, 0], g * texel[k, 1], b * texel[k, 2]
            out[k, 0], out[k, 1], out[k, 2] = _clamp01(r + sr), _clamp01(g + sg), _clamp01(b + sb)


def no_visibility(n: int) -> np.ndarray:
    """The visibility argument of a frame without shadows: never read."""
    return np.ones((n, 1), np.float32)
