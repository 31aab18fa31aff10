"""Recognition rate of the QNT options (qnt.normalization x velocity features x skeleton) on a track table.

Quantises a tracks (or ground-truth) parquet with ``fqhma.fuzzy.circle.quantize_track``, builds the QNTs
with every option and scores leave-one-subject-out nearest-template recognition on the protocol sets
(the synthetic data's s1, s2, s3: activities, train and test environments). Prints the mean per-class
correct classification rate (%) of each option. A development aid for choosing the defaults; the
pipeline's own figures come from the evaluate stage.

Velocity features: ``off`` (qnt.velocity false), ``frame`` / ``mean`` (qnt.angular_velocity) with the
weights given (defaults: conf/qnt/default.yaml's).

Usage: ``python benchmarks/bench_qnt_options.py data/synthetic/truth.parquet [--m 24]
[--orientation-offset 0.5] [--velocity-weight 2] [--hip-speed-weight 4]``
"""
from __future__ import annotations

import argparse
import itertools
import sys

import numpy as np
import pandas as pd

SETS = {  # conf/dataset/synthetic.yaml
    "s1": (["walk", "jog", "run"], "A", "A"),
    "s2": (["bend", "walk", "jack", "jump", "wave1", "wave2"], "A", "A"),
    "s3": (["walk", "jog", "run", "wave1", "wave2"], "A", "B"),
}


def loso_ccr(X, ids, acts, env_train, env_test, shift):
    from fqhma.recognition.qnt import QNTClassifier

    sel = ids["activity"].isin(acts).to_numpy()
    tr_env = sel & (ids["environment"] == env_train).to_numpy()
    te_env = sel & (ids["environment"] == env_test).to_numpy()
    y = ids["activity"].to_numpy()
    subj = ids["subject"].to_numpy()
    hits = {a: [] for a in acts}
    for s in np.unique(subj[te_env]):
        tr = tr_env & (subj != s)
        te = te_env & (subj == s)
        if not te.any() or len(np.unique(y[tr])) < len(acts):
            continue
        p = QNTClassifier(shift=shift).fit(X[tr], y[tr]).predict(X[te])
        for a, ok in zip(y[te], p == y[te]):
            hits[a].append(ok)
    per = {a: 100 * np.mean(v) for a, v in hits.items() if v}
    return float(np.mean(list(per.values()))), per


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("tracks")
    ap.add_argument("--m", type=int, default=24)
    ap.add_argument("--orientation-offset", type=float, default=0.5)
    ap.add_argument("--velocity-weight", type=float, default=2.0)
    ap.add_argument("--hip-speed-weight", type=float, default=4.0)
    ap.add_argument("--per-class", action="store_true", help="print the per-class rates too")
    args = ap.parse_args(argv)

    from fqhma.fuzzy.circle import UnitCircle, quantize_track
    from fqhma.recognition.qnt import build_qnts

    tracks = pd.read_parquet(args.tracks)
    if "run" in tracks.columns and tracks["run"].nunique() > 1:  # (each run would count as a test sequence)
        print(f"{args.tracks}: several tracker runs; taking run 0", file=sys.stderr)
        tracks = tracks[tracks["run"] == 0]
    circ = UnitCircle(orientation_offset=args.orientation_offset)
    print(f"{'skeleton':8s} {'normalization':13s} {'velocity':8s} " + " ".join(f"{k:>6s}" for k in SETS))
    for skel in ("half", "full"):
        states = quantize_track(tracks, skel, circ).to_pandas()
        for norm, vel in itertools.product(("resample", "shift", "cycle"), ("off", "frame", "mean")):
            ids, X, _ = build_qnts(states, r=circ.r, s=circ.s, kappa0=circ.kappa0,
                                   orientation_offset=circ.orientation_offset, m=args.m,
                                   normalization=norm, velocity=vel != "off", angular_velocity_mode=(
                                       "frame" if vel == "off" else vel), velocity_weight=args.velocity_weight,
                                   hip_speed_weight=args.hip_speed_weight)
            res = {k: loso_ccr(X, ids, *v, shift=norm == "shift") for k, v in SETS.items()}
            print(f"{skel:8s} {norm:13s} {vel:8s} " + " ".join(f"{res[k][0]:6.1f}" for k in SETS))
            if args.per_class:
                for k, (_, per) in res.items():
                    print("    ", k, {a: round(v) for a, v in per.items()})


if __name__ == "__main__":
    main()
