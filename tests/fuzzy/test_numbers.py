"""Four-tuple fuzzy numbers and quantity spaces (Sec. II-C) against independent oracles."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fqhma.fuzzy.numbers import FuzzyNumber, quantity_space

finite = st.floats(-50, 50, allow_nan=False, allow_infinity=False)
spread = st.floats(0, 10, allow_nan=False, allow_infinity=False)


@st.composite
def fuzzy(draw, positive=False):
    a = draw(st.floats(0.5, 50) if positive else finite)
    w = draw(st.floats(0, 20))
    alpha = draw(st.floats(0, a - 0.01) if positive else spread)
    return FuzzyNumber(a, a + w, alpha, draw(spread))


# --- the oracle: plain interval arithmetic on python floats, written independently of the class
def i_add(x, y):
    return (x[0] + y[0], x[1] + y[1])


def i_sub(x, y):
    return (x[0] - y[1], x[1] - y[0])


def i_mul(x, y):
    p = [x[0] * y[0], x[0] * y[1], x[1] * y[0], x[1] * y[1]]
    return (min(p), max(p))


def i_div(x, y):
    assert not (y[0] <= 0 <= y[1])
    q = [x[0] / y[0], x[0] / y[1], x[1] / y[0], x[1] / y[1]]
    return (min(q), max(q))


def cut(f, level):
    lo, hi = f.cut(level)
    return (float(lo), float(hi))


def close(u, v):
    tol = 1e-9 * (1 + max(abs(u[0]), abs(u[1]), abs(v[0]), abs(v[1])))
    return abs(u[0] - v[0]) <= tol and abs(u[1] - v[1]) <= tol


@settings(max_examples=150, deadline=None)
@given(fuzzy(), fuzzy())
def test_add_sub_mul_match_interval_arithmetic_at_0_and_1_cuts(m, n):
    for level in (0.0, 1.0):
        assert close(cut(m + n, level), i_add(cut(m, level), cut(n, level)))
        assert close(cut(m - n, level), i_sub(cut(m, level), cut(n, level)))
        assert close(cut(m * n, level), i_mul(cut(m, level), cut(n, level)))


@settings(max_examples=100, deadline=None)
@given(fuzzy(), fuzzy(), st.floats(0, 1))
def test_add_sub_exact_at_every_cut(m, n, level):
    assert close(cut(m + n, level), i_add(cut(m, level), cut(n, level)))
    assert close(cut(m - n, level), i_sub(cut(m, level), cut(n, level)))


@settings(max_examples=150, deadline=None)
@given(fuzzy(), fuzzy(positive=True), st.booleans())
def test_div_matches_interval_arithmetic(m, n, negate):
    if negate:
        n = -n
    for level in (0.0, 1.0):
        assert close(cut(m / n, level), i_div(cut(m, level), cut(n, level)))


@settings(max_examples=60, deadline=None)
@given(fuzzy(), fuzzy(), st.integers(0, 2**31))
def test_products_of_members_lie_in_the_product(m, n, seed):
    """Sampling oracle: x in the level-cut of m, y in that of n => x*y in the level-cut of m*n."""
    rng = np.random.default_rng(seed)
    for level in (0.0, 1.0):
        (a, b), (c, d) = cut(m, level), cut(n, level)
        x, y = rng.uniform(a, b, 200), rng.uniform(c, d, 200)
        lo, hi = cut(m * n, level)
        tol = 1e-9 * (1 + abs(lo) + abs(hi))
        assert np.all((x * y >= lo - tol) & (x * y <= hi + tol))


def test_division_refuses_zero_in_support():
    with pytest.raises(ZeroDivisionError, match="support.*contains 0"):
        FuzzyNumber(1, 2, 0, 0) / FuzzyNumber(0.5, 1, 0.6, 0)
    with pytest.raises(ZeroDivisionError):
        1.0 / FuzzyNumber(-1, 1, 0, 0)
    FuzzyNumber(1, 2) / FuzzyNumber(0.5, 1, 0.4, 0)  # support [0.1, 1] is fine


def test_membership_shape_and_edges():
    f = FuzzyNumber(1.0, 2.0, 0.5, 1.0)
    x = np.array([[0.4, 0.5, 0.75, 1.0], [1.5, 2.0, 2.5, 3.5]])
    assert np.allclose(f.membership(x), [[0, 0, 0.5, 1], [1, 1, 0.5, 0]])
    v = FuzzyNumber(0.0, 1.0, 0.0, 0.0)  # vertical edges
    assert np.allclose(v.membership([-1e-9, 0.0, 1.0, 1.0 + 1e-9]), [0, 1, 1, 0])
    with pytest.raises(ValueError, match="a <= b"):
        FuzzyNumber(2, 1)
    with pytest.raises(ValueError, match="spreads"):
        FuzzyNumber(1, 2, -1, 0)


def test_possibility_closed_form_matches_dense_grid():
    rng = np.random.default_rng(3)
    for _ in range(30):
        a, c = rng.uniform(0, 20, 2)
        m = FuzzyNumber(a, a + rng.uniform(0, 5), *rng.choice([0.0, 1.0, 3.0], 2))
        n = FuzzyNumber(c, c + rng.uniform(0, 5), *rng.choice([0.0, 2.0, 7.0], 2))
        x = np.linspace(-10, 40, 50001)  # spacing 1e-3, slopes <= 1: grid error <= 1e-3
        grid = np.max(np.minimum(m.membership(x), n.membership(x)))
        assert float(m.possibility(n)) == pytest.approx(grid, abs=1e-3)


def test_quantity_space_third_state_and_crossings_n16():
    qs = quantity_space(16, 5)
    assert np.allclose(qs.states[2].as_array(), [0.1263, 0.1789, 0.0105, 0.0105], atol=5e-5)
    note = [20.84, 43.58, 66.32, 89.05, 111.79, 134.53, 157.26, 180.00, 202.74, 225.47, 248.21, 270.95,
            293.68, 316.42, 339.16]
    assert np.allclose(qs.crossings() * 360, note, atol=0.005)
    # crossings are where adjacent memberships are both 0.5
    m = qs.membership(qs.crossings())
    i = np.arange(15)
    assert np.allclose(m[i, i], 0.5) and np.allclose(m[i, i + 1], 0.5)


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 40), st.floats(0.05, 20), st.lists(st.floats(0, 1), min_size=1, max_size=50))
def test_memberships_partition_unity(n, kappa0, xs):
    qs = quantity_space(n, kappa0)
    m = qs.membership(np.array(xs))
    assert m.shape == (len(xs), n)
    assert np.allclose(m.sum(axis=-1), 1.0, atol=1e-9)
    assert np.all((m > 1e-12).sum(axis=-1) <= 2)
    # state = largest membership, ties to the lower index (up to round-off at a crossing)
    s = qs.state(np.array(xs))
    mx = m.max(axis=-1)
    assert np.all(m[np.arange(len(xs)), s - 1] >= mx - 1e-9)
    assert np.all(qs.state_membership(np.array(xs)) >= 0.5 - 1e-9)


def test_quantity_space_shapes_and_validation():
    qs = quantity_space(12, 5)
    p = qs.params
    assert p[0, 0] == 0 and p[0, 2] == 0 and p[-1, 1] == 1 and p[-1, 3] == 0
    assert np.allclose(p[:, 1] - p[:, 0], 5 * qs.alpha)
    assert qs.state(0.0) == 1 and qs.state(1.0) == 12
    assert qs.state(qs.crossings()[3]) == 4  # a tie goes to the lower state
    assert qs.membership(np.zeros((2, 3))).shape == (2, 3, 12)
    for bad in [(1, 5), (2.5, 5), (3, 0), (3, -1)]:
        with pytest.raises(ValueError):
            quantity_space(*bad)
