"""`scanshade sweep`: dotted keys into a base scene, a grid of the declared shape, errors before rendering."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from scanshade.batch import sheet
from scanshade.batch.sheet import SHEET_NAME
from scanshade.batch.sweep import _KeyError, load_sweep, set_key, sheet_labels
from scanshade.errors import SceneError

from .conftest import TINY_SCENE, read_png

SCENES = Path(__file__).resolve().parents[2] / "scenes"


def inline(base: str, sweep: str) -> str:
    """A sweep file with the base scene inline: every table of ``base`` moved under [scene]."""
    lines = []
    for line in base.strip().splitlines():
        if line.startswith("[["):
            line = "[[scene." + line[2:]
        elif line.startswith("["):
            line = "[scene." + line[1:]
        lines.append(line)
    return f"[sweep]\n{sweep}\n\n" + "\n".join(lines) + "\n"


def write_sweep(tmp_path: Path, sweep: str, material: str = "gold") -> Path:
    path = tmp_path / "grid.toml"
    path.write_text(inline(TINY_SCENE.format(material=material, x=0.0), sweep))
    return path


# --- keys by dotted path ------------------------------------------------------

def test_a_preset_string_becomes_a_table_to_set_a_field_in():
    data = {"object": [{"material": "gold"}]}
    set_key(data, "object.0.material.shininess", 8)
    assert data == {"object": [{"material": {"preset": "gold", "shininess": 8}}]}


def test_a_primitive_name_becomes_a_table_and_missing_tables_are_made():
    data = {"object": [{"mesh": "sphere"}]}
    set_key(data, "object.0.mesh.slices", 8)
    set_key(data, "render.width", 20)
    set_key(data, "object.0.back_material.shininess", 2)
    assert data == {"object": [{"mesh": {"primitive": "sphere", "slices": 8},
                                "back_material": {"shininess": 2}}], "render": {"width": 20}}


def test_same_back_material_starts_from_the_front_one():
    data = {"object": [{"material": "brass", "back_material": "same"}]}
    set_key(data, "object.0.back_material.shininess", 2)
    assert data["object"][0]["back_material"] == {"preset": "brass", "shininess": 2}


def test_vector_components_by_index():
    data = {"camera": {"eye": [0.0, 0.0, 5.0]}}
    set_key(data, "camera.eye.1", 2.0)
    assert data["camera"]["eye"] == [0.0, 2.0, 5.0]


@pytest.mark.parametrize("key, says", [
    ("object.1.material", "index 1 is past the end: object has 1"),
    ("light.0.diffuse", "the scene has no [[light]] tables"),
    ("object.x.material", "expected an index"),
    ("render.shading.x", "which has no keys to set"),
    ("object..material", "empty name"),
])
def test_a_key_that_leads_nowhere(key, says):
    with pytest.raises(_KeyError, match=None) as caught:
        set_key({"object": [{"material": "gold"}], "render": {"shading": "phong"}}, key, 1)
    assert says in str(caught.value)


# --- the sweep file -----------------------------------------------------------

def test_grid_has_the_declared_shape_and_the_sheet_its_axes(tmp_path, cli):
    path = write_sweep(tmp_path, '"object.0.material.shininess" = [2, 16, 64]\n'
                                 '"light.0.diffuse" = [[0.5, 0.5, 0.5], [1.0, 1.0, 1.0]]\n')
    plan = load_sweep(path)
    assert plan.shape == (2, 3)
    assert [p.values for p in plan.points[:4]] == [
        (2, [0.5, 0.5, 0.5]), (16, [0.5, 0.5, 0.5]), (64, [0.5, 0.5, 0.5]), (2, [1.0, 1.0, 1.0])]
    out = tmp_path / "out"
    result = cli("sweep", path, "-o", out, "--jobs", "1")
    assert result.exit_code == 0, result.output
    assert "6 done, 0 skipped, 0 failed" in result.stdout
    images = [read_png(out / plan.output_name(p)) for p in plan.points]
    assert all(im.shape == (24, 24, 3) for im in images)
    assert not np.array_equal(images[0], images[3]), "the row key changed nothing"
    assert not np.array_equal(images[0], images[2]), "the column key changed nothing"

    labels = sheet_labels(plan)
    assert labels["column_labels"] == ["2", "16", "64"] and labels["row_labels"] == ["[0.5,0.5,0.5]", "[1,1,1]"]
    picture = read_png(out / SHEET_NAME)
    geo = sheet.layout(6, labels["columns"], 24, 24, column_labels=labels["column_labels"],
                       row_labels=labels["row_labels"], title=labels["title"])
    assert (geo.rows, geo.columns) == plan.shape
    assert picture.shape == (geo.height, geo.width, 3)
    for row in range(2):
        for col in range(3):
            y, x = geo.origin(row * 3 + col)
            assert np.array_equal(picture[y:y + 24, x:x + 24], images[row * 3 + col]), (row, col)


def test_unquoted_dotted_keys_are_read_the_same(tmp_path):
    path = write_sweep(tmp_path, "render.shading = [\"flat\", \"phong\"]\n")
    plan = load_sweep(path)
    assert [a.key for a in plan.axes] == ["render.shading"] and plan.shape == (2,)
    assert [p.scene.render.shading for p in plan.points] == ["flat", "phong"]


def test_a_base_scene_file_relative_to_the_sweep_file(tmp_path):
    (tmp_path / "scenes").mkdir()
    (tmp_path / "scenes" / "ball.toml").write_text(TINY_SCENE.format(material="chrome", x=0.0))
    sweeps = tmp_path / "sweeps"
    sweeps.mkdir()
    path = sweeps / "s.toml"
    path.write_text('[base]\nscene = "../scenes/ball.toml"\n\n[sweep]\n"object.0.material.shininess" = [1, 2]\n')
    plan = load_sweep(path)
    assert [p.scene.objects[0].material.shininess for p in plan.points] == [1.0, 2.0]
    assert plan.points[0].scene.objects[0].material.specular == pytest.approx((0.774597,) * 3)
    assert plan.inputs == (path, sweeps / "../scenes/ball.toml")


@pytest.mark.parametrize("sweep, says", [
    ('"object.0.material.shinyness" = [1, 8]',
     '[sweep] "object.0.material.shinyness": = 1: [object.0.material] shinyness: unknown key'),
    ('"object.3.material.shininess" = [1, 8]', '[sweep] "object.3.material.shininess": index 3 is past the end'),
    ('"object.0.material.shininess" = [1, 800]', '"object.0.material.shininess": = 800: '
                                                 '[object.0.material] shininess: expected a number in 0..128'),
    ('"render.width" = []', '[sweep] "render.width": expected a non-empty list'),
    ('"camera.eye" = [[0.0, 0.0, 0.0]]', '[sweep] "camera.eye": = [0,0,0]: [camera] target: expected target != eye'),
])
def test_a_bad_key_fails_before_rendering_and_names_the_key(tmp_path, cli, sweep, says):
    path = write_sweep(tmp_path, sweep)
    with pytest.raises(SceneError) as caught:
        load_sweep(path)
    assert says in str(caught.value)
    out = tmp_path / "out"
    result = cli("sweep", path, "-o", out)
    assert result.exit_code == 2
    assert result.stderr == f"scanshade: error: {caught.value}\n"
    assert not out.exists(), "nothing is rendered, not even the folder made"


def test_keys_fine_alone_but_not_together_are_named_together(tmp_path):
    path = write_sweep(tmp_path, '"camera.eye" = [[0.0, 0.0, 5.0], [1.0, 0.0, 0.0]]\n'
                                 '"camera.target" = [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]\n')
    with pytest.raises(SceneError, match='"camera.eye", "camera.target": = \\[1,0,0\\], \\[1,0,0\\]'):
        load_sweep(path)


def test_more_than_two_keys_make_a_labeled_flat_grid(tmp_path):
    path = write_sweep(tmp_path, '"object.0.material.shininess" = [1, 8]\n"render.shading" = ["flat"]\n'
                                 '"object.0.translate" = [[0.0, 0.0, 0.0], [0.5, 0.0, 0.0]]\n')
    plan = load_sweep(path)
    assert plan.shape == (2, 1, 2)
    labels = sheet_labels(plan)
    assert labels["columns"] == 2 and labels["labels"][1] == "8 flat [0,0,0]"
    assert plan.output_name(plan.points[3]) == "003_shininess=8_shading=flat_translate=0.5,0,0.png"


def test_the_lecture_figures_are_sweeps():
    diffuse = load_sweep(SCENES / "sweeps" / "sweep_diffuse.toml")
    assert diffuse.shape == (6,)
    assert [p.scene.objects[0].material.diffuse[0] for p in diffuse.points] == [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]
    specular = load_sweep(SCENES / "sweeps" / "sweep_specular.toml")
    assert specular.shape == (4, 5)   # k_s down the rows, the exponent along the columns
    rows = [[p.scene.objects[0].material for p in specular.points[r * 5:(r + 1) * 5]] for r in range(4)]
    assert [m.shininess for m in rows[0]] == [1.0, 8.0, 32.0, 64.0, 128.0]
    assert [row[0].specular[0] for row in rows] == [0.1, 0.4, 0.7, 1.0]


def test_the_overrides_of_a_sweep_are_each_jobs(tmp_path):
    from scanshade.batch.jobs import overrides
    from scanshade.batch.sweep import sweep_jobs

    base = tmp_path / "base.toml"
    base.write_text(TINY_SCENE.format(material="gold", x=0.0), encoding="utf-8")
    sweep_file = tmp_path / "s.toml"
    sweep_file.write_text('[base]\nscene = "base.toml"\n[sweep]\n"object.0.material.shininess" = [1, 8]\n',
                          encoding="utf-8")
    keys = overrides(stepping="incremental-float32", size=(16, 12), shading=None)
    jobs = sweep_jobs(load_sweep(sweep_file), tmp_path / "out", keys)
    assert keys == (("size", (16, 12)), ("stepping", "incremental-float32"))
    assert [j.overrides for j in jobs] == [keys, keys]
    assert jobs[0].digest != sweep_jobs(load_sweep(sweep_file), tmp_path / "out")[0].digest
