"""The lighting equation of the contract (OpenGL 1.x, per channel), in Numba.

    c = e + a_global rho_a
          + sum_i atten_i spot_i (a_i rho_a + d_i rho_d max(n.s_i, 0)
                                  + sp_i rho_s [n.s_i > 0] max(n.h_i, 0)^f)

Lights and materials arrive packed in float64 rows (see pack_lights and
pack_material) so that kernels see only arrays and numbers.

One loop over lights (_loop_over_lights) serves light_point (Gouraud and flat
on the plain path) and the effect kernels of shading/terms.py; how it
adds a light is a compile-time choice. light_point scales light i's sum
by atten_i spot_i; the effects need the terms apart (shadows scale the
diffuse and specular only) and scale each: the two differ in the last
bit where attenuation or a spot is on, and each keeps the rounding it
has always had. Phong's pixels (shading/pixels.py) have a loop of their
own, written to vectorize.

Guards, each decided without fastmath so NaN and inf keep their meaning:
- D = 0 (the point at a local light): s is taken as 0, so n.s = 0 and only
  the ambient part remains; with k_c = 0 the attenuation is +inf, a product
  with 0 is 0 (never inf * 0 = NaN), and the final clamp makes inf 1.
  A D so small that its square underflows (below 1e-154) is measured in
  units of its largest component, so s stays a unit vector as D -> 0.
- spot_cutoff = 90 compares with cos = 0 exactly, not cos(pi/2) = 6e-17:
  a point on the cone's edge is inside, as -s.d >= cos(cutoff) says.
- s + v = 0 (the light exactly behind the viewer's direction) gives h = 0.
- x^0 = 1 for every x >= 0, 0^0 included (C's pow does exactly that).
"""

from __future__ import annotations

import math

import numpy as np
from numba import literally, njit

from scanshade.lanes import blocks
from scanshade.raster.tasks import take, task_counter
from scanshade.shading.folding import PlanCompiler
from scanshade.shading.plan import (ATTENUATION, EMISSION, GLOBAL_AMBIENT, LIGHT_AMBIENT, LOCAL_LIGHTS,
                                    LOCAL_VIEWER, SEPARATE_SPECULAR, SHADOWS, SPECULAR, SPOT, kernel_bits)
from scanshade.shading.variants import call_variant

# Packed light row
L_POS, L_AMB, L_DIF, L_SPE, L_DIR = 0, 4, 7, 10, 13
L_COS_CUTOFF, L_SPOT_EXP, L_ATT, L_IS_SPOT, L_IS_ATTEN, L_HAS_SPEC, L_REFLECT = 16, 17, 18, 21, 22, 23, 24
VERTICES_PER_TASK = 1024    # a task of light_vertices
LIGHT_WIDTH = 25
# Packed material row
M_AMB, M_DIF, M_SPE, M_EMI, M_SHINE, M_ALPHA = 0, 3, 6, 9, 12, 13
MATERIAL_WIDTH = 14


def pack_material(material) -> np.ndarray:
    row = np.zeros(MATERIAL_WIDTH)
    row[M_AMB:M_AMB + 3] = material.ambient
    row[M_DIF:M_DIF + 3] = material.diffuse[:3]
    row[M_SPE:M_SPE + 3] = material.specular
    row[M_EMI:M_EMI + 3] = material.emission
    row[M_SHINE] = material.shininess
    row[M_ALPHA] = material.alpha
    return row


def _unit(v: np.ndarray) -> np.ndarray:
    """v / |v|, also where |v|^2 under- or overflows (measured in units of the largest component); 0 stays 0."""
    big = np.max(np.abs(v))
    if not big > 0.0 or not np.isfinite(big):
        return v
    scaled = v / big
    return scaled / np.linalg.norm(scaled)


