"""The QNT (eq. 15), time normalisation and the nearest-template recogniser against brute-force oracles."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from fqhma.fuzzy.numbers import quantity_space
from fqhma.recognition.qnt import (QNTClassifier, build_qnt, build_qnts, cut_cycle, estimate_period, qnt_table, read_qnt,
                       resample, sequences_from_states)


def test_resample_is_linear_interpolation_and_unwraps_angles():
    T, m = 37, 24
    x = np.stack([np.linspace(0.1, 0.7, T), np.linspace(0.9, 1.3, T) % 1.0], axis=1)
    r = resample(x, m, periodic=[False, True])
    assert np.allclose(r[:, 0], np.linspace(0.1, 0.7, m))
    assert np.allclose(r[:, 1], np.linspace(0.9, 1.3, m) % 1.0)  # not through 0.5 the long way
    t = np.linspace(0, T - 1, m)
    y = np.random.default_rng(0).uniform(0, 1, (T, 1))
    assert np.allclose(resample(y, m)[:, 0], np.interp(t, np.arange(T), y[:, 0]))
    assert resample(y[:1], 5).shape == (5, 1)


@pytest.mark.parametrize("period", [9, 17, 26])
def test_estimate_period_and_cut_cycle(period):
    t = np.arange(80)
    rng = np.random.default_rng(period)
    x = np.stack([0.5 + 0.2 * np.sin(2 * np.pi * t / period + 0.4), (0.98 + 0.05 * np.cos(2 * np.pi * t / period)) % 1.0], axis=1)
    x[:, 0] += 0.01 * rng.standard_normal(80)
    p = estimate_period(x, periodic=[False, True])
    assert abs(p - period) <= 1
    sl = cut_cycle(x, periodic=[False, True])
    assert sl.stop - sl.start == p + 1 and sl.start <= period
    assert np.argmax(x[sl, 0][:-1]) in (0, 1, p - 1)  # starts at the maximum of the most varying signal
    assert estimate_period(rng.uniform(size=(40, 2)) * 0 + 0.3) is None  # constant: aperiodic


def _oracle_states(x, n, kappa0=5.0):
    """States by counting crossings ((kappa0+1) i - 1/2) alpha strictly below x, written out."""
    alpha = 1.0 / (n * (kappa0 + 1) - 1)
    cross = [((kappa0 + 1) * i - 0.5) * alpha for i in range(1, n)]
    return 1 + (x[..., None] > np.array(cross)).sum(-1)


def test_build_qnt_states_and_velocity_features():
    rng = np.random.default_rng(1)
    T, m = 45, 24
    x = np.concatenate([rng.uniform(0.2, 0.8, (T, 3)), rng.uniform(0, 1, (T, 2))], axis=1)
    periodic = np.array([True, True, True, False, False])
    n_states = np.array([16, 16, 16, 12, 12])
    w = rng.normal(0, 0.2, (T, 3))
    hip = rng.uniform(0, 0.1, T)
    q = build_qnt(x, periodic, n_states, m=m, angular_velocity=w, hip_speed=hip,
                  angular_velocity_scale=0.3, hip_speed_scale=0.25)
    assert q.shape == (m, 5 + 3 + 1) and q.dtype == np.float32
    t = np.linspace(0, T - 1, m)
    for k in range(5):
        xi = np.interp(t, np.arange(T), np.unwrap(x[:, k] * 2 * np.pi) / (2 * np.pi)) % 1.0 if periodic[k] \
            else np.interp(t, np.arange(T), x[:, k])
        assert np.allclose(q[:, k], _oracle_states(xi, n_states[k]) / n_states[k])
    wv = np.stack([np.interp(t, np.arange(T), w[:, k]) for k in range(3)], axis=1)
    assert np.allclose(q[:, 5:8], 0.5 + 0.5 * np.clip(wv / 0.3, -1, 1), atol=1e-6)
    assert np.allclose(q[:, 8], min(hip.mean() / 0.25, 1.0), atol=1e-6)
    qm = build_qnt(x, periodic, n_states, m=m, angular_velocity=w, hip_speed=hip, angular_velocity_scale=0.3,
                   angular_velocity_mode="mean", velocity_weight=2.0)
    assert np.allclose(qm[:, 5:8], 2.0 * np.clip(np.abs(w).mean(axis=0) / 0.3, 0, 1), atol=1e-6)
    assert np.array_equal(qm[:, :5], q[:, :5])
    q0 = build_qnt(x, periodic, n_states, m=m)
    assert q0.shape == (m, 5) and np.array_equal(q0, q[:, :5])
    with pytest.raises(ValueError, match="normalization"):
        build_qnt(x, periodic, n_states, normalization="dtw")


def test_build_qnt_hip_vertical_speed_feature():
    """The bounce feature: weight * clip(mean |v_y| / scale, 0, 1) on every frame, after the hip speed."""
    rng = np.random.default_rng(2)
    T, m = 30, 12
    x = rng.uniform(0.2, 0.8, (T, 2))
    periodic, n_states = np.array([True, False]), np.array([16, 12])
    w, hip = rng.normal(0, 0.2, (T, 1)), rng.uniform(0, 0.1, T)
    vy = rng.uniform(0, 0.04, T)
    base = build_qnt(x, periodic, n_states, m=m, angular_velocity=w, hip_speed=hip)
    q = build_qnt(x, periodic, n_states, m=m, angular_velocity=w, hip_speed=hip, hip_vertical_speed=vy,
                  hip_vertical_scale=0.05, hip_vertical_weight=1.5)
    assert q.shape == (m, base.shape[1] + 1) and np.array_equal(q[:, :-1], base)
    assert np.allclose(q[:, -1], 1.5 * vy.mean() / 0.05, atol=1e-6)
    fast = build_qnt(x, periodic, n_states, m=m, angular_velocity=w, hip_speed=hip, hip_vertical_speed=vy + 1.0,
                     hip_vertical_scale=0.05, hip_vertical_weight=1.5)
    assert np.allclose(fast[:, -1], 1.5)  # clipped at 1
    with pytest.raises(ValueError, match="hip_vertical_speed"):
        build_qnt(x, periodic, n_states, m=m, angular_velocity=w, hip_speed=hip, hip_vertical_speed=vy[:-1])


def test_build_qnts_hip_vertical_weight():
    kw = dict(r=16, s=12, kappa0=5.0, m=6, normalization="resample", velocity=True)
    st = _states()
    st_v = st.assign(hip_vertical_speed=0.01 * st["frame"])
    _, X0, names0 = build_qnts(st_v, hip_vertical_weight=0.0, **kw)
    assert "hip.vertical_speed" not in names0
    _, X0_old, _ = build_qnts(st, hip_vertical_weight=0.0, **kw)  # a table without the column: no feature, fine
    np.testing.assert_array_equal(X0, X0_old)
    _, X, names = build_qnts(st_v, hip_vertical_weight=2.0, hip_vertical_scale=0.05, **kw)
    assert names[-1] == "hip.vertical_speed" and names[:-1] == names0
    np.testing.assert_array_equal(X[:, :, :-1], X0)
    assert np.allclose(X[:, :, -1], 2.0 * min(0.01 * 3.5 / 0.05, 1.0))  # mean of 0.01 f over frames 0..7
    with pytest.raises(ValueError, match="hip_vertical_speed column"):
        build_qnts(st, hip_vertical_weight=2.0, **kw)
    _, Xn, namesn = build_qnts(st, hip_vertical_weight=2.0, **{**kw, "velocity": False})  # needs the velocity features
    assert "hip.vertical_speed" not in namesn
    for bad in (dict(hip_vertical_weight=-1.0), dict(hip_vertical_scale=0.0), dict(hip_vertical_weight=np.nan)):
        with pytest.raises(ValueError, match="hip_vertical"):
            build_qnts(st_v, **bad, **kw)


def test_classifier_against_brute_force():
    rng = np.random.default_rng(2)
    n, m, F = 30, 8, 5
    X = rng.uniform(size=(n, m, F))
    y = np.array(list("abc") * 10)
    Q = rng.uniform(size=(7, m, F))
    for shift in (False, True):
        clf = QNTClassifier(shift=shift).fit(X, y)
        assert list(clf.classes_) == ["a", "b", "c"]
        s = clf.decision_function(Q)
        for i in range(len(Q)):
            for c, lab in enumerate("abc"):
                shifts = range(m) if shift else [0]
                d = min(np.linalg.norm(Q[i] - np.roll(X[j], k, axis=0))
                        for j in np.flatnonzero(y == lab) for k in shifts)
                assert s[i, c] == pytest.approx(-d, abs=1e-9)
        assert list(clf.predict(Q)) == [clf.classes_[k] for k in np.argmax(s, axis=1)]


def test_classifier_shift_invariance_and_self_recognition():
    rng = np.random.default_rng(3)
    X = rng.uniform(size=(6, 12, 4))
    y = np.array([0, 1, 2, 3, 4, 5])
    rolled = np.roll(X, 5, axis=1)
    assert np.array_equal(QNTClassifier(shift=True).fit(X, y).predict(rolled), y)
    assert np.allclose(QNTClassifier(shift=True).fit(X, y).decision_function(rolled).max(axis=1), 0, atol=1e-6)
    assert np.array_equal(QNTClassifier().fit(X, y).predict(X), y)
    with pytest.raises(ValueError, match=r"\(n, m, F\)"):
        QNTClassifier().fit(X[0], y)
    with pytest.raises(ValueError, match="differ"):
        QNTClassifier().fit(X, y).predict(X[:, :5])


def test_qnt_table_roundtrip(tmp_path):
    import pyarrow.parquet as pq

    rng = np.random.default_rng(4)
    X = rng.uniform(size=(3, 6, 2)).astype(np.float32)
    ids = pd.DataFrame({"sequence_id": ["a", "b", "c"], "subject": ["s1", "s2", "s3"], "activity": ["walk"] * 3,
                        "environment": ["A"] * 3, "run": [0, 1, 0], "n_frames": [10, 11, 12]})
    t = qnt_table(ids, X, ["hip.orientation", "K.translation"], {"normalization": "shift", "velocity": False})
    pq.write_table(t, tmp_path / "q.parquet")
    X2, ids2, info = read_qnt(tmp_path / "q.parquet")
    assert np.array_equal(X, X2) and ids2.equals(ids.astype({"run": "int32", "n_frames": "int32"}))
    # a table of ids without runs (one run) reads back with run 0
    t = qnt_table(ids.drop(columns="run"), X, ["hip.orientation", "K.translation"], {"normalization": "shift"})
    pq.write_table(t.drop_columns(["run"]), tmp_path / "old.parquet")
    assert read_qnt(tmp_path / "old.parquet")[1]["run"].tolist() == [0, 0, 0]
    assert info["m"] == 6 and info["features"] == ["hip.orientation", "K.translation"]
    assert QNTClassifier.from_info(info).shift is True


def test_sequences_from_states_checks_parts():
    rows = []
    for f in range(3):
        for p, c in (("hip", "orientation"), ("K", "translation")):
            rows.append(dict(sequence_id="s", subject="x", activity="walk", environment="A", frame=f, part=p,
                             component=c, normalized=0.1 * f, velocity=0.0, hip_speed=0.01))
    df = pd.DataFrame(rows)
    ids, seqs, parts = sequences_from_states(df.sample(frac=1, random_state=0))
    assert parts == [("hip", "orientation"), ("K", "translation")] or set(parts) == set(
        [("hip", "orientation"), ("K", "translation")])
    assert seqs[0]["normalized"].shape == (3, 2) and ids.n_frames.tolist() == [3]
    with pytest.raises(ValueError, match="exactly"):
        sequences_from_states(df.iloc[:-1], parts=[("hip", "orientation"), ("K", "translation")])


def _states(T=8, lost=()):
    rng = np.random.default_rng(4)
    rows = []
    for f in range(T):
        for p, c in (("hip", "orientation"), ("knee", "orientation"), ("K", "translation")):
            rows.append(dict(sequence_id="s", subject="x", activity="walk", environment="A", frame=f, part=p,
                             component=c, normalized=rng.uniform(), velocity=rng.normal(0, 0.1),
                             hip_speed=0.02 * f, lost=f in lost))
    return pd.DataFrame(rows)


def test_build_qnts_drops_lost_frames_as_if_they_were_never_there():
    kw = dict(r=16, s=12, kappa0=5.0, m=6, normalization="resample")
    st = _states(lost=(0, 1, 5))
    ids, X, _ = build_qnts(st, lost_frames="drop", **kw)
    ids_ref, X_ref, _ = build_qnts(st[~st.lost].drop(columns="lost"), **kw)
    np.testing.assert_array_equal(X, X_ref)
    assert ids.n_frames.tolist() == [5]
    _, X_keep, _ = build_qnts(st, lost_frames="keep", **kw)
    _, X_all, _ = build_qnts(st.drop(columns="lost"), **kw)
    np.testing.assert_array_equal(X_keep, X_all)
    # fewer than two frames left: the sequence keeps them all
    _, X_few, _ = build_qnts(_states(lost=range(1, 8)), lost_frames="drop", **kw)
    np.testing.assert_array_equal(X_few, build_qnts(_states(), **kw)[1])
    with pytest.raises(ValueError, match="lost_frames"):
        build_qnts(st, lost_frames="skip", **kw)


def _random_states(parts, activity, seed, frames):
    """A one-sequence states table with random positions and velocities for ``parts`` ((part, component))."""
    rows = []
    rng = np.random.default_rng(seed)
    for f in range(frames):
        for p, c in parts:
            rows.append(dict(sequence_id="s", subject="x", activity=activity, environment="A", frame=f, part=p,
                             component=c, normalized=rng.uniform(), velocity=rng.normal(0, 0.2), hip_speed=0.01))
    return pd.DataFrame(rows)


def test_arm_velocity_weight_scales_only_the_arms_velocity_features():
    parts = [("shoulder", "orientation"), ("hip", "orientation"), ("elbow2", "orientation"), ("K", "translation")]
    st = _random_states(parts, "wave1", 8, 10)
    kw = dict(r=16, s=12, kappa0=5.0, m=6, normalization="resample", angular_velocity_mode="mean",
              velocity_weight=2.0)
    _, X, names = build_qnts(st, **kw)
    _, X_same, _ = build_qnts(st, arm_velocity_weight=None, **kw)
    _, X_arm, _ = build_qnts(st, arm_velocity_weight=0.5, **kw)
    np.testing.assert_array_equal(X_same, X)
    col = {n: k for k, n in enumerate(names)}
    for n in names:
        want = X[..., col[n]] * (0.25 if n in ("shoulder.velocity", "elbow2.velocity") else 1.0)
        np.testing.assert_allclose(X_arm[..., col[n]], want, rtol=1e-6)


def test_quantity_space_positions_are_eq7():
    qs = quantity_space(16)
    assert np.allclose(qs.position(np.arange(1, 17)), np.arange(1, 17) / 16)


def test_kinematic_translation_states():
    from fqhma.fuzzy.circle import UnitCircle
    from fqhma.recognition.qnt import kinematic_translation_states
    from fqhma.skeleton import PROPORTIONS

    rng = np.random.default_rng(5)
    ost = {j: rng.integers(1, 17, (4, 24)) for j in ("trunk", "shoulder", "elbow", "hip", "knee")}
    t = kinematic_translation_states(ost, ["S", "K", "A"], 16, 12, 5.0)
    # S and K are one segment from the hip: a fixed distance whatever the angles
    leg = PROPORTIONS["thigh"] + PROPORTIONS["shank"]
    arm = PROPORTIONS["trunk"] + PROPORTIONS["upper_arm"] + PROPORTIONS["forearm"]
    tq = UnitCircle(orientation_offset=0.0).translation
    assert np.all(t["K"] == tq.state(PROPORTIONS["thigh"] / leg))
    assert np.all(t["S"] == tq.state(PROPORTIONS["trunk"] / arm))
    # a straight leg (knee state holding pi) puts the ankle at the full chain length: the last state
    straight = dict(ost, knee=np.full((4, 24), UnitCircle(orientation_offset=0.0).orientation.state(0.5 - 1e-6)))
    assert np.all(kinematic_translation_states(straight, ["A"], 16, 12, 5.0)["A"] >= 11)


def test_canonical_sides_makes_the_qnt_blind_to_which_side_is_which():
    """Exchanging the tracker's side labels (arm and leg columns) leaves the canonical QNT unchanged,
    and the limb that moves more comes first."""
    from fqhma.recognition.qnt import canonical_sides

    rng = np.random.default_rng(3)
    parts = [("trunk", "orientation"), ("shoulder", "orientation"), ("shoulder2", "orientation"),
             ("hip", "orientation"), ("hip2", "orientation"), ("W", "translation"), ("W2", "translation")]
    T = 30
    t = np.arange(T)
    norm = np.column_stack([np.full(T, 0.5), 0.3 + 0.01 * rng.random(T), 0.5 + 0.3 * np.sin(t / 3),
                            0.5 + 0.1 * np.sin(t / 4), 0.5 + 0.05 * np.sin(t / 4), np.full(T, 0.6),
                            0.4 + 0.2 * np.sin(t / 3)])
    seq = {"normalized": norm, "velocity": rng.random((T, 7)), "hip_speed": np.zeros(T), "frames": t}
    out = canonical_sides(seq, parts)
    np.testing.assert_array_equal(out["normalized"][:, 1], norm[:, 2])   # the waving arm comes first
    np.testing.assert_array_equal(out["normalized"][:, 5], norm[:, 6])   # with its wrist
    np.testing.assert_array_equal(out["normalized"][:, 3], norm[:, 3])   # legs already in order
    swapped = {k: (v[:, [0, 2, 1, 4, 3, 6, 5]] if k in ("normalized", "velocity") else v) for k, v in seq.items()}
    again = canonical_sides(swapped, parts)
    np.testing.assert_array_equal(again["normalized"], out["normalized"])
    np.testing.assert_array_equal(again["velocity"], out["velocity"])
    half = [("trunk", "orientation"), ("shoulder", "orientation")]
    one = {"normalized": norm[:, :2], "velocity": norm[:, :2], "hip_speed": np.zeros(T), "frames": t}
    np.testing.assert_array_equal(canonical_sides(one, half)["normalized"], norm[:, :2])


def test_sorted_sides_follow_the_raised_limb_frame_by_frame():
    """Per frame the arm raised further from hanging down (and the thigh further from vertical) comes
    first, with its other joints and landmarks; the tracker's labels swapped in any frames change nothing."""
    from fqhma.fuzzy.circle import UnitCircle
    from fqhma.recognition.qnt import sorted_sides

    circle = UnitCircle(orientation_offset=0.5)
    rng = np.random.default_rng(5)
    parts = [("trunk", "orientation"), ("shoulder", "orientation"), ("shoulder2", "orientation"),
             ("hip", "orientation"), ("knee", "orientation"), ("hip2", "orientation"), ("knee2", "orientation"),
             ("W", "translation"), ("W2", "translation"), ("K", "translation"), ("K2", "translation")]
    T = 40
    t = np.arange(T) + 0.5  # (no frame where a swing passes through hanging straight down: no ties)
    # arms swinging either side of hanging down (pi/2), arm 1 the wider swing; thighs swinging either
    # side of vertical (pi) out of phase, in fqhma.skeleton's angles
    arm1, arm2 = np.pi / 2 + 0.6 * np.sin(t / 3), np.pi / 2 - 0.3 * np.sin(t / 3)
    hip1, hip2 = np.pi + 0.4 * np.sin(t / 4), np.pi + 0.4 * np.sin(t / 4 + 2.0)
    knee1, knee2 = np.full(T, np.pi - 0.2), np.full(T, np.pi - 0.5)
    ang = np.column_stack([np.full(T, np.pi), arm1, arm2, hip1, knee1, hip2, knee2])
    lms = np.column_stack([np.full(T, 0.9), np.full(T, 0.3), np.full(T, 0.45), np.full(T, 0.55)])
    norm = np.column_stack([circle.normalize_orientation(ang), lms])
    seq = {"normalized": norm, "velocity": rng.random((T, 11)), "hip_speed": np.zeros(T), "frames": t}
    out = sorted_sides(seq, parts, circle.orientation_shift)
    # the wider swing first in every frame, behind as well as in front (a reference other than
    # hanging down would put the arm swung back below the other)
    np.testing.assert_array_equal(out["normalized"][:, [1, 2, 7, 8]], norm[:, [1, 2, 7, 8]])
    raised = np.abs(hip2 - np.pi) > np.abs(hip1 - np.pi)
    assert 0 < raised.sum() < T
    leg1, leg2 = [3, 4, 9], [5, 6, 10]  # hip, knee, K of each side
    np.testing.assert_array_equal(out["normalized"][raised][:, leg1 + leg2], norm[raised][:, leg2 + leg1])
    np.testing.assert_array_equal(out["normalized"][~raised][:, leg1 + leg2], norm[~raised][:, leg1 + leg2])
    np.testing.assert_array_equal(out["velocity"][raised][:, leg1 + leg2], seq["velocity"][raised][:, leg2 + leg1])
    # the tracker's labels swapped in random frames: the same sorted arrays
    flip = rng.random(T) < 0.5
    perm = np.array([0, 2, 1, 5, 6, 3, 4, 8, 7, 10, 9])
    swapped = {k: (np.where(flip[:, None], v[:, perm], v) if k in ("normalized", "velocity") else v)
               for k, v in seq.items()}
    again = sorted_sides(swapped, parts, circle.orientation_shift)
    np.testing.assert_array_equal(again["normalized"], out["normalized"])
    np.testing.assert_array_equal(again["velocity"], out["velocity"])
    assert not np.shares_memory(out["normalized"], seq["normalized"])  # the input is left alone
    half = [("trunk", "orientation"), ("shoulder", "orientation")]
    one = {"normalized": norm[:, :2], "velocity": norm[:, :2], "hip_speed": np.zeros(T), "frames": t}
    np.testing.assert_array_equal(sorted_sides(one, half)["normalized"], norm[:, :2])


