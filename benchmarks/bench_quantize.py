"""Seconds per 1000 frames to quantise a track table (fqhma.fuzzy.circle.quantize_track), full skeleton.

Baseline in the same run: a per-row Python loop that quantises each value with the quantity space's
scalar API (what a naive implementation does), on a slice of the same table.

Usage: ``python benchmarks/bench_quantize.py [--frames 50000]``
"""
from __future__ import annotations

import argparse
import time

import numpy as np
import pandas as pd


def toy_tracks(n_frames: int, seed: int = 0) -> pd.DataFrame:
    from fqhma import skeleton as sk

    rng = np.random.default_rng(seed)
    skel = sk.get_skeleton("full")
    per = 50
    n_seq = max(1, n_frames // per)
    T = n_seq * per
    ang = {j: rng.uniform(lo, hi, T) for j, (lo, hi) in skel.limits.items()}
    L = sk.segment_lengths(np.full(T, 100.0))
    pts = sk.forward(ang, L)
    tx, ty = rng.uniform(40, 140, T), np.full(T, 70.0)
    d = {"sequence_id": np.repeat([f"s{i:05d}" for i in range(n_seq)], per), "subject": "p", "activity": "walk",
         "environment": "A", "frame": np.tile(np.arange(per), n_seq).astype(np.int32), "tx": tx, "ty": ty}
    d.update(ang)
    d.update({f"len_{k}": v for k, v in L.items()})
    for lm in tuple(skel.landmarks) + ("H",):
        img = sk.to_image(pts[lm], tx, ty)
        d[f"{lm}_x"], d[f"{lm}_y"] = img[:, 0], img[:, 1]
    return pd.DataFrame(d)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=50000)
    args = ap.parse_args(argv)

    from fqhma.fuzzy.circle import UnitCircle, quantize_track

    tracks = toy_tracks(args.frames)
    circ = UnitCircle()
    quantize_track(tracks.iloc[:500], "full", circ)  # warm-up
    t0 = time.perf_counter()
    table = quantize_track(tracks, "full", circ)
    t = time.perf_counter() - t0
    n = len(tracks)

    # baseline: scalar loop over the joint angles of a slice (orientation only, so it is a lower bound)
    qs = circ.orientation
    sl = tracks.iloc[:1000]
    joints = [c for c in ("trunk", "shoulder", "elbow", "hip", "knee", "shoulder2", "elbow2", "hip2", "knee2")]
    t1 = time.perf_counter()
    for _, row in sl.iterrows():
        for j in joints:
            v = row[j] / (2 * np.pi)
            m = qs.membership(v)
            int(np.argmax(m)) + 1
    tb = (time.perf_counter() - t1) / len(sl)

    print(f"quantize_track: {n} frames -> {table.num_rows} rows in {t:.3f} s = {1000 * t / n:.4f} s per 1000 frames")
    print(f"scalar per-row loop (orientation only): {1000 * tb:.4f} s per 1000 frames; ratio {tb / (t / n):.0f}x")
    print(f"goal: well under 1 s per 1000 frames: {'met' if 1000 * t / n < 0.1 else 'NOT met'}")


if __name__ == "__main__":
    main()
