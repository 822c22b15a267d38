"""Buffer handling of the rasterizer: image rows, clearing reused memory, parallel binning, window transform."""

import numpy as np
import pytest
import numba
from numba import njit

from scanshade.kernelargs import as_input
from scanshade.raster.edges import SUBPIXEL, snap, window_coords
from scanshade.raster.scanline import BAND, bin_triangles, rasterize
from scanshade.lanes import lanes, run_lanes
from scanshade.raster.tasks import take, task_counter

# The right triangle of test_scanline.py, its corner on the center of pixel (1, 1).
CORNER = [[1.5, 1.5], [5.5, 1.5], [1.5, 5.5]]
CORNER_MASK_TOP_FIRST = np.array([     # as an image is seen: row 0 at the top
    [0, 0, 0, 0, 0, 0, 0],
    [0, 0, 0, 0, 0, 0, 0],
    [0, 1, 0, 0, 0, 0, 0],
    [0, 1, 1, 0, 0, 0, 0],
    [0, 1, 1, 1, 0, 0, 0],
    [0, 1, 1, 1, 1, 0, 0],
    [0, 0, 0, 0, 0, 0, 0],
], bool)


def corner(attrs=None, **kw):
    fixed = snap(np.array(CORNER))
    attrs = np.array([[0.0], [1.0], [2.0]]) if attrs is None else attrs
    return rasterize(fixed[:, 0].copy(), fixed[:, 1].copy(), np.array([0.25, 0.5, 0.75]), np.ones(3), attrs,
                     np.array([[0, 1, 2]]), np.array([7], np.int32), width=7, height=7, perspective=False, **kw)


def test_image_rows_put_the_top_row_first():
    depth, attrs, ids, frags = corner(image_rows=True)
    np.testing.assert_array_equal(ids >= 0, CORNER_MASK_TOP_FIRST)
    assert frags == 10
    assert set(ids[CORNER_MASK_TOP_FIRST].tolist()) == {7}
    # the attribute is 0 at (1.5, 1.5), 1 at (5.5, 1.5): x - 1.5 per pixel along the bottom row
    np.testing.assert_allclose(attrs[5, 1:5, 0], [0.0, 0.25, 0.5, 0.75], atol=1e-7)


def test_window_rows_put_the_bottom_row_first():
    _, _, ids, _ = corner()
    np.testing.assert_array_equal(ids >= 0, CORNER_MASK_TOP_FIRST[::-1])


def test_clear_resets_reused_buffers_and_keeps_nothing_of_them():
    rng = np.random.default_rng(3)
    depth = rng.uniform(-1.0, 0.0, (7, 7)).astype(np.float32)      # nearer than anything: would hide all
    ids = rng.integers(0, 100, (7, 7)).astype(np.int32)
    attrs = rng.uniform(5.0, 6.0, (7, 7, 1)).astype(np.float32)
    d, a, i, frags = corner(depth=depth, attr_buf=attrs, id_buf=ids, clear=True, clear_attrs=-3.0)
    assert d is depth and a is attrs and i is ids
    inside = CORNER_MASK_TOP_FIRST[::-1]
    assert frags == 10
    np.testing.assert_array_equal(i, np.where(inside, 7, -1))
    np.testing.assert_array_equal(d[~inside], 1.0)
    np.testing.assert_array_equal(a[~inside, 0], -3.0)
    assert (a[inside, 0] >= 0.0).all() and (a[inside, 0] <= 2.0).all()


def test_passed_buffers_are_drawn_over_without_clear():
    depth = np.full((7, 7), 0.1, np.float32)        # nearer than the triangle's 0.25..0.75
    ids = np.full((7, 7), 3, np.int32)
    _, _, i, frags = corner(depth=depth, id_buf=ids)
    assert frags == 0
    np.testing.assert_array_equal(i, 3)


def test_clear_attrs_none_leaves_uncovered_attributes_as_they_were():
    attrs = np.full((7, 7, 1), 42.0, np.float32)
    _, a, _, _ = corner(attr_buf=attrs, clear=True, clear_attrs=None)
    np.testing.assert_array_equal(a[~CORNER_MASK_TOP_FIRST[::-1], 0], 42.0)


