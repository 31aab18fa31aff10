"""Contact sheet of extracted silhouettes: for each sequence a few frames with the silhouette overlaid.

Usage: ``python benchmarks/contact_sheet.py --silhouettes data/silhouettes --root DATASET_ROOT
--out reports/contact_sheet.png [--per-sequence 6] [--max-sequences 60]``. The video of each sequence is
``index.parquet``'s ``video`` column under ``--root``; frames are decoded with ``fqhma.data.video``.
Silhouette pixels are tinted green and its outline drawn red, so misses and spill are visible.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np


def tile(frame: np.ndarray, mask: np.ndarray) -> np.ndarray:
    import cv2

    out = frame.astype(np.float32).copy()
    out[mask] = 0.5 * out[mask] + 0.5 * np.array([0, 255, 0], np.float32)
    out = out.astype(np.uint8)
    edge = cv2.morphologyEx(mask.astype(np.uint8), cv2.MORPH_GRADIENT, np.ones((3, 3), np.uint8)) > 0
    out[edge] = (0, 0, 255)
    return out


def main(argv=None) -> int:
    import cv2
    import pyarrow.parquet as pq

    from fqhma.io import load_masks
    from fqhma.data.video import Decoder

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--silhouettes", type=Path, default=Path("data/silhouettes"))
    ap.add_argument("--root", type=Path, required=True)
    ap.add_argument("--out", type=Path, default=Path("reports/contact_sheet.png"))
    ap.add_argument("--per-sequence", type=int, default=6)
    ap.add_argument("--max-sequences", type=int, default=60)
    a = ap.parse_args(argv)
    rows = pq.read_table(a.silhouettes / "index.parquet").to_pylist()[:a.max_sequences]
    lines = []
    cache = {}
    with Decoder() as dec:
        for r in rows:
            m = load_masks(a.silhouettes / f"{r['sequence_id']}.npz")
            if r["video"] not in cache:
                cache = {r["video"]: dec.read(a.root / r["video"])}
            frames = cache[r["video"]][r["start_frame"]:r["start_frame"] + len(m)]
            ts = np.linspace(0, len(m) - 1, a.per_sequence).round().astype(int)
            tiles = [tile(frames[t], m[t]) for t in ts]
            line = np.concatenate(tiles, 1)
            label = np.full((14, line.shape[1], 3), 255, np.uint8)
            cv2.putText(label, f"{r['sequence_id']} ({r['activity']}, {r['n_frames']} fr, "
                        f"{r.get('empty_frames', 0)} empty)", (2, 11), cv2.FONT_HERSHEY_PLAIN, 0.8, (0, 0, 0), 1)
            lines.append(np.concatenate([label, line], 0))
    width = max(x.shape[1] for x in lines)
    lines = [np.pad(x, ((0, 0), (0, width - x.shape[1]), (0, 0)), constant_values=255) for x in lines]
    sheet = np.concatenate(lines, 0)
    from fqhma.io import atomic_path

    with atomic_path(a.out, ".png") as tmp:
        if not cv2.imwrite(str(tmp), sheet):
            print(f"{a.out}: could not write PNG", file=sys.stderr)
            return 1
    print(f"{a.out}: {len(lines)} sequences, {sheet.shape[1]}x{sheet.shape[0]} px")
    return 0


if __name__ == "__main__":
    sys.exit(main())
