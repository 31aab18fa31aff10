"""Evaluation protocol (fqhma.evaluation.protocol): subject-disjoint splits, rates, ROC against scikit-learn."""
from __future__ import annotations

import functools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.metrics import confusion_matrix, roc_auc_score

from fqhma.evaluation import protocol as P
from tests.evaldata import NearestTemplate


def _table(n_subj=9, classes=("bend", "jack", "walk"), envs=("A",), reps=2):
    subj, lab, env = [], [], []
    for s in range(n_subj):
        for c in classes:
            for e in envs:
                for _ in range(reps):
                    subj.append(f"p{s}")
                    lab.append(c)
                    env.append(e)
    return np.array(subj), np.array(lab), np.array(env)


@settings(max_examples=30, deadline=None)
@given(st.integers(2, 12), st.floats(0.005, 1.0), st.integers(0, 2**31 - 1))
def test_random_splits_are_subject_disjoint_and_sized(n_subj, frac, seed):
    subj, lab, env = _table(n_subj)
    tr, te = P.pools(env, ["A"], ["A"])
    splits = P.random_splits(subj, lab, tr, te, frac, 7, seed)
    k = min(max(1, int(np.floor(frac * n_subj + 0.5))), n_subj - 1)
    assert len(splits) == 7
    for s in splits:
        assert not set(subj[s.train]) & set(subj[s.test])
        assert len(set(subj[s.train])) == k and set(subj[s.train]) == set(s.train_subjects)
        assert len(s.train) + len(s.test) == len(subj)  # every sequence is used
        assert set(lab[s.train]) == set(lab)
    again = P.random_splits(subj, lab, tr, te, frac, 7, seed)
    assert all(np.array_equal(a.train, b.train) for a, b in zip(splits, again))


def test_one_percent_is_one_subject_and_seeds_differ():
    subj, lab, env = _table(9)
    tr, te = P.pools(env, ["A"], ["A"])
    a = P.random_splits(subj, lab, tr, te, 0.01, 50, 0)
    b = P.random_splits(subj, lab, tr, te, 0.01, 50, 1)
    assert all(len(s.train_subjects) == 1 for s in a)
    assert [s.train_subjects for s in a] != [s.train_subjects for s in b]
    assert len({s.train_subjects for s in a}) > 1  # really random
    assert all(len(s.train_subjects) == 8 for s in P.random_splits(subj, lab, tr, te, 1.0, 3, 0))


def test_cross_environment_splits():
    subj, lab, env = _table(6, envs=("A", "B"), reps=1)
    tr, te = P.pools(env, ["A"], ["B"])
    for s in P.random_splits(subj, lab, tr, te, 0.5, 10, 3):
        assert set(env[s.train]) == {"A"} and set(env[s.test]) == {"B"}
        assert not set(subj[s.train]) & set(subj[s.test])
        assert len(s.train_subjects) == 3 and len(set(subj[s.test])) == 3
    ones = P.one_subject_splits(subj, lab, tr, te)
    assert [s.train_subjects for s in ones] == [(f"p{i}",) for i in range(6)]
    loso = P.leave_one_subject_out(subj, lab, tr, te)
    assert sorted(np.concatenate([s.test for s in loso]).tolist()) == np.flatnonzero(te).tolist()
    for s in loso:
        (only,) = set(subj[s.test])
        assert only not in subj[s.train] and set(env[s.train]) == {"A"}


def test_bad_arguments():
    subj, lab, env = _table(3)
    tr, te = P.pools(env, ["A"], ["A"])
    with pytest.raises(ValueError, match="fraction"):
        P.random_splits(subj, lab, tr, te, 0.0, 3, 0)
    with pytest.raises(ValueError, match="n_permutations"):
        P.random_splits(subj, lab, tr, te, 0.5, 0, 0)
    with pytest.raises(ValueError, match="test sequences"):
        P.random_splits(subj, lab, tr, np.zeros_like(te), 0.5, 3, 0)
    one = _table(1)
    with pytest.raises(ValueError, match="at least 2"):
        P.random_splits(one[0], one[1], *P.pools(one[2], ["A"], ["A"]), 0.5, 3, 0)


