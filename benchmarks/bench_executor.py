"""Throughput of the track stage on a local dask cluster of 1 and 2 workers against the process pool, in
one run, as ratios; the peak memory (RSS) of the client and of a worker; the tracker's CPU cost per frame.

Usage: ``python benchmarks/bench_executor.py [--subjects 1] [--runs 1] [--repeat 1] [--out DIR]``

The input is the default synthetic dataset (conf/synthetic/default.yaml: 180 x 144, ~50 frames a clip)
restricted to its first ``--subjects`` subjects (each sequence renders the same whatever else is rendered:
these are the default dataset's sequences), rendered and extracted once (extract on the process pool,
its memory sampled too). Then ``python -m stages.track`` runs as a command, as DVC runs it, with the
default tracker (400 particles) and ``tracking.runs=--runs``, under each executor: processes with
n_jobs 2 (the default, the baseline), dask with a local cluster of 1 and of 2 workers; ``--repeat``
rounds, the executors interleaved in each. Throughput is frames tracked per wall-clock second including
the command's start (imports, pool or cluster start-up), best of the rounds; every output is checked
byte-identical to the baseline's. Memory: the RSS of the stage's process (the client) and of each of
its descendants (workers; a dask nanny's worker process) sampled every 0.1 s; the peaks are reported.
The CPU cost per frame (for docs/scaling.md's plan, benchmarks/plan_kth.py) is the CPU time of an
in-process run (compute.n_jobs 1) over its frames: the initial pose search is included, amortised over
the clips' lengths.
"""
from __future__ import annotations

import argparse
import hashlib
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import psutil

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from stages.compose import composed, render  # noqa: E402

EXECUTORS = {"processes, 2 jobs (baseline)": ["compute.executor=processes", "compute.n_jobs=2"],
             "dask, 1 worker": ["compute.executor=dask", "compute.n_jobs=1"],
             "dask, 2 workers": ["compute.executor=dask", "compute.n_jobs=2"]}


class Sampler(threading.Thread):
    """Peak RSS of a process and, separately, of its largest descendant, sampled every ``dt`` s."""

    def __init__(self, pid: int, dt: float = 0.1):
        super().__init__(daemon=True)
        self.proc, self.dt, self.stop = psutil.Process(pid), dt, threading.Event()
        self.client = self.worker = 0

    def run(self):
        while not self.stop.is_set():
            try:
                self.client = max(self.client, self.proc.memory_info().rss)
                for k in self.proc.children(recursive=True):
                    try:
                        self.worker = max(self.worker, k.memory_info().rss)
                    except psutil.Error:
                        pass
            except psutil.Error:
                return
            time.sleep(self.dt)


def _stage(cwd: Path, stage: str, overrides: list[str]) -> tuple[float, int, int]:
    """Run ``python -m stages.<stage>`` in ``cwd`` with params composed of ``overrides``:
    (wall seconds, peak client RSS, peak worker RSS)."""
    (cwd / "params.yaml").write_text(render(composed(overrides)))
    env = {**os.environ, "PYTHONPATH": str(ROOT), "FQHMA_PARAMS": "params.yaml", "TQDM_DISABLE": "1"}
    t0 = time.perf_counter()
    p = subprocess.Popen([sys.executable, "-m", f"stages.{stage}"], cwd=cwd, env=env,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    s = Sampler(p.pid)
    s.start()
    out, err = p.communicate()
    wall = time.perf_counter() - t0
    s.stop.set()
    s.join()
    if p.returncode != 0:
        raise SystemExit(f"stages.{stage} {' '.join(overrides)} failed:\n{err}")
    return wall, s.client, s.worker


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _capped(subjects: int) -> list[str]:
    """Overrides that hold the environments with subjects of their own (the KTH-like ones) to ``subjects``."""
    from stages._common import composed

    envs = composed([])["synthetic"]["environments"]
    return [f"synthetic.environments.{e}.subjects={min(subjects, v['subjects'])}"
            for e, v in envs.items() if v.get("subjects") is not None]


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--subjects", type=int, default=1, help="subjects of the default synthetic dataset")
    ap.add_argument("--runs", type=int, default=1, help="tracker runs per sequence")
    ap.add_argument("--repeat", type=int, default=1, help="rounds (best of)")
    ap.add_argument("--out", type=Path, default=None, help="working folder (default: a temporary one)")
    a = ap.parse_args(argv)
    work = a.out or Path(tempfile.mkdtemp(prefix="bench_executor."))
    work.mkdir(parents=True, exist_ok=True)
    base = [f"synthetic.subjects={a.subjects}", f"tracking.runs={a.runs}"] + _capped(a.subjects)

    import pandas as pd

    print(f"working folder {work}")
    _stage(work, "synthesize", base)
    ex_wall, ex_client, ex_worker = _stage(work, "extract", [*base, "compute.n_jobs=2"])
    index = pd.read_parquet(work / "data/silhouettes/index.parquet")
    frames = int(index["n_frames"].sum()) * a.runs
    print(f"{len(index)} sequences x {a.runs} runs = {frames} frames; extract (processes, 2 jobs) {ex_wall:.1f} s, "
          f"peak RSS client {ex_client / 2**20:.0f} MiB, worker {ex_worker / 2**20:.0f} MiB")

    # the per-frame CPU cost, in this process
    from omegaconf import OmegaConf

    from stages import track

    old = os.getcwd()
    os.chdir(work)
    try:
        c0 = time.process_time()
        track.run(OmegaConf.create(composed([*base, "compute.n_jobs=1"])))
        cpu = time.process_time() - c0
    finally:
        os.chdir(old)
    ref = _sha(work / "data/tracks.parquet")
    print(f"tracker CPU cost, default tracker, one process: {1000 * cpu / frames:.2f} ms/frame "
          f"({frames / cpu:.0f} frames per CPU second)")

    best = {k: None for k in EXECUTORS}
    for _ in range(a.repeat):
        for name, ov in EXECUTORS.items():
            wall, client, worker = _stage(work, "track", [*base, *ov])
            if _sha(work / "data/tracks.parquet") != ref:
                raise SystemExit(f"{name}: data/tracks.parquet differs from the in-process run's")
            if best[name] is None or wall < best[name][0]:
                best[name] = (wall, client, worker)
    b = best["processes, 2 jobs (baseline)"][0]
    print(f"\nmachine: {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f} at the end; "
          f"all outputs byte-identical")
    print("| executor | wall s | frames/s | throughput / baseline | peak RSS client MiB | peak RSS worker MiB |")
    print("|---|---|---|---|---|---|")
    for name, (wall, client, worker) in best.items():
        print(f"| {name} | {wall:.1f} | {frames / wall:.1f} | {b / wall:.2f} | {client / 2**20:.0f} | "
              f"{worker / 2**20:.0f} |")
    d1, d2 = best["dask, 1 worker"][0], best["dask, 2 workers"][0]
    print(f"\ndask 2 workers / 1 worker: {d1 / d2:.2f}x throughput")


if __name__ == "__main__":
    main()