def test_build_qnts_sorted_sides_is_blind_to_the_side_labels():
    parts = [("trunk", "orientation"), ("shoulder", "orientation"), ("elbow", "orientation"),
             ("shoulder2", "orientation"), ("elbow2", "orientation"), ("hip", "orientation"), ("hip2", "orientation"),
             ("W", "translation"), ("W2", "translation")]
    st = _random_states(parts, "wave1", 6, 16)
    other = {"shoulder": "shoulder2", "elbow": "elbow2", "hip": "hip2", "W": "W2"}
    other.update({v: k for k, v in other.items()})
    flip = st["frame"] % 3 == 1
    st_swapped = st.assign(part=np.where(flip, st["part"].map(lambda p: other.get(p, p)), st["part"]))
    kw = dict(r=16, s=12, kappa0=5.0, m=8, normalization="resample", orientation_offset=0.5, sides="sorted")
    _, X, names = build_qnts(st, **kw)
    _, X2, names2 = build_qnts(st_swapped, **kw)
    assert names2 == names
    np.testing.assert_allclose(X2, X)  # states and velocities: each frame's values go with their limb
    _, Xc, _ = build_qnts(st_swapped, **{**kw, "sides": "canonical"})
    assert not np.allclose(Xc[..., :len(parts)], X[..., :len(parts)])


