"""`scanshade render`: what it writes, what it prints, and how it refuses bad input.

In-process through click's CliRunner (the kernels compile once for the
whole file); `python -m scanshade` as a real subprocess. Frames are small
(--size 64x48) to keep this fast.
"""

from __future__ import annotations

import hashlib
import subprocess
import sys
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest
from click.testing import CliRunner

import scanshade
from scanshade.cli import main

SCENES = Path(__file__).resolve().parents[2] / "scenes"
TEAPOT = SCENES / "teapot.toml"
SMALL = ["--size", "64x48"]
MODES = ("wireframe", "hidden-line", "unlit", "flat", "gouraud", "phong")


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def assert_ok(result):
    assert result.exit_code == 0, (result.output, result.exception)


def assert_refused(result, *words):
    """Exit status 2, one line on stderr holding every word, no traceback."""
    assert result.exit_code == 2, (result.output, result.exception)
    assert isinstance(result.exception, SystemExit)   # not an exception escaping the command
    assert "Traceback" not in result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, lines
    for word in words:
        assert str(word) in lines[0], (word, lines[0])
    return lines[0]


def read_png(path):
    data = Path(path).read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return iio.imread(data, extension=".png"), data


# --- writing ------------------------------------------------------------------

def test_render_writes_an_8bit_rgb_png_of_the_scenes_size(tmp_path):
    scene = tmp_path / "small.toml"
    scene.write_text("[render]\nwidth = 40\nheight = 30\n[[object]]\n", encoding="utf-8")
    out = tmp_path / "out.png"
    result = run("render", scene, "-o", out)
    assert_ok(result)
    pixels, data = read_png(out)
    assert pixels.dtype == np.uint8 and pixels.shape == (30, 40, 3)
    # Linear values: the PNG carries no color-space chunk that would make viewers re-interpret them.
    assert b"sRGB" not in data and b"gAMA" not in data and b"iCCP" not in data


def test_size_overrides_the_scenes_size(tmp_path):
    out = tmp_path / "out.png"
    assert_ok(run("render", TEAPOT, "-o", out, *SMALL))
    assert read_png(out)[0].shape == (48, 64, 3)
    assert_ok(run("render", TEAPOT, "-o", out, "--size", "30x20"))
    assert read_png(out)[0].shape == (20, 30, 3)


@pytest.mark.parametrize("size", ["64", "64by48", "0x48", "64x-1", "20000x10"])
def test_a_bad_size_is_a_usage_error(tmp_path, size):
    result = run("render", TEAPOT, "-o", tmp_path / "out.png", "--size", size)
    assert result.exit_code == 2
    assert "Traceback" not in result.output
    assert not (tmp_path / "out.png").exists()


def test_every_shading_mode_renders_and_each_gives_another_picture(tmp_path):
    digests = set()
    for mode in MODES:
        out = tmp_path / f"{mode}.png"
        assert_ok(run("render", TEAPOT, "-o", out, "--shading", mode, *SMALL))
        pixels, _ = read_png(out)
        assert pixels.shape == (48, 64, 3)
        digests.add(hashlib.sha256(pixels.tobytes()).hexdigest())
    assert len(digests) == len(MODES)


def test_an_unknown_shading_mode_is_refused(tmp_path):
    result = run("render", TEAPOT, "-o", tmp_path / "out.png", "--shading", "toon")
    assert result.exit_code == 2 and "toon" in result.output


def test_without_a_scene_renders_the_builtin_teapot(tmp_path):
    full, small, scenes_copy = tmp_path / "full.png", tmp_path / "small.png", tmp_path / "copy.png"
    assert_ok(run("render", "-o", full))
    assert read_png(full)[0].shape == (480, 640, 3)
    assert_ok(run("render", "-o", small, *SMALL))
    assert_ok(run("render", TEAPOT, "-o", scenes_copy, *SMALL))
    assert np.array_equal(read_png(small)[0], read_png(scenes_copy)[0])


