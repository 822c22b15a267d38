"""Compiling ahead: the rasterizer compiled in a second process while this one compiles the rest.

Numba compiles under one lock a process, so a first picture compiles its
kernels one after the other: the geometry's and the vertex lighting's
(about a third of the time), then the rasterizer's lane, one large
kernel (the rest). A lane's argument types do not depend on the scene:
the rasterizer hands it one type of each (raster/scanline.py:
lane_signature; raster/multisample.py: lane_signatures). So a lane can
be compiled before the frame's triangles exist, by another process: a
helper, started at the command's first compilation, compiles the lane
the frame will run (the single-sampled one in its way of stepping, or
the multisampled lane of samples, or of fragments for Phong and the
effects; or, that lane cached, the list of a transparent frame's
fragments, effects/blend.py: list_signature) into the shared disk cache, while the command compiles the
geometry's kernels on the other core. When the frame reaches the lane
(lanes.run_lanes, through a hook), it waits for the helper and loads the
lane from the cache. The first picture then waits for the longer of the
two, not their sum.

When it starts: only for a command line that asked (allow), never for
the Python API, a batch worker or the helper itself, never with one core
(the two would take turns), only when the lane is in neither this process
nor the disk cache, and only once this process compiles something else
first (a lane that is the first thing to compile is compiled here).
How long it lives: it is stopped when the command ends, and it ends by
itself when the command's process is gone (its stdin, a pipe from the
command, closes). What it writes: the lane's own cache entry and nothing
else, so the two processes never write one function's index. What it
costs: if it fails (it crashed, the cache cannot be written, the frame
asks for another lane), the frame compiles the lane itself after the
wait; the lane is the same machine code either way (the same source,
types and flags). The wait counts as compiling in --stats
(compiletime.add_wait). SCANSHADE_COMPILE_AHEAD=0 turns it off.
"""

from __future__ import annotations

import atexit
import os
import subprocess
import sys
import threading
import time

WAIT_AT_MOST = 600.0   # seconds: a lane compiles in under a minute on a slow machine
_FRESH = {"jobs": None, "job": None, "helper": None, "kernel": None, "signature": None, "delivered": 0}
_state = {"allowed": False, "listening": False, "exit_hook": False, **_FRESH}
_guard = threading.RLock()   # the state, and one waiter at a time


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:   # not on every platform
        return os.cpu_count() or 1


def allow(enabled: bool = True) -> None:
    """A command line asks for the helper (its frames may start one); with False, stop it (the
    command ends) and start no other. Never with one core, nor with SCANSHADE_COMPILE_AHEAD=0."""
    _state["allowed"] = (enabled and _cores() >= 2 and not getattr(sys, "frozen", False)
                         and os.environ.get("SCANSHADE_COMPILE_AHEAD", "1") != "0")
    if not enabled:
        stop()


def armed() -> bool:
    """Whether a frame should say what it will draw (expect): allowed, and no helper started yet."""
    return _state["allowed"] and _state["helper"] is None


def expect(scene, effects: bool, transparent: bool) -> None:
    """The frame about to be drawn (effects: whether it takes the effect passes; transparent: whether
    they list transparent fragments): its lanes, of which a helper would compile the first that
    neither this process nor the disk cache holds. Which one is found at the first compilation: a
    warm command does not even build the signatures (25 ms, Numba's typeof set-up)."""
    r = scene.render
    jobs = [_lane_job(r, effects), f"lists {r.stepping}" if transparent and r.samples == 1 else None]
    with _guard:
        _state["jobs"] = [job for job in jobs if job is not None]
    if _state["jobs"]:
        _listen()


def _lane_job(r, effects: bool) -> str | None:
    """Which lane the frame runs, as a job: "lane WAY", "samples WAY" or "fragments WAY"."""
    if r.samples > 1:   # Phong and the effects list fragments; the rest, lines too, draw samples
        return f"fragments {r.stepping}" if r.shading == "phong" or effects else f"samples {r.stepping}"
    if r.shading == "wireframe":
        return None
    # without attributes the float32 way draws with the default lane (raster/scanline.py: _lane_call)
    attributes = effects or r.shading in ("gouraud", "phong")
    return f"lane {r.stepping if attributes else 'incremental'}"


def _job(job: str):
    """(kernel, argument types) of a job; "lists WAY" is the single-sampled list of transparent
    fragments (effects/blend.py)."""
    what, stepping = job.split()
    if what == "lane":
        from scanshade.raster.scanline import lane_signature

        return lane_signature(stepping)
    if what == "lists":
        from scanshade.effects.blend import list_signature

        return list_signature(stepping)
    from scanshade.raster.multisample import lane_signatures

    return lane_signatures(stepping)[what == "fragments"]


