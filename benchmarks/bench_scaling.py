"""How the cost grows: time against triangle count, and against pixel count.

    python benchmarks/bench_scaling.py            # both sweeps, some minutes
    python benchmarks/bench_scaling.py --quick    # a few small points, to check the script

Triangles: the built-in benchmark sphere at a fixed 640x480, tessellated
from about 1e2 to 1e6 triangles. Pixels: the same sphere at a fixed
tessellation (N = 64, 3,968 triangles) from 160x120 to 2560x1920; the
sphere covers the same fraction of every image. Each point is the median
of `repeat` renders after a warm-up, per stage, timed in shuffled rounds
over all the points of a sweep (as scanshade.bench.run does).

Two fits summarize each curve: the slope of log(time) against log(count)
over the last decade of the range (1 = linear, below 1 = a fixed cost
still shows), and the least-squares line time = fixed + per_unit *
count over all points. Writes scaling.json and scaling.png next to this
file and prints Markdown tables for README.md.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
MODES = ("flat", "gouraud", "phong")
STAGES = ("geometry", "raster", "shade")
# Sphere tessellations with N^2 - 2N triangles: 1e2 to 1e6 in half decades.
TRIANGLE_N = (12, 20, 32, 56, 100, 178, 318, 564, 1002)
SIZES = ((160, 120), (320, 240), (640, 480), (1280, 960), (1920, 1440), (2560, 1920))
FIXED_N = 64
FIXED_SIZE = (640, 480)


def sweep(base, points, repeat, label):
    """Time every mode at every (tessellation, size) point: a warm-up each, then shuffled rounds."""
    from scanshade.bench.run import Variant, measured_scene, shaded, tessellated, timing_rounds
    from scanshade.pipeline import RenderStats, render

    scenes, triangles = {}, {}
    for mode in MODES:
        for n, size in points:
            key = (mode, n, size)
            scenes[key] = shaded(tessellated(measured_scene(base, size), n), Variant(mode, mode))
            print(f"  {label}: warm-up {mode} N={n} {size[0]}x{size[1]}", file=sys.stderr, flush=True)
            stats = RenderStats()
            render(scenes[key], stats=stats)
            triangles[key] = stats.triangles
    rows = []
    progress = lambda text: print(f"  {label}: {text}", file=sys.stderr, flush=True)
    for (mode, n, size), seconds in timing_rounds(scenes, repeat, progress).items():
        rows.append({"mode": mode, "tessellation": n, "width": size[0], "height": size[1],
                     "pixels": size[0] * size[1], "triangles": triangles[(mode, n, size)],
                     "total": seconds["total"]["median"], "min": seconds["total"]["min"],
                     "max": seconds["total"]["max"], **{s: seconds[s]["median"] for s in STAGES}})
    return rows


def fit(counts, seconds):
    """Slope of log t against log count over the last decade, and t = fixed + per_unit * count."""
    counts, seconds = np.asarray(counts, float), np.asarray(seconds, float)
    upper = counts >= counts.max() / 10.0 * (1.0 - 1e-9)
    slope = float(np.polyfit(np.log(counts[upper]), np.log(seconds[upper]), 1)[0])
    per_unit, fixed = np.polyfit(counts, seconds, 1)
    return {"loglog_slope": slope, "fixed_s": float(fixed), "per_unit_s": float(per_unit)}


def fits(rows, key):
    return {mode: fit([r[key] for r in rows if r["mode"] == mode], [r["total"] for r in rows if r["mode"] == mode])
            for mode in MODES}


def markdown(rows, key, fitted, unit):
    head = [key, *(f"{m} ms" for m in MODES)]
    lines = ["| " + " | ".join(head) + " |", "| " + " | ".join(["---:"] * len(head)) + " |"]
    for value in sorted({r[key] for r in rows}):
        cells = [f"{value:,}"]
        for mode in MODES:
            row = next(r for r in rows if r[key] == value and r["mode"] == mode)
            cells.append(f"{row['total'] * 1e3:.1f}")
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    lines.append(f"| fit | {' | '.join(MODES)} |")
    lines.append("| --- | " + " | ".join(["---:"] * len(MODES)) + " |")
    lines.append("| log-log slope (last decade) | " + " | ".join(f"{fitted[m]['loglog_slope']:.2f}" for m in MODES) + " |")
    lines.append("| fixed cost, ms | " + " | ".join(f"{fitted[m]['fixed_s'] * 1e3:.1f}" for m in MODES) + " |")
    lines.append(f"| per {unit}, ns | " + " | ".join(f"{fitted[m]['per_unit_s'] * 1e9:.1f}" for m in MODES) + " |")
    return "\n".join(lines)


def plot(triangles, pixels, path):
    from scanshade.bench.plot import require_matplotlib, save_small

    plt = require_matplotlib()
    fig, axes = plt.subplots(1, 2, figsize=(8.8, 3.6), dpi=100)
    for ax, rows, key, title in ((axes[0], triangles, "triangles", f"{FIXED_SIZE[0]}x{FIXED_SIZE[1]}, sphere"),
                                 (axes[1], pixels, "pixels", f"sphere, {rows_triangles(pixels)} triangles")):
        for mode in MODES:
            mine = sorted((r for r in rows if r["mode"] == mode), key=lambda r: r[key])
            ax.plot([r[key] for r in mine], [r["total"] * 1e3 for r in mine], marker="o", markersize=3, label=mode)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(key)
        ax.set_ylabel("median time per frame (ms)")
        ax.set_title(title, fontsize=9)
        ax.grid(True, which="both", linewidth=0.3, alpha=0.5)
        ax.legend(fontsize=8)
    fig.tight_layout()
    save_small(fig, path)
    plt.close(fig)


def rows_triangles(rows):
    return f"{rows[0]['triangles']:,}" if rows else "?"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a few small points and one repeat")
    parser.add_argument("--repeat", type=int, default=5, help="timed renders per point (default 5)")
    parser.add_argument("--out", type=Path, default=HERE, help="folder for scaling.json and scaling.png")
    parser.add_argument("--no-plot", action="store_true", help="skip the picture (no matplotlib needed)")
    parser.add_argument("--tables", type=Path, metavar="JSON",
                        help="print the tables of an earlier scaling.json instead of measuring")
    args = parser.parse_args(argv)
    if args.tables is not None:
        print_tables(json.loads(args.tables.read_text()))
        return
    from scanshade.bench.command import builtin_bench_scene
    from scanshade.bench.run import machine, to_json
    from scanshade.scene.load import load_scene

    base = load_scene(builtin_bench_scene())
    tri_n, sizes, repeat = (TRIANGLE_N[:3], SIZES[:2], 1) if args.quick else (TRIANGLE_N, SIZES, args.repeat)
    triangles = sweep(base, [(n, FIXED_SIZE) for n in tri_n], repeat, "triangles")
    pixels = sweep(base, [(FIXED_N, size) for size in sizes], repeat, "pixels")
    result = {"machine": machine(), "repeat": repeat, "triangles": triangles, "pixels": pixels,
              "fit_triangles": fits(triangles, "triangles"), "fit_pixels": fits(pixels, "pixels")}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "scaling.json").write_text(to_json(result))
    if not args.no_plot:
        plot(triangles, pixels, args.out / "scaling.png")
    print_tables(result)


def print_tables(result):
    """The Markdown tables of a scaling result (the fits recomputed, so they follow fit())."""
    triangles, pixels = result["triangles"], result["pixels"]
    print(f"### time against triangles ({FIXED_SIZE[0]}x{FIXED_SIZE[1]})\n")
    print(markdown(triangles, "triangles", fits(triangles, "triangles"), "triangle"))
    print(f"\n### time against pixels ({rows_triangles(pixels)} triangles)\n")
    print(markdown(pixels, "pixels", fits(pixels, "pixels"), "pixel"))


if __name__ == "__main__":
    main()
