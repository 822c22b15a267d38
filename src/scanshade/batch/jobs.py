"""The job list of a batch, what is already done, and the engines that render the rest.

A job is a loaded scene (validated in the parent, so a broken scene is
reported without being shipped anywhere), the render overrides, and the
file the image goes to. Workers only render and encode; the parent writes
every file, atomically, so a cluster needs no shared file system for its
results and an interrupted batch never leaves half a PNG behind.

Resumable: an output is up to date when it exists, is newer than each of
its inputs (scene, sweep and mesh files), and the ledger in its folder
records the digest of the job that wrote it. The digest covers the scene's
values and the overrides, so changing --size or a sweep's values redoes
the images even when no file is newer.

Engines, picked by ``Batch.run``:

- one job: this process (Numba's kernels already use every core);
- N jobs: a process pool started with ``spawn``. Never ``fork``: the
  parent's lanes run on a pool of threads a forked child would inherit
  broken (and Numba's OpenMP layer aborts a fork of a process that ran a
  parallel loop). Each worker sets NUMBA_NUM_THREADS to
  max(1, cores // N) before Numba is imported, so the pool never runs
  more threads than cores;
- a Dask distributed scheduler address: the same tasks on a cluster.

While the workers start, the parent renders a miniature (8x8 pixels, a
few triangles) of every distinct lighting setup in the batch, which
compiles each kernel variant the batch needs into Numba's on-disk cache;
workers wait for it, then load the kernels instead of compiling them: once
each, not once per image. A warm-up that finds the cache as an earlier
one of the same miniatures left it is skipped (warmth.py).
"""

from __future__ import annotations

import atexit
import dataclasses
import hashlib
import json
import os
import sys
import time
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Callable, Iterator, Sequence

from scanshade.version import __version__
from scanshade.errors import ScanshadeError, warnings_as_lines

LEDGER_NAME = ".scanshade-batch.json"
CONNECT_TIMEOUT = 10.0   # seconds to reach a Dask scheduler


def write_atomic(path: Path, data: bytes) -> None:
    # Imported here: output.py loads NumPy, and `scanshade --help` should not wait for it.
    from scanshade.output import write_atomic as write

    write(path, data)


class BatchError(ScanshadeError):
    """The batch cannot start at all (no cluster to reach, no Dask installed)."""


