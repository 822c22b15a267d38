"""What each lighting effect costs: the teapot at 1920x1080 in phong mode, one effect at a time.

    python benchmarks/bench_effects.py [--frames 20]

The base is the teapot under one directional light with diffuse only
(the plan's "diffuse only" variant). Each row switches one effect on and
nothing else, so the kernel variant differs from the base's by that one
term; the last rows add lights. Times are medians of --frames frames
after a warm-up (compilation excluded), measured side by side in one run,
in interleaved rounds.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np

import scanshade
from scanshade.scene.model import Light, Material
from scanshade.shading.plan import make_plan

ROOT = Path(__file__).resolve().parents[1]


def base_scene():
    scene = scanshade.load_scene(ROOT / "scenes" / "teapot.toml")
    plain = Material(ambient=(0.0, 0.0, 0.0), diffuse=(0.75, 0.6, 0.23), specular=(0.0, 0.0, 0.0), shininess=51.2)
    obj = dataclasses.replace(scene.objects[0], material=plain)
    light = Light(position=(1.0, 1.0, 2.0, 0.0), space="eye", specular=(1.0, 1.0, 1.0))
    render = dataclasses.replace(scene.render, shading="phong", width=1920, height=1080)
    lm = dataclasses.replace(scene.light_model, ambient=(0.0, 0.0, 0.0))
    return dataclasses.replace(scene, objects=(obj,), lights=(light,), render=render, light_model=lm)


def variants():
    base = base_scene()
    light = base.lights[0]
    local = dataclasses.replace(light, position=(1.0, 1.0, 2.0, 1.0))
    obj = base.objects[0]
    shiny = dataclasses.replace(obj, material=dataclasses.replace(obj.material, specular=(0.6, 0.55, 0.37)))
    extra = [Light(position=(-1.0, 0.5, 1.0, 0.0), space="eye", diffuse=(0.3, 0.3, 0.5), specular=(0.0, 0.0, 0.0))
             for _ in range(7)]
    yield "base: 1 directional light, diffuse only", base
    yield "local light (w = 1)", dataclasses.replace(base, lights=(local,))
    yield "attenuation", dataclasses.replace(base, lights=(dataclasses.replace(local, attenuation=(1.0, 0.2, 0.05)),))
    yield "spotlight", dataclasses.replace(base, lights=(dataclasses.replace(local, spot_cutoff=30.0, spot_direction=(-1.0, -1.0, -2.0), spot_exponent=4.0),))
    yield "specular", dataclasses.replace(base, objects=(shiny,))
    yield "specular + local viewer", dataclasses.replace(base, objects=(shiny,), light_model=dataclasses.replace(base.light_model, local_viewer=True))
    yield "two-sided", dataclasses.replace(base, light_model=dataclasses.replace(base.light_model, two_side=True))
    yield "emission", dataclasses.replace(base, objects=(dataclasses.replace(obj, material=dataclasses.replace(obj.material, emission=(0.1, 0.0, 0.0))),))
    for n in (2, 4, 8):
        yield f"{n} directional lights", dataclasses.replace(base, lights=(light, *extra[: n - 1]))


def interleaved_medians(scenes, frames):
    """Median frame time of each scene, timed in rounds (one frame of each per round) so that a
    burst of load from elsewhere on a shared machine spreads over all rows instead of a few."""
    for scene in scenes:
        scanshade.render(scene)          # compile or load the variant, outside the timing
    times = [[] for _ in scenes]
    for _ in range(frames):
        for i, scene in enumerate(scenes):
            t = time.perf_counter()
            scanshade.render(scene)
            times[i].append(time.perf_counter() - t)
    return [float(np.median(t) * 1e3) for t in times]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=20)
    args = parser.parse_args()
    named = list(variants())
    medians = interleaved_medians([scene for _, scene in named], args.frames)
    rows = [(name, scene, ms) for (name, scene), ms in zip(named, medians)]
    base = rows[0][2]
    print("| effect switched on | variant | median frame | vs base |")
    print("|---|---|---|---|")
    for name, scene, ms in rows:
        print(f"| {name} | {make_plan(scene).variant} | {ms:.1f} ms | {ms / base:.2f}x |")


if __name__ == "__main__":
    main()
