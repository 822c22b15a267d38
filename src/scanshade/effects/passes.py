"""A frame with effects: shadow maps, the opaque pass, the transparent pass.

pipeline.py hands a frame over to render_effects when its plan has an
effect bit that the mode uses; a frame without one never comes here.
Everything a pass starts from comes in as arguments or from below: the
objects' parts and the frame's lighting (frame.py), the meshes
(assets.py), the rasterizer and the shading kernels.

1. Shadow maps (lit modes, SHADOWS): each shadow-casting light's depth,
   from every opaque object (effects/shadows.py).
2. The opaque pass: the opaque objects through the scanline rasterizer
   with depth writes, as in a plain frame, but the attribute buffer holds
   what the pixels still need (terms or normals, eye-space position for
   the shadow test, u and v), and each covered pixel is then shaded as a
   fragment: visibility per shadow-casting light, the texel, the color.
3. The transparent pass (TRANSPARENCY): the transparent objects'
   fragments in front of the opaque depth, listed per pixel
   (effects/blend.py), shaded the same way, and composited back to front.

Per mode, the attributes are:
- phong: (n, p[, vertex color][, u, v]), lit per fragment
  (shading/terms.shade_fragments);
- gouraud: the per-vertex terms of shading/terms.term_layout
  (the shadow-casting lights' diffuse + specular apart from the rest,
  the secondary color apart with separate_specular), [p,] [u, v], summed
  and clamped per fragment (combine_terms), so the shadow test and the
  texture are per pixel;
- flat: the same terms, computed once per face (before clipping, as the
  plain flat mode) and given to each of the face's three corners;
- unlit: [u, v]; the material's diffuse (or the provoking vertex color)
  times the texel.
An object's opacity is its material's diffuse alpha (the back material's
on back faces lit as such) times the texel's alpha. An object with an
alpha test (a glTF MASK material) is drawn in the transparent pass: a
fragment whose alpha passes is composited with alpha 1, one that fails
with alpha 0, which is glAlphaFunc's picture for the nearest passing
fragment; such an object casts no shadow.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from scanshade.assets import object_mesh
from scanshade.effects import blend, shadows, textures
from scanshade.errors import SceneError
from scanshade.frame import background_rgb, cleared_frame, flat_inputs, unlit_colors, window
from scanshade.geometry.clip import clip_triangles
from scanshade.raster import framebuffer
from scanshade.raster.multisample import fragment_pixels, fragment_rows, multisample_fragments, resolve_fragments
from scanshade.raster.scanline import rasterize
from scanshade.shading import plan as effect_plan
from scanshade.shading.lighting import M_ALPHA
from scanshade.shading.plan import LIT, SEPARATE_SPECULAR, SHADOWS, TEXTURE, TRANSPARENCY, kernel_bits
from scanshade.lanes import blocks
from scanshade.shading.terms import (FRAGMENT_BLOCK, VERTEX_BLOCK, combine_terms, light_vertex_terms,
                                    no_visibility, shade_fragments, term_layout)
from scanshade.shading.variants import call_variant

@dataclass
class _Item:
    """One object's share of a pass: vertices, attributes, faces, and per-face facts."""

    clip: np.ndarray     # (V, 4)
    attrs: np.ndarray    # (V, K)
    uvs: np.ndarray      # (V, 2), for the texture's level of detail
    faces: np.ndarray    # (F, 3)
    face: dict           # name -> (F, ...) array


@dataclass
class _Layout:
    """Which attribute columns hold what (-1: absent)."""

    width: int
    pos_col: int = -1
    uv_col: int = -1
    color_col: int = -1