def cpu_count() -> int:
    """The cores this process may run on (an affinity mask or a container limit counts)."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


def threads_per_worker(workers: int, cores: int | None = None) -> int:
    """Numba threads for each of ``workers`` processes: jobs x threads <= cores."""
    return max(1, (cores or cpu_count()) // max(1, workers))


def scene_inputs(scene) -> tuple[Path, ...]:
    """The files besides the scene file that decide its picture: its mesh files, what they read
    beside themselves (an .mtl, images, a glTF's buffers), and its textures."""
    from scanshade.geometry.companions import companion_files

    found = []
    for obj in scene.objects:
        if obj.mesh.path is not None and obj.mesh.held is None:
            found += [obj.mesh.path, *companion_files(obj.mesh.path)]
        if obj.texture:
            found.append(Path(obj.texture))
    return tuple(dict.fromkeys(found))


def overrides(**keys) -> tuple:
    """The (keyword, value) pairs of the keys given (not None), in a fixed order: a job's overrides."""
    return tuple(sorted((key, value) for key, value in keys.items() if value is not None))


@dataclass(frozen=True)
class Task:
    """What a worker needs to make one image: picklable, and small."""

    scene: object
    overrides: tuple    # (keyword, value) pairs for pipeline.render: shading, specular, stepping, size
    suffix: str


@dataclass(frozen=True)
class Job:
    """One image of a batch. ``error`` set: the job fails without being rendered."""

    name: str
    output: Path
    scene: object = None
    overrides: tuple = ()   # (keyword, value) pairs for pipeline.render (the commands' --size, --shading, ...)
    inputs: tuple[Path, ...] = ()
    error: str | None = None

    @cached_property
    def digest(self) -> str:
        # The scene's path only names it in messages; moving a folder redoes nothing.
        scene = dataclasses.replace(self.scene, path=None) if self.scene is not None else None
        text = repr((__version__, scene, self.overrides, self.output.suffix.lower()))
        return hashlib.sha256(text.encode()).hexdigest()[:32]

    def task(self) -> Task:
        return Task(self.scene, self.overrides, self.output.suffix.lower())


# --- resumability -------------------------------------------------------------

class Ledger:
    """The digest of the job behind each output of one folder, in a small JSON file.

    Written atomically, at most every couple of seconds while a batch runs
    and once at its end, so an interrupted batch keeps what it finished.
    """

    FLUSH_EVERY = 2.0

    def __init__(self, folder: Path):
        self.path = Path(folder) / LEDGER_NAME
        self._digests = self._read()
        self._dirty = False
        self._flushed = time.monotonic()

    def _read(self) -> dict[str, str]:
        try:
            data = json.loads(self.path.read_text("utf-8"))
            return {str(k): str(v) for k, v in data["outputs"].items()}
        except (OSError, ValueError, KeyError, TypeError, AttributeError):
            return {}   # no ledger, or a damaged one: everything is redone once

    def fresh(self, output: Path, digest: str, inputs: Sequence[Path]) -> bool:
        """The output exists, is newer than every input and was made by this digest."""
        if self._digests.get(output.name) != digest:
            return False
        try:
            made = output.stat().st_mtime_ns
            return all(Path(p).stat().st_mtime_ns <= made for p in inputs)
        except OSError:
            return False

    def record(self, output: Path, digest: str | None) -> None:
        """Note the digest behind a written output, or None for one no longer up to date."""
        if self._digests.get(output.name) == digest:
            return
        if digest is None:
            del self._digests[output.name]
        else:
            self._digests[output.name] = digest
        self._dirty = True
        if time.monotonic() - self._flushed > self.FLUSH_EVERY:
            self.flush()

    def flush(self) -> None:
        if not self._dirty:
            return
        data = {"version": 1, "outputs": dict(sorted(self._digests.items()))}
        write_atomic(self.path, json.dumps(data, indent=1).encode())
        self._dirty, self._flushed = False, time.monotonic()


# --- the work of a worker -----------------------------------------------------

WARM_LIMIT = 64   # distinct warm-up scenes at most; a rarer variant compiles where it is first used


def _miniature(scene):
    """The scene at 8x8 with each object a 24-triangle sphere at the camera's target.

    The kernels specialize on the lighting (lights, materials, light model,
    modes), never on geometry or size, so a miniature compiles the same
    variants as the full scene for the price of a few pixels.
    """
    from scanshade.scene.model import MeshSource

    cam = scene.camera
    radius = 0.25 * max(sum((e - t) ** 2 for e, t in zip(cam.eye, cam.target)) ** 0.5, 1e-3)
    mesh = MeshSource("sphere", params=(("radius", radius), ("slices", 6), ("stacks", 3)))
    objects = tuple(dataclasses.replace(o, mesh=mesh, translate=cam.target, rotate=(0.0, 0.0, 0.0),
                                        scale=(1.0, 1.0, 1.0)) for o in scene.objects)
    return dataclasses.replace(scene, objects=objects, path=None,
                               render=dataclasses.replace(scene.render, width=8, height=8))


def warm_tasks(jobs: Sequence[Job]) -> list[Task]:
    """One miniature per distinct lighting setup among the jobs, in job order."""
    tasks: dict[str, Task] = {}
    for job in jobs:
        task = Task(_miniature(job.scene), tuple(o for o in job.overrides if o[0] != "size"), ".npy")
        tasks.setdefault(repr(task), task)
        if len(tasks) >= WARM_LIMIT:
            break
    return list(tasks.values())


def warm(tasks: Sequence[Task]) -> bool:
    """Render the miniatures: every kernel they need is compiled, or loaded from the disk cache.

    Skipped when an earlier warm-up of the same miniatures left the cache as it is now
    (warmth.py); returns whether it rendered.
    """
    from .warmth import known_warm, remember_warm

    if not tasks or known_warm(tasks):
        return False
    for task in tasks:
        render_task(task)
    remember_warm(tasks)
    return True


def _limit_threads(threads: int) -> None:
    import numba

    numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))


