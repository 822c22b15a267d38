"""`scanshade materials`: one image per material of the table, and a contact sheet in its order."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import scanshade
from scanshade.batch import sheet
from scanshade.batch.materials import stage
from scanshade.batch.sheet import SHEET_NAME
from scanshade.output import to_uint8
from scanshade.scene.load import scene_from_dict
from scanshade.scene.materials import PRESETS

from .conftest import mtimes, read_png

SIZE = (32, 32)


def single_render(material, size=SIZE) -> np.ndarray:
    scene = scene_from_dict(stage(material, size=size), "single", Path("."))
    return to_uint8(scanshade.render(scene))


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    """The material table rendered once for the module (in this process: --jobs 1)."""
    from click.testing import CliRunner

    from scanshade.cli import main

    out = tmp_path_factory.mktemp("materials")
    result = CliRunner().invoke(main, ["materials", "-o", str(out), "--size", "32x32", "--jobs", "1"])
    assert result.exit_code == 0, result.output
    return out, result


def test_one_image_per_preset_and_a_sheet(table):
    out, result = table
    assert sorted(p.name for p in out.glob("*.png")) == sorted([f"{n}.png" for n in PRESETS] + [SHEET_NAME])
    assert f"{len(PRESETS)} done, 0 skipped, 0 failed" in result.stdout


def test_sheet_cells_are_in_table_order_and_match_single_renders(table):
    out, _ = table
    picture = read_png(out / SHEET_NAME)
    geo = sheet.layout(len(PRESETS), sheet.columns_for(len(PRESETS)), *SIZE, cell_labels=True)
    assert picture.shape == (geo.height, geo.width, 3)
    for i, name in enumerate(PRESETS):
        y, x = geo.origin(i)
        cell = picture[y:y + SIZE[1], x:x + SIZE[0]]
        assert np.array_equal(cell, read_png(out / f"{name}.png")), name
        assert np.array_equal(picture[geo.center(i)], single_render(name)[SIZE[1] // 2, SIZE[0] // 2]), name


def test_labels_are_drawn_under_the_cells(table):
    out, _ = table
    picture = read_png(out / SHEET_NAME)
    geo = sheet.layout(len(PRESETS), sheet.columns_for(len(PRESETS)), *SIZE, cell_labels=True)
    y, x = geo.origin(0)
    band = picture[y + SIZE[1]:y + geo.pitch_y - 4, x:x + SIZE[0]]
    assert (band == sheet.INK).all(axis=2).any(), "no label ink under the first cell"


def test_a_rerun_renders_nothing_and_keeps_the_files(table, cli):
    out, _ = table
    before = mtimes(out)
    result = cli("materials", "-o", out, "--size", "32x32", "--jobs", "1")
    assert result.exit_code == 0
    assert f"0 done, {len(PRESETS)} skipped, 0 failed" in result.stdout
    assert mtimes(out) == before


def test_a_new_size_is_not_up_to_date(tmp_path, cli):
    assert cli("materials", "-o", tmp_path, "--size", "8x8", "--jobs", "1").exit_code == 0
    result = cli("materials", "-o", tmp_path, "--size", "10x8", "--jobs", "1")
    assert f"{len(PRESETS)} done, 0 skipped" in result.stdout
    assert read_png(tmp_path / "gold.png").shape == (8, 10, 3)


def test_user_materials_follow_the_presets(tmp_path, cli):
    extra = tmp_path / "extra.toml"
    extra.write_text('[material.red_plastic]\nambient = [0.0, 0.0, 0.0]\ndiffuse = [0.5, 0.0, 0.0]\n'
                     'specular = [0.7, 0.6, 0.6]\nshininess = 32\n\n'
                     '[material.dull_gold]\npreset = "gold"\nshininess = 4\n')
    out = tmp_path / "out"
    result = cli("materials", "-o", out, "--size", "16x16", "--jobs", "1", "--materials", extra)
    assert result.exit_code == 0, result.output
    assert (out / "red_plastic.png").exists() and (out / "dull_gold.png").exists()
    picture = read_png(out / SHEET_NAME)
    count = len(PRESETS) + 2
    geo = sheet.layout(count, sheet.columns_for(count), 16, 16, cell_labels=True)
    y, x = geo.origin(count - 2)
    assert np.array_equal(picture[y:y + 16, x:x + 16], read_png(out / "red_plastic.png"))
    red = single_render({"ambient": [0.0, 0.0, 0.0], "diffuse": [0.5, 0.0, 0.0],
                         "specular": [0.7, 0.6, 0.6], "shininess": 32}, size=(16, 16))
    assert np.array_equal(picture[geo.center(count - 2)], red[8, 8])


@pytest.mark.parametrize("text, says", [
    ("[material.hot]\nshininess = 300\n", "[material.hot] shininess: expected a number in 0..128"),
    ("[material.gold]\nshininess = 3\n", "[material] gold: a preset has this name"),
    ("[material.bad]\nshinyness = 3\n", 'did you mean "shininess"'),
    ("[colors.x]\n", "unknown table"),
])
def test_a_bad_user_material_stops_before_rendering(tmp_path, cli, text, says):
    extra = tmp_path / "extra.toml"
    extra.write_text(text)
    out = tmp_path / "out"
    result = cli("materials", "-o", out, "--size", "8x8", "--materials", extra)
    assert result.exit_code == 2
    assert result.stderr.startswith("scanshade: error: ") and says in result.stderr
    assert not out.exists()


def test_the_options_reach_every_materials_scene(tmp_path):
    from scanshade.batch.materials import material_jobs

    jobs = material_jobs(tmp_path, size=(32, 32), shading="flat", specular="phong", stepping="anchored")
    assert len(jobs) >= 10
    assert {(j.scene.render.stepping, j.scene.render.shading, j.scene.render.specular, j.scene.render.width)
            for j in jobs} == {("anchored", "flat", "phong", 32)}
