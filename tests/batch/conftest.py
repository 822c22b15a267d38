"""Helpers of the batch tests: small scenes and the CLI run in-process."""

from __future__ import annotations

from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest
from click.testing import CliRunner

from scanshade.cli import main

# A gouraud sphere off-center under one light: cheap, and not symmetric about the view axis.
TINY_SCENE = """
[render]
width = 24
height = 24
shading = "gouraud"

[camera]
eye = [0.0, 1.0, 4.0]

[[light]]
position = [-1.0, 1.0, 1.0, 0.0]

[[object]]
mesh = {{ primitive = "sphere", slices = 12, stacks = 6 }}
translate = [{x}, 0.0, 0.0]
material = "{material}"
"""


def tiny_scene(path: Path, material: str = "gold", x: float = 0.3) -> Path:
    path.write_text(TINY_SCENE.format(material=material, x=x))
    return path


def read_png(path) -> np.ndarray:
    return np.asarray(iio.imread(path))[:, :, :3]


def mtimes(folder: Path) -> dict[str, int]:
    return {p.name: p.stat().st_mtime_ns for p in sorted(folder.iterdir())}


@pytest.fixture
def cli():
    """cli(*args) -> click Result; stdout and stderr kept apart."""
    runner = CliRunner()

    def run(*args):
        return runner.invoke(main, [str(a) for a in args], catch_exceptions=False)
    return run
