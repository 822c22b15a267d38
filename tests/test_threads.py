"""The frame does not depend on the thread count: bands are fixed-size and disjoint."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

SCENES = Path(__file__).resolve().parents[1] / "scenes"


@pytest.mark.parametrize("scene, mode, stepping, samples", [
    ("teapot", "gouraud", "incremental", 1), ("teapot", "phong", "incremental", 1),
    ("teapot", "hidden-line", "incremental", 1),
    # shadows, a texture, a glass and the separate specular color: the effect kernels, run in lanes
    # (shading/variants.py)
    ("desk_lamp", "gouraud", "incremental", 1), ("desk_lamp", "phong", "incremental", 1),
    # the other ways of stepping, the float32 one through the opaque, the list and the shadow passes
    ("teapot", "phong", "anchored", 1), ("desk_lamp", "phong", "incremental-float32", 1),
    # multisampled: the fragment lists filled from a shared counter, the glass's lists per sample
    ("teapot", "phong", "incremental", 4), ("desk_lamp", "gouraud", "incremental", 4)])
def test_one_and_two_threads_give_bit_identical_frames(tmp_path, scene, mode, stepping, samples):
    frames = []
    for threads in ("1", "2"):
        out = tmp_path / f"t{threads}.npy"
        env = dict(os.environ, NUMBA_NUM_THREADS=threads)
        subprocess.run([sys.executable, "-m", "scanshade", "render", str(SCENES / f"{scene}.toml"), "-o", str(out),
                        "--shading", mode, "--size", "320x240", "--stepping", stepping, "--samples", str(samples)],
                       env=env, check=True, capture_output=True)
        frames.append(np.load(out))
    assert frames[0].shape == (240, 320, 3)
    assert (frames[0] != frames[0][0, 0]).any()       # a picture, not a cleared frame
    assert frames[0].tobytes() == frames[1].tobytes()
