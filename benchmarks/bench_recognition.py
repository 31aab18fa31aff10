"""Time to recognise one sequence: QNT nearest template vs hmmlearn 4-state CategoricalHMM scoring.

The same toy 6-class set (periodic joint-angle sequences of 40-60 frames, 9 joints and 9 landmark
distances as in the full skeleton) is recognised by both in the same run: the QNT against the
templates of 5 training sequences per class (``fqhma.recognition.qnt.QNTClassifier``, with the default
``qnt.normalization = shift``, the minimum over 24 circular shifts, and without), the HMM by one 4-state
left-right ``CategoricalHMM`` per class over a 16-word k-means codebook of the per-frame features,
classifying by the largest log-likelihood (``model.score`` per class). Prints ms per sequence and the
ratio; the goal (issue 3) is <= 0.1 ms and >= 10x faster. The paper's figure: 10.591 ms.

Usage: ``python benchmarks/bench_recognition.py [--repeats 15]`` (one BLAS thread, median of repeats)
"""
from __future__ import annotations

import argparse
import time
import warnings

import numpy as np


def toy_set(n_per_class: int, seed: int):
    """Normalised (T, 18) crisp tracks (9 angles / 2 pi, 9 distances) of 6 classes, with velocities."""
    classes = np.random.default_rng(2009)  # the classes are the same in every set
    rng = np.random.default_rng(seed)
    seqs, vel, hip, y = [], [], [], []
    for c in range(6):
        f = 1.0 / (14 + 3 * c)
        amp = 0.03 + 0.015 * c
        base = classes.uniform(0.3, 0.7, 18)
        for _ in range(n_per_class):
            T = int(rng.integers(40, 61))
            ph = 2 * np.pi * (f * np.arange(T)[:, None] + rng.uniform()) + np.linspace(0, np.pi, 18)
            x = base + amp * np.sin(ph) + 0.005 * rng.standard_normal((T, 18))
            seqs.append(np.clip(x, 0, 1))
            vel.append(np.gradient(x[:, :9] * 2 * np.pi, axis=0))
            hip.append(np.full(T, 0.02 * c))
            y.append(c)
    return seqs, vel, hip, np.array(y)


def timeit(fn, repeats: int) -> float:
    """Median wall time (s) of ``fn()`` over ``repeats`` runs."""
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--train-per-class", type=int, default=5)
    ap.add_argument("--test-per-class", type=int, default=20)
    args = ap.parse_args(argv)

    from hmmlearn.hmm import CategoricalHMM
    from sklearn.cluster import KMeans
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)  # one BLAS thread for both: the timings measure the methods, not the scheduler

    from fqhma.recognition.qnt import QNTClassifier, build_qnt

    periodic = np.r_[np.ones(9, bool), np.zeros(9, bool)]
    n_states = np.where(periodic, 16, 12)
    tr = toy_set(args.train_per_class, 0)
    te = toy_set(args.test_per_class, 1)

    def qnts(s):
        return np.stack([build_qnt(x, periodic, n_states, angular_velocity=v, hip_speed=h,
                                   angular_velocity_mode="mean", velocity_weight=2.0, hip_speed_weight=4.0)
                         for x, v, h in zip(*s[:3])])

    Xtr, Xte = qnts(tr), qnts(te)
    n = len(Xte)
    res = {}
    for shift in (True, False):
        clf = QNTClassifier(shift=shift).fit(Xtr, tr[3])

        def one_by_one(clf=clf):
            for i in range(n):
                clf.predict(Xte[i:i + 1])

        res[shift] = (timeit(one_by_one, args.repeats) / n,
                      timeit(lambda clf=clf: clf.predict(Xte), args.repeats) / n,
                      float(np.mean(clf.predict(Xte) == te[3])))
    t_build = timeit(lambda: qnts(te), args.repeats) / n
    t_qnt = res[True][0]

    # HMM baseline on the same sequences
    km = KMeans(16, n_init=3, random_state=0).fit(np.concatenate(tr[0]))
    models = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for c in range(6):
            xs = [km.predict(x)[:, None] for x, yy in zip(tr[0], tr[3]) if yy == c]
            hmm = CategoricalHMM(4, n_features=16, init_params="e", params="ste", n_iter=20, random_state=0)
            hmm.startprob_ = np.array([1.0, 0, 0, 0])
            hmm.transmat_ = np.array([[.5, .5, 0, 0], [0, .5, .5, 0], [0, 0, .5, .5], [0, 0, 0, 1.0]])
            hmm.fit(np.concatenate(xs), [len(x) for x in xs])
            models.append(hmm)
    codes = [km.predict(x)[:, None] for x in te[0]]  # quantised once, outside the timing

    def hmm_one_by_one():
        return [int(np.argmax([m.score(o) for m in models])) for o in codes]

    t_hmm = timeit(hmm_one_by_one, args.repeats) / n
    acc_hmm = float(np.mean(np.array(hmm_one_by_one()) == te[3]))

    print(f"sequences: {n} test, {len(Xtr)} templates of 6 classes, QNT {Xtr.shape[1]}x{Xtr.shape[2]}")
    for shift, name in ((True, "shift (default)"), (False, "no shift")):
        one, batch, acc = res[shift]
        print(f"QNT {name:15s}: one call per sequence {1e3 * one:.4f} ms, batched {1e3 * batch:.4f} ms/sequence "
              f"(accuracy {acc:.2f}); HMM/QNT {t_hmm / one:.1f}x (batched {t_hmm / batch:.1f}x)")
    print(f"QNT building (resample + quantise)     : {1e3 * t_build:.4f} ms/sequence")
    print(f"HMM scoring, 6 x 4-state CategoricalHMM: {1e3 * t_hmm:.4f} ms/sequence (accuracy {acc_hmm:.2f})")
    print(f"goal (default, one call): <= 0.1 ms and >= 10x: {'met' if t_qnt <= 1e-4 and t_hmm / t_qnt >= 10 else 'NOT met'}")
    print("paper: 10.591 ms per recognition")


if __name__ == "__main__":
    main()
