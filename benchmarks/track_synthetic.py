"""Tracking accuracy on the synthetic dataset's own masks against its ground truth.

Usage: ``python benchmarks/track_synthetic.py DATA_DIR [--particles 400 800 2000] [--activities walk jog run]
[--limit N] [--jobs 2] [--skeleton full] [--set key=value ...]``

DATA_DIR is the synthesize stage's output (``index.parquet``, ``truth.parquet``, ``masks/*.npz``).
Prints the mean absolute angle error per joint (degrees, sides matched per sequence; the strict
figure without matching in brackets) and the mean landmark error (pixels) per particle count.
``--set`` overrides tracker parameters (``likelihood.beta=40``, ``damping=0.9``; values parsed as YAML).
"""
from __future__ import annotations

import argparse
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd
import yaml


def _load(path):
    from fqhma.io import load_masks

    return load_masks(path)


def _job(args):
    path, params, seq, seed = args
    from fqhma.tracking.filter import TrackerParams, track_sequence

    out = track_sequence(_load(path), TrackerParams.from_dict(params), np.random.SeedSequence([seed, seq[1]]))
    df = pd.DataFrame(out)
    df.insert(0, "sequence_id", seq[0])
    return df


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("data", type=Path)
    ap.add_argument("--particles", type=int, nargs="+", default=[400, 800, 2000])
    ap.add_argument("--activities", nargs="+", default=["walk", "jog", "run"])
    ap.add_argument("--environments", nargs="+", default=["A"])
    ap.add_argument("--limit", type=int, default=0)
    ap.add_argument("--jobs", type=int, default=max(1, (os.cpu_count() or 1)))
    ap.add_argument("--skeleton", default="full")
    ap.add_argument("--set", nargs="*", default=[])
    args = ap.parse_args()

    from fqhma.evaluation.accuracy import tracking_errors

    index = pd.read_parquet(args.data / "index.parquet")
    index = index[index.activity.isin(args.activities) & index.environment.isin(args.environments)]
    if args.limit:
        index = index.head(args.limit)
    truth = pd.read_parquet(args.data / "truth.parquet")
    base = {"skeleton": args.skeleton}
    for kv in args.set:
        k, v = kv.split("=", 1)
        d = base
        *head, last = k.split(".")
        for h in head:
            d = d.setdefault(h, {})
        d[last] = yaml.safe_load(v)
    print(f"# {len(index)} sequences ({', '.join(args.activities)}; env {', '.join(args.environments)}), "
          f"skeleton {args.skeleton}, overrides {args.set}")
    rows = []
    for n in args.particles:
        params = dict(base, particles=n)
        jobs = [(str(args.data / r.masks), params, (r.sequence_id, i), 0) for i, r in enumerate(index.itertuples())]
        with ProcessPoolExecutor(args.jobs) as ex:
            tracks = pd.concat(list(ex.map(_job, jobs)), ignore_index=True)
        e = tracking_errors(truth, tracks, args.skeleton)
        rows.append((n, e, tracks))
        cells = [f"{e['angle_error_deg'][j]:.1f} ({e['strict']['angle_error_deg'][j]:.1f})"
                 for j in e["angle_error_deg"]]
        if n == args.particles[0]:
            print("| particles | " + " | ".join(e["angle_error_deg"]) + " | landmarks px | IoU | lost |")
            print("|---" * (len(e["angle_error_deg"]) + 4) + "|")
        print(f"| {n} | " + " | ".join(cells) + f" | {e['landmark_error_px']:.2f} | "
              f"{tracks.iou.mean():.3f} | {tracks.lost.mean():.3f} |", flush=True)
    last = rows[-1][2]
    per = last.groupby(last.sequence_id.str.split("_").str[1]).iou.mean()
    print("IoU per activity at", rows[-1][0], "particles:", per.round(3).to_dict())


if __name__ == "__main__":
    main()