class _Context:
    """What shading a fragment needs, for every pass of the frame."""

    def __init__(self, mode, scene, parts, lighting, plan):
        self.mode = mode
        self.scene = scene
        self.lighting = lighting
        # TRANSPARENCY decides passes, not arithmetic: kept out of the kernels' variants.
        self.features = lighting.features & ~TRANSPARENCY
        if mode not in LIT:
            self.features &= ~(SHADOWS | SEPARATE_SPECULAR)
        self.plan = plan
        self.materials = np.vstack([np.vstack((p.material, p.back_material)) for p in parts])
        self.no_slots = np.full(len(scene.lights), -1, np.int64)
        self.maps = None
        textured = [f["texture"] for f in plan.objects if f["texture"] is not None]
        unique = list({id(t): t for t in textured}.values())
        self.texture_index = {id(t): i for i, t in enumerate(unique)}
        self.textures = textures.TextureSet.pack(unique) if unique else None
        self.any_colors = any(len(p.colors) for p in parts)
        self.layout = self._layout()

    @property
    def n_slots(self) -> int:
        return self.maps.n_slots if self.maps is not None else 0

    @property
    def shadow_slot(self) -> np.ndarray:
        return self.maps.light_slot if self.maps is not None else self.no_slots

    def _layout(self) -> _Layout:
        k = 0
        layout = _Layout(0)
        if self.mode == "phong":
            layout.pos_col, k = 3, 6
            if self.any_colors:
                layout.color_col, k = k, k + 3
        elif self.mode in LIT:
            k = term_layout(self.features, len(self.plan.shadow_lights))[2]
            if self.features & SHADOWS:
                layout.pos_col, k = k, k + 3
        if self.features & TEXTURE:
            layout.uv_col, k = k, k + 2
        layout.width = k
        return layout


# --- items ---------------------------------------------------------------------------------

def _object_uvs(obj, index, scene, mesh, texture):
    if texture is None:
        return np.zeros((mesh.n_vertices, 2))
    if mesh.uvs is None:
        raise SceneError(scene.source, f"object.{index}", "texture",
                         "the mesh has no texture coordinates, which a texture needs")
    return np.asarray(mesh.uvs, dtype=np.float64)


# The cutoff of a face drawn without an alpha test: every alpha passes.
NO_ALPHA_TEST = -1.0


def _face_arrays(part, index, ctx, texture, obj) -> dict:
    n = len(part.faces)
    cutoff = ctx.plan.objects[index]["alpha_test"]
    return {
        "material": np.where(part.back, 2 * index + 1, 2 * index).astype(np.int64),
        "back": np.asarray(part.back, np.bool_),
        "normal": np.ascontiguousarray(part.face_normals, dtype=np.float64),
        "colored": np.full(n, len(part.colors) > 0),
        "texture": np.full(n, ctx.texture_index[id(texture)] if texture is not None else textures.NO_TEXTURE,
                           np.int64),
        "filter": np.full(n, textures.FILTERS[obj.texture_filter], np.int64),
        "alpha": np.where(part.back, part.back_material[M_ALPHA], part.material[M_ALPHA]),
        "cutoff": np.full(n, NO_ALPHA_TEST if cutoff is None else cutoff),
    }


def _terms(ctx, normals, points, material, colors):
    out = np.empty((len(normals), term_layout(ctx.features, ctx.n_slots)[2]))
    if len(normals):
        call_variant(light_vertex_terms, 8, np.ascontiguousarray(normals, dtype=np.float64),
                     np.ascontiguousarray(points, dtype=np.float64), material,
                     np.ascontiguousarray(colors, dtype=np.float64), ctx.lighting.lights, ctx.lighting.ambient,
                     ctx.shadow_slot, ctx.n_slots, kernel_bits(ctx.features), out,
                     work=blocks(len(normals), VERTEX_BLOCK))
    return out


def _columns(ctx, first, eye, uvs):
    """The attribute rows: the mode's own columns, then p (shadows) and u, v (texture) where the layout has them."""
    columns = [first]
    if ctx.mode != "phong" and ctx.layout.pos_col >= 0:
        columns.append(eye)
    if ctx.layout.uv_col >= 0:
        columns.append(uvs)
    return np.hstack(columns)


def _phong_item(ctx, part, uvs, face):
    colors = part.colors if len(part.colors) else np.zeros((len(part.clip), 3))
    first = np.hstack([part.normals, part.eye] + ([colors] if ctx.any_colors else []))
    return _Item(part.clip, _columns(ctx, first, part.eye, uvs), uvs, part.faces, face)


def _gouraud_item(ctx, part, uvs, face):
    terms = _terms(ctx, part.normals, part.eye, part.material, part.colors)
    if not part.back.any():
        return _Item(part.clip, _columns(ctx, terms, part.eye, uvs), uvs, part.faces, face)
    back = _terms(ctx, -part.normals, part.eye, part.back_material, part.colors)
    faces = np.where(part.back[:, None], part.faces + len(part.clip), part.faces)
    twice = lambda a: np.vstack((a, a))   # noqa: E731  (the back-lit copy of the vertices)
    attrs = _columns(ctx, np.vstack((terms, back)), twice(part.eye), twice(uvs))
    return _Item(twice(part.clip), attrs, twice(uvs), faces, face)