def test_npy_output_is_the_float_frame_the_png_rounds(tmp_path):
    png, npy = tmp_path / "out.png", tmp_path / "out.npy"
    assert_ok(run("render", TEAPOT, "-o", png, *SMALL))
    assert_ok(run("render", TEAPOT, "-o", npy, *SMALL))
    frame = np.load(npy)
    assert frame.dtype == np.float32 and frame.shape == (48, 64, 3)
    assert frame.min() >= 0.0 and frame.max() <= 1.0
    pixels = read_png(png)[0]
    # floor(255 c + 0.5): within half a step of the float value, so well within 1/255.
    assert np.abs(pixels / 255.0 - frame).max() <= 0.5 / 255 + 1e-6
    scaled = 255.0 * frame.astype(np.float64) + 0.5
    # float32 arithmetic may round a value sitting on a half step either way, nothing else
    on_half_step = np.abs(scaled - np.round(scaled)) < 1e-4
    expected = np.floor(scaled)
    assert ((pixels == expected) | on_half_step).all()


def test_stats_names_every_stage_and_the_triangles(tmp_path):
    result = run("render", TEAPOT, "-o", tmp_path / "out.png", "--stats", *SMALL)
    assert_ok(result)
    firsts = [line.split()[0] for line in result.stdout.splitlines() if line.strip()]
    for stage in ("load", "geometry", "raster", "shade", "write", "triangles"):
        assert stage in firsts, (stage, result.stdout)


def test_without_stats_prints_nothing(tmp_path):
    result = run("render", TEAPOT, "-o", tmp_path / "out.png", *SMALL)
    assert_ok(result)
    assert result.stdout == "" and result.stderr == ""


# --- refusing bad input ---------------------------------------------------------

OBJ = "[[object]]\n"

BAD_SCENES = [
    # id, scene text, words the one error line must hold: the table and the key
    pytest.param("[render]\nwidht = 64\n" + OBJ, ["[render]", "widht", "width"], id="typo-key-in-render"),
    pytest.param(OBJ + "material = { preset = 'gold', shininess = 200 }\n",
                 ["[object.0.material]", "shininess", "200"], id="shininess-200-inline"),
    pytest.param("[[light]]\nspot_cutoff = 120\n" + OBJ, ["[light.0]", "spot_cutoff", "120"], id="spot-cutoff-120"),
    pytest.param(OBJ + "mesh = 'missing.obj'\n", ["[object.0]", "mesh", "missing.obj"], id="missing-mesh-file"),
    pytest.param(OBJ + "material = 'golden'\n", ["[object.0]", "material", "golden"], id="unknown-preset"),
    pytest.param(OBJ * 2 + "back_material = 'chrom'\n", ["[object.1]", "back_material", "chrom"],
                 id="unknown-back-preset"),
    pytest.param("[camera]\neye = [0, 0, 0]\n" + OBJ, ["[camera]", "target"], id="eye-on-target"),
    pytest.param("[render\nwidth = 64\n" + OBJ, ["invalid TOML", "line 1"], id="invalid-toml"),
    pytest.param(OBJ + "material = { diffuse = [1, 1, 1],\n  shininess = 3 }\n", ["invalid TOML"],
                 id="inline-table-over-two-lines"),
    pytest.param("[render]\nstepping = 'incremental32'\n" + OBJ, ["[render]", "stepping", "incremental32"],
                 id="unknown-stepping"),
]


@pytest.mark.parametrize("text, words", BAD_SCENES)
def test_bad_scene_is_one_line_naming_file_table_and_key(tmp_path, text, words):
    scene = tmp_path / "bad.toml"
    scene.write_text(text, encoding="utf-8")
    assert_refused(run("render", scene, "-o", tmp_path / "out.png"), scene, *words)
    assert not (tmp_path / "out.png").exists()


LIT_OBJ = ("[render]\nshading = 'phong'\n[[light]]\nposition = [1, 2, 3, 0]\n"
           "[[object]]\nmesh = { primitive = 'plane', size = 4 }\nrotate = [60, 0, 0]\n")