def _missing(jobs):
    """(job, kernel, signature) of the first job whose kernel is neither here nor in the disk cache,
    or Nones. Builds signatures only: nothing here compiles."""
    for job in jobs:
        kernel, signature = _job(job)
        if not _cached(kernel, signature):
            return job, kernel, signature
    return None, None, None


def _cached(kernel, signature) -> bool:
    """Whether the kernel of this signature is loaded here or in the disk cache's index."""
    if signature in kernel.overloads:
        return True
    try:
        cache = kernel._cache
        return cache._index_key(signature, kernel.targetctx.codegen()) in cache._cache_file._load_index()
    except Exception:   # a cache Numba lays out otherwise: as if missing, so a helper may start
        return False


def _listen() -> None:
    if _state["listening"]:
        return
    from numba.core import event

    class _FirstCompile(event.Listener):
        def on_start(self, ev):
            try:
                _start(ev.data.get("dispatcher"))
            except Exception:   # no helper then: the frame compiles everything itself, as without
                _state["allowed"] = False

        def on_end(self, ev):
            pass

    event.register("numba:compile", _FirstCompile())
    _state["listening"] = True


def _start(compiling) -> None:
    """Start the helper (once a command) when this process first compiles with a job expected,
    unless what it compiles is the lane itself. Runs inside a compilation: nothing here compiles."""
    with _guard:
        if not _state["jobs"] or _state["helper"] is not None or not _state["allowed"]:
            return
        job, kernel, signature = _missing(_state["jobs"])
        _state["jobs"] = None   # decided, for this command
        if job is None or compiling is kernel:
            return
        from scanshade import lanes   # here: importing this module imports no Numba (a command's --help)

        package_parent = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
        code = (f"import sys; sys.path.append({package_parent!r}); "
                f"from scanshade.compileahead import helper_main; helper_main({job!r})")
        # -P: not the current folder first on the helper's path, as a console script's
        command = [sys.executable, *subprocess._args_from_interpreter_flags(), "-P", "-c", code]
        helper = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                  stderr=subprocess.DEVNULL)
        _state.update(helper=helper, job=job, kernel=kernel, signature=signature)
        lanes.before_run(wait_for)
        if not _state["exit_hook"]:
            atexit.register(stop)   # however the command ends
            _state["exit_hook"] = True


def wait_for(kernel) -> None:
    """Before a lane kernel runs: if the helper is compiling it, wait for the helper to finish."""
    if kernel is not _state["kernel"]:
        return
    with _guard:   # a second thread that runs the lane waits for the first one's wait
        helper = _state["helper"]
        if kernel is not _state["kernel"] or helper is None:
            return
        from scanshade import compiletime

        start = time.perf_counter()
        try:
            helper.wait(timeout=WAIT_AT_MOST)
        except subprocess.TimeoutExpired:   # stuck, as no compilation of a lane is: compiled here instead
            helper.kill()
            helper.wait()
        delivered = int(helper.returncode == 0 and _cached(kernel, _state["signature"]))
        compiletime.add_wait(start, time.perf_counter(), delivered)
        _state["kernel"], _state["delivered"] = None, delivered


def delivered() -> int:
    """Kernels this command loaded from its helper's compilation (0 or 1): what --stats says."""
    return _state["delivered"]


def stop() -> None:
    """Stop a helper still running (a cache entry is written whole or not at all) and forget it."""
    with _guard:
        helper = _state["helper"]
        _state.update(_FRESH)
    if helper is None:
        return
    from scanshade import lanes

    lanes.before_run(None)
    if helper.poll() is None:
        helper.terminate()
        helper.wait()
    helper.stdin.close()


def helper_main(job: str) -> None:
    """The helper process: the job's lane compiled into the cache, its own entry alone; it ends
    when it is done, or when the command's end of its stdin closes."""
    import gc

    from numba.core import caching

    threading.Thread(target=_end_with_the_command, daemon=True).start()
    gc.disable()   # a process of one compilation: nothing to collect
    # os._exit either way: the entry is written, and the interpreter's teardown would only delay the
    # command (and cannot take stdin's lock from the thread that reads it)
    try:
        kernel, signature = _job(job)
        save = caching.Cache.save_overload

        def save_the_lane_only(cache, sig, data):
            if cache is kernel._cache:
                save(cache, sig, data)

        caching.Cache.save_overload = save_the_lane_only
        kernel.compile(signature)
    except BaseException:
        os._exit(1)
    os._exit(0)


def _end_with_the_command() -> None:
    sys.stdin.buffer.read()   # returns when the command closes the pipe, or its process is gone
    os._exit(1)