def _flat_item(ctx, part, uvs, face):
    """Terms once per face (the plain flat mode's points and normals), on three corners of their own."""
    points, normals, colors = flat_inputs(part, ctx.scene.render.flat_at)
    terms = _terms(ctx, normals, points, part.material, colors)
    if part.back.any():
        terms = np.where(part.back[:, None], _terms(ctx, normals, points, part.back_material, colors), terms)
    corners = part.faces.reshape(-1)
    faces = np.arange(len(corners), dtype=np.int64).reshape(-1, 3)
    attrs = _columns(ctx, np.repeat(terms, 3, axis=0), part.eye[corners], uvs[corners])
    return _Item(part.clip[corners], attrs, uvs[corners], faces, face)


def _unlit_item(ctx, part, uvs, face):
    face["color"] = np.ascontiguousarray(unlit_colors(part), dtype=np.float64)
    attrs = uvs if ctx.layout.uv_col >= 0 else np.zeros((len(part.clip), 0))
    return _Item(part.clip, attrs, uvs, part.faces, face)


_ITEMS = {"phong": _phong_item, "gouraud": _gouraud_item, "flat": _flat_item, "unlit": _unlit_item}


def _items(ctx, parts):
    """(opaque items, transparent items), each in the scene's order."""
    opaque, transparent = [], []
    for index, (obj, part) in enumerate(zip(ctx.scene.objects, parts)):
        facts = ctx.plan.objects[index]
        texture = facts["texture"]
        uvs = _object_uvs(obj, index, ctx.scene, object_mesh(obj, index, ctx.scene), texture)
        item = _ITEMS[ctx.mode](ctx, part, uvs, _face_arrays(part, index, ctx, texture, obj))
        (transparent if facts["transparent"] else opaque).append(item)
    return opaque, transparent


@dataclass
class _Batch:
    """The items of one pass, concatenated: what the rasterizer and the shading kernels take."""

    clip: np.ndarray
    attrs: np.ndarray
    faces: np.ndarray
    face: dict
    planes: np.ndarray | None


def _batch(ctx, items) -> _Batch:
    offsets = np.cumsum([0] + [len(i.clip) for i in items[:-1]])
    clip = np.vstack([i.clip for i in items])
    uvs = np.vstack([i.uvs for i in items])
    faces = np.vstack([i.faces + o for i, o in zip(items, offsets)]).astype(np.int64)
    attrs = np.vstack([i.attrs.reshape(len(i.clip), ctx.layout.width) for i in items])
    face = {key: np.concatenate([i.face[key] for i in items]) for key in items[0].face}
    planes = textures.face_uv_planes(clip, uvs, faces) if ctx.features & TEXTURE else None
    return _Batch(clip, attrs, faces, face, planes)


# --- shading fragments -----------------------------------------------------------------------

def _shade(ctx, batch: _Batch, attrs, faces, pixels):
    """(colors (N, 3) float32, alpha (N,)) of N fragments of a batch."""
    n = len(attrs)
    r = ctx.scene.render
    vis = no_visibility(n)
    if ctx.features & SHADOWS and n:
        vis = shadows.visibility(attrs, ctx.layout.pos_col, faces, batch.face["normal"], ctx.maps)
    texel = np.ones((1, 4), np.float32)
    if ctx.features & TEXTURE:
        texel = textures.sample(attrs, ctx.layout.uv_col, faces, pixels, r.width, r.height,
                                batch.face["texture"], batch.face["filter"], batch.planes, ctx.textures)
    color = np.empty((n, 3), np.float32)
    if n == 0:
        return color, np.zeros(0)
    if ctx.mode == "phong":
        call_variant(shade_fragments, 13, attrs, faces, batch.face["material"], batch.face["back"],
                     batch.face["normal"], batch.face["colored"], ctx.materials, max(ctx.layout.color_col, 0),
                     ctx.lighting.lights, ctx.lighting.ambient, ctx.shadow_slot, vis, texel, kernel_bits(ctx.features), color,
                     work=blocks(n, FRAGMENT_BLOCK))
    elif ctx.mode in LIT:
        call_variant(combine_terms, 4, attrs, ctx.n_slots, vis, texel, kernel_bits(ctx.features), color,
                     work=blocks(len(attrs), FRAGMENT_BLOCK))
    else:
        lit = batch.face["color"][faces]
        if ctx.features & TEXTURE:
            lit = lit * texel[:, :3]
        color[:] = np.clip(lit, 0.0, 1.0)
    alpha = batch.face["alpha"][faces]
    if ctx.features & TEXTURE:
        alpha = alpha * texel[:, 3]
    cutoff = batch.face["cutoff"][faces]
    # The alpha test: a fragment that passes is opaque, one that fails leaves its pixel as it was.
    alpha = np.where(cutoff == NO_ALPHA_TEST, alpha, (alpha >= cutoff).astype(alpha.dtype))
    return color, alpha


