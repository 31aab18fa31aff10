"""fqhma.recognition.footage: frame-rate matching, resizing, nearest-template answers and the novelty threshold,
each against a brute-force oracle. The command itself (fqhma/cli.py) runs on the tiny pipeline in
tests/stages/test_pipeline.py."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from fqhma.recognition.qnt import QNTClassifier
from fqhma.recognition.footage import (match_frame_rate, novelty_threshold, recognise, resize_frames, resize_masks,
                             track_quality)


@pytest.mark.parametrize("fps,target", [(25, 25), (25.5, 25), (50, 25), (30, 25), (12.5, 25), (29.97, 25)])
def test_match_frame_rate_picks_the_nearest_frame_in_time(fps, target):
    n = 97
    idx = match_frame_rate(n, fps, target)
    assert np.all(np.diff(idx) >= 0) and idx.min() >= 0 and idx.max() <= n - 1
    if abs(fps / target - 1) <= 0.05:
        np.testing.assert_array_equal(idx, np.arange(n))
        return
    assert len(idx) == round(n / fps * target)  # the same duration
    t_out = np.arange(len(idx)) / target
    # each output frame is the input frame nearest its time (oracle: search every input frame)
    t_in = np.arange(n) / fps
    best = np.abs(t_in[None, :] - t_out[:, None]).min(axis=1)
    np.testing.assert_allclose(np.abs(t_in[idx] - t_out), best, atol=1e-9)
    if fps == 12.5:  # halves round up: every frame twice, evenly
        assert (np.bincount(idx)[1:-1] == 2).all()


def test_match_frame_rate_rejects_bad_rates():
    with pytest.raises(ValueError, match="frame rates"):
        match_frame_rate(10, 0.0, 25)
    with pytest.raises(ValueError, match="frame rates"):
        match_frame_rate(10, float("nan"), 25)


def test_resize_keeps_aspect_and_area():
    m = np.zeros((3, 288, 360), bool)
    m[:, 100:200, 50:130] = True
    r = resize_masks(m, 144)
    assert r.shape == (3, 144, 180) and r.dtype == bool
    assert r.sum() == pytest.approx(m.sum() / 4, rel=0.02)
    f = np.random.default_rng(0).integers(0, 256, (2, 288, 360, 3), dtype=np.uint8)
    assert resize_frames(f, 144).shape == (2, 144, 180, 3)
    assert resize_masks(m, 288) is not None and np.array_equal(resize_masks(m, 288), m)


def _templates(rng, n_per=(3, 4, 2), m=6, F=5):
    classes = ["jump", "bend", "walk"]
    y = np.concatenate([[c] * k for c, k in zip(classes, n_per)])
    perm = rng.permutation(len(y))  # fit's rows in no particular order of class
    y = y[perm]
    X = rng.normal(size=(len(y), m, F)) + np.array([classes.index(c) for c in y])[:, None, None]
    subjects = np.array([f"p{i % 3}" for i in range(len(y))])
    ids = pd.DataFrame({"sequence_id": [f"seq{i}" for i in range(len(y))], "subject": subjects,
                        "activity": y, "environment": "A"})
    return X, y, ids


@pytest.mark.parametrize("shift", [False, True])
def test_recognise_names_the_nearest_template(shift):
    rng = np.random.default_rng(3)
    X, y, ids = _templates(rng)
    clf = QNTClassifier(shift=shift).fit(X, y)
    for _ in range(5):
        q = rng.normal(size=X.shape[1:]) + rng.integers(0, 3)
        res = recognise(clf, ids, q)
        # oracle: distances by brute force (min over circular shifts when shift)
        shifts = range(X.shape[1]) if shift else [0]
        d = np.array([min(np.linalg.norm(np.roll(q, k, axis=0) - x) for k in shifts) for x in X])
        k = int(np.argmin(d))
        assert res.activity == y[k] == clf.predict(q[None])[0]
        assert res.nearest["sequence_id"] == f"seq{k}" and res.nearest["subject"] == ids.subject[k]
        assert res.nearest["distance"] == pytest.approx(d[k])
        per = {c: d[y == c].min() for c in np.unique(y)}
        for c, v in per.items():
            assert res.distances[c] == pytest.approx(v)
        others = sorted(v for c, v in per.items() if c != y[k])
        assert res.margin == pytest.approx(others[0] - d[k])
        assert not res.novel  # no threshold given


def test_novelty_threshold_is_the_other_subject_nearest_distance_quantile():
    rng = np.random.default_rng(5)
    X, y, ids = _templates(rng, n_per=(4, 5, 3))
    clf = QNTClassifier().fit(X, y)
    th = novelty_threshold(clf, ids["subject"].to_numpy(), quantile=0.9)
    s = ids["subject"].to_numpy()
    d = []
    for i in range(len(X)):
        cand = [np.linalg.norm(X[i] - X[j]) for j in range(len(X)) if y[j] == y[i] and s[j] != s[i]]
        if cand:
            d.append(min(cand))
    assert th == pytest.approx(np.quantile(d, 0.9))
    far = X[0] + 100.0
    res = recognise(clf, ids, far, th)
    assert res.novel and res.nearest["distance"] > th
    # one subject only: no class has two subjects, nothing to compare with
    assert np.isnan(novelty_threshold(clf, np.array(["p0"] * len(X))))


def test_track_quality_warns_on_lost_frames_and_poor_overlap():
    good = {"lost": np.zeros(10, bool), "iou": np.full(10, 0.8)}
    q, warn = track_quality(good)
    assert q == {"frames": 10, "lost_frames": 0, "mean_iou": pytest.approx(0.8)} and warn == []
    bad = {"lost": np.r_[np.ones(4, bool), np.zeros(6, bool)], "iou": np.r_[np.zeros(4), np.full(6, 0.3)]}
    q, warn = track_quality(bad)
    assert q["lost_frames"] == 4 and q["mean_iou"] == pytest.approx(0.3)  # over the frames not lost
    assert len(warn) == 2 and "4 of 10" in warn[0] and "0.30" in warn[1]


def test_recognise_with_several_tracker_runs_averages_the_runs():
    rng = np.random.default_rng(8)
    X, y, ids = _templates(rng)
    ids = ids.assign(run=np.arange(len(ids)) % 2)
    clf = QNTClassifier().fit(X, y)
    Q = rng.normal(size=(3, *X.shape[1:])) + 1.0  # three runs of one query
    res = recognise(clf, ids, Q)
    d = np.array([[np.linalg.norm(q - x) for x in X] for q in Q])  # (runs, templates)
    per = {c: d[:, y == c].min(axis=1).mean() for c in np.unique(y)}  # a class: mean over runs of its nearest
    best = min(per, key=per.get)
    assert res.activity == best and all(res.distances[c] == pytest.approx(v) for c, v in per.items())
    within = np.flatnonzero(y == best)
    k = within[np.argmin(d[:, within].mean(axis=0))]  # that class's template of least mean distance
    assert res.nearest["sequence_id"] == f"seq{k}" and res.nearest["run"] == k % 2
    assert res.nearest["distance"] == pytest.approx(d[:, k].mean())
    # one run given as (1, m, F) is the (m, F) answer
    one = recognise(clf, ids, Q[0])
    assert one.as_dict() == recognise(clf, ids, Q[:1]).as_dict()