def test_symmetry_features_are_the_circular_distance_between_the_sides():
    from fqhma.recognition.qnt import symmetry_features

    names = ["trunk.orientation", "shoulder.orientation", "hip.orientation", "shoulder2.orientation",
             "hip2.orientation", "S.translation"]
    X = np.zeros((2, 3, 6), np.float32)
    X[..., 1], X[..., 3] = 0.1, 0.9    # 0.2 of a turn apart, the short way round
    X[..., 2], X[..., 4] = 0.55, 0.3
    X[1, 2, 3] = 0.1                    # mirror images: 0
    sym, sym_names = symmetry_features(X, names, 2.0)
    assert sym_names == ["shoulder.symmetry", "hip.symmetry"] and sym.shape == (2, 3, 2)
    np.testing.assert_allclose(sym[..., 0], np.where(np.arange(3) == 2, [[0.4], [0.0]], 0.4), atol=1e-6)
    np.testing.assert_allclose(sym[..., 1], 0.5, atol=1e-6)
    # which side is labelled first does not matter
    swapped = X[..., [0, 3, 4, 1, 2, 5]]
    np.testing.assert_array_equal(symmetry_features(swapped, names, 2.0)[0], sym)
    assert symmetry_features(X[..., [0, 1, 2, 5]], [names[k] for k in (0, 1, 2, 5)], 2.0)[0].shape == (2, 3, 0)
    legs, leg_names = symmetry_features(X, names, 2.0, joints=("hip",))
    assert leg_names == ["hip.symmetry"]
    np.testing.assert_array_equal(legs[..., 0], sym[..., 1])
    with pytest.raises(ValueError, match="toe"):
        symmetry_features(X, names, 2.0, joints=("hip", "toe"))