EFFECTS = [
    pytest.param("[render]\nshadows = true\n[[light]]\ncast_shadows = true\nposition = [1, 2, 3, 0]\n"
                 "ambient = [0.1, 0.1, 0.1]\n"
                 "[[object]]\nmesh = { primitive = 'plane', size = 4 }\nrotate = [60, 0, 0]\n"
                 "[[object]]\nscale = 0.4\ntranslate = [0, 0, 1]\n", "shadows of light 0", id="shadows"),
    pytest.param(LIT_OBJ.replace("[1, 2, 3, 0]", "[1, 2, 3, 1]") + "texture = 'stripes.png'\n",  # a local light
                 "textures on object 0", id="texture"),
    pytest.param(LIT_OBJ + "material = { diffuse = [0.8, 0.8, 0.8, 0.5] }\n", "transparency of object 0",
                 id="diffuse-alpha"),
]


def _stripes(folder: Path) -> None:
    stripes = np.zeros((8, 8, 3), np.uint8)
    stripes[:, ::2] = 255
    iio.imwrite(folder / "stripes.png", stripes)


@pytest.mark.parametrize("text, explained", EFFECTS)
def test_effects_render_and_are_explained(tmp_path, text, explained):
    _stripes(tmp_path)
    scene = tmp_path / "effect.toml"
    scene.write_text(text, encoding="utf-8")
    out = tmp_path / "out.png"
    assert_ok(run("render", scene, "-o", out, *SMALL))
    assert iio.imread(out).shape == (48, 64, 3)
    explain = run("render", scene, "--explain")
    assert_ok(explain)
    assert explained in explain.output


def test_an_unreadable_texture_is_refused_naming_the_key(tmp_path):
    scene = tmp_path / "bad.toml"
    (tmp_path / "notes.png").write_text("not an image", encoding="utf-8")
    for name in ("missing.png", "notes.png"):
        scene.write_text(OBJ + f"texture = '{name}'\n", encoding="utf-8")
        assert_refused(run("render", scene, "-o", tmp_path / "out.png"), scene, "[object.0]", "texture", name)


def test_an_opaque_diffuse_alpha_is_accepted(tmp_path):
    scene = tmp_path / "opaque.toml"
    scene.write_text(OBJ + "material = { diffuse = [0.8, 0.8, 0.8, 1.0] }\n", encoding="utf-8")
    assert_ok(run("render", scene, "-o", tmp_path / "out.png", *SMALL))


def test_a_missing_scene_file_is_named(tmp_path):
    missing = tmp_path / "nowhere.toml"
    assert_refused(run("render", missing, "-o", tmp_path / "out.png"), missing)


@pytest.mark.parametrize("mesh_text, name", [
    ("", "empty.obj"),
    ("ply\nformat ascii 1.0\nelement vertex 2\nend_header\nnot numbers\n", "broken.ply"),
])
def test_an_unreadable_mesh_file_is_refused_without_a_traceback(tmp_path, mesh_text, name):
    (tmp_path / name).write_text(mesh_text, encoding="utf-8")
    scene = tmp_path / "scene.toml"
    scene.write_text(OBJ + f"mesh = '{name}'\n", encoding="utf-8")
    assert_refused(run("render", scene, "-o", tmp_path / "out.png", *SMALL), scene, "[object.0]", "mesh", name)


def test_a_failed_render_leaves_an_existing_output_untouched(tmp_path):
    out = tmp_path / "keep.png"
    assert_ok(run("render", TEAPOT, "-o", out, *SMALL))
    before = out.read_bytes()
    scene = tmp_path / "bad.toml"
    scene.write_text("[render]\nwidht = 64\n" + OBJ, encoding="utf-8")
    assert_refused(run("render", scene, "-o", out, *SMALL), scene)
    assert out.read_bytes() == before
    # nor does a failure leave a temporary file behind
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml", "keep.png"]


@pytest.mark.parametrize("name", ["out.jpg", "out", "out.png.bak"])
def test_an_unknown_output_format_is_refused(tmp_path, name):
    line = assert_refused(run("render", TEAPOT, "-o", tmp_path / name, *SMALL), name)
    assert ".png" in line and ".npy" in line
    assert not (tmp_path / name).exists()


