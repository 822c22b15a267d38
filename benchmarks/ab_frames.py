"""Frame times of one commit against another's, interleaved on one host: the goal cases of bench_opengl.py.

    python benchmarks/ab_frames.py --base REV [--rounds 7] [--frames 30] [--threads 2] [--stepping WAY] [--samples N]
    python benchmarks/ab_frames.py --ways anchored,incremental [--rounds 7] ...

REV is checked out into a temporary git worktree; each side is a worker
process of its own (its own sources, its kernels compiled and cached
before timing) that stays up for the whole run. A round times every case
on both sides, the two sides of a case back to back, in an order that
alternates from round to round, so the times of a ratio are taken seconds
apart. A case's time is the median of --frames frames drawn into one
output array (render(..., out=)); each ratio reported is the median of
the rounds' own ratios, new / old. --stepping renders this checkout's
side in that way of [render] stepping; --samples draws both sides with N samples a pixel. --ways OLD,NEW instead times two
ways of stepping of this checkout in one worker process, a case's two
ways back to back.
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
from pathlib import Path

from bench_opengl import GOAL_CASES, SPHERE_200K   # the goal cases, as the speed goals name them

ROOT = Path(__file__).resolve().parents[1]
CASES = GOAL_CASES
MODES = ("gouraud", "phong")

_WORKER = r'''
import json, sys, time, statistics
from pathlib import Path
import numpy as np
import scanshade
from scanshade.scene.load import scene_from_dict
root, sphere, default_way, samples = Path(sys.argv[1]), json.loads(sys.argv[2]), sys.argv[3] or None, int(sys.argv[4])
def scene_of(name):
    if name == "teapot":
        return scanshade.load_scene(root / "scenes" / "teapot.toml")
    return scene_from_dict(sphere, "<sphere 200k>", root)
scenes = {}
for line in sys.stdin:
    name, w, h, mode, frames, stepping = json.loads(line)
    stepping = stepping or default_way
    scene = scenes.setdefault(name, scene_of(name))
    keys = dict(shading=mode, size=(w, h), samples=samples)
    if stepping:
        keys["stepping"] = stepping
    out = np.empty((h, w, 3), np.float32)
    scanshade.render(scene, out=out, **keys)
    times = []
    for _ in range(frames):
        t = time.perf_counter()
        scanshade.render(scene, out=out, **keys)
        times.append(time.perf_counter() - t)
    print(json.dumps(statistics.median(times)), flush=True)
'''


class Worker:
    def __init__(self, src: Path, threads: int, stepping: str | None, samples: int = 1):
        env = dict(os.environ, PYTHONPATH=str(src), NUMBA_NUM_THREADS=str(threads))
        self.process = subprocess.Popen([sys.executable, "-c", _WORKER, str(ROOT), json.dumps(SPHERE_200K),
                                         stepping or "", str(samples)], env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                        text=True)

    def time(self, name, size, mode, frames, stepping=None) -> float:
        self.process.stdin.write(json.dumps([name, size[0], size[1], mode, frames, stepping]) + "\n")
        self.process.stdin.flush()
        return json.loads(self.process.stdout.readline())

    def close(self):
        self.process.stdin.close()
        self.process.wait()


def run(base_src: Path | None, rounds: int, frames: int, threads: int, stepping: str | None,
        ways: tuple[str, str] | None = None, samples: int = 1) -> dict:
    """{case: {"old": [seconds per round], "new": [...]}}: two commits, or (ways) two ways of one."""
    if ways is None:
        sides = {"old": (Worker(base_src, threads, None, samples), None),
                 "new": (Worker(ROOT / "src", threads, stepping, samples), None)}
    else:
        worker = Worker(ROOT / "src", threads, None, samples)
        sides = {"old": (worker, ways[0]), "new": (worker, ways[1])}
    keys = [(name, size, mode) for name, size in CASES for mode in MODES]
    times = {k: {"old": [], "new": []} for k in keys}
    try:
        for key in keys:                                  # warm-up: compile or load every kernel
            for worker, way in sides.values():
                worker.time(*key, 2, way)
        for r in range(rounds):
            order = ("old", "new") if r % 2 == 0 else ("new", "old")
            for key in keys:
                for side in order:
                    worker, way = sides[side]
                    times[key][side].append(worker.time(*key, frames, way))
            print(f"round {r + 1}/{rounds} done", file=sys.stderr)
    finally:
        for worker in {id(w): w for w, _ in sides.values()}.values():
            worker.close()
    return times


def report(times: dict) -> str:
    lines = ["| case | mode | old ms | new ms | new / old |", "|---|---|---|---|---|"]
    for (name, size, mode), t in times.items():
        ratios = [n / o for n, o in zip(t["new"], t["old"])]
        lines.append(f"| {name} {size[0]}x{size[1]} | {mode} | {statistics.median(t['old']) * 1e3:.2f} | "
                     f"{statistics.median(t['new']) * 1e3:.2f} | {statistics.median(ratios):.3f} |")
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--base", help="the commit to compare this checkout with")
    group.add_argument("--ways", help="OLD,NEW: two ways of [render] stepping of this checkout")
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--frames", type=int, default=30)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--stepping")
    parser.add_argument("--samples", type=int, default=1, choices=(1, 4, 8, 16))
    args = parser.parse_args()
    if args.ways:
        ways = tuple(args.ways.split(","))
        times = run(None, args.rounds, args.frames, args.threads, None, ways, args.samples)
        print(f"stepping {ways[0]} (old) against {ways[1]} (new), this checkout; {args.threads} threads, "
              f"{os.cpu_count()} cores, {platform.processor() or platform.machine()}, median of {args.frames} "
              f"frames, {args.rounds} rounds")
        print(report(times))
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "base"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree), args.base], check=True,
                       capture_output=True)
        try:
            times = run(tree / "src", args.rounds, args.frames, args.threads, args.stepping, samples=args.samples)
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)], check=False)
    print(f"{args.base} (old) against this checkout (new); {args.threads} threads, {os.cpu_count()} cores, "
          f"{platform.processor() or platform.machine()}, median of {args.frames} frames, {args.rounds} rounds, "
          f"{args.samples} sample(s) a pixel")
    print(report(times))
    return 0


if __name__ == "__main__":
    sys.exit(main())
