"""Discrete HMM baseline (Sec. III-C, Tables VI-X): per-frame features of the tracks, a k-means
codebook, one 4-state left-right ``CategoricalHMM`` (hmmlearn) per class, classification by the
largest log-likelihood (docs/paper-reading.md §7).

Left-right: ``startprob_ = [1, 0, 0, 0]`` and an upper-bidiagonal ``transmat_`` set before training,
``s`` and ``t`` left out of ``init_params`` so Baum-Welch keeps their zeros (EM is multiplicative).
Training is hmmlearn's Baum-Welch; test sequences are scored with the compiled forward recursion of
:mod:`fqhma.recognition.baselines.fhmm` at ``lambda = 0`` on the trained parameters, which equals hmmlearn's
``score`` to 1e-9 (tests/recognition/test_hmm.py) and is ~25 times faster than calling it per sequence.
"""
from __future__ import annotations

import logging
import warnings

import numpy as np

from fqhma.recognition.baselines import Codebook, left_right_init


class HMMClassifier:
    """One left-right discrete HMM per class over codebook symbols (hmmlearn ``CategoricalHMM``).

    X: list of per-frame feature arrays ``(T_i, D)``. ``pseudocount`` is added to the expected
    emission counts (hmmlearn's Dirichlet ``emissionprob_prior = 1 + pseudocount``) so that a symbol
    unseen in training does not give a test sequence probability zero.
    """

    def __init__(self, n_states: int = 4, codebook_size: int = 16, n_iter: int = 20,
                 tol: float = 1e-2, pseudocount: float = 0.1, seed: int = 0):
        self.n_states, self.codebook_size, self.n_iter = int(n_states), int(codebook_size), int(n_iter)
        self.tol, self.pseudocount, self.seed = float(tol), float(pseudocount), int(seed)

    def _model(self, seqs):
        from hmmlearn.hmm import CategoricalHMM

        pi, A, B = left_right_init(seqs, self.n_states, self.codebook_size, self.pseudocount)
        m = CategoricalHMM(n_components=self.n_states, n_features=self.codebook_size,
                           emissionprob_prior=1.0 + self.pseudocount, params="ste", init_params="",
                           n_iter=self.n_iter, tol=self.tol, random_state=self.seed,
                           implementation="scaling")
        m.startprob_, m.transmat_, m.emissionprob_ = pi, A, B
        return m

    def fit(self, X, y, groups=None):
        """Fit the codebook on all training frames, then one HMM per class (``groups`` unused)."""
        y = np.asarray(y)
        self.classes_ = np.unique(y)
        self.codebook_ = Codebook(self.codebook_size, self.seed).fit(np.concatenate(list(X)))
        symbols = self.codebook_.encode_all(X)
        self.models_ = []
        hl = logging.getLogger("hmmlearn")
        level, hl.level = hl.level, logging.ERROR  # "model is not converging" is expected at n_iter
        try:
            for cls in self.classes_:
                seqs = [s for s, lab in zip(symbols, y) if lab == cls]
                m = self._model(seqs)
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    m.fit(np.concatenate(seqs)[:, None], [len(s) for s in seqs])
                self.models_.append(m)
        finally:
            hl.level = level
        return self

    def decision_function(self, X) -> np.ndarray:
        """Log-likelihood per frame (natural log / frame) of every sequence under every class's HMM,
        ``(n, n_classes)``: the argmax is the largest-likelihood class, and dividing by the length
        makes scores of sequences of different lengths comparable (ROC, Fig. 9)."""
        from fqhma.recognition.baselines.fhmm import log_likelihoods

        symbols = self.codebook_.encode_all(X)
        ll = np.stack([log_likelihoods(symbols, m.startprob_, m.transmat_, m.emissionprob_, 0.0)
                       for m in self.models_], axis=1)
        return ll / np.array([len(s) for s in symbols], float)[:, None]

    def predict(self, X) -> np.ndarray:
        return self.classes_[np.argmax(self.decision_function(X), axis=1)]
