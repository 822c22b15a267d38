"""Images per second for the material table at 256x256: one job against all cores.

    python benchmarks/bench_batch.py                         # the table 8 times over: 80 images a run
    python benchmarks/bench_batch.py --repeat 1 --trials 1   # one quick pass, to check the script

Each run renders the table (every preset on the standard sphere, Phong
shading) `repeat` times into a fresh folder with --force semantics, and
times the whole batch as a user sees it: for the pool that includes
spawning the workers and their loading the kernels from the disk cache.
The kernels are compiled before the first timed run, so no run pays for
compilation. Each configuration runs `trials` times and the fastest
counts: on a shared machine the others only add noise. Prints a
Markdown table for README_batch.md.

The imports of scanshade are inside main(): the pool's workers are
spawned, and a spawned worker imports this file again; it must be able to
set its Numba thread count before Numba loads.
"""

from __future__ import annotations

import argparse
import platform
import tempfile
import time
from pathlib import Path


def jobs_for(folder: Path, repeat: int, size: tuple[int, int]):
    import dataclasses

    from scanshade.batch.materials import material_jobs

    table = material_jobs(folder, size=size)
    return [dataclasses.replace(job, output=folder / f"{k}_{job.output.name}")
            for k in range(repeat) for job in table]


def timed_run(workers: int, repeat: int, size: tuple[int, int]) -> tuple[int, float, str]:
    from scanshade.batch.jobs import Batch

    with tempfile.TemporaryDirectory() as tmp:
        batch = Batch(jobs_for(Path(tmp), repeat, size), force=True)
        start = time.perf_counter()
        summary = batch.run(workers=workers)
        seconds = time.perf_counter() - start
    if summary.failed:
        raise SystemExit(f"{len(summary.failed)} images failed: {summary.failed[0][1]}")
    return len(summary.done), seconds, summary.engine


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=8, help="passes over the table per run")
    parser.add_argument("--trials", type=int, default=3, help="runs per configuration; the fastest counts")
    parser.add_argument("--size", type=int, default=256, help="image width and height")
    args = parser.parse_args()

    from scanshade.batch.jobs import cpu_count, warm, warm_tasks

    size = (args.size, args.size)
    cores = cpu_count()
    warm(warm_tasks(jobs_for(Path("."), 1, size)))   # compile (or load) every kernel variant first
    rows = []
    for workers in sorted({1, cores}):
        runs = [timed_run(workers, args.repeat, size) for _ in range(args.trials)]
        images, seconds, engine = min(runs, key=lambda run: run[1])
        rows.append((engine, images, seconds, images / seconds))
    print(f"{platform.processor() or platform.machine()}, {cores} cores, Python {platform.python_version()}")
    print(f"material table at {size[0]}x{size[1]}, phong, {args.repeat} passes, best of {args.trials}\n")
    print("| engine | images | seconds | images/s |")
    print("|---|---:|---:|---:|")
    for engine, images, seconds, rate in rows:
        print(f"| {engine} | {images} | {seconds:.2f} | {rate:.2f} |")


if __name__ == "__main__":
    main()
