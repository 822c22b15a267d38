"""The list writer of the scanline walk (list_bands): the fragments the depth-tested writer would draw.

Both writers are driven by one walk, so a fragment listed in front of an
empty depth buffer has the very bits rasterize gives that pixel, and the
count pass finds exactly the fragments the write pass records.
"""

import numpy as np
import pytest

from scanshade.kernelargs import as_attributes, as_input
from scanshade.lanes import run_lanes
from scanshade.raster.edges import snap
from scanshade.raster.scanline import BAND, STEPPING, bin_triangles, list_kernel, rasterize
from scanshade.raster.tasks import task_counter

W, H = 37, 2 * BAND + 5   # more than one band, the last one short


def _triangles(seed, n):
    """n random triangles, many of them partly off screen (left, right, below, above)."""
    rng = np.random.default_rng(seed)
    fixed = snap(rng.uniform(-12.0, W + 12.0, (3 * n, 2)) * [1.0, H / W])
    zs = rng.uniform(0.05, 0.95, 3 * n)
    iws = rng.uniform(0.25, 2.0, 3 * n)
    attrs = rng.uniform(-1.0, 1.0, (3 * n, 3))
    return fixed[:, 0].copy(), fixed[:, 1].copy(), zs, iws, attrs, np.arange(3 * n).reshape(n, 3)


def _lists(xs, ys, zs, iws, attrs, tris, ids, opaque, perspective, stepping="incremental"):
    """Both passes of the way's list kernel, as effects/blend.py runs them: (offsets, depth, face, attrs)."""
    list_bands, anchored = list_kernel(stepping)
    # the argument types collect_fragments passes (effects/blend.py), so no signature of the tests' own
    tris = as_input(tris, np.int64)
    xs, ys, ids = as_input(xs, np.int64), as_input(ys, np.int64), as_input(ids, np.int32)
    zs, iws, attrs = as_input(zs, np.float64), as_input(iws, np.float64), as_attributes(attrs, len(xs))
    band_start, band_tris = bin_triangles(ys, tris, H, 0, 0)
    counts = np.zeros(H * W, np.int64)
    k = attrs.shape[1]
    none = np.zeros(0, np.float32), np.zeros(0, np.int32), np.zeros((0, k), np.float32)
    run_lanes(list_bands, 2, xs, ys, zs, iws, attrs, tris, ids, perspective, anchored, band_start, band_tris, opaque,
              False, counts, *none, task_counter())
    offsets = np.concatenate(([0], np.cumsum(counts)))
    depth, face, frag_attr = np.empty(offsets[-1], np.float32), np.empty(offsets[-1], np.int32), \
        np.empty((offsets[-1], k), np.float32)
    cursor = offsets[:-1].copy()
    run_lanes(list_bands, 2, xs, ys, zs, iws, attrs, tris, ids, perspective, anchored, band_start, band_tris, opaque,
              True, cursor, depth, face, frag_attr, task_counter())
    np.testing.assert_array_equal(cursor, offsets[1:])   # the second pass found what the first counted
    return offsets, depth, face, frag_attr


@pytest.mark.parametrize("stepping", list(STEPPING))
@pytest.mark.parametrize("perspective", [True, False])
def test_a_listed_fragment_has_the_bits_the_rasterizer_draws(perspective, stepping):
    xs, ys, zs, iws, attrs, tris = _triangles(5, 12)
    for t in range(len(tris)):
        one = tris[t:t + 1]
        ids = np.array([t], np.int32)
        depth, attr_buf, id_buf, frags = rasterize(xs, ys, zs, iws, attrs, one, ids, width=W, height=H,
                                                   perspective=perspective, stepping=stepping)
        offsets, l_depth, l_face, l_attr = _lists(xs, ys, zs, iws, attrs, one, ids, np.ones((H, W), np.float32),
                                                  perspective, stepping)
        drawn = (id_buf >= 0).ravel()
        np.testing.assert_array_equal(np.diff(offsets), drawn)
        assert frags == drawn.sum()
        np.testing.assert_array_equal(l_depth.view(np.int32), depth.ravel()[drawn].view(np.int32))
        np.testing.assert_array_equal(l_attr.view(np.int32), attr_buf.reshape(H * W, -1)[drawn].view(np.int32))
        assert (l_face == t).all()


def test_only_fragments_in_front_of_the_opaque_depth_are_listed_in_submission_order():
    xs, ys, zs, iws, attrs, tris = _triangles(9, 20)
    ids = np.arange(len(tris), dtype=np.int32)
    opaque = np.random.default_rng(2).uniform(0.0, 1.0, (H, W)).astype(np.float32)
    offsets, l_depth, l_face, _ = _lists(xs, ys, zs, iws, attrs, tris, ids, opaque, True)
    pixel = np.repeat(np.arange(H * W), np.diff(offsets))
    assert (l_depth < opaque.ravel()[pixel]).all()
    for p in np.flatnonzero(np.diff(offsets) > 1):
        assert (np.diff(l_face[offsets[p]:offsets[p + 1]]) > 0).all()
    expected = 0    # one triangle at a time: how many of its drawn pixels lie in front
    for t in range(len(tris)):
        depth, _, id_buf, _ = rasterize(xs, ys, zs, iws, attrs, tris[t:t + 1], ids[t:t + 1], width=W, height=H)
        expected += ((id_buf >= 0) & (depth < opaque)).sum()
    assert offsets[-1] == expected