def test_equal_angles_on_both_sides_are_mirror_images_about_the_trunk():
    # the premise of the symmetry features, by forward kinematics: the second side's joint angles
    # equal to the first's put its limbs at the mirror image about the (upright) trunk's axis
    from fqhma import skeleton as sk

    rng = np.random.default_rng(0)
    lengths = sk.segment_lengths(80.0)
    a = {j: rng.uniform(0, 2 * np.pi, 5) for j in ("shoulder", "elbow", "hip", "knee")}
    angles = {"trunk": np.full(5, np.pi), **a, **{j + "2": v for j, v in a.items()}}
    world = sk.forward(angles, lengths)
    for p in ("E", "W", "K", "A"):
        np.testing.assert_allclose(world[p + "2"][:, 0], -world[p][:, 0], atol=1e-9)
        np.testing.assert_allclose(world[p + "2"][:, 1], world[p][:, 1], atol=1e-9)


def test_build_qnts_appends_the_weighted_symmetry_features():
    from fqhma.recognition.qnt import symmetry_features

    parts = [("shoulder", "orientation"), ("shoulder2", "orientation"), ("hip", "orientation"),
             ("hip2", "orientation"), ("K", "translation")]
    st = _random_states(parts, "jack", 9, 12)
    kw = dict(r=16, s=12, kappa0=5.0, m=6, normalization="resample", angular_velocity_mode="mean",
              orientation_distance="linear")
    _, X0, n0 = build_qnts(st, **kw)
    _, X1, n1 = build_qnts(st, symmetry_weight=1.5, **kw)
    assert n1 == n0 + ["shoulder.symmetry", "hip.symmetry"]
    np.testing.assert_array_equal(X1[..., :len(n0)], X0)
    np.testing.assert_array_equal(X1[..., len(n0):], symmetry_features(X0, n0, 1.5)[0])
    with pytest.raises(ValueError, match="symmetry_weight"):
        build_qnts(st, symmetry_weight=-1.0, **kw)
    # on the circle the symmetry features are the same: taken from the state positions
    _, Xc, nc = build_qnts(st, symmetry_weight=1.5, **{**kw, "orientation_distance": "circular"})
    assert nc[-2:] == n1[-2:]
    np.testing.assert_array_equal(Xc[..., -2:], X1[..., -2:])
    _, X2, n2 = build_qnts(st, symmetry_weight=1.5, symmetry_joints=("hip",), **kw)
    assert n2 == n0 + ["hip.symmetry"]
    np.testing.assert_array_equal(X2, np.concatenate([X0, X1[..., -1:]], axis=2))


