"""Turntables: the camera orbiting its target, as an animated GIF (or an MP4).

Frame k of N moves the eye about the axis through the target along the
camera's up vector by 360 k / N degrees (right-handed: counter-clockwise
seen from above), keeping its distance and height; the up vector and the
lights stay where they are, so the object turns under a fixed lighting
as on a real turntable. Frame 0 is the scene's own view. The GIF loops
forever; MP4 needs imageio's ffmpeg plugin (``pip install imageio[ffmpeg]``).
"""

from __future__ import annotations

import dataclasses
import importlib.util
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

FPS = 25
FORMATS = (".gif", ".mp4")


def orbit(eye, target, up, angle_deg: float) -> tuple[float, float, float]:
    """The eye rotated by angle_deg about the line through target along up (Rodrigues)."""
    k = np.asarray(up, dtype=np.float64)
    k = k / np.linalg.norm(k)
    v = np.asarray(eye, dtype=np.float64) - np.asarray(target, dtype=np.float64)
    a = np.radians(angle_deg)
    rotated = v * np.cos(a) + np.cross(k, v) * np.sin(a) + k * np.dot(k, v) * (1.0 - np.cos(a))
    return tuple(float(c) for c in np.asarray(target, dtype=np.float64) + rotated)


def frame_scenes(scene, frames: int) -> list:
    """The scene once per frame, the camera moved along its orbit (a fitted camera's, once fitted)."""
    from scanshade.frame import drawn_scene

    scene = drawn_scene(scene)
    cam = scene.camera
    return [dataclasses.replace(scene, camera=dataclasses.replace(
                cam, eye=orbit(cam.eye, cam.target, cam.up, 360.0 * k / frames)))
            for k in range(frames)]


def render_frames(scene, frames: int, **overrides) -> list[np.ndarray]:
    """uint8 (h, w, 3) frames of the turntable; overrides: render's (shading, specular, stepping, size)."""
    from scanshade.output import to_uint8
    from scanshade.pipeline import render

    return [to_uint8(render(s, **overrides)) for s in frame_scenes(scene, frames)]


def has_mp4() -> bool:
    return importlib.util.find_spec("imageio_ffmpeg") is not None


def _write_gif(path: Path, frames: list[np.ndarray]) -> None:
    import imageio.v3 as iio

    from scanshade.output import write_atomic

    data = iio.imwrite("<bytes>", np.stack(frames), extension=".gif", plugin="pillow",
                       duration=1000 / FPS, loop=0)
    write_atomic(path, data)


def _even(frames: np.ndarray) -> np.ndarray:
    """H.264 in 4:2:0 needs even sides: repeat the last row or column rather than rescale."""
    _, h, w, _ = frames.shape
    return np.pad(frames, ((0, 0), (0, h % 2), (0, w % 2), (0, 0)), mode="edge")


def _write_mp4(path: Path, frames: list[np.ndarray]) -> None:
    import imageio.v3 as iio

    # ffmpeg writes to a file name: a temporary one beside the output, renamed when complete.
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".mp4", dir=path.parent)
    os.close(fd)
    try:
        iio.imwrite(tmp, _even(np.stack(frames)), plugin="FFMPEG", fps=FPS, macro_block_size=1)
        if os.path.getsize(tmp) == 0:   # ffmpeg reports its failures on stderr, not to the caller
            raise OSError(f"ffmpeg wrote nothing to {path}")
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_animation(path: str | os.PathLike, frames: list[np.ndarray]) -> None:
    """Frames to a .gif or .mp4 by the path's suffix, atomically."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".gif":
        _write_gif(path, frames)
    elif suffix == ".mp4":
        _write_mp4(path, frames)
    else:
        raise ValueError(f"unknown animation format {suffix!r}: expected one of {', '.join(FORMATS)}")


def _fail(message: str) -> None:
    import click

    click.echo(f"scanshade: error: {message}", err=True)
    sys.exit(2)


def _check_output(output: Path) -> None:
    suffix = output.suffix.lower()
    if suffix not in FORMATS:
        _fail(f"{output}: a turntable is an animation: expected {' or '.join(FORMATS)}, "
              f"got {suffix or '(none)'!r}")
    if suffix == ".mp4" and not has_mp4():
        _fail(f"{output}: writing MP4 needs imageio's ffmpeg plugin (pip install imageio[ffmpeg]); "
              "a .gif needs nothing more")
    if not output.parent.exists():
        _fail(f"{output}: the folder {str(output.parent)!r} does not exist")


def turntable_command(load, output: Path, frames: int, *, stats: bool = False, **overrides) -> None:
    """`scanshade render SCENE --turntable N -o out.gif`: errors as the render command's; load() gives
    the scene (a scene file's, or a mesh file's studio scene)."""
    import click

    from scanshade.errors import SceneError

    _check_output(output)
    try:
        start = time.perf_counter()
        scene = load()
        images = render_frames(scene, frames, **overrides)
        write_animation(output, images)
    except SceneError as error:
        _fail(str(error))
    except OSError as error:
        _fail(f"{output}: cannot write: {error.strerror or error}")
    if stats:
        h, w = images[0].shape[:2]
        seconds = time.perf_counter() - start
        click.echo(f"{output}: {frames} frames of {w}x{h} in {seconds:.2f} s "
                   f"({frames / seconds:.1f} frames/s)")