def pack_lights(lights, view: np.ndarray, *, specular: str) -> np.ndarray:
    """Lights in eye space (the contract's Spaces), one row each; `specular` is [render] specular,
    the halfway vector ("blinn") or the reflection vector ("phong"), which the kernels read here
    (L_REFLECT) and not from the plan's bits."""
    rows = np.zeros((len(lights), LIGHT_WIDTH))
    for i, light in enumerate(lights):   # at most 8: a loop over lights, not over vertices
        pos = np.asarray(light.position, dtype=np.float64)
        direction = np.asarray(light.spot_direction, dtype=np.float64)
        if light.space == "world":
            pos = view @ pos
            direction = view[:3, :3] @ direction
        if pos[3] == 0.0:
            pos[:3] = _unit(pos[:3])
        rows[i, L_POS:L_POS + 4] = pos
        rows[i, L_AMB:L_AMB + 3] = light.ambient
        rows[i, L_DIF:L_DIF + 3] = light.diffuse
        rows[i, L_SPE:L_SPE + 3] = light.specular
        rows[i, L_DIR:L_DIR + 3] = _unit(direction)   # 0 only where no spot uses it (the loader's rule)
        # cos(pi / 2) rounds to 6e-17 > 0, which would put the 90 degree cone's own edge
        # (-s.d = 0) outside it; the contract's -s.d >= cos(cutoff) keeps it in.
        rows[i, L_COS_CUTOFF] = 0.0 if light.spot_cutoff == 90.0 else math.cos(math.radians(light.spot_cutoff))
        rows[i, L_SPOT_EXP] = light.spot_exponent
        rows[i, L_ATT:L_ATT + 3] = light.attenuation
        rows[i, L_IS_SPOT] = 0.0 if light.spot_cutoff == 180.0 else 1.0
        rows[i, L_IS_ATTEN] = 1.0 if pos[3] != 0.0 and tuple(light.attenuation) != (1.0, 0.0, 0.0) else 0.0
        rows[i, L_HAS_SPEC] = 1.0 if any(c != 0.0 for c in light.specular) else 0.0
        rows[i, L_REFLECT] = 1.0 if specular == "phong" else 0.0
    return rows


# Tiny helpers are plain functions, compiled once, that LLVM inlines: Numba's own inlining runs
# a pipeline and copies IR per call site, per variant (the effect kernels' two dozen call sites of
# _clamp01, _scaled and terms._cap cost them a fifth of their compile time).
@njit(cache=True, error_model="numpy")
def _clamp01(x):
    return min(max(x, 0.0), 1.0)


@njit(cache=True, error_model="numpy")
def _scaled(factor, t):
    """factor * t, where a term of 0 stays 0 even under an infinite factor."""
    return factor * t if t != 0.0 else 0.0


@njit(cache=True, error_model="numpy", inline="always")
def _to_light(light, px, py, pz, features):
    """(s, attenuation, spot) of one light at eye-space point p."""
    atten = 1.0
    if (features & LOCAL_LIGHTS) != 0 and light[L_POS + 3] != 0.0:
        dx, dy, dz = light[L_POS] - px, light[L_POS + 1] - py, light[L_POS + 2] - pz
        dist = math.sqrt(dx * dx + dy * dy + dz * dz)
        if dist > 1e-150 and dist < 1e150:
            sx, sy, sz = dx / dist, dy / dist, dz / dist
        else:
            # The squares underflow below 1e-154 (overflow above 1e154): measured in units
            # of the largest component instead, a point 1e-200 from the light keeps its unit s.
            big = max(abs(dx), abs(dy), abs(dz))
            if big > 0.0 and big < np.inf:
                ux, uy, uz = dx / big, dy / big, dz / big
                length = math.sqrt(ux * ux + uy * uy + uz * uz)
                sx, sy, sz = ux / length, uy / length, uz / length
                dist = big * length
            else:   # D = 0: the point at the light
                sx, sy, sz = 0.0, 0.0, 0.0
                dist = big
        if (features & ATTENUATION) != 0 and light[L_IS_ATTEN] != 0.0:
            denom = light[L_ATT] + light[L_ATT + 1] * dist + light[L_ATT + 2] * dist * dist
            atten = 1.0 / denom if denom > 0.0 else np.inf
    else:   # directional: s was normalized once, when the light was packed
        sx, sy, sz = light[L_POS], light[L_POS + 1], light[L_POS + 2]
    spot = 1.0
    if (features & SPOT) != 0 and light[L_IS_SPOT] != 0.0:
        cos_angle = -(sx * light[L_DIR] + sy * light[L_DIR + 1] + sz * light[L_DIR + 2])
        if cos_angle >= light[L_COS_CUTOFF]:
            spot = max(cos_angle, 0.0) ** light[L_SPOT_EXP] if light[L_SPOT_EXP] != 0.0 else 1.0
        else:
            spot = 0.0
    return sx, sy, sz, atten, spot


