"""vecmath.power against numpy.power, vecmath.direction against D / |D|: the bounds its note states."""

import numpy as np
from numba import njit

from scanshade.shading.vecmath import direction, power


@njit(cache=True, error_model="numpy")
def _powers(x, e, out):
    for i in range(x.shape[0]):
        out[i] = power(x[i], e[i])


@njit(cache=True, error_model="numpy")
def _directions(d, out):
    for i in range(d.shape[0]):
        out[i, 0], out[i, 1], out[i, 2], out[i, 3] = direction(d[i, 0], d[i, 1], d[i, 2])


def powers(x, e):
    x, e = np.broadcast_arrays(np.asarray(x, float), np.asarray(e, float))
    out = np.empty(x.shape)
    _powers(np.ascontiguousarray(x), np.ascontiguousarray(e), out)
    return out


def test_power_is_within_its_stated_bound_over_the_lighting_range():
    rng = np.random.default_rng(3)
    x, e = rng.random(1_000_000), rng.random(1_000_000) * 128.0
    got, want = powers(x, e), np.power(x, e)
    significant = want > 1e-15
    assert np.max(np.abs(got - want)[significant] / want[significant]) < 5e-11
    assert np.max(np.abs(got - want)) < 1e-12


def test_power_at_its_worst_case_is_within_the_overall_bound():
    # the series' largest error: mantissas just below sqrt(2), times e = 128
    x = np.nextafter(np.sqrt(2.0) / 2.0 ** np.arange(1, 6), 0.0)
    got, want = powers(x, 128.0), np.power(x, 128.0)
    assert np.max(np.abs(got - want) / want) < 6e-11


def test_power_edges_are_those_of_c():
    assert powers([0.0, 0.0, 0.3, 1.0, 1.0], [0.0, 2.5, 0.0, 0.0, 77.7]).tolist() == [1.0, 0.0, 1.0, 1.0, 1.0]
    tiny = powers([1e-310, 5e-324], [0.5, 0.01])          # subnormal bases are scaled, not lost
    np.testing.assert_allclose(tiny, [1e-155, 5e-324 ** 0.01], rtol=1e-12)
    assert powers([1e-200], [2.0])[0] == 0.0              # below 2**-1022: zero
    assert np.isnan(powers([np.nan], [3.0])[0]) and np.isnan(powers([0.5], [np.nan])[0])
    np.testing.assert_allclose(powers([0.5, 0.25], [1.0, 0.5]), [0.5, 0.5], rtol=1e-15)


def test_direction_is_a_unit_vector_and_the_distance_at_every_scale():
    rng = np.random.default_rng(4)
    d = rng.normal(size=(3000, 3)) * 10.0 ** rng.uniform(-300, 300, size=(3000, 1))
    out = np.empty((3000, 4))
    _directions(d, out)
    big = np.max(np.abs(d), axis=1, keepdims=True)
    length = big[:, 0] * np.linalg.norm(d / big, axis=1)
    np.testing.assert_allclose(out[:, :3], d / big / np.linalg.norm(d / big, axis=1, keepdims=True), atol=1e-15)
    np.testing.assert_allclose(out[:, 3], length, rtol=1e-15)


def test_direction_of_nothing_or_of_infinity_is_zero():
    d = np.array([[0.0, 0.0, 0.0], [np.inf, 1.0, 0.0], [5e-324, 0.0, 0.0], [1.7e308, 1.7e308, 0.0]])
    out = np.empty((4, 4))
    _directions(d, out)
    assert out[0].tolist() == [0.0, 0.0, 0.0, 0.0]
    assert out[1, :3].tolist() == [0.0, 0.0, 0.0] and out[1, 3] == np.inf
    assert out[2].tolist() == [1.0, 0.0, 0.0, 5e-324]     # the smallest subnormal still has a direction
    np.testing.assert_allclose(out[3, :3], [2 ** -0.5, 2 ** -0.5, 0.0], rtol=1e-15)
    assert out[3, 3] == np.inf                             # |D| itself overflows: inf, not NaN
