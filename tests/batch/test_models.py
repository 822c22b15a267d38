"""`scanshade batch` on mesh files and folders of them: one studio picture per model."""

from __future__ import annotations

import os
import time

import numpy as np
import trimesh

import scanshade
from scanshade.batch.jobs import LEDGER_NAME
from scanshade.output import to_uint8

from .conftest import mtimes, read_png, tiny_scene

SIZE = ("--size", "32x24")


def _models(tmp_path):
    """models/ball.obj (with its .mtl), models/ball.glb, models/shelf/box.stl, models/shelf/broken.ply."""
    folder = tmp_path / "models"
    (folder / "shelf").mkdir(parents=True)
    (folder / ".hidden").mkdir()
    ball = trimesh.creation.icosphere(subdivisions=2)
    obj = "mtllib ball.mtl\nusemtl red\n" + trimesh.exchange.obj.export_obj(ball, include_normals=False)
    (folder / "ball.obj").write_text(obj)
    (folder / "ball.mtl").write_text("newmtl red\nKd 0.9 0.1 0.1\n")
    ball.export(folder / "ball.glb")
    trimesh.creation.box().export(folder / "shelf" / "box.stl")
    (folder / "shelf" / "broken.ply").write_text("ply\nthis is not a mesh\n")
    trimesh.creation.box().export(folder / ".hidden" / "skipped.stl")
    (folder / "notes.txt").write_text("not a model")
    return folder


def test_a_folder_of_models_becomes_a_tree_of_studio_pictures(tmp_path, cli):
    models, out = _models(tmp_path), tmp_path / "thumbs"
    result = cli("batch", models, "-o", out, *SIZE, "--jobs", "1")
    assert result.exit_code == 1, "a model that cannot be read fails the batch"
    assert "3 done, 0 skipped, 1 failed" in result.stdout
    assert f"scanshade: failed: {models / 'shelf' / 'broken.ply'}" in result.stderr
    assert "cannot be read as a mesh" in result.stderr
    found = sorted(str(p.relative_to(out)) for p in out.rglob("*.png"))
    assert found == ["ball.glb.png", "ball.obj.png", "shelf/box.png"]
    expected = to_uint8(scanshade.render(scanshade.studio(models / "shelf" / "box.stl", size=(32, 24))))
    np.testing.assert_array_equal(read_png(out / "shelf" / "box.png"), expected)
    red = read_png(out / "ball.obj.png").astype(int)
    assert (red[..., 0] - red[..., 2]).max() > 60   # the .mtl's Kd, not the neutral grey


def test_a_rerun_skips_the_models_and_an_edited_mtl_renders_its_model_again(tmp_path, cli):
    models, out = _models(tmp_path), tmp_path / "thumbs"
    cli("batch", models, "-o", out, *SIZE, "--jobs", "1")
    before = mtimes(out)
    again = cli("batch", models, "-o", out, *SIZE, "--jobs", "1")
    assert "0 done, 3 skipped, 1 failed" in again.stdout
    assert mtimes(out) == before
    later = time.time() + 5
    os.utime(models / "ball.mtl", (later, later))
    result = cli("batch", models, "-o", out, *SIZE, "--jobs", "1")
    assert "1 done, 2 skipped, 1 failed" in result.stdout
    after = mtimes(out)
    assert after["ball.obj.png"] > before["ball.obj.png"] and after["ball.glb.png"] == before["ball.glb.png"]


def test_models_and_scenes_mix_and_the_studio_options_apply(tmp_path, cli):
    models, out = _models(tmp_path), tmp_path / "out"
    scene = tiny_scene(tmp_path / "box.toml")
    box = models / "shelf" / "box.stl"
    result = cli("batch", scene, box, "-o", out, *SIZE, "--jobs", "2", "--view", "0,0", "--background", "1,0,0")
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in out.iterdir()) == [LEDGER_NAME, "box.png", "box.stl.png"]
    expected = to_uint8(scanshade.render(scanshade.studio(box, size=(32, 24), view=(0.0, 0.0),
                                                         background=(1.0, 0.0, 0.0))))
    np.testing.assert_array_equal(read_png(out / "box.stl.png"), expected)
    assert tuple(read_png(out / "box.stl.png")[0, 0]) == (255, 0, 0)


def test_an_input_that_is_neither_a_scene_nor_a_model_is_refused(tmp_path, cli):
    notes = tmp_path / "notes.txt"
    notes.write_text("hello")
    result = cli("batch", notes, "-o", tmp_path / "out")
    assert result.exit_code == 2
    assert f"scanshade: error: {notes}: expected a scene file (.toml), a mesh file" in result.stderr


def test_a_folder_without_models_is_refused(tmp_path, cli):
    (tmp_path / "empty").mkdir()
    result = cli("batch", tmp_path / "empty", "-o", tmp_path / "out")
    assert result.exit_code == 2 and "no scene or mesh files to render" in result.stderr
