"""A process's start before its first kernel (scanshade/kernelstart.py): cached kernels loaded without
Numba's target refresh, Numba's BLAS probe deferred, and neither changing what a user's own Numba
functions can do."""

from __future__ import annotations

import subprocess
import sys

import numpy as np

_RENDER = """
import sys
import numpy as np
import scanshade
from scanshade.scene.load import scene_from_dict
frame = scanshade.render(scene_from_dict({"render": {"width": 16, "height": 12, "shading": "phong"},
                                          "light": [{}], "object": [{"mesh": "sphere"}]}, "s.toml", "."))
np.save(sys.argv[1], frame)
print("numba.np.arraymath" in sys.modules, "scipy.linalg" in sys.modules,
      "numba.core.inline_closurecall" in sys.modules)
"""


def _run(code, *args):
    done = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return done.stdout.splitlines()


def test_a_warm_render_loads_its_kernels_without_numbas_registries(tmp_path):
    first = _run(_RENDER, str(tmp_path / "a.npy"))   # compiles what the cache lacks, or loads it
    assert first[0].split()[1] == "False"              # compiling or not, SciPy's linalg is not loaded
    # everything is cached now: no registries are loaded (numba.np.arraymath is one of them), nor
    # Numba's inliner
    assert _run(_RENDER, str(tmp_path / "b.npy")) == ["False False False"]
    np.testing.assert_array_equal(np.load(tmp_path / "a.npy"), np.load(tmp_path / "b.npy"))
    assert np.load(tmp_path / "a.npy").max() > 0.1


def test_a_users_own_functions_still_compile_and_find_blas_after_a_render(tmp_path):
    # the user's first function compiled in the process (kernels cached or not) runs the deferred
    # probe: Numba's array functions load without SciPy's linalg, and BLAS is found where it is used
    code = _RENDER + """
import importlib.util
import numba

@numba.njit
def twice(a):
    return 2.0 * a

twice(1.0)
from numba.np import arraymath
print(arraymath._HAVE_BLAS, "scipy.linalg" in sys.modules)

@numba.njit
def dot(a, b):
    return np.dot(a, b)

@numba.njit
def correlate(a, b):
    return np.correlate(a, b)

print(importlib.util.find_spec("scipy") is not None, dot(np.arange(3.0), np.ones(3)),
      correlate(np.arange(4.0), np.ones(2)).tolist(), "scipy.linalg" in sys.modules)
"""
    lines = _run(code, str(tmp_path / "c.npy"))
    assert lines[-2:] == ["True False", "True 3.0 [1.0, 3.0, 5.0] True"]


def _blocks(function):
    from numba.core.compiler import run_frontend

    return list(run_frontend(function).blocks.values())


def _outside(a, n):   # a function of the tests, not of the package: Numba's own copies
    total = 0.0
    for i in range(n):
        if a[i] > 0:
            total += a[i]
    return total


def test_an_inlined_function_of_the_package_is_copied_with_one_scope_for_all_its_blocks():
    import numba
    from numba.core import inline_closurecall

    from scanshade import lanes  # noqa: F401  (installs it at the next compilation)
    from scanshade.kernelstart import _OneScopeCopy
    from scanshade.raster.edges import edge_step

    numba.njit(lambda x: x + 1)(1)   # a compilation
    shim = inline_closurecall.copy
    assert isinstance(shim, _OneScopeCopy)
    ours = _blocks(edge_step.py_func)
    copies = [shim.deepcopy(block) for block in ours]
    assert len(ours) >= 2
    assert len({id(c.scope) for c in copies}) == 1                  # one copied scope...
    assert copies[0].scope is not ours[0].scope                     # ...of their own
    assert [[str(s) for s in c.body] for c in copies] == [[str(s) for s in b.body] for b in ours]
    assert sorted(copies[0].scope.localvars._con) == sorted(ours[0].scope.localvars._con)
    theirs = _blocks(_outside)
    assert len({id(shim.deepcopy(block).scope) for block in theirs}) == len(theirs)   # a scope a block
