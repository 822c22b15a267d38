"""Hard case 2: slivers and needles: no division blow-up, no overshoot, the fill rule still exact.

Coverage is decided on the snapped triangle (a triangle whose snapped
vertices are collinear draws nothing), and must equal the exact edge
function reference pixel for pixel. Every value written is finite and
inside its vertices' range (as float32 holds it); in float64 buffers it is
also within the precision essay's bound of the exact rational interpolant,
12u (max|c_i| + r), however thin the triangle and however far its
vertices reach into the guard band.
"""

from fractions import Fraction

import numpy as np
from hypothesis import given, strategies as st

from robusthelp import (assert_finite_in_range, cover_once, covered_exact, egcd, examples, exact_barycentric,
                        lattice_slivers, raster_fixed, snapped, thin_triangles)
from robusthelp import one_thread  # noqa: F401  (autouse: the module's kernels on one thread)

U = 2.0 ** -53
W = H = 32

values = st.tuples(st.floats(0.0, 1.0), st.floats(0.0, 1.0), st.floats(0.0, 1.0))
depths = st.tuples(*[st.floats(0.0, 0.999)] * 3)     # below the cleared depth 1, so LESS never hides coverage


WAYS = ("incremental", "anchored", "incremental-float32")


def check_triangle(fixed, z, w, attrs, perspective, stepping="incremental"):
    depth, attr, ids, frags = raster_fixed(fixed, [[0, 1, 2]], W, H, z=z, iw=1.0 / w, attrs=attrs,
                                           perspective=perspective, stepping=stepping)
    mask = ids >= 0
    np.testing.assert_array_equal(mask, covered_exact(fixed, (0, 1, 2), W, H))
    assert frags == mask.sum()
    assert_finite_in_range(depth[mask], z.min(), z.max())
    assert (depth[~mask] == 1.0).all() and (attr[~mask] == 0.0).all()
    for c in range(attrs.shape[1]):
        assert_finite_in_range(attr[mask][:, c], attrs[:, c].min(), attrs[:, c].max())
    return mask


def exact_errors(fixed, z, attrs, mask, stepping):
    """(depth error, attribute error) of a screen-linear raster against exact rationals.

    Attributes go to a float64 buffer, so their error is the stepping's own;
    depth is always stored in float32.
    """
    buf = np.zeros((H, W, attrs.shape[1]))
    depth, _, ids, _ = raster_fixed(fixed, [[0, 1, 2]], W, H, z=z, attrs=attrs, perspective=False,
                                    attr_buf=buf, stepping=stepping)
    assert ((ids >= 0) == mask).all()
    worst_z = worst_a = 0.0
    for y, x in zip(*np.nonzero(mask)):
        lam = exact_barycentric(fixed, (0, 1, 2), x, y)
        exact = [float(sum(l * Fraction(float(v)) for l, v in zip(lam, attrs[:, c]))) for c in range(attrs.shape[1])]
        worst_a = max(worst_a, float(np.abs(buf[y, x] - exact).max()))
        worst_z = max(worst_z, abs(float(depth[y, x]) - float(sum(l * Fraction(float(v)) for l, v in zip(lam, z)))))
    return worst_z, worst_a


@examples(150)
@given(tri=thin_triangles(W, H), z=depths, w=st.tuples(*[st.floats(0.01, 100.0)] * 3),
       a=st.tuples(values, values, values), perspective=st.booleans(), stepping=st.sampled_from(WAYS))
def test_thin_float_triangles_cover_exactly_and_never_overshoot(tri, z, w, a, perspective, stepping):
    fixed = snapped(tri)
    check_triangle(fixed, np.array(z), np.array(w), np.array(a), perspective, stepping)


@examples(120)
@given(fixed=lattice_slivers(W, H), z=depths, a=st.tuples(values, values, values), perspective=st.booleans(),
       stepping=st.sampled_from(WAYS))
