"""Hard case 8 (triangles): random triangles, the hard cases among them, never crash the pipeline.

Batches of triangles in clip space (vertices near and far, behind the eye,
w of either sign or 0, NaN and inf, slivers, shared vertices) go through the
pipeline's own clipping, divide and snap, and the rasterizer. Bounds: no
exception; snapped coordinates below 2^28; every depth finite and in 0..1,
every attribute finite and within its source triangle's vertex range; a
pixel is written only by a triangle whose snapped piece covers it by the
exact edge function rule (no pixel outside any coverage).
"""

import os

import numpy as np
import pytest
from hypothesis import given, strategies as st

from robusthelp import covered_exact, examples, lattice_slivers, raster_fixed, snapped, thin_triangles
from robusthelp import one_thread  # noqa: F401  (autouse: the module's kernels on one thread)

from scanshade import frame
from scanshade.geometry.clip import clip_triangles

W, H = 24, 20

finite = st.one_of(st.floats(-2.0, 2.0), st.floats(-1e9, 1e9), st.sampled_from([0.0, -0.0, 1e-300, 1e300]))
special = st.sampled_from([np.nan, np.inf, -np.inf])
component = st.one_of(finite, finite, finite, finite, finite, finite, finite, special)
clip_vertex = st.tuples(component, component, component,
                        st.one_of(st.floats(0.01, 10.0), st.floats(0.01, 10.0), st.floats(-10.0, 10.0),
                                  st.sampled_from([0.0, 1e-12, np.nan])))


def from_window(points, w=1.0):
    """Clip coordinates of window points (z = 0) at clip-space w."""
    p = np.asarray(points, dtype=np.float64)
    return np.column_stack(((2 * p[:, 0] / W - 1) * w, (2 * p[:, 1] / H - 1) * w, np.zeros(len(p)), np.full(len(p), w)))


@st.composite
def batches(draw):
    """(clip positions (V, 4), triangles (T, 3)): random vertices, slivers and needles, shared indices."""
    pieces = []
    for _ in range(draw(st.integers(1, 6))):
        kind = draw(st.sampled_from(["clip", "clip", "thin", "lattice"]))
        if kind == "clip":
            pieces.append(np.array(draw(st.lists(clip_vertex, min_size=3, max_size=3)), dtype=np.float64))
        elif kind == "thin":
            pieces.append(from_window(draw(thin_triangles(W, H)), draw(st.floats(0.1, 10.0))))
        else:
            pieces.append(from_window(draw(lattice_slivers(W, H, reach=2 ** 24)) / 256.0))
    pos = np.vstack(pieces)
    n = len(pos)
    own = np.arange(n).reshape(-1, 3)
    mixed = draw(st.lists(st.lists(st.integers(0, n - 1), min_size=3, max_size=3), max_size=6))
    tris = np.vstack([own] + ([np.array(mixed)] if mixed else []))
    return pos, tris


@examples(150)
@given(batch=batches(), perspective=st.booleans(), seed=st.integers(0, 2 ** 32 - 1))
def test_random_triangles_never_crash_nor_leave_their_coverage(batch, perspective, seed):
    pos, tris = batch
    attrs = np.random.default_rng(seed).uniform(-1.0, 1.0, (len(pos), 2))
    with np.errstate(all="ignore"):          # inf - inf in the clipper's distances, on purpose
        cpos, cattr, ctris, src = clip_triangles(pos, attrs, tris, W, H)
        xs, ys, zs, iws = frame.window(cpos, W, H)
    used = np.unique(ctris)
    if len(used):
        assert np.isfinite(cpos[used]).all() and (cpos[used, 3] > 0).all()
        assert np.abs(xs[used]).max() < 2 ** 28 and np.abs(ys[used]).max() < 2 ** 28
    fixed = np.column_stack((xs, ys))
    depth, attr, ids, frags = raster_fixed(fixed, ctris, W, H, z=zs, iw=iws, attrs=cattr, perspective=perspective)
    assert np.isfinite(depth).all() and (depth >= 0).all() and (depth <= 1).all()
    assert np.isfinite(attr).all()
    for t in np.unique(ids[ids >= 0]):
        mine = ids == t
        assert not (mine & ~covered_exact(fixed, ctris[t], W, H)).any(), "a pixel outside its triangle"
        source = attrs[tris[src[t]]]
        lo, hi = np.float32(source.min(axis=0)), np.float32(source.max(axis=0))
        assert (attr[mine] >= lo).all() and (attr[mine] <= hi).all(), "an attribute outside its vertices' range"
    assert frags >= (ids >= 0).sum()


@examples(40)
@given(points=st.lists(st.tuples(st.floats(-40.0, 60.0), st.floats(-40.0, 60.0)), min_size=3, max_size=30),
       data=st.data())
def test_random_window_triangles_over_shared_vertices_cover_by_the_exact_rule(points, data):
    # Without clipping: any triangles over a common vertex pool, degenerate ones included;
    # each pixel's winner covers it, and a pixel nobody covers stays clear.
    fixed = snapped(points)
    n = len(fixed)
    tris = np.array(data.draw(st.lists(st.lists(st.integers(0, n - 1), min_size=3, max_size=3),
                                       min_size=1, max_size=20)))
    depth, _, ids, frags = raster_fixed(fixed, tris, W, H, z=np.linspace(0.1, 0.9, n))
    union = np.zeros((H, W), bool)
    for t, tri in enumerate(tris):
        cover = covered_exact(fixed, tri, W, H)
        assert not ((ids == t) & ~cover).any()
        union |= cover
    np.testing.assert_array_equal(ids >= 0, union)
    assert np.isfinite(depth).all()


@pytest.mark.skipif(os.environ.get("NUMBA_BOUNDSCHECK") != "1", reason="only the bounds-checked pass can tell")
def test_in_the_bounds_checked_pass_the_rasterizers_own_kernel_checks():
    # tests/raster's probe shows that Numba honours the setting for a fresh function; this
    # one shows that the project's own cached kernel was compiled with it too (a cache
    # shared with an unchecked run would hand back unchecked code).
    from scanshade.raster.spans import depth_span

    depth = np.ones((4, 4), np.float32)
    chan = np.zeros(2)
    target = (False, depth, np.zeros((4, 4, 0), np.float32), np.full((4, 4), -1, np.int32))
    with pytest.raises(IndexError):
        depth_span(7, 0, 0, 2, 8, chan, chan, 0.0, np.zeros(2), np.ones(2), np.int32(0), False, target)
