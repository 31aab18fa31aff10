"""Fuzzy HMM (fqhma.recognition.baselines.fhmm) against independent oracles: hmmlearn at lambda = 0, a
brute-force Choquet integral over a measure table built from the lambda-rule, an unscaled
forward recursion written with the Choquet integral's definition."""
from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hmmlearn.hmm import CategoricalHMM
from hypothesis import example, given, settings
from hypothesis import strategies as st

from fqhma.recognition.baselines import left_right_init
from fqhma.recognition.baselines.fhmm import (FHMMClassifier, baum_welch, choquet, effective_transitions,
                                  log_likelihoods, sugeno_measure, viterbi)


def _random_model(rng, M=4, K=6, left_right=False):
    pi = rng.dirichlet(np.ones(M))
    A = rng.dirichlet(np.ones(M), size=M)
    if left_right:
        pi = np.eye(M)[0]
        A = np.triu(A) * (np.triu(A, 2) == 0)
        A /= A.sum(axis=1, keepdims=True)
    B = rng.dirichlet(np.ones(K), size=M)
    return pi, A, B


def _hmmlearn(pi, A, B, **kw):
    m = CategoricalHMM(n_components=len(pi), n_features=B.shape[1], init_params="", **kw)
    m.startprob_, m.transmat_, m.emissionprob_ = pi, A, B
    return m


def _measure_table(densities, lam):
    """g(A) for every subset (frozenset), built only from the defining rule
    g(A u {i}) = g(A) + g_i + lam g(A) g_i, starting from g(empty) = 0."""
    n = len(densities)
    table = {frozenset(): 0.0}
    for size in range(1, n + 1):
        for A in itertools.combinations(range(n), size):
            rest, i = frozenset(A[:-1]), A[-1]
            g = table[rest]
            table[frozenset(A)] = g + densities[i] + lam * g * densities[i]
    return table


def _choquet_brute(h, table):
    """Choquet integral as the integral over levels of g({x : h(x) >= level})."""
    levels = np.unique(np.r_[0.0, h])
    total = 0.0
    for lo, hi in zip(levels[:-1], levels[1:]):
        total += (hi - lo) * table[frozenset(np.flatnonzero(h >= hi).tolist())]
    return total


@pytest.mark.parametrize("left_right", [False, True])
def test_lambda0_loglikelihood_equals_hmmlearn(left_right):
    rng = np.random.default_rng(1)
    pi, A, B = _random_model(rng, left_right=left_right)
    seqs = [rng.integers(0, 6, size=int(T)) for T in rng.integers(1, 80, size=12)]
    ours = log_likelihoods(seqs, pi, A, B, 0.0)
    ref = np.array([_hmmlearn(pi, A, B).score(s[:, None]) for s in seqs])
    np.testing.assert_allclose(ours, ref, rtol=0, atol=1e-9)


def test_lambda0_training_equals_hmmlearn():
    rng = np.random.default_rng(2)
    seqs = [rng.integers(0, 6, size=int(T)) for T in rng.integers(10, 50, size=8)]
    pi, A, B = left_right_init(seqs, 4, 6, 0.1)
    p2, A2, B2, hist = baum_welch(seqs, pi, A, B, 0.0, n_iter=8, tol=-np.inf, pseudocount=0.1)
    m = _hmmlearn(pi, A, B, params="ste", n_iter=8, tol=-np.inf, emissionprob_prior=1.1)
    m.fit(np.concatenate(seqs)[:, None], [len(s) for s in seqs])
    np.testing.assert_allclose(A2, m.transmat_, atol=1e-9)
    np.testing.assert_allclose(B2, m.emissionprob_, atol=1e-9)
    np.testing.assert_allclose(p2, m.startprob_, atol=1e-9)
    assert hist[-1] == pytest.approx(m.monitor_.history[-1], abs=1e-8)


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 6), st.floats(-0.95, 8.0), st.integers(0, 10_000))
@example(1, 5e-324, 0)  # a subnormal lambda (found by hypothesis in CI)
@example(3, -1e-9, 1)
def test_choquet_matches_brute_force(n, lam, seed):
    rng = np.random.default_rng(seed)
    dens = rng.uniform(0, 1, n)
    h = rng.uniform(0, 2, n)
    if n > 2:
        h[1] = h[0]  # ties
    table = _measure_table(dens, lam)
    ref = _choquet_brute(h, table)
    assert choquet(h, dens, lam) == pytest.approx(ref, rel=1e-10, abs=1e-12)
    # the rearranged form used by the recursions: (h @ a~)[j] = C_{g_j}(h), column j = densities
    A = np.zeros((n, n))
    A[:, 0] = dens
    assert (h @ effective_transitions(h, A, lam))[0] == pytest.approx(ref, rel=1e-10, abs=1e-12)


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 7), st.floats(-0.99, 10.0), st.integers(0, 10_000))
def test_lambda_measure_satisfies_defining_equation(n, lam, seed):
    rng = np.random.default_rng(seed)
    dens = rng.uniform(0, 1, n)
    part = rng.integers(0, 3, n)  # 0: in A, 1: in B, 2: in neither
    A, B = part == 0, part == 1
    gA, gB, gAB = (sugeno_measure(dens, m, lam) for m in (A, B, A | B))
    assert gAB == pytest.approx(gA + gB + lam * gA * gB, rel=1e-10, abs=1e-12)
    assert sugeno_measure(dens, np.zeros(n, bool), lam) == 0.0
    assert gAB >= max(gA, gB) - 1e-12  # monotone
    table = _measure_table(dens, lam)
    assert gAB == pytest.approx(table[frozenset(np.flatnonzero(A | B).tolist())], rel=1e-10, abs=1e-12)


