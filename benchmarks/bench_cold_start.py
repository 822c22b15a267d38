"""What a user waits for around the frame: the first picture ever, each new scene, a warm command.

    python benchmarks/bench_cold_start.py [--runs 3] [--warm 5] [--threading-layer tbb] [--json FILE]

Whole `python -m scanshade render` processes, timed from outside, as a
user runs them. Each run starts from an empty kernel cache (a fresh
NUMBA_CACHE_DIR) and renders, in this order, each the first time:
1. the teapot scene (gouraud, 640x480): the first picture ever;
2. the same teapot in phong;
3. the four other example scenes (desk lamp, two lights, specular grid,
   diffuse spheres), each in its own shading;
and then the teapot again, --warm times, with everything cached. The
table is the median over the runs (the warm figure the median of all its
renders); each command's own `--stats` line gives the seconds it spent
compiling. No resident helper process: every command is a new process.
The goals (the cold-start issue): first picture <= 8 s, phong <= 2 s
more, the four others <= 8 s together, a warm teapot <= 0.5 s.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "scenes"
OTHERS = ("desk_lamp", "two_lights", "specular_grid", "diffuse_spheres")


def _render(scene: str, out: Path, env: dict, *extra: str) -> tuple[float, float]:
    """(wall seconds, seconds compiling as --stats reports them) of one whole command."""
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "scanshade", "render", str(SCENES / f"{scene}.toml"), "-o", str(out),
                           "--stats", *extra], env=env, capture_output=True, text=True, check=True)
    wall = time.perf_counter() - start
    line = next(line for line in done.stdout.splitlines() if line.split()[:1] == ["kernels"])
    compiled = float(line.split("compiled: ")[1].split(" s")[0]) if "compiled: " in line else 0.0
    return wall, compiled


def _run(warm: int, layer: str) -> dict:
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as out:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache, NUMBA_THREADING_LAYER=layer)
        out = Path(out)
        result = {"first picture": _render("teapot", out / "a.png", env),
                  "teapot in phong": _render("teapot", out / "b.png", env, "--shading", "phong")}
        others = [_render(name, out / f"{name}.png", env) for name in OTHERS]
        result["four other scenes"] = (sum(w for w, _ in others), sum(c for _, c in others))
        result["warm teapot"] = [_render("teapot", out / "c.png", env)[0] for _ in range(warm)]
    return result


def _machine(layer: str) -> str:
    try:
        model = next((line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                      if line.startswith("model name")), platform.processor())
    except OSError:
        model = platform.processor() or platform.machine()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    import numba

    return (f"{model}, {os.cpu_count()} cores, load {load:.2f}; Python {platform.python_version()}, "
            f"Numba {numba.__version__}, threading layer {layer}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--warm", type=int, default=5)
    parser.add_argument("--json", type=Path)
    parser.add_argument("--threading-layer", default="tbb", choices=("tbb", "omp", "workqueue"),
                        help="the Numba threading layer pinned for every command (default tbb)")
    args = parser.parse_args()
    print(_machine(args.threading_layer))
    runs = []
    for k in range(args.runs):
        runs.append(_run(args.warm, args.threading_layer))
        print(f"run {k + 1}: " + ", ".join(f"{name} {value[0]:.2f} s" for name, value in runs[-1].items()
                                            if name != "warm teapot"), flush=True)
    print(f"\n| what (median of {args.runs} runs, empty cache) | wall | of it compiling |")
    print("|---|---|---|")
    table = {}
    for name in ("first picture", "teapot in phong", "four other scenes"):
        wall = statistics.median(r[name][0] for r in runs)
        compiled = statistics.median(r[name][1] for r in runs)
        table[name] = {"wall_s": wall, "compiling_s": compiled}
        print(f"| {name} | {wall:.2f} s | {compiled:.2f} s |")
    warm = statistics.median(t for r in runs for t in r["warm teapot"])
    table["warm teapot"] = {"wall_s": warm, "compiling_s": 0.0}
    print(f"| warm teapot (median of {args.runs * args.warm}) | {warm:.2f} s | 0 |")
    if args.json:
        args.json.write_text(json.dumps({"machine": _machine(args.threading_layer), "median": table, "runs": runs}, indent=1))


if __name__ == "__main__":
    main()
