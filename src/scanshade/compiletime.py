"""What a command spends on kernels before it draws: compiling them, or loading them from the cache.

Numba compiles a kernel the first time it is called with a new signature,
unless its disk cache holds that signature; a load from the cache and a
compilation both run under Numba's compiler lock. Two of Numba's events
tell them apart: "numba:compiler_lock" spans every time the lock is held
(a load or a compilation), "numba:compile" a compilation, which starts
only after the cache has missed. So loading is the lock's time less the
compilations'. The intervals are kept (few: a loaded kernel is called
without the lock), so that a frame's stages can give back the kernel time
that fell inside them (pipeline.RenderStats) and show drawing alone.
Numba signals the lock before taking it, so lanes that load their
kernels on several threads at once make one interval, the time the
frame waited for them; the intervals are the process's, so two frames
drawn on two threads at once each count the other's kernels too.

A command line asks (announce) to be told of a first compilation: the
first "numba:compile" of the process then writes one line on stderr.
Batch workers are processes of their own that never ask; their parent
warms the cache first and says it once.

Nothing here imports Numba until watch() is called, so `--help` stays fast.
"""

from __future__ import annotations

import sys
import threading
import time
from dataclasses import dataclass

ANNOUNCEMENT = "compiling kernels for this scene (first run only)…"

_state = {"announce": False, "announced": False, "watching": False}
# Top-level lock intervals: (start, end, seconds of it spent compiling, compilations), perf_counter time.
_intervals: list[tuple[float, float, float, int]] = []


def announce(enabled: bool = True) -> None:
    """Say once on stderr when this process starts compiling a kernel (the cache missed); with
    enabled False, stop listening for it (a command ends)."""
    _state["announce"] = enabled


def quiet() -> None:
    """Never say it in this process (as if said already): for a host running many commands in one
    process, such as a test suite that reads their stderr."""
    _state["announced"] = True


@dataclass
class KernelTime:
    """Seconds spent compiling kernels and loading them from the cache, and how many compilations."""
    compiled: float = 0.0
    loaded: float = 0.0
    compilations: int = 0


def between(start: float, end: float) -> KernelTime:
    """The kernel time of the lock intervals that lie within [start, end] (perf_counter seconds)."""
    total = KernelTime()
    for t0, t1, compiling, n in _intervals:
        if t0 >= start and t1 <= end:
            total.compiled += compiling
            total.loaded += (t1 - t0) - compiling
            total.compilations += n
    return total


def add_wait(start: float, end: float, compilations: int) -> None:
    """Time this process waited for kernels compiled by another (compileahead.py): compiling."""
    _intervals.append((start, end, end - start, compilations))


def watch() -> None:
    """Register the listeners (once a process); before any kernel is called."""
    if _state["watching"]:
        return
    from numba.core import event

    guard = threading.Lock()   # lanes on several threads may load their kernels at once

    class _Lock(event.Listener):
        depth, started, compiling, compilations = 0, 0.0, 0.0, 0

        def on_start(self, ev):
            with guard:
                if self.depth == 0:
                    self.started, self.compiling, self.compilations = time.perf_counter(), 0.0, 0
                self.depth += 1

        def on_end(self, ev):
            with guard:
                self.depth -= 1
                if self.depth == 0:
                    _intervals.append((self.started, time.perf_counter(), self.compiling, self.compilations))

    class _Compile(event.Listener):
        depth, started = 0, 0.0

        def on_start(self, ev):
            with guard:
                if self.depth == 0:
                    self.started = time.perf_counter()
                    say = _state["announce"] and not _state["announced"]
                    _state["announced"] = _state["announced"] or say
                else:
                    say = False
                self.depth += 1
            if say:
                print(ANNOUNCEMENT, file=sys.stderr, flush=True)

        def on_end(self, ev):
            with guard:
                self.depth -= 1
                if self.depth == 0:
                    lock.compiling += time.perf_counter() - self.started
                    lock.compilations += 1

    lock = _Lock()
    event.register("numba:compiler_lock", lock)
    event.register("numba:compile", _Compile())
    _state["watching"] = True
