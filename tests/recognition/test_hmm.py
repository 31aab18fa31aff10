"""HMM baseline and the shared pieces (fqhma.recognition.baselines, fqhma.recognition.baselines.hmm)."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from fqhma.recognition.baselines import Codebook, concat, frame_features, left_right_init
from fqhma.recognition.baselines.hmm import HMMClassifier
from fqhma.skeleton import SKELETONS


def _features(rng, cls_k, T):
    t = np.arange(T)[:, None]
    f = 0.1 + 0.2 * cls_k
    return np.c_[np.sin(f * t), np.cos(f * t), 0.3 * cls_k + 0 * t] + rng.normal(0, 0.05, (T, 3))


def _data(seed, n_per=5, classes=("jog", "walk", "wave1")):
    rng = np.random.default_rng(seed)
    X, y = [], []
    for k, c in enumerate(classes):
        for _ in range(n_per):
            X.append(_features(rng, k, int(rng.integers(20, 45))))
            y.append(c)
    return X, np.array(y)


def test_left_right_zeros_survive_training():
    X, y = _data(0)
    clf = HMMClassifier(codebook_size=8, n_iter=25, tol=-np.inf).fit(X, y)
    lower_or_skip = ~(np.eye(4, dtype=bool) | np.eye(4, k=1, dtype=bool))
    for m in clf.models_:
        assert m.monitor_.iter == 25  # Baum-Welch really ran
        assert np.all(m.transmat_[lower_or_skip] == 0.0)
        np.testing.assert_array_equal(m.startprob_, [1, 0, 0, 0])
        assert np.all(np.diag(m.transmat_)[:3] < 1) and np.all(np.diag(m.transmat_, 1) > 0)
        assert np.all(m.emissionprob_ > 0)  # the pseudocount keeps unseen symbols possible


def test_recognises_held_out_sequences_by_largest_loglikelihood():
    X, y = _data(1)
    clf = HMMClassifier(codebook_size=8, n_iter=15).fit(X, y)
    Xt, yt = _data(2)
    S = clf.decision_function(Xt)
    assert S.shape == (len(Xt), 3) and np.all(np.isfinite(S))
    ref = np.array([[m.score(clf.codebook_.encode(x)[:, None]) / len(x) for m in clf.models_] for x in Xt])
    np.testing.assert_allclose(S, ref, rtol=0, atol=1e-9)  # hmmlearn's own score, per frame
    np.testing.assert_array_equal(clf.predict(Xt), clf.classes_[ref.argmax(1)])
    assert np.mean(clf.predict(Xt) == yt) >= 0.9


def test_left_right_init_is_a_left_right_model():
    seqs = [np.arange(12) % 5, np.array([0, 0, 1, 4, 4, 4, 4, 3])]
    pi, A, B = left_right_init(seqs, 4, 5, 0.1)
    np.testing.assert_array_equal(pi, [1, 0, 0, 0])
    np.testing.assert_allclose(A.sum(1), 1)
    np.testing.assert_allclose(B.sum(1), 1)
    assert np.all(A[np.tril_indices(4, -1)] == 0) and np.all(np.triu(A, 2) == 0) and A[3, 3] == 1
    # first quarter of the second sequence is symbol 0: state 0 emits 0 most
    assert B[0].argmax() == 0


def test_codebook_is_deterministic_and_uses_training_statistics():
    rng = np.random.default_rng(3)
    frames = rng.normal(size=(300, 4)) * [1, 10, 100, 0.1]
    a = Codebook(6, seed=5).fit(frames).encode(frames)
    b = Codebook(6, seed=5).fit(frames).encode(frames)
    np.testing.assert_array_equal(a, b)
    assert set(np.unique(a)) <= set(range(6)) and len(np.unique(a)) == 6
    sub = Codebook(6, seed=5, max_fit_frames=100)
    np.testing.assert_array_equal(sub.fit(frames).encode(frames), Codebook(6, 5, max_fit_frames=100).fit(frames).encode(frames))
    np.testing.assert_allclose(sub.mean_, frames.mean(0))  # standardisation still uses every frame
    sym, off = concat([a[:10], a[10:25]])
    np.testing.assert_array_equal(off, [0, 10, 25])
    np.testing.assert_array_equal(sym, a[:25])


def _tracks(seed=0):
    rng = np.random.default_rng(seed)
    joints = SKELETONS["full"].joints
    rows = []
    for sid, T in (("b", 5), ("a", 7)):
        for f in range(T):
            r = {"sequence_id": sid, "frame": f, "tx_vel": 2.0 * f, "ty_vel": 0.0,
                 "len_trunk": 10.0, "len_thigh": 5.0, "len_shank": 5.0}
            for j in joints:
                r[j] = rng.uniform(0, 2 * np.pi)
                r[f"{j}_vel"] = rng.normal()
            rows.append(r)
    return pd.DataFrame(rows), joints


def test_frame_features_order_units_and_errors():
    df, joints = _tracks()
    feats = frame_features(df.sample(frac=1.0, random_state=0))  # row order must not matter
    assert set(feats) == {"a", "b"}
    J = len(joints)
    a = feats["a"]
    assert a.shape == (7, 3 * J + 2)
    np.testing.assert_allclose(a[:, :J] ** 2 + a[:, J:2 * J] ** 2, 1)
    ref = df[df.sequence_id == "a"].sort_values("frame")
    np.testing.assert_allclose(a[:, 0], np.cos(ref[joints[0]]))
    np.testing.assert_allclose(a[:, -2], ref["tx_vel"] / 20.0)  # hip speed in body lengths / frame
    with pytest.raises(ValueError, match="knee_vel"):
        frame_features(df.drop(columns=["knee_vel"]))


def test_frame_features_drop_lost_frames_unless_too_few_remain():
    df, _ = _tracks()
    df["lost"] = False
    df.loc[(df.sequence_id == "a") & df.frame.isin([0, 1, 6]), "lost"] = True  # a: 4 of 7 frames left
    df.loc[(df.sequence_id == "b") & (df.frame > 0), "lost"] = True         # b: 1 of 5 left: keeps all
    kept = frame_features(df)
    dropped = frame_features(df.sample(frac=1.0, random_state=1), lost_frames="drop")
    np.testing.assert_array_equal(dropped["a"], kept["a"][2:6])
    np.testing.assert_array_equal(dropped["b"], kept["b"])
    assert frame_features(df.drop(columns=["lost"]), lost_frames="drop")["a"].shape == kept["a"].shape
    with pytest.raises(ValueError, match="lost_frames"):
        frame_features(df, lost_frames="skip")


def test_frame_features_sorted_sides_follow_the_raised_limb_and_ignore_the_labels():
    """Per frame the upper arm and the thigh raised further from hanging down come first, each limb with
    its other joint and velocities; the tracker's labels swapped in random frames give the same features."""
    df, joints = _tracks(3)
    J = len(joints)
    col = {j: k for k, j in enumerate(joints)}
    feats = frame_features(df, sides="sorted")["a"]
    ang = np.arctan2(feats[:, J:2 * J], feats[:, :J])  # back from (cos, sin)
    far = lambda a, down: np.abs(np.angle(np.exp(1j * (a - down))))  # noqa: E731
    assert np.all(far(ang[:, col["shoulder"]], np.pi / 2) >= far(ang[:, col["shoulder2"]], np.pi / 2) - 1e-9)
    assert np.all(far(ang[:, col["hip"]], np.pi) >= far(ang[:, col["hip2"]], np.pi) - 1e-9)
    # the labels exchanged in random frames: the same sorted features
    rng = np.random.default_rng(4)
    flip = rng.random(len(df)) < 0.5
    sw = df.copy()
    for a in ("shoulder", "elbow", "hip", "knee"):
        for suf in ("", "_vel"):
            x, y = f"{a}{suf}", f"{a}2{suf}"
            sw.loc[flip, [x, y]] = df.loc[flip, [y, x]].to_numpy()
    np.testing.assert_allclose(frame_features(sw, sides="sorted")["a"], feats)
    # each limb keeps its own elbow / knee and velocities: the tracked features with the limbs' columns
    # (cos, sin, velocity) exchanged in the frames where side 2 was raised further
    tracked = frame_features(df)["a"]
    ref = df[df.sequence_id == "a"].sort_values("frame")
    want = tracked.copy()
    for key, down, group in (("shoulder", np.pi / 2, ("shoulder", "elbow")), ("hip", np.pi, ("hip", "knee"))):
        swap = far(ref[f"{key}2"].to_numpy(), down) > far(ref[key].to_numpy(), down)
        assert 0 < swap.sum() < len(swap)
        for j in group:
            for off in (0, J, 2 * J):
                a, b = off + col[j], off + col[f"{j}2"]
                want[np.ix_(swap, [a, b])] = tracked[np.ix_(swap, [b, a])]
    np.testing.assert_allclose(feats, want)
    with pytest.raises(ValueError, match="sides"):
        frame_features(df, sides="canonical")
