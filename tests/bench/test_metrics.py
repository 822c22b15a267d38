"""The error metrics on synthetic images whose differences are known exactly."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from scanshade.bench import metrics


def disc(h, w, cy, cx, r):
    y, x = np.mgrid[0:h, 0:w]
    return (y - cy) ** 2 + (x - cx) ** 2 <= r * r


@dataclass
class FakeReference:
    color: np.ndarray
    covered: np.ndarray
    specular: np.ndarray
    edges: np.ndarray


def test_rmse_max_and_psnr_of_a_constant_offset():
    a = np.full((4, 5, 3), 0.5)
    assert metrics.rmse(a + 0.1, a) == pytest.approx(0.1)
    assert metrics.max_error(a - 0.1, a) == pytest.approx(0.1)
    assert metrics.psnr(0.1) == pytest.approx(20.0)
    assert metrics.psnr(1 / 255) == pytest.approx(20 * math.log10(255))
    assert metrics.psnr(0.0) == math.inf
    assert math.isnan(metrics.psnr(math.nan))


def test_rmse_counts_every_channel_and_only_masked_pixels():
    a = np.zeros((2, 2, 3))
    b = a.copy()
    b[0, 0, 0] = 0.6             # one channel of one pixel: sqrt(0.36 / 12) over the image
    assert metrics.rmse(b, a) == pytest.approx(math.sqrt(0.36 / 12))
    mask = np.array([[True, False], [False, False]])
    assert metrics.rmse(b, a, mask) == pytest.approx(math.sqrt(0.36 / 3))
    assert metrics.max_error(b, a, ~mask) == 0.0
    assert math.isnan(metrics.rmse(b, a, np.zeros((2, 2), bool)))


def test_coverage_edges_are_the_pixels_with_a_neighbour_of_the_other_kind():
    covered = np.zeros((5, 5), bool)
    covered[2, 2] = True
    edges = metrics.coverage_edges(covered)
    assert edges.sum() == 9 and edges[1:4, 1:4].all()
    # The image border is not a neighbour: a full image has no edge.
    assert not metrics.coverage_edges(np.ones((3, 4), bool)).any()


def test_silhouette_takes_both_outlines_their_difference_and_the_discontinuities():
    ref = disc(21, 21, 10, 10, 6)
    render = disc(21, 21, 10, 11, 6)           # shifted one pixel right
    creases = np.zeros_like(ref)
    creases[10, 10] = True
    mask = metrics.silhouette_mask(ref, render, creases)
    assert (mask >= (ref ^ render)).all()
    assert (mask >= metrics.coverage_edges(ref)).all() and (mask >= metrics.coverage_edges(render)).all()
    assert mask[10, 10] and not mask[10, 7]   # the discontinuity; a pixel deep inside both is interior


def test_compare_splits_a_known_error_by_region():
    h = w = 32
    covered = disc(h, w, 16, 16, 10)
    color = np.where(covered[..., None], 0.5, 0.0)
    specular = np.where(disc(h, w, 12, 12, 3), 0.5, 0.0)
    reference = FakeReference(color, covered, specular, np.zeros_like(covered))
    render_covered = covered.copy()
    render_covered[16, 26] = False             # one outline pixel missing from the render
    image = color + np.where(covered[..., None], 0.01, 0.0)
    image[16, 26] = 0.0                        # background there: error 0.5 in the silhouette
    image[disc(h, w, 12, 12, 3)] += 0.02       # a larger error in the highlight: 0.03 there
    errors = metrics.compare(image, reference, render_covered)
    masks = metrics.region_masks(reference, render_covered)
    highlight = disc(h, w, 12, 12, 3)
    assert np.array_equal(masks["highlight"], highlight)   # well inside the interior
    assert errors["highlight"]["rmse"] == pytest.approx(0.03)
    assert errors["highlight"]["pixels"] == highlight.sum()
    n_interior = masks["interior"].sum()
    n_high = highlight.sum()
    expected = math.sqrt((n_high * 0.03 ** 2 + (n_interior - n_high) * 0.01 ** 2) / n_interior)
    assert errors["interior"]["rmse"] == pytest.approx(expected)
    assert errors["interior"]["max"] == pytest.approx(0.03)
    assert errors["interior"]["psnr"] == pytest.approx(20 * math.log10(1 / expected))
    assert errors["silhouette"]["max"] == pytest.approx(0.5)
    assert errors["object"]["pixels"] == covered.sum()
    assert not (masks["interior"] & masks["silhouette"]).any()
