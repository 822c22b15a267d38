"""Peak memory of one frame: the 200k-triangle sphere at 3840x2160.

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
mode = sys.argv[1]
scene = scene_from_dict(SPHERE_200K, "sphere.toml", Path("."))
scanshade.render(scene, shading=mode, size=(16, 16))
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
image = scanshade.render(scene, shading=mode, size=(3840, 2160))
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"mode": mode, "baseline_mb": base / 1024, "peak_mb": peak / 1024, "shape": list(image.shape)}))
"""


def main():
    rows = []
    for mode in ("flat", "gouraud", "phong", "hidden-line"):
        out = subprocess.run([sys.executable, "-c", WORKER, mode], capture_output=True, text=True, check=True)
        rows.append(json.loads(out.stdout))
    print("| mode | after import and warm-up | peak during the 3840x2160 frame |")
    print("|---|---|---|")
    for r in rows:
        print(f"| {r['mode']} | {r['baseline_mb']:.0f} MB | {r['peak_mb']:.0f} MB |")


if __name__ == "__main__":
    main()
