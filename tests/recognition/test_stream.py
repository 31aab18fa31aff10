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
    assert seg.n_frames == len(masks) and len(seg.tracks[0]) == len(masks)
    assert got[0].start == 0 and got[-1].end == len(masks)
    assert all(a.end == b.start for a, b in zip(got, got[1:]))
    assert all(s.latency_s >= 0 for s in got)
    # decided within one window of frames after the segment's end (all but the last, closed at the end)
    W = round(1.6 * 25)
    assert all(0 < s.lag_frames <= W for s in got[:-1])