# --- the passes --------------------------------------------------------------------------------

def _to_window(batch, scene, stats):
    r = scene.render
    stats.triangles += len(batch.faces)
    pos, attrs, tris, src = clip_triangles(batch.clip, batch.attrs, batch.faces, r.width, r.height)
    stats.clipped_triangles += len(tris)
    xs, ys, zs, iws = window(pos, r.width, r.height)
    return xs, ys, zs, iws, attrs, tris, src.astype(np.int32)


def _opaque_pass(ctx, items, color, stats, cover=None, behind=False):
    """Draws the opaque items into color (window rows); cover, unless None, gets each pixel's covered
    fraction (window rows). Returns, with behind, what the transparent pass is tested against: the
    depth buffer, or multisampled, an OpaqueSamples."""
    r = ctx.scene.render
    if r.samples > 1:
        return _opaque_pass_ms(ctx, items, color, stats, cover, behind)
    if not items:
        if cover is not None:
            cover[:] = 0.0
        return np.ones((r.height, r.width), np.float32)
    t = time.perf_counter()
    batch = _batch(ctx, items)
    xs, ys, zs, iws, attrs, tris, src = _to_window(batch, ctx.scene, stats)
    t = stats.add("geometry", t)
    shape = (r.height, r.width)
    depth, attr_buf, id_buf, fragments = rasterize(
        xs, ys, zs, iws, attrs, tris, src, width=r.width, height=r.height,
        perspective=r.interpolation == "perspective", clear=True, clear_attrs=None,
        depth=framebuffer.scratch("depth", shape, np.float32), id_buf=framebuffer.scratch("ids", shape, np.int32),
        attr_buf=framebuffer.scratch("attrs", shape + (attrs.shape[1],), np.float32), stepping=r.stepping)
    stats.fragments += fragments
    t = stats.add("raster", t)
    ids = id_buf.reshape(-1)
    pixels = np.flatnonzero(ids >= 0)
    faces = np.ascontiguousarray(ids[pixels])
    frag_attrs = np.ascontiguousarray(attr_buf.reshape(len(ids), ctx.layout.width)[pixels])
    shaded, _ = _shade(ctx, batch, frag_attrs, faces, pixels)
    color.reshape(-1, 3)[pixels] = shaded
    if cover is not None:
        np.greater_equal(id_buf, 0, out=cover, casting="unsafe")
    stats.add("shade", t)
    return depth


@dataclass
class OpaqueSamples:
    """The opaque pass's samples, multisampled: each sample's depth and which of its pixel's
    fragments holds it ((pixels, S), window rows), and those fragments' colors (pix_start into shaded)."""
    depth: np.ndarray
    slot: np.ndarray
    pix_start: np.ndarray
    shaded: np.ndarray


