"""fqhma.data.shots: the histogram distance against OpenCV's, the silhouette's centre against scipy's;
synthetic clips of different scenes joined are cut exactly at the joins, and a single clip with a
slow change of light, a shaking or a zooming camera is not cut; the stream's detector decides as the
whole clip's; real Weizmann videos and masks joined are cut at their joins (a video's join of one
person's two takes in one light excepted)."""
from __future__ import annotations

import itertools
from functools import cache

import cv2
import numpy as np
import pytest

from fqhma.config import ConfigError
from fqhma.data import shots

SEED = 5


@cache
def _clip(style: str, scene: int, activity: str, n: int, subject: int = 0, take: tuple = (), **camera):
    """Frames (BGR uint8) and true silhouettes of one wild-rendered clip; ``scene`` seeds the background,
    ``take``: (gain, dy, dx) the same scene seen again in other light and framing."""
    from fqhma.data import body as bd
    from fqhma.data import synthetic as sy
    from fqhma.data import wild

    env = sy.make_environment(f"T{style}{scene}", style=style, body="figure", noise=3.0, **camera)
    s = sy.make_subject(SEED, subject)
    m = wild.simulate(s, activity, env, 1, n, SEED)
    big = wild.background(env, scene)
    if take:
        gain, dy, dx = take
        big = np.roll(big * gain, (dy, dx), axis=(0, 1)).astype(np.float32)
    frames, masks, _ = wild.render(m, s, env, big, SEED, bd.make_figure(SEED, subject, s.colours, env.outfit))
    return frames[..., ::-1].copy(), masks


#: Clips of different scenes (styles, backgrounds) and one other take of the first one's scene.
JOINED = (("wall", 0, "walk", 30, 0, ()), ("wall", 0, "jump", 26, 5, (1.05, 4, -5)), ("field", 1, "jack", 26, 1, ()),
          ("room", 2, "wave1", 24, 2, ()), ("ground", 3, "run", 30, 3, ()), ("wall", 4, "bend", 28, 4, ()))


def _joined():
    parts = [_clip(*c) for c in JOINED]
    return np.concatenate([f for f, _ in parts]), np.concatenate([m for _, m in parts]), \
        np.cumsum([len(f) for f, _ in parts])[:-1]


def test_distances_are_opencvs_bhattacharyya():
    rng = np.random.default_rng(0)
    frames = rng.integers(0, 256, (4, 30, 41, 3), dtype=np.uint8)
    frames[2] = np.clip(frames[1].astype(int) + 40, 0, 255)
    for bins, grid in ((8, 1), (4, 3)):
        got = shots.histogram_distances(frames, bins, grid)
        H, W = frames.shape[1:3]
        ys, xs = np.arange(grid + 1) * H // grid, np.arange(grid + 1) * W // grid

        def hist(f, i, j, ys=ys, xs=xs, bins=bins):
            h = cv2.calcHist([f[ys[i]:ys[i + 1], xs[j]:xs[j + 1]]], [0, 1, 2], None, [bins] * 3, [0, 256] * 3)
            return (h / h.sum()).ravel()    # (a 3-D array would reach OpenCV as a 2-D image of 8 channels)
        want = [0.0] + [np.mean([cv2.compareHist(hist(frames[t - 1], i, j), hist(frames[t], i, j),
                                                 cv2.HISTCMP_BHATTACHARYYA)
                                 for i in range(grid) for j in range(grid)]) for t in range(1, len(frames))]
        np.testing.assert_allclose(got, want, atol=1e-6)
    assert shots.histogram_distances(np.repeat(frames[:1], 3, 0)).max() == 0.0


def test_silhouette_features_match_scipy():
    from scipy import ndimage

    _, masks = _clip("wall", 0, "walk", 30, 0, ())
    f = shots.silhouette_features(masks)
    for t in (0, 13, 29):
        cy, cx = ndimage.center_of_mass(masks[t])
        rows = np.flatnonzero(masks[t].any(1))
        np.testing.assert_allclose(f[t], [cx, cy, rows[-1] - rows[0] + 1])
    empty = masks.copy()
    empty[5] = False
    d = shots.silhouette_distances(empty)
    assert np.isnan(shots.silhouette_features(empty)[5]).all() and d[5] == d[6] == 0.0


