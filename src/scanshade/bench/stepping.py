"""What stepping costs and gains: each way's time, and its error against exact interpolation as spans grow.

`scanshade bench --stepping all`. A frame W px wide and a few rows high
is covered by one triangle whose left edge is the frame's left border, so
every row is one span of W pixels, anchored (or stepped down the edge) at
x = 0 and carried to its right end. Its channels are color ramps: one
across the span, one down the rows, one low-contrast ramp (0.50 to 0.52)
of the kind where a float32 stepper's drift shows in 8-bit output. Each
way of [render] stepping (raster/scanline.py) draws the frame

- into a float64 attribute buffer, whose values are compared with the
  exact interpolant of the snapped triangle (barycentric weights from the
  exact integer edge functions, NumPy): the maximum and RMS error over the
  frame, relative to max|c|, and the error at the span's far end;
- into the float32 buffer a frame uses, timed: the median of `repeat`
  rounds, the ways of one width back to back;
- into 8-bit values, quantized as the PNG writer does: the pixels that
  differ from the exact interpolant's.

Screen-linear interpolation: the study is about the stepping, and the
perspective divide would only add its own rounding on top.
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from scanshade.bench.run import machine
from scanshade.raster.edges import HALF, SUBPIXEL
from scanshade.raster.scanline import rasterize
from scanshade.scene.model import STEPPING_WAYS

WIDTHS = (16, 64, 256, 1024, 4096, 16384)
ROWS = 8
# Per channel, the value at the frame's left end and the change across its width (and down its rows).
_LEFT = np.array([0.1, 0.3, 0.50])
_ACROSS = np.array([0.8, 0.0, 0.02])
_DOWN = np.array([0.0, 0.5, 0.0])


def _triangle(width: int, rows: int):
    """Snapped vertices (3, 2) and their channel values (3, K): a triangle covering the whole frame."""
    fixed = np.array([[0, 0], [2 * width * SUBPIXEL, 0], [0, 2 * rows * SUBPIXEL]], np.int64)
    values = np.stack([_LEFT, _LEFT + 2 * _ACROSS, _LEFT + 2 * _DOWN])
    return fixed, values


def exact_interpolation(fixed, values, width: int, height: int) -> np.ndarray:
    """(H, W, K) float64: every pixel center's value, from the exact integer edge functions (window rows)."""
    p = np.asarray(fixed, np.int64)
    yy, xx = np.mgrid[0:height, 0:width].astype(np.int64)
    cx, cy = xx * SUBPIXEL + HALF, yy * SUBPIXEL + HALF

    def edge(a, b):
        return (p[b, 0] - p[a, 0]) * (cy - p[a, 1]) - (p[b, 1] - p[a, 1]) * (cx - p[a, 0])

    det = float((p[1, 0] - p[0, 0]) * (p[2, 1] - p[0, 1]) - (p[2, 0] - p[0, 0]) * (p[1, 1] - p[0, 1]))
    weights = np.stack([edge(1, 2) / det, edge(2, 0) / det, edge(0, 1) / det], axis=-1)
    return weights @ values


def _draw(fixed, values, width, rows, stepping, attr_buf):
    """The frame drawn into attr_buf (cleared first); returns (attr_buf, ids)."""
    n = len(fixed)
    _, attr_buf, ids, _ = rasterize(fixed[:, 0].copy(), fixed[:, 1].copy(), np.full(n, 0.5), np.ones(n), values,
                                    np.array([[0, 1, 2]]), np.zeros(1, np.int32), width=width, height=rows,
                                    perspective=False, attr_buf=attr_buf, clear=True, stepping=stepping)
    return attr_buf, ids


def _buffer(width, rows, dtype):
    return np.zeros((rows, width, len(_LEFT)), dtype)


def _quantized(values):
    return np.floor(np.clip(values, 0.0, 1.0) * 255.0 + 0.5)


def measure(width: int, stepping: str, rows: int = ROWS) -> dict:
    """One way at one width: errors (float64 buffer) and 8-bit differences against exact interpolation."""
    fixed, values = _triangle(width, rows)
    exact = exact_interpolation(fixed, values, width, rows)
    drawn, ids = _draw(fixed, values, width, rows, stepping, _buffer(width, rows, np.float64))
    assert (ids >= 0).all()   # every pixel is covered
    scale = float(np.abs(values).max())
    error = np.abs(drawn - exact) / scale
    frame, _ = _draw(fixed, values, width, rows, stepping, _buffer(width, rows, np.float32))
    eight_bit = _quantized(frame) != _quantized(exact)
    return {"width": width, "stepping": stepping,
            "max_error": float(error.max()), "rms_error": float(np.sqrt((error ** 2).mean())),
            "far_end_error": float(error[:, -1].max()),
            "differing_8bit_pixels": int(eight_bit.any(axis=-1).sum()), "pixels": width * rows}


def _time_round(width, ways, rows, buffers):
    out = {}
    fixed, values = _triangle(width, rows)
    _draw(fixed, values, width, rows, ways[-1], buffers[width])   # untimed: the last width's frame out of the caches
    for way in ways:
        t0 = time.perf_counter()
        _draw(fixed, values, width, rows, way, buffers[width])
        out[way] = time.perf_counter() - t0
    return out


