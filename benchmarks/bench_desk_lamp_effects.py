"""What shadows, textures and transparency cost: the desk lamp at 640x480, each effect on or off.

    python benchmarks/bench_desk_lamp_effects.py [--frames 7] [--modes phong,gouraud]

The full scene (scenes/desk_lamp.toml) has all three: two shadow-casting
lights (a spotlight's perspective map and a directional light's
orthographic map, 1024^2 each), the textured top and the glass. "none" is
the same scene with every effect switched off, which takes the plain
path; each "only" row switches one effect back on. The last rows vary the
shadow maps' size and softness. Times are medians of --frames frames
after a warm-up (compilation excluded), timed in interleaved rounds so
that other work on the machine slows every row alike. It prints a
Markdown table (docs/effects.md carries one).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time
from pathlib import Path

import numpy as np

import scanshade

ROOT = Path(__file__).resolve().parents[1]


def _switch(scene, *, shadows=True, texture=True, transparency=True, **light):
    objects = []
    for obj in scene.objects:
        if not texture:
            obj = dataclasses.replace(obj, texture="")
        if not transparency and obj.material.alpha < 1.0:
            obj = dataclasses.replace(obj, material=dataclasses.replace(obj.material, alpha=1.0))
        objects.append(obj)
    lights = tuple(dataclasses.replace(l, **light) if l.cast_shadows else l for l in scene.lights)
    render = dataclasses.replace(scene.render, shadows=shadows)
    return dataclasses.replace(scene, objects=tuple(objects), lights=lights, render=render)


def variants(scene):
    yield "none (the plain path)", _switch(scene, shadows=False, texture=False, transparency=False)
    yield "only shadows", _switch(scene, texture=False, transparency=False)
    yield "only the texture", _switch(scene, shadows=False, transparency=False)
    yield "only transparency", _switch(scene, shadows=False, texture=False)
    yield "all three (the scene)", scene
    yield "all, maps 512^2", _switch(scene, shadow_map_size=512)
    yield "all, maps 2048^2", _switch(scene, shadow_map_size=2048)
    yield "all, hard shadows (softness 0)", _switch(scene, shadow_softness=0.0)
    yield "all, softness 3", _switch(scene, shadow_softness=3.0)


def interleaved_medians(scenes, mode, size, frames):
    for scene in scenes:   # warm-up: compile or load every kernel
        scanshade.render(scene, shading=mode, size=size)
    times = [[] for _ in scenes]
    for _ in range(frames):
        for i, scene in enumerate(scenes):
            t = time.perf_counter()
            scanshade.render(scene, shading=mode, size=size)
            times[i].append(time.perf_counter() - t)
    return [float(np.median(t)) for t in times]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=7)
    parser.add_argument("--modes", default="phong,gouraud")
    parser.add_argument("--size", default="640x480")
    args = parser.parse_args()
    size = tuple(int(v) for v in args.size.split("x"))
    modes = args.modes.split(",")
    scene = scanshade.load_scene(ROOT / "scenes" / "desk_lamp.toml")
    names, scenes = zip(*variants(scene))
    results = {mode: interleaved_medians(scenes, mode, size, args.frames) for mode in modes}
    print(f"desk lamp, {size[0]}x{size[1]}, median of {args.frames} frames, {os.cpu_count()} cores\n")
    print("| effects | " + " | ".join(f"{m} ms" for m in modes) + " |")
    print("|---" * (len(modes) + 1) + "|")
    for i, name in enumerate(names):
        print(f"| {name} | " + " | ".join(f"{results[m][i] * 1e3:.0f}" for m in modes) + " |")


if __name__ == "__main__":
    main()
