"""What a process pays before its first kernel runs, kept to what the kernels need.

Three costs of Numba's that scanshade's kernels do not need:
- Before it loads any cached kernel, Numba refreshes its CPU target: it
  imports and installs its registries of typing and lowering (0.15 to 0.2
  s, once a process). Rebuilding a kernel from the cache types and lowers
  nothing (it links the stored object code and finds its entry point);
  what it needs of the refresh is Numba's runtime, initialized here. A
  kernel that misses the cache is compiled, and Numba's compiler
  refreshes the target itself before it types anything.
- When the target is refreshed, numba.np.arraymath asks whether BLAS is
  there (ensure_blas, which imports scipy.linalg.cython_blas: 0.1 to 0.3
  s where SciPy is installed). Before the process's first compilation,
  of whatever function (Numba's numba:compile event starts before its
  compiler refreshes the target), that module is loaded with the probe
  answering no, and its answer then set to whether SciPy is installed; a
  function that does call BLAS (a user's own np.dot) imports it at its
  compilation, as Numba always does. Only a broken SciPy is told apart
  later than before: at the compilation of a function that needs BLAS.
- When Numba inlines a function (inline="always"), it copies the
  function's IR block by block, each block with a deep copy of its own of
  the function's whole variable scope; the inlined copy then renames
  every variable once for each of those scopes, so the caller's scope
  grows by blocks x variables, and the next inlining of that caller copies
  all of it again. scanshade's kernels inline a walk into a band function
  and writers into the walk: the rasterizer's compilation spent a tenth of
  its time in those copies (13.6 of 40 s under a profiler: 2.2 million
  deep copies). A function of this package is copied with one memo for
  all its blocks instead, so they share one copied scope, as the blocks
  of a function Numba builds do.
Only this package's kernels load and are inlined these ways; every other
function's cache and inlining are Numba's own.
"""

from __future__ import annotations

import copy
import importlib.util
import os
import sys

from numba.core import caching, event, ir
from numba.core.runtime import rtsys

_PACKAGE = os.path.dirname(os.path.abspath(__file__)) + os.sep

_numbas_load = caching.Cache.load_overload


def _load_overload(self, sig, target_context):
    if not (getattr(self._py_func, "__module__", None) or "").startswith("scanshade."):
        return _numbas_load(self, sig, target_context)
    rtsys.initialize(target_context)
    with self._guard_against_spurious_io_errors():
        return self._load_overload(sig, target_context)


def _no_blas():
    raise ImportError("the BLAS probe is deferred")


def defer_blas_probe() -> None:
    """numba.np.arraymath loaded with its BLAS probe answering no, its answer then set from SciPy's
    presence; nothing when it is loaded already. Called under Numba's compiler lock."""
    if "numba.np.arraymath" in sys.modules:
        return
    from numba.np import linalg

    ensure_blas = linalg.ensure_blas
    linalg.ensure_blas = _no_blas   # what arraymath takes at its import and probes with
    try:
        from numba.np import arraymath
    finally:
        linalg.ensure_blas = ensure_blas
    arraymath.ensure_blas = ensure_blas
    arraymath._HAVE_BLAS = importlib.util.find_spec("scipy") is not None


class _BeforeCompiling(event.Listener):
    """At the start of every compilation, before its passes run: the probe deferred and the copy
    installed, once (Numba's inliner is not imported before something is compiled: 70 ms)."""

    def on_start(self, _event):
        defer_blas_probe()
        _copy_with_one_scope()

    def on_end(self, _event):
        pass


class _OneScopeCopy:
    """`copy` as numba.core.inline_closurecall sees it: a run of blocks of one scope from this package
    deep-copied with one memo, so that they share one copy of the scope; anything else as copy does."""

    def __init__(self):
        self._scope = None
        self._memo = None

    def deepcopy(self, x, memo=None):
        if memo is not None or not isinstance(x, ir.Block) or not _ours(x):
            return copy.deepcopy(x, memo)
        if x.scope is not self._scope:   # the next function's blocks: a memo of their own
            self._scope, self._memo = x.scope, {}
        return copy.deepcopy(x, self._memo)

    def __getattr__(self, name):
        return getattr(copy, name)


def _ours(block) -> bool:
    filename = getattr(block.loc, "filename", None) or ""
    return os.path.abspath(filename).startswith(_PACKAGE)


def _copy_with_one_scope() -> None:
    from numba.core import inline_closurecall

    if inline_closurecall.copy is copy:
        inline_closurecall.copy = _OneScopeCopy()


def start_lightly() -> None:
    """Install all three for this process (once; lanes.py does, as every kernel runs through it):
    the cache's way now, the other two at the first compilation."""
    if caching.Cache.load_overload is not _load_overload:
        caching.Cache.load_overload = _load_overload
        event.register("numba:compile", _BeforeCompiling())
