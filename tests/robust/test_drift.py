"""Hard case 1: 16384-px spans and 16384-row edges, at any subpixel offset, within bound.

The stepped value at every covered pixel is compared with the exact
interpolant of the snapped triangle (barycentric weights from exact integer
edge functions). Bounds: within 1e-4 of the value range in the renderer's
own float32 buffers (the required bound), and within the float64 bound of
raster/scanline.py's precision essay, 12u (max|c_i| + r) screen-linear and
60u max|c_i| w_max / w_min perspective, when the attribute buffer is float64
(the reference's own rounding, below 6u max|c_i|, is allowed on top) in
the anchored way, whose bound depends on neither the span's length nor
the edge's height. The stepped ways' bounds grow with the distance from
the anchor: tests/robust/test_stepping.py.
"""

import numpy as np
import pytest
from hypothesis import given, strategies as st

from robusthelp import assert_finite_in_range, barycentric_grid, examples, raster_fixed, snapped
from robusthelp import one_thread  # noqa: F401  (autouse: the module's kernels on one thread)

U = 2.0 ** -53
LONG = 16384
SHORT = 8

# Triangle shapes in a (LONG x SHORT) frame, before the offset: the long axis is x.
SHAPES = {
    "right": [[0.0, 0.0], [LONG, 0.0], [0.0, SHORT]],            # spans shrink from 16384 to 0
    "sheared": [[0.0, 0.0], [LONG, SHORT], [0.0, SHORT]],        # the long edge crosses every row
    "overhang": [[-3000.0, -1.0], [LONG + 3000.0, -0.5], [LONG / 2, 40.0]],  # every span is the whole row
    "wedge": [[-1.0, 4.0], [LONG + 1.0, -2.0], [LONG + 1.0, SHORT + 2.0]],   # spans grow along x
}

offsets = st.tuples(st.floats(0.0, 1.0, exclude_max=True), st.floats(0.0, 1.0, exclude_max=True))


def exact_values(lam, vals, w, perspective):
    if perspective:
        weights = lam / w
        return (weights @ vals) / weights.sum(axis=-1, keepdims=True)
    return lam @ vals


def draw(shape, offset, tall, seed, perspective, float64_buffer, stepping="incremental"):
    rng = np.random.default_rng(seed)
    pts = np.array(SHAPES[shape]) + np.asarray(offset)
    width, height = (LONG, SHORT) if not tall else (SHORT, LONG)
    if tall:
        pts = pts[:, ::-1]                    # the long axis becomes y
    fixed = snapped(pts)
    z = rng.uniform(0.0, 1.0, 3)
    w = rng.uniform(0.5, 4.0, 3)
    vals = rng.uniform(-1.0, 1.0, (3, 4))
    buf = np.zeros((height, width, 4)) if float64_buffer else None
    depth, attr, ids, frags = raster_fixed(fixed, [[0, 1, 2]], width, height, z=z, iw=1.0 / w, attrs=vals,
                                           perspective=perspective, attr_buf=buf, stepping=stepping)
    mask = ids >= 0
    lam = barycentric_grid(fixed, width, height)[mask]
    return fixed, z, w, vals, depth, attr, mask, lam


@examples(24)
@given(shape=st.sampled_from(sorted(SHAPES)), tall=st.booleans(), offset=offsets,
       seed=st.integers(0, 2 ** 32 - 1), perspective=st.booleans(), stepping=st.sampled_from(["incremental", "anchored"]))
def test_float32_buffers_stay_within_1e4_of_the_range(shape, tall, offset, seed, perspective, stepping):
    fixed, z, w, vals, depth, attr, mask, lam = draw(shape, offset, tall, seed, perspective, False, stepping)
    assert mask.sum() > 16384 * 2                 # really long spans (or tall edges)
    r = vals.max(axis=0) - vals.min(axis=0)
    err = np.abs(attr[mask] - exact_values(lam, vals, w, perspective)) / r
    assert err.max() <= 1e-4
    assert np.abs(depth[mask] - lam @ z).max() <= 1e-4 * np.ptp(z)
    assert_finite_in_range(depth, min(z.min(), 1.0), 1.0)
    for c in range(vals.shape[1]):
        assert_finite_in_range(attr[mask][:, c], vals[:, c].min(), vals[:, c].max())


@pytest.mark.parametrize("tall", [False, True], ids=["16384x8", "8x16384"])
@pytest.mark.parametrize("shape", sorted(SHAPES))
@pytest.mark.parametrize("perspective", [False, True], ids=["screen", "perspective"])
def test_float64_anchored_way_meets_the_essays_bound_at_every_span_length(shape, tall, perspective):
    # The anchored way's bound is flat in the span's length; the stepped ways': test_stepping.py.
    worst = 0.0
    for seed, offset in enumerate([(1 / 512, 255 / 256), (0.3141, 0.2718)]):
        fixed, z, w, vals, _, attr, mask, lam = draw(shape, offset, tall, seed, perspective, True, "anchored")
        err = np.abs(attr[mask] - exact_values(lam, vals, w, perspective))
        scale = np.abs(vals).max(axis=0)
        r = vals.max(axis=0) - vals.min(axis=0)
        if perspective:
            bound = (60 + 6) * U * scale * w.max() / w.min()
        else:
            bound = 12 * U * (scale + r) + 6 * U * scale
        assert (err <= bound).all(), (err.max(axis=0), bound)
        worst = max(worst, float((err / r).max()))
    assert worst < 1e-13
