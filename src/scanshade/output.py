"""Writing frames: PNG (8-bit RGB, linear values, no sRGB chunk) or .npy (float32).

A frame with a coverage alpha ((height, width, 4): [render] alpha) is an
8-bit RGBA PNG with straight alpha, the background taken out of the
color: a pixel of coverage a over background b shows c = a f + (1 - a) b,
so its PNG color is f = (c - (1 - a) b) / a (0 where a = 0), as a
compositor expects. Its .npy is the frame as it is: RGB with the
background, A beside it.

Every write goes to a temporary file in the destination's folder and is
renamed over the destination only when complete, so a failed render or an
interrupted write never destroys an existing file.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

FORMATS = (".png", ".npy")


def to_uint8(image: np.ndarray) -> np.ndarray:
    """floor(255 c + 0.5) per channel, c clamped to 0..1."""
    return np.floor(np.clip(image, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)


def straight_alpha(image: np.ndarray, background) -> np.ndarray:
    """A (height, width, 4) frame's color with the background taken out: (c - (1 - a) b) / a."""
    alpha = image[..., 3:4].astype(np.float64)
    back = np.clip(np.asarray(background, dtype=np.float64), 0.0, 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        color = np.where(alpha > 0.0, (image[..., :3] - (1.0 - alpha) * back) / alpha, 0.0)
    return np.concatenate([color, alpha], axis=2).astype(np.float32)


def _encode_png(image: np.ndarray, background) -> bytes:
    import io

    from PIL import Image   # directly: imageio's plugin machinery costs each process 70 ms at its first image

    if image.shape[-1] == 4:
        image = straight_alpha(image, background)
    buffer = io.BytesIO()
    # Pillow writes no sRGB/gAMA chunk unless asked: the values stay linear.
    Image.fromarray(to_uint8(image)).save(buffer, format="PNG")
    return buffer.getvalue()


def encode(image: np.ndarray, suffix: str, background=(0.0, 0.0, 0.0)) -> bytes:
    """A frame's bytes as a .png or .npy file; background: what a PNG of a frame with alpha takes out."""
    if suffix == ".npy":
        import io

        buffer = io.BytesIO()
        np.save(buffer, np.asarray(image, dtype=np.float32))
        return buffer.getvalue()
    if suffix == ".png":
        return _encode_png(image, background)
    raise ValueError(f"unknown output format {suffix!r}: expected one of {', '.join(FORMATS)}")


def _new_file_mode(path: Path) -> int:
    """An existing file's mode is kept; a new file gets 0666 less the umask."""
    try:
        return path.stat().st_mode & 0o7777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def write_atomic(path: str | os.PathLike, data: bytes) -> None:
    """Write bytes to path through a temporary file and a rename."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent or ".")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, _new_file_mode(path))   # mkstemp makes 0600; a written file gets what open() would give
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def save(image: np.ndarray, path: str | os.PathLike, background=(0.0, 0.0, 0.0)) -> None:
    """Save a frame by the path's suffix (.png or .npy), atomically."""
    write_atomic(path, encode(image, Path(path).suffix.lower(), background))
