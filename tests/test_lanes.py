"""Lanes (scanshade/lanes.py): every lane runs, every lane ends before run_lanes returns or raises,
each calling thread has lane threads of its own, an idle lane thread holds none of a frame's arrays,
and a forked child starts afresh."""

from __future__ import annotations

import multiprocessing
import os
import threading
import time
import weakref

import numpy as np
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


def test_each_calling_thread_has_lane_threads_of_its_own():
    threads = {}

    def ask(name):
        threads[name] = lanes.lane_threads(2)

    callers = [threading.Thread(target=ask, args=(name,)) for name in "ab"]
    for t in callers:
        t.start()
    for t in callers:
        t.join()
    assert threads["a"] is not threads["b"]
    assert len(threads["a"]) == 2
    assert lanes.lane_threads(1) is lanes.lane_threads(2)   # one thread's list, grown once, then kept
    assert len(lanes.lane_threads(1)) >= 2


def test_a_lane_thread_keeps_no_array_of_the_frame_alive():
    frame = np.zeros(4)
    lanes.run_lanes(lambda lane, n, out: out.__setitem__(lane, lane + 1), 2, frame)
    assert frame.tolist() == [1.0, 2.0, 0.0, 0.0]
    gone = weakref.ref(frame)
    del frame
    assert gone() is None


def test_lanes_interrupted_while_waiting_get_fresh_threads():
    class Interrupted:
        def finish(self):
            raise KeyboardInterrupt

    before = lanes.lane_threads(1)
    with pytest.raises(KeyboardInterrupt):
        lanes._finish([Interrupted()])
    after = lanes.lane_threads(1)
    assert after is not before   # a lane that may still run is handed no more work
    seen = []
    lanes.run_lanes(lambda lane, n, out: out.append(lane), 2, seen)
    assert sorted(seen) == [0, 1]


def _child(queue):
    seen = []
    lanes.run_lanes(lambda lane, n, out: out.append(lane), 3, seen)
    queue.put(sorted(seen))


@pytest.mark.skipif(not hasattr(os, "fork"), reason="no fork on this system")
def test_a_forked_child_runs_lanes_on_threads_of_its_own():
    lanes.run_lanes(lambda lane, n: None, 3)   # the parent has lane threads now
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

