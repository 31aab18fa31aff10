"""Real videos joined end to end, for ``fqhma segment``: write them, then score its segments against the joins.

    python benchmarks/segment_joined.py write WEIZMANN_DIR OUT_DIR     # OUT_DIR/joined.avi, joined_masks.npz, truth.json
    fqhma segment OUT_DIR/joined.avi --exclude-subject ... --out seg.json
    python benchmarks/segment_joined.py score OUT_DIR/truth.json seg.json [--window 1.6]

``write``: every video of ``WEIZMANN_DIR/videos`` in name order (uncompressed DIB AVI, as Weizmann's),
and their official masks (``classification_masks.mat``) joined the same way. ``score``: each true
boundary and the nearest boundary found (frames off; found when within half a window), and each true
clip's label: the activity of the segments covering most of its frames (Weizmann's names: ``walk1``
is ``walk``).
"""
from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

import numpy as np


def activity(name: str) -> str:
    return re.sub(r"\d+$", "", name.split("_", 1)[1])


def write(src: Path, out: Path) -> None:
    from fqhma.data.datasets import load_weizmann_masks
    from fqhma.data.video import read_video, write_dib_avi
    from fqhma.io import save_masks, write_json

    names = [p.stem for p in sorted((src / "videos").glob("*.avi"))]
    frames = [read_video(src / "videos" / f"{n}.avi") for n in names]
    out.mkdir(parents=True, exist_ok=True)
    write_dib_avi(out / "joined.avi", np.concatenate(frames), 25.0)
    masks = load_weizmann_masks(src / "classification_masks.mat", names)
    save_masks(out / "joined_masks.npz", np.concatenate([masks[n] for n in names]))
    ends = np.cumsum([len(f) for f in frames])
    write_json(out / "truth.json", {"clips": [{"name": n, "activity": activity(n), "start": int(e - len(f)),
                                               "end": int(e)} for n, f, e in zip(names, frames, ends)]})
    print(f"{len(names)} clips, {int(ends[-1])} frames: {', '.join(names)}")


def score(truth: Path, seg: Path, window_s: float) -> None:
    clips = json.loads(Path(truth).read_text())["clips"]
    out = json.loads(Path(seg).read_text())
    fps, segs = out["fps"], out["segments"]
    half = 0.5 * window_s * fps
    found = np.array([s["end"] for s in segs[:-1]])
    print(f"{seg}: cuts {out.get('cuts')}")
    for c in clips[:-1]:
        off = int(np.abs(found - c["end"]).min()) if found.size else None
        print(f"  boundary {c['end']}: nearest {c['end'] + (0 if off is None else int(found[np.abs(found - c['end']).argmin()] - c['end']))}"
              f" ({off} frames off, {'found' if off is not None and off <= half else 'missed'})")
    right = 0
    for c in clips:
        cover = {}
        for s in segs:
            n = min(s["end"], c["end"]) - max(s["start"], c["start"])
            if n > 0:
                cover[s["activity"]] = cover.get(s["activity"], 0) + n
        got = max(cover, key=cover.get)
        right += got == c["activity"]
        print(f"  {c['name']} ({c['start']}-{c['end']}): {got} {'right' if got == c['activity'] else 'wrong'}")
    print(f"  {right} of {len(clips)} named right")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    w = sub.add_parser("write")
    w.add_argument("src", type=Path)
    w.add_argument("out", type=Path)
    s = sub.add_parser("score")
    s.add_argument("truth", type=Path)
    s.add_argument("seg", type=Path, nargs="+")
    s.add_argument("--window", type=float, default=1.6, help="seconds (the segment command's --window)")
    a = ap.parse_args(argv)
    if a.cmd == "write":
        write(a.src, a.out)
    else:
        for p in a.seg:
            score(a.truth, p, a.window)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