def test_lattice_slivers_with_far_vertices_stay_exact(fixed, z, a, perspective, stepping):
    z, attrs = np.array(z), np.array(a)
    mask = check_triangle(fixed, z, np.array([1.0, 2.0, 4.0]), attrs, perspective, stepping)
    if mask.any() and not perspective:
        err_z, err_a = exact_errors(fixed, z, attrs, mask, stepping)
        scale, r = np.abs(attrs).max(), np.ptp(attrs, axis=0).max()
        # the essay's bound of the way, at most 15 rows and 4 blocks of 8 from an anchor in 32 x 32
        bound = {"anchored": 12 * U * (scale + r), "incremental": U * (14 + 7 * 15 + 4) * scale + 10 * U * r,
                 "incremental-float32": 2.0 ** -24 * ((2 + 32 + 2 * 15) * scale + r)}[stepping]
        assert err_a <= bound + 4 * U     # + the reference's own rounding
        assert err_z <= 2.0 ** -24 + 12 * U * 2                          # + float32's half ulp below 1


def test_the_thinnest_covering_sliver_reaching_across_the_guard_band():
    # Doubled area 1 (in 1/256 px units), 2^19 px long, a vertex on the center of pixel (5, 7):
    # gradients of about 2^35 per pixel. Before each row was anchored from exact edge
    # functions, depth here could come out as -2.0 or 4.0 and the pixel be lost to the depth test.
    c = np.array([5 * 256 + 128, 7 * 256 + 128])
    d = np.array([2 ** 27 - 1, 2 ** 26 - 1])          # coprime: no other lattice point on the long edge
    assert np.gcd(*d) == 1
    _, x, y = egcd(int(d[0]), int(d[1]))
    z = np.array([0.1, 0.9, 0.5])
    attrs = np.array([[0.0], [1.0], [0.25]])
    drawn = 0
    for sx, sy, way in [(sx, sy, way) for sx in (1, -1) for sy in (1, -1) for way in WAYS]:
        flip = np.array([sx, sy])
        fixed = np.array([c - d * flip, c + np.array([-y, x]) * flip, c])
        mask = check_triangle(fixed, z, np.ones(3), attrs, False, way)
        if mask[7, 5]:
            depth, attr, _, _ = raster_fixed(fixed, [[0, 1, 2]], W, H, z=z, attrs=attrs, perspective=False,
                                             stepping=way)
            lam = [float(l) for l in exact_barycentric(fixed, (0, 1, 2), 5, 7)]
            assert abs(depth[7, 5] - np.dot(lam, z)) < 1e-7
            assert abs(attr[7, 5, 0] - np.dot(lam, attrs[:, 0])) < 1e-7
            drawn += 1
    assert drawn >= len(WAYS)


@examples(25)
@given(n=st.integers(50, 400), x0=st.floats(0.0, 1.0), y0=st.floats(0.0, 1.0))
def test_a_fan_of_needles_covers_its_square_exactly_once(n, x0, y0):
    # n triangles from one corner to the far sides of a 24-px square: the thinnest are far
    # below a pixel wide, yet every center inside is covered once and once only.
    lo, hi = np.array([4.0 + x0, 4.0 + y0]), np.array([28.0 + x0, 28.0 + y0])
    t = np.linspace(0.0, 1.0, n // 2 + 1)
    far = np.vstack((np.column_stack((np.full_like(t, hi[0]), lo[1] + t * (hi[1] - lo[1]))),
                     np.column_stack((hi[0] - t[1:] * (hi[0] - lo[0]), np.full_like(t[1:], hi[1])))))
    pts = np.vstack((lo, far))
    tris = np.array([[0, i, i + 1] for i in range(1, len(pts) - 1)])
    fixed = snapped(pts)
    mask, frags = cover_once(fixed, tris, W, H)
    assert frags == mask.sum()
    yy, xx = np.mgrid[0:H, 0:W] + 0.5
    inside = (xx > lo[0] + 0.01) & (xx < hi[0] - 0.01) & (yy > lo[1] + 0.01) & (yy < hi[1] - 0.01)
    outside = (xx < lo[0] - 0.01) | (xx > hi[0] + 0.01) | (yy < lo[1] - 0.01) | (yy > hi[1] + 0.01)
    assert mask[inside].all() and not mask[outside].any()
