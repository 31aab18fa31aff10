"""Evaluation protocol shared by every recogniser (Sec. III-B, III-C; docs/paper-reading.md §7).

- Splits by subject: nobody is in both training and test. Training sequences come from the set's
  training environments, test sequences from its test environments (S3: one environment's templates
  recognise the other's sequences), subject-disjoint still.
- Across environments a test class may have no training sequence at all (S3, Weizmann to KTH: no
  Weizmann jogging). No recogniser can name it, so ``untrained_test`` marks those test sequences
  for the evaluation to leave out (and count); a trained class without test sequences still competes
  as a template but gets no rate (CCR NaN, left out of the class mean).
- ``random_splits``: the 50 random permutations (Tables III-VI), drawn once from a seed so that every
  method sees the same splits; ``fraction`` of the training subjects (at least one, and at least one
  subject left for testing).
- ``one_subject_splits``: each subject in turn is the only training data (Table VII).
- ``leave_one_subject_out``: scores for ROC curves and AUC per class by leave-one-out verification
  (Fig. 9), the subject-disjoint reading of leave-one-out.
- Correct classification rate (CCR) per class: correctly classified / all test samples of the class,
  pooled over the splits; its mean over classes is the "average classification rate".
"""
from __future__ import annotations

import inspect
import math
import time
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from fqhma.config import check_fields, integer, names, number, numbers, one_of, param
from fqhma.recognition.baselines import SIDES as HMM_SIDES
from fqhma.recognition.qnt import LOST_FRAMES

#: The recognisers of ``eval.methods``.
METHODS = ("qnt", "hmm", "fhmm", "mhi")


@dataclass(frozen=True)
class SetParams:
    """A protocol set ``dataset.sets.<set>``: its classes, and the environments that train and test."""

    GROUP: ClassVar[str] = "dataset.sets.<set>"

    activities: tuple = param(("walk", "jog", "run"), names(least=2, what="activity names"))
    train_environments: tuple = param(("A",), names(what="environment names"))
    test_environments: tuple = param(("A",), names(what="environment names"))

    def __post_init__(self):
        check_fields(self)


@dataclass(frozen=True)
class HMMParams:
    """``eval.hmm``: the discrete HMM baseline (also the FHMM's states, codebook and iterations)."""

    GROUP: ClassVar[str] = "eval.hmm"

    n_states: int = param(4, integer(2))
    codebook_size: int = param(64, integer(2))
    n_iter: int = param(20, integer(1))
    tol: float = param(0.01, number(0))
    pseudocount: float = param(0.1, number(0, lo_open=True))
    lost_frames: str = param("drop", one_of(LOST_FRAMES))
    sides: str = param("sorted", one_of(HMM_SIDES))

    def __post_init__(self):
        check_fields(self)


@dataclass(frozen=True)
class FHMMParams:
    """``eval.fhmm``: the fuzzy HMM's Sugeno lambdas and its inner folds."""

    GROUP: ClassVar[str] = "eval.fhmm"

    lambdas: tuple = param((-0.5, 0.0, 1.0, 4.0), numbers(number(-1, lo_open=True)))
    inner_folds: int = param(3, integer(2))

    def __post_init__(self):
        check_fields(self)


@dataclass(frozen=True)
class MHIParams:
    """``eval.mhi``: the MEI/MHI baseline."""

    GROUP: ClassVar[str] = "eval.mhi"

    tau: int = param(20, integer(1, unit="frames"))
    shrinkage: float = param(0.1, number(0, 1))

    def __post_init__(self):
        check_fields(self)


def _distinct_methods(v) -> bool:
    return isinstance(v, (list, tuple)) and len(v) >= 1 and len(set(v)) == len(v) and all(m in METHODS for m in v)


#: Scores of a claimed class in the verification ROCs (Fig. 9; :func:`roc_per_class`).
VERIFICATION_SCORES = ("rival", "distance")


