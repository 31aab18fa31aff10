"""Resampling schemes (fqhma.tracking.resampling): unbiased copy counts, round-off at the end of the
cumulative sum, determinism, and filterpy 2.0.0's monte_carlo as the oracle on the same uniform draws
(where filterpy is wrong, the tests show that too)."""
from __future__ import annotations

import numpy as np
import pytest
from filterpy.monte_carlo import resampling as fp

from fqhma.tracking import resampling as rs


def test_systematic_resample_counts_are_floor_or_ceil():
    rng = np.random.default_rng(0)
    for _ in range(50):
        w = rng.random(37) ** 3
        idx = rs.systematic_resample(w * 123.4, rng)  # unnormalised weights are fine
        counts = np.bincount(idx, minlength=w.size)
        expected = w.size * w / w.sum()
        assert counts.sum() == w.size
        assert np.all(counts >= np.floor(expected) - 1e-9) and np.all(counts <= np.ceil(expected) + 1e-9)
        assert np.all(np.diff(idx) >= 0)


def test_systematic_resample_round_off_and_determinism():
    w = np.full(1000, 1e-3 * (1 - 1e-12))  # sums to just below one
    idx = rs.systematic_resample(w, np.random.default_rng(1))
    assert idx.max() <= 999 and idx.min() >= 0
    a = rs.systematic_resample(np.arange(1.0, 11.0), np.random.default_rng(5))
    b = rs.systematic_resample(np.arange(1.0, 11.0), np.random.default_rng(5))
    assert (a == b).all()
    with pytest.raises(ValueError):
        rs.systematic_resample(np.zeros(4), np.random.default_rng(0))
    with pytest.raises(ValueError):
        rs.systematic_resample(np.array([1.0, np.nan]), np.random.default_rng(0))


def test_systematic_resample_equals_the_searchsorted_formulation():
    rng = np.random.default_rng(4)
    for k in range(300):
        n = int(rng.integers(1, 200))
        w = rng.random(n) ** rng.uniform(0.1, 30)
        w[rng.random(n) < (0.5 if k % 3 == 0 else 0.0)] = 0.0
        w[-1] = 0.0 if k % 7 == 0 else w[-1]  # round-off may push the sums before the last past 1
        if w.sum() == 0:
            continue
        seed = int(rng.integers(1 << 31))
        cum = np.cumsum(w / w.sum())
        cum[-1] = 1.0
        positions = (np.random.default_rng(seed).random() + np.arange(n)) / n
        expected = np.minimum(np.searchsorted(cum, positions, side="right"), n - 1)
        np.testing.assert_array_equal(rs.systematic_resample(w, np.random.default_rng(seed)), expected)


class _Draws:
    """The uniforms a numpy Generator of ``seed`` gives, served as numpy's legacy ``random(size)``
    (what filterpy calls): the same draws reach our scheme and filterpy's."""

    def __init__(self, seed):
        self.rng = np.random.default_rng(seed)

    def __call__(self, size=None):
        return self.rng.random() if size is None else self.rng.random(size)


def _weights(seed, n=50):
    w = np.random.default_rng(seed).random(n) ** 3
    return w / w.sum()


@pytest.mark.parametrize("scheme", ["systematic", "stratified", "multinomial"])
def test_schemes_equal_filterpys_on_the_same_uniforms(scheme, monkeypatch):
    for seed in range(20):
        w = _weights(seed)
        monkeypatch.setattr(fp, "random", _Draws(seed))
        theirs = getattr(fp, f"{scheme}_resample")(w)
        ours = rs.resample(scheme, w, np.random.default_rng(seed))
        np.testing.assert_array_equal(ours, theirs)


def test_residual_keeps_the_floor_copies_and_filterpys_residual_is_biased(monkeypatch):
    """Both give particle i floor(N w_i) copies first; the rest are drawn from the residuals
    N w_i - floor(N w_i) (ours) or w_i - floor(N w_i) (filterpy's), so filterpy's expected counts are
    not N w_i: over many draws ours match N w_i, filterpy's do not."""
    w = np.array([0.41, 0.33, 0.17, 0.05, 0.04])  # N w = 2.05, 1.65, 0.85, 0.25, 0.2
    n, trials = w.size, 2000
    ours, theirs = np.zeros(n), np.zeros(n)
    rng = np.random.default_rng(0)
    monkeypatch.setattr(fp, "random", _Draws(1))
    for _ in range(trials):
        a = rs.residual_resample(w, rng)
        b = fp.residual_resample(w)
        assert (np.bincount(a, minlength=n) >= np.floor(n * w)).all()
        np.testing.assert_array_equal(a[:3], b[:3])  # the deterministic copies: 0, 0, 1
        ours += np.bincount(a, minlength=n)
        theirs += np.bincount(b, minlength=n)
    se = np.sqrt(n * w / trials)  # a generous bound on the mean count's standard error
    assert np.all(np.abs(ours / trials - n * w) < 5 * se)
    assert np.abs(theirs / trials - n * w).max() > 10 * se.max()


def test_filterpys_systematic_indexes_past_the_end_on_round_off(monkeypatch):
    """Weights whose sum rounds below 1 leave the last positions above every cumulative entry: filterpy
    runs off the end of its array, ours stays at the last particle."""
    w = np.full(1000, 1e-3 * (1 - 1e-9))
    monkeypatch.setattr(fp, "random", lambda size=None: 0.9999999 if size is None else np.full(size, 0.9999999))
    with pytest.raises(IndexError):
        fp.systematic_resample(w)
    idx = rs.systematic_resample(w, np.random.default_rng(0))
    assert idx.max() == 999


@pytest.mark.parametrize("scheme", rs.SCHEMES)
def test_every_scheme_is_unbiased_and_deterministic(scheme):
    w = _weights(3, n=8)
    rng = np.random.default_rng(2)
    counts = sum(np.bincount(rs.resample(scheme, w, rng), minlength=w.size) for _ in range(4000))
    np.testing.assert_allclose(counts / 4000, w.size * w, atol=0.1)
    a = rs.resample(scheme, w * 7.0, np.random.default_rng(9))
    b = rs.resample(scheme, w, np.random.default_rng(9))
    assert a.dtype == np.int64 and (a == b).all()  # any positive scale; same seed, same indices
    with pytest.raises(ValueError):
        rs.resample(scheme, np.array([1.0, -1.0]), rng)


def test_unknown_scheme_is_refused():
    with pytest.raises(ValueError, match="systematic"):
        rs.resample("roulette", np.ones(3), np.random.default_rng(0))