@pytest.mark.parametrize("dist", ["linear", "circular"])
def test_trunk_weight_scales_only_the_trunk_orientation_states(dist):
    parts = [("trunk", "orientation"), ("shoulder", "orientation"), ("shoulder2", "orientation"), ("S", "translation")]
    st = _random_states(parts, "bend", 10, 12)
    kw = dict(r=16, s=12, kappa0=5.0, m=6, normalization="resample", angular_velocity_mode="mean", symmetry_weight=2.0,
              orientation_distance=dist)
    _, X1, names = build_qnts(st, **kw)
    _, X3, names3 = build_qnts(st, trunk_weight=3.0, **kw)
    assert names3 == names
    trunk = {"trunk.orientation"} if dist == "linear" else {"trunk.orientation.cos", "trunk.orientation.sin"}
    assert trunk <= set(names)
    for k, n in enumerate(names):
        np.testing.assert_allclose(X3[..., k], X1[..., k] * (3.0 if n in trunk else 1.0), rtol=1e-6)
    with pytest.raises(ValueError, match="trunk_weight"):
        build_qnts(st, trunk_weight=-1.0, **kw)


@pytest.mark.parametrize("dist", ["linear", "circular"])
def test_arm_weight_scales_the_arms_orientation_states_not_their_symmetry(dist):
    parts = [("trunk", "orientation"), ("shoulder", "orientation"), ("elbow", "orientation"),
             ("shoulder2", "orientation"), ("elbow2", "orientation"), ("hip", "orientation"), ("W", "translation")]
    st = _random_states(parts, "wave2", 10, 12)
    kw = dict(r=16, s=12, kappa0=5.0, m=6, normalization="resample", angular_velocity_mode="mean", symmetry_weight=2.0,
              symmetry_joints=("shoulder", "elbow"), orientation_distance=dist)
    _, X1, names = build_qnts(st, **kw)
    _, Xh, namesh = build_qnts(st, arm_weight=0.5, trunk_weight=2.0, **kw)
    assert namesh == names and "shoulder.symmetry" in names
    ends = ("",) if dist == "linear" else (".cos", ".sin")
    arm = {f"{j}.orientation{e}" for j in ("shoulder", "elbow", "shoulder2", "elbow2") for e in ends}
    trunk = {f"trunk.orientation{e}" for e in ends}
    assert arm | trunk <= set(names)
    for k, n in enumerate(names):
        f = 0.5 if n in arm else 2.0 if n in trunk else 1.0  # velocities, W, symmetry: as they were
        np.testing.assert_allclose(Xh[..., k], X1[..., k] * f, rtol=1e-6)
    _, X0, _ = build_qnts(st, arm_weight=0.0, **kw)
    assert not X0[..., [names.index(n) for n in arm]].any()
    with pytest.raises(ValueError, match="arm_weight"):
        build_qnts(st, arm_weight=-0.5, **kw)


