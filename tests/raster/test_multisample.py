"""Multisampled coverage is exact: each sample in or out by the single-sampled fill rule, worked out here.

The reference tests each sample position of each pixel against the
triangle's three half-planes in exact integers (1/256 px), a point on an
edge in only on a left edge or a bottom edge (the rows' and spans'
half-open rule of raster/edges.py, said as half-planes). Vertices are put
on a 1/16 px grid, where every pattern's samples lie, so that many samples
fall exactly on edges and at vertices.
"""

from __future__ import annotations

import numba
import numpy as np
import pytest

from scanshade.raster.multisample import SAMPLE_PATTERNS, rasterize_ms

W, H = 24, 20


def reference_inside(xs, ys, tri, samples):
    """(S, H, W) bool: whether triangle `tri` covers each sample of each pixel."""
    a, b, c = (int(v) for v in tri)
    det = (xs[b] - xs[a]) * (ys[c] - ys[a]) - (xs[c] - xs[a]) * (ys[b] - ys[a])
    inside = np.zeros((samples, H, W), bool)
    if det == 0:
        return inside
    if det < 0:
        b, c = c, b   # counter-clockwise: the inside is left of every edge
    px = 256 * np.arange(W, dtype=np.int64)[None, :]
    py = 256 * np.arange(H, dtype=np.int64)[:, None]
    for s, (ox, oy) in enumerate(SAMPLE_PATTERNS[samples]):
        x, y = px + ox, py + oy
        inside[s] = True
        for p, q in ((a, b), (b, c), (c, a)):
            dx, dy = xs[q] - xs[p], ys[q] - ys[p]
            e = dx * (y - ys[p]) - dy * (x - xs[p])
            on_edge_is_in = dy < 0 or (dy == 0 and dx > 0)   # a left edge, or a bottom edge
            inside[s] &= (e > 0) | ((e == 0) & on_edge_is_in)
    return inside


def reference_count(xs, ys, tri, samples):
    """How many of each pixel's samples triangle `tri` covers, (H, W)."""
    return reference_inside(xs, ys, tri, samples).sum(axis=0)


def _draw(xs, ys, tris, samples, stepping="incremental"):
    n = len(xs)
    color = np.zeros((H, W, 3), np.float32)
    cover = np.zeros((H, W), np.float32)
    written = rasterize_ms(np.asarray(xs, np.int64), np.asarray(ys, np.int64), np.linspace(0.2, 0.8, n),
                           np.ones(n), np.ones((n, 3)), np.asarray(tris, np.int64).reshape(-1, 3),
                           np.arange(len(tris), dtype=np.int32), samples=samples, color=color, background=(0, 0, 0),
                           cover=cover, image_rows=False, stepping=stepping)
    return color, cover, written


@pytest.mark.parametrize("samples", [4, 16])
def test_two_triangles_of_one_id_resolve_to_the_mean_of_their_own_colors(samples):
    # the two pieces of one clipped face carry one id and colors of their own: a pixel on their
    # shared edge is the mean of its samples' colors, never one piece's color for the whole pixel
    xs = np.array([16, 16 * 20, 16 * 20, 16, 16 * 20, 16], np.int64) * 16
    ys = np.array([16, 16, 16 * 9, 16, 16 * 9, 16 * 9], np.int64) * 16
    colors = np.repeat([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], 3, axis=0)
    color = np.zeros((H, W, 3), np.float32)
    rasterize_ms(xs, ys, np.full(6, 0.5), np.ones(6), colors, np.arange(6).reshape(2, 3), np.full(2, 7, np.int32),
                 samples=samples, color=color, background=(0, 0, 0), image_rows=False)
    red, blue = reference_count(xs, ys, (0, 1, 2), samples), reference_count(xs, ys, (3, 4, 5), samples)
    shared = (red > 0) & (blue > 0)
    assert shared.sum() >= 10
    np.testing.assert_array_equal(color[..., 0], (red / samples).astype(np.float32))
    np.testing.assert_array_equal(color[..., 2], (blue / samples).astype(np.float32))


def _random_triangles(rng, n):
    """Vertices on the 1/16 px grid, some of them off the screen."""
    return rng.integers(-3 * 16, (W + 3) * 16, (n, 3)) * 16, rng.integers(-3 * 16, (H + 3) * 16, (n, 3)) * 16


