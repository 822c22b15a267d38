"""The plain passes: a frame without effects, and the line modes.

Every filled mode here is one pass of the scanline rasterizer into this
thread's scratch buffers (raster/framebuffer.py: scratch):
- gouraud: the vertex colors are the attributes, and the attribute buffer
  is the frame itself (interpolated colors over the background);
- phong: normal and eye position (and vertex color) in row planes, then
  lit once per covered pixel (shading/pixels.py: shade_pixels);
- flat and unlit: only the id buffer, then each face's one color
  painted (shading/faces.py: paint_faces).
The line modes draw edges by their own rasterizer (raster/lines.py),
hidden-line over a depth-only pass with polygon offset.
"""

from __future__ import annotations

import time

import numpy as np

from scanshade.frame import Part, background_rgb, cleared_frame, flat_inputs, unlit_colors, window
from scanshade.geometry.clip import clip_segments, clip_triangles
from scanshade.raster import framebuffer
from scanshade.raster.scanline import rasterize
from scanshade.raster.tasks import task_counter
from scanshade.shading import plan
from scanshade.shading.faces import paint_faces
from scanshade.shading.pixels import shade_pixels
from scanshade.shading.variants import call_variant


def gouraud_vertices(part: Part, lighting):
    """(clip, colors, faces): the part's lit vertex colors, and a back-lit copy of the vertices for back faces."""
    front = lighting.light(part.normals, part.eye, part.material, part.colors)
    if not part.back.any():
        return part.clip, front, part.faces
    back = lighting.light(-part.normals, part.eye, part.back_material, part.colors)
    faces = np.where(part.back[:, None], part.faces + len(part.clip), part.faces)
    return np.vstack((part.clip, part.clip)), np.vstack((front, back)), faces


def _flat_colors(part: Part, lighting) -> np.ndarray:
    """One color per face, computed before clipping so every clipped piece shares it."""
    points, normals, colors = flat_inputs(part, lighting.scene.render.flat_at)
    front = lighting.light(normals, points, part.material, colors)
    if not part.back.any():
        return front
    back = lighting.light(normals, points, part.back_material, colors)
    return np.where(part.back[:, None], back, front)


def _phong_attributes(part: Part):
    return np.hstack((part.normals, part.eye, part.colors)) if len(part.colors) else np.hstack((part.normals, part.eye))


def _concat(items):
    """Concatenate per-part (pos, attrs, faces) with vertex offsets."""
    if len(items) == 1:
        return items[0]
    offset, faces = 0, []
    for pos, _, f in items:
        faces.append(f + offset)
        offset += len(pos)
    pos = np.vstack([i[0] for i in items])
    attrs = np.vstack([i[1] for i in items])
    return pos, attrs, np.vstack(faces) if faces else np.zeros((0, 3), np.int64)


def _windowed(items, scene, stats):
    """(pos, attrs, faces) items concatenated, clipped and through the viewport: snapped x, y, z, 1/w,
    the attributes, the triangles and each one's source face; counted in stats."""
    r = scene.render
    pos, attrs, faces = _concat(items)
    stats.triangles += len(faces)
    pos, attrs, tris, src = clip_triangles(pos, attrs, faces, r.width, r.height)
    stats.clipped_triangles += len(tris)
    return (*window(pos, r.width, r.height), attrs, tris, src.astype(np.int32))


def fill(items, scene, stats, *, perspective, offset_factor=0.0, attr_buf=None, clear_attrs=0.0, image_rows=True,
         planar=False):
    """Clip, set up and rasterize (pos, attrs, faces) items into this thread's scratch depth and id buffers.

    The buffers come back in image rows (row 0 at the top), or window rows;
    attr_buf is the given one, or scratch too (in row planes with `planar`:
    raster/scanline.py, rasterize). Returns (depth, attr_buf, id_buf).
    """
    r = scene.render
    t = time.perf_counter()
    xs, ys, zs, iws, attrs, tris, src = _windowed(items, scene, stats)
    t = stats.add("geometry", t)
    shape = (r.height, r.width)
    if attr_buf is None:
        if planar:
            attr_buf = framebuffer.scratch("attr_planes", (r.height, attrs.shape[1], r.width), np.float32)
        else:
            attr_buf = framebuffer.scratch("attrs", shape + (attrs.shape[1],), np.float32)
    depth, attr_buf, id_buf, fragments = rasterize(
        xs, ys, zs, iws, attrs, tris, src, width=r.width, height=r.height,
        perspective=perspective, offset_factor=offset_factor, attr_buf=attr_buf,
        depth=framebuffer.scratch("depth", shape, np.float32), id_buf=framebuffer.scratch("ids", shape, np.int32),
        clear=True, clear_attrs=clear_attrs, image_rows=image_rows, planar=planar, stepping=r.stepping)
    stats.add("raster", t)
    stats.fragments += fragments
    return depth, attr_buf, id_buf


