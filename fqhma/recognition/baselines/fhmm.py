"""Fuzzy hidden Markov model (Mohamed & Gader, "Generalized hidden Markov models", IEEE TFS 2000), the
paper's FHMM baseline (Sec. III-C, Tables VI-X), as docs/paper-reading.md §7 reads it.

The probability sums of the forward, backward and Viterbi recursions become Choquet integrals with
respect to Sugeno lambda-measures ``g_j`` on the source states, whose densities are the transition
probabilities ``g_j({i}) = a_ij`` (extended by the lambda-rule, not renormalised). Sorting
``alpha_t`` descending (``A_k`` = the ``k`` largest), the Choquet integral is
``C_{g_j}(alpha_t) = sum_i alpha_t(i) a~_ij(t)`` with ``a~_ij(t) = g_j(A_k(i)) - g_j(A_k(i)-1)
= a_ij prod_{l ranked before i} (1 + lambda a_lj)``: time-varying transitions. ``lambda = 0`` is the
HMM exactly. Backward, ``xi`` and re-estimation use ``a~`` as Baum-Welch uses ``a``; scaling works
because the Choquet integral is positively homogeneous. Emissions are discrete (codebook symbols).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from fqhma.recognition.baselines import Codebook, concat, left_right_init


# ----------------------------------------------------------------------------- fuzzy measures
def sugeno_measure(densities, subset, lam: float) -> float:
    """Sugeno lambda-measure ``g(A)`` of the subset ``A`` (bool mask or indices) from its densities.

    ``g(A) = (prod_{i in A} (1 + lam g_i) - 1) / lam`` (``sum g_i`` at ``lam = 0``), which satisfies
    ``g(A u B) = g(A) + g(B) + lam g(A) g(B)`` for disjoint ``A, B``; ``lam > -1``. Dimensionless.
    """
    if lam <= -1:
        raise ValueError(f"lambda = {lam} must be > -1")
    g = np.asarray(densities, float)[np.asarray(subset)]
    if abs(lam) < 1e-8:
        # first order in lam (the error is O(lam^2)): the closed form below divides by lam and
        # loses every digit when lam is subnormal
        s = g.sum()
        return float(s + 0.5 * lam * (s * s - np.sum(g * g)))
    # expm1/log1p: no cancellation for small |lam|
    return float(np.expm1(np.sum(np.log1p(lam * g))) / lam)


def choquet(h, densities, lam: float) -> float:
    """Choquet integral of ``h >= 0`` (one value per element) w.r.t. the Sugeno lambda-measure of
    ``densities``: sort ``h`` descending, ``sum_k (h_(k) - h_(k+1)) g(A_k)`` (docs/paper-reading.md §7)."""
    h = np.asarray(h, float)
    order = np.argsort(-h, kind="stable")
    hs = np.r_[h[order], 0.0]
    return float(sum((hs[k] - hs[k + 1]) * sugeno_measure(densities, order[: k + 1], lam)
                     for k in range(len(h))))


@njit(cache=True)
def _tilde(h, A, lam, out):
    """``out[i, j] = a~_ij``: increments of ``g_j`` along the descending order of ``h`` (stable)."""
    M = h.shape[0]
    order = np.argsort(-h, kind="mergesort")
    for j in range(M):
        P = 1.0
        for k in range(M):
            i = order[k]
            out[i, j] = A[i, j] * P
            P *= 1.0 + lam * A[i, j]


def effective_transitions(h, A, lam: float) -> np.ndarray:
    """The time-varying transitions ``a~_ij`` for the state values ``h`` (so that
    ``(h @ a~)[j] = C_{g_j}(h)``); ``A`` the densities ``a_ij`` (rows: source states)."""
    out = np.empty_like(np.asarray(A, float))
    _tilde(np.asarray(h, float), np.asarray(A, float), float(lam), out)
    return out


# ----------------------------------------------------------------------------- recursions
@njit(cache=True)
def _forward(obs, pi, A, B, lam, alpha, c, At):
    """Scaled fuzzy forward pass of one sequence; fills alpha (T, M), c (T,), At (T-1, M, M).
    Returns the log-likelihood ``sum log c_t`` (-inf if the sequence is impossible)."""
    T = obs.shape[0]
    M = pi.shape[0]
    s = 0.0
    for j in range(M):
        alpha[0, j] = pi[j] * B[j, obs[0]]
        s += alpha[0, j]
    c[0] = s
    if s <= 0.0:
        return -np.inf
    ll = np.log(s)
    for j in range(M):
        alpha[0, j] /= s
    for t in range(1, T):
        _tilde(alpha[t - 1], A, lam, At[t - 1])
        s = 0.0
        for j in range(M):
            acc = 0.0
            for i in range(M):
                acc += alpha[t - 1, i] * At[t - 1, i, j]
            alpha[t, j] = acc * B[j, obs[t]]
            s += alpha[t, j]
        c[t] = s
        if s <= 0.0:
            return -np.inf
        ll += np.log(s)
        for j in range(M):
            alpha[t, j] /= s
    return ll


@njit(cache=True)
def _longest(offsets):
    """Length of the longest sequence (at least 1) of the concatenation delimited by ``offsets``."""
    Tmax = 1
    for k in range(offsets.shape[0] - 1):
        Tmax = max(Tmax, offsets[k + 1] - offsets[k])
    return Tmax


@njit(cache=True)
def _log_likelihoods(symbols, offsets, pi, A, B, lam):
    n = offsets.shape[0] - 1
    M = pi.shape[0]
    Tmax = _longest(offsets)
    alpha = np.empty((Tmax, M))
    c = np.empty(Tmax)
    At = np.empty((max(Tmax - 1, 1), M, M))
    out = np.empty(n)
    for k in range(n):
        out[k] = _forward(symbols[offsets[k]:offsets[k + 1]], pi, A, B, lam, alpha, c, At)
    return out


@njit(cache=True)
def _estep(symbols, offsets, pi, A, B, lam, start, trans, emis):
    """Accumulate expected counts (start, transitions via a~, emissions) over all sequences;
    returns the summed log-likelihood."""
    n = offsets.shape[0] - 1
    M = pi.shape[0]
    Tmax = _longest(offsets)
    alpha = np.empty((Tmax, M))
    beta = np.empty((Tmax, M))
    c = np.empty(Tmax)
    At = np.empty((max(Tmax - 1, 1), M, M))
    total = 0.0
    for k in range(n):
        obs = symbols[offsets[k]:offsets[k + 1]]
        T = obs.shape[0]
        ll = _forward(obs, pi, A, B, lam, alpha, c, At)
        if not np.isfinite(ll):
            total += ll
            continue
        total += ll
        for i in range(M):
            beta[T - 1, i] = 1.0
        for t in range(T - 2, -1, -1):
            for i in range(M):
                acc = 0.0
                for j in range(M):
                    acc += At[t, i, j] * B[j, obs[t + 1]] * beta[t + 1, j]
                beta[t, i] = acc / c[t + 1]
        for t in range(T):
            g = 0.0
            for i in range(M):
                g += alpha[t, i] * beta[t, i]
            for i in range(M):
                gi = alpha[t, i] * beta[t, i] / g
                emis[i, obs[t]] += gi
                if t == 0:
                    start[i] += gi
        for t in range(T - 1):
            for i in range(M):
                for j in range(M):
                    trans[i, j] += (alpha[t, i] * At[t, i, j] * B[j, obs[t + 1]]
                                    * beta[t + 1, j] / c[t + 1])
    return total


def log_likelihoods(symbol_lists, pi, A, B, lam: float) -> np.ndarray:
    """Fuzzy forward log-likelihood (natural log) of every symbol sequence; ``(n,)``."""
    symbols, offsets = concat(symbol_lists)
    return _log_likelihoods(symbols, offsets, np.asarray(pi, float), np.asarray(A, float),
                            np.asarray(B, float), float(lam))


@njit(cache=True)
def _baum_welch(symbols, offsets, pi, A, B, lam, n_iter, tol, pseudocount, history):
    """Re-estimation loop in place on copies of pi, A, B; returns the number of iterations run."""
    M, K = B.shape
    n_done = 0
    for it in range(n_iter):
        start = np.zeros(M)
        trans = np.zeros((M, M))
        emis = np.zeros((M, K))
        history[it] = _estep(symbols, offsets, pi, A, B, lam, start, trans, emis)
        n_done = it + 1
        s = start.sum()
        if s > 0:
            pi[:] = start / s
        for i in range(M):
            r = trans[i].sum()
            if r > 0:
                A[i] = trans[i] / r
            e = emis[i] + pseudocount
            r = e.sum()
            if r > 0:
                B[i] = e / r
        if it >= 1 and history[it] - history[it - 1] < tol:
            break
    return n_done


def baum_welch(symbol_lists, pi, A, B, lam: float, n_iter: int = 20, tol: float = 1e-2,
               pseudocount: float = 0.0):
    """Baum-Welch-style re-estimation of ``(pi, A, B)`` with the fuzzy forward-backward (docs/paper-reading.md §7).

    ``pi`` from the first-frame posteriors, ``A`` row-normalised expected transitions through ``a~``,
    ``B`` expected emissions plus ``pseudocount`` (hmmlearn's Dirichlet prior ``1 + pseudocount``).
    Zeros of ``pi`` and ``A`` stay zero (a left-right model stays left-right). Stops after ``n_iter``
    iterations or when the log-likelihood gains less than ``tol`` (hmmlearn's rule).
    Returns ``pi, A, B, history`` (summed log-likelihood before each update).
    """
    symbols, offsets = concat(symbol_lists)
    pi, A, B = (np.array(x, dtype=np.float64) for x in (pi, A, B))
    history = np.empty(max(int(n_iter), 1))
    n = _baum_welch(symbols, offsets, pi, A, B, float(lam), int(n_iter), float(tol), float(pseudocount),
                    history)
    return pi, A, B, history[:n].tolist()


def viterbi(symbols, pi, A, B, lam: float):
    """Fuzzy Viterbi: ``delta_{t+1}(j) = max_i delta_t(i) a~_ij(t) b_j(o_{t+1})`` with ``a~`` from the
    order of ``delta_t`` (the HMM's Viterbi at ``lam = 0``). Returns ``(log score, state path)``."""
    obs = np.asarray(symbols, np.int64)
    A = np.asarray(A, float)
    B = np.asarray(B, float)
    T, M = len(obs), len(pi)
    with np.errstate(divide="ignore"):
        delta = np.asarray(pi, float) * B[:, obs[0]]
        score = 0.0
        back = np.zeros((T, M), np.int64)
        At = np.empty((M, M))
        for t in range(1, T):
            s = delta.sum()
            if s <= 0:
                return -np.inf, np.zeros(T, np.int64)
            score += np.log(s)
            delta = delta / s
            _tilde(delta, A, float(lam), At)
            cand = delta[:, None] * At
            back[t] = np.argmax(cand, axis=0)
            delta = cand[back[t], np.arange(M)] * B[:, obs[t]]
        best = int(np.argmax(delta))
        score += np.log(delta[best])
    path = np.empty(T, np.int64)
    path[-1] = best
    for t in range(T - 1, 0, -1):
        path[t - 1] = back[t, path[t]]
    return float(score), path


# ----------------------------------------------------------------------------- recogniser
class FHMMClassifier:
    """One left-right fuzzy HMM per class on codebook symbols; the class of largest fuzzy
    log-likelihood wins (Sec. III-C). ``lambda`` is chosen from ``lambdas`` on the training folds.

    X: list of per-frame feature arrays ``(T_i, D)`` (:func:`fqhma.recognition.baselines.frame_features`).
    ``lambda`` selection: accuracy of an inner cross-validation over the training subjects
    (``groups``; ``inner_folds`` folds at most); ties go to the smallest ``|lambda|``; with a single
    training subject, resubstitution accuracy on the training data.
    """

    def __init__(self, n_states: int = 4, codebook_size: int = 16, n_iter: int = 20,
                 tol: float = 1e-2, pseudocount: float = 0.1, lambdas=(0.0,), inner_folds: int = 3,
                 seed: int = 0):
        self.n_states, self.codebook_size, self.n_iter = int(n_states), int(codebook_size), int(n_iter)
        self.tol, self.pseudocount, self.seed = float(tol), float(pseudocount), int(seed)
        self.lambdas = tuple(sorted((float(v) for v in lambdas), key=lambda v: (abs(v), v)))
        if not self.lambdas or min(self.lambdas) <= -1:
            raise ValueError(f"lambdas {lambdas} must be non-empty and > -1")
        self.inner_folds = int(inner_folds)

    def _train(self, symbol_lists, y, lam, classes):
        models = []
        for cls in classes:
            seqs = [s for s, lab in zip(symbol_lists, y) if lab == cls]
            if not seqs:  # absent from an inner training fold: this class cannot win there
                models.append(None)
                continue
            pi, A, B = left_right_init(seqs, self.n_states, self.codebook_size, self.pseudocount)
            pi, A, B, _ = baum_welch(seqs, pi, A, B, lam, self.n_iter, self.tol, self.pseudocount)
            models.append((pi, A, B))
        return models

    def _scores(self, models, symbol_lists, lam):
        symbols, offsets = concat(symbol_lists)
        return np.stack([np.full(len(symbol_lists), -np.inf) if m is None
                         else _log_likelihoods(symbols, offsets, m[0], m[1], m[2], lam) for m in models],
                        axis=1)

    def _select_lambda(self, symbol_lists, y, groups):
        if len(self.lambdas) == 1:
            return self.lambdas[0]
        y = np.asarray(y)
        groups = np.arange(len(y)) if groups is None else np.asarray(groups)
        ug = np.unique(groups)
        if len(ug) >= 2:
            fold_of = {g: k % min(self.inner_folds, len(ug))
                       for k, g in enumerate(np.random.default_rng(self.seed).permutation(ug))}
            folds = np.array([fold_of[g] for g in groups])
            splits = [(np.flatnonzero(folds != f), np.flatnonzero(folds == f)) for f in np.unique(folds)]
        else:
            splits = [(np.arange(len(y)), np.arange(len(y)))]
        acc = []
        for lam in self.lambdas:
            hits = 0
            for tr, te in splits:
                models = self._train([symbol_lists[i] for i in tr], y[tr], lam, self.classes_)
                pred = self.classes_[np.argmax(self._scores(models, [symbol_lists[i] for i in te], lam), 1)]
                hits += int(np.sum(pred == y[te]))
            acc.append(hits)
        return self.lambdas[int(np.argmax(acc))]  # first maximum = smallest |lambda|

    def fit(self, X, y, groups=None):
        """Fit the codebook on all training frames, choose lambda, train one FHMM per class."""
        y = np.asarray(y)
        self.classes_ = np.unique(y)
        self.codebook_ = Codebook(self.codebook_size, self.seed).fit(np.concatenate(list(X)))
        symbols = self.codebook_.encode_all(X)
        self.lambda_ = self._select_lambda(symbols, y, groups)
        self.models_ = self._train(symbols, y, self.lambda_, self.classes_)
        return self

    def decision_function(self, X) -> np.ndarray:
        """Fuzzy log-likelihood per frame (natural log / frame) of every sequence under every class
        model, ``(n, n_classes)`` (per frame so that sequences of different lengths compare in ROC)."""
        symbols = self.codebook_.encode_all(X)
        lengths = np.array([len(s) for s in symbols], float)[:, None]
        return self._scores(self.models_, symbols, self.lambda_) / lengths

    def predict(self, X) -> np.ndarray:
        return self.classes_[np.argmax(self.decision_function(X), axis=1)]
