"""A variant compiled by one process is loaded from the disk cache by the next, without compiling."""

import json
import os
import subprocess
import sys

import pytest

_PROBE = """
import json
import numpy as np
from scanshade.scene.model import Light, Material
from scanshade.shading import plan
from scanshade.shading.lighting import lit_vertices, light_vertices, pack_lights, pack_material

lights = pack_lights([Light(position=(0.0, 0.0, 3.0, 1.0), space="eye")], np.eye(4), specular="blinn")
normals, points = np.tile([0.0, 0.0, 1.0], (4, 1)), np.zeros((4, 3))
colors = lit_vertices(normals, points, pack_material(Material()), np.zeros((0, 3)), lights, np.full(3, 0.2),
                      plan.LOCAL_LIGHTS | plan.GLOBAL_AMBIENT)
hits, misses = light_vertices.stats.cache_hits, light_vertices.stats.cache_misses
print(json.dumps([colors[0].tolist(), sum(hits.values()), sum(misses.values())]))
"""


def _run(cache_dir):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir))
    out = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_a_second_process_loads_the_variant_the_first_compiled(tmp_path):
    first_color, first_hits, first_misses = _run(tmp_path)
    second_color, second_hits, second_misses = _run(tmp_path)
    assert (first_hits, first_misses) == (0, 1)     # compiled, then written to the empty cache
    assert (second_hits, second_misses) == (1, 0)   # loaded from it
    # the default material lit head-on from 3 units away: 0.2 * 0.2 global ambient + 0.8 diffuse
    assert first_color == second_color
    assert first_color == pytest.approx([0.84, 0.84, 0.84], abs=1e-12)