def _shade_phong(parts, lighting, attr_buf, id_buf, color, stats):
    t = time.perf_counter()
    materials = np.vstack([np.vstack((p.material, p.back_material)) for p in parts])
    face_material = np.concatenate([np.where(p.back, 2 * i + 1, 2 * i) for i, p in enumerate(parts)])
    call_variant(shade_pixels, 8, attr_buf, id_buf, face_material, np.concatenate([p.back for p in parts]),
                 np.vstack([p.face_normals for p in parts]), materials, lighting.lights, lighting.ambient,
                 plan.kernel_bits(lighting.features), background_rgb(lighting.scene), color, task_counter(),
                 work=len(color))
    stats.add("shade", t)
    return color


def draw_filled(mode, parts, lighting, stats, color, cover=None):
    """A filled mode (flat, gouraud, phong, unlit) without effects, drawn into color (image rows);
    cover, when given ((height, width) float32, image rows), gets each pixel's covered fraction."""
    scene = lighting.scene
    if scene.render.samples > 1:
        draw = _phong_multisampled if mode == "phong" else _draw_multisampled
        return draw(mode, parts, lighting, stats, color, cover)
    t = time.perf_counter()
    perspective = scene.render.interpolation == "perspective"
    if mode == "gouraud":   # the attribute buffer is the frame: interpolated colors over the background
        items = [gouraud_vertices(p, lighting) for p in parts]
        stats.add("shade", t)
        _, _, id_buf = fill(items, scene, stats, perspective=perspective, attr_buf=color,
                            clear_attrs=background_rgb(scene))
    elif mode == "phong":
        items = [(p.clip, _phong_attributes(p), p.faces) for p in parts]
        stats.add("shade", t)
        _, attr_buf, id_buf = fill(items, scene, stats, perspective=perspective, clear_attrs=None, planar=True)
        _shade_phong(parts, lighting, attr_buf, id_buf, color, stats)
    else:
        colors = [_flat_colors(p, lighting) if mode == "flat" else unlit_colors(p) for p in parts]
        face_colors = np.vstack(colors) if colors else np.zeros((0, 3))
        items = [(p.clip, np.zeros((len(p.clip), 0)), p.faces) for p in parts]
        t = stats.add("shade", t)
        _, _, id_buf = fill(items, scene, stats, perspective=perspective)
        t = time.perf_counter()
        paint_faces(id_buf, np.ascontiguousarray(face_colors, dtype=np.float32), background_rgb(scene), color)
        stats.add("shade", t)
    if cover is not None:
        np.greater_equal(id_buf, 0, out=cover, casting="unsafe")   # one sample: a pixel is covered or not
    return color


def _face_color_vertices(part: Part, face_colors: np.ndarray):
    """(clip, colors, faces) with each face's corners its own, in its one color (flat, unlit)."""
    corners = part.faces.reshape(-1)
    return part.clip[corners], np.repeat(face_colors, 3, axis=0), np.arange(len(corners)).reshape(-1, 3)


def _draw_multisampled(mode, parts, lighting, stats, color, cover):
    """flat, gouraud and unlit multisampled (raster/multisample.py): each pixel the mean of its
    samples, each sample the color of the primitive that covers and wins it, at the pixel's center."""
    from scanshade.raster.multisample import rasterize_ms

    scene = lighting.scene
    r = scene.render
    t = time.perf_counter()
    if mode == "gouraud":
        items = [gouraud_vertices(p, lighting) for p in parts]
    else:
        items = [_face_color_vertices(p, _flat_colors(p, lighting) if mode == "flat" else unlit_colors(p))
                 for p in parts]
    t = stats.add("shade", t)
    xs, ys, zs, iws, colors, tris, src = _windowed(items, scene, stats)
    t = stats.add("geometry", t)
    stats.fragments += rasterize_ms(xs, ys, zs, iws, colors, tris, src, samples=r.samples,
                                    color=color, background=background_rgb(scene), cover=cover,
                                    perspective=r.interpolation == "perspective", stepping=r.stepping)
    stats.add("raster", t)
    return color


def _line_rgb(scene) -> np.ndarray:
    """The line color, clamped as glColor's is."""
    return np.clip(np.asarray(scene.render.line_color, dtype=np.float64), 0.0, 1.0)


