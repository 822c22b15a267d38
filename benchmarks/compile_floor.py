"""The least time a cold command can take: its kernels' compile work, spread over every core.

    python benchmarks/compile_floor.py [--warm 5] [--json FILE]

The cold-start benchmark (bench_cold_start.py) times what a user waits
for. This one asks what the fastest possible cold command would be, with
the kernels scanshade has, however its compilations were scheduled. It
renders the cold-start sequence in one empty kernel cache (the teapot in
gouraud, then in phong, then the four other example scenes), each command
a process of its own with every kernel compiled in that process
(SCANSHADE_COMPILE_AHEAD=0), and records every compilation Numba makes,
by function, with the time of the compilations nested inside it taken
out: a function's own compile time, the part that no other process can
do for it. Then, for each goal:

    work      the sum of the commands' own compile times (CPU seconds)
    longest   the longest single compilation's own time
    compile floor = max(longest, work / cores)
    floor     = the same commands run warm, less their cache loads, + compile floor

A lower bound: it assumes every compilation could run on any core at any
moment, that a caller never waits for a callee, and that starting a
second process is free. No schedule of these kernels does better on this
machine; fewer or smaller kernels can. The warm teapot's floor is the
interpreter and its imports alone (numpy and numba, the least of --warm
starts) and the kernels' loads from the cache as --stats reports them.
The goals are those of bench_cold_start.py.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench_cold_start import OTHERS, SCENES, _machine, _render

GOALS = {"first picture": 8.0, "teapot in phong": 2.0, "four other scenes": 8.0}
WARM_GOAL = 0.5


def _worker(argv: list[str]) -> None:
    """One render command in this process, every compilation's own time written as JSON on stdout."""
    from numba.core import event

    stack, own = [], []

    class Clock(event.Listener):
        def on_start(self, ev):
            stack.append([ev.data["dispatcher"].py_func.__qualname__, time.perf_counter(), 0.0])

        def on_end(self, ev):
            name, start, nested = stack.pop()
            took = time.perf_counter() - start
            if stack:
                stack[-1][2] += took
            own.append((name, took - nested))   # each compilation apart: two could run on two cores

    event.register("numba:compile", Clock())
    from scanshade.cli import main

    start = time.perf_counter()
    main(["render", *argv], standalone_mode=False)
    print(json.dumps({"wall_s": time.perf_counter() - start, "own_s": own}))


def _command(scene: str, out: Path, env: dict, *extra: str) -> dict:
    args = [str(SCENES / f"{scene}.toml"), "-o", str(out), "--stats", *extra]
    done = subprocess.run([sys.executable, __file__, "--worker", *args], env=env, capture_output=True, text=True,
                          check=True)
    lines = done.stdout.splitlines()
    result = json.loads(lines[-1])
    loads = [line for line in lines if line.split()[:1] == ["kernels"] and "loaded from the cache: " in line]
    result["loaded_s"] = float(loads[0].split("loaded from the cache: ")[1].split(" s")[0]) if loads else 0.0
    return result


def _least_start(env: dict, runs: int) -> float:
    """The least wall time of an interpreter that imports numpy and numba and does nothing else."""
    walls = []
    for _ in range(runs):
        start = time.perf_counter()
        subprocess.run([sys.executable, "-c", "import numpy, numba"], env=env, check=True)
        walls.append(time.perf_counter() - start)
    return min(walls)


def _floor(commands: list[tuple], cold: list[dict], warm: list[float], cores: int) -> dict:
    each = [(name, seconds) for result in cold for name, seconds in result["own_s"]]
    by_name: dict[str, float] = {}
    for name, seconds in each:
        by_name[name] = by_name.get(name, 0.0) + seconds
    work = sum(seconds for _, seconds in each)
    longest = max(each, key=lambda item: item[1]) if each else ("", 0.0)
    around = sum(w - c["loaded_s"] for w, c in zip(warm, cold))
    compile_floor = max(longest[1], work / cores)
    return {"commands": [" ".join(c) for c in commands], "work_s": work, "compilations": len(each),
            "longest": list(longest), "compile_floor_s": compile_floor, "warm_less_loads_s": around,
            "floor_s": around + compile_floor, "cold_wall_s": sum(c["wall_s"] for c in cold),
            "top": sorted(by_name.items(), key=lambda item: -item[1])[:8]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--warm", type=int, default=5)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    cores = os.cpu_count() or 1
    groups = {"first picture": [("teapot",)], "teapot in phong": [("teapot", "--shading", "phong")],
              "four other scenes": [(name,) for name in OTHERS]}
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as out:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache, SCANSHADE_COMPILE_AHEAD="0", NUMBA_THREADING_LAYER="tbb")
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        out = Path(out)
        cold = {goal: [_command(c[0], out / "a.png", env, *c[1:]) for c in cmds] for goal, cmds in groups.items()}
        warm = {goal: [min(_render(c[0], out / "b.png", env, *c[1:])[0] for _ in range(3)) for c in cmds]
                for goal, cmds in groups.items()}
        floors = {goal: _floor(groups[goal], cold[goal], warm[goal], cores) for goal in groups}
        start = _least_start(env, args.warm)
        teapot_loads = _command("teapot", out / "c.png", env)["loaded_s"]
        teapot_warm = min(_render("teapot", out / "d.png", env)[0] for _ in range(args.warm))
    floors["warm teapot"] = {"floor_s": start + teapot_loads, "imports_s": start, "loads_s": teapot_loads,
                             "warm_wall_s": teapot_warm}
    machine = _machine("tbb")
    print(machine + "\n")
    print("| goal | compile work | longest compilation (own time) | compile floor | the rest, warm | floor | "
          "cold, measured | goal |")
    print("|---|---|---|---|---|---|---|---|")
    for goal, f in floors.items():
        if goal == "warm teapot":
            print(f"| warm teapot | none | none | none | imports {f['imports_s']:.2f} s + loads {f['loads_s']:.2f} s "
                  f"| {f['floor_s']:.2f} s | {f['warm_wall_s']:.2f} s (least) | {WARM_GOAL} s |")
            continue
        print(f"| {goal} | {f['work_s']:.1f} s | {f['longest'][0]} {f['longest'][1]:.1f} s "
              f"| {f['compile_floor_s']:.1f} s | {f['warm_less_loads_s']:.2f} s | {f['floor_s']:.1f} s "
              f"| {f['cold_wall_s']:.1f} s (in one process) | {GOALS[goal]} s |")
    for goal, f in floors.items():
        if "top" in f:
            print(f"\n{goal}, own compile time by function: " + ", ".join(f"{name} {seconds:.1f} s" for name, seconds in f["top"]))
    if args.json:
        args.json.write_text(json.dumps({"machine": machine, "cores": cores, "floors": floors}, indent=1))


if __name__ == "__main__":
    if sys.argv[1:2] == ["--worker"]:
        _worker(sys.argv[2:])
    else:
        main()