def test_per_channel_clear_values():
    _, a, _, _ = corner(attrs=np.zeros((3, 3)), clear_attrs=[0.1, 0.2, 0.3])
    np.testing.assert_allclose(a[0, 0], [0.1, 0.2, 0.3], atol=1e-7)


def reference_bins(ys, tris, height):
    """Band lists by brute force: every triangle, every band its rows meet, in order."""
    n_bands = (height + BAND - 1) // BAND
    lists = [[] for _ in range(n_bands)]
    for t, tri in enumerate(tris):
        y = ys[tri]
        first = -((-(y.min() - SUBPIXEL // 2)) // SUBPIXEL)
        end = -((-(y.max() - SUBPIXEL // 2)) // SUBPIXEL)
        first, end = max(first, 0), min(end, height)
        for b in range(n_bands):
            if first < end and b * BAND < end and first < (b + 1) * BAND:
                lists[b].append(t)
    return lists


@pytest.mark.parametrize("n_tris", [0, 5, 4096, 10_001])   # none, one chunk, exactly one, three chunks
def test_binning_lists_every_triangle_per_band_in_submission_order(n_tris):
    rng = np.random.default_rng(n_tris)
    height = 100
    ys = snap(rng.uniform(-20.0, 120.0, 300))
    tris = rng.integers(0, 300, (n_tris, 3)).astype(np.int64)
    band_start, band_tris = bin_triangles(as_input(ys, np.int64), as_input(tris, np.int64), height, 0, 0)   # as rasterize
    expected = reference_bins(ys, tris, height)
    assert len(band_start) == len(expected) + 1
    for b, want in enumerate(expected):
        assert band_tris[band_start[b]:band_start[b + 1]].tolist() == want


def test_window_coords_match_the_numpy_viewport_transform():
    rng = np.random.default_rng(11)
    pos = rng.uniform(-3.0, 3.0, (500, 4))
    pos[:, 3] = rng.uniform(0.2, 4.0, 500)
    xs, ys = np.empty(500, np.int64), np.empty(500, np.int64)
    zs, iws = np.empty(500), np.empty(500)
    run_lanes(window_coords, 2, as_input(pos, np.float64), 640.0, 480.0, xs, ys, zs, iws)
    ndc = pos[:, :3] / pos[:, 3:]
    fixed = snap(np.column_stack(((ndc[:, 0] + 1.0) * 320.0, (ndc[:, 1] + 1.0) * 240.0)))
    np.testing.assert_array_equal(xs, fixed[:, 0])
    np.testing.assert_array_equal(ys, fixed[:, 1])
    np.testing.assert_array_equal(zs, (ndc[:, 2] + 1.0) * 0.5)
    np.testing.assert_array_equal(iws, 1.0 / pos[:, 3])


def test_window_coords_give_zeros_for_vertices_no_triangle_can_use():
    # Behind the eye, at w = 0, far outside the guard band, not finite: clipping drops
    # every triangle that uses them, and their conversion must not overflow.
    pos = np.array([[1.0, 1.0, 0.0, -1.0], [1.0, 1.0, 0.0, 0.0], [1e300, 0.0, 0.0, 1.0],
                    [np.nan, 0.0, 0.0, 1.0], [0.0, np.inf, 0.0, 1.0]])
    xs, ys = np.full(5, 9, np.int64), np.full(5, 9, np.int64)
    zs, iws = np.full(5, 9.0), np.full(5, 9.0)
    run_lanes(window_coords, 2, as_input(pos, np.float64), 64.0, 64.0, xs, ys, zs, iws)
    assert xs.tolist() == [0] * 5 and ys.tolist() == [0] * 5
    assert zs.tolist() == [0.0] * 5 and iws.tolist() == [0.0] * 5


@pytest.mark.parametrize("image_rows", [False, True])
@pytest.mark.parametrize("width", [1, 7, 8, 21, 64])
def test_clears_and_fills_reach_every_pixel_and_channel_of_any_width(width, image_rows):
    # eight pixels at a time, then the rest: widths below, at and past a block
    from scanshade.raster.framebuffer import fill_color

    rgb = np.array([0.25, 0.5, 0.75], np.float32)
    out = np.full((3, width, 3), np.nan, np.float32)
    fill_color(out, rgb)
    assert (out == rgb).all()
    attrs = np.full((37, width, 2), np.nan, np.float32)     # three bands, the last one short
    fixed = snap(np.array(CORNER))
    _, a, _, frags = rasterize(fixed[:, 0].copy(), fixed[:, 1].copy(), np.array([0.25, 0.5, 0.75]), np.ones(3),
                               np.zeros((3, 2)), np.array([[0, 1, 2]]), np.array([7], np.int32), width=width,
                               height=37, perspective=False, attr_buf=attrs, clear=True, clear_attrs=[-1.0, 2.0],
                               image_rows=image_rows)
    assert frags == (10 if width >= 7 else 0)
    np.testing.assert_array_equal(a[..., 0] == 0.0, a[..., 1] == 0.0)   # the triangle wrote zeros
    uncovered = a[..., 0] != 0.0
    assert uncovered.sum() == 37 * width - frags
    assert (a[uncovered] == [-1.0, 2.0]).all()


@njit(cache=True, nogil=True, error_model="numpy")
def _hand_out_lane(lane, lanes, n, counter, owner, taken, stop):
    t = take(counter)
    while t < n:
        owner[t] = lane
        taken[lane] += 1
        t = take(counter)
    stop[lane] = t


def _hand_out(n, n_lanes):
    """Which lane took each of n tasks, how many each lane took, and the task that stopped each lane."""
    owner = np.full(n, -1, np.int64)
    taken = np.zeros(n_lanes, np.int64)
    stop = np.zeros(n_lanes, np.int64)
    run_lanes(_hand_out_lane, n_lanes, n, task_counter(), owner, taken, stop)
    return owner, taken, stop


@pytest.mark.parametrize("n", [0, 1, 2, 3, 68, 1080, 100_000])
@pytest.mark.parametrize("more", [False, True])
def test_the_lanes_take_every_task_exactly_once(n, more):
    n_lanes = lanes(n)
    assert n_lanes == max(1, min(numba.get_num_threads(), n))
    if more:   # more lanes than threads, all running at once
        n_lanes = max(1, min(n, 6))
    owner, taken, stop = _hand_out(n, n_lanes)
    assert taken.shape == (n_lanes,)
    assert (owner >= 0).all() and (owner < n_lanes).all()
    assert taken.sum() == n
    np.testing.assert_array_equal(np.bincount(owner, minlength=n_lanes), taken)
    assert sorted(stop.tolist()) == list(range(n, n + n_lanes))   # each lane took one past the last and stopped


def test_a_buffer_of_the_wrong_shape_or_layout_is_refused_by_name():
    wrong = np.zeros((7, 7, 2), np.float32)                    # two channels for one attribute
    strided = np.zeros((7, 14, 1), np.float32)[:, ::2]         # the right shape, not contiguous
    for buf in (wrong, strided):
        with pytest.raises(ValueError, match=r"attr_buf must be a C-contiguous array of shape \(7, 7, 1\)"):
            corner(attr_buf=buf)


def test_row_planes_are_not_cleared_and_their_shape_is_checked():
    with pytest.raises(ValueError, match="planar attribute buffers are not cleared: pass clear_attrs=None"):
        corner(planar=True)
    with pytest.raises(ValueError, match=r"attr_buf must be a C-contiguous array of shape \(7, 1, 7\)"):
        corner(planar=True, clear_attrs=None, attr_buf=np.zeros((7, 7, 1), np.float32))
    _, planes, ids, frags = corner(planar=True, clear_attrs=None, image_rows=True)
    assert frags == 10
    np.testing.assert_array_equal(ids >= 0, CORNER_MASK_TOP_FIRST)
    np.testing.assert_allclose(planes[5, 0, 1:5], [0.0, 0.25, 0.5, 0.75], atol=1e-7)   # as in the interleaved
