"""Cost of the KTH-like environments of the default run (issue 26), against as many static-scene clips.

Runs synthesize, extract and track (and accuracy) in scratch folders on (a) the default's four
KTH-like environments (2 subjects x walk, run: 16 clips) and (b) 16 clips of A and B (2 subjects;
A: walk, run x 2 repetitions; B: walk, run, wave1, wave2), interleaved ``--rounds`` times, and prints
each stage's wall time and the ratio (a) / (b). Usage: ``python benchmarks/bench_wild.py [--rounds 1]
[override ...]`` (Hydra overrides of conf/, e.g. ``tracking.particles=200``).
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
WILD = ("outdoor", "scale", "clothes", "indoor")
STAGES = ("synthesize", "extract", "track", "accuracy")


def _overrides(kind: str) -> list[str]:
    if kind == "wild":
        return ["~synthetic.environments.A", "~synthetic.environments.B"]
    out = [f"~synthetic.environments.{e}" for e in WILD]
    return out + ["synthetic.subjects=2", "synthetic.environments.A.activities=[walk,run]",
                  "synthetic.environments.B.activities=[walk,run,wave1,wave2]"]


def run_once(kind: str, extra) -> dict:
    from stages.compose import composed, render

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        cfg = composed(_overrides(kind) + ["synthetic.n_jobs=1", "compute.n_jobs=1", *extra])
        (tmp / "params.yaml").write_text(render(cfg))
        env = {**os.environ, "PYTHONPATH": str(ROOT), "TQDM_DISABLE": "1"}
        times = {}
        for s in STAGES:
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", f"stages.{s}"], cwd=tmp, env=env, check=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            times[s] = time.perf_counter() - t0
        return times


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=1)
    ap.add_argument("overrides", nargs="*")
    a = ap.parse_args(argv)
    tot = {k: dict.fromkeys(STAGES, 0.0) for k in ("wild", "static")}
    for _ in range(a.rounds):
        for kind in ("static", "wild"):
            for s, t in run_once(kind, a.overrides).items():
                tot[kind][s] += t / a.rounds
    print(f"{'stage':<12}{'static s':>10}{'wild s':>10}{'ratio':>8}")
    for s in STAGES:
        print(f"{s:<12}{tot['static'][s]:>10.1f}{tot['wild'][s]:>10.1f}{tot['wild'][s] / tot['static'][s]:>8.2f}")
    ws, ss = sum(tot["wild"].values()), sum(tot["static"].values())
    print(f"{'total':<12}{ss:>10.1f}{ws:>10.1f}{ws / ss:>8.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