def _edges(parts, scene, stats, color, depth, line_rgb=None):
    from scanshade.raster.lines import draw_lines, triangle_edges

    r = scene.render
    line_rgb = _line_rgb(scene) if line_rgb is None else line_rgb
    for part in parts:
        a, b = triangle_edges(part.faces)
        p0, p1 = clip_segments(part.clip[a], part.clip[b], r.width, r.height)
        e0, e1 = p0[:, :3] / p0[:, 3:], p1[:, :3] / p1[:, 3:]
        sx, sy = r.width / 2.0, r.height / 2.0
        stats.fragments += draw_lines((e0[:, 0] + 1) * sx, (e0[:, 1] + 1) * sy, (e0[:, 2] + 1) * 0.5,
                                      (e1[:, 0] + 1) * sx, (e1[:, 1] + 1) * sy, (e1[:, 2] + 1) * 0.5,
                                      color, depth if depth is not None else np.ones((1, 1), np.float32),
                                      line_rgb, depth is not None)


def draw_lines_mode(mode, parts, scene, stats, cover=None) -> np.ndarray:
    """wireframe or hidden-line: a new frame in window rows (row 0 at the bottom). cover, when given
    ((height, width) float32, window rows), gets each pixel's covered fraction: the lines' samples,
    and hidden-line's faces too (they are drawn, in the background color, as OpenGL draws them)."""
    if scene.render.samples > 1:
        return _lines_multisampled(mode, parts, scene, stats, cover)
    color = cleared_frame(scene)
    depth = None
    if mode == "hidden-line":
        empty = [(p.clip, np.zeros((len(p.clip), 0)), p.faces) for p in parts]
        depth, _, id_buf = fill(empty, scene, stats, perspective=False, offset_factor=1.0, image_rows=False)
    t = time.perf_counter()
    if cover is None:
        _edges(parts, scene, stats, color, depth)
    else:   # the lines into a mask, and the frame from it: a line may have the background's color
        mask = np.zeros(color.shape, np.float32)
        _edges(parts, scene, stats, mask, depth, line_rgb=np.ones(3))
        lined = mask[..., 0] > 0.0
        color[lined] = _line_rgb(scene).astype(np.float32)
        cover[:] = lined
        if depth is not None:
            cover[id_buf >= 0] = 1.0
    stats.add("raster", t)
    return color