@pytest.mark.parametrize("samples", [1, 4, 8, 16])
def test_every_sample_is_covered_as_its_half_planes_say(samples):
    rng = np.random.default_rng(samples)
    tx, ty = _random_triangles(rng, 40)
    for xs, ys in zip(tx, ty):
        color, cover, written = _draw(xs, ys, [[0, 1, 2]], samples)
        expected = reference_count(xs, ys, (0, 1, 2), samples)
        np.testing.assert_array_equal(np.round(cover * samples).astype(np.int64), expected)
        # white over black: a pixel resolves to the exact fraction of its samples covered
        np.testing.assert_array_equal(color[..., 0], (expected / samples).astype(np.float32))
        assert written == expected.sum()


def test_the_four_sample_pattern_is_opengls():
    assert SAMPLE_PATTERNS[4] == ((96, 32), (224, 96), (32, 160), (160, 224))   # (0.375, 0.125), ...
    # one sample per pixel at a time: a tiny triangle around each position covers it alone
    for k, (ox, oy) in enumerate(SAMPLE_PATTERNS[4]):
        xs, ys = [256 * 5 + ox - 8, 256 * 5 + ox + 8, 256 * 5 + ox], [256 * 7 + oy - 8, 256 * 7 + oy - 8, 256 * 7 + oy + 8]
        _, cover, written = _draw(xs, ys, [[0, 1, 2]], 4)
        assert written == 1 and cover[7, 5] == 0.25 and cover.sum() == 0.25


@pytest.mark.parametrize("samples", [4, 16])
def test_two_triangles_that_share_an_edge_cover_each_sample_once(samples):
    rng = np.random.default_rng(100 + samples)
    for _ in range(30):
        x, y = _random_triangles(rng, 1)
        xs, ys = np.append(x[0], rng.integers(-48, (W + 3) * 16) * 16), np.append(y[0], rng.integers(-48, (H + 3) * 16) * 16)
        # (0, 1, 2) and (0, 3, 1) lie on either side of the edge 0-1 when 2 and 3 do
        side = lambda p: (xs[1] - xs[0]) * (ys[p] - ys[0]) - (ys[1] - ys[0]) * (xs[p] - xs[0])   # noqa: E731
        if side(2) * side(3) >= 0:
            continue
        first, second = reference_count(xs, ys, (0, 1, 2), samples), reference_count(xs, ys, (0, 3, 1), samples)
        _, cover, written = _draw(xs, ys, [[0, 1, 2], [0, 3, 1]], samples)
        np.testing.assert_array_equal(np.round(cover * samples).astype(np.int64), first + second)
        assert written == first.sum() + second.sum()   # no sample written twice, none missed
        assert (first + second).max() <= samples


def test_the_frame_is_the_same_on_one_thread_and_on_several():
    rng = np.random.default_rng(7)
    tx, ty = _random_triangles(rng, 60)
    xs, ys = tx.reshape(-1), ty.reshape(-1)
    tris = np.arange(len(xs)).reshape(-1, 3)
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = _draw(xs, ys, tris, 4)
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        many = _draw(xs, ys, tris, 4)
    finally:
        numba.set_num_threads(before)
    np.testing.assert_array_equal(one[0], many[0])
    np.testing.assert_array_equal(one[1], many[1])


def test_both_ways_of_stepping_cover_alike():
    rng = np.random.default_rng(11)
    tx, ty = _random_triangles(rng, 20)
    for xs, ys in zip(tx, ty):
        assert np.array_equal(_draw(xs, ys, [[0, 1, 2]], 8)[1], _draw(xs, ys, [[0, 1, 2]], 8, "anchored")[1])


def test_the_single_sampled_rasterizer_keeps_the_same_rule():
    from scanshade.raster.scanline import rasterize

    rng = np.random.default_rng(3)
    tx, ty = _random_triangles(rng, 40)
    for xs, ys in zip(tx, ty):
        _, _, ids, _ = rasterize(np.asarray(xs, np.int64), np.asarray(ys, np.int64), np.full(3, 0.5), np.ones(3),
                                 np.zeros((3, 0)), np.array([[0, 1, 2]]), np.array([0], np.int32), width=W, height=H)
        np.testing.assert_array_equal((ids >= 0).astype(np.int64), reference_count(xs, ys, (0, 1, 2), 1))


