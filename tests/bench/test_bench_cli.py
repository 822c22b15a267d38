"""`scanshade bench` end to end at a tiny size, and its refusals."""

from __future__ import annotations

import dataclasses
import json
import sys

import pytest
from click.testing import CliRunner

from scanshade.bench.command import builtin_bench_scene
from scanshade.bench.reference import BenchError, measured_kind
from scanshade.bench.run import measured_scene
from scanshade.cli import main
from scanshade.scene.load import load_scene


def test_bench_writes_json_and_table(tmp_path):
    out = tmp_path / "out.json"
    args = ["bench", "--size", "40x30", "--tessellations", "8,16", "--repeat", "1", "--json", str(out)]
    plotting = True
    try:
        import matplotlib  # noqa: F401
        args += ["--plot", str(tmp_path / "tradeoff.png")]
    except ImportError:
        plotting = False
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 0, result.output
    data = json.loads(out.read_text())
    assert {"scene", "primitive", "size", "repeat", "machine", "reference", "compile_seconds", "results",
            "target"} <= set(data)
    assert data["size"] == [40, 30] and data["primitive"] == "sphere"
    modes = {"flat-provoking", "flat-centroid", "gouraud", "phong"}
    assert set(data["compile_seconds"]) == modes
    assert {(r["mode"], r["tessellation"]) for r in data["results"]} == {(m, n) for m in modes for n in (8, 16)}
    row = data["results"][0]
    assert {"median", "min", "max"} <= set(row["seconds"]["total"])
    assert {"geometry", "raster", "shade"} <= set(row["seconds"])
    assert {"interior", "highlight", "silhouette"} <= set(row["error"])
    assert {"rmse", "max", "psnr", "pixels"} <= set(row["error"]["interior"])
    assert row["triangles"] > 0
    assert "first-call overhead" in result.output and "phong" in result.output
    if plotting:
        assert (tmp_path / "tradeoff.png").stat().st_size > 1000


@pytest.mark.parametrize("value", ["flat,toon", "", "Phong"])
def test_bad_modes_exit_2_naming_the_option(value):
    result = CliRunner().invoke(main, ["bench", "--modes", value])
    assert result.exit_code == 2
    assert "--modes" in result.output


def test_bad_tessellation_exits_2():
    result = CliRunner().invoke(main, ["bench", "--tessellations", "8,2"])
    assert result.exit_code == 2 and "--tessellations" in result.output


def test_a_scene_without_an_exact_surface_is_refused(tmp_path):
    scene = tmp_path / "cube.toml"
    scene.write_text('[[object]]\nmesh = "cube"\n')
    result = CliRunner().invoke(main, ["bench", str(scene), "--size", "8x8"])
    assert result.exit_code == 2
    assert "cube" in result.output and "Traceback" not in result.output


def test_plot_without_matplotlib_is_one_line_and_exit_2(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)   # import matplotlib now raises ImportError
    result = CliRunner().invoke(main, ["bench", "--plot", str(tmp_path / "p.png")])
    assert result.exit_code == 2
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1 and "matplotlib" in lines[0]


def test_a_textured_object_is_refused():
    # The reference lights the bare surface: a texture would be measured as shading error.
    scene = measured_scene(load_scene(builtin_bench_scene()))
    textured = dataclasses.replace(scene, objects=(dataclasses.replace(scene.objects[0], texture="wood.png"),))
    with pytest.raises(BenchError, match="texture"):
        measured_kind(textured)
