"""Track every sequence of the Weizmann masks and report the drawn model's overlap with the silhouette.

Usage: ``python benchmarks/track_weizmann.py MASKS_MAT OUT_DIR [--particles 400] [--jobs 2]
[--skeleton full] [--sheets daria_walk,denis_jack,...] [--set key=value ...]``

MASKS_MAT is the dataset's ``classification_masks.mat`` (``original_masks``: one 144 x 180 x T uint8
array per sequence ``<subject>_<action>``). Prints the mean IoU per action (and the lost fraction),
writes ``OUT_DIR/tracks.parquet``, ``OUT_DIR/iou.json`` and a contact sheet PNG per chosen sequence.
"""
from __future__ import annotations

import argparse
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd
import yaml


def load_original_masks(path) -> dict:
    """``{sequence name: bool (T, H, W)}`` from ``classification_masks.mat``'s ``original_masks``."""
    import scipy.io

    mat = scipy.io.loadmat(path)
    if "original_masks" not in mat:
        raise ValueError(f"{path}: no variable 'original_masks'")
    om = mat["original_masks"]
    return {n: np.ascontiguousarray(np.asarray(om[n][0, 0]).astype(bool).transpose(2, 0, 1))
            for n in om.dtype.names}


def _job(args):
    name, masks, params, seed = args
    from fqhma.tracking.filter import TrackerParams, track_sequence

    import hashlib
    digest = int.from_bytes(hashlib.sha256(name.encode()).digest()[:4], "little")
    out = track_sequence(masks, TrackerParams.from_dict(params), np.random.SeedSequence([seed, digest]))
    df = pd.DataFrame(out)
    subject, action = name.split("_", 1)
    df.insert(0, "sequence_id", name)
    df.insert(1, "subject", subject)
    # lena_walk1, lena_run2, ... are repetitions; wave1 and wave2 are two actions
    df.insert(2, "activity", action if action.startswith("wave") else action.rstrip("0123456789"))
    return df


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mat", type=Path)
    ap.add_argument("out", type=Path)
    ap.add_argument("--particles", type=int, default=400)
    ap.add_argument("--jobs", type=int, default=max(1, os.cpu_count() or 1))
    ap.add_argument("--skeleton", default="full")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--sheets", default="daria_walk,denis_jack,eli_bend,ido_wave2,ira_run,lena_wave1")
    ap.add_argument("--set", nargs="*", default=[])
    args = ap.parse_args()

    from fqhma.tracking import drawing as vz
    from fqhma.io import write_json, write_parquet

    seqs = load_original_masks(args.mat)
    params = {"particles": args.particles, "skeleton": args.skeleton}
    for kv in args.set:
        k, v = kv.split("=", 1)
        d = params
        *head, last = k.split(".")
        for h in head:
            d = d.setdefault(h, {})
        d[last] = yaml.safe_load(v)
    jobs = [(n, m, params, args.seed) for n, m in sorted(seqs.items())]
    with ProcessPoolExecutor(args.jobs) as ex:
        tracks = pd.concat(list(ex.map(_job, jobs)), ignore_index=True)
    args.out.mkdir(parents=True, exist_ok=True)
    import pyarrow as pa

    write_parquet(args.out / "tracks.parquet", pa.Table.from_pandas(tracks, preserve_index=False))
    per = tracks.groupby("activity").agg(iou=("iou", "mean"), lost=("lost", "mean"),
                                         sequences=("sequence_id", "nunique"))
    per_seq = tracks.groupby("sequence_id").iou.mean()
    print(f"# {len(seqs)} sequences, {len(tracks)} frames, {args.particles} particles, skeleton "
          f"{args.skeleton}, overrides {args.set}")
    print("| action | sequences | mean IoU | worst sequence IoU | lost frames |")
    print("|---|---|---|---|---|")
    for act, r in per.iterrows():
        worst = per_seq[tracks.groupby("sequence_id").activity.first() == act].min()
        print(f"| {act} | {r.sequences} | {r.iou:.3f} | {worst:.3f} | {100 * r.lost:.1f} % |")
    print(f"| all | {len(seqs)} | {tracks.iou.mean():.3f} | {per_seq.min():.3f} | {100 * tracks.lost.mean():.1f} % |")
    write_json(args.out / "iou.json", {"particles": args.particles, "skeleton": args.skeleton,
                                       "per_action": per.iou.round(4).to_dict(),
                                       "per_sequence": per_seq.round(4).to_dict(),
                                       "mean": float(tracks.iou.mean())})
    for name in [s for s in args.sheets.split(",") if s in seqs]:
        t = tracks[tracks.sequence_id == name].reset_index(drop=True)
        sheet = vz.track_contact_sheet(seqs[name], t, args.skeleton, n=12, cols=6, scale=3, title=name)
        vz.write_png(args.out / f"sheet_{name}.png", sheet)
        print("contact sheet:", args.out / f"sheet_{name}.png")


if __name__ == "__main__":
    main()
