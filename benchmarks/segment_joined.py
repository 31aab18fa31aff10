"""Real videos joined end to end, for ``fqhma segment``: write them, then score its segments against the joins.

    python benchmarks/segment_joined.py write WEIZMANN_DIR OUT_DIR     # OUT_DIR/joined.avi, joined_masks.npz, truth.json
    fqhma segment OUT_DIR/joined.avi --exclude-subject ... --out seg.json
    python benchmarks/segment_joined.py score OUT_DIR/truth.json seg.json [--window 0.8]
    python benchmarks/segment_joined.py pairs WEIZMANN_DIR OUT_DIR [--json out.json] [-- SEGMENT_OPTIONS]

``write``: every video of ``WEIZMANN_DIR/videos`` in name order (uncompressed DIB AVI, as Weizmann's),
and their official masks (``classification_masks.mat``) joined the same way (``--clips`` chooses the
videos and their order). ``score``: each true boundary and the nearest boundary found (frames off;
found when within half a window), and each true clip's label: the activity of the segments covering
most of its frames (Weizmann's names: ``walk1`` is ``walk``).

``pairs``: every ordered pair of two different videos joined (30 of the six), each segmented by ``fqhma
segment`` (run in the current folder, so with its ``params.yaml`` and templates) with the templates of
both clips' subjects left out, and scored. Joining all six videos leaves one subject's templates (the
five others are in the video); a pair leaves four or five, as a person's own long video would.
"""
from __future__ import annotations

import argparse
import itertools
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np


def activity(name: str) -> str:
    return re.sub(r"\d+$", "", name.split("_", 1)[1])


def subject(name: str) -> str:
    return name.split("_", 1)[0]


def video_names(src: Path) -> list[str]:
    return [p.stem for p in sorted((src / "videos").glob("*.avi"))]


def write(src: Path, out: Path, names: list[str] | None = None) -> None:
    """``out``/joined.avi, joined_masks.npz and truth.json of the videos ``names`` (default: all) joined."""
    from fqhma.data.datasets import load_weizmann_masks
    from fqhma.data.video import read_video, write_dib_avi
    from fqhma.io import save_masks, write_json

    names = names or video_names(src)
    frames = [read_video(src / "videos" / f"{n}.avi") for n in names]
    out.mkdir(parents=True, exist_ok=True)
    write_dib_avi(out / "joined.avi", np.concatenate(frames), 25.0)
    masks = load_weizmann_masks(src / "classification_masks.mat", names)
    save_masks(out / "joined_masks.npz", np.concatenate([masks[n] for n in names]))
    ends = np.cumsum([len(f) for f in frames])
    write_json(out / "truth.json", {"clips": [{"name": n, "activity": activity(n), "start": int(e - len(f)),
                                               "end": int(e)} for n, f, e in zip(names, frames, ends)]})
    print(f"{len(names)} clips, {int(ends[-1])} frames: {', '.join(names)}")


def score(truth: Path, seg: Path, window_s: float) -> dict:
    """Each true boundary's nearest found boundary and each true clip's label (the activity covering
    most of its frames) of the segments ``seg`` (``fqhma segment --out``) against ``truth``."""
    clips = json.loads(Path(truth).read_text())["clips"]
    out = json.loads(Path(seg).read_text())
    fps, segs = out["fps"], out["segments"]
    half = 0.5 * window_s * fps
    found = np.array([s["end"] for s in segs[:-1]])
    bounds = []
    for c in clips[:-1]:
        near = int(found[np.abs(found - c["end"]).argmin()]) if found.size else None
        off = None if near is None else abs(near - c["end"])
        bounds.append({"frame": c["end"], "nearest": near, "off": off, "found": off is not None and off <= half})
    named = []
    for c in clips:
        cover = {}
        for sg in segs:
            n = min(sg["end"], c["end"]) - max(sg["start"], c["start"])
            if n > 0:
                cover[sg["activity"]] = cover.get(sg["activity"], 0) + n
        got = max(cover, key=cover.get) if cover else None
        named.append({"clip": c["name"], "start": c["start"], "end": c["end"], "truth": c["activity"],
                      "answer": got, "right": got == c["activity"]})
    return {"segments": str(seg), "cuts": out.get("cuts"), "half_window": half, "boundaries": bounds,
            "clips": named}


def print_score(r: dict) -> None:
    print(f"{r['segments']}: cuts {r['cuts']}")
    for b in r["boundaries"]:
        print(f"  boundary {b['frame']}: nearest {b['nearest']} ({b['off']} frames off, "
              f"{'found' if b['found'] else 'missed'})")
    for c in r["clips"]:
        print(f"  {c['clip']} ({c['start']}-{c['end']}): {c['answer']} {'right' if c['right'] else 'wrong'}")
    print(f"  {sum(c['right'] for c in r['clips'])} of {len(r['clips'])} named right")


def pairs(src: Path, out: Path, window_s: float, options: list[str]) -> list[dict]:
    """Every ordered pair of two videos joined, segmented with both subjects' templates left out, scored."""
    results = []
    for a, b in itertools.permutations(video_names(src), 2):
        d = out / f"{a}+{b}"
        write(src, d, [a, b])
        excl = [x for s in sorted({subject(a), subject(b)}) for x in ("--exclude-subject", s)]
        cmd = [sys.executable, "-c", "from fqhma.cli import main; raise SystemExit(main())", "segment",
               str(d / "joined.avi"), *excl, "--out", str(d / "seg.json"), *options]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        r = score(d / "truth.json", d / "seg.json", window_s)
        print_score(r)
        results.append(r)
    bounds = [b for r in results for b in r["boundaries"]]
    clips = [c for r in results for c in r["clips"]]
    offs = [b["off"] for b in bounds if b["found"]]
    print(f"{len(results)} joined pairs: boundaries found {sum(b['found'] for b in bounds)} of {len(bounds)} "
          f"(frames off: median {np.median(offs) if offs else float('nan'):.0f}, most {max(offs, default=0)}; "
          f"half a window {results[0]['half_window']:.0f} frames); clips named right {sum(c['right'] for c in clips)} "
          f"of {len(clips)}")
    return results


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    w = sub.add_parser("write")
    w.add_argument("src", type=Path)
    w.add_argument("out", type=Path)
    w.add_argument("--clips", nargs="+", help="the videos (names without .avi), in this order (default: all)")
    s = sub.add_parser("score")
    s.add_argument("truth", type=Path)
    s.add_argument("seg", type=Path, nargs="+")
    pr = sub.add_parser("pairs")
    pr.add_argument("src", type=Path)
    pr.add_argument("out", type=Path)
    pr.add_argument("--json", type=Path, help="write every pair's score here")
    for q in (s, pr):
        q.add_argument("--window", type=float, default=0.8, help="seconds (the segment command's --window)")
    argv = list(sys.argv[1:] if argv is None else argv)
    seg_opts = argv[argv.index("--") + 1:] if "--" in argv else []  # (after --: options of fqhma segment)
    a = ap.parse_args(argv[:argv.index("--")] if "--" in argv else argv)
    if a.cmd == "write":
        write(a.src, a.out, a.clips)
    elif a.cmd == "score":
        for p in a.seg:
            print_score(score(a.truth, p, a.window))
    else:
        opts = list(seg_opts)
        if "--window" not in opts:
            opts += ["--window", str(a.window)]
        results = pairs(a.src, a.out, a.window, opts)
        if a.json:
            a.json.write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
