"""Each way of stepping against exact interpolation, on spans and edges of 16 to 16384 px.

The reference is the exact interpolant of the snapped triangle: barycentric
weights from the exact integer edge functions, in NumPy. The rasterizer
writes into float64 attribute buffers, so what is measured is the
stepping's own error, not float32 storage. Each way has the bound of
raster/scanline.py's precision essay, a function of the distance from the
anchor: b blocks of 8 px along the span, m rows down the edge (the walk
anchors at a triangle's first row in each 16-row band, so m < 16). The
signature: the stepped ways' error grows with the distance from the
anchor and starts afresh at each anchor; the anchored way's stays flat.
"""

import numpy as np
import pytest

from robusthelp import barycentric_grid, raster_fixed, snapped
from robusthelp import one_thread  # noqa: F401  (autouse: the module's kernels on one thread)
from scanshade.raster.scanline import BAND

U = 2.0 ** -53
U32 = 2.0 ** -24
LONG = 16384
ROWS = 8
VALUES = np.array([[0.1, 0.3, 0.50], [1.7, 0.3, 0.54], [0.1, 1.3, 0.50]])   # a ramp across, one down, a faint one


def bound(way, m, b, k, scale, r):
    """The essay's bound on |drawn - exact| at a pixel b blocks (k px) along its span, m rows below its anchor."""
    if way == "anchored":
        return 12 * U * (scale + r) + 6 * U * scale
    if way == "incremental":
        return U * (14 + 7 * m + b) * scale + 10 * U * r + 6 * U * scale
    return U32 * (2 + k + 2 * m) * scale + U32 * r + 6 * U * scale


