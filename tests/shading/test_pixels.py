"""Phong's per-pixel kernel against the NumPy equation, pixel by pixel, and proof that it is SIMD code."""

import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from lightref import VIEW, random_light, random_material, reference_color
from scanshade.raster.tasks import task_counter
from scanshade.scene.model import Material
from scanshade.shading import plan
from scanshade.shading.lighting import pack_lights, pack_material
from scanshade.shading.pixels import CHUNK, row_planes, shade_pixels
from scanshade.shading.variants import call_variant

BACKGROUND = np.array([0.1, 0.5, 0.9], np.float32)


def frame(rng, width, colors):
    """One row of random pixels: three faces (one a back face), background gaps, cancelled normals."""
    k = 9 if colors else 6
    attrs = np.zeros((1, width, k), np.float32)
    attrs[0, :, :3] = rng.normal(size=(width, 3)) * rng.uniform(0.01, 40.0, size=(width, 1))  # any length
    attrs[0, :, 3:6] = rng.normal(size=(width, 3)) + [0.0, 0.0, -4.0]
    if colors:
        attrs[0, :, 6:] = rng.random((width, 3))
    x = np.arange(width)
    ids = np.where(x < 0.6 * width, 0, np.where(x < 0.8 * width, 1, 2)).astype(np.int32)  # a run > CHUNK
    ids[:5] = -1
    ids[rng.choice(np.arange(int(0.6 * width), width), 12, replace=False)] = -1
    cancelled = rng.random(width) < 0.02
    attrs[0, cancelled, :3] = 0.0
    face_normal = rng.normal(size=(3, 3))
    face_normal /= np.linalg.norm(face_normal, axis=1, keepdims=True)
    return attrs, ids[None, :], face_normal


def expected(attrs, ids, face_normal, back, mats, lights, ambient, local_viewer, phong_specular):
    want = np.empty((ids.shape[1], 3))
    for x, f in enumerate(ids[0]):
        if f < 0:
            want[x] = BACKGROUND
            continue
        n = attrs[0, x, :3].astype(np.float64)
        n = face_normal[f] if not n.any() else n / np.linalg.norm(n)
        mat = mats[2 * f + int(back[f])]
        if attrs.shape[2] == 9:   # vertex colors stand in for ambient and diffuse
            color = tuple(attrs[0, x, 6:].astype(np.float64))
            mat = Material(ambient=color, diffuse=color, specular=mat.specular, emission=mat.emission,
                           shininess=mat.shininess)
        want[x] = reference_color(-n if back[f] else n, attrs[0, x, 3:6].astype(np.float64), mat, lights, VIEW,
                                  ambient, local_viewer, phong_specular)
    return want


@pytest.mark.parametrize("local_viewer, phong_specular, colors", [(False, False, False), (True, True, True)])
def test_random_pixels_match_numpy_reference(local_viewer, phong_specular, colors):
    rng = np.random.default_rng(11 + local_viewer)
    ambient = (0.2, 0.1, 0.3)
    features = plan.kernel_bits(plan.ALL_FEATURES) & ~(0 if local_viewer else plan.LOCAL_VIEWER)
    spread = []
    for trial in range(4):
        lights = [random_light(rng, spot=trial % 2 == 1) for _ in range(int(rng.integers(1, 5)))]
        mats = [random_material(rng) for _ in range(6)]
        back = np.array([False, True, False])
        attrs, ids, face_normal = frame(rng, 2 * CHUNK + 77, colors)
        face_material = np.arange(3) * 2 + back
        out = np.full((1, ids.shape[1], 3), np.nan, np.float32)     # as frames are: float32
        call_variant(shade_pixels, 8, row_planes(attrs), ids, face_material, back, face_normal,
                     np.vstack([pack_material(m) for m in mats]),
                     pack_lights(lights, VIEW, specular="phong" if phong_specular else "blinn"), np.array(ambient),
                     features, BACKGROUND, out, task_counter())
        want = expected(attrs, ids, face_normal, back, mats, lights, ambient, local_viewer, phong_specular)
        np.testing.assert_allclose(out[0], want, atol=1e-7, rtol=0)    # float32's rounding, 6e-8, and no more
        spread.append(out[0].std(axis=0).max())
    assert min(spread) > 0.05   # the pixels really differ: the sample exercises the equation


SIMD_PROBE = textwrap.dedent("""
    import re
    import numpy as np
    from scanshade.scene.model import Light, Material
    from scanshade.shading import plan
    from scanshade.shading.lighting import pack_lights, pack_material
    from scanshade.shading.pixels import shade_pixels
    from scanshade.shading.variants import _compiled

    # the teapot's plan: a local light, a highlight, the global ambient
    features = plan.LOCAL_LIGHTS | plan.SPECULAR | plan.GLOBAL_AMBIENT
    lights = pack_lights([Light(position=(0.0, 0.0, 3.0, 1.0), space="eye")], np.eye(4), specular="blinn")
    args = (np.zeros((2, 6, 8), np.float32), np.zeros((2, 8), np.int32), np.zeros(1, np.int64), np.zeros(1, bool),
            np.zeros((1, 3)), pack_material(Material(specular=(1.0, 1.0, 1.0)))[None, :], lights, np.ones(3),
            features, np.ones(3, np.float32), np.empty((2, 8, 3), np.float32), np.zeros(1, np.int64))
    ir = _compiled(shade_pixels, 10, (0, 1) + args).library.get_llvm_str()   # a lane: (lane, lanes) first
    print(ir.count("x double>"), ir.count("@llvm.sqrt.v"), len(re.findall(r"= fdiv [a-z ]*<", ir)), ir.count("@pow"),
          ir.count("llvm.pow"), len(re.findall(r"call [^\\n]*vecmath", ir)))
""")


def _probe(tmp_path, cpu=None):
    # Numba does not keep the IR of cached code: compile afresh in a cache of its own.
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / (cpu or "host")))
    if cpu:
        env.update(NUMBA_CPU_NAME=cpu, NUMBA_CPU_FEATURES="")
    out = subprocess.run([sys.executable, "-c", SIMD_PROBE], env=env, capture_output=True, text=True, check=True)
    return tuple(map(int, out.stdout.split()))


def test_the_per_pixel_light_loop_is_vector_code_without_pow(tmp_path):
    # Whether LLVM makes vectors of a loop is its cost model's choice for the CPU it compiles for:
    # for Intel's (skylake here) it does; for AMD's Zen (znver1 to znver4, LLVM of llvmlite 0.50) it
    # keeps this loop scalar (docs/performance.md). So the loop is probed for one named CPU, the same
    # on every host; and for the host, only that no power is called.
    vector_ops, vector_sqrt, vector_div, pow_calls, pow_intrinsics, vecmath_calls = _probe(tmp_path, "skylake")
    assert vector_ops > 50           # the light's term computed on vectors of doubles
    assert vector_sqrt >= 2          # |D| and |s + v|, a vector at a time
    assert vector_div >= 1           # 1 / |D|
    assert pow_calls == 0 and pow_intrinsics == 0
    assert vecmath_calls == 0        # power and direction, compiled once, inlined by LLVM into the loop
    _, _, _, pow_calls, pow_intrinsics, vecmath_calls = _probe(tmp_path)
    assert pow_calls == 0 and pow_intrinsics == 0
    assert vecmath_calls == 0
