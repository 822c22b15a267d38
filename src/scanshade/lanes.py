"""Lanes: serial kernels run side by side on threads, one per thread Numba may use.

A kernel whose first two parameters are ``lane, lanes`` is serial,
GIL-free code (``nogil=True``) that does a lane's share of the work:
every lanes-th block of a fixed size, or tasks taken from a shared
counter (raster/tasks.py). run_lanes runs all lanes at once, lane 0 on
the calling thread and the others on a pool of threads. What a block or
a task computes never depends on the lane count, so frames are the same
on any number of threads.

Why lanes and not `parallel=True`: the same work, handed out the same
way, without Numba's parallel-loop machinery, which is compiled anew for
every kernel and variant (the rasterizer compiled in 17 s as a parallel
loop of lanes, in 10 s as a lane), and a frame whose kernels are all
laned never starts Numba's threading layer (a third of a second).
"""

from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor

from numba import get_num_threads

LANE_BLOCK = 4096   # items (vertices, faces, fragments) a lane takes at a time in the simple per-item kernels

_pool_lock = threading.Lock()
_pool: list = [None, 0]   # the executor and its size


def blocks(n: int, size: int) -> int:
    """How many blocks of `size` cover n items: the tasks of a kernel that takes them a block at a time."""
    return -(-n // size)


def lanes(n_tasks: int) -> int:
    """How many lanes to run for n_tasks: one per thread Numba may use, no more than tasks, at least one.

    Asked in Python and passed to the kernel: a kernel that asked Numba
    for its thread count itself could not be cached on disk.
    """
    return max(1, min(get_num_threads(), n_tasks))


def lane_pool(size: int) -> ThreadPoolExecutor:
    """The threads extra lanes run on, grown when Numba's thread count grows."""
    with _pool_lock:
        if _pool[0] is None or _pool[1] < size:
            _pool[0], _pool[1] = ThreadPoolExecutor(max_workers=size, thread_name_prefix="scanshade-lane"), size
        return _pool[0]


def run_lanes(kernel, n_lanes: int, *args) -> None:
    """kernel(lane, n_lanes, *args) for every lane at once: lane 0 on this thread, the others on the pool."""
    pending = [lane_pool(n_lanes - 1).submit(kernel, lane, n_lanes, *args) for lane in range(1, n_lanes)]
    try:
        kernel(0, n_lanes, *args)
    finally:
        for job in pending:
            job.result()