def draw(width, height, way, corners, perspective=False, w=None):
    """A triangle over the frame: (drawn float64 attributes, exact, covered mask, rows since anchor, x from span start)."""
    fixed = snapped(np.asarray(corners, float))
    iw = None if w is None else 1.0 / np.asarray(w)
    _, attr, ids, _ = raster_fixed(fixed, [[0, 1, 2]], width, height, attrs=VALUES, iw=iw, perspective=perspective,
                                   attr_buf=np.zeros((height, width, 3)), stepping=way)
    mask = ids >= 0
    lam = barycentric_grid(fixed, width, height)
    if perspective:
        weights = lam / np.asarray(w)
        exact = (weights @ VALUES) / weights.sum(axis=-1, keepdims=True)
    else:
        exact = lam @ VALUES
    first_x = np.where(mask.any(axis=1), mask.argmax(axis=1), 0)
    x_from_start = np.arange(width)[None, :] - first_x[:, None]
    rows = np.flatnonzero(mask.any(axis=1))
    first_in_band = {}
    for y in rows:
        first_in_band.setdefault(y // BAND, y)
    m = np.array([y - first_in_band.get(y // BAND, y) for y in range(height)])[:, None] * np.ones((1, width), int)
    return attr, exact, mask, m, x_from_start


def errors(way, width, height, corners, **kw):
    attr, exact, mask, m, k = draw(width, height, way, corners, **kw)
    scale = np.abs(VALUES).max(axis=0)
    r = np.ptp(VALUES, axis=0)
    err = np.abs(attr - exact)
    limit = np.broadcast_to(bound(way, m[..., None], k[..., None] // 8, k[..., None], scale, r), err.shape)
    return err, limit, mask, m, k


WAYS = ("incremental", "anchored", "incremental-float32")
WIDE = [[0.0, 0.0], [2.0 * LONG, 0.0], [0.0, 2.0 * ROWS]]          # every row one span of the whole width
CLIPPED = [[-3000.0, -1.0], [LONG + 3000.0, -0.5], [LONG / 2, 40.0]]  # every span clipped on the left


@pytest.mark.parametrize("way", WAYS)
@pytest.mark.parametrize("width", [16, 256, 4096, LONG])
def test_spans_stay_within_each_ways_bound(way, width):
    err, limit, mask, _, _ = errors(way, width, ROWS, [[0.0, 0.0], [2.0 * width, 0.0], [0.0, 2.0 * ROWS]])
    assert mask.all()
    assert (err <= limit).all(), (err.max(), (err - limit).max())


@pytest.mark.parametrize("way", WAYS)
def test_edges_of_16384_rows_stay_within_each_ways_bound(way):
    tall = [[0.0, 0.0], [2.0 * ROWS, 0.0], [0.0, 2.0 * LONG]]        # the left edge runs down every row
    err, limit, mask, m, _ = errors(way, ROWS, LONG, tall)
    assert mask.all() and m.max() == BAND - 1
    assert (err <= limit).all()


@pytest.mark.parametrize("way", WAYS)
def test_spans_clipped_on_the_left_and_perspective_stay_within_bound(way):
    err, _, mask, _, k = errors(way, 2048, 32, CLIPPED, perspective=True, w=[1.0, 3.0, 2.0])
    scale = np.abs(VALUES).max()
    assert mask[:, 0].sum() >= 10 and mask.sum() > 20000   # rows clipped on the left, long spans
    factor = 3.0 / 1.0   # w_max / w_min: the divide's amplification
    limit = factor * bound(way, BAND - 1, k[..., None] // 8, k[..., None], scale, scale) + 60 * U * scale * factor
    limit = np.broadcast_to(limit, err.shape)
    assert (err[mask] <= limit[mask]).all()


def test_the_default_is_within_1e10_of_max_c_at_16384_px():
    err, _, mask, _, _ = errors("incremental", LONG, ROWS, WIDE)
    assert mask.all()
    assert err.max() / np.abs(VALUES).max() <= 1e-10


def test_stepped_error_grows_along_the_span_and_the_anchored_stays_flat():
    near, far = slice(0, 64), slice(LONG - 4096, LONG)
    growth = {}
    for way in WAYS:
        err, _, _, _, _ = errors(way, LONG, ROWS, WIDE)
        growth[way] = (err[:, near].max(), err[:, far].max())
    inc_near, inc_far = growth["incremental"]
    assert inc_far > 20 * inc_near and inc_far < 1e-12
    f32_near, f32_far = growth["incremental-float32"]
    assert f32_far > 20 * f32_near and f32_far > 1e-5
    anc_near, anc_far = growth["anchored"]
    assert anc_far <= 2 * max(anc_near, 4 * U)
    assert anc_far < inc_far / 20


def test_stepped_error_starts_afresh_at_each_anchor():
    # Clipped on the left, every span starts from an anchor at x = 0: its first pixel is as exact as an anchor.
    err, _, mask, _, k = errors("incremental", LONG, 32, CLIPPED)
    clipped = np.flatnonzero(mask[:, 0])      # the left edge is off screen in these rows
    assert len(clipped) >= 8 and mask[clipped, :8192].all()
    anchor_err = err[clipped, 0].max()
    assert anchor_err <= 8 * U * np.abs(VALUES).max()
    assert err[clipped, 4096:8192].max() > 20 * max(anchor_err, U)
    # Each row's span starts from its own value: the error at a span's first pixel is the anchor's
    # (or, on a row stepped down the edge, within a few roundings of it), however far the last span went.
    err, _, mask, m, _ = errors("incremental", LONG, ROWS, WIDE)
    assert err[:, 0].max() <= 16 * U * np.abs(VALUES).max() < err[:, -1].max() / 10


def test_the_float32_stepper_drifts_visibly_in_8bit_output_on_a_faint_ramp():
    def eight_bit(values):
        return np.floor(np.clip(values, 0.0, 1.0) * 255.0 + 0.5)

    fixed = snapped(np.asarray(WIDE, float))
    lam = barycentric_grid(fixed, LONG, ROWS)
    exact = eight_bit((lam @ VALUES)[..., 2])    # the faint ramp, 0.50 to 0.52 across the frame
    differ = {}
    for way in WAYS:
        _, attr, _, _ = raster_fixed(fixed, [[0, 1, 2]], LONG, ROWS, attrs=VALUES, perspective=False, stepping=way)
        differ[way] = eight_bit(attr[..., 2]) != exact
    assert differ["anchored"].sum() <= 8 and differ["incremental"].sum() <= 8   # float32 storage ties at most
    f32 = differ["incremental-float32"]
    assert f32[:, :256].sum() == 0 and f32[:, -4096:].sum() > 1000
