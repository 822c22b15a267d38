"""Remembering that a batch's kernels are already in Numba's disk cache.

Before fanning out, a batch renders a miniature of each distinct lighting
setup, so that the workers find every kernel compiled (jobs.py: warm).
When the cache already holds them, that costs the parent a second or two
of importing Numba and loading kernels, on the critical path, while the
workers start beside it on the same cores. So a warm-up that completed
leaves a note: a digest of its miniatures (and of scanshade's, Numba's
and Python's versions and the CPU, which Numba's cache is keyed on), and
the modification times of every cache index file after it. A later batch
with the same miniatures finds the note, sees that no index file has
changed or gone since (a cleared cache, an edited source and a new
variant all change one), and skips the warm-up. A note that is wrong
costs time only: the workers then compile what is missing themselves.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import sys
from importlib import metadata
from pathlib import Path

from scanshade.version import __version__

_PACKAGE = Path(__file__).resolve().parents[1]


def _cache_root() -> Path:
    """Where Numba keeps scanshade's kernels: NUMBA_CACHE_DIR (a tree mirroring the sources), else
    the __pycache__ folders of the package."""
    chosen = os.environ.get("NUMBA_CACHE_DIR")
    return Path(chosen) if chosen else _PACKAGE


def _index_files(root: Path) -> dict[str, int]:
    return {str(path): path.stat().st_mtime_ns for path in sorted(root.rglob("*.nbi"))}


def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def _note(tasks) -> Path:
    try:
        numba_version = metadata.version("numba")
    except metadata.PackageNotFoundError:
        numba_version = "?"
    text = repr((__version__, sys.version, numba_version, _cpu(), [repr(t) for t in tasks]))
    digest = hashlib.sha256(text.encode()).hexdigest()[:24]
    return _cache_root() / "__pycache__" / "scanshade-warm" / f"{digest}.json"


def known_warm(tasks) -> bool:
    """Whether these miniatures were drawn before and the kernel cache has not changed since."""
    try:
        recorded = json.loads(_note(tasks).read_text("utf-8"))
        return bool(recorded) and recorded == _index_files(_cache_root())
    except (OSError, ValueError):
        return False


def remember_warm(tasks) -> None:
    """Note that these miniatures have just been drawn, with the cache as it is now; never fails."""
    from scanshade.output import write_atomic

    note = _note(tasks)
    try:
        note.parent.mkdir(parents=True, exist_ok=True)
        write_atomic(note, json.dumps(_index_files(_cache_root())).encode())
    except OSError:
        pass