@njit(cache=True, error_model="numpy", inline="always")
def _specular_factor(nx, ny, nz, sx, sy, sz, n_dot_s, vx, vy, vz, shininess, reflection):
    if not n_dot_s > 0.0:
        return 0.0
    if reflection:
        rx, ry, rz = 2.0 * n_dot_s * nx - sx, 2.0 * n_dot_s * ny - sy, 2.0 * n_dot_s * nz - sz
        cosine = rx * vx + ry * vy + rz * vz
    else:
        hx, hy, hz = sx + vx, sy + vy, sz + vz
        length = math.sqrt(hx * hx + hy * hy + hz * hz)
        cosine = (nx * hx + ny * hy + nz * hz) / length if length > 0.0 else 0.0
    return max(cosine, 0.0) ** shininess


@njit(cache=True, error_model="numpy", inline="always")
def unlit_part(mat, amb_r, amb_g, amb_b, global_ambient, features):
    """e + a_global * rho_a: the color before any light, each term only when its bit is on."""
    r, g, b = 0.0, 0.0, 0.0
    if (features & EMISSION) != 0:
        r, g, b = mat[M_EMI], mat[M_EMI + 1], mat[M_EMI + 2]
    if (features & GLOBAL_AMBIENT) != 0:
        r += global_ambient[0] * amb_r
        g += global_ambient[1] * amb_g
        b += global_ambient[2] * amb_b
    return r, g, b


@njit(cache=True, error_model="numpy", inline="always")
def material_colors(colors, i, col, use_colors, mat):
    """(ambient rgb, diffuse rgb) at point i: colors[i, col:col + 3] for both where the object has
    vertex colors (GL_COLOR_MATERIAL), else the material's own."""
    if use_colors:
        r, g, b = colors[i, col], colors[i, col + 1], colors[i, col + 2]
        return r, g, b, r, g, b
    return mat[M_AMB], mat[M_AMB + 1], mat[M_AMB + 2], mat[M_DIF], mat[M_DIF + 1], mat[M_DIF + 2]


@njit(cache=True, error_model="numpy", inline="always")
def pixel_normal(nx, ny, nz, f, face_normal, face_back):
    """An interpolated normal renormalized; the face's normal where interpolation cancelled it
    (length 0 or not finite); negated on a back face lit as one (two-sided lighting)."""
    length = math.sqrt(nx * nx + ny * ny + nz * nz)
    if length > 0.0 and math.isfinite(length):
        nx, ny, nz = nx / length, ny / length, nz / length
    else:
        nx, ny, nz = face_normal[f, 0], face_normal[f, 1], face_normal[f, 2]
    if face_back[f]:
        nx, ny, nz = -nx, -ny, -nz
    return nx, ny, nz


@njit(cache=True, error_model="numpy", inline="always")
def _view_vector(px, py, pz, features):
    if (features & LOCAL_VIEWER) != 0:
        length = math.sqrt(px * px + py * py + pz * pz)
        if length > 0.0:
            return -px / length, -py / length, -pz / length
    return 0.0, 0.0, 1.0


# How a loop over lights adds a light's terms; a constant of the loop made for it (_loop_over_lights).
WHOLE, PARTS, TERMS = 0, 1, 2


