"""The cut detector's defaults (fqhma/data/shots.py) on synthetic clips: a development aid, its figures in
docs/footage.md ("Scene cuts").

Clips of the four background styles, three cameras each (light drift 0-0.2, shake 0-4 px, zoom 1-1.4,
noise 2-5 grey levels), each followed by another take of the same scene (its light 1-8 % brighter or
darker, its framing 1-7 px off in both directions); the clips joined in 4 orders that keep every
scene beside its other take. With the true cuts known, each frame's distance is divided by the
median of the ``history`` distances before it in its shot, as :func:`fqhma.data.shots.detect_cuts`
does; printed per histogram (bins, grid) and history: the least such ratio at a cut, the largest
inside a shot (from ``min_frames`` on), and the distances themselves; then the settings (with ratio
and floor) that miss the fewest cuts plus find the fewest false ones. Then the largest distance a
person's motion alone makes in a noise-free scene (what ``floor`` must stay above), and the
silhouettes' jumps (body heights) inside clips and at the joins (``jump``), and how often the
silhouettes that background subtraction takes of single clips jump that far.

    python benchmarks/shot_defaults.py [--seeds 7 0 1] [--params params.yaml]   (one set of clips per seed, pooled)
"""
from __future__ import annotations

import argparse
import itertools
from dataclasses import replace

import numpy as np

from fqhma.data import body as bd
from fqhma.data import shots, wild
from fqhma.data import synthetic as sy

ACTIVITIES = ("walk", "run", "jack", "wave1", "bend", "jump", "wave2", "jog")
GRIDS = ((4, 1), (8, 1), (16, 1), (8, 2), (8, 3), (8, 4))
HISTORIES = (6, 12, 25)
RATIOS = (2.0, 2.5, 3.0, 3.5, 4.0, 5.0)
FLOORS = (0.05, 0.06, 0.08, 0.1)


def render(env, subject: int, activity: str, n: int, seed: int, take=None):
    """Frames (RGB uint8) and silhouettes of one clip; ``take`` (gain, (dy, dx)): the scene seen again."""
    s = sy.make_subject(seed, subject)
    m = wild.simulate(s, activity, env, 1, n, seed)
    big = wild.background(env, seed)
    if take is not None:
        big = np.roll(big * take[0], take[1], axis=(0, 1)).astype(np.float32)
    frames, masks, _ = wild.render(m, s, env, big, seed, bd.make_figure(seed, subject, s.colours, env.outfit))
    return frames, masks


def clips(seed: int):
    rng = np.random.default_rng(seed)
    out, k = [], 0
    for style in sy.STYLES:
        for variant in range(3):
            env = sy.make_environment(f"E{style}{variant}", style=style, body="figure",
                                      noise=float(rng.uniform(2, 5)), light_drift=float(rng.choice([0, 0.1, 0.2])),
                                      shake=float(rng.choice([0, 2, 4])), zoom=float(rng.choice([1, 1, 1.4])))
            out.append(render(env, k % 9, ACTIVITIES[k % 8], int(rng.integers(30, 70)), seed + variant))
            gain = 1 + rng.choice([-1, 1]) * rng.uniform(0.01, 0.08)
            shift = tuple(int(rng.choice([-1, 1]) * rng.integers(1, 8)) for _ in range(2))
            out.append(render(env, (k + 3) % 9, ACTIVITIES[(k + 3) % 8], int(rng.integers(30, 70)), seed + variant,
                              (gain, shift)))
            k += 2
    return out


