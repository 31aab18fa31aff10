"""Estimated wall time of tracking the paper's full KTH S1 (walking, jogging, running: 25 persons x 4
scenarios x 4 repetitions = 1,200 sequences), ``--runs`` tracker runs each, on 1, 8 and 64 workers.

Usage: ``python benchmarks/plan_kth.py PATH/TO/00sequences.txt --ms-per-frame 9.5 [--runs 3]
[--startup 10] [--workers 1 8 64]``

The sequences' frame counts are the ranges of ``00sequences.txt`` (KTH's own list of the repetitions in
each clip). A task is one run of one sequence (as the track stage submits them) and costs
``frames x --ms-per-frame`` (the tracker's CPU cost per frame with the initial pose search amortised,
measured by benchmarks/bench_executor.py on one core). The tasks are list-scheduled in the stage's order
(sequences sorted by id, runs together) on ``W`` identical workers, each task to the first worker free:
the wall time is the last worker's finish plus ``--startup`` seconds (cluster start and imports,
measured by the same benchmark). What the model leaves out is said in docs/scaling.md.
"""
from __future__ import annotations

import argparse
import heapq
import re
import sys
from pathlib import Path

S1 = ("walking", "jogging", "running")
LINE = re.compile(r"^(person\d+)_([a-z]+)_(d\d)\s+frames\s+(.*)$")


def sequences(path: Path) -> dict[str, int]:
    """sequence id (clip_repetition) -> frames, for the S1 actions listed in ``path``."""
    out, bad = {}, []
    for raw in path.read_text().splitlines():
        m = LINE.match(raw.strip())
        if not m or m.group(2) not in S1:
            continue
        ranges = [r.strip() for r in m.group(4).split(",") if r.strip()]
        if not ranges:
            bad.append(raw.strip())
        for k, r in enumerate(ranges, 1):
            lo, hi = (int(x) for x in r.split("-"))
            out[f"{m.group(1)}_{m.group(2)}_{m.group(3)}_{k}"] = hi - lo + 1
    if bad:
        print(f"{path}: {len(bad)} S1 lines without ranges: {bad}", file=sys.stderr)
    return out


def wall_time(task_s: list[float], workers: int) -> float:
    """Finish of the last of ``task_s`` list-scheduled in order on ``workers`` workers."""
    free = [0.0] * workers
    for t in task_s:
        heapq.heappush(free, heapq.heappop(free) + t)
    return max(free)


def _hms(s: float) -> str:
    h, m = divmod(round(s / 60), 60)
    return f"{h} h {m:02d} min" if h else f"{m} min" if m else f"{s:.0f} s"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sequences_file", type=Path, help="KTH's 00sequences.txt")
    ap.add_argument("--ms-per-frame", type=float, required=True, help="tracker CPU ms per frame (measured)")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--startup", type=float, default=10.0, help="s: cluster start-up and imports")
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 8, 64])
    a = ap.parse_args(argv)
    seqs = sequences(a.sequences_file)
    frames = [seqs[k] for k in sorted(seqs)]
    tasks = [f * a.ms_per_frame / 1000 for f in frames for _ in range(a.runs)]
    total = sum(tasks)
    print(f"KTH S1 in {a.sequences_file}: {len(frames)} sequences, {sum(frames)} frames "
          f"(min {min(frames)}, median {sorted(frames)[len(frames) // 2]}, max {max(frames)}), "
          f"{a.runs} runs = {len(tasks)} tasks; {a.ms_per_frame:g} ms/frame: {total / 3600:.2f} CPU hours")
    print("| workers | estimated wall time | speed-up over 1 | efficiency |")
    print("|---|---|---|---|")
    one = wall_time(tasks, 1) + a.startup
    for w in a.workers:
        t = wall_time(tasks, w) + a.startup
        print(f"| {w} | {_hms(t)} | {one / t:.1f} | {one / t / w:.0%} |")


if __name__ == "__main__":
    main()
