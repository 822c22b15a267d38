"""The scanline rasterizer: coverage, the tie rule, interpolation, depth, tilings."""

import numpy as np
import pytest

from rasterhelp import barycentric, coverage_count, covered_reference, raster_one
from scanshade.raster.edges import snap
from scanshade.raster.scanline import rasterize

# Masks are printed with the top row (highest y) first, as an image is seen: flip with [::-1].


def test_square_of_two_triangles_is_a_literal_mask():
    count = coverage_count([[1, 1], [5, 1], [5, 5], [1, 5]], [[0, 1, 2], [0, 2, 3]], 7, 7)
    expected = np.array([
        [0, 0, 0, 0, 0, 0, 0],
        [0, 0, 0, 0, 0, 0, 0],
        [0, 1, 1, 1, 1, 0, 0],
        [0, 1, 1, 1, 1, 0, 0],
        [0, 1, 1, 1, 1, 0, 0],
        [0, 1, 1, 1, 1, 0, 0],
        [0, 0, 0, 0, 0, 0, 0],
    ])[::-1]
    np.testing.assert_array_equal(count, expected)


def test_vertices_on_pixel_centers_follow_the_left_bottom_rule():
    # Right triangle with its corner on the center of pixel (1, 1): the bottom edge
    # (y = 1.5) and the left edge (x = 1.5) own their centers; the hypotenuse
    # from (5.5, 1.5) to (1.5, 5.5) is a right edge: centers on it are out.
    _, _, _, mask, frags = raster_one([[1.5, 1.5], [5.5, 1.5], [1.5, 5.5]], width=7, height=7)
    expected = np.array([
        [0, 0, 0, 0, 0, 0, 0],
        [0, 0, 0, 0, 0, 0, 0],
        [0, 1, 0, 0, 0, 0, 0],
        [0, 1, 1, 0, 0, 0, 0],
        [0, 1, 1, 1, 0, 0, 0],
        [0, 1, 1, 1, 1, 0, 0],
        [0, 0, 0, 0, 0, 0, 0],
    ])[::-1]
    np.testing.assert_array_equal(mask, expected)
    assert frags == 10


@pytest.mark.parametrize("seed", range(40))
def test_coverage_equals_exact_edge_functions(seed):
    rng = np.random.default_rng(seed)
    scale = [2.0, 8.0, 30.0][seed % 3]
    pts = rng.uniform(-4, 36, size=(3, 2)) if seed % 4 else rng.integers(0, 32, size=(3, 2)) + 0.5
    pts = pts[0] + (pts - pts[0]) * scale / 30.0 if seed % 3 == 0 else pts
    fixed, _, _, mask, _ = raster_one(pts, width=32, height=24)
    np.testing.assert_array_equal(mask, covered_reference(fixed, 32, 24))


def random_triangle_with_attributes(rng):
    pts = rng.uniform(0, 48, size=(3, 2))
    z = rng.uniform(0.1, 0.9, 3)
    w = rng.uniform(0.5, 8.0, 3)
    colors = rng.uniform(0, 1, size=(3, 3))
    return pts, z, w, colors


@pytest.mark.parametrize("perspective", [True, False])
def test_gouraud_colors_and_depth_match_barycentric_interpolation(perspective):
    rng = np.random.default_rng(11)
    checked = 0
    for _ in range(20):
        pts, z, w, colors = random_triangle_with_attributes(rng)
        fixed, depth, attr, mask, _ = raster_one(pts, width=48, height=40, z=z, w=w, attrs=colors,
                                                 perspective=perspective)
        lam = barycentric(fixed, 48, 40)[mask]
        if perspective:
            weights = lam / w
            expected = (weights @ colors) / weights.sum(axis=1, keepdims=True)
        else:
            expected = lam @ colors
        np.testing.assert_allclose(attr[mask], expected, atol=1e-4, rtol=0)
        np.testing.assert_allclose(depth[mask], lam @ z, atol=1e-6, rtol=0)  # pseudodepth: screen-linear
        assert np.all(depth[~mask] == 1.0)
        checked += mask.sum()
    assert checked > 2000


@pytest.mark.parametrize("channels", [6, 9])     # Phong's normal and position; with vertex colors
def test_row_planes_hold_the_barycentric_interpolation_of_every_channel(channels):
    rng = np.random.default_rng(5)
    checked = 0
    for _ in range(12):
        pts, z, w, _ = random_triangle_with_attributes(rng)
        values = rng.uniform(-2.0, 2.0, size=(3, channels))
        fixed = snap(pts)
        args = (fixed[:, 0], fixed[:, 1], z, 1.0 / w, values, np.array([[0, 1, 2]]), np.array([0], np.int32))
        depth, planes, ids, _ = rasterize(*args, width=48, height=40, planar=True, clear_attrs=None)
        assert planes.shape == (40, channels, 48)
        mask = ids >= 0
        weights = barycentric(fixed, 48, 40)[mask] / w
        expected = (weights @ values) / weights.sum(axis=1, keepdims=True)
        np.testing.assert_allclose(planes.transpose(0, 2, 1)[mask], expected, atol=1e-4, rtol=0)
        # the same values as the interleaved layout, to the bit: only where they are kept differs
        _, interleaved, ids2, _ = rasterize(*args, width=48, height=40)
        np.testing.assert_array_equal(ids2, ids)
        np.testing.assert_array_equal(planes.transpose(0, 2, 1)[mask], interleaved[mask])
        checked += mask.sum()
    assert checked > 1000