@dataclass(frozen=True)
class EvalParams:
    """The ``eval`` group (meanings: conf/eval/default.yaml)."""

    GROUP: ClassVar[str] = "eval"

    seed: int = param(0, integer(0))
    permutations: int = param(50, integer(1))
    train_fraction: float = param(0.5, number(0, 1, lo_open=True))
    train_fractions: tuple = param((0.01, 0.2, 0.5), numbers(number(0, 1, lo_open=True)))
    methods: tuple = param(METHODS, names(METHODS, what="methods"))
    n_jobs: int = param(2, integer(1))
    verification: str = param("rival", one_of(VERIFICATION_SCORES))
    hmm: HMMParams = param(factory=HMMParams)
    fhmm: FHMMParams = param(factory=FHMMParams)
    mhi: MHIParams = param(factory=MHIParams)

    def __post_init__(self):
        check_fields(self)


@dataclass(frozen=True)
class Split:
    """Indices (into the sequence table) of one split's training and test sequences."""

    train: np.ndarray
    test: np.ndarray
    train_subjects: tuple


@dataclass
class SplitResult:
    """Predictions of one split: test indices, predicted labels, optional scores ``(n_test, C)``
    (columns in the order of the ``classes`` given to :func:`run_splits`), wall times in seconds."""

    test: np.ndarray
    predicted: np.ndarray
    scores: np.ndarray | None
    fit_s: float
    predict_s: float
    #: the fitted recogniser's selected hyper-parameters (e.g. the FHMM's ``lambda_``)
    extra: dict | None = None


def pools(environments, train_environments, test_environments):
    """Boolean masks of the sequences that may train (``train_environments``) and be tested."""
    env = np.asarray(environments).astype(str)
    return np.isin(env, [str(e) for e in train_environments]), np.isin(env, [str(e) for e in test_environments])


def untrained_test(environments, labels, train_environments, test_environments) -> np.ndarray:
    """Boolean mask of the test-pool sequences whose class has no sequence in the training pool
    (S3 across datasets): they can never be recognised, whichever subjects train."""
    labels = np.asarray(labels).astype(str)
    train_pool, test_pool = pools(environments, train_environments, test_environments)
    return test_pool & ~np.isin(labels, np.unique(labels[train_pool]))


def n_training_subjects(n_candidates: int, fraction: float, need_test_left: bool = True) -> int:
    """``round(fraction * n)`` training subjects (half up), at least one, leaving one for testing."""
    if not 0 < fraction <= 1:
        raise ValueError(f"training fraction {fraction} must be in (0, 1]")
    k = max(1, int(math.floor(fraction * n_candidates + 0.5)))
    cap = n_candidates - 1 if need_test_left else n_candidates
    if cap < 1:
        raise ValueError(f"{n_candidates} subject(s): need at least 2 for subject-disjoint splits")
    return min(k, cap)


def _candidates(subjects, labels, train_pool, test_pool):
    subjects = np.asarray(subjects).astype(str)
    cand = np.unique(subjects[train_pool])
    if len(cand) == 0:
        raise ValueError("no training sequences in the set's training environments")
    if not np.any(test_pool):
        raise ValueError("no test sequences in the set's test environments")
    test_subj = np.unique(subjects[test_pool])
    # if every test subject could also train, one of them must be kept out of training
    need_left = bool(np.all(np.isin(test_subj, cand)))
    return subjects, cand, need_left


def _split(subjects, train_pool, test_pool, train_subjects) -> Split:
    in_train = np.isin(subjects, list(train_subjects))
    return Split(np.flatnonzero(train_pool & in_train), np.flatnonzero(test_pool & ~in_train),
                 tuple(sorted(train_subjects)))