def _opaque_pass_ms(ctx, items, color, stats, cover, behind):
    """The opaque pass multisampled (raster/multisample.py): one fragment per pixel and primitive,
    shaded as a single-sampled pixel is (its shadow test, its texel at the pixel's center), resolved
    by the samples it holds."""
    r = ctx.scene.render
    n_pixels = r.height * r.width
    samples_into = ((np.empty((n_pixels, r.samples), np.float32), np.empty((n_pixels, r.samples), np.int8))
                    if behind else None)
    if not items:
        if cover is not None:
            cover[:] = 0.0
        if behind:
            samples_into[0][:], samples_into[1][:] = 1.0, -1
            return OpaqueSamples(*samples_into, np.zeros(n_pixels, np.int64), np.zeros((0, 3), np.float32))
        return None
    t = time.perf_counter()
    batch = _batch(ctx, items)
    xs, ys, zs, iws, attrs, tris, src = _to_window(batch, ctx.scene, stats)
    t = stats.add("geometry", t)
    f_attr, f_face, f_weight, pix_start, pix_count, n = multisample_fragments(
        xs, ys, zs, iws, attrs, tris, src, samples=r.samples, width=r.width, height=r.height,
        perspective=r.interpolation == "perspective", stepping=r.stepping, samples_into=samples_into)
    stats.fragments += n
    t = stats.add("raster", t)
    shaded, _ = _shade(ctx, batch, fragment_rows(f_attr, n), np.ascontiguousarray(f_face[:n]),
                       fragment_pixels(pix_start, pix_count, n))
    resolve_fragments(pix_start, pix_count, f_weight, shaded, r.samples,
                      background_rgb(ctx.scene).astype(np.float64), False, color,
                      cover if cover is not None else np.zeros((0, 0), np.float32))
    stats.add("shade", t)
    return OpaqueSamples(*samples_into, pix_start, shaded) if behind else None


def _transparent_pass(ctx, items, behind, color, stats, cover=None):
    """Composites the transparent items' fragments in front of the opaque pass (behind) over color
    and cover (window rows): per pixel, or multisampled, per sample."""
    if not items:
        return
    r = ctx.scene.render
    t = time.perf_counter()
    batch = _batch(ctx, items)
    xs, ys, zs, iws, attrs, tris, src = _to_window(batch, ctx.scene, stats)
    t = stats.add("geometry", t)
    perspective = r.interpolation == "perspective"
    if r.samples > 1:
        offsets, frag_depth, faces, mask, frag_attrs, pixels = blend.collect_sample_fragments(
            xs, ys, zs, iws, attrs, tris, src, behind.depth, samples=r.samples, width=r.width, height=r.height,
            perspective=perspective, stepping=r.stepping)
    else:
        offsets, frag_depth, faces, frag_attrs, pixels = blend.collect_fragments(
            xs, ys, zs, iws, attrs, tris, src, behind, perspective=perspective, stepping=r.stepping)
    stats.fragments += len(frag_depth)
    t = stats.add("raster", t)
    shaded, alpha = _shade(ctx, batch, frag_attrs, faces, pixels)
    if r.samples > 1:
        blend.composite_multisampled(offsets, frag_depth, mask, shaded, alpha,
                                     (behind.pix_start, behind.slot, behind.shaded, background_rgb(ctx.scene)),
                                     color, cover)
    else:
        blend.composite(offsets, frag_depth, shaded, alpha, color, cover)
    stats.add("shade", t)


def _shadow_maps(ctx, parts, stats):
    t = time.perf_counter()
    casters = [(part.eye, object_mesh(obj, i, ctx.scene).faces)
               for i, (obj, part) in enumerate(zip(ctx.scene.objects, parts))
               if not ctx.plan.objects[i]["transparent"]]
    receivers = np.vstack([part.eye for part in parts])
    ctx.maps = shadows.build_maps(ctx.scene, ctx.lighting.lights, ctx.plan.shadow_lights, casters, receivers)
    stats.add("raster", t)


def render_effects(mode, parts, lighting, stats, cover=None):
    """The filled modes with effects: a new frame in window order (row 0 at the bottom).

    parts: every object's (frame.py: scene_parts); lighting: the frame's
    (frame.py: Lighting), whose scene is drawn; cover, unless None, gets each pixel's coverage
    alpha (window rows): the fraction of its samples covered, transparent layers composited over
    it as their colors are (a_out = a + (1 - a) a_behind).
    """
    scene = lighting.scene
    plan = effect_plan.make_plan(scene)
    ctx = _Context(mode, scene, parts, lighting, plan)
    if ctx.features & SHADOWS:
        _shadow_maps(ctx, parts, stats)
    t = time.perf_counter()
    opaque, transparent = _items(ctx, parts)
    stats.add("shade", t)
    color = cleared_frame(scene)
    behind = _opaque_pass(ctx, opaque, color, stats, cover, behind=bool(transparent))
    _transparent_pass(ctx, transparent, behind, color, stats, cover)
    return color
