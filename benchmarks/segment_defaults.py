"""The segmenter's window, step and switching cost (fqhma/recognition/segment.py) on the synthetic data's
tracks: a development aid, its figures in docs/footage.md ("Choosing the window").

A synthetic run of the pipeline (``dvc repro`` with the defaults) gives tracked sequences of 42-58 frames
(``synthetic.frames`` 50 +- 8), as short as the shortest Weizmann clips. Each query joins one test
subject's tracked sequences of environment A (or B: ``--environment B``) end to end, every activity once in a random order (the
joins are not scene cuts: one person before one camera, as in a long video of one person); the
templates are the other subjects' (``--test-subjects`` left out). For each window, step and switching
cost: the boundaries found within half a window and the clips named right (the activity covering most
of a clip's frames), over every query.

    python benchmarks/segment_defaults.py RUN_DIR [--test-subjects s07 s08 s09] [--orders 3]
"""
from __future__ import annotations

import argparse
import itertools
from pathlib import Path

import numpy as np


def queries(tracks, subjects, activities, orders: int, environment: str = "A", seed: int = 0):
    """``(subject, order, [per-run joined track table], true boundaries)`` for each test subject and order."""
    import pandas as pd

    rng = np.random.default_rng(seed)
    out = []
    for s in subjects:
        mine = tracks[(tracks["subject"] == s) & (tracks["environment"] == environment)
                      & (tracks["repetition"] == 1)]
        for _ in range(orders):
            order = [str(a) for a in rng.permutation(activities)]
            per_run, ends = [], None
            for run in sorted(mine["run"].unique()):
                parts = [mine[(mine["activity"] == a) & (mine["run"] == run)].sort_values("frame") for a in order]
                t = pd.concat(parts, ignore_index=True)
                t["frame"] = np.arange(len(t))
                t["sequence_id"] = "joined"
                per_run.append(t)
                ends = np.cumsum([len(p) for p in parts])
            out.append((s, order, per_run, ends))
    return out


def score(segs, order, ends, half: float):
    found = np.array([g.end for g in segs[:-1]])
    hits = sum(bool(found.size) and np.abs(found - e).min() <= half for e in ends[:-1])
    starts = np.r_[0, ends[:-1]]
    right = 0
    for a, b, act in zip(starts, ends, order):
        cover = {}
        for g in segs:
            n = min(g.end, b) - max(g.start, a)
            if n > 0:
                cover[g.activity] = cover.get(g.activity, 0) + n
        right += max(cover, key=cover.get) == act
    return hits, right


def main(argv=None) -> int:
    import pandas as pd
    from omegaconf import OmegaConf

    from fqhma.recognition import segment as sg
    from fqhma.recognition.footage import Analysis, Settings
    from fqhma.recognition.templates import load_templates

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path, help="a folder where `dvc repro` ran on the synthetic data")
    ap.add_argument("--test-subjects", nargs="+", default=["s07", "s08", "s09"])
    ap.add_argument("--environment", default="A", help="the queries' environment (the templates are A's)")
    ap.add_argument("--orders", type=int, default=3, help="random activity orders per test subject")
    ap.add_argument("--windows", type=float, nargs="+", default=[1.2, 1.6, 2.0])
    ap.add_argument("--steps", type=float, nargs="+", default=[0.2])
    ap.add_argument("--costs", type=float, nargs="+", default=[0.5, 1.0, 1.5, 2.0, 3.0])
    a = ap.parse_args(argv)

    cfg = OmegaConf.load(a.run / "params.yaml")
    settings = Settings.from_config(cfg)
    acts = [str(x) for x in cfg.dataset.sets.s1.activities] + [
        str(x) for x in cfg.dataset.sets.s2.activities if x not in cfg.dataset.sets.s1.activities]
    index = pd.read_parquet(a.run / "data" / "silhouettes" / "index.parquet", columns=["sequence_id", "repetition"])
    tracks = pd.read_parquet(a.run / "data" / "tracks.parquet").merge(index, on="sequence_id")
    sets = {"a": {"activities": acts, "train_environments": ["A"], "test_environments": ["A"]}}
    templates = load_templates(a.run / "data", sets, "a", a.test_subjects)
    if a.environment != "A":
        acts = [x for x in acts if x in set(tracks.loc[tracks["environment"] == a.environment, "activity"])]
    qs = queries(tracks, a.test_subjects, acts, a.orders, a.environment)
    n_bounds, n_clips = sum(len(e) - 1 for *_, e in qs), sum(len(e) for *_, e in qs)
    print(f"{len(qs)} queries of {len(acts)} activities ({n_clips} clips, {n_bounds} boundaries); templates of "
          f"{templates.ids['subject'].nunique()} subjects; clip lengths "
          f"{min(np.diff(np.r_[0, e]).min() for *_, e in qs)}-{max(np.diff(np.r_[0, e]).max() for *_, e in qs)} frames")
    print("| window (s) | step (s) | switching cost | boundaries found | clips named right |")
    print("|---|---|---|---|---|")
    for w, st in itertools.product(a.windows, a.steps):
        if st > w:
            continue
        cached = []
        for _, _, per_run, ends in qs:
            bounds = sg.window_bounds(int(ends[-1]), 25.0, w, st)
            an = Analysis("joined", None, 25.0, [None] * len(per_run), per_run)
            cached.append((bounds, sg.window_costs(an, bounds, templates, settings)))
        for c in a.costs:
            hits = right = 0
            for (_, order, _, ends), (bounds, costs) in zip(qs, cached):
                segs = sg.segment_costs(costs, bounds, templates.classes, int(ends[-1]), c)
                h, r = score(segs, order, ends, 0.5 * w * 25.0)
                hits, right = hits + h, right + r
            print(f"| {w:g} | {st:g} | {c:g} | {hits} of {n_bounds} | {right} of {n_clips} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