def test_an_output_folder_that_does_not_exist_is_refused(tmp_path):
    assert_refused(run("render", TEAPOT, "-o", tmp_path / "no" / "out.png", *SMALL), "out.png")


# --- the command itself -------------------------------------------------------------

def test_version():
    result = run("--version")
    assert_ok(result)
    assert scanshade.__version__ in result.stdout and "scanshade" in result.stdout


def test_render_help_shows_an_example():
    result = run("render", "--help")
    assert_ok(result)
    assert "Example" in result.stdout
    assert "scanshade render " in result.stdout and ".png" in result.stdout


def test_python_dash_m_scanshade_help():
    result = subprocess.run([sys.executable, "-m", "scanshade", "--help"], capture_output=True, text=True,
                            timeout=120)
    assert result.returncode == 0, result.stderr
    assert "render" in result.stdout
    assert "Traceback" not in result.stderr


def test_a_written_file_gets_the_usual_permissions(tmp_path):
    import os
    import stat

    from scanshade.output import write_atomic

    umask = os.umask(0o022)
    try:
        write_atomic(tmp_path / "new.png", b"x")
        assert stat.S_IMODE((tmp_path / "new.png").stat().st_mode) == 0o644
        (tmp_path / "kept.png").write_bytes(b"old")
        os.chmod(tmp_path / "kept.png", 0o640)
        write_atomic(tmp_path / "kept.png", b"new")
        assert stat.S_IMODE((tmp_path / "kept.png").stat().st_mode) == 0o640
        assert (tmp_path / "kept.png").read_bytes() == b"new"
    finally:
        os.umask(umask)


# --- stepping -----------------------------------------------------------------------------

@pytest.mark.parametrize("way", ["incremental", "anchored", "incremental-float32"])
def test_each_way_of_stepping_renders_and_is_explained(tmp_path, way):
    out = tmp_path / f"{way}.npy"
    assert_ok(run("render", TEAPOT, "-o", out, "--shading", "gouraud", *SMALL, "--stepping", way))
    frame = np.load(out)
    assert frame.shape == (48, 64, 3) and (frame != frame[0, 0]).any()
    explain = run("render", TEAPOT, "--explain", "--stepping", way)
    assert_ok(explain)
    assert f"stepping: {way} (" in explain.output


def test_an_unknown_way_of_stepping_is_a_usage_error(tmp_path):
    result = run("render", TEAPOT, "-o", tmp_path / "t.png", "--stepping", "fast")
    assert result.exit_code == 2 and "'fast' is not one of" in result.output
    assert not (tmp_path / "t.png").exists()


def test_the_scenes_stepping_key_is_the_default_the_option_overrides(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text(TEAPOT.read_text() + "\n", encoding="utf-8")
    text = scene.read_text().replace("[render]\n", "[render]\nstepping = \"anchored\"\n", 1)
    scene.write_text(text, encoding="utf-8")
    assert "stepping: anchored (" in run("render", scene, "--explain").output
    assert "stepping: incremental-float32 (" in run("render", scene, "--explain", "--stepping",
                                                    "incremental-float32").output


# --- limits instead of crashes ------------------------------------------------

def _scene(tmp_path, text):
    scene = tmp_path / "limits.toml"
    scene.write_text("[render]\nwidth = 32\nheight = 24\n" + text, encoding="utf-8")
    return scene


def test_a_primitive_of_too_many_triangles_is_refused_before_it_is_built(tmp_path):
    scene = _scene(tmp_path, '[[object]]\nmesh = { primitive = "sphere", slices = 1000000, stacks = 1000000 }\n')
    assert_refused(run("render", scene, "-o", tmp_path / "out.png"), "limits.toml", "[object.0.mesh]",
                   "2,000,000,000,000 triangles", "20,000,000")
    from scanshade.geometry.primitives import make_primitive
    with pytest.raises(ValueError, match="torus with sides = 100000, rings = 100000 would make 20,000,000,000"):
        make_primitive("torus", sides=100000, rings=100000)


def test_a_mesh_file_of_too_many_triangles_is_refused_from_its_header(tmp_path):
    (tmp_path / "big.ply").write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
                                       b"property float y\nproperty float z\nelement face 60000000\n"
                                       b"property list uchar int vertex_indices\nend_header\n")
    scene = _scene(tmp_path, '[[object]]\nmesh = "big.ply"\n')
    assert_refused(run("render", scene, "-o", tmp_path / "out.png"), "[object.0] mesh", "big.ply",
                   "60,000,000 triangles", "50,000,000")


