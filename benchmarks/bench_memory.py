"""Peak memory of the recogniser's reading of a video: a 1920x1080 clip against a 180x144 one, same frames.

Usage: ``python benchmarks/bench_memory.py [--frames 150] [--rows 144]``

The reading path is the recogniser's (``stages/recognise.py``): :class:`fqhma.data.video.Decoder` (decoding
in a child process) then :func:`fqhma.recognition.footage.resize_frames` to the templates' ``--rows``. Three
cases, each in a fresh interpreter: the 180x144 clip read as it is (the baseline: the working size); the
1080p clip read at full size and shrunk afterwards (the path without ``height``); the 1080p clip shrunk
while it is decoded (``Decoder.read(..., height=rows)``). Both clips are MJPG renderings of one scene (a
box crossing a gradient). Prints each case's peak resident memory (ru_maxrss) of the reading process and
of its decoder child, their sum, and the ratio of each sum to the baseline's, all measured in this run.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

CASE = r"""
import json, resource, sys
from fqhma.data.video import Decoder
from fqhma.recognition.footage import resize_frames
path, rows, shrink = sys.argv[1], int(sys.argv[2]), sys.argv[3] == "1"
with Decoder(isolate=True) as dec:
    frames = dec.read(path, height=rows) if shrink else dec.read(path)
    frames = resize_frames(frames, min(rows, frames.shape[1]))
self_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
child_kb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss  # the decoder, reaped on close
print(json.dumps({"shape": list(frames.shape), "self_mb": self_kb / 1024, "child_mb": child_kb / 1024}))
"""


def write_clip(path: Path, frames: int, width: int, height: int) -> None:
    """A box crossing a horizontal gradient, written frame by frame (MJPG): never whole in memory."""
    import cv2

    w = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 25.0, (width, height))
    if not w.isOpened():
        raise SystemExit(f"{path}: cannot open an MJPG writer")
    base = np.repeat(np.linspace(30, 200, width, dtype=np.uint8)[None, :, None], height, 0).repeat(3, 2)
    bw, bh = width // 8, height // 2
    for t in range(frames):
        f = base.copy()
        x = int((width - bw) * t / max(frames - 1, 1))
        f[height // 4:height // 4 + bh, x:x + bw] = (40, 90, 220)
        w.write(f)
    w.release()


def measure(path: Path, rows: int, shrink: bool) -> dict:
    p = subprocess.run([sys.executable, "-c", CASE, str(path), str(rows), "1" if shrink else "0"],
                       capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(ROOT)})
    if p.returncode != 0:
        raise SystemExit(p.stderr)
    return json.loads(p.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=150)
    ap.add_argument("--rows", type=int, default=144)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as d:
        small, big = Path(d) / "small.avi", Path(d) / "big.avi"
        write_clip(small, args.frames, 180, 144)
        write_clip(big, args.frames, 1920, 1080)
        cases = [("180x144, read as it is", small, False), ("1920x1080, read whole, then shrunk", big, False),
                 ("1920x1080, shrunk while decoding", big, True)]
        res = [(name, measure(path, args.rows, shrink)) for name, path, shrink in cases]
    base = res[0][1]["self_mb"] + res[0][1]["child_mb"]
    print(f"{args.frames} frames to {args.rows} rows; peak RSS (MB) of the reader, of its decoder child, their sum, "
          "and the sum over the baseline's:")
    for name, r in res:
        tot = r["self_mb"] + r["child_mb"]
        print(f"  {name:38s} reader {r['self_mb']:7.0f}  decoder {r['child_mb']:7.0f}  sum {tot:7.0f}  "
              f"x{tot / base:5.2f}  -> frames {tuple(r['shape'])}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
