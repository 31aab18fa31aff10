"""Per-video IoU of the extracted silhouettes against ground-truth masks.

Runs the real ``extract`` stage (``extract.source=video``) in a scratch directory, then compares every
``<sequence_id>.npz`` frame by frame with the truth: Weizmann's official ``original_masks.<sequence_id>``
(``--dataset weizmann``; goal of issue 6: mean IoU >= 0.8 on each video) or the synthetic set's rendered
``masks/<sequence_id>.npz`` (``--dataset synthetic``, summarised per activity and environment).

Usage: ``python benchmarks/silhouette_iou.py [--dataset weizmann|synthetic] [--root DIR] [override ...]``;
default roots: ``$FQHMA_SHARED_DATA/weizmann-dev`` (or ``../shared/data/weizmann-dev`` beside the project)
and ``data/synthetic``. Overrides are Hydra overrides of conf/ (e.g. ``extract.low=12``,
``+dataset.activities=[jack,bend]``).
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def default_root() -> Path:
    env = os.environ.get("FQHMA_SHARED_DATA")
    return (Path(env) if env else ROOT.parent / "shared" / "data") / "weizmann-dev"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dataset", choices=["weizmann", "synthetic"], default="weizmann")
    ap.add_argument("--root", type=Path, default=None)
    ap.add_argument("overrides", nargs="*")
    a = ap.parse_args(argv)
    from fqhma.data.datasets import load_weizmann_masks
    from fqhma.data.silhouettes import iou
    from fqhma.io import load_masks
    from stages.compose import composed, render

    root = (a.root or (default_root() if a.dataset == "weizmann" else ROOT / "data" / "synthetic")).resolve()
    marker = "classification_masks.mat" if a.dataset == "weizmann" else "index.parquet"
    if not (root / marker).exists():
        print(f"{root}: no {marker}", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        cfg = composed([f"dataset={a.dataset}", f"dataset.root={root}", "extract.source=video", *a.overrides])
        (tmp / "params.yaml").write_text(render(cfg))
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "stages.extract"], cwd=tmp, check=True,
                       env={**os.environ, "FQHMA_PARAMS": str(tmp / "params.yaml"), "PYTHONPATH": str(ROOT)})
        elapsed = time.perf_counter() - t0
        out = tmp / "data" / "silhouettes"
        import pyarrow.parquet as pq

        index = pq.read_table(out / "index.parquet").to_pandas()
        ids = index.sequence_id.tolist()
        if a.dataset == "synthetic":
            res = index[["sequence_id", "activity", "environment"]].copy()
            res["iou"] = [iou(load_masks(out / f"{s}.npz"), load_masks(root / "masks" / f"{s}.npz")).mean()
                          for s in ids]
            print(res.groupby(["activity", "environment"]).iou.agg(["count", "mean", "min"]).round(3).to_string())
            print(f"all: mean IoU {res.iou.mean():.3f} over {len(res)} sequences (extract stage {elapsed:.1f} s)")
            return 0
        truth = load_weizmann_masks(root / "classification_masks.mat", keys=set(ids))
        print(f"{'video':<14} {'frames':>6} {'mean IoU':>9} {'min IoU':>8}")
        means = []
        for sid in ids:
            m = load_masks(out / f"{sid}.npz")
            t = truth[sid]
            if m.shape != t.shape:
                print(f"{sid}: shape {m.shape} vs official {t.shape}", file=sys.stderr)
                return 1
            v = iou(m, t)
            means.append(v.mean())
            print(f"{sid:<14} {len(v):>6} {v.mean():>9.3f} {v.min():>8.3f}")
        print(f"{'all':<14} {'':>6} {np.mean(means):>9.3f}   (goal >= 0.8 on each; extract stage {elapsed:.1f} s)")
        return 0 if min(means) >= 0.8 else 1


if __name__ == "__main__":
    sys.exit(main())
