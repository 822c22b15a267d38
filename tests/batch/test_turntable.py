"""`scanshade render --turntable N`: the eye orbits the target about up; an endless animated GIF."""

from __future__ import annotations

import math

import imageio.v3 as iio
import numpy as np
import pytest

import scanshade
from scanshade.batch.turntable import frame_scenes, has_mp4, orbit
from scanshade.output import to_uint8

from .conftest import tiny_scene


def test_orbit_turns_right_handed_about_up_through_the_target():
    assert orbit((0.0, 0.0, 5.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 90.0) == pytest.approx((5.0, 0.0, 0.0), abs=1e-12)
    # About a tilted up axis through an offset target: distance to the target and height along up are kept.
    eye, target, up = (1.0, 2.0, 6.0), (1.0, 0.5, 1.0), (0.0, 1.0, 0.2)
    k = np.array(up) / np.linalg.norm(up)
    for angle in (37.0, 180.0, 300.0):
        moved = np.array(orbit(eye, target, up, angle)) - target
        start = np.array(eye) - target
        assert np.linalg.norm(moved) == pytest.approx(np.linalg.norm(start))
        assert moved @ k == pytest.approx(start @ k)
        flat_a, flat_b = start - (start @ k) * k, moved - (moved @ k) * k
        cos = flat_a @ flat_b / (np.linalg.norm(flat_a) * np.linalg.norm(flat_b))
        assert cos == pytest.approx(math.cos(math.radians(angle)))


def test_frame_zero_is_the_scene_and_the_steps_are_equal(tmp_path):
    scene = scanshade.load_scene(tiny_scene(tmp_path / "s.toml"))
    frames = frame_scenes(scene, 8)
    assert frames[0] == scene
    assert frames[2].camera.eye == pytest.approx(orbit(scene.camera.eye, scene.camera.target, scene.camera.up, 90.0))
    assert all(f.camera.up == scene.camera.up and f.lights == scene.lights for f in frames)


def test_a_gif_of_n_frames_that_loops_forever(tmp_path, cli):
    path = tiny_scene(tmp_path / "s.toml", x=0.6)
    out = tmp_path / "spin.gif"
    result = cli("render", path, "--turntable", 4, "--size", "32x24", "-o", out)
    assert result.exit_code == 0, result.output
    frames = iio.imread(out, index=None)
    assert frames.shape == (4, 24, 32, 3)
    assert iio.immeta(out)["loop"] == 0
    scene = scanshade.load_scene(path)
    for frame, turned in zip(frames, frame_scenes(scene, 4)):
        expected = to_uint8(scanshade.render(turned, size=(32, 24))).astype(int)
        assert np.abs(frame.astype(int) - expected).mean() < 2.0   # GIF's palette, nothing else
    assert not np.array_equal(frames[0], frames[1]), "the camera did not move"


def test_a_turntable_needs_an_animation_format(tmp_path, cli):
    path = tiny_scene(tmp_path / "s.toml")
    result = cli("render", path, "--turntable", 3, "-o", tmp_path / "spin.png")
    assert result.exit_code == 2
    assert "a turntable is an animation: expected .gif or .mp4" in result.stderr


def test_mp4_without_the_ffmpeg_plugin_says_what_to_install(tmp_path, cli, monkeypatch):
    import importlib.util

    real_find_spec = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "imageio_ffmpeg" else real_find_spec(name, *a))
    result = cli("render", tiny_scene(tmp_path / "s.toml"), "--turntable", 3, "-o", tmp_path / "spin.mp4")
    assert result.exit_code == 2 and "pip install imageio[ffmpeg]" in result.stderr


@pytest.mark.skipif(not has_mp4(), reason="MP4 needs imageio's ffmpeg plugin: pip install imageio[ffmpeg]")
def test_mp4_with_the_ffmpeg_plugin(tmp_path, cli):
    out = tmp_path / "spin.mp4"
    result = cli("render", tiny_scene(tmp_path / "s.toml"), "--turntable", 3, "--size", "33x25", "-o", out)
    assert result.exit_code == 0, result.output
    # H.264 needs even sides: odd ones gain a repeated last row and column.
    assert iio.imread(out, index=None, plugin="FFMPEG").shape == (3, 26, 34, 3)
