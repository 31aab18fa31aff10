"""What KTH's cameras do, measured on its videos, beside the synthetic KTH-like environments (issue 26).

Usage: ``python benchmarks/kth_camera.py --silhouettes DIR --kth DIR [--params params.yaml]``.
``--silhouettes``: the ``extract`` stage's output for ``dataset=kth`` (``index.parquet`` and one
``<sequence_id>.npz`` per clip of ``00sequences.txt``); ``--kth``: the videos. Prints the figures that
docs/synthetic.md sets the KTH-like environments by:

- **clip ends**: the share of the clips' first and last silhouettes that touch the image border, and
  their area over the clip's median whole-body area (10th, 50th, 90th percentiles); for the synthetic
  environments the same from the true silhouettes of clips rendered with ``--params``;
- **motion blur**: per scenario and activity, the 20-80 % rise (px) of the grey level across the
  silhouette's left and right edges on the trunk's rows, and the body's speed (px/frame); a box blur of
  the speed times the exposure ``e`` widens an edge so that ``w_run^2 - w_walk^2 = 0.36 e^2 (v_run^2 -
  v_walk^2)``, which gives ``e`` from a scenario's runners and walkers;
- **wall shadow** (d4): the darkest ratio of frame to median background (over the light's gain) within
  half a body height of the silhouette and outside it; for the synthetic indoor environment the same of
  renderings without noise, light drift or motion blur.
"""
from __future__ import annotations

import argparse
import dataclasses
import functools
from pathlib import Path

import numpy as np


@functools.lru_cache(maxsize=1)
def _grey_video(video: Path) -> np.ndarray:
    """The grey frames (T, H, W) uint8 of ``video``, decoded once for all its clips (the index lists
    a video's clips one after another)."""
    from fqhma.data.silhouettes import grey
    from fqhma.data.video import read_video

    return grey(read_video(video))


def _environment(params: dict, name: str, **over):
    """``(environment, synthetic params)``: the renderer's environment ``name`` of ``params``' synthetic
    group, checked as the synthesize stage checks it, with the scene keys ``over`` replaced."""
    from fqhma.config import from_config
    from fqhma.data import synthetic as sy

    syn = from_config(sy.SyntheticParams, params, "synthetic")
    return dataclasses.replace(sy.environment(name, syn.environments[name], syn), **over), syn


def _touches(m: np.ndarray) -> bool:
    return bool(m[0].any() or m[-1].any() or m[:, 0].any() or m[:, -1].any())


def clip_ends(masks: list) -> dict:
    """Share of clip ends (first and last non-empty silhouette) on the border and their relative area."""
    rel, ends = [], 0
    for M in masks:
        area = M.reshape(len(M), -1).sum(1)
        seen = np.flatnonzero(area > 0)
        whole = [t for t in seen if not _touches(M[t])]
        if not len(seen) or not whole:
            continue
        med = np.median(area[whole])
        for t in (seen[0], seen[-1]):
            ends += 1
            if _touches(M[t]):
                rel.append(area[t] / med)
    r = np.array(rel)
    return {"ends": ends, "on_border": len(r), "p10": np.percentile(r, 10), "p50": np.median(r),
            "p90": np.percentile(r, 90)}


def _rise(p: np.ndarray, lo: float, hi: float):
    """Distance (samples) over which ``p``, going from its first to its last value, passes ``lo`` to
    ``hi`` of the way (monotone envelope; None when the step is under 25 grey levels)."""
    if abs(p[-1] - p[0]) < 25:
        return None
    q = np.maximum.accumulate((p - p[0]) / (p[-1] - p[0]))
    x = np.arange(len(p), dtype=float)
    return float(np.interp(hi, q, x) - np.interp(lo, q, x))


def edge_widths(M: np.ndarray, G: np.ndarray) -> tuple[list, float]:
    """20-80 % rises (px) across the silhouettes' side edges on the trunk's rows (25-45 % of the box
    from the top) of whole frames, and the median speed of the silhouette's centre (px/frame)."""
    widths = []
    for m, g in zip(M, G):
        if not m.any() or _touches(m):
            continue
        ys = np.flatnonzero(m.any(1))
        top, h = ys[0], ys[-1] - ys[0] + 1
        for y in range(int(top + 0.25 * h), int(top + 0.45 * h), 3):
            xs = np.flatnonzero(m[y])
            if len(xs) < 6:
                continue
            for x0, s in ((xs[0], -1), (xs[-1], 1)):
                if 8 <= x0 < m.shape[1] - 8:
                    w = _rise(g[y, x0 - 4 * s:x0 + 7 * s:s], 0.2, 0.8)
                    if w is not None:
                        widths.append(w)
    cx = np.array([np.flatnonzero(m.any(0)).mean() if m.any() else np.nan for m in M])
    return widths, float(np.nanmedian(np.abs(np.diff(cx))))


def wall_shadow(M: np.ndarray, G: np.ndarray, background: np.ndarray) -> list:
    """Darkest ratios of frame to background (0.5th percentile, over the light's gain: the median
    ratio farther than half a body height from the body) within half a body height of each whole
    silhouette and outside it by 3 px."""
    import cv2

    dark = []
    bg = cv2.GaussianBlur(background, (0, 0), 0.7)
    for m, g in zip(M, G):
        if not m.any() or _touches(m):
            continue
        h = int(np.ptp(np.flatnonzero(m.any(1)))) + 1
        r = cv2.GaussianBlur(g, (0, 0), 0.7) / np.maximum(bg, 1.0)
        mu = m.astype(np.uint8)
        near = cv2.dilate(mu, np.ones((h, h), np.uint8)) > 0
        ring = near & ~(cv2.dilate(mu, np.ones((7, 7), np.uint8)) > 0)
        if (~near).sum() < 100 or not ring.any():
            continue
        dark.append(np.percentile(r[ring] / np.median(r[~near]), 0.5))
    return dark


