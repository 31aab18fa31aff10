"""Wall time of the recogniser's tracking of one query: its ``tracking.runs`` runs one after another
against the same runs on the command's executor, a pool of ``--jobs`` processes (``fqhma.compute.executor``,
``processes``; ``fqhma.recognition.footage.track_runs``), same run.

Usage: ``python benchmarks/bench_recognise.py [--frames 50] [--runs 3] [--jobs 2] [--repeat 2]``

The query is benchmarks/bench_tracking.py's rendered walk (180 x 144, 80 px tall body) with the default
tracking config (``params.yaml``: automatic initialisation included). The pool is started once, before
timing (as the command starts it once for all its inputs). Prints the best wall time of each and the ratio
serial / pool; the tracks are checked equal.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_tracking import rendered_walk  # noqa: E402


def main(argv=None) -> int:
    from omegaconf import OmegaConf

    from fqhma.compute import Compute, executor
    from fqhma.recognition.footage import track_runs
    from fqhma.tracking.filter import tracking_params

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=50)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args(argv)
    cfg = OmegaConf.load(Path(__file__).resolve().parents[1] / "params.yaml")
    cfg.tracking.runs = args.runs
    tp = tracking_params(cfg)
    masks = rendered_walk(args.frames)[0]
    serial_runs = track_runs(masks, tp, "walk")  # (numba compiled and cached before timing)
    times = {"serial": [], "pool": []}
    with executor(Compute("processes", None, args.jobs), n_tasks=args.runs) as pool:
        track_runs(masks[:3], tp, "warm", pool)  # the workers' imports and numba caches, before timing
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            serial = track_runs(masks, tp, "walk")
            times["serial"].append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            pooled = track_runs(masks, tp, "walk", pool)
            times["pool"].append(time.perf_counter() - t0)
    for a, b, c in zip(serial_runs, serial, pooled, strict=True):
        for k in a:
            if not (np.array_equal(a[k], b[k]) and np.array_equal(a[k], c[k])):
                raise SystemExit(f"tracks differ in column {k!r}")
    s, p = min(times["serial"]), min(times["pool"])
    print(f"{args.runs} runs of {args.frames} frames: serial {s:.2f} s, pool of {args.jobs} {p:.2f} s, "
          f"serial / pool {s / p:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
