"""The outline's exact picture: each pixel the mean over its area, and what more samples a pixel buy there."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from click.testing import CliRunner

from scanshade.bench import reference as ref
from scanshade.cli import main
from scanshade.scene.load import scene_from_dict


def test_the_area_points_resolve_a_straight_edge_in_steps_of_a_256th():
    points = ref.area_points(16)
    assert points.shape == (256, 2)
    assert len(np.unique(points[:, 0])) == 256 and len(np.unique(points[:, 1])) == 256
    assert points.min() > 0.0 and points.max() < 1.0
    for cut in (0.1, 0.3, 0.55, 0.9):   # a vertical and a horizontal edge through the pixel
        assert abs((points[:, 0] < cut).mean() - cut) <= 1 / 512
        assert abs((points[:, 1] < cut).mean() - cut) <= 1 / 512


def _square(shift: float):
    """The plane primitive (2 x 2, in x-z) seen from above, ortho, 10 px to the unit, moved by shift in x."""
    return scene_from_dict({
        "render": {"width": 40, "height": 40, "background": [0.0, 0.0, 0.0]},
        "camera": {"eye": [0.0, 5.0, 0.0], "up": [0.0, 0.0, -1.0], "projection": "ortho", "ortho": [-2, 2, -2, 2]},
        "light_model": {"ambient": [1.0, 1.0, 1.0]},
        "object": [{"mesh": {"primitive": "plane", "size": 2.0}, "translate": [shift, 0.0, 0.0],
                    "material": {"ambient": [1.0, 1.0, 1.0], "diffuse": [0.0, 0.0, 0.0]}}],
    }, "square.toml", Path("."))


def test_a_pixel_cut_by_an_edge_has_the_fraction_it_covers():
    # the square's left edge at x = -1 + 0.037: 0.37 px into column 10; its right edge 0.37 px into column 30
    scene = _square(0.037)
    exact = ref.edge_reference(scene, ref.reference_image(scene))
    assert abs(exact.coverage[20, 10] - 0.63) <= 1 / 512
    assert abs(exact.coverage[20, 30] - 0.37) <= 1 / 512
    np.testing.assert_allclose(exact.color[20, 10], exact.coverage[20, 10], atol=1e-12)   # white over black
    assert exact.mask[20, 10] and exact.mask[20, 30] and not exact.mask[20, 20] and not exact.mask[20, 5]


def test_the_teapot_has_no_area_reference():
    scene = scene_from_dict({"render": {"width": 20, "height": 20}, "light": [{}], "object": [{"mesh": "teapot"}]},
                            "t.toml", Path("."))
    assert ref.edge_reference(scene, ref.reference_image(scene)) is None


def test_bench_measures_the_outline_for_each_sample_count(tmp_path):
    out = tmp_path / "edges.json"
    result = CliRunner().invoke(main, ["bench", "--size", "80x60", "--modes", "gouraud", "--tessellations", "64",
                                       "--samples", "1,4", "--repeat", "1", "--json", str(out)])
    assert result.exit_code == 0, result.output
    assert "edge RMSE (area)" in result.output and "silhouette RMSE (point-sampled)" in result.output
    data = json.loads(out.read_text())
    assert data["samples"] == [1, 4] and data["reference"]["edge_pixels"] > 50
    rows = {r["mode"]: r for r in data["results"]}
    assert rows["gouraud"]["samples"] == 1 and rows["gouraud-4x"]["samples"] == 4
    one, four = rows["gouraud"]["error"]["edge"]["rmse"], rows["gouraud-4x"]["error"]["edge"]["rmse"]
    assert four < 0.6 * one   # four samples come closer to the exact outline than one


def test_bad_sample_counts_exit_2():
    result = CliRunner().invoke(main, ["bench", "--samples", "3"])
    assert result.exit_code == 2 and "expected 'all' or a comma-separated list of 1, 4, 8, 16" in result.output
