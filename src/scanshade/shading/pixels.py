"""Phong shading: the lighting equation at every covered pixel, in structure-of-arrays chunks.

The rasterizer leaves the attributes in row planes, attr_buf[y, c, x]: a
row's values of one channel side by side, so reading a run of pixels reads
adjacent values, where interleaved (x, c) values were six loads 24 bytes
apart a pixel (the pixel loop took 12.2 ms for the teapot at 1920x1080 on
one thread with them, 10.7 ms with planes). A row is cut into chunks: runs
of adjacent covered pixels of one material and one side, CHUNK at most
(pixels no face covers get the background on the way). Per chunk, three
passes:
1. gather: the pixels' unit normals, eye positions, vertex colors and
   unlit color (e + a_global rho_a) into the planes of one float64 array,
   one plane per quantity;
2. per light, one loop over the chunk adds that light's term to the sums.
   Its body has no branch and no call: the guards are selects, the
   per-light switches (local, spot, attenuated, specular, reflection
   vector) and the material are loop invariants, the light vector comes
   from vecmath.direction and the powers from vecmath.power, so LLVM
   vectorizes it (4 doubles an instruction with 256-bit vectors);
3. scatter: the clamped sums to the chunk's pixels.

Same equation, guards and order of operations as lighting.light_point
(see its notes). The values differ in the last bits: in the powers
(vecmath's note bounds them), in the light vector, taken here with one
exact power-of-two scaling so that a tiny or huge D needs no second path,
in reciprocals multiplied where light_point divides, and in fused
multiply-adds (fastmath "contract", which assumes nothing about NaN or
inf). So a point within rounding of a guard's threshold, an n.s of 1e-17
say, may fall on its other side here. The normals are renormalized in
float64: the old float32 renormalization fell back to the face's normal
below a length of about 3e-23, where float32 squares underflow.
"""

from __future__ import annotations

import math

import numpy as np
from numba import literally, njit

from scanshade.raster.tasks import take
from scanshade.shading.folding import PlanCompiler
from scanshade.shading.lighting import (L_AMB, L_ATT, L_COS_CUTOFF, L_DIF, L_DIR, L_HAS_SPEC, L_IS_ATTEN,
                                        L_IS_SPOT, L_POS, L_REFLECT, L_SPE, L_SPOT_EXP, M_AMB, M_DIF, M_SHINE,
                                        M_SPE, _clamp01, unlit_part)
from scanshade.shading.plan import ATTENUATION, LIGHT_AMBIENT, LOCAL_LIGHTS, LOCAL_VIEWER, SPECULAR, SPOT
from scanshade.shading.vecmath import CONTRACT, direction, power

# Planes of a packed chunk: normal, eye position, view vector, vertex color, sum.
NX, PX, VX, COLOR, SUM = 0, 3, 6, 9, 12
PLANES = 15
CHUNK = 256     # pixels a pass at most: a chunk's planes (30 KB) stay in the L1 cache


def row_planes(attrs: np.ndarray) -> np.ndarray:
    """(H, W, K) attributes, a pixel's channels side by side, as the (H, K, W) row planes that
    shade_pixels reads (what rasterize(..., planar=True) writes)."""
    return np.ascontiguousarray(np.asarray(attrs, np.float32).transpose(0, 2, 1))


@njit(cache=True, nogil=True, error_model="numpy")
def shade_pixels(lane, lanes, attr_buf, id_buf, face_material, face_back, face_normal, materials, lights,
                 global_ambient, features, background, out, rows):
    """Light every covered pixel from its interpolated normal and position; the rest get the background.

    attr_buf[y, :, x] holds (n, p) or (n, p, vertex color), in row planes
    (raster/scanline.py, `planar`; row_planes converts); the normal is
    renormalized here. A normal that interpolation cancelled (length 0)
    falls back to the face's own normal. Back faces (face_back) are lit with
    their material and the normal negated, as two-sided lighting says.
    `features` is the plan's bits (shading/plan.py), compiled in as a constant.
    One lane's share (shading/variants.py): rows taken from the counter `rows` as it comes free.
    """
    literally(features)
    _shade_rows(rows, attr_buf, id_buf, face_material, face_back, face_normal, materials, lights,
                global_ambient, features, background, out)