def test_joined_scenes_are_cut_at_the_joins():
    frames, masks, joins = _joined()
    np.testing.assert_array_equal(shots.shot_cuts(frames), joins)
    # masks: a join that moves the silhouette is found, and nothing else
    got = shots.shot_cuts(masks)
    moved = joins[shots.silhouette_distances(masks)[joins] > shots.ShotParams().jump]
    assert moved.size >= 3
    np.testing.assert_array_equal(got, moved)


@pytest.mark.parametrize("camera", [{"light_drift": 0.2}, {"shake": 4.0}, {"zoom": 1.5},
                                    {"light_drift": 0.1, "shake": 2.0, "zoom": 1.3}])
def test_one_clip_is_one_shot(camera):
    for style, activity in (("ground", "run"), ("room", "jack")):
        frames, masks = _clip(style, 7, activity, 60, 6, (), **camera)
        assert shots.shot_cuts(frames).size == 0
        assert shots.shot_cuts(masks).size == 0


def test_the_stream_decides_as_the_whole_clip():
    frames, masks, _ = _joined()
    p = shots.ShotParams(min_frames=20)    # (some joins closer than that: the rule about them too)
    for x in (frames, masks):
        det = shots.CutDetector(p)
        streamed = np.flatnonzero([det.push(f) for f in x])
        np.testing.assert_array_equal(streamed, shots.shot_cuts(x, p))
    assert np.all(np.diff(np.r_[0, shots.shot_cuts(frames, p)]) >= 20)


def test_thresholds_and_bounds():
    d = np.array([0, 1, 1, 1, 1, 9, 1, 1], float)
    thr = shots.cut_thresholds(d, 3.0, 0.5, 3)
    np.testing.assert_allclose(thr, [0.5, 0.5, 3, 3, 3, 3, 3, 3])
    assert shots.detect_cuts(d, shots.ShotParams(min_frames=2, history=3, floor=0.5)).tolist() == [5]
    assert shots.detect_cuts(d, shots.ShotParams(min_frames=6, history=3, floor=0.5)).tolist() == []
    assert shots.shot_bounds([5], 8).tolist() == [[0, 5], [5, 8]]
    assert shots.shot_bounds([], 8).tolist() == [[0, 8]]


def test_parameters_are_checked():
    for bad in ({"ratio": 1.0}, {"bins": 1}, {"floor": 1.0}, {"min_frames": 1}, {"jump": 0}):
        with pytest.raises(ConfigError, match=f"{next(iter(bad))}"):
            shots.ShotParams(**bad)


def test_real_videos_joined_are_cut_at_the_joins(weizmann_dir):
    """Every Weizmann video of the folder joined end to end: the joins of different people's videos are
    found exactly and nothing else is; the join of one person's two videos, filmed in one place and
    one light, may be missed (the histograms see no other scene). The masks: every join."""
    from fqhma.data.datasets import load_weizmann_masks
    from fqhma.data.video import read_video

    names = [p.stem for p in sorted((weizmann_dir / "videos").glob("*.avi"))]
    if len(names) < 2:
        pytest.skip("fewer than two Weizmann videos")
    frames = [read_video(weizmann_dir / "videos" / f"{n}.avi") for n in names]
    joins = np.cumsum([len(f) for f in frames])[:-1]
    apart = joins[[a.split("_")[0] != b.split("_")[0] for a, b in itertools.pairwise(names)]]
    got = shots.shot_cuts(np.concatenate(frames))
    assert set(apart) <= set(got) <= set(joins)
    masks = load_weizmann_masks(weizmann_dir / "classification_masks.mat", names)
    np.testing.assert_array_equal(shots.shot_cuts(np.concatenate([masks[n] for n in names])), joins)