def random_splits(subjects, labels, train_pool, test_pool, fraction: float, n_permutations: int,
                  seed: int, max_tries: int = 100) -> list[Split]:
    """``n_permutations`` subject-disjoint random splits drawn with ``np.random.default_rng(seed)``.

    A draw whose training data misses a class of the set is redrawn (up to ``max_tries`` times, then
    kept), so that every class has a template whenever the subjects allow it.
    """
    if n_permutations < 1:
        raise ValueError(f"n_permutations = {n_permutations} must be >= 1")
    subjects, cand, need_left = _candidates(subjects, labels, train_pool, test_pool)
    labels = np.asarray(labels).astype(str)
    all_classes = np.unique(labels[train_pool])
    k = n_training_subjects(len(cand), fraction, need_left)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n_permutations):
        for _try in range(max_tries):
            chosen = rng.permutation(cand)[:k]
            sp = _split(subjects, train_pool, test_pool, chosen)
            if len(sp.test) and len(np.unique(labels[sp.train])) == len(all_classes):
                break
        if len(sp.test) == 0:
            raise ValueError("a split has no test sequences: too few subjects in the test environments")
        out.append(sp)
    return out


def one_subject_splits(subjects, labels, train_pool, test_pool) -> list[Split]:
    """Each training-environment subject in turn as the only training data (Table VII)."""
    subjects, cand, _ = _candidates(subjects, labels, train_pool, test_pool)
    splits = [_split(subjects, train_pool, test_pool, [s]) for s in cand]
    return [s for s in splits if len(s.test) and len(s.train)]


def leave_one_subject_out(subjects, labels, train_pool, test_pool) -> list[Split]:
    """Each test-environment subject in turn is tested against all other subjects' training data."""
    subjects, _, _ = _candidates(subjects, labels, train_pool, test_pool)
    out = []
    for s in np.unique(subjects[test_pool]):
        others = np.unique(subjects[train_pool & (subjects != s)])
        sp = _split(subjects, train_pool, test_pool, others)
        if len(sp.train) and len(sp.test):
            out.append(sp)
    return out


class RunEnsemble:
    """A recogniser of sequences tracked several times (``tracking.runs``), around any estimator.

    ``X[i]`` holds the ``K`` runs of sequence ``i`` (an array ``(n, K, ...)`` or a list of K-lists).
    ``fit``: every run of every training sequence is a training example of its class (``groups``
    repeated with it); ``decision_function``: a query's scores summed over its runs (the QNT's minus
    nearest-template distances, the HMMs' log-likelihoods: the runs as independent observations).
    With K = 1 it answers as the estimator does.
    """

    def __init__(self, factory):
        self.factory = factory

    @staticmethod
    def _runs(X) -> int:
        k = {len(x) for x in X}
        if len(k) != 1:
            raise ValueError(f"RunEnsemble: every sequence needs the same number of runs, got {sorted(k)}")
        return k.pop()

    @staticmethod
    def _run(X, r):
        return X[:, r] if isinstance(X, np.ndarray) else [x[r] for x in X]

    def fit(self, X, y, groups=None):
        K = self._runs(X)
        y = np.asarray(y)
        flat = (X.reshape(-1, *X.shape[2:]) if isinstance(X, np.ndarray) else [r for x in X for r in x])
        self.estimator_ = self.factory()
        if groups is not None and "groups" in inspect.signature(self.estimator_.fit).parameters:
            self.estimator_.fit(flat, np.repeat(y, K), groups=np.repeat(np.asarray(groups), K))
        else:
            self.estimator_.fit(flat, np.repeat(y, K))
        self.classes_ = self.estimator_.classes_
        if hasattr(self.estimator_, "lambda_"):
            self.lambda_ = self.estimator_.lambda_
        return self

    def decision_function(self, X) -> np.ndarray:
        K = self._runs(X)
        return sum(np.asarray(self.estimator_.decision_function(self._run(X, r)), float) for r in range(K))

    def predict(self, X) -> np.ndarray:
        return np.asarray(self.classes_)[np.argmax(self.decision_function(X), axis=1)]


