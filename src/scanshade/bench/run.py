"""The benchmark itself: every mode at every tessellation, timed and measured.

First each shading variant renders once at the coarsest tessellation,
before anything else has run its kernels: that render pays for compiling
them (or loading them from Numba's cache), and its excess over the same
render's median is reported on its own, never mixed into the timings.
Then every variant at every tessellation is rendered once to warm up
(its error comes from that image: rendering is deterministic, so every
run draws the same pixels) and once more on a contrasting background to
learn the render's coverage.

The timed renders run in `repeat` rounds, each round rendering every
variant at every tessellation once, in a shuffled order: other work on
the machine comes in bursts, and a burst then slows every configuration
alike instead of a few that happened to run through it. The median, min
and max of each stage over the rounds are kept.

Only the scene's first object is drawn, since it is the one the reference
knows exactly.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import platform
import random
import statistics
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from scanshade.bench.metrics import SPECULAR_THRESHOLD, compare, region_errors
from scanshade.bench.reference import AREA_SUBPIXELS, edge_reference, measured_kind, reference_image
from scanshade.lanes import thread_count
from scanshade.pipeline import RenderStats, render

MODES = ("flat", "gouraud", "phong")
DEFAULT_TESSELLATIONS = (8, 16, 32, 64, 128, 256)
DEFAULT_REPEAT = 5
STAGES = ("geometry", "raster", "shade")
# The error an 8-bit image cannot show: one step of its 256 levels.
TARGET_RMSE = 1.0 / 255.0


@dataclass(frozen=True)
class Variant:
    """One way of shading: a mode, for flat where the face is lit, and the samples a pixel."""

    name: str
    shading: str
    flat_at: str | None = None
    samples: int = 1


def variants(modes, samples=(1,)) -> list[Variant]:
    """The variants measured for the given modes and sample counts; flat is measured both ways.
    A variant of more than one sample is named after them: gouraud-4x."""
    out = []
    for n in samples:
        suffix = f"-{n}x" if n > 1 else ""
        for mode in modes:
            if mode == "flat":
                out += [Variant("flat-provoking" + suffix, "flat", "provoking_vertex", n),
                        Variant("flat-centroid" + suffix, "flat", "centroid", n)]
            else:
                out.append(Variant(mode + suffix, mode, None, n))
    return out


def tessellation_params(kind: str, n: int) -> dict[str, int]:
    """Tessellation n as the primitive's parameters: n around, n / 2 across.

    Sphere: slices n, stacks n / 2; torus: rings n, sides n / 2; teapot:
    grid n; plane: divisions n. The halves are raised to the primitive's
    minimum (2 stacks, 3 sides).
    """
    return {
        "sphere": lambda: {"slices": n, "stacks": max(n // 2, 2)},
        "torus": lambda: {"rings": n, "sides": max(n // 2, 3)},
        "teapot": lambda: {"grid": n},
        "plane": lambda: {"divisions": n},
    }[kind]()


def measured_scene(scene, size=None, stepping=None):
    """The scene with its first object only, at the given (width, height), in the given stepping way."""
    r = scene.render if size is None else dataclasses.replace(scene.render, width=size[0], height=size[1])
    r = r if stepping is None else dataclasses.replace(r, stepping=stepping)
    return dataclasses.replace(scene, objects=scene.objects[:1], render=r)


def tessellated(scene, n: int):
    """The first object's primitive at tessellation n."""
    obj = scene.objects[0]
    params = dict(obj.mesh.params) | tessellation_params(obj.mesh.primitive, n)
    mesh = dataclasses.replace(obj.mesh, params=tuple(sorted(params.items())))
    return dataclasses.replace(scene, objects=(dataclasses.replace(obj, mesh=mesh),) + scene.objects[1:])


def shaded(scene, variant: Variant):
    changes = {"shading": variant.shading, "samples": variant.samples}
    if variant.flat_at is not None:
        changes["flat_at"] = variant.flat_at
    return dataclasses.replace(scene, render=dataclasses.replace(scene.render, **changes))


def render_coverage(scene, image: np.ndarray) -> np.ndarray:
    """Pixels the render drew: the ones that keep their color on a background of the opposite color."""
    other = tuple(0.0 if c > 0.5 else 1.0 for c in scene.render.background)
    again = render(dataclasses.replace(scene, render=dataclasses.replace(scene.render, background=other)))
    return np.all(image == again, axis=-1)


def _timed(scene):
    stats = RenderStats()
    t0 = time.perf_counter()
    image = render(scene, stats=stats)
    return image, stats, time.perf_counter() - t0


def _spread(samples) -> dict[str, float]:
    return {"median": statistics.median(samples), "min": min(samples), "max": max(samples)}