def synthetic_indoor_darkest(params: dict, name: str = "indoor") -> float:
    """:func:`wall_shadow`'s median darkest ratio on renderings of ``name``'s walks (3 subjects) without
    noise, light drift or motion blur (a smeared body would count as shadow), as on KTH's d4 videos."""
    from fqhma.data import body as bd
    from fqhma.data import synthetic as sy
    from fqhma.data import wild

    env, syn = _environment(params, name, noise=0.0, light_drift=0.0, exposure=0.0)
    seed = syn.seed
    big = wild.background(env, seed)
    bg = wild.base_view(big).astype(float) @ wild.LUMA
    dark = []
    for i in range(3):
        sub = sy.make_subject(seed, i)
        mot = wild.simulate(sub, "walk", env, 1, 30, seed)
        frames, masks, _ = wild.render(mot, sub, env, big, seed, bd.make_figure(seed, i, sub.colours, env.outfit))
        dark += wall_shadow(masks, frames.astype(float) @ wild.LUMA, bg)
    return float(np.median(dark))


def synthetic_clip_ends(params: dict) -> dict:
    """:func:`clip_ends` of the true silhouettes of walks and runs (3 subjects) in the four KTH-like
    environments."""
    from fqhma.data import body as bd
    from fqhma.data import synthetic as sy
    from fqhma.data import wild

    masks = []
    for name in ("outdoor", "scale", "clothes", "indoor"):
        env, syn = _environment(params, name)
        big = wild.background(env, syn.seed)
        for i in range(3):
            sub = sy.make_subject(syn.seed, i)
            fig = bd.make_figure(syn.seed, i, sub.colours, env.outfit)
            for act in ("walk", "run"):
                mot = wild.simulate(sub, act, env, 1, syn.frames, syn.seed)
                masks.append(wild.render(mot, sub, env, big, syn.seed, fig)[1])
    return clip_ends(masks)


def main(argv=None) -> None:
    import pyarrow.parquet as pq
    import yaml

    from fqhma.io import load_masks

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--silhouettes", type=Path, required=True)
    ap.add_argument("--kth", type=Path, required=True)
    ap.add_argument("--params", type=Path, default=Path("params.yaml"))
    a = ap.parse_args(argv)
    idx = pq.read_table(a.silhouettes / "index.parquet").to_pandas()
    masks = {r.sequence_id: load_masks(a.silhouettes / f"{r.sequence_id}.npz").astype(bool) for r in idx.itertuples()}
    e = clip_ends(list(masks.values()))
    print(f"KTH clip ends: {e['on_border']} of {e['ends']} on the border; area over the whole body: "
          f"p10 {e['p10']:.2f}, median {e['p50']:.2f}, p90 {e['p90']:.2f}")
    params = yaml.safe_load(a.params.read_text())
    s = synthetic_clip_ends(params)
    print(f"synthetic clip ends (true silhouettes, walk and run, 3 subjects x 4 environments): {s['on_border']} of "
          f"{s['ends']} on the border; p10 {s['p10']:.2f}, median {s['p50']:.2f}, p90 {s['p90']:.2f}")
    blur, shadows, medians = {}, {}, {}
    for r in idx.itertuples():
        M = masks[r.sequence_id]
        video_grey = _grey_video(a.kth / Path(r.video).name)
        G = video_grey[int(r.start_frame):int(r.start_frame) + len(M)].astype(float)
        scen = r.sequence_id.split("_")[2]
        w, v = edge_widths(M, G)
        blur.setdefault((scen, r.activity), ([], [])); blur[(scen, r.activity)][0].extend(w)
        blur[(scen, r.activity)][1].append(v)
        if scen == "d4":
            video = r.sequence_id.rsplit("_", 1)[0]
            if video not in medians:
                medians[video] = np.median(video_grey, 0).astype(float)
            shadows.setdefault(video, []).extend(wall_shadow(M, G, medians[video]))
    print("motion blur: scenario, activity, edge 20-80 % rise (px), speed (px/frame), n edges")
    for (scen, act), (w, v) in sorted(blur.items()):
        print(f"  {scen} {act:5s} {np.median(w):.2f} {np.median(v):.1f} {len(w)}")
    for scen in sorted({k[0] for k in blur}):
        if (scen, "run") in blur and (scen, "walk") in blur:
            (wr, vr), (ww, vw) = blur[(scen, "run")], blur[(scen, "walk")]
            wr, vr, ww, vw = np.median(wr), np.median(vr), np.median(ww), np.median(vw)
            num, den = wr ** 2 - ww ** 2, 0.36 * (vr ** 2 - vw ** 2)
            ex = np.sqrt(num / den) if num > 0 and den > 0 else 0.0
            print(f"  {scen}: exposure from runners and walkers {ex:.2f} of the frame interval")
    print("wall shadow (d4): video, darkest ratio (median over frames)")
    for vid, d in sorted(shadows.items()):
        print(f"  {vid} {np.median(d):.2f}")
    print(f"synthetic indoor (walks without noise or blur): darkest ratio {synthetic_indoor_darkest(params):.2f}")


if __name__ == "__main__":
    main()
