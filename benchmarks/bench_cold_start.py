"""What a user waits for around the frame: the first picture ever, each new scene, a warm command.

    python benchmarks/bench_cold_start.py [--runs 3] [--warm 5] [--base REV] [--threading-layer tbb] [--json FILE]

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
Python caches the modules' bytecode as it does by default
(PYTHONDONTWRITEBYTECODE is cleared for the commands).
With --base REV, REV is checked out into a temporary git worktree and
each run measures both sides, one after the other in an order that
alternates from run to run (a shared host's speed drifts by tens of
percent over minutes); the table gives both medians and the median of
the runs' own ratios, new / old.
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
    line = next((line for line in done.stdout.splitlines() if line.split()[:1] == ["kernels"]), "")
    compiled = float(line.split("compiled: ")[1].split(" s")[0]) if "compiled: " in line else 0.0
    return wall, compiled


def _run(warm: int, layer: str, src: Path | None = None) -> dict:
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as out:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache, NUMBA_THREADING_LAYER=layer)
        # Python's own default, as a user's shell has it: the modules' bytecode is cached beside them,
        # so a warm command reads it (compiling this package's sources again costs 50 ms a command).
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        if src is not None:
            env["PYTHONPATH"] = str(src)
        out = Path(out)
        result = {"first picture": _render("teapot", out / "a.png", env),
                  "teapot in phong": _render("teapot", out / "b.png", env, "--shading", "phong")}
        others = [_render(name, out / f"{name}.png", env) for name in OTHERS]
        result["four other scenes"] = (sum(w for w, _ in others), sum(c for _, c in others))
        result["warm teapot"] = [_render("teapot", out / "c.png", env)[0] for _ in range(warm)]
    return result


NAMES = ("first picture", "teapot in phong", "four other scenes", "warm teapot")


def _wall(run: dict, name: str) -> float:
    return statistics.median(run[name]) if name == "warm teapot" else run[name][0]


def _table(runs: list[dict]) -> dict:
    table = {}
    for name in NAMES:
        compiled = 0.0 if name == "warm teapot" else statistics.median(r[name][1] for r in runs)
        table[name] = {"wall_s": statistics.median(_wall(r, name) for r in runs), "compiling_s": compiled}
    return table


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
    parser.add_argument("--base", metavar="REV", help="measure REV beside this checkout, run by run")
    parser.add_argument("--json", type=Path)
    parser.add_argument("--threading-layer", default="tbb", choices=("tbb", "omp", "workqueue"),
                        help="the Numba threading layer pinned for every command (default tbb)")
    args = parser.parse_args()
    print(_machine(args.threading_layer))
    with tempfile.TemporaryDirectory() as tmp:
        base = None
        if args.base:
            base = Path(tmp) / "base"
            subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(base), args.base], check=True,
                           capture_output=True)
        try:
            sides = {"new": [], "old": []}
            for k in range(args.runs):
                order = ("new", "old") if k % 2 == 0 else ("old", "new")
                for side in order if base else ("new",):
                    sides[side].append(_run(args.warm, args.threading_layer, base / "src" if side == "old" else None))
                    print(f"run {k + 1} {side}: " + ", ".join(f"{name} {_wall(sides[side][-1], name):.2f} s"
                                                            for name in NAMES), flush=True)
        finally:
            if base is not None:
                subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(base)], check=False)
    new = _table(sides["new"])
    result = {"machine": _machine(args.threading_layer), "runs": args.runs, "new": new, "runs_new": sides["new"]}
    if base is None:
        print(f"\n| what (median of {args.runs} runs, empty cache) | wall | of it compiling |")
        print("|---|---|---|")
        for name in NAMES:
            print(f"| {name} | {new[name]['wall_s']:.2f} s | {new[name]['compiling_s']:.2f} s |")
    else:
        old = _table(sides["old"])
        ratios = {name: statistics.median(_wall(n, name) / _wall(o, name) for n, o in zip(sides["new"], sides["old"]))
                  for name in NAMES}
        result.update(base=args.base, old=old, runs_old=sides["old"], ratios=ratios)
        print(f"\n| what (median of {args.runs} runs, empty cache) | {args.base} | of it compiling | this checkout "
              "| of it compiling | new / old |")
        print("|---|---|---|---|---|---|")
        for name in NAMES:
            print(f"| {name} | {old[name]['wall_s']:.2f} s | {old[name]['compiling_s']:.2f} s "
                  f"| {new[name]['wall_s']:.2f} s | {new[name]['compiling_s']:.2f} s | {ratios[name]:.2f} |")
    if args.json:
        args.json.write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