def test_rates_confusion_and_roc_against_sklearn():
    rng = np.random.default_rng(0)
    classes = np.array(["a", "b", "c"])
    y = rng.choice(classes, 200)
    pred = np.where(rng.random(200) < 0.7, y, rng.choice(classes, 200))
    ccr = P.ccr_per_class(y, pred, classes)
    np.testing.assert_allclose(ccr, [np.mean(pred[y == c] == c) for c in classes])
    np.testing.assert_array_equal(P.confusion(y, pred, classes), confusion_matrix(y, pred, labels=classes))
    scores = rng.normal(size=(200, 3)) + (y[:, None] == classes) * 1.5
    scores[0, 1] = -np.inf
    roc = P.roc_per_class(y, scores, classes, "distance")
    for k, c in enumerate(classes):
        s = np.where(np.isfinite(scores[:, k]), scores[:, k], -1e9)
        assert roc[c][2] == pytest.approx(roc_auc_score(y == c, s))
    rival = P.roc_per_class(y, scores, classes, "rival")
    for k, c in enumerate(classes):
        other = np.delete(scores, k, axis=1).max(1)
        s = np.where(np.isfinite(scores[:, k]), scores[:, k] - np.where(np.isfinite(other), other, -1e9), -1e9)
        assert rival[c][2] == pytest.approx(roc_auc_score(y == c, s))
    assert np.isnan(P.ccr_per_class(["a"], ["a"], ["a", "b"])[1])


def test_rival_verification_is_blind_to_a_query_s_own_scale():
    # minus distances whose scale changes from query to query (some queries far from every template):
    # the claimed class's score alone ranks them badly, its lead over the best rival does not
    rng = np.random.default_rng(1)
    classes = np.array(["a", "b"])
    y = rng.choice(classes, 300)
    d = np.where(y[:, None] == classes, 1.0, 2.0) * rng.uniform(0.5, 20.0, (300, 1))
    scores = -d
    assert P.roc_per_class(y, scores, classes, "distance")["a"][2] < 0.8
    assert P.roc_per_class(y, scores, classes, "rival")["a"][2] == pytest.approx(1.0)
    with pytest.raises(ValueError, match="eval.verification"):
        P.verification_scores(scores, 0, "ratio")


def test_rival_verification_ranks_impossible_rivals_and_claims():
    inf = np.inf
    scores = np.array([[-1.0, -inf], [-10.0, -inf], [-3.0, -1.0], [-2.0, -5.0], [-inf, -2.0], [-inf, -inf]])
    s = P.verification_scores(scores, 0, "rival")
    # claims 0, 1 have no possible rival: first; then the leads 3 (query 3) and -2 (query 2); claims 4, 5
    # are impossible: last
    assert s[0] == s[1] > s[3] > s[2] > s[4] == s[5]
    assert s[3] - s[2] == pytest.approx(5.0)
    np.testing.assert_array_equal(P.verification_scores(scores[:, :1], 0, "rival"),
                                  P.verification_scores(scores[:, :1], 0, "distance"))
    with np.errstate(all="raise"):                         # no inf - inf evaluated
        P.verification_scores(scores, 1, "rival")


def _qnt_like(subj, lab, seed=0):
    rng = np.random.default_rng(seed)
    k = np.searchsorted(np.unique(lab), lab)
    return (k[:, None, None] + rng.normal(0, 0.3, (len(lab), 4, 3))).astype(float)


def test_run_splits_summaries_and_parallel_equal_serial():
    subj, lab, env = _table(5)
    lab = lab.copy()
    X = _qnt_like(subj, lab)
    tr, te = P.pools(env, ["A"], ["A"])
    splits = P.random_splits(subj, lab, tr, te, 0.4, 4, 0)
    classes = np.unique(lab)
    res = P.run_splits(NearestTemplate, X, lab, splits, classes)
    par = P.run_splits(NearestTemplate, X, lab, splits, classes, n_jobs=2)
    for a, b in zip(res, par):
        np.testing.assert_array_equal(a.predicted, b.predicted)
    s = P.summarize(res, lab, classes)
    actual = np.concatenate([lab[r.test] for r in res])
    predicted = np.concatenate([r.predicted for r in res])
    assert s["ccr_mean"] == pytest.approx(np.mean([np.mean(predicted[actual == c] == c) for c in classes]))
    assert s["confusion"].sum() == sum(len(sp.test) for sp in splits)
    assert s["ccr_mean"] > 0.9 and len(s["per_split"]) == 4
    # scores aligned with the classes; a class missing from training scores -inf
    one = [P.Split(np.flatnonzero(lab != "walk"), np.flatnonzero(lab == "walk"), ("x",))]
    r = P.run_splits(NearestTemplate, X, lab, one, classes, with_scores=True)[0]
    assert r.scores.shape == (len(one[0].test), 3) and np.all(np.isinf(r.scores[:, 2]))


def test_groups_reach_recognisers_that_take_them():
    seen = {}

    class WithGroups(NearestTemplate):
        def fit(self, X, y, groups=None):
            seen["groups"] = {None} if groups is None else set(groups)
            return super().fit(X, y)

    subj, lab, env = _table(4)
    tr, te = P.pools(env, ["A"], ["A"])
    sp = P.random_splits(subj, lab, tr, te, 0.5, 1, 0)
    P.run_splits(functools.partial(WithGroups), _qnt_like(subj, lab), lab, sp, np.unique(lab), groups=subj)
    assert seen["groups"] == set(sp[0].train_subjects)
    P.run_splits(functools.partial(WithGroups), _qnt_like(subj, lab), lab, sp, np.unique(lab))
    assert seen["groups"] == {None}