@njit(cache=True, error_model="numpy", fastmath=CONTRACT, pipeline_class=PlanCompiler)
def _shade_rows(rows, attr_buf, id_buf, face_material, face_back, face_normal, materials, lights,
                global_ambient, features, background, out):
    """A lane's work: rows taken from the counter `rows` until none is left, each row in chunks,
    runs of adjacent covered pixels of one material and side, CHUNK at most.

    A lane is this one call: a call per row took 10 to 17 % of the pixel
    kernel (the teapot at 640x480, 1.33 against 1.10 ms on one thread), and
    the row's code inlined into a parallel loop doubled the variant's compile
    time, since Numba's parallel passes analyse every statement of the
    loop's body. The row loop is
    written out here rather than inlined from a function of its own: Numba
    copies an inlined function's IR twice, block by block with the whole
    variable scope each time, and that copy of the row took a fifth of each
    variant's compile time (2.8 against 3.5 s, the same machine code).
    """
    literally(features)
    height = id_buf.shape[0]
    row = np.empty((PLANES, CHUNK))
    y = take(rows)
    while y < height:
        attrs, ids, out_row = attr_buf[y], id_buf[y], out[y]
        width = ids.shape[0]
        x = 0
        while x < width:
            f = ids[x]
            if f < 0:
                out_row[x, 0], out_row[x, 1], out_row[x, 2] = background[0], background[1], background[2]
                x += 1
                continue
            which, back = face_material[f], face_back[f]
            stop = x + 1
            while (stop < width and stop - x < CHUNK and ids[stop] >= 0
                   and face_material[ids[stop]] == which and face_back[ids[stop]] == back):
                stop += 1
            mat = materials[which]
            _gather(row, x, stop, attrs, ids, -1.0 if back else 1.0, face_normal, mat, global_ambient, features)
            for i in range(lights.shape[0]):
                _add_light(row, stop - x, mat, lights[i], attrs.shape[0] >= 9, features)
            for k in range(stop - x):
                out_row[x + k, 0] = _clamp01(row[SUM, k])
                out_row[x + k, 1] = _clamp01(row[SUM + 1, k])
                out_row[x + k, 2] = _clamp01(row[SUM + 2, k])
            x = stop
        y = take(rows)


@njit(cache=True, error_model="numpy", inline="always")
def _gather(row, start, stop, attrs, ids, sign, face_normal, mat, global_ambient, features):
    """Pixels start..stop-1 (adjacent, of one material and side) of a row's planes `attrs` into the
    chunk's: unit normals times sign, positions, view vectors, vertex colors, sums at the unlit color.

    One loop, so that each variant compiles it once. Split into a loop per group of planes it
    ran 7 % faster (the teapot's pixel loop at 1920x1080, 10.0 against 10.7 ms on one thread)
    and compiled a second longer per variant.
    """
    use_colors = attrs.shape[0] >= 9
    local_viewer = (features & LOCAL_VIEWER) != 0
    mat_r, mat_g, mat_b = mat[M_AMB], mat[M_AMB + 1], mat[M_AMB + 2]
    unlit_r, unlit_g, unlit_b = unlit_part(mat, mat_r, mat_g, mat_b, global_ambient, features)
    cancelled = 0
    for k in range(stop - start):
        x = np.uint64(start + k)      # unsigned: no wrap-around select (raster/scanline.py, _span)
        nx, ny, nz = np.float64(attrs[0, x]), np.float64(attrs[1, x]), np.float64(attrs[2, x])
        length2 = nx * nx + ny * ny + nz * nz      # of float32 components: never under- or overflows
        usable = (length2 > 0.0) & (length2 < np.inf)
        inverse = sign / math.sqrt(length2) if usable else np.nan
        cancelled += 0 if usable else 1
        row[NX, k], row[NX + 1, k], row[NX + 2, k] = nx * inverse, ny * inverse, nz * inverse
        px, py, pz = np.float64(attrs[3, x]), np.float64(attrs[4, x]), np.float64(attrs[5, x])
        row[PX, k], row[PX + 1, k], row[PX + 2, k] = px, py, pz
        if local_viewer:    # v = -p / |p|, and (0, 0, 1) at the eye itself
            length = math.sqrt(px * px + py * py + pz * pz)
            to_eye = -1.0 / length if length > 0.0 else 0.0
            row[VX, k], row[VX + 1, k] = px * to_eye, py * to_eye
            row[VX + 2, k] = pz * to_eye if length > 0.0 else 1.0
        if use_colors:
            cr, cg, cb = np.float64(attrs[6, x]), np.float64(attrs[7, x]), np.float64(attrs[8, x])
            row[COLOR, k], row[COLOR + 1, k], row[COLOR + 2, k] = cr, cg, cb
            row[SUM, k], row[SUM + 1, k], row[SUM + 2, k] = unlit_part(mat, cr, cg, cb, global_ambient, features)
        else:
            row[SUM, k], row[SUM + 1, k], row[SUM + 2, k] = unlit_r, unlit_g, unlit_b
    if cancelled > 0:
        for k in range(stop - start):      # interpolation cancelled these normals: the face's own
            if row[NX, k] != row[NX, k]:
                f = ids[start + k]
                row[NX, k] = sign * face_normal[f, 0]
                row[NX + 1, k] = sign * face_normal[f, 1]
                row[NX + 2, k] = sign * face_normal[f, 2]