def measure_error(scene, reference, edges=None) -> dict:
    """One variant at one tessellation, rendered once: warm-up time, counts and errors; with edges
    (bench/reference.py: edge_reference) also the error on the outline's pixels against their
    exact, area-covered colors ("edge")."""
    image, stats, warmup = _timed(scene)
    error = compare(image, reference, render_coverage(scene, image))
    if edges is not None:
        error["edge"] = region_errors(image, edges.color, edges.mask)
    return {"triangles": stats.triangles, "clipped_triangles": stats.clipped_triangles,
            "fragments": stats.fragments, "warmup_seconds": warmup, "samples": scene.render.samples,
            "error": error}


def timing_rounds(scenes: dict, repeat: int, step, seed: int = 0) -> dict:
    """{key: {stage: {median, min, max}}} from `repeat` shuffled rounds over every scene."""
    samples = {key: [] for key in scenes}
    order = list(scenes)
    shuffle = random.Random(seed).shuffle
    for round_index in range(repeat):
        step(f"timing round {round_index + 1}/{repeat}")
        shuffle(order)
        for key in order:
            samples[key].append(_timed(scenes[key])[1:])
    out = {}
    for key, runs in samples.items():
        out[key] = {"total": _spread([total for _, total in runs])}
        for stage in STAGES:
            out[key][stage] = _spread([s.seconds.get(stage, 0.0) for s, _ in runs])
    return out


def bench_steps(modes, tessellations, repeat: int, samples=(1,)) -> int:
    """How many steps run_bench reports: first calls, the reference, each configuration, each round."""
    return 2 + len(variants(modes, samples)) * len(tessellations) + repeat


def run_bench(scene, *, modes=MODES, tessellations=DEFAULT_TESSELLATIONS, size=None, stepping=None,
              repeat: int = DEFAULT_REPEAT, samples=(1,), on_step=None) -> dict:
    """Benchmark the scene's first object; returns a JSON-ready dict.

    stepping: the rasterizer's way ([render] stepping), None the scene's.
    samples: the sample counts each mode is measured with; the outline's
    pixels are then also measured against their exact area-covered colors
    (the sphere, torus and plane: error["edge"]).
    on_step(label) is called before each of bench_steps(...) steps, for a
    progress bar.
    """
    step = on_step or (lambda label: None)
    scene = measured_scene(scene, size, stepping)
    kind = measured_kind(scene)
    coarsest = min(tessellations)
    step("first calls")
    # Before anything else runs its kernels: each variant's first render, compile (or cache load) included.
    first = {v.name: _timed(shaded(tessellated(scene, coarsest), v))[2] for v in variants(modes, samples)}
    step("reference")
    reference = reference_image(scene)
    edges = edge_reference(scene, reference)
    scenes, rows = {}, {}
    for variant in variants(modes, samples):
        for n in sorted(tessellations):
            step(f"{variant.name} N={n}")
            key = (variant.name, n)
            scenes[key] = shaded(tessellated(scene, n), variant)
            rows[key] = {"mode": variant.name, "tessellation": n, **measure_error(scenes[key], reference, edges)}
    for key, seconds in timing_rounds(scenes, repeat, step).items():
        rows[key]["seconds"] = seconds
    compile_s = {name: max(first[name] - rows[(name, coarsest)]["seconds"]["total"]["median"], 0.0)
                 for name in first}
    results = list(rows.values())
    return {
        "scene": Path(scene.source).name,
        "primitive": kind,
        "size": [scene.render.width, scene.render.height],
        "stepping": scene.render.stepping,
        "repeat": repeat,
        "modes": list(modes),
        "tessellations": sorted(tessellations),
        "machine": machine(),
        "samples": list(samples),
        "reference": {"seconds": reference.seconds, "covered_pixels": int(reference.covered.sum()),
                      "highlight_pixels": int((reference.covered & (reference.specular > SPECULAR_THRESHOLD)).sum()),
                      "edge_pixels": int(edges.mask.sum()) if edges is not None else None,
                      "edge_seconds": edges.seconds if edges is not None else None},
        "compile_seconds": compile_s,
        "results": results,
        "target": reaching(results, TARGET_RMSE),
    }


def reaching(results, target: float) -> dict:
    """Per variant, the coarsest tessellation whose interior RMSE is <= target, and its cost."""
    out = {}
    for row in sorted(results, key=lambda r: r["tessellation"]):
        if row["mode"] in out:
            continue
        if row["error"]["interior"]["rmse"] <= target:
            out[row["mode"]] = {"tessellation": row["tessellation"], "triangles": row["triangles"],
                                "median_seconds": row["seconds"]["total"]["median"]}
    for row in results:
        out.setdefault(row["mode"], None)
    return out


