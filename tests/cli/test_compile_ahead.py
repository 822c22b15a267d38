"""The rasterizer compiled ahead in a second process while a first command compiles the rest
(scanshade/compileahead.py): the signature it compiles is the one the frame runs, the command loads
it from the cache, and the helper never outlives the command."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

import scanshade
from scanshade import compileahead, compiletime
from scanshade.compiletime import ANNOUNCEMENT
from scanshade.effects.blend import collect_fragments, list_signature
from scanshade.raster.multisample import lane_signatures, ms_bands, ms_fragment_bands, multisample_fragments, rasterize_ms
from scanshade.raster.scanline import (lane_signature, list_bands, list_bands_f32, rasterize, raster_lane,
                                       raster_lane_f32)
from scanshade.scene.load import scene_from_dict

_CUBE = '[render]\nshading = "gouraud"\nwidth = 40\nheight = 30\n[[light]]\n[[object]]\nmesh = "cube"\n'


def _triangle():
    """One triangle over a 6x4 frame: snapped coordinates (raster/edges.py) of a few pixels."""
    xs, ys = np.array([0, 1280, 256]), np.array([0, 256, 1024])
    return xs, ys, np.zeros(3), np.ones(3), np.eye(3), np.array([[0, 1, 2]]), np.zeros(1, np.int32)


@pytest.mark.parametrize("stepping, kernel", [("incremental", raster_lane), ("anchored", raster_lane),
                                              ("incremental-float32", raster_lane_f32)])
def test_the_signature_compiled_ahead_is_the_one_a_frame_runs(stepping, kernel):
    rasterize(*_triangle(), width=6, height=4, stepping=stepping)
    ahead, signature = lane_signature(stepping)
    assert ahead is kernel
    assert signature in kernel.signatures   # rasterize called the kernel with exactly these types
    # the Phong frame's planes and a frame drawn into a caller's buffers: the same types, no new one
    known = set(kernel.signatures)
    rasterize(*_triangle(), width=6, height=4, stepping=stepping, planar=True, clear_attrs=None,
              depth=np.empty((4, 6), np.float32), id_buf=np.empty((4, 6), np.int32))
    assert set(kernel.signatures) == known


@pytest.mark.parametrize("stepping", ["incremental", "anchored"])
def test_the_multisampled_signatures_compiled_ahead_are_the_ones_a_frame_runs(stepping):
    color = np.zeros((4, 6, 3), np.float32)
    rasterize_ms(*_triangle(), samples=4, color=color, background=(0, 0, 0), stepping=stepping)
    multisample_fragments(*_triangle(), samples=16, width=6, height=4, stepping=stepping)
    (samples, drawn), (fragments, listed) = lane_signatures(stepping)
    assert samples is ms_bands and fragments is ms_fragment_bands
    assert drawn in ms_bands.signatures and listed in ms_fragment_bands.signatures
    # a coverage buffer, and hidden-line's offsets: the same types, no new one
    known = set(ms_bands.signatures)
    rasterize_ms(*_triangle(), samples=4, color=color, background=(0, 0, 0), stepping=stepping,
                 cover=np.zeros((4, 6), np.float32), offsets=np.ones(1))
    assert set(ms_bands.signatures) == known


@pytest.mark.parametrize("stepping, kernel", [("incremental", list_bands), ("incremental-float32", list_bands_f32)])
def test_the_list_signature_compiled_ahead_is_the_one_a_transparent_frame_runs(stepping, kernel):
    collect_fragments(*_triangle(), np.ones((4, 6), np.float32), stepping=stepping)
    ahead, signature = list_signature(stepping)
    assert ahead is kernel and signature in kernel.signatures


def test_a_transparent_frame_whose_lane_is_cached_has_its_list_compiled_ahead(monkeypatch):
    monkeypatch.setattr(compileahead, "_listen", lambda: None)
    cube = scene_from_dict({"object": [{"mesh": "cube"}]}, "c.toml", ".")
    compileahead.expect(cube, True, True)
    assert compileahead._state["jobs"] == ["lane incremental", "lists incremental"]
    compileahead.expect(cube, True, False)       # opaque effects: only the lane
    assert compileahead._state["jobs"] == ["lane incremental"]
    rasterize(*_triangle(), width=6, height=4)   # the lane is loaded here; pretend the list is not
    cached = compileahead._cached
    monkeypatch.setattr(compileahead, "_cached", lambda k, s: k is not list_bands and cached(k, s))
    assert compileahead._missing(["lane incremental", "lists incremental"])[:2] == ("lists incremental", list_bands)
    assert compileahead._missing(["lane incremental"])[:2] == (None, None)
    compileahead.allow(False)


def test_the_helper_is_started_only_where_it_can_help(monkeypatch):
    monkeypatch.setenv("SCANSHADE_COMPILE_AHEAD", "0")
    compileahead.allow()
    assert not compileahead.armed()
    monkeypatch.delenv("SCANSHADE_COMPILE_AHEAD")
    monkeypatch.setattr(compileahead, "_cores", lambda: 1)   # one core: the two would only take turns
    compileahead.allow()
    assert not compileahead.armed()
    monkeypatch.setattr(compileahead, "_cores", lambda: 2)
    compileahead.allow()
    try:
        assert compileahead.armed()
        rasterize(*_triangle(), width=6, height=4)   # the lane is loaded in this process now
        compileahead.expect(scene_from_dict({"object": [{"mesh": "cube"}]}, "c.toml", "."), False, False)
        compileahead._start(None)                    # a compilation starts: nothing to compile ahead
        assert compileahead._state["helper"] is None and compileahead._state["jobs"] is None
    finally:
        compileahead.allow(False)
    assert not compileahead.armed() and compileahead._state["job"] is None


def _render(**keys):
    return scene_from_dict({"render": keys, "object": [{"mesh": "cube"}]}, "c.toml", ".").render


def test_the_lane_a_frame_will_run_is_the_one_compiled_ahead():
    job = compileahead._lane_job
    assert job(_render(shading="wireframe"), False) is None              # lines alone
    assert job(_render(shading="gouraud", stepping="anchored"), False) == "lane anchored"
    assert job(_render(shading="hidden-line", stepping="anchored"), False) == "lane incremental"   # one lane
    assert job(_render(shading="gouraud", stepping="incremental-float32"), False) == "lane incremental-float32"
    # no attributes: the float32 way draws with the default lane
    assert job(_render(shading="flat", stepping="incremental-float32"), False) == "lane incremental"
    assert job(_render(shading="flat", stepping="incremental-float32"), True) == "lane incremental-float32"
    assert job(_render(samples=4), False) == "samples incremental"
    assert job(_render(samples=4, shading="wireframe"), False) == "samples incremental"
    assert job(_render(samples=4, shading="phong"), False) == "fragments incremental"
    assert job(_render(samples=4, shading="flat"), True) == "fragments incremental"   # the effect passes


def _helper_for(job, monkeypatch, kernel=raster_lane):
    signature = lane_signature("incremental")[1]
    monkeypatch.setattr(compileahead, "_missing", lambda jobs: (jobs[0], kernel, signature))   # as if not cached
    compileahead._state.update(allowed=True, jobs=[job])
    compileahead._start(None)
    assert compileahead._state["job"] == job
    return compileahead._state["helper"]


def test_the_frame_waits_for_the_helper_and_counts_the_wait_as_compiling(monkeypatch):
    # the cache holds the lane already (the tests above compiled it): the helper finds it and ends
    compiletime.watch()
    try:
        helper = _helper_for("lane incremental", monkeypatch)
        assert helper is not None
        before = compiletime.between(0.0, float("inf")).compilations
        compileahead.wait_for(raster_lane_f32)       # not the helper's kernel: no wait
        assert helper.poll() is None or helper.returncode == 0
        compileahead.wait_for(raster_lane)
        assert helper.returncode == 0                # the helper compiled or found the lane
        assert compileahead.delivered() == 1
        assert compiletime.between(0.0, float("inf")).compilations == before + 1
    finally:
        compileahead.allow(False)
    assert compileahead.delivered() == 0


def test_a_helper_that_fails_delivers_nothing_and_the_frame_goes_on(monkeypatch):
    compiletime.watch()
    try:
        helper = _helper_for("lane no-such-way", monkeypatch)   # the helper's lane_signature raises
        before = compiletime.between(0.0, float("inf")).compilations
        compileahead.wait_for(raster_lane)
        assert helper.returncode == 1
        assert compileahead.delivered() == 0
        assert compiletime.between(0.0, float("inf")).compilations == before   # nothing compiled there
        assert rasterize(*_triangle(), width=6, height=4)[3] > 0                # the frame draws
    finally:
        compileahead.allow(False)


def test_a_helper_still_compiling_is_stopped_when_the_command_ends(monkeypatch):
    helper = _helper_for("lane incremental", monkeypatch)
    compileahead.allow(False)                        # at once: it is still importing
    assert helper.returncode is not None and helper.returncode != 0


def test_a_helper_ends_by_itself_when_its_command_is_gone(tmp_path):
    # an empty cache: the lane would take seconds to compile; stdin closed from the start, as when
    # the command's process has died, the helper ends at once and writes nothing
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    code = "from scanshade.compileahead import helper_main; helper_main('lane incremental')"
    done = subprocess.run([sys.executable, "-c", code], stdin=subprocess.DEVNULL, env=env, capture_output=True,
                          timeout=120)
    assert done.returncode == 1, done.stderr
    assert not list((tmp_path / "cache").rglob("*.nbi"))


def test_a_first_command_loads_the_lane_its_helper_compiled(tmp_path):
    # an empty kernel cache of its own: the command compiles the geometry's kernels while its
    # helper compiles the lane; the frame loads the lane from the cache, and is the frame the
    # tests' own process draws
    (tmp_path / "cube.toml").write_text(_CUBE)
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    env.pop("SCANSHADE_COMPILE_AHEAD", None)
    done = subprocess.run([sys.executable, "-m", "scanshade", "render", str(tmp_path / "cube.toml"),
                           "-o", str(tmp_path / "cube.npy"), "--stats"], capture_output=True, text=True, env=env)
    assert done.returncode == 0, done.stderr
    assert done.stderr.splitlines() == [ANNOUNCEMENT]   # the helper says nothing
    kernels = [line for line in done.stdout.splitlines() if line.split()[0] == "kernels"]
    ahead = ", 1 of them in a second process)" in kernels[0]
    assert len(kernels) == 1 and ahead == (compileahead._cores() >= 2), done.stdout   # never on one core
    here = scanshade.render(scene_from_dict({"render": {"shading": "gouraud", "width": 40, "height": 30},
                                             "light": [{}], "object": [{"mesh": "cube"}]}, "cube.toml", "."))
    np.testing.assert_array_equal(np.load(tmp_path / "cube.npy"), here)
    assert here.max() > 0.1
