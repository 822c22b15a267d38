"""Lanes (scanshade/lanes.py): every lane runs, every lane ends before run_lanes returns or raises,
each calling thread has its own pool, and a forked child starts afresh."""

from __future__ import annotations

import multiprocessing
import os
import threading
import time

import pytest

from scanshade import lanes


def test_every_lane_runs_once_with_its_number():
    seen = []
    lanes.run_lanes(lambda lane, n, out: out.append((lane, n)), 4, seen)
    assert sorted(seen) == [(0, 4), (1, 4), (2, 4), (3, 4)]


def test_a_failing_lane_is_raised_only_after_every_lane_has_ended():
    done = []

    def kernel(lane, n):
        if lane == 1:
            raise ValueError("lane 1")
        time.sleep(0.2 if lane == 2 else 0.0)
        done.append(lane)

    with pytest.raises(ValueError, match="lane 1"):
        lanes.run_lanes(kernel, 3)
    assert sorted(done) == [0, 2]   # lane 2, still sleeping when lane 1 failed, had finished


def test_lane_zeros_error_wins_over_the_others():
    def kernel(lane, n):
        time.sleep(0.05 * (n - lane))
        raise RuntimeError(f"lane {lane}")

    with pytest.raises(RuntimeError, match="lane 0"):
        lanes.run_lanes(kernel, 3)


def test_each_calling_thread_has_a_pool_of_its_own():
    pools = {}

    def ask(name):
        pools[name] = lanes.lane_pool(2)

    threads = [threading.Thread(target=ask, args=(name,)) for name in "ab"]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert pools["a"] is not pools["b"]
    assert lanes.lane_pool(1) is lanes.lane_pool(2)   # one thread's pool, grown once, then kept


def _child(queue):
    seen = []
    lanes.run_lanes(lambda lane, n, out: out.append(lane), 3, seen)
    queue.put(sorted(seen))


@pytest.mark.skipif(not hasattr(os, "fork"), reason="no fork on this system")
def test_a_forked_child_runs_lanes_on_threads_of_its_own():
    lanes.run_lanes(lambda lane, n: None, 3)   # the parent's pool has threads now
    context = multiprocessing.get_context("fork")
    queue = context.Queue()
    child = context.Process(target=_child, args=(queue,))
    child.start()
    child.join(timeout=30)
    assert child.exitcode == 0
    assert queue.get(timeout=1) == [0, 1, 2]


def test_the_thread_count_does_not_start_numbas_threading_layer(tmp_path):
    import subprocess
    import sys

    code = ("import numba, numba.np.ufunc.parallel as p; from scanshade.lanes import thread_count; "
            "n = thread_count(); print(n, p._is_initialized)")
    env = dict(os.environ, NUMBA_NUM_THREADS="3")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["3", "False"]

