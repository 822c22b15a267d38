"""Flat vs Gouraud vs Phong against the exact reference: the runs behind README.md.

    python benchmarks/bench_modes.py             # the three runs of the README, some minutes
    python benchmarks/bench_modes.py --quick     # tiny sizes: does the script work?
    python benchmarks/bench_modes.py --only sphere_640

Each run is what `scanshade bench` does, with the README's settings; next
to this file it writes results_<run>.json and tradeoff_<run>.png, and it
prints each run's table in Markdown for the README. Needs the `plot`
extra (matplotlib) for the pictures.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent

SPHERE_N = (8, 16, 32, 64, 128, 256, 512, 1024)
TEAPOT_N = (4, 8, 16, 32, 64, 128)

# name: (scene file or None for the built-in sphere, size, tessellations)
RUNS = {
    "sphere_640": (None, (640, 480), SPHERE_N),
    "sphere_1080": (None, (1920, 1080), SPHERE_N),
    "teapot_640": (HERE / "bench_teapot.toml", (640, 480), TEAPOT_N),
}
QUICK = {"size": (64, 48), "tessellations": (8, 16), "repeat": 1}


def run(name, scene_file, size, tessellations, repeat, out_dir: Path, plot: bool):
    from scanshade.bench.command import builtin_bench_scene
    from scanshade.bench.run import markdown_table, run_bench, text_table, to_json
    from scanshade.scene.load import load_scene

    scene = load_scene(scene_file or builtin_bench_scene())
    started = time.perf_counter()

    def progress(label):
        print(f"  [{time.perf_counter() - started:7.1f} s] {name}: {label}", file=sys.stderr, flush=True)

    result = run_bench(scene, tessellations=tessellations, size=size, repeat=repeat, on_step=progress)
    (out_dir / f"results_{name}.json").write_text(to_json(result))
    if plot:
        from scanshade.bench.plot import plot_tradeoff

        plot_tradeoff(result, out_dir / f"tradeoff_{name}.png")
    print(text_table(result), file=sys.stderr)
    print(f"\n### {name}\n\n{markdown_table(result)}\n")
    return result


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="tiny sizes and one repeat, to check the script")
    parser.add_argument("--only", choices=sorted(RUNS), action="append", help="run only these (repeatable)")
    parser.add_argument("--repeat", type=int, default=5, help="timed renders per point (default 5)")
    parser.add_argument("--out", type=Path, default=HERE, help="folder for the JSON and PNG files")
    parser.add_argument("--no-plot", action="store_true", help="skip the pictures (no matplotlib needed)")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    for name in args.only or RUNS:
        scene_file, size, tessellations = RUNS[name]
        if args.quick:
            size, tessellations, repeat = QUICK["size"], QUICK["tessellations"], QUICK["repeat"]
        else:
            repeat = args.repeat
        run(name, scene_file, size, tessellations, repeat, args.out, not args.no_plot)


if __name__ == "__main__":
    main()