def render_task(task: Task, threads: int | None = None) -> tuple[bool, bytes | str]:
    """(True, the encoded image) or (False, why not); never raises for a bad scene."""
    try:
        if threads is not None:
            _limit_threads(threads)
        from scanshade.output import encode
        from scanshade.pipeline import render

        image = render(task.scene, **dict(task.overrides))
        return True, encode(image, task.suffix, task.scene.render.background)
    except ScanshadeError as error:
        return False, str(error)
    except Exception as error:   # a worker reports, it does not die: the others go on
        return False, f"{type(error).__name__}: {error}"


def _start_worker(threads: int, warmed=None, mesh_files: bool = False) -> None:
    """Pool initializer: the thread count, before Numba loads; then the imports every image needs,
    while the parent warms the kernel cache; then wait until it has (``warmed``, an Event), so
    that no two processes compile one kernel."""
    import signal

    # Ctrl-C is the parent's to handle: it cancels what is queued and keeps what is done.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    os.environ["NUMBA_NUM_THREADS"] = str(threads)
    _limit_threads(threads)   # also right when something imported Numba before us
    warnings_as_lines()
    import scanshade.output  # noqa: F401
    import scanshade.pipeline  # noqa: F401

    # Registered after Numba's own handlers, so it runs first: a worker writes no file, and the
    # interpreter's teardown with Numba loaded (0.2 to 0.3 s) would only delay the batch's end.
    atexit.register(_end_worker)
    if mesh_files:
        import trimesh  # noqa: F401
    if warmed is not None:
        warmed.wait()


def _end_worker() -> None:
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)


def _dask_task(task: Task) -> tuple[bool, bytes | str]:
    # A Dask worker runs `nthreads` tasks at once; the cores are shared between them.
    # Numba's thread count is per calling thread, so it is set in every task.
    from distributed import get_worker

    try:
        nthreads = get_worker().state.nthreads
    except (ValueError, AttributeError):
        nthreads = 1
    return render_task(task, threads_per_worker(nthreads))


# --- engines: each yields (index into the job list, ok, bytes or reason) as images complete

Outcome = tuple[int, bool, "bytes | str"]


def _run_here(todo: Sequence[Job]) -> Iterator[Outcome]:
    for i, job in enumerate(todo):
        yield (i, *render_task(job.task()))


def _future_outcome(future) -> tuple[bool, bytes | str]:
    from concurrent.futures.process import BrokenProcessPool

    try:
        return future.result()
    except BrokenProcessPool:
        return False, "a worker process died (out of memory, or killed)"
    except Exception as error:
        return False, f"{type(error).__name__}: {error}"


def _run_pool(todo: Sequence[Job], workers: int) -> Iterator[Outcome]:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    context = multiprocessing.get_context("spawn")
    warmed = context.Event()
    mesh_files = any(obj.mesh.path is not None for job in todo for obj in job.scene.objects)
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=_start_worker,
                               initargs=(threads_per_worker(workers), warmed, mesh_files))
    try:
        # The workers start and import while this process fills the disk cache; they render
        # once it is full, so that they only load the kernels. The largest inputs go first, so
        # that no long image is left for the end while the other workers wait.
        order = sorted(range(len(todo)), key=lambda i: -_input_bytes(todo[i]))
        futures = {pool.submit(render_task, todo[i].task()): i for i in order}
        try:
            warm(warm_tasks(todo))   # at once when the cache is as an earlier warm-up left it
        finally:
            warmed.set()
        for future in as_completed(futures):
            yield (futures[future], *_future_outcome(future))
    finally:
        # Also on Ctrl-C or an early close: queued images are dropped, not rendered.
        pool.shutdown(wait=True, cancel_futures=True)


def _input_bytes(job: Job) -> int:
    """The size of a job's input files: how long its image takes, roughly."""
    total = 0
    for path in job.inputs:
        try:
            total += Path(path).stat().st_size
        except OSError:
            pass
    return total


