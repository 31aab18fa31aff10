"""Per-video IoU of the extracted silhouettes against Weizmann's official ``original_masks``.

Runs the real ``extract`` stage (``extract.source=video``) on a Weizmann folder in a scratch directory,
then compares every ``<sequence_id>.npz`` with ``original_masks.<sequence_id>`` frame by frame.
Goal (issue 6): mean IoU >= 0.8 on each video.

Usage: ``python benchmarks/silhouette_iou.py [--root WEIZMANN_DIR] [override ...]``; the default root is
``$FQHMA_SHARED_DATA/weizmann-dev`` or ``../shared/data/weizmann-dev`` beside the project.
Overrides are Hydra overrides of conf/ (e.g. ``extract.low=12``).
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
    ap.add_argument("--root", type=Path, default=default_root())
    ap.add_argument("overrides", nargs="*")
    a = ap.parse_args(argv)
    from fqhma.datasets import load_weizmann_masks
    from fqhma.silhouettes import iou, load_masks
    from stages.compose import composed, render

    root = a.root.resolve()
    if not (root / "classification_masks.mat").exists():
        print(f"{root}: no classification_masks.mat", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        cfg = composed(["dataset=weizmann", f"dataset.root={root}", "extract.source=video", *a.overrides])
        (tmp / "params.yaml").write_text(render(cfg))
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "stages.extract"], cwd=tmp, check=True,
                       env={**os.environ, "FQHMA_PARAMS": str(tmp / "params.yaml"), "PYTHONPATH": str(ROOT)})
        elapsed = time.perf_counter() - t0
        out = tmp / "data" / "silhouettes"
        import pyarrow.parquet as pq

        ids = pq.read_table(out / "index.parquet").column("sequence_id").to_pylist()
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
