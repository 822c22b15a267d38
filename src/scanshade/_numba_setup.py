"""Guarantee Numba a writable on-disk cache before any kernel is compiled.

Numba caches next to the source (``__pycache__``) and fails at decoration
time when no location is writable, e.g. for a package installed read-only.
Here the choice is made once, at import: an explicit NUMBA_CACHE_DIR wins;
else the package folder when writable; else a per-user cache folder; else
the temporary folder. Importing scanshade never fails for want of a cache.
"""

from __future__ import annotations

import importlib.util
import os
import sys
import tempfile
from pathlib import Path


def _writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / f".scanshade-probe-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
        return True
    except OSError:
        return False


def _user_cache_dir() -> Path:
    if sys.platform == "win32":
        base = Path(os.environ.get("LOCALAPPDATA", Path.home() / "AppData" / "Local"))
    elif sys.platform == "darwin":
        base = Path.home() / "Library" / "Caches"
    else:
        base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    return base / "scanshade" / "numba"


def choose_cache_dir() -> str | None:
    """The folder to give Numba, or None when its default is writable."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return None
    if _writable(Path(__file__).resolve().parent / "__pycache__"):
        return None
    for candidate in (_user_cache_dir(), Path(tempfile.gettempdir()) / "scanshade-numba"):
        if _writable(candidate):
            return str(candidate)
    return None


_chosen = choose_cache_dir()
if _chosen is not None:
    os.environ["NUMBA_CACHE_DIR"] = _chosen
    if "numba" in sys.modules:  # imported before us (a notebook): tell its config too
        import numba

        numba.config.CACHE_DIR = _chosen


def defer_blas_probe() -> None:
    """Load Numba's array functions without its BLAS probe, which imports SciPy's linalg.

    numba.np.arraymath, loaded with the first kernel of a process, asks
    whether BLAS is there by importing scipy.linalg.cython_blas: 0.1 to 0.3
    s of a warm command where SciPy is installed, for BLAS that no kernel
    of scanshade calls. So the module is loaded here with that import
    refused, and its answer set to what the probe finds wherever SciPy is
    installed; a kernel that does call BLAS (np.dot in a user's own
    function) imports it then, as Numba always does (numba.np.linalg:
    ensure_blas). Nothing is done when Numba's array functions are loaded
    already.
    """
    probe = "scipy.linalg.cython_blas"
    if "numba.np.arraymath" in sys.modules or probe in sys.modules:
        return
    sys.modules[probe] = None   # an import of it raises ImportError: the probe says no BLAS
    try:
        from numba.np import arraymath
    finally:
        del sys.modules[probe]
    arraymath._HAVE_BLAS = importlib.util.find_spec("scipy") is not None