def test_a_mesh_file_of_too_many_triangles_is_refused_once_read(tmp_path, monkeypatch):
    from scanshade.geometry import meshes
    monkeypatch.setattr(meshes, "MAX_MESH_TRIANGLES", 10)
    (tmp_path / "cube.obj").write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n" + "f 1 2 3\nf 1 3 4\n" * 6)
    scene = _scene(tmp_path, '[[object]]\nmesh = "cube.obj"\n')
    assert_refused(run("render", scene, "-o", tmp_path / "out.png"), "cube.obj", "has 12 triangles, more than the 10")


def test_a_texture_of_too_many_pixels_is_refused_with_its_size(tmp_path, monkeypatch):
    from PIL import Image

    from scanshade.scene import images
    monkeypatch.setattr(images, "MAX_TEXTURE_PIXELS", 100)
    Image.new("RGB", (20, 10)).save(tmp_path / "wide.png")
    scene = _scene(tmp_path, '[[object]]\nmesh = "plane"\ntexture = "wide.png"\n')
    assert_refused(run("render", scene, "-o", tmp_path / "out.png"), "[object.0] texture", "wide.png",
                   "20x10 = 200 pixels, more than the 100")


def test_a_texture_pillow_refuses_as_a_bomb_is_refused_with_its_size(tmp_path, monkeypatch):
    from PIL import Image
    Image.new("RGB", (30, 10)).save(tmp_path / "bomb.png")
    monkeypatch.setattr(Image, "MAX_IMAGE_PIXELS", 100)   # Pillow refuses past twice this: 300 > 200
    scene = _scene(tmp_path, '[[object]]\nmesh = "plane"\ntexture = "bomb.png"\n')
    assert_refused(run("render", scene, "-o", tmp_path / "out.png"), "bomb.png", "the image has 300 pixels")


def test_a_frame_larger_than_the_memory_available_is_refused(tmp_path, monkeypatch):
    from scanshade import frame
    monkeypatch.setattr(frame, "_available_bytes", lambda: 10_000_000)
    scene = _scene(tmp_path, "[[object]]\n")
    out = tmp_path / "out.png"
    out.write_bytes(b"before")
    assert_refused(run("render", scene, "-o", out, "--size", "1000x1000"), "limits.toml", "[render] width",
                   "1000x1000 frame needs about 64 MB", "10 MB are available")
    assert out.read_bytes() == b"before"
    assert_ok(run("render", scene, "-o", out))   # 32x24 fits


# --- a mesh file straight to a picture ------------------------------------------

def _model_files(folder):
    """The same sphere in four formats, written by trimesh's own exporters."""
    import trimesh
    sphere = trimesh.creation.icosphere(subdivisions=3)
    names = []
    for suffix in (".obj", ".ply", ".stl", ".glb"):
        names.append(f"ball{suffix}")
        sphere.export(folder / names[-1])
    return names


def test_a_mesh_file_renders_in_a_studio_scene(tmp_path, monkeypatch):
    from scanshade.scene.studio import BACKGROUND
    monkeypatch.chdir(tmp_path)
    for name in _model_files(tmp_path):
        assert_ok(run("render", name, "-o", f"{name}.png", "--size", "64x48"))
        image, _ = read_png(f"{name}.png")
        assert image.shape == (48, 64, 3)
        np.testing.assert_array_equal(image[0, 0], np.floor(np.array(BACKGROUND) * 255 + 0.5))
        assert image[24, 32].min() > 60   # the lit model in the middle
        covered = (image != image[0, 0]).any(axis=-1)
        assert not covered[0].any() and not covered[-1].any()   # framed whole


