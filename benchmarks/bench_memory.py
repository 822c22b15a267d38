"""Peak memory of one frame: the 200k-triangle sphere at 3840x2160, with 1, 4 and 16 samples a pixel.

    python benchmarks/bench_memory.py

Each mode runs in a fresh process that renders once (kernels from the disk
cache) and reports its peak resident set size, and the size after import
and a tiny warm-up render, so the frame's own share is visible.
"""

from __future__ import annotations

import json
import subprocess
import sys

WORKER = r"""
import json, resource, sys
import scanshade
from scanshade.scene.load import scene_from_dict
from pathlib import Path
sys.path.insert(0, "benchmarks")
from bench_opengl import SPHERE_200K
mode, samples = sys.argv[1], int(sys.argv[2])
scene = scene_from_dict(SPHERE_200K, "sphere.toml", Path("."))
scanshade.render(scene, shading=mode, size=(16, 16), samples=samples)
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
image = scanshade.render(scene, shading=mode, size=(3840, 2160), samples=samples)
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"mode": mode, "samples": samples, "baseline_mb": base / 1024, "peak_mb": peak / 1024,
                  "shape": list(image.shape)}))
"""


def main():
    rows = []
    runs = [(mode, 1) for mode in ("flat", "gouraud", "phong", "hidden-line")]
    runs += [(mode, n) for n in (4, 16) for mode in ("gouraud", "phong")]
    for mode, samples in runs:
        out = subprocess.run([sys.executable, "-c", WORKER, mode, str(samples)], capture_output=True, text=True,
                             check=True)
        rows.append(json.loads(out.stdout))
    print("| mode | samples | after import and warm-up | peak during the 3840x2160 frame |")
    print("|---|---|---|---|")
    for r in rows:
        print(f"| {r['mode']} | {r['samples']} | {r['baseline_mb']:.0f} MB | {r['peak_mb']:.0f} MB |")


if __name__ == "__main__":
    main()