@njit(cache=True, error_model="numpy", inline="always")
def _add_light(row, n, mat, light, use_colors, features):
    """row[SUM:SUM+3] += one light's term at each of the n packed pixels (a loop LLVM vectorizes)."""
    nx, ny, nz, px, py, pz = row[NX], row[NX + 1], row[NX + 2], row[PX], row[PX + 1], row[PX + 2]
    vx, vy, vz, cr, cg, cb = row[VX], row[VX + 1], row[VX + 2], row[COLOR], row[COLOR + 1], row[COLOR + 2]
    local_viewer = (features & LOCAL_VIEWER) != 0
    local = (features & LOCAL_LIGHTS) != 0 and light[L_POS + 3] != 0.0
    attenuated = (features & ATTENUATION) != 0 and local and light[L_IS_ATTEN] != 0.0
    spot = (features & SPOT) != 0 and light[L_IS_SPOT] != 0.0
    specular = (features & SPECULAR) != 0 and light[L_HAS_SPEC] != 0.0
    lx, ly, lz = light[L_POS], light[L_POS + 1], light[L_POS + 2]
    kc, kl, kq = light[L_ATT], light[L_ATT + 1], light[L_ATT + 2]
    dx_, dy_, dz_ = light[L_DIR], light[L_DIR + 1], light[L_DIR + 2]
    cutoff, spot_exp = light[L_COS_CUTOFF], light[L_SPOT_EXP]
    # light color times material color, as light_point multiplies them (light first)
    dif_r, dif_g, dif_b = light[L_DIF], light[L_DIF + 1], light[L_DIF + 2]
    amb_r, amb_g, amb_b = light[L_AMB], light[L_AMB + 1], light[L_AMB + 2]
    spe_r, spe_g, spe_b = light[L_SPE] * mat[M_SPE], light[L_SPE + 1] * mat[M_SPE + 1], light[L_SPE + 2] * mat[M_SPE + 2]
    mat_ar, mat_ag, mat_ab = mat[M_AMB], mat[M_AMB + 1], mat[M_AMB + 2]
    mat_dr, mat_dg, mat_db = mat[M_DIF], mat[M_DIF + 1], mat[M_DIF + 2]
    shininess = mat[M_SHINE]
    reflection = light[L_REFLECT] != 0.0
    for k in range(n):
        if local:
            sx, sy, sz, dist = direction(lx - px[k], ly - py[k], lz - pz[k])
        else:
            sx, sy, sz, dist = lx, ly, lz, 0.0
        atten = 1.0
        if attenuated:
            denom = kc + kl * dist + kq * dist * dist
            atten = 1.0 / denom if denom > 0.0 else np.inf
        cone = 1.0
        if spot:
            cos_angle = -(sx * dx_ + sy * dy_ + sz * dz_)
            cone = power(max(cos_angle, 0.0), spot_exp) if cos_angle >= cutoff else 0.0
        n_dot_s = nx[k] * sx + ny[k] * sy + nz[k] * sz
        lambert = max(n_dot_s, 0.0)
        ar, ag, ab = (cr[k], cg[k], cb[k]) if use_colors else (mat_ar, mat_ag, mat_ab)
        dr, dg, db = (cr[k], cg[k], cb[k]) if use_colors else (mat_dr, mat_dg, mat_db)
        tr = dif_r * dr * lambert
        tg = dif_g * dg * lambert
        tb = dif_b * db * lambert
        if (features & LIGHT_AMBIENT) != 0:
            tr += amb_r * ar
            tg += amb_g * ag
            tb += amb_b * ab
        if specular:
            wx, wy, wz = (vx[k], vy[k], vz[k]) if local_viewer else (0.0, 0.0, 1.0)
            if reflection:
                twice = 2.0 * n_dot_s
                cosine = (twice * nx[k] - sx) * wx + (twice * ny[k] - sy) * wy + (twice * nz[k] - sz) * wz
            else:
                hx, hy, hz = sx + wx, sy + wy, sz + wz
                h_length = math.sqrt(hx * hx + hy * hy + hz * hz)
                h_dot = nx[k] * hx + ny[k] * hy + nz[k] * hz
                cosine = h_dot / h_length if h_length > 0.0 else 0.0
            spec = power(max(cosine, 0.0), shininess) if n_dot_s > 0.0 else 0.0
            tr += spe_r * spec
            tg += spe_g * spec
            tb += spe_b * spec
        if (features & (SPOT | ATTENUATION)) == 0:
            row[SUM, k] += tr
            row[SUM + 1, k] += tg
            row[SUM + 2, k] += tb
        else:   # a product with 0 is 0, even when the attenuation is infinite
            factor = atten * cone
            row[SUM, k] += factor * tr if (cone != 0.0) & (tr != 0.0) else 0.0
            row[SUM + 1, k] += factor * tg if (cone != 0.0) & (tg != 0.0) else 0.0
            row[SUM + 2, k] += factor * tb if (cone != 0.0) & (tb != 0.0) else 0.0