@pytest.mark.parametrize("perspective", [True, False])
def test_six_planar_channels_through_depth_tests_and_the_screen_edge_equal_the_interleaved_layout(perspective):
    # Phong's six channels in planes have a span of their own (in perspective): 60 triangles
    # crossing one another and the screen's edges draw the same ids, depths and values, to the bit.
    # In float64 buffers too, where float32's rounding would hide a difference in the last bits;
    # the last channel is constant over each triangle, so only the clamp keeps it exact.
    rng = np.random.default_rng(23)
    n = 60
    fixed = snap(rng.uniform(-12, 60, size=(3 * n, 2)))
    z, w = rng.uniform(0.05, 0.95, 3 * n), rng.uniform(0.5, 8.0, 3 * n)
    values = rng.uniform(-3.0, 3.0, size=(3 * n, 6))
    values[:, 5] = np.repeat(rng.uniform(-3.0, 3.0, n) / 7.0, 3)
    args = (fixed[:, 0], fixed[:, 1], z, 1.0 / w, values, np.arange(3 * n).reshape(n, 3), np.arange(n, dtype=np.int32))
    for dtype in (np.float32, np.float64):
        depth, planes, ids, frags = rasterize(*args, width=48, height=40, perspective=perspective, planar=True,
                                              clear_attrs=None, attr_buf=np.zeros((40, 6, 48), dtype))
        depth2, interleaved, ids2, frags2 = rasterize(*args, width=48, height=40, perspective=perspective,
                                                      attr_buf=np.zeros((40, 48, 6), dtype), clear=True)
        mask = ids >= 0
        assert frags == frags2 > mask.sum() > 1500      # later triangles won over earlier ones
        assert len(np.unique(ids[mask])) > 30
        np.testing.assert_array_equal(ids, ids2)
        np.testing.assert_array_equal(depth, depth2)
        np.testing.assert_array_equal(planes.transpose(0, 2, 1)[mask], interleaved[mask])
        np.testing.assert_array_equal(planes[:, 5, :][mask], dtype(values[3 * ids[mask], 5]))

def test_perspective_and_screen_interpolation_really_differ():
    pts = [[2.0, 2.0], [46.0, 4.0], [10.0, 38.0]]
    colors = np.eye(3)
    w = [1.0, 8.0, 1.0]
    a = raster_one(pts, width=48, height=40, w=w, attrs=colors, perspective=True)
    b = raster_one(pts, width=48, height=40, w=w, attrs=colors, perspective=False)
    assert np.abs(a[2] - b[2])[a[3]].max() > 0.2


def test_depth_test_is_less_and_first_drawn_wins_a_tie():
    from scanshade.raster.edges import snap
    from scanshade.raster.scanline import rasterize

    pts = snap(np.array([[0, 0], [8, 0], [0, 8], [0, 0], [8, 0], [0, 8], [8, 8.0]]))
    z = np.array([0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.2])
    tris = np.array([[0, 1, 2], [3, 4, 5], [1, 6, 2]])
    depth, _, ids, frags = rasterize(pts[:, 0], pts[:, 1], z, np.ones(7), np.zeros((7, 0)), tris,
                                     np.array([10, 11, 12]), width=8, height=8)
    below_diagonal = np.add.outer(np.arange(8), np.arange(8)) < 7   # x + y < 7 at centers: first triangle
    assert np.all(ids[below_diagonal] == 10)                       # the equal-depth copy never wins
    assert frags == 64


def jittered_grid(rng, n, lo, hi, jitter):
    g = np.stack(np.meshgrid(np.linspace(lo, hi, n), np.linspace(lo, hi, n)), -1).reshape(-1, 2)
    inner = (g > lo).all(1) & (g < hi).all(1)
    g[inner] += rng.uniform(-jitter, jitter, size=(inner.sum(), 2))
    tris = []
    for i in range(n - 1):
        for j in range(n - 1):
            a = i * n + j
            tris += [[a, a + 1, a + n + 1], [a, a + n + 1, a + n]] if (i + j) % 2 else [[a, a + 1, a + n], [a + 1, a + n + 1, a + n]]
    return g, np.array(tris)


@pytest.mark.parametrize("seed", range(4))
def test_a_tiling_covers_every_inside_pixel_exactly_once(seed):
    rng = np.random.default_rng(seed)
    pts, tris = jittered_grid(rng, 9, 2.0, 38.0, 1.9)
    if seed % 2:
        pts[rng.integers(0, len(pts), 20)] = np.floor(pts[rng.integers(0, len(pts), 20)]) + 0.5  # on centers
        pts[:, :] = np.clip(pts, 2.0, 38.0)
        pts, tris = jittered_grid(np.random.default_rng(seed), 9, 2.0, 38.0, 0.0)
        pts = np.floor(pts) + 0.5
    count = coverage_count(pts, tris, 40, 40)
    np.testing.assert_array_equal(count[2:38, 2:38], 1)
    assert count.max() == 1


def test_a_fan_around_a_pixel_center_covers_it_once():
    center = [10.5, 10.5]
    angles = np.linspace(0, 2 * np.pi, 13)[:-1]
    ring = np.column_stack((10.5 + 7 * np.cos(angles), 10.5 + 7 * np.sin(angles)))
    pts = np.vstack((center, ring))
    tris = np.array([[0, 1 + i, 1 + (i + 1) % 12] for i in range(12)])
    count = coverage_count(pts, tris, 21, 21)
    assert count.max() == 1
    assert count[10, 10] == 1
    assert count[7:14, 7:14].min() == 1