def test_fragments_are_one_per_pixel_and_primitive_with_the_samples_each_holds():
    from scanshade.raster.multisample import fragment_pixels, multisample_fragments

    rng = np.random.default_rng(21)
    tx, ty = _random_triangles(rng, 12)
    xs, ys = tx.reshape(-1), ty.reshape(-1)
    tris = np.arange(len(xs)).reshape(-1, 3)
    n_v = len(xs)
    attrs = np.column_stack([np.arange(n_v, dtype=np.float64)] * 2)
    depth, slot = np.empty((H * W, 8), np.float32), np.empty((H * W, 8), np.int8)
    f_attr, f_face, f_weight, start, count, n = multisample_fragments(
        np.asarray(xs, np.int64), np.asarray(ys, np.int64), np.linspace(0.1, 0.9, n_v), np.ones(n_v), attrs, tris,
        np.arange(len(tris), dtype=np.int32), samples=8, width=W, height=H, samples_into=(depth, slot))
    _, cover, _ = _draw(xs, ys, tris, 8)
    held = np.zeros(H * W, np.int64)
    pixels = fragment_pixels(start, count, n)
    np.add.at(held, pixels, f_weight[:n])
    # every covered sample is held by one fragment of its pixel, and no pixel lists a primitive twice
    np.testing.assert_array_equal(held.reshape(H, W), np.round(cover * 8).astype(np.int64))
    assert len(set(zip(pixels.tolist(), f_face[:n].tolist()))) == n and (f_face[n:] == -1).all()
    assert f_weight[:n].min() >= 1 and count.max() <= 8
    # each sample's slot names one of its pixel's fragments, the one whose weight counts it
    assert ((slot >= 0).sum(axis=1) == held).all() and (slot < count[:, None]).all()
    for p in np.flatnonzero(count)[:50]:
        np.testing.assert_array_equal(np.bincount(slot[p][slot[p] >= 0], minlength=count[p]),
                                      f_weight[start[p]:start[p] + count[p]])
    assert (depth[slot < 0] == 1.0).all() and (depth[slot >= 0] < 1.0).all()


@pytest.mark.parametrize("samples", [4, 16])
def test_transparent_lists_hold_the_samples_each_triangle_is_in_front_at(samples):
    """Each listed fragment's mask is its covered samples in front of their own opaque depth (here a
    random 0.25 or 0.75 at every sample, the triangles at 0.5), and every sample so is listed once
    per triangle; the per-sample composite is the one worked out here, sample by sample."""
    from scanshade.effects.blend import collect_sample_fragments, composite_multisampled

    rng = np.random.default_rng(samples + 1)
    tx, ty = _random_triangles(rng, 6)
    xs, ys = tx.reshape(-1), ty.reshape(-1)
    tris = np.arange(len(xs)).reshape(-1, 3)
    sample_depth = rng.choice(np.array([0.25, 0.75], np.float32), (H * W, samples))
    offsets, depth, face, mask, _, pixel = collect_sample_fragments(
        xs, ys, np.full(len(xs), 0.5), np.ones(len(xs)), np.zeros((len(xs), 0)), tris,
        np.arange(len(tris), dtype=np.int32), sample_depth, samples=samples, width=W, height=H)
    behind = (sample_depth > 0.5).T.reshape(samples, H, W)
    expected = {}
    for t, tri in enumerate(tris):
        front = reference_inside(xs, ys, tri, samples) & behind
        bits = (front * (1 << np.arange(samples))[:, None, None]).sum(axis=0)
        for p in np.flatnonzero(bits):
            expected[(int(p), t)] = int(bits.reshape(-1)[p])
    assert len(expected) > 50
    assert {(int(p), int(f)): int(m) for p, f, m in zip(pixel, face, mask)} == expected
    assert len(face) == len(expected) and (depth == 0.5).all()

    # composite: opaque grey samples (slot 0 of one opaque fragment a pixel), each triangle's layer
    # a color of its own at alpha 0.5, in submission order at equal depth (ties by color)
    colors = rng.random((len(tris), 3)).astype(np.float32)
    frame = np.zeros((H, W, 3), np.float32)
    cover = np.zeros((H, W), np.float32)
    opaque = (np.arange(H * W, dtype=np.int64), np.zeros((H * W, samples), np.int8),
              np.full((H * W, 3), 0.4, np.float32), np.zeros(3, np.float32))
    composite_multisampled(offsets, depth, mask, colors[face], np.full(len(face), 0.5, np.float32), opaque,
                           frame, cover)
    for p in {p for p, _ in expected}:
        layers = sorted((t for q, t in expected if q == p), key=lambda t: tuple(colors[t]), reverse=True)
        total = np.zeros(3)
        for s in range(samples):
            c = np.full(3, 0.4)
            for t in layers:   # back to front: the larger color counts as the farther of a tie
                if expected[(p, t)] >> s & 1:
                    c = 0.5 * colors[t] + 0.5 * c
            total += c
        np.testing.assert_allclose(frame.reshape(-1, 3)[p], total / samples, atol=1e-6)
    assert (cover == 0).sum() == H * W - len({p for p, _ in expected})   # pixels without layers untouched
    assert np.allclose(cover[cover > 0], 1.0)   # opaque samples stay opaque under any layer
