"""Speed of the synthetic dataset's parts, per frame, against a baseline measured in the same run:
writing already-rendered frames as FFV1 AVI (the I/O floor of the synthesize stage).

Usage: ``python benchmarks/bench_synthesize.py [n_sequences]`` (default 16, mixed activities, env A).
"""
from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from fqhma.data import render as rd
from fqhma.data import synthetic as sy


def main(n: int = 16) -> None:
    seed = 2009
    env = sy.make_environment("A")
    bg = sy.background(env, seed)
    jobs = [(i % 9, sy.ACTIVITIES[i % len(sy.ACTIVITIES)]) for i in range(n)]
    t = {"simulate": 0.0, "render": 0.0, "write": 0.0, "decode": 0.0}
    frames_total = 0
    with tempfile.TemporaryDirectory() as d:
        for k, (i, a) in enumerate(jobs):
            s = sy.make_subject(seed, i)
            t0 = time.perf_counter()
            m = sy.simulate(s, a, env, 1, 50, seed)
            t1 = time.perf_counter()
            frames, _ = sy.render(m, s, env, bg, seed)
            t2 = time.perf_counter()
            p = Path(d) / f"{k}.avi"
            rd.write_avi(p, frames, env.fps)
            t3 = time.perf_counter()
            rd.read_avi(p)
            t4 = time.perf_counter()
            for key, dt in zip(t, (t1 - t0, t2 - t1, t3 - t2, t4 - t3)):
                t[key] += dt
            frames_total += m.n_frames
    base = t["write"] / frames_total
    print(f"{n} sequences, {frames_total} frames; baseline FFV1 write {1e3 * base:.2f} ms/frame")
    for key, v in t.items():
        print(f"  {key:9s} {1e3 * v / frames_total:7.3f} ms/frame  = {v / frames_total / base:6.2f} x baseline")
    total = sum(t.values()) / frames_total
    print(f"  total     {1e3 * total:7.3f} ms/frame  = {total / base:6.2f} x baseline")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 16)
