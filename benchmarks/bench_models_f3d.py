"""A folder of models to thumbnails: `scanshade batch models/ -o thumbs/` beside a per-file f3d loop.

    python benchmarks/bench_models_f3d.py [--count 25] [--size 256x256] [--rounds 5]

Needs f3d and Xvfb (Debian: apt install f3d xvfb). scanshade runs as a
user installs it: `pip install .` into a virtual environment of its own
(benchmarks/.venv-install, made on the first run, the package
reinstalled from this checkout on each), which has scanshade's
dependencies and nothing else. It also runs from the interpreter that
runs this script, whose test extras bring SciPy: trimesh imports SciPy
when it is there, about 0.6 s more for every worker process, and the
table shows that case too. The models are made
here, with trimesh's exporters, from the built-in primitives: OBJ, PLY
(some with vertex colors), STL and GLB (some of several parts with
their own materials), from about a thousand to about 130,000
triangles, the same files for both programs.

Both draw every file with a fitted camera at the same resolution. f3d
runs once per file (`f3d FILE --output PNG --resolution W,H`) against one
Xvfb kept running; scanshade runs one `scanshade batch` command over the
folder, its kernels warm (the cache filled by an untimed first run), the
start of its worker pool included, every image rendered again
(--force). The rounds alternate the two programs, so that a busy spell
of a shared machine falls on both; the table gives each round and the
medians, and the machine.
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

# (primitive, parameters, format, colored or multi-part)
_SHAPES = [
    ("sphere", {"slices": 32, "stacks": 16}, "obj", ""),
    ("teapot", {"grid": 10}, "ply", ""),
    ("torus", {"sides": 48, "rings": 96}, "stl", ""),
    ("cylinder", {"slices": 64, "stacks": 8}, "glb", "parts"),
    ("sphere", {"slices": 256, "stacks": 128}, "ply", "colors"),
    ("teapot", {"grid": 24}, "obj", ""),
    ("torus", {"sides": 128, "rings": 256}, "glb", ""),
    ("cone", {"slices": 128, "stacks": 16}, "stl", ""),
    ("sphere", {"slices": 512, "stacks": 128}, "obj", ""),
    ("teapot", {"grid": 40}, "glb", "parts"),
]


def _mesh(primitive, params):
    import trimesh
    from scanshade.geometry.primitives import make_primitive

    mesh = make_primitive(primitive, **params)
    return trimesh.Trimesh(mesh.positions, mesh.faces, process=False)


def make_models(folder: Path, count: int) -> list[Path]:
    """`count` mesh files in folder, cycling through _SHAPES; their paths."""
    import trimesh
    from trimesh.visual.material import PBRMaterial

    paths = []
    for k in range(count):
        primitive, params, fmt, extra = _SHAPES[k % len(_SHAPES)]
        mesh = _mesh(primitive, params)
        path = folder / f"model_{k:02d}_{primitive}.{fmt}"
        if extra == "colors":
            shade = (mesh.vertices - mesh.vertices.min(0)) / np.ptp(mesh.vertices, axis=0).clip(1e-9)
            mesh.visual = trimesh.visual.ColorVisuals(mesh, vertex_colors=(shade * 255).astype(np.uint8))
        if extra == "parts":
            scene = trimesh.Scene()
            for i, color in enumerate(([200, 60, 40, 255], [40, 120, 220, 255])):
                part = mesh.copy()
                part.visual = trimesh.visual.TextureVisuals(material=PBRMaterial(
                    baseColorFactor=color, metallicFactor=0.2 * i, roughnessFactor=0.5))
                scene.add_geometry(part, node_name=f"part{i}",
                                   transform=trimesh.transformations.translation_matrix([2.5 * i, 0, 0]))
            scene.export(path)
        else:
            mesh.export(path)
        paths.append(path)
    return paths


def _run(command, env=None) -> float:
    start = time.perf_counter()
    subprocess.run(command, check=True, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def _scanshade_round(python: str, models: Path, out: Path, size: str) -> float:
    return _run([python, "-m", "scanshade", "batch", str(models), "-o", str(out), "--size", size, "--force"])


def _installed_python() -> str:
    """The python of a virtual environment with scanshade installed as `pip install .` does it."""
    checkout = Path(__file__).resolve().parents[1]
    venv = checkout / "benchmarks" / ".venv-install"
    python = venv / "bin" / "python"
    if not python.exists():
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
        subprocess.run([str(python), "-m", "pip", "install", "--quiet", str(checkout)], check=True)
    subprocess.run([str(python), "-m", "pip", "install", "--quiet", "--no-deps", "--force-reinstall", str(checkout)],
                   check=True)
    return str(python)


def _f3d_round(files, out: Path, size: str, display: str) -> float:
    env = dict(os.environ, DISPLAY=display)
    resolution = size.replace("x", ",")
    start = time.perf_counter()
    for path in files:
        subprocess.run(["f3d", str(path), "--output", str(out / f"{path.stem}.png"), "--resolution", resolution],
                       check=True, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def _machine() -> str:
    model = next((line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                  if line.startswith("model name")), platform.processor() or "unknown CPU")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    f3d = subprocess.run(["f3d", "--version"], capture_output=True, text=True).stdout.split("\n")[0]
    return f"{model}, {os.cpu_count()} cores, load {load:.2f}; {f3d}; Python {platform.python_version()}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--count", type=int, default=25)
    parser.add_argument("--size", default="256x256")
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    for tool in ("f3d", "Xvfb"):
        if shutil.which(tool) is None:
            sys.exit(f"{tool} is not installed (Debian: apt install f3d xvfb)")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        models, thumbs, f3d_out = tmp / "models", tmp / "thumbs", tmp / "f3d"
        for folder in (models, thumbs, f3d_out):
            folder.mkdir()
        files = make_models(models, args.count)
        triangles = sum(_mesh(*_SHAPES[k % len(_SHAPES)][:2]).faces.shape[0] * (2 if _SHAPES[k % len(_SHAPES)][3] == "parts" else 1)
                        for k in range(args.count))
        programs = {"scanshade": _installed_python(), "scanshade+scipy": sys.executable}
        display = ":97"
        xvfb = subprocess.Popen(["Xvfb", display, "-screen", "0", "1280x1024x24"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            time.sleep(1.0)
            for python in programs.values():   # kernels compiled, or loaded, into each one's cache
                _scanshade_round(python, models, thumbs, args.size)
                _scanshade_round(python, models, thumbs, args.size)
            _f3d_round(files[:1], f3d_out, args.size, display)
            rows = []
            names = [*programs, "f3d"]
            for k in range(args.rounds):
                times = {}
                for name in names[k % 3:] + names[:k % 3]:   # each program first in turn
                    times[name] = (_f3d_round(files, f3d_out, args.size, display) if name == "f3d"
                                   else _scanshade_round(programs[name], models, thumbs, args.size))
                rows.append(times)
                print(f"round {k + 1}: " + ", ".join(f"{n} {times[n]:.2f} s" for n in names)
                      + f"; ratio {times['scanshade'] / times['f3d']:.3f}", flush=True)
        finally:
            xvfb.terminate()
            xvfb.wait()
    print(f"\n{args.count} models, {triangles:,} triangles, {args.size}; {_machine()}")
    print(f"| program | median of {args.rounds} rounds | per file | ratio to f3d, median (range) |")
    print("|---|---|---|---|")
    labels = {"scanshade": "scanshade batch, as installed (pool start included)",
              "scanshade+scipy": "scanshade batch, SciPy installed beside it",
              "f3d": "f3d, one process per file, one Xvfb"}
    for name in names:
        median = statistics.median(r[name] for r in rows)
        ratios = [r[name] / r["f3d"] for r in rows]
        print(f"| {labels[name]} | {median:.2f} s | {1e3 * median / args.count:.0f} ms | "
              f"{statistics.median(ratios):.3f} ({min(ratios):.3f}-{max(ratios):.3f}) |")
    print("the goal: scanshade at most 0.25 of f3d's time")

if __name__ == "__main__":
    main()
