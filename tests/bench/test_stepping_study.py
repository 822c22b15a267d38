"""`scanshade bench --stepping all` and the lecture's exercise: what the stepping study reports is what was drawn."""

import json
import runpy
import sys
from pathlib import Path

import numpy as np
from click.testing import CliRunner

import scanshade
from scanshade.bench.stepping import edge_walk, run_stepping
from scanshade.cli import main
from scanshade.pipeline import with_overrides

ROOT = Path(__file__).resolve().parents[2]
TRIANGLE = ROOT / "scenes" / "gouraud_triangle.toml"
U = 2.0 ** -53


def test_the_study_shows_each_ways_signature():
    study = run_stepping(widths=(16, 4096), repeat=2)
    rows = {(r["stepping"], r["width"]): r for r in study["results"]}
    assert len(rows) == 6 and all(r["seconds"] > 0 and r["pixels"] == r["width"] * 8 for r in rows.values())
    assert rows[("incremental", 4096)]["max_error"] > 10 * rows[("incremental", 16)]["max_error"]
    assert rows[("incremental", 4096)]["max_error"] < 1e-12
    assert rows[("anchored", 4096)]["max_error"] <= 4 * max(rows[("anchored", 16)]["max_error"], U)
    assert rows[("incremental-float32", 4096)]["max_error"] > 1e-6
    assert rows[("incremental-float32", 4096)]["differing_8bit_pixels"] > 0
    assert rows[("incremental", 4096)]["differing_8bit_pixels"] == 0


def test_bench_stepping_all_writes_its_table_json_and_plot(tmp_path):
    out, plot = tmp_path / "s.json", tmp_path / "s.png"
    result = CliRunner().invoke(main, ["bench", "--stepping", "all", "--repeat", "1", "--json", str(out),
                                       "--plot", str(plot)])
    assert result.exit_code == 0, result.output
    assert "incremental-float32" in result.output and "16384" in result.output
    study = json.loads(out.read_text())
    assert {r["stepping"] for r in study["results"]} == {"incremental", "anchored", "incremental-float32"}
    assert sorted({r["width"] for r in study["results"]}) == [16, 64, 256, 1024, 4096, 16384]
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_edge_walk_reads_the_renderers_own_buffer_row_by_row():
    scene = scanshade.load_scene(TRIANGLE)
    rows = edge_walk(scene)
    assert [r["y"] for r in rows] == list(range(rows[0]["y"], rows[0]["y"] + len(rows))) and len(rows) > 20
    first = rows[0]
    assert first["difference"] == [0.0, 0.0, 0.0] or max(map(abs, first["difference"])) <= 6 * U
    assert max(abs(d) for r in rows for d in r["difference"]) <= 200 * U
    # the drawn C(y) is the frame's pixel, as the float32 frame stores it (window rows, y up)
    frame = scanshade.render(scene)
    for r in rows:
        np.testing.assert_array_equal(frame[scene.render.height - 1 - r["y"], r["x"]], np.float32(r["drawn"]))
    anchored = edge_walk(with_overrides(scene, stepping="anchored"))
    assert max(abs(d) for r in anchored for d in r["difference"]) <= 6 * U
    textbook = edge_walk(with_overrides(scene, stepping="incremental-float32"))
    assert 1e-9 < max(abs(d) for r in textbook for d in r["difference"]) < 1e-6


def test_the_docs_script_prints_the_table(capsys, monkeypatch):
    monkeypatch.setattr(sys, "argv", ["edge_walk.py", str(TRIANGLE)])
    runpy.run_path(str(ROOT / "docs" / "edge_walk.py"), run_name="__main__")
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("| y | x | C(y) drawn")
    assert len(lines) == 2 + len(edge_walk(scanshade.load_scene(TRIANGLE)))