def _loop_over_lights(split, name, **jit_options):
    """The loop over lights, compiled for one `split` (WHOLE, PARTS or TERMS) as `name`.

    A constant of the closure, not an argument, so that Numba's own dead-branch
    pruning drops the other splits' code before the loop is typed, or copied
    into a caller by inline="always" (a copy whose cost grows faster than the
    loop's size).
    """
    def sum_lights(nx, ny, nz, px, py, pz, mat, amb_r, amb_g, amb_b, dif_r, dif_g, dif_b, lights, global_ambient,
                   shadow_slot, shadow, row, features):
        """(primary, secondary) at one point, unclamped (WHOLE: the primary, clamped): the loop over
        lights of the lit kernels but Phong's pixels'.

        n is the unit normal, p the eye-space position; amb_*, dif_* the
        material's ambient and diffuse or the vertex color standing in for
        them (GL_COLOR_MATERIAL). `features` (shading/plan.py) is a
        compile-time constant. A light's terms are added
        - WHOLE (light_point): summed, then times atten * spot; no secondary.
        - PARTS (the effects' fragments): each times atten * spot; where the
          SHADOWS bit is on and shadow_slot[i] >= 0, light i's diffuse and
          specular times its visibility shadow[row, shadow_slot[i]]; the
          specular terms form the secondary color with SEPARATE_SPECULAR,
          else they are in the primary.
        - TERMS (the effects' vertices): as PARTS, but a shadow-casting light's
          diffuse and specular are stored in shadow[row] at its slot of
          terms.term_layout, unclamped, and only its ambient is added.
        WHOLE rounds as the plain path always has, PARTS and TERMS as the
        effect passes have; WHOLE reads neither shadow_slot nor shadow.
        """
        r, g, b = unlit_part(mat, amb_r, amb_g, amb_b, global_ambient, features)
        sr, sg, sb = 0.0, 0.0, 0.0
        vx, vy, vz = _view_vector(px, py, pz, features)
        separate = (features & SEPARATE_SPECULAR) != 0
        for i in range(lights.shape[0]):
            light = lights[i]
            sx, sy, sz, atten, spot = _to_light(light, px, py, pz, features)
            n_dot_s = nx * sx + ny * sy + nz * sz
            lambert = max(n_dot_s, 0.0)
            dr, dg, db = (light[L_DIF] * dif_r * lambert, light[L_DIF + 1] * dif_g * lambert,
                          light[L_DIF + 2] * dif_b * lambert)
            ar, ag, ab = 0.0, 0.0, 0.0
            qr, qg, qb = 0.0, 0.0, 0.0
            tr, tg, tb = dr, dg, db   # WHOLE's sum: a term is added only where its bit is on, never a 0
            if (features & LIGHT_AMBIENT) != 0:
                ar, ag, ab = light[L_AMB] * amb_r, light[L_AMB + 1] * amb_g, light[L_AMB + 2] * amb_b
                if split == WHOLE:
                    tr, tg, tb = tr + ar, tg + ag, tb + ab
            if (features & SPECULAR) != 0 and light[L_HAS_SPEC] != 0.0:
                spec = _specular_factor(nx, ny, nz, sx, sy, sz, n_dot_s, vx, vy, vz, mat[M_SHINE],
                                        light[L_REFLECT] != 0.0)
                qr, qg, qb = light[L_SPE] * mat[M_SPE] * spec, light[L_SPE + 1] * mat[M_SPE + 1] * spec, \
                    light[L_SPE + 2] * mat[M_SPE + 2] * spec
                if split == WHOLE:
                    tr, tg, tb = tr + qr, tg + qg, tb + qb
            if split == WHOLE:
                if (features & (SPOT | ATTENUATION)) == 0:
                    r, g, b = r + tr, g + tg, b + tb
                elif spot != 0.0:   # a product with 0 is 0, even when the attenuation is infinite
                    f = atten * spot
                    r, g, b = r + _scaled(f, tr), g + _scaled(f, tg), b + _scaled(f, tb)
                continue
            if (features & (SPOT | ATTENUATION)) != 0:
                if spot == 0.0:
                    ar, ag, ab, dr, dg, db, qr, qg, qb = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
                else:
                    f = atten * spot
                    ar, ag, ab = _scaled(f, ar), _scaled(f, ag), _scaled(f, ab)
                    dr, dg, db = _scaled(f, dr), _scaled(f, dg), _scaled(f, db)
                    qr, qg, qb = _scaled(f, qr), _scaled(f, qg), _scaled(f, qb)
            if split == TERMS and (features & SHADOWS) != 0 and shadow_slot[i] >= 0:
                r, g, b = r + ar, g + ag, b + ab
                o = (6 if separate else 3) * (shadow_slot[i] + 1)   # term_layout: base + slot * per_slot
                if separate:
                    shadow[row, o], shadow[row, o + 1], shadow[row, o + 2] = dr, dg, db
                    shadow[row, o + 3], shadow[row, o + 4], shadow[row, o + 5] = qr, qg, qb
                else:
                    shadow[row, o], shadow[row, o + 1], shadow[row, o + 2] = dr + qr, dg + qg, db + qb
                continue
            if split == PARTS and (features & SHADOWS) != 0 and shadow_slot[i] >= 0:
                vis = shadow[row, shadow_slot[i]]
                dr, dg, db = _scaled(vis, dr), _scaled(vis, dg), _scaled(vis, db)
                qr, qg, qb = _scaled(vis, qr), _scaled(vis, qg), _scaled(vis, qb)
            if separate:
                r, g, b = r + (dr + ar), g + (dg + ag), b + (db + ab)
                sr, sg, sb = sr + qr, sg + qg, sb + qb
            else:
                r, g, b = r + (dr + ar + qr), g + (dg + ag + qg), b + (db + ab + qb)
        if split == WHOLE:
            return _clamp01(r), _clamp01(g), _clamp01(b)
        return r, g, b, sr, sg, sb

    sum_lights.__name__ = sum_lights.__qualname__ = name
    return njit(cache=True, error_model="numpy", **jit_options)(sum_lights)


