"""Imports a command does not need are not made: trimesh only for a mesh file, matplotlib only for plots."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

_PROBE = """
import json, sys
from click.testing import CliRunner
from scanshade.cli import main
result = CliRunner().invoke(main, sys.argv[1:])
print(json.dumps([result.exit_code, "trimesh" in sys.modules, "matplotlib" in sys.modules]))
"""


def _imports(*args):
    """(exit code, trimesh imported, matplotlib imported) after one CLI command in a fresh interpreter."""
    out = subprocess.run([sys.executable, "-c", _PROBE, *args], capture_output=True, text=True, cwd=ROOT, check=True)
    return tuple(json.loads(out.stdout.strip().splitlines()[-1]))


def test_rendering_a_scene_of_primitives_imports_neither_trimesh_nor_matplotlib(tmp_path):
    assert _imports("render", "scenes/teapot.toml", "-o", str(tmp_path / "t.png"), "--size", "64x48") == (0, False, False)


def test_a_mesh_file_imports_trimesh_and_still_not_matplotlib(tmp_path):
    (tmp_path / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    (tmp_path / "s.toml").write_text('[[object]]\nmesh = "tri.obj"\n')
    assert _imports("render", str(tmp_path / "s.toml"), "-o", str(tmp_path / "s.png"), "--size", "32x24") == (0, True, False)