def machine() -> dict:
    """What the timings were taken on."""
    import numba

    info = {"cpu": _cpu_model(), "cores": os.cpu_count(), "numba_threads": thread_count(),
            "system": f"{platform.system()} {platform.machine()}", "python": platform.python_version(),
            "numpy": np.__version__, "numba": numba.__version__}
    try:
        info["memory_gb"] = round(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30, 1)
        info["load_average"] = round(os.getloadavg()[0], 2)   # other work on the machine skews timings
    except (ValueError, OSError, AttributeError):
        pass
    return info


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as info:
            for line in info:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _json_ready(value):
    """JSON has no inf or NaN: they become null (a perfect match, an empty region)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_ready(v) for v in value]
    return value


def to_json(bench: dict) -> str:
    """A run_bench result as standard JSON text."""
    return json.dumps(_json_ready(bench), indent=1) + "\n"


# --- tables -----------------------------------------------------------------------

_COLUMNS = ("mode", "N", "triangles", "total ms", "min-max ms", "geometry", "raster", "shade",
            "RMSE", "max", "PSNR dB", "highlight RMSE", "silhouette RMSE (point-sampled)", "silhouette px",
            "edge RMSE (area)")


def _cells(row) -> list[str]:
    t, e = row["seconds"], row["error"]
    ms = lambda s: f"{s * 1e3:.1f}"
    return [row["mode"], str(row["tessellation"]), f"{row['triangles']:,}", ms(t["total"]["median"]),
            f"{ms(t['total']['min'])}-{ms(t['total']['max'])}",
            *(ms(t[stage]["median"]) for stage in STAGES),
            _g(e["interior"]["rmse"]), _g(e["interior"]["max"]), f"{e['interior']['psnr']:.1f}",
            _g(e["highlight"]["rmse"]), _g(e["silhouette"]["rmse"]), str(e["silhouette"]["pixels"]),
            _g(e["edge"]["rmse"]) if "edge" in e else "-"]


def _g(x: float) -> str:
    return "-" if math.isnan(x) else f"{x:.4f}" if x >= 1e-3 else f"{x:.1e}"


def _header(bench: dict) -> list[str]:
    ref = bench["reference"]
    lines = [f"{bench['scene']}: {bench['primitive']} at {bench['size'][0]}x{bench['size'][1]}, "
             f"{bench['stepping']} stepping, median of {bench['repeat']} renders (shuffled rounds) after a warm-up",
             f"reference: {ref['covered_pixels']:,} pixels on the object "
             f"({ref['highlight_pixels']:,} in the highlight), {ref['seconds']:.2f} s"
             + (f"; {ref['edge_pixels']:,} outline pixels area-exact ({AREA_SUBPIXELS} x {AREA_SUBPIXELS} rays each), "
                f"{ref['edge_seconds']:.2f} s" if ref.get("edge_pixels") is not None else ""),
             "first-call overhead (JIT compile or kernel cache load): "
             + ", ".join(f"{m} {s:.2f} s" for m, s in bench["compile_seconds"].items())]
    return lines


def _target_lines(bench: dict) -> list[str]:
    lines = []
    for mode, hit in bench["target"].items():
        if hit is None:
            lines.append(f"{mode}: interior RMSE above 1/255 at every tessellation measured")
        else:
            lines.append(f"{mode}: RMSE <= 1/255 from N = {hit['tessellation']} ({hit['triangles']:,} triangles), "
                         f"{hit['median_seconds'] * 1e3:.1f} ms")
    return lines


def text_table(bench: dict) -> str:
    """The results for a terminal: header lines, an aligned table, where each mode reaches 1/255."""
    rows = [list(_COLUMNS)] + [_cells(r) for r in bench["results"]]
    widths = [max(len(row[i]) for row in rows) for i in range(len(_COLUMNS))]
    table = ["  ".join(cell.ljust(w) if i == 0 else cell.rjust(w) for i, (cell, w) in enumerate(zip(row, widths)))
             for row in rows]
    note = ("times: median per stage, total wall time; errors: interior pixels unless named (linear 0..1); "
            "silhouette: against the reference's one ray a pixel center; edge: the outline's pixels against "
            "their exact, area-covered colors")
    return "\n".join(_header(bench) + [""] + table + ["", note] + _target_lines(bench))


def markdown_table(bench: dict) -> str:
    """The same results as a Markdown table."""
    rows = [list(_COLUMNS), ["---"] + ["---:"] * (len(_COLUMNS) - 1)] + [_cells(r) for r in bench["results"]]
    return "\n".join("| " + " | ".join(row) + " |" for row in rows)