# Not inline="always": Numba compiles it once per plan as a function of its own (the bits arrive as a
# literal and fold away before typing, shading/folding.py) instead of copying its body into
# light_vertices' lane and analysing it there again, 1.3 s a variant instead of 3.1 s.
# LLVM inlines it where it is small (the diffuse-only plan: tests/shading/test_plan.py); elsewhere
# a call per vertex measured no slower.
# light_point(n, p, mat, amb, dif, lights, global_ambient, None, None, 0, features): the clamped
# (r, g, b) at one point, each vector passed as its three numbers.
light_point = _loop_over_lights(WHOLE, "light_point", pipeline_class=PlanCompiler)
# The effect passes' splits (shading/terms.py).
sum_parts = _loop_over_lights(PARTS, "sum_parts", inline="always")
sum_terms = _loop_over_lights(TERMS, "sum_terms", inline="always")


@njit(cache=True, nogil=True, error_model="numpy")
def light_vertices(lane, lanes, normals, positions, mat, vertex_colors, lights, global_ambient, features, out,
                   tasks):
    """out[v] = the clamped color at every vertex (Gouraud's and flat's input): one lane's share.

    vertex_colors: (V, 3) colors replacing the material's ambient and
    diffuse, or a (0, 3) array for the material's own. `features` is the
    plan's bits (shading/plan.py), compiled in as a constant. Each lane
    (shading/variants.py) takes tasks of VERTICES_PER_TASK vertices from
    the counter `tasks` as it comes free.
    """
    literally(features)
    use_colors = vertex_colors.shape[0] > 0
    n = normals.shape[0]
    start = take(tasks) * VERTICES_PER_TASK
    while start < n:
        for v in range(start, min(start + VERTICES_PER_TASK, n)):
            ar, ag, ab, dr, dg, db = material_colors(vertex_colors, v, 0, use_colors, mat)
            out[v, 0], out[v, 1], out[v, 2] = light_point(
                normals[v, 0], normals[v, 1], normals[v, 2],
                positions[v, 0], positions[v, 1], positions[v, 2],
                mat, ar, ag, ab, dr, dg, db, lights, global_ambient, None, None, 0, features)
        start = take(tasks) * VERTICES_PER_TASK


def lit_vertices(normals, points, material, colors, lights, global_ambient, features) -> np.ndarray:
    """The clamped color at every vertex, (V, 3): light_vertices' variant for `features`, on as
    many lanes as its tasks of VERTICES_PER_TASK vertices need."""
    out = np.empty((len(normals), 3))
    call_variant(light_vertices, 6, np.ascontiguousarray(normals), np.ascontiguousarray(points), material, colors,
                 lights, global_ambient, kernel_bits(features), out, task_counter(),
                 work=blocks(len(normals), VERTICES_PER_TASK))
    return out
