"""Speed on real video: the extract stage's seconds per KTH clip and the tracker's frames/s on KTH S1
sequences, with this code's real-video options against the code without them, interleaved in the
same run on the same clips.

Usage: ``python benchmarks/bench_real_video.py KTH_ROOT [--clips 3] [--sequences 4] [--repeat 2]``

``without``: ``extract.inplace: off``, ``shadow_flat: 0``, ``shadow_texture`` and ``shadow_texture_grey: 0.15``,
``shadow_uniform_grey: 0``, ``shadow_flat_noise: 0``, ``reach: 0``,
``tracking.scale: sequence`` (the code's behaviour without its real-video options); ``default``: the
defaults.
Extract: every repetition of a clip (its frame range of ``00sequences.txt``) through
:func:`fqhma.data.silhouettes.extract_silhouettes`, decoding excluded. Tracking: 400 particles, one run
per sequence, the silhouettes of the ``default`` extraction for both. Process CPU time (one thread),
best of ``--repeat``.
"""
from __future__ import annotations

import os

for _v in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main(argv=None) -> int:
    from fqhma.data.datasets import parse_kth_sequences
    from fqhma.data.silhouettes import SubtractionParams, extract_silhouettes
    from fqhma.data.video import read_video
    from fqhma.tracking.filter import TrackerParams, track_sequence

    ap = argparse.ArgumentParser()
    ap.add_argument("root", type=Path)
    ap.add_argument("--clips", type=int, default=3)
    ap.add_argument("--sequences", type=int, default=4)
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args(argv)
    seqs = parse_kth_sequences(args.root / "00sequences.txt")
    clips = sorted(p for p in args.root.glob("*.avi") if any(a in p.name for a in ("walking", "running", "jogging")))
    if not clips:
        print(f"{args.root}: no KTH walking/jogging/running clips", file=sys.stderr)
        return 2
    # one clip per scenario first (d4's plain wall, d2's zoom), then the rest in name order
    by_env = {}
    for p in clips:
        by_env.setdefault(p.stem.replace("_uncomp", "")[-2:], p)
    chosen = list(dict.fromkeys(list(by_env.values()) + clips))[:args.clips]
    ex = {"without": SubtractionParams(inplace="off", shadow_flat=0.0, shadow_texture=0.15, shadow_texture_grey=0.15,
                                       shadow_uniform_grey=0.0, shadow_flat_noise=0.0, reach=0.0),
          "default": SubtractionParams()}
    tp = {"without": TrackerParams(scale="sequence"), "default": TrackerParams()}
    ext = {k: [] for k in ex}
    masks = []
    for p in chosen:
        frames = read_video(p)
        parts = [frames[a:b] for a, b in seqs[p.stem.replace("_uncomp", "")]]
        extract_silhouettes(parts[0][:5], ex["default"])  # (numba compiled outside the timing)
        for k in ex:
            best = np.inf
            for _ in range(args.repeat):
                t0 = time.process_time()
                out = [extract_silhouettes(f, ex[k])[0] for f in parts]
                best = min(best, time.process_time() - t0)
            ext[k].append(best)
            if k == "default":
                masks.extend(out)
    print(f"extract, seconds per clip ({len(chosen)} clips: {', '.join(p.stem for p in chosen)}):")
    for k in ex:
        print(f"  {k:7s} {np.mean(ext[k]):.2f} s  (per clip: {', '.join(f'{x:.2f}' for x in ext[k])})")
    print(f"  default / without: {np.mean(ext['default']) / np.mean(ext['without']):.2f}")
    use = masks[:args.sequences]
    n = sum(len(m) for m in use)
    track_sequence(use[0][:8], tp["default"], 0)  # (compile)
    rate = {}
    for k in tp:
        best = np.inf
        for _ in range(args.repeat):
            t0 = time.process_time()
            for i, m in enumerate(use):
                track_sequence(m, tp[k], i)
            best = min(best, time.process_time() - t0)
        rate[k] = n / best
    print(f"tracker, frames/s ({len(use)} sequences, {n} frames, 400 particles, initial search included):")
    for k in tp:
        print(f"  {k:7s} {rate[k]:.1f}")
    print(f"  default / without: {rate['default'] / rate['without']:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