def _connect(address: str):
    try:
        from distributed import Client
    except ImportError:
        raise BatchError("--scheduler needs Dask's distributed scheduler: "
                         "pip install 'scanshade[cluster]'") from None
    try:
        return Client(address, timeout=CONNECT_TIMEOUT, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as error:
        raise BatchError(f"cannot reach the Dask scheduler at {address}: {error}") from None


def _run_dask(todo: Sequence[Job], address: str) -> Iterator[Outcome]:
    from distributed import as_completed as dask_completed

    client = _connect(address)
    try:
        # This machine's disk cache, for workers that share it; a worker elsewhere compiles
        # each variant once, at its first use, and keeps it for the rest of the batch.
        warm(warm_tasks(todo))
        futures = client.map(_dask_task, [job.task() for job in todo], pure=False)
        index = {future.key: i for i, future in enumerate(futures)}
        for future in dask_completed(futures, loop=client.loop):
            yield (index[future.key], *_future_outcome(future))
    finally:
        client.close()


# --- the batch ----------------------------------------------------------------

@dataclass
class Summary:
    """What a batch did; ``failed`` holds (job, reason) pairs."""

    done: list[Job] = field(default_factory=list)
    skipped: list[Job] = field(default_factory=list)
    failed: list[tuple[Job, str]] = field(default_factory=list)
    seconds: float = 0.0
    engine: str = ""

    @property
    def failed_outputs(self) -> set[Path]:
        return {job.output for job, _ in self.failed}

    @property
    def done_outputs(self) -> set[Path]:
        return {job.output for job in self.done}


class Batch:
    """Jobs sorted into failed-already, up to date, and to render; ``run`` renders the last."""

    def __init__(self, jobs: Sequence[Job], *, force: bool = False):
        self.jobs = list(jobs)
        self.ledgers: dict[Path, Ledger] = {}
        self.todo: list[Job] = []
        self.summary = Summary()
        for job in self.jobs:
            ledger = self.ledger(job.output.parent)
            if job.error is not None:
                self.summary.failed.append((job, job.error))
            elif not force and ledger.fresh(job.output, job.digest, job.inputs):
                self.summary.skipped.append(job)
            else:
                self.todo.append(job)

    def ledger(self, folder: Path) -> Ledger:
        if folder not in self.ledgers:
            self.ledgers[folder] = Ledger(folder)
        return self.ledgers[folder]

    def _engine(self, workers: int | None, scheduler: str | None) -> Iterator[Outcome]:
        if not self.todo:
            return iter(())
        if scheduler:
            self.summary.engine = f"Dask scheduler {scheduler}"
            return _run_dask(self.todo, scheduler)
        n = max(1, min(workers or cpu_count(), len(self.todo)))
        if n == 1:
            self.summary.engine = "1 job"
            return _run_here(self.todo)
        threads = threads_per_worker(n)
        self.summary.engine = f"{n} jobs x {threads} thread{'s' if threads > 1 else ''}"
        return _run_pool(self.todo, n)

    def _finish(self, job: Job, ok: bool, data) -> tuple[bool, str]:
        if ok:
            try:
                job.output.parent.mkdir(parents=True, exist_ok=True)   # a folder of models keeps its tree
                write_atomic(job.output, data)
            except OSError as error:
                ok, data = False, f"cannot write {job.output}: {error.strerror or error}"
        self.ledger(job.output.parent).record(job.output, job.digest if ok else None)
        if ok:
            self.summary.done.append(job)
            return True, ""
        self.summary.failed.append((job, data))
        return False, data

    def run(self, *, workers: int | None = None, scheduler: str | None = None,
            progress: Callable[[Job, bool], None] | None = None) -> Summary:
        """Render what is to do; ``progress(job, ok)`` after each image. Raises BatchError only."""
        start = time.perf_counter()
        for job, _ in self.summary.failed:   # an old picture of a now broken scene is not up to date
            self.ledger(job.output.parent).record(job.output, None)
        try:
            for index, ok, data in self._engine(workers, scheduler):
                job = self.todo[index]
                ok, _ = self._finish(job, ok, data)
                if progress is not None:
                    progress(job, ok)
        finally:
            for ledger in self.ledgers.values():
                ledger.flush()
            self.summary.seconds = time.perf_counter() - start
        return self.summary
