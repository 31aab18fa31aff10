"""Speed of the fuzzy HMM (numba) against hmmlearn's CategoricalHMM on the same left-right model:
log-likelihood of 150 sequences of 50 frames, and 20 Baum-Welch iterations on 25 of them.
Prints the times and the ratios FHMM / hmmlearn measured in this run.

Usage: python -m benchmarks.bench_fhmm
"""
from __future__ import annotations

import time

import numpy as np
from hmmlearn.hmm import CategoricalHMM

from fqhma.recognition.baselines import left_right_init
from fqhma.recognition.baselines.fhmm import baum_welch, log_likelihoods


def best(f, repeat=5):
    t = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        t.append(time.perf_counter() - t0)
    return min(t)


def main():
    rng = np.random.default_rng(0)
    seqs = [rng.integers(0, 16, size=50) for _ in range(150)]
    pi, A, B = left_right_init(seqs, 4, 16, 0.1)
    m = CategoricalHMM(4, n_features=16, init_params="", params="ste", n_iter=20, tol=-np.inf,
                       emissionprob_prior=1.1, implementation="scaling")
    m.startprob_, m.transmat_, m.emissionprob_ = pi, A, B
    log_likelihoods(seqs[:2], pi, A, B, 1.0)  # compile
    t_h = best(lambda: [m.score(s[:, None]) for s in seqs])
    t_f0 = best(lambda: log_likelihoods(seqs, pi, A, B, 0.0))
    t_f1 = best(lambda: log_likelihoods(seqs, pi, A, B, 1.0))
    print(f"log-likelihood of 150 x 50 frames: hmmlearn {t_h * 1e3:.2f} ms, FHMM lambda=0 {t_f0 * 1e3:.2f} ms "
          f"(ratio {t_f0 / t_h:.3f}), lambda=1 {t_f1 * 1e3:.2f} ms (ratio {t_f1 / t_h:.3f})")
    train = seqs[:25]
    X, L = np.concatenate(train)[:, None], [len(s) for s in train]

    def fit_h():
        mm = CategoricalHMM(4, n_features=16, init_params="", params="ste", n_iter=20, tol=-np.inf,
                            emissionprob_prior=1.1, implementation="scaling")
        mm.startprob_, mm.transmat_, mm.emissionprob_ = pi, A, B
        mm.fit(X, L)

    t_th = best(fit_h, 3)
    t_tf = best(lambda: baum_welch(train, pi, A, B, 1.0, 20, -np.inf, 0.1), 3)
    print(f"20 Baum-Welch iterations on 25 x 50 frames: hmmlearn {t_th * 1e3:.1f} ms, FHMM {t_tf * 1e3:.1f} ms "
          f"(ratio {t_tf / t_th:.3f})")


if __name__ == "__main__":
    main()
