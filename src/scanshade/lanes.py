"""Lanes: serial kernels run side by side on threads, one per thread Numba may use.

A kernel whose first two parameters are ``lane, lanes`` is serial,
GIL-free code (``nogil=True``) that does a lane's share of the work:
every lanes-th block of a fixed size, or tasks taken from a shared
counter (raster/tasks.py). run_lanes runs all lanes at once, lane 0 on
the calling thread and the others on that thread's lane threads. What a block or
a task computes never depends on the lane count, so frames are the same
on any number of threads.

Why lanes and not `parallel=True`: the same work, handed out the same
way, without Numba's parallel-loop machinery, which is compiled anew for
every kernel and variant (the rasterizer compiled in 17 s as a parallel
loop of lanes, in 10 s as a lane); and Numba's threading layer is never
started (thread_count reads the count without it).
"""

from __future__ import annotations

import os
import threading

import numba

from scanshade import kernelstart

kernelstart.start_lightly()   # every kernel runs through here

LANE_BLOCK = 4096   # items (vertices, faces, fragments) a lane takes at a time in the simple per-item kernels

# Each thread that runs lanes has threads of its own for the extra lanes: two renders on two threads
# (a Dask worker's) each get the lanes they ask for, instead of queueing behind one another's.
_local = threading.local()


def _forget_lanes() -> None:
    """In a forked child: the parent's lane threads do not exist there; start afresh."""
    global _local
    _local = threading.local()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_lanes)


class _Lane:
    """A thread that runs one lane at a time: handed its job by a release of `go`, it releases `done`
    when the job has ended. Two plain locks are the cheapest hand-off Python has: a round trip of two
    lanes took 17 us, against 119 us with a ThreadPoolExecutor's futures, and a frame runs about ten
    kernels (benchmarks/README.md, "Lanes handed their work by two locks")."""

    def __init__(self) -> None:
        self.go, self.done = threading.Lock(), threading.Lock()
        self.go.acquire()
        self.done.acquire()
        self.job, self.error = None, None
        threading.Thread(target=self._serve, name="scanshade-lane", daemon=True).start()

    def _serve(self) -> None:
        while True:
            self.go.acquire()
            kernel, args = self.job
            self.job = None     # the frame's arrays are not kept alive by an idle thread
            try:
                kernel(*args)
            except BaseException as error:  # handed to the caller, which raises it
                self.error = error
            del kernel, args
            self.done.release()

    def start(self, kernel, args: tuple) -> None:
        self.job = (kernel, args)
        self.go.release()

    def finish(self) -> BaseException | None:
        """Wait for the job; its error, if it raised one."""
        self.done.acquire()
        error, self.error = self.error, None
        return error


def blocks(n: int, size: int) -> int:
    """How many blocks of `size` cover n items: the tasks of a kernel that takes them a block at a time."""
    return -(-n // size)


def thread_count() -> int:
    """The threads lanes may use: Numba's count (NUMBA_NUM_THREADS, or numba.set_num_threads once
    called), read without starting Numba's threading layer, which no lane needs."""
    parallel = getattr(numba.np.ufunc, "parallel", None)
    if parallel is not None and getattr(parallel, "_is_initialized", False):
        return numba.get_num_threads()   # set_num_threads started the layer: its count may differ
    return numba.config.NUMBA_NUM_THREADS


def lanes(n_tasks: int) -> int:
    """How many lanes to run for n_tasks: one per thread, no more than tasks, at least one.

    Asked in Python and passed to the kernel: a kernel that asked Numba
    for its thread count itself could not be cached on disk.
    """
    return max(1, min(thread_count(), n_tasks))


def lane_threads(size: int) -> list[_Lane]:
    """This thread's threads for extra lanes, at least `size` of them (the list grows, and is kept)."""
    threads = _local.__dict__.setdefault("threads", [])
    while len(threads) < size:
        threads.append(_Lane())
    return threads


_hook = None


def before_run(hook) -> None:
    """hook(kernel) is called before every run_lanes (None: no hook); compileahead.py waits there."""
    global _hook
    _hook = hook


def run_lanes(kernel, n_lanes: int, *args) -> None:
    """kernel(lane, n_lanes, *args) for every lane at once: lane 0 on this thread, the others on its
    lane threads.

    Returns when every lane has: a lane that fails never leaves the others writing into the
    caller's arrays. The error raised is lane 0's, else the first other lane's.
    """
    hook = _hook   # read once: another thread may take it away meanwhile
    if hook is not None:
        hook(kernel)   # compileahead.py: a kernel another process is compiling is waited for
    extra = lane_threads(n_lanes - 1)[:n_lanes - 1]
    for lane, thread in enumerate(extra, 1):
        thread.start(kernel, (lane, n_lanes, *args))
    try:
        kernel(0, n_lanes, *args)
    finally:
        errors = _finish(extra)
    for error in errors:
        if error is not None:
            raise error


def _finish(extra: list[_Lane]) -> list:
    try:
        return [thread.finish() for thread in extra]
    except BaseException:   # interrupted while a lane still runs: its threads are handed no more work
        _local.__dict__.pop("threads", None)
        raise