def _legs_seq(hip1, knee1, hip2, knee2, circle, arms=None):
    """A one-sequence arrays dict (:func:`sequences_from_states`' layout) of two legs, and with ``arms``
    ``(shoulder, elbow, shoulder2, elbow2)`` two arms after them."""
    parts = [("trunk", "orientation"), ("hip", "orientation"), ("knee", "orientation"), ("hip2", "orientation"),
             ("knee2", "orientation"), ("K", "translation")]
    T = len(hip1)
    ang = np.column_stack([np.full(T, np.pi), hip1, knee1, hip2, knee2])
    norm = np.column_stack([circle.normalize_orientation(ang), np.full(T, 0.5)])
    if arms is not None:
        parts += [(j, "orientation") for j in ("shoulder", "elbow", "shoulder2", "elbow2")]
        norm = np.column_stack([norm, circle.normalize_orientation(np.column_stack(arms))])
    return {"normalized": norm, "velocity": np.zeros_like(norm), "hip_speed": np.zeros(T), "frames": np.arange(T)}, parts


def test_asymmetry_features_are_zero_for_limbs_that_look_alike_and_the_bend_of_one_alone():
    """Oracle: forward kinematics. Legs whose angles are each other's mirror images coincide in the image
    (a jump seen from the side) and score 0; one knee bent by ``a`` with the other straight (a skip) scores
    ``a``; the side labels, swapped in any frames, change nothing."""
    from fqhma import skeleton as sk
    from fqhma.fuzzy.circle import UnitCircle
    from fqhma.recognition.qnt import asymmetry_features

    circle = UnitCircle(orientation_offset=0.5)
    rng = np.random.default_rng(7)
    T = 30
    hip = np.pi + rng.uniform(-0.6, 0.6, T)
    knee = np.pi - rng.uniform(0.0, 1.2, T)
    hip2, knee2 = sk.mirror_angle("hip2", hip), sk.mirror_angle("knee2", knee)
    sh, el = rng.uniform(0, 2 * np.pi, T), rng.uniform(0, 2 * np.pi, T)  # the arms too (a shoulder mirrors as pi - a)
    sh2, el2 = sk.mirror_angle("shoulder2", sh), sk.mirror_angle("elbow2", el)
    world = sk.forward({"trunk": np.full(T, np.pi), "hip": hip, "knee": knee, "hip2": hip2, "knee2": knee2,
                        "shoulder": sh, "elbow": el, "shoulder2": sh2, "elbow2": el2}, sk.segment_lengths(80.0))
    for p in ("K", "A", "E", "W"):  # the premise: the limbs coincide
        np.testing.assert_allclose(world[p + "2"], world[p], atol=1e-9)
    seq, parts = _legs_seq(hip, knee, hip2, knee2, circle, arms=(sh, el, sh2, el2))
    vals, names = asymmetry_features(seq, parts, circle.orientation_shift, ("hip", "knee", "shoulder", "elbow"))
    assert names == ["hip.asymmetry", "knee.asymmetry", "shoulder.asymmetry", "elbow.asymmetry"]
    np.testing.assert_allclose(vals, 0.0, atol=1e-9)
    # one knee bent by a, the other straight; the thighs together
    a = rng.uniform(0.1, 0.9, T)
    seq, parts = _legs_seq(hip, np.pi - a, hip2, np.full(T, np.pi), circle)
    vals, _ = asymmetry_features(seq, parts, circle.orientation_shift, ("hip", "knee"), scale=2.0)
    np.testing.assert_allclose(vals, [0.0, np.mean(a) / 2.0], atol=1e-9)
    # the labels swapped in random frames: the same values
    flip = rng.random(T) < 0.5
    sw = dict(seq, normalized=np.where(flip[:, None], seq["normalized"][:, [0, 3, 4, 1, 2, 5]], seq["normalized"]))
    np.testing.assert_allclose(asymmetry_features(sw, parts, circle.orientation_shift, ("hip", "knee"), 2.0)[0],
                               vals, atol=1e-9)
    # clipped at the scale; the short way round the circle (0.1 against mirror(0.2) = 2 pi - 0.2: 0.3 apart)
    seq, parts = _legs_seq(hip, np.pi - a, hip2, np.full(T, np.pi), circle)
    assert asymmetry_features(seq, parts, circle.orientation_shift, ("knee",), scale=0.05)[0].tolist() == [1.0]
    seq, parts = _legs_seq(hip, np.full(T, 0.1), hip2, np.full(T, 0.2), circle)
    np.testing.assert_allclose(asymmetry_features(seq, parts, circle.orientation_shift, ("knee",), 1.0)[0], [0.3])
    # a half skeleton has none; bad arguments are named
    half = {"normalized": seq["normalized"][:, :3], "velocity": seq["velocity"][:, :3]}
    v, n = asymmetry_features(half, parts[:3], circle.orientation_shift)
    assert n == [] and v.shape == (0,)
    with pytest.raises(ValueError, match="toe"):
        asymmetry_features(seq, parts, 0.0, ("knee", "toe"))
    with pytest.raises(ValueError, match="scale"):
        asymmetry_features(seq, parts, 0.0, ("knee",), scale=0.0)


