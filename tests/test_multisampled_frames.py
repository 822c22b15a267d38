"""[render] samples and alpha through the whole pipeline: keys, options, the resolve and the coverage alpha."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace

import imageio.v3 as iio
import numpy as np
import pytest

import scanshade
from scanshade.errors import SceneError
from scanshade.output import encode
from scanshade.scene.load import scene_from_dict
from scanshade.scene.model import SAMPLE_COUNTS

# A flat white square of world size 2 (pixels 10..30 of 40) seen head on, ortho, over a grey background.
SQUARE = {
    "render": {"width": 40, "height": 40, "shading": "unlit", "background": [0.2, 0.4, 0.6]},
    "camera": {"projection": "ortho", "ortho": [-2.0, 2.0, -2.0, 2.0], "eye": [0.0, 0.0, 5.0]},
    "object": [{"mesh": {"primitive": "plane", "size": 2.0}, "rotate": [90.0, 0.0, 0.0],
                "material": {"diffuse": [1.0, 1.0, 1.0]}}],
}


def _scene(**render):
    data = {k: (dict(v) if isinstance(v, dict) else v) for k, v in SQUARE.items()}
    data["render"] = dict(SQUARE["render"], **render)
    return scene_from_dict(data, "square.toml", ".")


def test_the_sample_counts_are_the_patterns():
    from scanshade.raster.multisample import SAMPLE_PATTERNS

    assert SAMPLE_COUNTS == tuple(SAMPLE_PATTERNS) == (1, 4, 8, 16)


@pytest.mark.parametrize("value", [2, 0, 32, 4.0, "4", True])
def test_a_sample_count_that_is_no_pattern_is_refused(value):
    with pytest.raises(SceneError, match=r"\[render\] samples: expected one of 1, 4, 8, 16"):
        _scene(samples=value)


def test_an_edge_through_the_samples_resolves_to_the_fraction_covered():
    # the square's left edge moved to 0.55 px inside pixel 10: of the 4x pattern's samples (x 0.375,
    # 0.875, 0.125, 0.625) two lie right of it, so that column is half white over the background
    scene = _scene(samples=4, alpha=True)
    scene = replace(scene, objects=(replace(scene.objects[0], translate=(0.055, 0.0, 0.0)),))
    frame = scanshade.render(scene)
    assert frame.shape == (40, 40, 4)
    background = np.array([0.2, 0.4, 0.6], np.float32)
    np.testing.assert_allclose(frame[20, 10, :3], 0.5 * background + 0.5, rtol=0, atol=1e-7)
    assert frame[20, 10, 3] == 0.5
    assert frame[20, 15, 3] == 1.0 and frame[20, 5, 3] == 0.0
    np.testing.assert_array_equal(frame[20, 15, :3], [1.0, 1.0, 1.0])


def test_one_sample_gives_an_alpha_of_0_or_1_and_the_same_color():
    plain = scanshade.render(_scene())
    with_alpha = scanshade.render(_scene(alpha=True))
    np.testing.assert_array_equal(with_alpha[..., :3], plain)
    assert set(np.unique(with_alpha[..., 3])) == {0.0, 1.0}
    assert with_alpha[..., 3].sum() == 20 * 20


def test_a_png_with_alpha_has_straight_alpha_the_background_taken_out():
    frame = np.zeros((1, 3, 4), np.float32)
    background = (0.2, 0.4, 0.6)
    frame[0, 0] = [0.2, 0.4, 0.6, 0.0]                       # background only
    frame[0, 1] = [0.6, 0.7, 0.8, 0.5]                       # half white: 0.5 * 1 + 0.5 * b
    frame[0, 2] = [1.0, 0.0, 0.0, 1.0]                       # covered, red
    png = iio.imread(encode(frame, ".png", background))
    np.testing.assert_array_equal(png, [[[0, 0, 0, 0], [255, 255, 255, 128], [255, 0, 0, 255]]])


def test_the_options_reach_the_frame_and_refusals_are_one_line(tmp_path):
    scene = tmp_path / "square.toml"
    scene.write_text('[render]\nwidth = 40\nheight = 40\nshading = "gouraud"\n[[light]]\n[[object]]\nmesh = "sphere"\n')
    done = subprocess.run([sys.executable, "-m", "scanshade", "render", str(scene), "-o", str(tmp_path / "a.npy"),
                           "--samples", "8", "--alpha"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    frame = np.load(tmp_path / "a.npy")
    assert frame.shape == (40, 40, 4)
    assert set(np.unique(frame[..., 3] * 8)) == set(range(9))   # every count of 8 samples at the sphere's rim
    scene.write_text(scene.read_text().replace("[render]\n", "[render]\nsamples = 3\n"))
    (tmp_path / "b.png").write_bytes(b"kept")
    refused = subprocess.run([sys.executable, "-m", "scanshade", "render", str(scene), "-o", str(tmp_path / "b.png")],
                             capture_output=True, text=True)
    assert refused.returncode == 2
    assert len(refused.stderr.strip().splitlines()) == 1
    assert refused.stderr.startswith(f"scanshade: error: {scene}: [render] samples: ")
    assert (tmp_path / "b.png").read_bytes() == b"kept"


def _halves(shading, samples):
    """A red and a blue plane meeting at x = 0.055 (0.55 px into column 20), lit head on, no ambient."""
    plane = {"primitive": "plane", "size": 2.0}
    data = {
        "render": {"width": 40, "height": 40, "shading": shading, "samples": samples, "background": [0.0, 0.0, 0.0]},
        "camera": {"projection": "ortho", "ortho": [-2.0, 2.0, -2.0, 2.0], "eye": [0.0, 0.0, 5.0]},
        "light_model": {"ambient": [0.0, 0.0, 0.0]},
        "light": [{"position": [0.0, 0.0, 1.0, 0.0]}],
        "object": [{"mesh": plane, "rotate": [90.0, 0.0, 0.0], "translate": [x, 0.0, 0.0],
                    "material": {"diffuse": color, "ambient": [0.0, 0.0, 0.0]}}
                   for x, color in ((-0.945, [1.0, 0.0, 0.0]), (1.055, [0.0, 0.0, 1.0]))],
    }
    return scanshade.render(scene_from_dict(data, "halves.toml", "."))


@pytest.mark.parametrize("shading", ["phong", "gouraud"])
def test_a_pixel_on_the_seam_of_two_primitives_holds_both_lit_colors(shading):
    frame = _halves(shading, 4)
    # each primitive's fragment lit with its own normal and material, at the pixel's center, on its
    # own samples: half red, half blue, not one of them, nor a mixed material
    np.testing.assert_allclose(frame[20, 20], [0.5, 0.0, 0.5], atol=1e-7)
    np.testing.assert_allclose(frame[20, 15], [1.0, 0.0, 0.0], atol=1e-7)
    np.testing.assert_allclose(frame[20, 25], [0.0, 0.0, 1.0], atol=1e-7)


@pytest.mark.parametrize("shading", ["phong", "gouraud"])
def test_inside_a_convex_model_the_samples_agree_with_one_sample(shading):
    data = {"render": {"width": 320, "height": 240, "shading": shading},
            "light": [{"position": [1.0, 2.0, 3.0, 0.0]}],
            "object": [{"mesh": {"primitive": "sphere", "slices": 24, "stacks": 12}, "material": "gold"}]}
    sphere = scene_from_dict(data, "sphere.toml", ".")
    one = scanshade.render(sphere)
    four = scanshade.render(sphere, samples=4, alpha=True)
    inside = four[..., 3] == 1.0
    assert inside.sum() > 10000
    # each sample holds its primitive's color at the pixel center: across a seam of a smooth
    # sphere two primitives' colors differ by less than the 8-bit step
    assert np.abs(four[..., :3] - one).max(axis=2)[inside].max() < 1.5 / 255


def test_a_multisampled_frame_counts_its_samples_and_fragments_against_the_memory(monkeypatch):
    from scanshade import frame

    monkeypatch.setattr(frame, "_available_bytes", lambda: 1_500_000_000)
    big = _scene(width=4000, height=4000, shading="gouraud")
    frame.check_frame_memory(big)                                    # 1.0 GB of buffers: drawn
    frame.check_frame_memory(replace(big, render=replace(big.render, samples=16)))   # band-local samples: small
    phong = replace(big, render=replace(big.render, samples=16, shading="phong"))
    with pytest.raises(SceneError, match=r"\[render\] width: a 4000x4000 frame needs about 2\.\d GB for its "
                                         r"buffers; 1\.5 GB are available"):
        frame.check_frame_memory(phong)


def test_explain_names_the_samples():
    from scanshade.shading.plan import explain

    assert "samples: 4 a pixel (OpenGL's standard pattern" in explain(_scene(samples=4))
    assert "samples: 16 a pixel (Direct3D 11's standard pattern" in explain(_scene(samples=16))
    assert "samples:" not in explain(_scene())


def _lined(shading, ty, extra_objects=(), samples=4, alpha=False, line_color=(1.0, 1.0, 1.0)):
    """The 2 x 2 square (window x 10..30) with its bottom edge at window y = 10 + 10 ty, 4 samples,
    white lines on black."""
    square = {"mesh": {"primitive": "plane", "size": 2.0}, "rotate": [90.0, 0.0, 0.0], "translate": [0.0, ty, 0.0]}
    data = {"render": {"width": 40, "height": 40, "shading": shading, "samples": samples, "alpha": alpha,
                       "background": [0.0, 0.0, 0.0], "line_color": list(line_color)},
            "camera": {"projection": "ortho", "ortho": [-2.0, 2.0, -2.0, 2.0], "eye": [0.0, 0.0, 5.0]},
            "object": [square, *extra_objects]}
    return scanshade.render(scene_from_dict(data, "lines.toml", "."))


@pytest.mark.parametrize("shading", ["wireframe", "hidden-line"])
def test_a_multisampled_line_covers_the_samples_of_a_rectangle_one_pixel_wide(shading):
    # the bottom edge at window y = 10.75: the rectangle y 10.25..11.25 holds three of window row 10's
    # samples (heights 0.375, 0.625, 0.875) and one of row 11's (0.125)
    frame = _lined(shading, 0.075)
    np.testing.assert_array_equal(frame[40 - 1 - 10, 15], [0.75, 0.75, 0.75])
    np.testing.assert_array_equal(frame[40 - 1 - 11, 15], [0.25, 0.25, 0.25])
    np.testing.assert_array_equal(frame[40 - 1 - 9, 15], [0.0, 0.0, 0.0])


def test_hidden_line_hides_the_samples_of_edges_behind_a_face():
    behind = {"mesh": {"primitive": "plane", "size": 2.0}, "rotate": [90.0, 0.0, 0.0], "translate": [0.5, 0.075, -1.0]}
    wire = _lined("wireframe", 0.075, [behind])
    hidden = _lined("hidden-line", 0.075, [behind])
    # the far square's vertical edge at window x 25 runs behind the near square's face
    assert wire[20, 25].max() > 0.2
    np.testing.assert_array_equal(hidden[20, 25], [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(hidden[40 - 1 - 10, 15], [0.75, 0.75, 0.75])   # the near edges stay


@pytest.mark.parametrize("shading", ["wireframe", "hidden-line"])
def test_a_line_modes_alpha_counts_the_samples_of_its_lines_and_of_hidden_lines_faces(shading):
    # black lines on black: the alpha is what was drawn, not what differs from the background
    frame = _lined(shading, 0.075, alpha=True, line_color=(0.0, 0.0, 0.0))
    assert frame.shape == (40, 40, 4)
    assert frame[..., :3].max() == 0.0
    alpha = frame[..., 3]
    # window row 10: the line holds the samples at heights 0.375, 0.625, 0.875; the face (from
    # y = 10.75 up) only the one at 0.875, which the line holds too
    assert alpha[40 - 1 - 10, 15] == 0.75
    # row 11: the line holds the sample at 0.125; the face all four
    assert alpha[40 - 1 - 11, 15] == (0.25 if shading == "wireframe" else 1.0)
    assert alpha[40 - 1 - 9, 15] == 0.0
    assert alpha[40 - 1 - 20, 14] == (0.0 if shading == "wireframe" else 1.0)   # inside, off the lines


def test_one_sampled_line_modes_alpha_is_their_pixels():
    wire = _lined("wireframe", 0.075, samples=1, alpha=True)
    np.testing.assert_array_equal(wire[..., 3], (wire[..., 0] > 0).astype(np.float32))
    assert 60 < wire[..., 3].sum() < 120   # the square's four sides and its diagonal, about 20 px each
    hidden = _lined("hidden-line", 0.075, samples=1, alpha=True, line_color=(0.0, 0.0, 0.0))
    faces = scanshade.render(scene_from_dict(
        {"render": {"width": 40, "height": 40, "shading": "unlit", "alpha": True},
         "camera": {"projection": "ortho", "ortho": [-2.0, 2.0, -2.0, 2.0], "eye": [0.0, 0.0, 5.0]},
         "object": [{"mesh": {"primitive": "plane", "size": 2.0}, "rotate": [90.0, 0.0, 0.0],
                     "translate": [0.0, 0.075, 0.0]}]}, "square.toml", "."))[..., 3]
    lines = _lined("wireframe", 0.075, samples=1, alpha=True)[..., 3]
    np.testing.assert_array_equal(hidden[..., 3], np.maximum(faces, lines))


def test_the_line_modes_alpha_counts_no_fragment_twice():
    from scanshade.pipeline import RenderStats

    data = {"render": {"width": 40, "height": 40, "shading": "wireframe"}, "object": [{"mesh": "sphere"}]}
    counts = []
    for alpha in (False, True):
        stats = RenderStats()
        frame = scanshade.render(scene_from_dict(data, "wire.toml", "."), alpha=alpha, stats=stats)
        counts.append(stats.fragments)
    # every edge's pixels, those two faces share drawn twice: at least the pixels lit
    assert counts[0] == counts[1] > int((frame[..., 3] > 0).sum()) > 100


# OpenGL's 4 sample positions, x within the pixel (window coordinates), as the issue of the standard gives them
FOUR_SAMPLE_X = (0.375, 0.875, 0.125, 0.625)


def _layers(layers, samples, alpha=False):
    """Unlit planes seen head on, ortho, over a black background; each layer (x, z, rgba) a plane of size
    2 at x (its left edge 0.55 px into column 20 for x = 1.055) and depth z (nearer with larger z)."""
    data = {
        "render": {"width": 40, "height": 40, "shading": "unlit", "samples": samples, "alpha": alpha,
                   "background": [0.0, 0.0, 0.0]},
        "camera": {"projection": "ortho", "ortho": [-2.0, 2.0, -2.0, 2.0], "eye": [0.0, 0.0, 5.0]},
        "object": [{"mesh": {"primitive": "plane", "size": 2.0}, "rotate": [90.0, 0.0, 0.0], "translate": [x, 0.0, z],
                    "material": {"diffuse": list(rgba)}} for x, z, rgba in layers],
    }
    return scanshade.render(scene_from_dict(data, "layers.toml", "."))


def test_a_transparent_edge_blends_only_into_the_samples_it_covers():
    # an opaque grey plane everywhere; a half-transparent blue plane whose left edge cuts column 20
    grey, blue = np.array([0.4, 0.4, 0.4]), np.array([0.0, 0.0, 1.0])
    frame = _layers([(0.0, 0.0, (0.4, 0.4, 0.4, 1.0)), (1.055, 0.5, (0.0, 0.0, 1.0, 0.5)),
                     (-3.0, 0.0, (0.4, 0.4, 0.4, 1.0))], 4)
    held = sum(x >= 0.55 for x in FOUR_SAMPLE_X) / 4   # samples right of the blue plane's edge
    assert held == 0.5
    np.testing.assert_allclose(frame[20, 20], held * (0.5 * blue + 0.5 * grey) + (1 - held) * grey, atol=1e-6)
    np.testing.assert_allclose(frame[20, 25], 0.5 * blue + 0.5 * grey, atol=1e-6)


def test_a_transparent_layer_behind_an_opaque_edge_shows_only_beside_it():
    # an opaque red plane whose right edge cuts column 20, in front of a half-transparent blue plane
    red, blue = np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])
    frame = _layers([(-0.945, 0.5, (1.0, 0.0, 0.0, 1.0)), (0.0, 0.0, (0.0, 0.0, 1.0, 0.5))], 4, alpha=True)
    red_share = sum(x < 0.55 for x in FOUR_SAMPLE_X) / 4
    # red samples hide the blue layer; the others are blue at half over the black background
    np.testing.assert_allclose(frame[20, 20, :3], red_share * red + (1 - red_share) * 0.5 * blue, atol=1e-6)
    # the coverage alpha: 1 for the red samples, 0.5 for the blue layer over nothing
    assert frame[20, 20, 3] == pytest.approx(red_share + (1 - red_share) * 0.5)
    assert frame[20, 25, 3] == pytest.approx(0.5)


@pytest.mark.parametrize("samples", [1, 4])
def test_the_coverage_alpha_of_transparent_layers_composites_as_their_color(samples):
    # two half-transparent planes over nothing: alpha 0.5 + 0.5 * 0.5 where both are, 0.5 where one is
    frame = _layers([(0.0, 0.0, (0.0, 0.0, 1.0, 0.5)), (1.0, 0.5, (0.0, 1.0, 0.0, 0.5))], samples, alpha=True)
    assert frame[20, 25, 3] == pytest.approx(0.75)
    assert frame[20, 15, 3] == pytest.approx(0.5)
    assert frame[20, 35, 3] == pytest.approx(0.5)
    assert frame[2, 2, 3] == 0.0
    np.testing.assert_allclose(frame[20, 25, :3], [0.0, 0.5, 0.25], atol=1e-6)   # green over blue over black