def orders(n: int, seed: int, count: int = 4):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        pairs = rng.permutation(n // 2)
        yield [i for p in pairs for i in ((2 * p, 2 * p + 1) if rng.random() < 0.5 else (2 * p + 1, 2 * p))]


def ratios(d, edges, history: int, min_frames: int):
    """Per shot, the ratios of its distances to its running median: (at the cut ending it, inside it)."""
    at, inside, d_at, d_in = [], [], [], []
    for a, b in zip(edges[:-2], edges[1:-1]):
        seg = d[a:b + 1]                      # the shot's distances and the cut's, at b
        r = seg / np.maximum(shots.cut_thresholds(seg, 1.0, 0.0, history), 1e-12)
        at.append(r[-1])
        d_at.append(seg[-1])
        inside += list(r[min_frames:-1])
        d_in += list(seg[min_frames:-1])
    return at, inside, d_at, d_in


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[7, 0, 1])
    ap.add_argument("--params", default="params.yaml", help="the configuration whose extract.* takes the silhouettes")
    args = ap.parse_args(argv)
    cs, joined, takes = [], [], []
    for seed in args.seeds:
        c = clips(seed)
        for o in orders(len(c), seed):
            joined.append((np.concatenate([c[i][0] for i in o]), np.r_[0, np.cumsum([len(c[i][0]) for i in o])]))
            takes.append(np.array([a // 2 == b // 2 for a, b in zip(o, o[1:])]))   # a scene and its other take
        cs += c
    p = shots.ShotParams()
    print(f"{len(cs)} clips, {sum(len(e) - 2 for _, e in joined)} cuts in {len(joined)} orders")
    print("bins grid history | ratio: least at a cut, most inside | distance: least at a cut, most inside")
    errors = {}
    for bins, grid in GRIDS:
        D = [(shots.histogram_distances(f, bins, grid), e) for f, e in joined]
        for history in HISTORIES:
            r = [ratios(d, e, history, p.min_frames) for d, e in D]
            at, ins, d_at, d_in = (np.concatenate([x[i] for x in r]) for i in range(4))
            print(f"{bins:4d} {grid:4d} {history:7d} | {at.min():5.2f} {ins.max():5.2f} (x{at.min() / ins.max():.2f}) "
                  f"| {d_at.min():.3f} {d_in.max():.3f}")
            for ratio, floor in itertools.product(RATIOS, FLOORS):
                q = replace(p, bins=bins, grid=grid, history=history, ratio=ratio, floor=floor)
                miss = false = miss_takes = 0
                for (d, e), tk in zip(D, takes):
                    got, cuts = shots.detect_cuts(d, q), e[1:-1]
                    missed = np.array([got.size == 0 or np.abs(got - c).min() > 1 for c in cuts])
                    miss += missed.sum()
                    miss_takes += (missed & tk).sum()
                    false += sum(np.abs(cuts - g).min() > 1 for g in got)
                errors[(bins, grid, history, ratio, floor)] = (int(miss), int(false), int(miss_takes))
    print("fewest errors (missed cuts + false cuts) over the joined clips: bins grid history ratio floor: "
          "missed (of them between takes of one scene) false")
    for k, (miss, false, mt) in sorted(errors.items(), key=lambda kv: (kv[1][0] + kv[1][1], kv[1][0]))[:12]:
        print(f"  {k}: {miss} ({mt}) {false}")
    print(f"  the defaults {(p.bins, p.grid, p.history, p.ratio, p.floor)}: "
          f"{errors.get((p.bins, p.grid, p.history, p.ratio, p.floor))}")
    clean = []
    for style in sy.STYLES:
        env = sy.make_environment(f"C{style}", style=style, body="figure", noise=0.0)
        for act in ("jack", "wave1", "walk", "bend"):
            clean.append(shots.histogram_distances(render(env, 2, act, 40, 3)[0], p.bins, p.grid)[1:].max())
    print(f"a person's motion alone in noise-free scenes (bins {p.bins}, grid {p.grid}): distance at most "
          f"{max(clean):.3f} (floor {p.floor})")
    inside = np.concatenate([shots.silhouette_distances(m)[1:] for _, m in cs])
    rng = np.random.default_rng(args.seeds[0])
    at = []
    for _ in range(20):
        o = rng.permutation(len(cs))
        d = shots.silhouette_distances(np.concatenate([cs[i][1] for i in o]))
        at += list(d[np.cumsum([len(cs[i][1]) for i in o])[:-1]])
    at = np.array(at)
    print(f"silhouette jumps (body heights): inside clips at most {inside.max():.3f}, median {np.median(inside):.3f}; "
          f"at joins median {np.median(at):.3f}, {np.mean(at > p.jump):.0%} above jump {p.jump}")
    from omegaconf import OmegaConf

    from fqhma.data.silhouettes import extract_silhouettes, subtraction_params

    sub = subtraction_params(OmegaConf.load(args.params))[0]
    false = sum(len(shots.shot_cuts(extract_silhouettes(f[..., ::-1].copy(), sub)[0], p)) for f, _ in cs)  # (BGR)
    print(f"silhouettes by background subtraction ({args.params} extract.*) searched for jumps: "
          f"{false} false cuts in {len(cs)} single clips")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
