"""Draw the desk-lamp scene's wood texture: wood.png, 256 x 256, from a fixed seed.

    python scenes/textures/make_wood.py

The grain is the growth rings of a log cut along its length: the distance
from the log's axis (running along u, the table's long side), bent by a
smooth noise so the rings wander, gives stripes along u; a finer noise
streaks them. Both noises repeat with the image, so the texture tiles
under the sampler's repeat wrapping. Values are linear, like every color
of a scene (the PNG is read without sRGB decoding).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

SIZE = 256
SEED = 1975
LIGHT = np.array([0.78, 0.55, 0.32])   # early wood
DARK = np.array([0.45, 0.26, 0.12])    # late wood, the ring lines


def periodic_noise(rng, shape, cells):
    """Smooth noise that repeats over the image: random values on a coarse grid, cosine-interpolated."""
    grid = rng.random((cells[0], cells[1]))
    y = np.arange(shape[0]) * cells[0] / shape[0]
    x = np.arange(shape[1]) * cells[1] / shape[1]
    y0, x0 = np.floor(y).astype(int), np.floor(x).astype(int)
    ty, tx = (1 - np.cos(np.pi * (y - y0))) / 2, (1 - np.cos(np.pi * (x - x0))) / 2
    y1, x1 = (y0 + 1) % cells[0], (x0 + 1) % cells[1]
    top = grid[y0][:, x0] * (1 - tx) + grid[y0][:, x1] * tx
    bottom = grid[y1][:, x0] * (1 - tx) + grid[y1][:, x1] * tx
    return top * (1 - ty)[:, None] + bottom * ty[:, None]


def wood(size=SIZE, seed=SEED) -> np.ndarray:
    rng = np.random.default_rng(seed)
    rows = np.arange(size)[:, None] / size
    # Rings: distance from the axis across the rows, wandering with a smooth noise.
    bend = periodic_noise(rng, (size, size), (4, 3)) + 0.5 * periodic_noise(rng, (size, size), (8, 6))
    rings = 9.0 * (np.sin(2 * np.pi * rows) + 1.3) + 1.4 * bend
    phase = rings - np.floor(rings)
    late = np.clip((phase - 0.62) / 0.3, 0.0, 1.0) ** 1.5     # a soft dark band at each ring's end
    streaks = periodic_noise(rng, (size, size), (64, 4))        # fine fibers along the grain
    shade = 0.85 + 0.15 * periodic_noise(rng, (size, size), (6, 2))
    amount = np.clip(0.8 * late + 0.25 * streaks, 0.0, 1.0)[..., None]
    color = (LIGHT * (1 - amount) + DARK * amount) * shade[..., None]
    return np.floor(np.clip(color, 0.0, 1.0) * 255 + 0.5).astype(np.uint8)


def main() -> None:
    import imageio.v3 as iio

    out = Path(__file__).with_name("wood.png")
    iio.imwrite(out, wood(), extension=".png", optimize=True)
    print(f"wrote {out} ({out.stat().st_size} bytes)")


if __name__ == "__main__":
    main()