def _phong_multisampled(mode, parts, lighting, stats, color, cover):
    """Phong multisampled: one fragment per pixel and primitive (raster/multisample.py), each lit at
    the pixel's center with its own normal and position by the single-sampled kernel
    (shading/pixels.py: shade_pixels), so a silhouette pixel mixes its primitives' colors, not
    their attributes; then resolved."""
    from scanshade.raster.multisample import multisample_fragments, resolve_fragments

    scene = lighting.scene
    r = scene.render
    t = time.perf_counter()
    # every part has vertex colors or none (pipeline.py lights a mix as effect fragments)
    xs, ys, zs, iws, attrs, tris, src = _windowed([(p.clip, _phong_attributes(p), p.faces) for p in parts],
                                                  scene, stats)
    t = stats.add("geometry", t)
    f_attr, f_face, f_weight, pix_start, pix_count, n = multisample_fragments(
        xs, ys, zs, iws, attrs, tris, src, samples=r.samples, width=r.width, height=r.height,
        perspective=r.interpolation == "perspective", stepping=r.stepping)
    stats.fragments += n
    t = stats.add("raster", t)
    # the fragments' planes are rows of a frame: the single-sampled kernel lights them as one
    face_material = np.concatenate([np.where(p.back, 2 * i + 1, 2 * i) for i, p in enumerate(parts)])
    materials = np.vstack([np.vstack((p.material, p.back_material)) for p in parts])
    rows = max(1, -(-n // r.width))   # the rows that hold fragments: the list's room beyond is empty
    lit = framebuffer.scratch("ms_lit", (f_attr.shape[0], r.width, 3), np.float32)[:rows]
    call_variant(shade_pixels, 8, f_attr[:rows], f_face[:rows * r.width].reshape(rows, r.width), face_material,
                 np.concatenate([p.back for p in parts]), np.vstack([p.face_normals for p in parts]), materials,
                 lighting.lights, lighting.ambient, plan.kernel_bits(lighting.features), background_rgb(scene), lit,
                 task_counter(), work=rows)
    shaded = lit.reshape(-1, 3)[:n]
    resolve_fragments(pix_start, pix_count, f_weight, shaded, r.samples, background_rgb(scene).astype(np.float64),
                      True, color, cover if cover is not None else np.zeros((0, 0), np.float32))
    stats.add("shade", t)
    return color


def _line_quads(parts, scene):
    """Every edge as OpenGL's multisampled line: a rectangle 1 px wide centered on the segment, its
    ends square (two triangles); snapped (x, y) window coordinates, z, and the triangles.

    The ends and the half-width offset across the line are snapped apart and then added, as
    llvmpipe does (lp_setup_line.c, rectangular lines): the corners are exact on the subpixel grid,
    and a line's two long sides are parallel there, so one sample more or less at a line's side
    is not a rounding of the corner's sum."""
    from scanshade.raster.edges import SUBPIXEL, snap
    from scanshade.raster.lines import triangle_edges

    r = scene.render
    ends = []
    for part in parts:
        a, b = triangle_edges(part.faces)
        p0, p1 = clip_segments(part.clip[a], part.clip[b], r.width, r.height)
        e0, e1 = p0[:, :3] / p0[:, 3:], p1[:, :3] / p1[:, 3:]
        scale = np.array([r.width / 2.0, r.height / 2.0, 0.5])
        ends.append(((e0 + 1.0) * scale, (e1 + 1.0) * scale))
    if not ends:
        return np.zeros((0, 2), np.int64), np.zeros(0), np.zeros((0, 3), np.int64)
    w0, w1 = np.vstack([e[0] for e in ends]), np.vstack([e[1] for e in ends])
    d = w1[:, :2] - w0[:, :2]
    length = np.hypot(d[:, 0], d[:, 1])
    keep = length > 0.0
    w0, w1, d, length = w0[keep], w1[keep], d[keep], length[keep]
    half = snap(np.column_stack((-d[:, 1], d[:, 0])) / (2.0 * length[:, None]))   # half a pixel across
    s0, s1 = snap(w0[:, :2]), snap(w1[:, :2])
    corners = np.stack([s0 + half, s0 - half, s1 - half, s1 + half], axis=1)
    # depth on the line's own plane, constant across it: each corner's projection onto the segment.
    # llvmpipe anchors a line's planes half a pixel off (its line setup subtracts a pixel offset of
    # 0.5 that its coverage does not): a sample's depth is the plane's half a pixel up and right,
    # measured on Mesa's 4-sample hidden lines (tests/reference); the corners say the same here.
    along = ((corners / SUBPIXEL + 0.5 - w0[:, None, :2]) * d[:, None, :]).sum(axis=2) / (length ** 2)[:, None]
    depth = w0[:, 2:3] + along * (w1[:, 2:3] - w0[:, 2:3])
    base = 4 * np.arange(len(w0))[:, None]
    tris = np.vstack([np.hstack((base, base + 1, base + 2)), np.hstack((base, base + 2, base + 3))])
    return corners.reshape(-1, 2), depth.reshape(-1), tris


def _lines_multisampled(mode, parts, scene, stats, cover=None):
    """The line modes multisampled: each edge a 1-px-wide rectangle (OpenGL's multisampled line) whose
    samples are covered by the same rule as a triangle's; hidden-line's faces first, pushed back by
    glPolygonOffset(1, 1) and in the background color, so each line sample is tested against the
    surfaces' own samples. A new frame in window rows."""
    from scanshade.raster.multisample import rasterize_ms

    r = scene.render
    t = time.perf_counter()
    snapped, z, tris = _line_quads(parts, scene)
    line = _line_rgb(scene)
    background = background_rgb(scene).astype(np.float64)
    xs, ys, zs = snapped[:, 0], snapped[:, 1], z if mode == "hidden-line" else np.zeros(len(z))
    colors, offsets = np.tile(line, (len(xs), 1)), np.zeros(len(tris))
    if mode == "hidden-line":   # the faces, then the lines: in one pass, in that order
        fx, fy, fz, _, _, face_tris, _ = _windowed([(p.clip, np.zeros((len(p.clip), 0)), p.faces) for p in parts],
                                                   scene, stats)
        tris = np.vstack((face_tris, tris + len(fx)))
        xs, ys, zs = np.concatenate((fx, xs)), np.concatenate((fy, ys)), np.concatenate((fz, zs))
        colors = np.vstack((np.tile(background, (len(fx), 1)), colors))
        offsets = np.concatenate((np.ones(len(face_tris)), offsets))
    t = stats.add("geometry", t)
    color = np.empty((r.height, r.width, 3), np.float32)
    stats.fragments += rasterize_ms(xs, ys, zs, np.ones(len(xs)), colors, tris, np.arange(len(tris), dtype=np.int32),
                                    samples=r.samples, color=color, background=background, cover=cover,
                                    perspective=False, image_rows=False, stepping=r.stepping, offsets=offsets)
    stats.add("raster", t)
    return color
