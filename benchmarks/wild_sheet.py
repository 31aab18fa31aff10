"""Contact sheet of the synthetic scenes beside real KTH frames (issue 26): does the data look like video?

Usage: ``python benchmarks/wild_sheet.py --root data/synthetic [--kth DIR] --out sheet.png
[--environments outdoor scale ...] [--per-row 6] [--rows 2] [--truth]``. Each environment gets ``--rows``
rows of ``--per-row`` frames from its sequences (evenly spaced frames of different sequences), each
KTH video under ``--kth`` (``*.avi``) one row of frames; with ``--truth`` the true silhouette's outline
is drawn in red. Frames are scaled to a common height; decoding goes through :mod:`fqhma.data.video`.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

TILE_H = 144


def _fit(frame: np.ndarray) -> np.ndarray:
    import cv2

    h, w = frame.shape[:2]
    return cv2.resize(frame, (round(w * TILE_H / h), TILE_H), interpolation=cv2.INTER_NEAREST)


def _label(text: str, width: int) -> np.ndarray:
    import cv2

    lab = np.full((14, width, 3), 255, np.uint8)
    cv2.putText(lab, text, (2, 11), cv2.FONT_HERSHEY_PLAIN, 0.8, (0, 0, 0), 1)
    return lab


def _outline(frame, mask):
    import cv2

    out = frame.copy()
    edge = cv2.morphologyEx(mask.astype(np.uint8), cv2.MORPH_GRADIENT, np.ones((3, 3), np.uint8)) > 0
    out[edge] = (255, 0, 0)
    return out


def synthetic_rows(root: Path, envs, per_row: int, rows: int, truth: bool):
    import pyarrow.parquet as pq

    from fqhma.data.video import read_frames
    from fqhma.io import load_masks

    index = pq.read_table(root / "index.parquet").to_pandas()
    out = []
    for env in envs:
        seqs = index[index["environment"] == env].sort_values("sequence_id")
        if seqs.empty:
            raise ValueError(f"{root / 'index.parquet'}: no sequences of environment {env!r}")
        picks = seqs.iloc[np.linspace(0, len(seqs) - 1, per_row * rows).round().astype(int)]
        tiles = []
        for k, (_, r) in enumerate(picks.iterrows()):
            frames = read_frames(root / r["video"], color="rgb")
            t = int(round((k % per_row + 0.5) / per_row * (len(frames) - 1)))
            f = frames[t]
            if truth and r.get("masks"):
                f = _outline(f, load_masks(root / r["masks"])[t])
            tiles.append(_fit(f))
        for i in range(rows):
            line = np.concatenate(tiles[i * per_row:(i + 1) * per_row], 1)
            out.append(np.concatenate([_label(f"synthetic {env}", line.shape[1]), line], 0))
    return out


def kth_rows(kth: Path, per_row: int):
    from fqhma.data.video import read_frames

    out = []
    for v in sorted(kth.glob("*.avi")):
        frames = read_frames(v, color="rgb")
        ts = np.linspace(0.1, 0.9, per_row) * (len(frames) - 1)
        line = np.concatenate([_fit(frames[int(t)]) for t in ts], 1)
        out.append(np.concatenate([_label(f"KTH {v.stem}", line.shape[1]), line], 0))
    return out


def main(argv=None) -> int:
    import cv2

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", type=Path, required=True)
    ap.add_argument("--kth", type=Path, default=None)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--environments", nargs="+", default=["outdoor", "scale", "clothes", "indoor"])
    ap.add_argument("--per-row", type=int, default=6)
    ap.add_argument("--rows", type=int, default=2)
    ap.add_argument("--truth", action="store_true")
    a = ap.parse_args(argv)
    lines = synthetic_rows(a.root, a.environments, a.per_row, a.rows, a.truth)
    if a.kth is not None:
        lines += kth_rows(a.kth, a.per_row)
    width = max(x.shape[1] for x in lines)
    lines = [np.pad(x, ((0, 2), (0, width - x.shape[1]), (0, 0)), constant_values=255) for x in lines]
    a.out.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(a.out), np.concatenate(lines, 0)[..., ::-1]):
        raise SystemExit(f"{a.out}: cannot write")
    print(a.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