def test_untrained_test_marks_test_classes_the_training_environments_lack():
    # S3 Weizmann -> KTH: no Weizmann jogging; a class in a shared environment always trains
    env = np.array(["weizmann", "weizmann", "d1", "d1", "d2", "d1"])
    lab = np.array(["walk", "run", "walk", "jog", "jog", "run"])
    np.testing.assert_array_equal(P.untrained_test(env, lab, ["weizmann"], ["d1", "d2"]),
                                  [False, False, False, True, True, False])
    assert not P.untrained_test(env, lab, ["d1", "d2", "weizmann"], ["d1", "d2"]).any()
    # the other direction: jog trains but has no test sequence: nothing to leave out
    assert not P.untrained_test(env, lab, ["d1", "d2"], ["weizmann"]).any()


def test_run_ensemble_sums_the_runs_scores():
    """RunEnsemble: every run trains; a query's scores are its runs' scores summed (oracle: the base
    estimator on the flattened runs, scored run by run)."""
    from fqhma.evaluation.protocol import RunEnsemble
    from fqhma.recognition.qnt import QNTClassifier

    rng = np.random.default_rng(2)
    n, K = 9, 3
    y = np.array(["a", "b", "c"] * 3)
    X = rng.normal(size=(n, K, 5, 2)) + (np.searchsorted(["a", "b", "c"], y) * 0.7)[:, None, None, None]
    ens = RunEnsemble(QNTClassifier).fit(X[:6], y[:6])
    base = QNTClassifier().fit(X[:6].reshape(-1, 5, 2), np.repeat(y[:6], K))
    want = sum(base.decision_function(X[6:, r]) for r in range(K))
    np.testing.assert_allclose(ens.decision_function(X[6:]), want)
    assert list(ens.predict(X[6:])) == list(base.classes_[np.argmax(want, axis=1)])
    # one run: the estimator itself
    one = RunEnsemble(QNTClassifier).fit(X[:6, :1], y[:6])
    np.testing.assert_allclose(one.decision_function(X[6:, :1]),
                               QNTClassifier().fit(X[:6, 0], y[:6]).decision_function(X[6:, 0]))
    # lists of runs (the HMMs' inputs), and groups repeated with the runs
    seen = {}

    class Probe:
        def fit(self, X, y, groups=None):
            seen.update(n=len(X), groups=list(groups))
            self.classes_ = np.unique(y)
            return self

        def decision_function(self, X):
            return np.ones((len(X), len(self.classes_)))

    lists = [[np.zeros((4, 2))] * 2 for _ in range(3)]
    RunEnsemble(Probe).fit(lists, np.array(["a", "b", "a"]), groups=np.array(["s1", "s2", "s3"]))
    assert seen == {"n": 6, "groups": ["s1", "s1", "s2", "s2", "s3", "s3"]}
    with pytest.raises(ValueError, match="same number of runs"):
        RunEnsemble(Probe).fit([[1, 2], [1]], np.array(["a", "b"]))


def test_per_subject_rates_count_each_persons_sequences():
    """Three subjects, leave-one-subject-out with the nearest template: each subject's rate is the
    share of its own sequences predicted right (counted here directly from the predictions)."""
    rng = np.random.default_rng(0)
    subj = np.repeat(["p1", "p2", "p3"], 6)
    y = np.tile(np.repeat(["walk", "run"], 3), 3)
    X = np.where(y == "walk", 0.0, 1.0)[:, None] + rng.normal(0, 0.6, (18, 4))
    pool = np.ones(18, bool)
    splits = P.leave_one_subject_out(subj, y, pool, pool)
    res = P.run_splits(NearestTemplate, X, y, splits, classes=np.array(["run", "walk"]), groups=subj)
    rates = P.per_subject_rates(res, y, subj)
    for r in res:
        who = subj[r.test][0]
        assert rates[f"loso.{who}.ccr"] == pytest.approx(np.mean(r.predicted == y[r.test]))
        assert rates[f"loso.{who}.n"] == 6
    assert rates["loso.ccr_mean"] == pytest.approx(np.mean([rates[f"loso.{s}.ccr"] for s in ("p1", "p2", "p3")]))
    with pytest.raises(ValueError, match="2 subjects"):
        P.per_subject_rates([P.SplitResult(np.arange(12), np.array(["walk"] * 12), None, 0, 0, None)], y, subj)