def _take(X, idx):
    if isinstance(X, np.ndarray):
        return X[idx]
    return [X[i] for i in idx]


def _run_one(factory, X, y, groups, split, classes, with_scores):
    clf = factory()
    Xtr, ytr = _take(X, split.train), y[split.train]
    t0 = time.perf_counter()
    if "groups" in inspect.signature(clf.fit).parameters:
        clf.fit(Xtr, ytr, groups=None if groups is None else groups[split.train])
    else:
        clf.fit(Xtr, ytr)
    t1 = time.perf_counter()
    Xte = _take(X, split.test)
    scores = None
    if with_scores:
        raw = np.asarray(clf.decision_function(Xte), float)
        pred = np.asarray(clf.classes_)[np.argmax(raw, axis=1)]
        # align columns with `classes`; a class the split could not train scores -inf
        scores = np.full((len(split.test), len(classes)), -np.inf)
        cols = np.searchsorted(classes, np.asarray(clf.classes_).astype(str))
        scores[:, cols] = raw
    else:
        pred = np.asarray(clf.predict(Xte))
    t2 = time.perf_counter()
    extra = {"lambda": float(clf.lambda_)} if hasattr(clf, "lambda_") else None
    return SplitResult(split.test, pred.astype(str), scores, t1 - t0, t2 - t1, extra)


def run_splits(factory, X, y, splits, classes, groups=None, with_scores: bool = False,
               n_jobs: int = 1) -> list[SplitResult]:
    """Fit ``factory()`` on every split's training data and recognise its test data.

    ``X`` is an array (indexed by the first axis) or a list; ``y`` labels; ``groups`` subjects
    (passed to ``fit(X, y, groups=...)`` when the recogniser takes them, for inner model
    selection); ``n_jobs > 1`` runs the splits in parallel processes (joblib).
    """
    y = np.asarray(y).astype(str)
    classes = np.asarray(sorted(map(str, classes)))
    groups = None if groups is None else np.asarray(groups).astype(str)
    if n_jobs > 1 and len(splits) > 1:
        from joblib import Parallel, delayed

        return Parallel(n_jobs=n_jobs)(
            delayed(_run_one)(factory, X, y, groups, s, classes, with_scores) for s in splits)
    return [_run_one(factory, X, y, groups, s, classes, with_scores) for s in splits]


def per_subject_rates(results, y, subjects, prefix: str = "loso.") -> dict:
    """Leave-one-subject-out, person by person: ``{prefix}<subject>.ccr`` (fraction of that subject's test
    sequences recognised right when every other subject trains, one :class:`SplitResult` per subject),
    ``{prefix}<subject>.n`` (its test sequences) and ``{prefix}ccr_mean`` (the mean over subjects)."""
    y, subjects = np.asarray(y).astype(str), np.asarray(subjects).astype(str)
    out, rates = {}, []
    for r in results:
        who = np.unique(subjects[r.test])
        if len(who) != 1:
            raise ValueError(f"a leave-one-subject-out split tests {len(who)} subjects")
        rate = float(np.mean(r.predicted == y[r.test]))
        out[f"{prefix}{who[0]}.ccr"], out[f"{prefix}{who[0]}.n"] = rate, int(len(r.test))
        rates.append(rate)
    if rates:
        out[f"{prefix}ccr_mean"] = float(np.mean(rates))
    return out


def ccr_per_class(y_true, y_pred, classes) -> np.ndarray:
    """Correct classification rate of each class (NaN where the class has no test sample)."""
    y_true, y_pred = np.asarray(y_true).astype(str), np.asarray(y_pred).astype(str)
    out = np.full(len(classes), np.nan)
    for k, c in enumerate(classes):
        m = y_true == c
        if m.any():
            out[k] = np.mean(y_pred[m] == c)
    return out