def test_build_qnts_appends_the_weighted_asymmetry_on_every_frame():
    from fqhma.fuzzy.circle import UnitCircle
    from fqhma.recognition.qnt import asymmetry_features, drop_lost, sequences_from_states

    parts = [("trunk", "orientation"), ("shoulder", "orientation"), ("shoulder2", "orientation"),
             ("hip", "orientation"), ("knee", "orientation"), ("hip2", "orientation"), ("knee2", "orientation"),
             ("K", "translation"), ("K2", "translation")]
    st = _random_states(parts, "skip", 11, 14)
    st = st.assign(lost=st["frame"].isin([2, 3]))
    kw = dict(r=16, s=12, kappa0=5.0, m=6, normalization="resample", angular_velocity_mode="mean",
              orientation_offset=0.5, lost_frames="drop")
    _, X0, n0 = build_qnts(st, **kw)
    kw1 = dict(asymmetry_weight=2.0, asymmetry_joints=("knee", "hip"), asymmetry_scale=4.0)  # (random angles: no clip)
    _, X1, n1 = build_qnts(st, **kw1, **kw)
    assert n1 == n0 + ["knee.asymmetry", "hip.asymmetry"]
    np.testing.assert_array_equal(X1[..., :len(n0)], X0)
    shift = UnitCircle(orientation_offset=0.5).orientation_shift
    _, seqs, ps = sequences_from_states(st)
    want = 2.0 * asymmetry_features(drop_lost(seqs[0]), ps, shift, ("knee", "hip"), 4.0)[0]  # the lost frames left out
    assert 0 < want.min() and want.max() < 2.0
    assert not np.allclose(want, 2.0 * asymmetry_features(seqs[0], ps, shift, ("knee", "hip"), 4.0)[0])
    np.testing.assert_allclose(X1[0, :, len(n0):], np.tile(want, (6, 1)), rtol=1e-6)
    # it does not depend on how the sides are ordered
    for sides in ("canonical", "sorted"):
        _, Xs, ns = build_qnts(st, sides=sides, **kw1, **kw)
        np.testing.assert_allclose(Xs[..., len(n0):], X1[..., len(n0):], rtol=1e-6)
    with pytest.raises(ValueError, match="asymmetry_weight"):
        build_qnts(st, asymmetry_weight=-1.0, **kw)


