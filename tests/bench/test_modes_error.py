"""Measured, not assumed: on a sphere, Phong beats Gouraud, which beats flat.

At equal tessellation the three modes share every triangle and pixel; they
differ only in where the equation is evaluated (per face, per vertex, per
pixel), so their errors against the exact reference must be ordered. The
images are compared as floats: at very fine tessellations the gaps shrink
below one 8-bit step and quantization would hide them.
"""

from __future__ import annotations

import pytest

import scanshade
from scanshade.bench.command import builtin_bench_scene
from scanshade.bench.metrics import compare
from scanshade.bench.reference import reference_image
from scanshade.bench.run import measured_scene, shaded, tessellated, variants
from scanshade.scene.load import load_scene

SIZE = (128, 96)


@pytest.fixture(scope="module")
def sphere():
    scene = measured_scene(load_scene(builtin_bench_scene()), SIZE)
    return scene, reference_image(scene)


def interior_rmse(scene, reference, variant, n):
    image = scanshade.render(shaded(tessellated(scene, n), variant))
    # The background is black and the gold sphere never is (its ambient term alone is > 0).
    covered = image.max(axis=-1) > 0
    return compare(image, reference, covered)["interior"]["rmse"]


@pytest.mark.parametrize("n", [16, 64])
def test_phong_below_gouraud_below_flat(sphere, n):
    scene, reference = sphere
    errors = {v.name: interior_rmse(scene, reference, v, n) for v in variants(("flat", "gouraud", "phong"))}
    assert errors["phong"] < errors["gouraud"] < min(errors["flat-provoking"], errors["flat-centroid"]), errors


def test_every_mode_converges_toward_the_reference(sphere):
    scene, reference = sphere
    for variant in variants(("flat", "gouraud", "phong")):
        coarse, fine = (interior_rmse(scene, reference, variant, n) for n in (16, 64))
        assert fine < 0.6 * coarse, (variant.name, coarse, fine)