def confusion(y_true, y_pred, classes) -> np.ndarray:
    """Counts ``(C, C)``: rows actual class, columns predicted class (order of ``classes``)."""
    idx = {c: k for k, c in enumerate(classes)}
    M = np.zeros((len(classes), len(classes)), np.int64)
    for a, p in zip(np.asarray(y_true).astype(str), np.asarray(y_pred).astype(str)):
        if p in idx:
            M[idx[a], idx[p]] += 1
    return M


def pooled(results, y):
    """Actual and predicted labels of all splits, concatenated."""
    y = np.asarray(y).astype(str)
    actual = np.concatenate([y[r.test] for r in results])
    predicted = np.concatenate([r.predicted for r in results])
    return actual, predicted


def summarize(results, y, classes) -> dict:
    """CCR per class pooled over splits, its class mean, the per-split class means, the confusion
    matrix and the mean wall times (s) per fit and per recognised sequence."""
    y = np.asarray(y).astype(str)
    actual, predicted = pooled(results, y)
    per_class = ccr_per_class(actual, predicted, classes)
    per_split = np.array([np.nanmean(ccr_per_class(y[r.test], r.predicted, classes)) for r in results])
    n_test = sum(len(r.test) for r in results)
    return {
        "ccr": dict(zip(classes, per_class)),
        "ccr_mean": float(np.nanmean(per_class)),
        "per_split": per_split,
        "confusion": confusion(actual, predicted, classes),
        "fit_s": float(np.mean([r.fit_s for r in results])),
        "time_per_recognition_s": float(sum(r.predict_s for r in results) / max(n_test, 1)),
    }


def verification_scores(scores, k: int, rule: str = "rival") -> np.ndarray:
    """Score (n,) of the claim "each query is of class ``k``" from the recogniser's ``scores`` (n, C),
    higher = more likely (:data:`VERIFICATION_SCORES`): ``distance``, column ``k`` alone; ``rival``,
    column ``k`` minus the best other column, so that a query far from every template, or near every
    one, is judged by how much nearer it is to the claimed class than to its best rival (a difference
    of distances for the QNT and MEI/MHI, a log-likelihood ratio for the HMMs), not by a score whose
    scale changes from query to query. ``-inf`` (a class untrained, or impossible) ranks a claim
    below all others; a claim whose every rival is ``-inf`` ranks above all others; with one class,
    the column alone."""
    if rule not in VERIFICATION_SCORES:
        raise ValueError(f"eval.verification = {rule!r}: allowed are {', '.join(VERIFICATION_SCORES)}")
    scores = np.asarray(scores, float)
    own = scores[:, k]
    s = own.copy()
    if rule == "rival" and scores.shape[1] > 1:
        other = np.delete(scores, k, axis=1).max(1)
        both = np.isfinite(own) & np.isfinite(other)
        s = np.full(len(own), -np.inf)
        s[both] = own[both] - other[both]
        s[np.isfinite(own) & ~np.isfinite(other)] = np.inf      # no rival at all
    finite = np.isfinite(s)
    if not finite.all():
        lo, hi = (s[finite].min(), s[finite].max()) if finite.any() else (0.0, 0.0)
        s = np.where(s == np.inf, hi + 1.0, np.where(finite, s, lo - 1.0))
    return s


def roc_per_class(y_true, scores, classes, rule: str = "rival") -> dict:
    """ROC of every class as a verification task (positives: that class; score:
    :func:`verification_scores` by ``rule``).

    Returns ``class -> (fpr, tpr, auc)`` (scikit-learn ``roc_curve``/``auc``); classes without both
    positives and negatives are left out.
    """
    from sklearn.metrics import auc, roc_curve

    y_true = np.asarray(y_true).astype(str)
    out = {}
    for k, c in enumerate(classes):
        pos = y_true == c
        if pos.all() or not pos.any():
            continue
        fpr, tpr, _ = roc_curve(pos, verification_scores(scores, k, rule))
        out[c] = (fpr, tpr, float(auc(fpr, tpr)))
    return out