def test_lambda_must_exceed_minus_one():
    with pytest.raises(ValueError):
        sugeno_measure([0.5], [0], -1.0)


@pytest.mark.parametrize("lam", [-0.7, 0.5, 3.0])
def test_scaled_forward_equals_unscaled_choquet_recursion(lam):
    rng = np.random.default_rng(3)
    pi, A, B = _random_model(rng, M=3, K=4)
    obs = rng.integers(0, 4, size=9)
    alpha = pi * B[:, obs[0]]
    for o in obs[1:]:
        alpha = np.array([choquet(alpha, A[:, j], lam) for j in range(3)]) * B[:, o]
    ll = log_likelihoods([obs], pi, A, B, lam)[0]
    assert ll == pytest.approx(math.log(alpha.sum()), abs=1e-10)
    assert lam == 0 or abs(ll - log_likelihoods([obs], pi, A, B, 0.0)[0]) > 1e-6


def test_training_keeps_left_right_zeros_for_any_lambda():
    rng = np.random.default_rng(4)
    seqs = [np.sort(rng.integers(0, 8, size=30)) for _ in range(6)]
    pi, A, B = left_right_init(seqs, 4, 8, 0.1)
    for lam in (-0.5, 0.0, 2.0):
        p2, A2, B2, hist = baum_welch(seqs, pi, A, B, lam, n_iter=15, tol=-np.inf, pseudocount=0.1)
        assert np.all(A2[A == 0] == 0) and np.all(p2[1:] == 0)
        np.testing.assert_allclose(A2.sum(axis=1), 1)
        np.testing.assert_allclose(B2.sum(axis=1), 1)
    # at lambda = 0 EM never lowers the likelihood
    assert np.all(np.diff(baum_welch(seqs, pi, A, B, 0.0, 15, -np.inf, 0.1)[3]) > -1e-9)


def test_viterbi_lambda0_equals_hmmlearn():
    rng = np.random.default_rng(5)
    pi, A, B = _random_model(rng, left_right=True)
    obs = rng.integers(0, 6, size=40)
    score, path = viterbi(obs, pi, A, B, 0.0)
    ref_score, ref_path = _hmmlearn(pi, A, B).decode(obs[:, None], algorithm="viterbi")
    assert score == pytest.approx(ref_score, abs=1e-9)
    np.testing.assert_array_equal(path, ref_path)


def _two_class_features(rng, n_per=6):
    X, y, g = [], [], []
    for k, cls in enumerate(["a", "b"]):
        for i in range(n_per):
            T = int(rng.integers(25, 40))
            t = np.arange(T)[:, None]
            X.append(np.c_[np.sin((0.15 + 0.25 * k) * t), np.cos((0.15 + 0.25 * k) * t) * (1 + k)]
                     + rng.normal(0, 0.05, (T, 2)))
            y.append(cls)
            g.append(f"s{i % 3}")
    return X, np.array(y), np.array(g)


def test_classifier_chooses_lambda_from_grid_and_recognises():
    rng = np.random.default_rng(6)
    X, y, g = _two_class_features(rng)
    clf = FHMMClassifier(codebook_size=8, n_iter=10, lambdas=(-0.5, 0.0, 2.0), inner_folds=3).fit(X, y, groups=g)
    assert clf.lambda_ in (-0.5, 0.0, 2.0)
    Xt, yt, _ = _two_class_features(np.random.default_rng(7))
    assert np.mean(clf.predict(Xt) == yt) >= 0.9
    S = clf.decision_function(Xt)
    assert S.shape == (len(Xt), 2)
    np.testing.assert_array_equal(clf.classes_[S.argmax(1)], clf.predict(Xt))
    with pytest.raises(ValueError):
        FHMMClassifier(lambdas=(-1.0,))


def test_one_training_subject_chooses_lambda_by_resubstitution_ties_to_zero():
    # one subject: no inner fold to validate on; every lambda recognises its own training data, so the
    # tie goes to the smallest |lambda|, 0, and the FHMM is the HMM (what the report's note says)
    X, y, _ = _two_class_features(np.random.default_rng(6))
    one = np.full(len(y), "s0")
    kw = dict(codebook_size=8, n_iter=10, inner_folds=3)
    grid = FHMMClassifier(lambdas=(-0.5, 0.0, 2.0), **kw).fit(X, y, groups=one)
    assert np.all(grid.predict(X) == y)
    assert grid.lambda_ == 0.0
    from fqhma.recognition.baselines.hmm import HMMClassifier

    hmm = HMMClassifier(codebook_size=8, n_iter=10).fit(X, y)
    Xt, _, _ = _two_class_features(np.random.default_rng(7))
    np.testing.assert_allclose(grid.decision_function(Xt), hmm.decision_function(Xt), rtol=0, atol=1e-6)
