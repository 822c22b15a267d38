"""A mesh file's textures as the file has them: no made-up texture, and a missing one said in one line."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import trimesh

import scanshade
from scanshade.errors import ScanshadeWarning

SCENE = ('[render]\nwidth = 48\nheight = 48\n[camera]\neye = [0.0, 0.0, 4.0]\n'
         '[[light]]\nposition = [0.0, 0.0, 1.0, 0.0]\n[[object]]\nmesh = "{mesh}"\nmaterial = "gold"\n')


def _textured_sphere():
    sphere = trimesh.creation.icosphere(subdivisions=2)
    uv = (sphere.vertices[:, :2] + 1.0) / 2.0
    return trimesh.Trimesh(sphere.vertices, sphere.faces, visual=trimesh.visual.TextureVisuals(uv=uv), process=False)


def _frame(folder, mesh_name):
    scene = folder / f"{mesh_name}.toml"
    scene.write_text(SCENE.format(mesh=mesh_name))
    return scanshade.render(scanshade.load_scene(scene))


def test_texture_coordinates_without_a_material_library_draw_as_none(tmp_path):
    # trimesh gives such a part a 2x2 grey texture of its own, which dimmed it to 100/255
    text, _ = trimesh.exchange.obj.export_obj(_textured_sphere(), include_normals=False, return_texture=True)
    with_uvs = "\n".join(line for line in text.splitlines() if not line.startswith(("mtllib", "usemtl")))
    assert "\nvt " in with_uvs
    (tmp_path / "uv.obj").write_text(with_uvs + "\n")
    without = "\n".join(line for line in with_uvs.splitlines() if not line.startswith("vt "))
    (tmp_path / "plain.obj").write_text("\n".join(_faces_without_uvs(line) for line in without.splitlines()) + "\n")
    frame_uv, frame_plain = _frame(tmp_path, "uv.obj"), _frame(tmp_path, "plain.obj")
    assert frame_plain.max() > 0.2   # lit gold, not a blank frame
    np.testing.assert_array_equal(frame_uv, frame_plain)


def _faces_without_uvs(line: str) -> str:
    if not line.startswith("f "):
        return line
    return "f " + " ".join(corner.split("/")[0] for corner in line.split()[1:])


def _ply(folder, name, texture_file=None):
    text = trimesh.exchange.ply.export_ply(_textured_sphere(), encoding="ascii").decode()
    if texture_file is not None:
        text = text.replace("format ascii 1.0\n", f"format ascii 1.0\ncomment TextureFile {texture_file}\n", 1)
    (folder / name).write_text(text)


def test_a_missing_texture_is_one_warning_line_and_the_part_is_drawn_untextured(tmp_path):
    _ply(tmp_path, "tex.ply", texture_file="missing.png")
    _ply(tmp_path, "plain.ply")
    for name in ("tex.ply", "plain.ply"):
        (tmp_path / f"{name}.toml").write_text(SCENE.format(mesh=name))
    done = subprocess.run([sys.executable, "-m", "scanshade", "render", "tex.ply.toml", "-o", "tex.npy"],
                          cwd=tmp_path, capture_output=True, text=True)
    assert done.returncode == 0
    lines = done.stderr.splitlines()
    assert len(lines) == 1, done.stderr
    assert lines[0].startswith("scanshade: warning: ") and "tex.ply" in lines[0] and "missing.png" in lines[0]
    np.testing.assert_array_equal(np.load(tmp_path / "tex.npy"), _frame(tmp_path, "plain.ply"))


def test_the_python_api_gets_the_warning(tmp_path):
    _ply(tmp_path, "tex.ply", texture_file="missing.png")
    with pytest.warns(ScanshadeWarning, match="missing.png"):
        _frame(tmp_path, "tex.ply")
