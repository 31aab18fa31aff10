"""Wall time of the whole evaluation of one protocol set (all methods, `eval.permutations` splits,
Tables III-VII, leave-one-subject-out ROC), on the default synthetic data when `data/` has it, else on
hand-made inputs of the same size (tests/evaldata.py: 9 subjects x 8 activities x 2 repetitions,
~50 frames, 144 x 180 silhouettes). Prints each method's time and its ratio to the QNT's, and the
n_jobs=2 / n_jobs=1 ratio.

Usage: python -m benchmarks.bench_evaluate [set] [--handmade] [--quick]   (from the repository root;
outputs go to a scratch directory; --quick: n_jobs=2 only)
"""
from __future__ import annotations

import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

from omegaconf import OmegaConf

ROOT = Path(__file__).resolve().parents[1]


def main(argv):
    set_name = next((a for a in argv if not a.startswith("--")), "s2")
    cfg = OmegaConf.load(ROOT / "params.yaml")
    here = Path.cwd()
    tmp = None
    if "--handmade" in argv or not (ROOT / "data" / "qnt.parquet").exists():
        sys.path.insert(0, str(ROOT))
        from tests.evaldata import make_inputs

        tmp = Path(tempfile.mkdtemp(prefix="bench_eval_"))
        acts = list(cfg.dataset.sets[set_name].activities)
        envs = sorted(set(cfg.dataset.sets[set_name].train_environments) | set(cfg.dataset.sets[set_name].test_environments))
        t0 = time.perf_counter()
        make_inputs(tmp, subjects=9, activities=acts, environments=envs, repetitions=2, frames=50,
                    m=24, size=(144, 180))
        print(f"hand-made inputs: {time.perf_counter() - t0:.1f} s in {tmp}")
        os.chdir(tmp)
    else:  # the pipeline's data, but outputs in a scratch directory (never over metrics/ or plots/)
        tmp = Path(tempfile.mkdtemp(prefix="bench_eval_"))
        (tmp / "data").symlink_to(ROOT / "data")
        os.chdir(tmp)
    from stages.evaluate import run

    out = {}
    try:
        for jobs in (2, 1):
            cfg.eval.n_jobs = jobs
            t0 = time.perf_counter()
            m = run(cfg, set_name)
            out[jobs] = (time.perf_counter() - t0, m)
            if "--quick" in argv:
                break
    finally:
        os.chdir(here)
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    for jobs, (wall, m) in out.items():
        print(f"n_jobs={jobs}: whole evaluation of {set_name} ({m['n_sequences']} sequences, "
              f"{m['n_permutations']} permutations, methods {list(cfg.eval.methods)}): {wall:.1f} s")
        for meth in cfg.eval.methods:
            p = "" if meth == "qnt" else f"{meth}."
            t = m[f"{p}time_method_s"]
            print(f"  {meth:5s} {t:7.2f} s  ccr_mean {m[f'{p}ccr_mean']:.3f}  "
                  f"time/recognition {m[f'{p}time_per_recognition_s'] * 1e3:.3f} ms  "
                  f"({100 * t / wall:.0f} % of the whole)")
    if len(out) == 2:
        print(f"ratio n_jobs=2 / n_jobs=1: {out[2][0] / out[1][0]:.2f}")


if __name__ == "__main__":
    main(sys.argv[1:])