def _one_joint_states(states_by_sequence, r=16, kappa0=5.0):
    """A states table of one-frame-per-step sequences of a shoulder (orientation) and a wrist (translation):
    ``states_by_sequence``: sequence_id -> the shoulder's orientation states (1-based), one per frame."""
    qs = quantity_space(r, kappa0)
    rows = []
    for sid, states in states_by_sequence.items():
        for f, st in enumerate(states):
            x = float(qs.params[st - 1, :2].mean())  # the middle of the state's core
            for p, c, v in (("shoulder", "orientation", x), ("W", "translation", 0.5)):
                rows.append(dict(sequence_id=sid, subject=sid, activity="wave1", environment="A", frame=f, part=p,
                                 component=c, normalized=v, velocity=0.0, hip_speed=0.0))
    return pd.DataFrame(rows)


@pytest.mark.parametrize("normalization", ["resample", "shift"])
def test_one_states_step_across_the_cut_costs_one_state(normalization):
    """On the circle states r and 1 are neighbours: a template one state away across the cut is as near
    as one a state away anywhere else (1 / r), and k states cost the chord of k steps the short way."""
    r, m = 16, 6
    seqs = {"a16": [16] * m, "b1": [1] * m, "c5": [5] * m, "d6": [6] * m, "e2": [2] * m, "f9": [9] * m}
    kw = dict(r=r, s=12, kappa0=5.0, m=m, normalization=normalization, velocity=False)
    ids, X, names = build_qnts(_one_joint_states(seqs, r), orientation_distance="circular", **kw)
    assert names == ["shoulder.orientation.cos", "shoulder.orientation.sin", "W.translation"]
    clf = QNTClassifier(shift=normalization == "shift").fit(X, ids["sequence_id"])
    D = pd.DataFrame(clf.distances(X), index=ids["sequence_id"], columns=clf.classes_[clf.template_codes_])
    step = np.sqrt(m) / r  # one state on each of m frames
    np.testing.assert_allclose(D.loc["a16", "b1"], step, rtol=1e-6)
    np.testing.assert_allclose(D.loc["c5", "d6"], step, rtol=1e-6)
    np.testing.assert_allclose(D.loc["a16", "e2"], np.sqrt(m) * np.sin(2 * np.pi / r) / (r * np.sin(np.pi / r)), rtol=1e-6)
    # the farthest state is r/2 steps away, not r - 1
    assert D.loc["b1", "f9"] == pytest.approx(D.to_numpy().max())
    # linear positions: the step across the cut costs r - 1 states
    ids, Xl, _ = build_qnts(_one_joint_states(seqs, r), orientation_distance="linear", **kw)
    Dl = pd.DataFrame(QNTClassifier().fit(Xl, ids["sequence_id"]).distances(Xl), index=ids["sequence_id"],
                      columns=ids["sequence_id"])
    np.testing.assert_allclose(Dl.loc["a16", "b1"], (r - 1) * step, rtol=1e-6)
    np.testing.assert_allclose(Dl.loc["c5", "d6"], step, rtol=1e-6)
    with pytest.raises(ValueError, match="orientation_distance"):
        build_qnts(_one_joint_states(seqs, r), orientation_distance="chord", **kw)