def run_stepping(widths=WIDTHS, ways=STEPPING_WAYS, rows: int = ROWS, repeat: int = 20, on_step=None) -> dict:
    """Every way at every width: errors, 8-bit differences and the median time; a JSON-ready dict."""
    step = on_step or (lambda label: None)
    results = {}
    for width in widths:
        for way in ways:
            step(f"{way} {width} px")
            results[(way, width)] = measure(width, way, rows)
    buffers = {w: _buffer(w, rows, np.float32) for w in widths}
    for width in widths:                       # first calls: compile or cache load, not timed
        _time_round(width, ways, rows, buffers)
    samples = {key: [] for key in results}
    for r in range(repeat):
        step(f"timing round {r + 1}/{repeat}")
        for width in widths:
            for way, seconds in _time_round(width, ways, rows, buffers).items():
                samples[(way, width)].append(seconds)
    for key, times in samples.items():
        results[key]["seconds"] = statistics.median(times)
    return {"rows": rows, "widths": list(widths), "ways": list(ways), "repeat": repeat, "machine": machine(),
            "channels": {"left": _LEFT.tolist(), "across": _ACROSS.tolist(), "down": _DOWN.tolist()},
            "results": list(results.values())}


def text_table(study: dict) -> str:
    """The study for a terminal: one row per way and width."""
    lines = [f"stepping: one span per row, {study['rows']} rows, errors relative to max|c| "
             f"against exact interpolation (float64 buffers); time: float32 buffers, median of {study['repeat']}",
             f"{'way':<22}{'width':>7}{'max error':>12}{'RMS error':>12}{'far end':>12}{'8-bit off':>11}{'time':>10}"]
    for r in study["results"]:
        lines.append(f"{r['stepping']:<22}{r['width']:>7}{r['max_error']:>12.2e}{r['rms_error']:>12.2e}"
                     f"{r['far_end_error']:>12.2e}{r['differing_8bit_pixels']:>11}{r['seconds'] * 1e6:>8.0f} us")
    return "\n".join(lines)


def plot_stepping(study: dict, path) -> None:
    """Error against span length, one line per way (solid: maximum, dashed: RMS)."""
    from scanshade.bench.plot import require_matplotlib, save_small

    plt = require_matplotlib()
    fig, ax = plt.subplots(figsize=(6.4, 4.4), dpi=100)
    colors = dict(zip(STEPPING_WAYS, ("tab:blue", "tab:green", "tab:red")))
    floor = 1e-18   # an exact pixel has error 0: drawn at the floor of the log axis
    for way in study["ways"]:
        rows = sorted((r for r in study["results"] if r["stepping"] == way), key=lambda r: r["width"])
        widths = [r["width"] for r in rows]
        ax.plot(widths, [max(r["max_error"], floor) for r in rows], marker="o", color=colors.get(way),
                label=f"{way}, max", linewidth=1.2, markersize=4)
        ax.plot(widths, [max(r["rms_error"], floor) for r in rows], linestyle="--", color=colors.get(way),
                label=f"{way}, RMS", linewidth=1.0)
    ax.axhline(1 / 255, color="grey", linestyle=":", linewidth=0.8)
    ax.text(0.01, 1 / 255, "1/255", transform=ax.get_yaxis_transform(), fontsize=7, color="grey", va="bottom")
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xlabel("span length (px)")
    ax.set_ylabel("error relative to max|c| (float64 buffer)")
    ax.set_title("stepping: error against span length", fontsize=9)
    ax.grid(True, which="both", linewidth=0.3, alpha=0.5)
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_small(fig, path)
    plt.close(fig)


# --- the lecture's exercise: C(y) down the left edge -------------------------------------------

def edge_walk(scene) -> list[dict]:
    """C(y) at each row's first pixel of a one-triangle Gouraud scene, read from the renderer's buffer.

    The scene's object goes through the pipeline's own stages (its lit
    vertex colors, clipping, the window transform) and the rasterizer,
    into a float64 attribute buffer in window rows; for every row that
    has a covered pixel, the first one's value is read back and set beside
    the exact interpolant there. Returns one dict per row, bottom up:
    y, x (the row's first pixel), drawn (C(y)), exact, difference.
    """
    from scanshade.frame import Lighting, scene_parts, window
    from scanshade.geometry import transform
    from scanshade.geometry.clip import clip_triangles
    from scanshade.plain import gouraud_vertices

    r = scene.render
    view, proj = transform.camera_matrices(scene.camera, r.width, r.height)
    parts = scene_parts(scene, view, proj)
    if len(parts) != 1 or len(parts[0].faces) != 1:
        raise ValueError("edge_walk draws a scene of one object with one triangle")
    clip, colors, faces = gouraud_vertices(parts[0], Lighting(scene, view))
    pos, attrs, tris, _ = clip_triangles(clip, colors, faces, r.width, r.height)
    if len(tris) != 1:
        raise ValueError("edge_walk needs the triangle whole on screen (not clipped)")
    xs, ys, zs, iws = window(pos, r.width, r.height)
    buffer = np.zeros((r.height, r.width, 3), np.float64)
    _, buffer, ids, _ = rasterize(xs, ys, zs, iws, attrs, tris, np.zeros(1, np.int32), width=r.width,
                                  height=r.height, perspective=r.interpolation == "perspective",
                                  attr_buf=buffer, stepping=r.stepping)
    fixed = np.stack([xs[tris[0]], ys[tris[0]]], axis=1)
    exact = exact_interpolation(fixed, attrs[tris[0]], r.width, r.height)
    rows = []
    for y in range(r.height):
        covered = np.flatnonzero(ids[y] >= 0)
        if len(covered):
            x = int(covered[0])
            rows.append({"y": y, "x": x, "drawn": buffer[y, x].tolist(), "exact": exact[y, x].tolist(),
                         "difference": (buffer[y, x] - exact[y, x]).tolist()})
    return rows
