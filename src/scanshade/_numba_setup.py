"""Guarantee Numba a writable on-disk cache before any kernel is compiled.

Numba caches next to the source (``__pycache__``) and fails at decoration
time when no location is writable, e.g. for a package installed read-only.
Here the choice is made once, at import: an explicit NUMBA_CACHE_DIR wins;
else the package folder when writable; else a per-user cache folder; else
the temporary folder. Importing scanshade never fails for want of a cache.
"""

from __future__ import annotations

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

