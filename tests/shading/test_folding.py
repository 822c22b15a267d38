"""The plan's bits fold before typing: a branch a literal switches off is never typed or compiled."""

import numpy as np
import pytest
from numba import literally, njit
from numba.core.errors import TypingError

from scanshade.shading.folding import PlanCompiler
from scanshade.shading.variants import call_variant

SQUARE, NEGATE = 1, 2


@njit(cache=True, pipeline_class=PlanCompiler)
def _switched(x, features):
    literally(features)
    y = x
    if (features & SQUARE) != 0:
        y = y * y
    on = (features & NEGATE) != 0 and x > 0.0
    if on:
        y = -y
    if not (features & 4) == 0:
        y = y + "an ill-typed sum: compiled only if the bit were on"
    return y


@njit(cache=True, pipeline_class=PlanCompiler)
def _inlined_switch(x, features):
    literally(features)
    return _helper(x, features)


@njit(cache=True, inline="always")
def _helper(x, features):
    if (features & 4) != 0:
        return x + "ill-typed"
    return x * 2.0


@pytest.mark.parametrize("features, want", [(0, 3.0), (SQUARE, 9.0), (NEGATE, -3.0), (SQUARE | NEGATE, -9.0)])
def test_each_variant_computes_its_bits(features, want):
    assert call_variant(_switched, 1, 3.0, features) == want
    assert call_variant(_switched, 1, -3.0, features) == (9.0 if features & SQUARE else -3.0)


def test_a_switched_off_branch_is_not_typed():
    # Numba alone types every branch, and the ill-typed sum would fail even where its bit is clear.
    assert call_variant(_switched, 1, 2.0, SQUARE) == 4.0
    with pytest.raises(TypingError):
        call_variant(_switched, 1, 2.0, 4)


def test_branches_of_inlined_helpers_fold_too():
    assert call_variant(_inlined_switch, 1, 1.5, 0) == 3.0
    with pytest.raises(TypingError):
        call_variant(_inlined_switch, 1, 1.5, 4)


@njit(cache=True, pipeline_class=PlanCompiler)
def _chained(x, features):
    literally(features)
    on = (features & SQUARE) != 0 and x > 0.0
    mask = 4 if on else NEGATE
    if (mask & 4) != 0:     # known only once the branch on `on` is gone (without SQUARE)
        return x + "ill-typed"
    return x


def test_a_fold_that_a_prune_made_possible_is_made():
    assert call_variant(_chained, 1, 2.0, 0) == 2.0
    with pytest.raises(TypingError):    # `on` is x > 0, known at run time only
        call_variant(_chained, 1, 2.0, SQUARE)


def test_a_plain_call_is_compiled_for_the_literal_too():
    # called the ordinary way, with an int, literally() has Numba compile for the literal value
    assert _switched(np.float64(2.0), SQUARE) == 4.0
