"""Texture images: decoded once into the array the samplers read.

A texture is linear RGBA float32 with row 0 the image's bottom row, since
the contract puts v = 0 there: the sampler then indexes rows by v directly.
No sRGB decoding (the contract's: values are taken as they are stored).

This module needs no Numba, so the scene loader can decode a texture when
it reads the scene (a bad image is reported with the scene, not mid-frame)
without paying for the kernels. Decoded images are cached by path, size and
modification time: the loader and the frames of one scene decode once.
"""

from __future__ import annotations

import functools
import re
from pathlib import Path

import numpy as np


def read_image(path) -> np.ndarray:
    """The image file as (H, W, 4) float32 RGBA in 0..1, bottom row first; read-only.

    Raises OSError when the file cannot be read and ValueError when it is
    not an image.
    """
    path = Path(path)
    info = path.stat()
    return _decoded(str(path), info.st_mtime_ns, info.st_size)


# A texture's pixels at most: 8192 x 8192, 1 GB as the samplers' float32 RGBA (its mipmaps a
# third more). Pillow's own guard against decompression bombs stops at about 179 million pixels
# with an exception of its own; this one says the numbers first.
MAX_TEXTURE_PIXELS = 8192 * 8192


@functools.lru_cache(maxsize=16)
def _decoded(path: str, mtime_ns: int, size: int) -> np.ndarray:
    import warnings

    from PIL import Image, UnidentifiedImageError

    try:
        with warnings.catch_warnings():   # Pillow's bomb warning: the size is checked here instead
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            image = Image.open(path)
        with image:
            width, height = image.size
            if width * height > MAX_TEXTURE_PIXELS:
                raise ValueError(f"the image is {width}x{height} = {width * height:,} pixels, more than the "
                                 f"{MAX_TEXTURE_PIXELS:,} a texture may have")
            image.load()
            pixels = image_pixels(image)
    except UnidentifiedImageError:
        raise ValueError("not an image file Pillow can decode") from None
    except Image.DecompressionBombError as error:   # refused by Pillow before its size could be asked
        found = re.search(r"\((\d+) pixels\)", str(error))
        count = f"{int(found.group(1)):,}" if found else "too many"
        raise ValueError(f"the image has {count} pixels, more than the {MAX_TEXTURE_PIXELS:,} a texture may "
                         f"have") from None
    pixels.flags.writeable = False
    return pixels


def image_pixels(image) -> np.ndarray:
    """A Pillow image (or an array, row 0 at the top) as the samplers' RGBA float32, bottom row first."""
    if hasattr(image, "mode"):
        if image.mode in ("I;16", "I;16B", "I;16L", "I"):   # 16-bit gray keeps its precision
            gray = np.asarray(image, dtype=np.float64) / 65535.0
            array = np.repeat(gray[..., None], 3, axis=-1)
        elif image.mode == "F":
            array = np.repeat(np.asarray(image, dtype=np.float64)[..., None], 3, axis=-1)
        else:
            array = np.asarray(image.convert("RGBA"), dtype=np.float64) / 255.0
    else:
        array = _array_pixels(np.asarray(image))
    if array.ndim != 3 or array.shape[0] == 0 or array.shape[1] == 0:
        raise ValueError(f"an image has a size, got an array of shape {array.shape}")
    if array.shape[2] == 3:
        array = np.concatenate([array, np.ones(array.shape[:2] + (1,))], axis=-1)
    return np.ascontiguousarray(np.clip(array[::-1], 0.0, 1.0), dtype=np.float32)


def _array_pixels(array: np.ndarray) -> np.ndarray:
    scale = {np.dtype(np.uint8): 255.0, np.dtype(np.uint16): 65535.0}.get(array.dtype, 1.0)
    array = array.astype(np.float64) / scale
    if array.ndim == 2:
        array = array[..., None]
    channels = array.shape[-1]
    if channels == 1:
        return np.repeat(array, 3, axis=-1)
    if channels == 2:   # gray and alpha
        return np.concatenate([np.repeat(array[..., :1], 3, axis=-1), array[..., 1:]], axis=-1)
    return array[..., :4]
