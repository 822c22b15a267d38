"""What a command says of its kernels: once on stderr when it compiles, and in --stats, the kernel
time apart from the drawing (scanshade/compiletime.py)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from scanshade.compiletime import ANNOUNCEMENT

TEAPOT = Path(__file__).resolve().parents[2] / "scenes" / "teapot.toml"

# A command in a process of its own whose one small kernel misses the cache (a cache that never holds
# it): it compiles that kernel, and only it, on the way to the picture.
_ONE_MISS = """
import sys
from numba.core.caching import NullCache
from scanshade.raster import edges
edges.window_coords._cache = NullCache()
from scanshade.cli import main
main(sys.argv[1:])
"""


def _command(*args, miss=False):
    code = _ONE_MISS if miss else "import sys; from scanshade.cli import main; main(sys.argv[1:])"
    return subprocess.run([sys.executable, "-c", code, *map(str, args)], capture_output=True, text=True)


def test_a_command_that_compiles_says_so_once_and_stats_count_it(tmp_path):
    _command("render", TEAPOT, "-o", tmp_path / "warm.png", "--size", "64x48")   # the cache filled
    done = _command("render", TEAPOT, "-o", tmp_path / "a.png", "--size", "64x48", "--stats", miss=True)
    assert done.returncode == 0, done.stderr
    assert done.stderr.splitlines() == [ANNOUNCEMENT]
    kernels = [line for line in done.stdout.splitlines() if line.split()[0] == "kernels"]
    assert len(kernels) == 1 and "(first run, 1 kernel)" in kernels[0], done.stdout
    compiled = float(kernels[0].split("compiled: ")[1].split(" s")[0])
    assert compiled > 0.0


def test_a_warm_command_says_nothing_and_stats_show_the_cache_load(tmp_path):
    _command("render", TEAPOT, "-o", tmp_path / "warm.png", "--size", "64x48")   # the cache filled
    done = _command("render", TEAPOT, "-o", tmp_path / "a.png", "--size", "64x48", "--stats")
    assert done.returncode == 0 and done.stderr == ""
    kernels = [line for line in done.stdout.splitlines() if line.split()[0] == "kernels"]
    assert kernels == [kernels[0]] and kernels[0].startswith("  kernels  loaded from the cache: ")
    rows = {line.split()[0]: float(line.split()[1]) for line in done.stdout.splitlines()
            if line.strip().endswith(" ms")}
    # the drawing's stages and the kernels add up to the total: to the rounding of the printed
    # figures (0.05 ms a stage, 5 ms for the load printed in hundredths of a second)
    loaded = float(kernels[0].rsplit(": ", 1)[1].rstrip(" s")) * 1e3
    assert loaded > 0.0
    parts = sum(rows[k] for k in ("load", "geometry", "raster", "shade", "write"))
    assert abs(parts + loaded - rows["total"]) <= 5.0 + 6 * 0.05 + 1e-6


def test_a_batch_says_it_once_in_the_parent_while_it_warms(tmp_path):
    # an empty kernel cache of its own (the first run on a machine) and two worker processes: the
    # parent's warm-up compiles and says so once; the workers load what it compiled and say nothing
    for i in range(2):
        (tmp_path / f"s{i}.toml").write_text('[render]\nshading = "flat"\n[[light]]\n[[object]]\nmesh = "cube"\n'
                                             f'material = {{ diffuse = [0.1, 0.{2 + i}, 0.3] }}\n')
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    done = subprocess.run([sys.executable, "-m", "scanshade", "batch", str(tmp_path / "s0.toml"),
                           str(tmp_path / "s1.toml"), "-o", str(tmp_path / "out"), "--size", "32x24", "--jobs", "2"],
                          capture_output=True, text=True, env=env)
    assert done.returncode == 0, done.stderr
    assert done.stderr.splitlines() == [ANNOUNCEMENT]
    assert sorted(p.name for p in (tmp_path / "out").glob("*.png")) == ["s0.png", "s1.png"]