def test_print_scene_renders_the_same_picture_from_the_current_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _model_files(tmp_path)
    result = run("render", "ball.ply", "--print-scene", "--view", "10,5", "--material", "gold")
    assert_ok(result)
    assert 'mesh = "ball.ply"' in result.output and 'material = "gold"' in result.output
    Path("studio.toml").write_text(result.output)
    assert_ok(run("render", "ball.ply", "-o", "direct.png", "--view", "10,5", "--material", "gold", *SMALL))
    assert_ok(run("render", "studio.toml", "-o", "saved.png", *SMALL))
    assert read_png("direct.png")[1] == read_png("saved.png")[1]


def test_print_scene_of_the_default_studio_is_toml_that_renders_the_same_picture(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _model_files(tmp_path)
    result = run("render", "ball.ply", "--print-scene")
    assert_ok(result)
    assert "file_materials = true" in result.output and "samples = 4" in result.output
    assert "material = { diffuse = [0.7, 0.7, 0.7]" in result.output   # the neutral fallback, an inline table
    Path("studio.toml").write_text(result.output)
    assert_ok(run("render", "ball.ply", "-o", "direct.png", *SMALL))
    assert_ok(run("render", "studio.toml", "-o", "saved.png", *SMALL))
    assert read_png("direct.png")[1] == read_png("saved.png")[1]


def test_a_mesh_files_options_change_the_picture(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _model_files(tmp_path)
    assert_ok(run("render", "ball.obj", "-o", "plain.png", *SMALL))
    assert_ok(run("render", "ball.obj", "-o", "white.png", "--background", "1,1,1", *SMALL))
    assert_ok(run("render", "ball.obj", "-o", "gold.png", "--material", "gold", *SMALL))
    assert_ok(run("render", "ball.obj", "-o", "cad.png", "--up", "+z", "--view", "0,60", *SMALL))
    plain, white, gold = (read_png(f"{n}.png")[0] for n in ("plain", "white", "gold"))
    assert (white[0, 0] == 255).all() and (plain[0, 0] != 255).all()
    gold_center, plain_center = gold[24, 32].astype(int), plain[24, 32].astype(int)
    assert gold_center[0] - gold_center[2] > 40 and abs(plain_center[0] - plain_center[2]) < 15   # gold, grey
    assert read_png("cad.png")[1] != read_png("plain.png")[1]


def test_a_mesh_file_that_cannot_be_read_is_one_line(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("broken.obj").write_text("this is not a mesh\n")
    assert_refused(run("render", "broken.obj", "-o", "out.png"), "broken.obj", "no faces")
    assert_refused(run("render", "missing.glb", "-o", "out.png"), "missing.glb", "No such file")
    Path("notes.abc").write_text("1 2 3\n")
    assert_refused(run("render", "notes.abc", "-o", "out.png"), "notes.abc: not a mesh file", ".gltf")
    Path("points.xyz").write_text("1 2 3\n4 5 6\n")   # a point cloud trimesh reads
    assert_refused(run("render", "points.xyz", "-o", "out.png"), "points.xyz: has no faces")


def test_studio_options_are_for_mesh_files_only(tmp_path):
    result = run("render", TEAPOT, "-o", tmp_path / "out.png", "--view", "10,10")
    assert result.exit_code == 2 and "are for a mesh file" in result.output


def test_the_python_api_draws_a_mesh_file_in_one_call(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _model_files(tmp_path)
    image = scanshade.render(scanshade.studio("ball.glb", size=(40, 30)))
    assert image.shape == (30, 40, 3) and image.dtype == np.float32 and image[15, 20].min() > 0.2


def test_a_mesh_file_turns_on_a_turntable_and_explains_its_plan(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _model_files(tmp_path)
    assert_ok(run("render", "ball.stl", "--turntable", "3", "-o", "turn.gif", *SMALL))
    frames = iio.imread("turn.gif", index=None)
    assert frames.shape[0] == 3 and frames.shape[1:3] == (48, 64)
    explained = run("render", "ball.stl", "--explain")
    assert_ok(explained)
    assert explained.output.startswith("mode: phong")
