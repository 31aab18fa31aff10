"""fqhma.recognition.stream: a folder of masks followed as it is read, tracked in chunks with a cheap
tracker, gives segments that tile the frames, each decided with its latency recorded."""
from __future__ import annotations

import dataclasses

import cv2
import numpy as np

from fqhma.recognition.stream import Source, StreamSegmenter
from tests.recognition.truth_templates import settings, templates, truth


def test_follow_a_folder_of_masks(tmp_path):
    from fqhma.data import synthetic as sy

    env = sy.make_environment("A")
    masks = []
    for act in ("jack", "wave2"):
        m, _ = truth(16, act, 1, 30)
        masks.append(sy.render(m, sy.make_subject(0, 16), env, sy.background(env, 0), 0)[1])
    masks = np.concatenate(masks)
    folder = tmp_path / "masks"
    folder.mkdir()
    for i, m in enumerate(masks):
        cv2.imwrite(str(folder / f"f_{i}.png"), np.asarray(m, np.uint8) * 255)
    st = settings()
    tp = dict(st.tracking, runs=1, params=dict(st.tracking["params"], particles=40,
                                                init=dict(st.tracking["params"]["init"], samples=200, rounds=1)))
    cheap = dataclasses.replace(st, tracking=tp)
    seg = StreamSegmenter(Source(str(folder), idle=0.2), templates(), cheap, 1.6, 0.4, 2.0, sequence_id="s")
    got = list(seg.run())
    assert seg.n_frames == len(masks) and len(seg.track_tables()[0]) == len(masks)
    assert got[0].start == 0 and got[-1].end == len(masks)
    assert all(a.end == b.start for a, b in zip(got, got[1:]))
    assert all(s.latency_s >= 0 for s in got)
    # decided within one window of frames after the segment's end (all but the last, closed at the end)
    W = round(1.6 * 25)
    assert all(0 < s.lag_frames <= W for s in got[:-1])


def test_follow_cuts_at_a_scene_cut_and_starts_afresh(tmp_path):
    """Two clips' masks, the second's person elsewhere: the stream finds the batch's cut, closes the first
    shot's segments there (decided as the next frame arrives) and tracks the second shot from scratch."""
    from fqhma.data import synthetic as sy
    from fqhma.data.shots import ShotParams, shot_cuts
    from fqhma.tracking.filter import TrackerParams, track_sequence
    from fqhma.tracking.seeds import run_seed

    env = sy.make_environment("A")
    parts = []
    for act, subject, dx in (("jack", 16, 0), ("wave2", 17, 60)):
        m, _ = truth(subject, act, 1, 30)
        parts.append(np.roll(sy.render(m, sy.make_subject(0, subject), env, sy.background(env, 0), 0)[1], dx, axis=2))
    masks = np.concatenate(parts)
    cut = len(parts[0])
    assert shot_cuts(masks).tolist() == [cut]
    folder = tmp_path / "masks"
    folder.mkdir()
    for i, m in enumerate(masks):
        cv2.imwrite(str(folder / f"f_{i}.png"), np.asarray(m, np.uint8) * 255)
    st = settings()
    init = dict(st.tracking["params"]["init"], samples=100, rounds=1, keep=10, sweeps=1, grid=6, shape=False)
    params = dict(st.tracking["params"], particles=30, refine=0, init=init)
    cheap = dataclasses.replace(st, tracking=dict(st.tracking, runs=1, params=params))
    seg = StreamSegmenter(Source(str(folder), idle=0.2), templates(), cheap, 0.8, 0.4, 2.0, sequence_id="s",
                          shots=ShotParams())
    got = list(seg.run())
    assert cut in [s.start for s in got] and {s.shot for s in got} == {0, 1}
    assert all((s.shot == 1) == (s.start >= cut) for s in got)
    closing = next(s for s in got if s.end == cut)
    assert closing.lag_frames == 1
    track = seg.track_tables()[0]
    assert track["frame"].tolist() == list(range(len(masks)))
    W = 20
    fresh = track_sequence(masks[cut:cut + W], TrackerParams.from_dict(params), run_seed(st.tracking["seed"], f"s#{cut}", 0))
    np.testing.assert_array_equal(track["tx"].to_numpy()[cut:cut + W], fresh["tx"])
