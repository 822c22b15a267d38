"""`scanshade batch`: failures reported and survived, resumable reruns, spawned workers."""

from __future__ import annotations

import os
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context

import numpy as np

import scanshade
from scanshade.batch.jobs import LEDGER_NAME, _start_worker, threads_per_worker
from scanshade.output import to_uint8

from .conftest import mtimes, read_png, tiny_scene


def scenes(tmp_path):
    folder = tmp_path / "scenes"
    folder.mkdir()
    good = [tiny_scene(folder / "gold.toml", "gold"), tiny_scene(folder / "chrome.toml", "chrome", x=-0.3)]
    broken = tiny_scene(folder / "broken.toml")
    broken.write_text(broken.read_text().replace("[camera]", "[camera]\nfov = 30"))   # fov_y, misspelt
    return good, broken, folder / "missing.toml"


def test_one_broken_scene_does_not_stop_the_others_and_a_rerun_renders_nothing(tmp_path, cli):
    good, broken, missing = scenes(tmp_path)
    out = tmp_path / "out"
    result = cli("batch", *good, broken, missing, "-o", out, "--jobs", "1")
    assert result.exit_code == 1
    assert "2 done, 0 skipped, 2 failed" in result.stdout
    assert f"scanshade: failed: {broken}: [camera] fov: unknown key" in result.stderr
    assert f"scanshade: failed: {missing}: (top level): cannot read the scene file" in result.stderr
    assert sorted(p.name for p in out.iterdir()) == [LEDGER_NAME, "chrome.png", "gold.png"]
    for scene in good:
        expected = to_uint8(scanshade.render(scanshade.load_scene(scene)))
        assert np.array_equal(read_png(out / f"{scene.stem}.png"), expected)

    before = mtimes(out)
    again = cli("batch", *good, broken, missing, "-o", out, "--jobs", "1")
    assert again.exit_code == 1, "still failing: the status says so"
    assert "0 done, 2 skipped, 2 failed" in again.stdout
    assert mtimes(out) == before


def test_a_newer_scene_or_other_options_are_rendered_again(tmp_path, cli):
    good, _, _ = scenes(tmp_path)
    out = tmp_path / "out"
    assert cli("batch", *good, "-o", out, "--jobs", "1").exit_code == 0
    later = time.time() + 5
    os.utime(good[0], (later, later))
    result = cli("batch", *good, "-o", out, "--jobs", "1")
    assert result.exit_code == 0 and "1 done, 1 skipped, 0 failed" in result.stdout
    result = cli("batch", *good, "-o", out, "--jobs", "1", "--shading", "flat")
    assert "2 done, 0 skipped" in result.stdout
    result = cli("batch", *good, "-o", out, "--jobs", "1", "--shading", "flat", "--force")
    assert "2 done, 0 skipped" in result.stdout


def test_two_scenes_of_one_name_are_refused(tmp_path, cli):
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir(), b.mkdir()
    result = cli("batch", tiny_scene(a / "s.toml"), tiny_scene(b / "s.toml"), "-o", tmp_path / "out")
    assert result.exit_code == 2 and "would overwrite the image of" in result.stderr


def test_two_jobs_after_an_in_process_render_match_one_job(tmp_path, cli):
    # This process has run Numba's parallel kernels: a forked worker would abort here.
    good, _, _ = scenes(tmp_path)
    scanshade.render(scanshade.load_scene(good[0]))
    one, two = tmp_path / "one", tmp_path / "two"
    assert cli("batch", *good, "-o", one, "--jobs", "1").exit_code == 0
    result = cli("batch", *good, "-o", two, "--jobs", "2")
    assert result.exit_code == 0, result.output
    assert "2 done, 0 skipped, 0 failed" in result.stdout and "(2 jobs x" in result.stdout
    for scene in good:
        name = f"{scene.stem}.png"
        assert (one / name).read_bytes() == (two / name).read_bytes()
    assert not [p for p in two.iterdir() if p.name.endswith(".tmp")], "a temporary file was left"


def test_workers_share_the_cores_and_know_it_before_numba_loads():
    assert threads_per_worker(2, cores=8) == 4
    assert threads_per_worker(3, cores=2) == 1
    assert threads_per_worker(1, cores=6) == 6
    with ProcessPoolExecutor(1, mp_context=get_context("spawn"), initializer=_start_worker,
                             initargs=(1,)) as pool:
        assert pool.submit(os.getenv, "NUMBA_NUM_THREADS").result() == "1"


def test_stepping_is_an_override_of_the_batch_and_part_of_what_is_up_to_date(tmp_path, cli):
    good, _, _ = scenes(tmp_path)
    out = tmp_path / "out"
    assert cli("batch", good[0], "-o", out, "--jobs", "1").exit_code == 0
    again = cli("batch", good[0], "-o", out, "--jobs", "1", "--stepping", "incremental-float32")
    assert again.exit_code == 0 and "1 done, 0 skipped" in again.stdout     # another way: drawn again
    expected = to_uint8(scanshade.render(scanshade.load_scene(good[0]), stepping="incremental-float32"))
    assert np.array_equal(read_png(out / "gold.png"), expected)
    same = cli("batch", good[0], "-o", out, "--jobs", "1", "--stepping", "incremental-float32")
    assert "0 done, 1 skipped" in same.stdout


def test_a_worker_ends_without_the_interpreters_teardown(tmp_path):
    # A handler registered before the worker's set-up, as Numba's are, is never reached.
    marker = tmp_path / "teardown-ran"
    worker = get_context("spawn").Process(target=_worker_then_exit, args=(str(marker),))
    worker.start()
    worker.join(60)
    assert worker.exitcode == 0
    assert not marker.exists()


def _worker_then_exit(marker: str) -> None:
    import atexit
    from pathlib import Path

    atexit.register(Path(marker).write_text, "ran")
    _start_worker(1)
