"""fqhma.tracking.filter and stages.track: resampling, tracking rendered walks with known angles, errors."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from fqhma.tracking import likelihood as lk
from fqhma import skeleton as sk
from fqhma.evaluation.accuracy import tracking_errors
from fqhma.tracking import filter as tr

H, W = 144, 180
FULL = sk.get_skeleton("full")


def walk_truth(T, height=80.0, speed=1.0, period=24, x0=60.0):
    """A walking-like pose trajectory (sinusoids), its silhouettes (own rasteriser) and truth table."""
    t = np.arange(T)
    w = 2 * np.pi / period
    a = {"trunk": np.pi + 0.04 * np.sin(2 * w * t),
         "shoulder": np.pi / 2 + 0.35 * np.sin(w * t + np.pi), "elbow": np.pi + 0.3 + 0.2 * np.sin(w * t),
         "hip": np.pi + 0.4 * np.sin(w * t), "knee": np.pi - 0.35 - 0.3 * np.sin(w * t + 1.2),
         "shoulder2": sk.mirror_angle("shoulder", np.pi / 2 + 0.35 * np.sin(w * t)),
         "elbow2": sk.mirror_angle("elbow", np.pi + 0.3 + 0.2 * np.sin(w * t + np.pi)),
         "hip2": sk.mirror_angle("hip", np.pi + 0.4 * np.sin(w * t + np.pi)),
         "knee2": sk.mirror_angle("knee", np.pi - 0.35 - 0.3 * np.sin(w * t + np.pi + 1.2))}
    tx = x0 + speed * t
    ty = np.full(T, 0.5 * H) + 0.02 * height * np.sin(2 * w * t)
    L, R = lk.body_dimensions(height)
    caps = lk.particle_capsules(a, tx, ty, L, R, FULL)
    masks = np.stack([lk.rasterize(c, (H, W)) for c in caps])
    df = pd.DataFrame({"sequence_id": "walk", "frame": t.astype(np.int32), "tx": tx, "ty": ty,
                       **{j: sk.wrap(a[j]) for j in FULL.joints}})
    for k, v in sk.forward(a, L).items():
        im = sk.to_image(v, tx, ty)
        df[f"{k}_x"], df[f"{k}_y"] = im[:, 0], im[:, 1]
    return masks, df


@pytest.fixture(scope="module")
def walk():
    return walk_truth(48)


def test_effective_sample_size():
    assert tr.effective_sample_size(np.ones(50)) == pytest.approx(50)
    assert tr.effective_sample_size(np.eye(1, 50)[0]) == pytest.approx(1)
    assert tr.effective_sample_size(np.r_[np.ones(10), np.zeros(10)]) == pytest.approx(10)


# --- tracking ----------------------------------------------------------------------------------


def _params(**kw):
    base = dict(particles=300, skeleton="full", partitioned=False,
                init=tr.InitParams(samples=1500, rounds=5, keep=40, sweeps=2, grid=36))
    base.update(kw)
    return tr.TrackerParams(**base)


@pytest.fixture(scope="module")
def walk_track(walk):
    masks, _ = walk
    out = tr.track_sequence(masks, _params(), 3)
    df = pd.DataFrame(out)
    df["sequence_id"] = "walk"
    return df


def test_track_recovers_position_and_legs(walk, walk_track):
    _, truth = walk
    df = walk_track
    assert set(df.columns) - {"sequence_id"} == set(tr.track_columns("full"))
    assert not df.select_dtypes("number").isna().any().any()
    assert np.abs(df.tx - truth.tx).mean() < 3.0 and np.abs(df.ty - truth.ty).mean() < 3.0
    e = tracking_errors(truth, df, "full")
    assert e["n_frames"] == len(truth)
    assert e["angle_error_deg"]["trunk"] < 5.0
    for j in ("hip", "hip2"):
        assert e["angle_error_deg"][j] < 8.0, e["angle_error_deg"]
    legs = np.mean([e["angle_error_deg"][j] for j in ("hip", "knee", "hip2", "knee2")])
    assert legs < 10.0, e["angle_error_deg"]
    assert e["landmark_error_px"] < 6.0
    assert df.iou.mean() > 0.8 and not df.lost.any()
    # the estimated body height is near the truth's 80 px
    assert abs(df.len_trunk.iloc[0] / sk.PROPORTIONS["trunk"] - 80.0) < 10.0
    assert ((df.ess >= 1 - 1e-9) & (df.ess <= 300 + 1e-9)).all()


def jack_truth(T, height=80.0, period=24):
    """Both arms of a jumping jack seen from the front, rising out to the side and up over the head,
    and back down the same way; each arm rises on the side where its shoulder angle goes through 0
    (fqhma.skeleton's cut: the arm held out level on that side)."""
    t = np.arange(T)
    u = 0.5 * np.pi * (1 - np.cos(2 * np.pi * t / period))  # 0 (hanging) .. pi (straight up) .. 0
    s = np.pi / 2 - u  # (mirror images: both sides' shoulder angles are equal)
    a = {"trunk": np.full(T, np.pi), "shoulder": s, "elbow": np.full(T, np.pi), "shoulder2": s,
         "elbow2": np.full(T, np.pi), "hip": np.pi + 0.15 * np.sin(u), "knee": np.full(T, np.pi),
         "hip2": np.pi + 0.15 * np.sin(u), "knee2": np.full(T, np.pi)}
    tx, ty = np.full(T, 90.0), np.full(T, 0.5 * H)
    L, R = lk.body_dimensions(height)
    masks = np.stack([lk.rasterize(c, (H, W)) for c in lk.particle_capsules(a, tx, ty, L, R, FULL)])
    df = pd.DataFrame({"sequence_id": "jack", "frame": t.astype(np.int32), "tx": tx, "ty": ty,
                       **{j: sk.wrap(a[j]) for j in FULL.joints}})
    for k, v in sk.forward(a, L).items():
        im = sk.to_image(v, tx, ty)
        df[f"{k}_x"], df[f"{k}_y"] = im[:, 0], im[:, 1]
    return masks, df


def test_arms_of_a_jack_come_down_the_side_they_went_up():
    """With the shoulders' stop straight up (``shoulder_stop: up``) the arms rise out to either side
    and come down as they went up; with the stop out level on one side (the default) an arm rising
    on that side has to jump it, and the arms, overlapping above the head, change sides there
    (shoulders 30+ deg off)."""
    masks, truth = jack_truth(48)
    err = {}
    # (the thin parts' term off: with it the arms of this jack, overlapping above the head, change
    # sides there with either stop, 33-35 deg off; the shoulders' stop is what is tested here)
    for stop in ("up", "level"):
        out = tr.track_sequence(masks, _params(shoulder_stop=stop, likelihood=lk.LikelihoodParams(w_thin=0.0)), 3)
        df = pd.DataFrame(out).assign(sequence_id="jack")
        assert df[["shoulder", "shoulder2"]].apply(lambda c: c.between(0, 2 * np.pi)).all().all()
        err[stop] = tracking_errors(truth, df, "full")["angle_error_deg"]
    assert max(err["up"]["shoulder"], err["up"]["shoulder2"]) < 12.0, err["up"]
    assert min(err["level"]["shoulder"], err["level"]["shoulder2"]) > 20.0, err["level"]
    with pytest.raises(ValueError, match="shoulder_stop"):
        tr.TrackerParams(shoulder_stop="down")
    with pytest.raises(ValueError, match="smooth_wrap"):
        tr.TrackerParams(smooth_wrap="circular")


def test_plain_condensation_tracks(walk):
    masks, truth = walk
    out = tr.track_sequence(masks[:30], _params(refine=0), 4)
    df = pd.DataFrame(out)
    df["sequence_id"] = "walk"
    t = truth.iloc[:30]
    assert np.abs(df.tx - t.tx).mean() < 3.0 and np.abs(df.ty - t.ty).mean() < 3.0
    assert df.iou.mean() > 0.7
    e = tracking_errors(t, df, "full")
    assert e["angle_error_deg"]["trunk"] < 6.0 and e["landmark_error_px"] < 9.0


def test_partitioned_sampling_tracks(walk):
    masks, truth = walk
    out = tr.track_sequence(masks[:30], _params(partitioned=True, refine=0), 4)
    df = pd.DataFrame(out)
    df["sequence_id"] = "walk"
    t = truth.iloc[:30]
    assert np.abs(df.tx - t.tx).mean() < 3.0 and np.abs(df.ty - t.ty).mean() < 3.0
    assert df.iou.mean() > 0.65 and np.isfinite(df.select_dtypes("number")).all().all()
    e = tracking_errors(t, df, "full")
    assert e["angle_error_deg"]["trunk"] < 6.0 and e["landmark_error_px"] < 12.0


def test_track_is_deterministic_per_seed(walk):
    masks = walk[0][:12]
    p = _params(particles=100, init=tr.InitParams(samples=300, rounds=2, keep=20, sweeps=1, grid=12))
    a = tr.track_sequence(masks, p, np.random.SeedSequence(9))
    b = tr.track_sequence(masks, p, np.random.SeedSequence(9))
    c = tr.track_sequence(masks, p, np.random.SeedSequence(10))
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
    assert not np.array_equal(a["hip"], c["hip"])


def test_empty_frames_coast_and_are_flagged(walk):
    masks = walk[0][:20].copy()
    masks[8:12] = False
    p = _params(particles=100, init=tr.InitParams(samples=300, rounds=2, keep=20, sweeps=1, grid=12))
    out = tr.track_sequence(masks, p, 0)
    assert out["lost"][8:12].all()
    assert np.allclose(out["ess"][8:12], 100)  # no observation: weights stay uniform
    for k, v in out.items():
        assert np.isfinite(np.asarray(v, float)).all(), k
    # coasting keeps the body near its last position
    assert abs(out["tx"][11] - out["tx"][7]) < 15
    all_empty = tr.track_sequence(np.zeros((5, H, W), bool), p, 0)
    assert all_empty["lost"].all() and np.isfinite(all_empty["tx"]).all()


def test_manual_pose_and_limits(walk):
    masks, truth = walk
    r = truth.iloc[0]
    pose = {"tx": r.tx, "ty": r.ty, "height": 80.0, **{j: r[j] for j in FULL.joints}}
    p = _params(particles=150, init=tr.InitParams(pose=pose, spread=0.0))
    out = tr.track_sequence(masks[:6], p, 1)
    assert abs(out["hip"][0] - r.hip) < 0.1 and abs(out["tx"][0] - r.tx) < 2.0
    with pytest.raises(ValueError, match="lacks"):
        tr.track_sequence(masks[:2], _params(init=tr.InitParams(pose={"tx": 1.0})), 0)
    lim = {"knee": (np.pi - 0.05, np.pi + 0.05)}
    out = tr.track_sequence(masks[:6], _params(particles=100, limits=lim,
                                              init=tr.InitParams(pose=pose, spread=0.0)), 1)
    assert (np.abs(out["knee"] - np.pi) <= 0.05 + 1e-12).all()
    with pytest.raises(ValueError, match="limits"):
        tr.track_sequence(masks[:2], _params(limits={"knee": (3.0, 2.0)}), 0)


def test_params_validation():
    with pytest.raises(ValueError, match="particles"):
        tr.TrackerParams(particles=0)
    with pytest.raises(ValueError, match="skeleton"):
        tr.TrackerParams(skeleton="quarter")
    with pytest.raises(ValueError, match="noise"):
        tr.NoiseParams(angle=-1.0)
    with pytest.raises(ValueError, match="unknown"):
        tr.TrackerParams.from_dict({"particles": 5, "colour": 1})
    with pytest.raises(ValueError, match="refine_by"):
        tr.TrackerParams(refine_by="joint")
    with pytest.raises(ValueError, match="prior.knee"):
        tr.PriorParams(knee=4.0)
    with pytest.raises(ValueError, match="prior.scale"):
        tr.PriorParams(scale=0.0)
    with pytest.raises(ValueError, match=r"tracking\.prior\.ankle. is unknown: the keys of tracking\.prior are hip, knee"):
        tr.TrackerParams.from_dict({"prior": {"ankle": 1.0}})
    p = tr.TrackerParams.from_dict({"particles": 5, "noise": {"angle": 0.2}, "init": {"samples": 9}})
    assert p.noise.angle == 0.2 and p.init.samples == 9
    for bad in [dict(scale="zoom"), dict(scale_window=4), dict(scale_rate=-0.1), dict(scale_range=0.5)]:
        with pytest.raises(ValueError, match=list(bad)[0]):
            tr.TrackerParams(**bad)
    with pytest.raises(ValueError, match="off_image"):
        lk.LikelihoodParams(off_image="outside")


# --- errors against the truth --------------------------------------------------------------------


def test_schema_metadata():
    s = tr.tracks_schema("half")
    assert {b"units", b"angle_convention", b"skeleton"} <= set(s.metadata)
    assert s.field("frame").type == "int32" and s.field("lost").type == "bool"
    assert "shoulder2" not in s.names and "W_x" in s.names and "Hd_y" in s.names


@pytest.mark.parametrize("sweep", [tr.local_sweeps, tr.limb_sweeps])
def test_local_sweeps_climb_towards_the_truth(walk, sweep):
    masks, truth = walk
    r = truth.iloc[5]
    x_true = np.array([r.tx, r.ty] + [r[j] for j in FULL.joints])
    model = tr.BodyModel(FULL, 80.0, tr.TrackerParams())
    frame = lk.prepare_frame(masks[5], model.params.likelihood.edge_clip)
    rng = np.random.default_rng(0)
    x0 = x_true + np.r_[rng.normal(0, 1.5, 2), rng.normal(0, 0.12, FULL.n_joints)]
    x1 = sweep(x0, model, frame, 4)
    l0, l1, lt = (model.loglik(v[None], frame)[0] for v in (x0, x1, x_true))
    assert l0 < l1 <= lt + 1e-9  # better than the start, never past the exact pose
    legs = [2 + FULL.joint_index(j) for j in ("hip", "knee", "hip2", "knee2")]
    assert np.abs(x1[legs] - x_true[legs]).mean() < np.abs(x0[legs] - x_true[legs]).mean()
    assert np.abs(x1[:2] - x_true[:2]).mean() < 1.0


def test_limb_search_returns_the_stats_and_score_of_its_state(walk):
    masks, truth = walk
    r = truth.iloc[7]
    x_true = np.array([r.tx, r.ty] + [r[j] for j in FULL.joints])
    model = tr.BodyModel(FULL, 80.0, tr.TrackerParams())
    frame = lk.prepare_frame(masks[7], model.params.likelihood.edge_clip)
    x0 = x_true + np.random.default_rng(3).normal(0, 0.1, x_true.size)
    for sweeps in (0, 1, 3):
        x, st, score = tr.limb_search(x0, model, frame, sweeps)
        # the same numbers as scoring the returned state on its own, to the bit
        np.testing.assert_array_equal(st, model.stats(x[None], frame)[0])
        assert score == model.loglik(x[None], frame)[0]
        np.testing.assert_array_equal(x, tr.limb_sweeps(x0, model, frame, sweeps))
    np.testing.assert_array_equal(tr.limb_sweeps(x0, model, frame, 0), x0)
    # s rounds are s single rounds in a row (the search stops early only when nothing moved)
    for start in (x0, x_true + np.random.default_rng(4).normal(0, 0.2, x_true.size)):
        x = start
        for _ in range(6):
            x = tr.limb_search(x, model, frame, 1)[0]
        np.testing.assert_array_equal(tr.limb_search(start, model, frame, 6)[0], x)


def test_one_round_of_limb_search_is_its_definition(walk):
    # one round, written out: every candidate of the plan scored, each block's best (the first of
    # equal scores) combined; the round keeps the combination if it beats the best candidate
    masks, truth = walk
    model = tr.BodyModel(FULL, 80.0, tr.TrackerParams())
    for t, seed in ((7, 1), (12, 2), (20, 3), (25, 4)):
        r = truth.iloc[t]
        x0 = np.array([r.tx, r.ty] + [r[j] for j in FULL.joints])
        x0 = model.clip(x0 + np.random.default_rng(seed).normal(0, 0.15, x0.size))
        frame = lk.prepare_frame(masks[t], model.params.likelihood.edge_clip)
        dims, off, start, bdims = tr._limb_plan(model, 5, 0.15, (0.04, 0.1))
        X = np.repeat(x0[None], len(dims), axis=0)
        for c in range(2):
            sel = dims[:, c] >= 0
            X[sel, dims[sel, c]] = x0[dims[sel, c]] + off[sel, c]
        X = np.clip(X, model.lo, model.hi)
        ll = model.loglik(X, frame)
        comb = x0.copy()
        for b in range(len(bdims)):
            k = start[b] + int(np.argmax(ll[start[b]:start[b + 1]]))
            comb[bdims[b][bdims[b] >= 0]] = X[k, bdims[b][bdims[b] >= 0]]
        comb = np.clip(comb, model.lo, model.hi)
        k = int(np.argmax(ll))
        want = comb if model.loglik(comb[None], frame)[0] > ll[k] else X[k]
        np.testing.assert_array_equal(tr.limb_search(x0, model, frame, 1)[0], want)


def test_clip_is_np_clip():
    model = tr.BodyModel(FULL, 80.0, tr.TrackerParams())
    rng = np.random.default_rng(0)
    X = rng.normal(np.pi, 4.0, (50, model.dim))
    X[0, 3], X[1, 4], X[2, 5] = np.nan, -0.0, np.inf
    X[3] = model.lo
    np.testing.assert_array_equal(model.clip(X), np.clip(X, model.lo, model.hi))
    np.testing.assert_array_equal(model.clip(X[7]), np.clip(X[7], model.lo, model.hi))
    assert np.signbit(model.clip(X)[1, 4]) == np.signbit(np.clip(X, model.lo, model.hi)[1, 4])


def test_state_capsules_are_those_of_the_state_asked():
    model = tr.BodyModel(FULL, 80.0, tr.TrackerParams())
    rng = np.random.default_rng(1)
    x1, x2 = (np.r_[60.0, 70.0, rng.uniform(1, 5, model.dim - 2)] for _ in range(2))
    for x in (x1, x2, x2, x1):
        caps = model.state_capsules(x)
        np.testing.assert_array_equal(caps, model.capsules(x[None])[0])
        assert not caps.flags.writeable
    y = x1.copy()
    model.state_capsules(y)
    y[4] += 0.5  # the same array, changed: its capsules anew
    np.testing.assert_array_equal(model.state_capsules(y), model.capsules(y[None])[0])


def test_wide_noise_multiplies_one_part_of_a_fraction_of_the_particles():
    noise = tr.NoiseParams(wide_fraction=0.3, wide_factor=4.0)
    parts = np.array([0, 0, 1, 1, 2, 3, 3])
    part = tr.wide_noise_parts(2000, parts, noise, np.random.default_rng(0))
    assert set(np.unique(part)) == {-1, 0, 1, 2, 3} and abs(np.mean(part >= 0) - 0.3) < 0.04
    rng = np.random.default_rng(1)
    nv, nx = rng.normal(size=(2, 2000, parts.size))
    want_v = nv * np.where(part[:, None] == parts[None, :], 4.0, 1.0)
    want_x = nx * np.where(part[:, None] == parts[None, :], 4.0, 1.0)
    tr.widen_noise(nv, nx, part, parts, 4.0)
    np.testing.assert_array_equal(nv, want_v)
    np.testing.assert_array_equal(nx, want_x)


def test_centroid_velocity_is_the_median_motion_of_the_pixel_mean(walk):
    masks, _ = walk
    c = np.array([[np.mean(np.nonzero(m)[1]), np.mean(np.nonzero(m)[0])] for m in masks[:6]])
    np.testing.assert_array_equal(tr.centroid_velocity(masks, np.arange(6), 6),
                                  np.median(np.diff(c, axis=0), axis=0))
    assert (tr.centroid_velocity(masks, np.array([0, 2, 4]), 3) == 0).all()  # no consecutive frames


# --- pose prior ------------------------------------------------------------------------------


def test_log_prior_is_zero_inside_and_quadratic_outside_the_free_ranges():
    prior = tr.PriorParams(hip=1.0, knee=1.5, shoulder=None, elbow=None, scale=0.5, shoulder_tilt=0.0,
                           arm_exclusion=0.0)
    model = tr.BodyModel(FULL, 80.0, tr.TrackerParams(prior=prior))
    x = np.array([90.0, 72.0] + [np.pi] * FULL.n_joints)
    x[2 + FULL.joint_index("shoulder")] = 0.5 * np.pi
    X = np.repeat(x[None], 5, axis=0)
    ki, hi2, si = (2 + FULL.joint_index(j) for j in ("knee", "hip2", "shoulder"))
    X[1, ki] = np.pi - 1.4                     # inside: free
    X[2, ki] = np.pi + 1.5 + 0.25              # excess 0.25 rad = half a scale: 0.25 nats
    X[3, hi2] = sk.wrap(np.pi - 1.0 - 1.0)     # excess 1 rad = 2 scales: 4 nats (across no cut)
    X[4, si] = 1.5 * np.pi                     # shoulder has no prior: free anywhere
    np.testing.assert_allclose(model.log_prior(X), [0.0, 0.0, -0.25, -4.0, 0.0], atol=1e-12)
    # the posterior score adds it to the likelihood, which it leaves unchanged
    frame = lk.prepare_frame(lk.rasterize(model.capsules(X[:1])[0], (H, W)), 8.0)
    off = tr.BodyModel(FULL, 80.0, tr.TrackerParams(prior=tr.PriorParams(hip=None, knee=None, elbow=None,
                                                                        shoulder_tilt=0.0, arm_exclusion=0.0)))
    np.testing.assert_allclose(model.loglik(X, frame) - off.loglik(X, frame), model.log_prior(X))


def test_log_prior_equals_its_numpy_formula():
    # joint by joint: -((max(|angle_difference(x, rest)| - free, 0) / scale)^2), summed in joint order
    rng = np.random.default_rng(6)
    X = rng.uniform(-3 * np.pi, 5 * np.pi, (3000, 2 + FULL.n_joints))
    X[:500] = np.round(X[:500] / (0.5 * np.pi)) * (0.5 * np.pi)  # on the cut and the rest angles
    X[500:1000] = np.nextafter(X[:500], np.inf)
    X[1000:1100] *= 1e7  # far outside [0, 2 pi)
    # and the shoulders' tilt: -tilt (1 - cos(angle_difference(x, rest))) / 2
    # (the arms' exclusion term off: test_arm_overlap_counts_raised_arms_on_one_another_only has it)
    for prior in (tr.PriorParams(shoulder_tilt=0.0, arm_exclusion=0.0), tr.PriorParams(arm_exclusion=0.0),
                  tr.PriorParams(hip=0.3, knee=0.0, shoulder=1.0, elbow=np.pi, scale=0.07, shoulder_tilt=2.0,
                                 arm_exclusion=0.0)):
        model = tr.BodyModel(FULL, 80.0, tr.TrackerParams(prior=prior))
        expected = np.zeros(len(X))
        for i, j in enumerate(FULL.joints):
            free = getattr(prior, j.rstrip("2"), None)  # (the trunk has none)
            if free is not None:
                rest = tr._PRIOR_REST[j.rstrip("2")]
                excess = np.maximum(np.abs(sk.angle_difference(X[:, 2 + i], rest)) - free, 0.0)
                expected -= (excess / prior.scale) ** 2
            if j.rstrip("2") == "shoulder" and prior.shoulder_tilt:
                d = sk.angle_difference(X[:, 2 + i], 0.5 * np.pi)
                expected -= prior.shoulder_tilt * 0.5 * (1.0 - np.cos(d))
        if prior.shoulder_tilt:  # (cosines: numba's and numpy's may differ in the last bit)
            np.testing.assert_allclose(model.log_prior(X), expected, rtol=1e-13, atol=1e-13)
        else:
            np.testing.assert_array_equal(model.log_prior(X), expected)
        np.testing.assert_array_equal(model.log_prior(X[::7, :]), model.log_prior(X)[::7])  # strided rows


def test_stats_and_score_draws_once_what_stats_and_score_give(walk, monkeypatch):
    """One drawing of the capsules serves the likelihood and the arms' exclusion: the same numbers, bit
    for bit, as :meth:`stats` then :meth:`score`, and the capsules are drawn once, not twice."""
    masks, truth = walk
    frame = lk.prepare_frame(masks[5], 8.0)
    rng = np.random.default_rng(3)
    x = np.array([truth.tx[5], truth.ty[5]] + [truth[j][5] for j in FULL.joints])
    X = x + rng.normal(0, 0.6, (300, 2 + FULL.n_joints)) * np.r_[5.0, 5.0, np.ones(FULL.n_joints)]
    X[:100, 2 + FULL.joint_index("shoulder")] = 1.5 * np.pi  # raised arms, some on one another
    X[:100, 2 + FULL.joint_index("shoulder2")] = sk.mirror_angle("shoulder", 1.5 * np.pi) + rng.normal(0, 0.2, 100)
    model = tr.BodyModel(FULL, 80.0, tr.TrackerParams(prior=tr.PriorParams(arm_exclusion=2.0)))
    stats = model.stats(X, frame)
    ll = model.score(stats, X, frame)
    assert np.ptp(model.log_prior(X)[:100]) > 0.1  # the exclusion term is at work
    drawn = []
    orig = model.capsules
    monkeypatch.setattr(model, "capsules", lambda Y: drawn.append(len(Y)) or orig(Y))
    st2, ll2 = model.stats_and_score(X, frame)
    assert drawn == [len(X)]
    np.testing.assert_array_equal(st2, stats)
    np.testing.assert_array_equal(ll2, ll)
    np.testing.assert_array_equal(model.loglik(X, frame), ll)
    np.testing.assert_array_equal(model.log_prior(X, orig(X)), model.log_prior(X))


def _arm_overlap_oracle(model, X, n=4001):
    """arm_overlap by its definition from the forward kinematics' landmarks (not the capsules), with
    each distance to a segment the least over ``n`` points along it."""
    L = model.landmarks_image(X)
    S, Hp = L["S"], L["H"]
    up = S - Hp  # along the trunk, towards the head
    arms = [((S, L["E"], model.radii["upper_arm"]), (L["E"], L["W"], model.radii["forearm"])),
            ((S, L["E2"], model.radii["upper_arm"]), (L["E2"], L["W2"], model.radii["forearm"]))]
    t = np.linspace(0.0, 1.0, n)[None, :, None]
    total = np.zeros(len(X))
    for me, other in ((arms[0], arms[1]), (arms[1], arms[0])):
        for (a, b, r), us in zip(me, ([0.5, 0.75, 1.0], [0.25, 0.5, 0.75, 1.0])):
            for u in us:
                p = a + u * (b - a)
                above = np.einsum("ij,ij->i", p - S, up) > 0
                best = np.zeros(len(X))
                for oa, ob, orad in other:
                    line = oa[:, None] + t * (ob - oa)[:, None]
                    d = np.linalg.norm(line - p[:, None], axis=2).min(axis=1)
                    best = np.maximum(best, 1.0 - d / (r + orad))
                total += np.where(above, best, 0.0)
    return total / 14.0


def test_arm_overlap_against_its_definition():
    model = tr.BodyModel(FULL, 80.0, tr.TrackerParams())
    rng = np.random.default_rng(11)
    X = np.repeat(np.array([[90.0, 72.0] + [np.pi] * FULL.n_joints]), 400, axis=0)
    si, ei, s2, e2 = (2 + FULL.joint_index(j) for j in ("shoulder", "elbow", "shoulder2", "elbow2"))
    X[:, 2] = np.pi + rng.uniform(-0.4, 0.4, len(X))  # trunk (pi: upright)
    X[:, si] = rng.uniform(0.1, 2 * np.pi - 0.1, len(X))
    X[:, ei] = rng.uniform(0.45, 2 * np.pi - 0.45, len(X))
    # the other arm near the mirror of the first (on it, or close), or anywhere
    near = rng.random(len(X)) < 0.6
    X[:, s2] = np.where(near, sk.mirror_angle("shoulder", X[:, si]) + rng.normal(0, 0.15, len(X)),
                        rng.uniform(0.1, 2 * np.pi - 0.1, len(X)))
    X[:, e2] = np.where(near, sk.mirror_angle("elbow", X[:, ei]) + rng.normal(0, 0.15, len(X)),
                        rng.uniform(0.45, 2 * np.pi - 0.45, len(X)))
    got = tr.arm_overlap(model.capsules(X), FULL)
    np.testing.assert_allclose(got, _arm_overlap_oracle(model, X), atol=2e-3)
    assert 0.0 <= got.min() and got.max() <= 1.0 and (got > 0.3).sum() > 40 and (got == 0).sum() > 40


def test_arm_overlap_counts_raised_arms_on_one_another_only():
    model = tr.BodyModel(FULL, 80.0, tr.TrackerParams())
    si, ei, s2, e2 = (2 + FULL.joint_index(j) for j in ("shoulder", "elbow", "shoulder2", "elbow2"))
    x = np.array([90.0, 72.0] + [np.pi] * FULL.n_joints)
    X = np.repeat(x[None], 4, axis=0)  # upright (trunk pi)
    X[0, si], X[0, ei] = 1.5 * np.pi, np.pi           # an arm straight up ...
    X[0, s2], X[0, e2] = sk.mirror_angle("shoulder", 1.5 * np.pi), np.pi  # ... and the other on it
    X[1, si] = X[1, s2] = 0.5 * np.pi                 # both hanging, one on the other (a side view)
    X[2, si] = X[2, s2] = 1.5 * np.pi - 0.8           # both raised, apart (a jumping jack)
    X[3, si], X[3, s2] = 1.5 * np.pi - 0.8, 0.5 * np.pi  # one raised, one hanging (a one-hand wave)
    np.testing.assert_allclose(tr.arm_overlap(model.capsules(X), FULL), [1.0, 0.0, 0.0, 0.0], atol=1e-12)
    half = tr.BodyModel(sk.get_skeleton("half"), 80.0, tr.TrackerParams())
    hx = np.array([[90.0, 72.0, 0.0, 1.5 * np.pi, np.pi, np.pi, np.pi]])
    np.testing.assert_array_equal(tr.arm_overlap(half.capsules(hx), half.skeleton), [0.0])
    # the prior charges arm_exclusion nats for it, and nothing else changes
    on = tr.BodyModel(FULL, 80.0, tr.TrackerParams(prior=tr.PriorParams(arm_exclusion=2.5)))
    off = tr.BodyModel(FULL, 80.0, tr.TrackerParams(prior=tr.PriorParams(arm_exclusion=0.0)))
    np.testing.assert_allclose(on.log_prior(X) - off.log_prior(X), [-2.5, 0.0, 0.0, 0.0], atol=1e-12)
    with pytest.raises(ValueError, match="arm_exclusion"):
        tr.PriorParams(arm_exclusion=-1.0)


def test_arm_exclusion_tells_a_hidden_hanging_arm_from_one_on_the_raised_arm():
    # a one-hand wave whose hanging arm the trunk hides: the silhouette is the same whether the model's
    # second arm hangs behind the trunk or lies on the raised arm; the exclusion term tells them apart
    J = {j: 2 + FULL.joint_index(j) for j in FULL.joints}
    x = np.array([90.0, 90.0] + [np.pi] * FULL.n_joints)
    x[J["shoulder"]], x[J["elbow"]] = 1.5 * np.pi - 0.6, np.pi - 0.5
    x[J["shoulder2"]] = 0.5 * np.pi
    on = x.copy()
    on[J["shoulder2"]], on[J["elbow2"]] = sk.mirror_angle("shoulder", x[J["shoulder"]]), sk.mirror_angle("elbow", x[J["elbow"]])
    X = np.stack([x, on])
    gaps = {}
    for a in (0.0, 1.0, 3.0):
        model = tr.BodyModel(FULL, 80.0, tr.TrackerParams(prior=tr.PriorParams(arm_exclusion=a)))
        caps = model.capsules(X)
        frame = lk.prepare_frame(lk.rasterize(caps[0], (H, W)), 8.0)
        # the premise: the hidden arm adds no pixel, and the silhouette likelihoods are equal
        assert (lk.rasterize(caps[0], (H, W)) == lk.rasterize(np.delete(caps[0], [5, 6], axis=0), (H, W))).all()
        ll = lk.log_likelihood(caps, frame, model.params.likelihood)
        assert ll[0] == ll[1]
        score = model.loglik(X, frame)
        gaps[a] = score[0] - score[1]
    assert gaps[1.0] - gaps[0.0] == pytest.approx(1.0, abs=1e-12)
    assert gaps[3.0] - gaps[0.0] == pytest.approx(3.0, abs=1e-12)


def test_shoulder_tilt_prefers_a_hanging_arm_by_at_most_the_tilt():
    prior = tr.PriorParams(hip=None, knee=None, elbow=None, shoulder=None, shoulder_tilt=0.4)
    model = tr.BodyModel(FULL, 80.0, tr.TrackerParams(prior=prior))
    x = np.array([90.0, 72.0] + [np.pi] * FULL.n_joints)
    X = np.repeat(x[None], 4, axis=0)
    si, s2 = 2 + FULL.joint_index("shoulder"), 2 + FULL.joint_index("shoulder2")
    X[:, s2] = 0.5 * np.pi                          # the other arm hangs: no cost
    X[:, si] = [0.5 * np.pi, np.pi, 1.5 * np.pi, 0.5 * np.pi + 2 * np.pi]  # down, lateral, up, down
    np.testing.assert_allclose(model.log_prior(X), [0.0, -0.2, -0.4, 0.0], atol=1e-12)
    with pytest.raises(ValueError, match="shoulder_tilt"):
        tr.PriorParams(shoulder_tilt=-0.1)


def test_body_entering_the_view_starts_where_whole_and_is_followed_backwards(walk):
    """A walk whose first frames show the body cut by the image border: the height comes from the
    whole frames (not the cut ones), and the frames before the start are tracked backwards."""
    masks, truth = walk
    shift = 60  # the body's left part is beyond the left border in the first frames
    cut = np.zeros_like(masks[:30])
    cut[:, :, : W - shift] = masks[:30, :, shift:]
    assert tr.touches_border(cut[0]) and not tr.touches_border(cut[-1])
    p = _params(particles=200, init=tr.InitParams(samples=600, rounds=3, keep=30, sweeps=1, grid=12))
    out = tr.track_sequence(cut, p, 0)
    height = out["len_thigh"][0] / sk.PROPORTIONS["thigh"]
    assert abs(height - 80.0) < 8.0                 # the whole body's 80 px, not the cut box
    first_whole = next(t for t in range(30) if not tr.touches_border(cut[t]))
    assert first_whole > 0
    tx_true = truth["tx"].to_numpy()[:30] - shift
    # the frames before the start follow the body out of view, backwards in time
    assert np.abs(out["tx"][:first_whole] - tx_true[:first_whole]).mean() < 4.0
    assert np.abs(out["tx"][first_whole:] - tx_true[first_whole:]).mean() < 3.0
    assert np.median(out["tx_vel"][:first_whole]) > 0.5  # velocities point forward in time (1 px/frame)
    for k, v in out.items():
        assert np.isfinite(np.asarray(v, float)).all(), k


# --- smoothing -------------------------------------------------------------------------------


def test_smoothing_keeps_quadratic_motion_and_its_velocity_and_removes_noise():
    """Savitzky-Golay of order 2 reproduces a quadratic trajectory exactly (and its derivative); on a
    noisy one it lowers the error."""
    model = tr.BodyModel(FULL, 80.0, tr.TrackerParams())
    T = 40
    t = np.arange(T, dtype=float)
    est = np.empty((T, model.dim))
    est[:, 0], est[:, 1] = 30 + 1.5 * t, 72 - 0.01 * t ** 2
    for d in range(2, model.dim):
        lo, hi = model.lo[d], model.hi[d]
        est[:, d] = 0.5 * (lo + hi) + 0.0005 * (hi - lo) * (t - 20) ** 2
    fit, vel = tr.smooth_estimates(est, model, 7, 2)
    np.testing.assert_allclose(fit, est, atol=1e-9)
    np.testing.assert_allclose(vel[:, 0], 1.5, atol=1e-9)
    np.testing.assert_allclose(vel[:, 1], -0.02 * t, atol=1e-9)
    rng = np.random.default_rng(0)
    noisy = est + rng.normal(0, 0.03, est.shape)
    sm, _ = tr.smooth_estimates(noisy, model, 7, 2)
    assert np.abs(sm[:, 2:] - est[:, 2:]).mean() < 0.7 * np.abs(noisy[:, 2:] - est[:, 2:]).mean()


def test_smoothing_option_validation_and_effect(walk):
    with pytest.raises(ValueError, match="smooth"):
        tr.TrackerParams(smooth=4)
    with pytest.raises(ValueError, match="smooth_order"):
        tr.TrackerParams(smooth=5, smooth_order=5)
    masks, truth = walk
    p = dict(particles=100, init=tr.InitParams(samples=300, rounds=2, keep=20, sweeps=1, grid=12))
    raw = tr.track_sequence(masks[:24], _params(smooth=0, **p), 3)
    sm = tr.track_sequence(masks[:24], _params(smooth=7, **p), 3)
    assert not np.array_equal(raw["hip"], sm["hip"])
    # a smoothed track is smoother: smaller second differences of the leg angles
    for j in ("hip", "knee"):
        assert np.abs(np.diff(np.unwrap(sm[j]), 2)).mean() < np.abs(np.diff(np.unwrap(raw[j]), 2)).mean()


def test_smoothing_never_wraps_an_overshoot_to_the_other_limit_nor_unwraps_a_big_move():
    """A fast swing of an elbow (a joint whose cut is a physical stop) down to its lower limit
    overshoots in the fit: it must be held at that limit, not reappear at the upper one; a knee's move
    of more than pi goes through pi, its velocity has its sign."""
    model = tr.BodyModel(FULL, 80.0, tr.TrackerParams())
    ei, ki = 2 + FULL.joint_index("elbow"), 2 + FULL.joint_index("knee")
    est = np.tile(np.r_[50.0, 72.0, [np.pi] * FULL.n_joints], (15, 1))
    lo = model.lo[ei]
    est[:, ei] = [3.0] * 5 + [lo] * 5 + [3.0] * 5
    est[:, ki] = np.r_[[1.0] * 7, [5.0] * 8]
    from scipy.signal import savgol_filter

    # the fit does overshoot below 0: wrapping it would land at the top
    assert savgol_filter(est[:, ei], 7, 2, mode="interp").min() < 0
    fit, vel = tr.smooth_estimates(est, model, 7, 2)
    assert np.all(fit[:, ei] < 3.5) and fit[:, ei].min() == pytest.approx(lo)
    assert ((fit[:, ki] > 2.0) & (fit[:, ki] < 4.5)).any() and vel[6:9, ki].min() > 0  # through pi, rising
    assert tr.smoothing_window(5, 7, 2) == 5 and tr.smoothing_window(6, 7, 2) == 5
    assert tr.smoothing_window(3, 7, 2) == 3 and tr.smoothing_window(2, 7, 2) == 0


@pytest.mark.parametrize("stop, start", [("level", 5.5), ("up", 3.9)])
def test_smoothing_takes_a_shoulder_across_its_stop_the_short_way(stop, start):
    """With ``smooth_wrap: shoulders`` (the default) an upper arm moved across its stop (``level``:
    held out on one side, the shoulder angle going 5.9 -> 6.1 -> 0.2 -> 0.4 rad; ``up``: past the
    head, 4.5 -> 4.6 -> -1.5 rad), as the arm proposals can, is smoothed along that short way, not the
    long way round through the range (as with ``plain``: the arm swung to the other side), with a
    steady positive velocity; the fit stays within the limits."""
    model = tr.BodyModel(FULL, 80.0, tr.TrackerParams(shoulder_stop=stop))  # (smooth_wrap: the default)
    plain = tr.BodyModel(FULL, 80.0, tr.TrackerParams(shoulder_stop=stop, smooth_wrap="plain"))
    for j in ("shoulder", "shoulder2"):
        si = 2 + FULL.joint_index(j)
        T = 21
        est = np.tile(np.r_[50.0, 72.0, [np.pi] * FULL.n_joints], (T, 1))
        true = start + 0.1 * np.arange(T)  # crosses the stop near frame 8
        est[:, si] = tr.wrap_into_limits(true, model.lo[si], model.hi[si])  # what the filter can hold
        assert np.ptp(est[:, si]) > 5.0  # (a jump from one limit to the other)
        fit, vel = tr.smooth_estimates(est, model, 7, 2)
        err = np.abs(sk.angle_difference(fit[:, si], true))
        assert err.max() < 0.15, err.max()
        assert np.all((fit[:, si] >= model.lo[si]) & (fit[:, si] <= model.hi[si]))
        assert np.all(vel[:, si] > 0.05)
        fit, _ = tr.smooth_estimates(est, plain, 7, 2)
        assert np.abs(sk.angle_difference(fit[:, si], true)).max() > 1.0  # swung round the long way


def test_wrap_into_limits_moves_the_gap_to_the_nearer_limit():
    lo, hi = 0.1, 2 * np.pi - 0.1
    x = np.array([-0.02, 0.05, 2 * np.pi - 0.05, 2 * np.pi + 0.3, 3.0, -3.0])
    out = tr.wrap_into_limits(x, lo, hi)
    np.testing.assert_allclose(out, [hi, lo, hi, 0.3, 3.0, 2 * np.pi - 3.0])
    # a range across 0 (the shoulders' "up" stop): its angles stay below 0, its gap is near 3 pi / 2
    lo, hi = tr.SHOULDER_STOPS["up"]
    x = np.array([-0.3, 2 * np.pi - 0.3, 1.5 * np.pi - 0.05, 1.5 * np.pi + 0.05, 4.0, 10.0])
    np.testing.assert_allclose(tr.wrap_into_limits(x, lo, hi), [-0.3, -0.3, hi, lo, 4.0, 10.0 - 2 * np.pi])
    assert tr.range_cut(lo, hi) == pytest.approx(-0.5 * np.pi) and tr.range_cut(0.1, 2 * np.pi - 0.1) == 0.0


def test_no_frames_is_a_clear_error():
    with pytest.raises(ValueError, match="no frames"):
        tr.track_sequence(np.zeros((0, H, W), bool), _params(), 0)


# --- body height and arm proposals ----------------------------------------------------------------


def _render(model, x):
    return lk.rasterize(model.capsules(np.asarray(x, float)[None])[0], (H, W))


def _standing(model, tx=90.0, ty=80.0, shoulder=0.5 * np.pi, shoulder2=0.5 * np.pi):
    x = np.array([tx, ty] + [np.pi] * FULL.n_joints)
    x[2 + FULL.joint_index("shoulder")], x[2 + FULL.joint_index("shoulder2")] = shoulder, shoulder2
    return x


def test_head_top_skips_rows_narrower_than_the_run():
    m = np.zeros((10, 12), bool)
    m[2, 3] = True          # a hand: one pixel
    m[3, 2:5] = True        # three wide
    m[4:9, 1:8] = True      # seven wide
    assert [tr.head_top(m, w) for w in (1, 3, 4, 7)] == [2, 3, 4, 4]
    assert tr.head_top(m, 50) == 2  # no row wide enough: the top row


def test_sequence_height_ignores_arms_raised_above_the_head():
    """Standing frames, some with both arms straight up: the box height grows by the arms (about a
    fifth), the sequence height stays the body's (head top to sole)."""
    h = 80.0
    model = tr.BodyModel(FULL, h, tr.TrackerParams())
    down = [_render(model, _standing(model)) for _ in range(6)]
    up = [_render(model, _standing(model, shoulder=1.5 * np.pi, shoulder2=sk.mirror_angle("shoulder", 1.5 * np.pi)))
          for _ in range(4)]
    masks = np.stack(up[:2] + down + up[2:])
    frames = np.arange(len(masks))
    boxed = tr.estimate_height(masks, frames, 10)
    seq = tr.sequence_height(masks, frames)
    sole = model.radii["shank"]  # the shank's round end reaches below the ankle
    assert boxed > 1.15 * h
    assert abs(seq - (h + sole)) <= 1.5
    # empty frames (possible with min_area 0) are skipped; none with a pixel is a clear error
    blank = np.zeros_like(masks[:1])
    assert tr.sequence_height(np.concatenate([blank, masks]), np.arange(len(masks) + 1)) == seq
    with pytest.raises(ValueError, match="silhouette pixel"):
        tr.sequence_height(np.concatenate([blank, blank]), np.arange(2))
    with pytest.raises(ValueError, match="init.height"):
        tr.InitParams(height="tallest")


@pytest.mark.parametrize("refine_by", ["limb", "coordinate"])
def test_tracker_takes_the_raised_arm_at_rest_with_either_local_search(refine_by):
    """A silhouette with an arm raised, a manual start with both arms hanging: the first frame's
    estimate (best particle) has the arm up, and the jump is not taken for a velocity."""
    model = tr.BodyModel(FULL, 80.0, tr.TrackerParams())
    truth = _standing(model, shoulder=1.2 * np.pi)
    masks = np.stack([_render(model, truth)] * 3)
    start = _standing(model)
    pose = {n: float(v) for n, v in zip(model.names, start)}
    pose["height"] = 80.0
    p = tr.TrackerParams(particles=30, refine_by=refine_by, estimate="map", smooth=0,
                         init=tr.InitParams(pose=pose, spread=0.0))
    out = tr.track_sequence(masks, p, 0)
    raised = model.landmarks_image(truth[None])["W"][0]
    got = [np.array([out[f"{w}_x"][0], out[f"{w}_y"][0]]) for w in ("W", "W2")]
    assert min(np.hypot(*(g - raised)) for g in got) < 3.0
    assert max(abs(out[f"{j}_vel"][0]) for j in ("shoulder", "elbow", "shoulder2", "elbow2")) < 0.3


def test_travel_facing_is_the_way_the_silhouette_moves():
    T = 20
    masks = np.zeros((T, 60, 120), bool)
    for t in range(T):
        masks[t, 10:50, 10 + 3 * t:20 + 3 * t] = True  # 57 px to the right
    frames = np.arange(T)
    assert tr.travel_facing(masks, frames, 20.0) == 1
    assert tr.travel_facing(masks[::-1], frames, 20.0) == -1
    assert tr.travel_facing(masks, frames, 60.0) is None  # not far enough
    assert tr.travel_facing(masks[:1], frames[:1], 0.0) is None  # one frame: no way
    blank = masks.copy()
    blank[[0, -1]] = False  # empty frames (possible with min_area 0) have no centroid and are skipped
    assert tr.travel_facing(blank, frames, 20.0) == 1
    # only the frames given count
    assert tr.travel_facing(masks, np.array([4, 5, 6]), 7.0) is None  # 6 px from frame 4 to 6
    assert tr.travel_facing(masks, np.array([4, 5, 6]), 5.0) == 1
    with pytest.raises(ValueError, match="facing_travel"):
        tr.InitParams(facing_travel=-0.5)
    with pytest.raises(ValueError, match="facing"):
        tr.InitParams(facing="backwards")


def test_a_walker_faces_the_way_it_walks():
    """The knees of a body walking left bend the facing-left way (``knee >= pi`` up to the slack),
    however its first frame looks."""
    masks = walk_truth(30, speed=2.0, x0=40.0)[0][:, :, ::-1]  # the mirror image walks left, facing left
    assert tr.travel_facing(masks, np.arange(30), 40.0) == -1
    out = tr.track_sequence(masks, tr.TrackerParams(particles=60, init=tr.InitParams(samples=300, rounds=2)), 0)
    slack = tr.InitParams().facing_slack
    assert np.all(out["knee"] >= np.pi - slack - 1e-9) and np.all(out["knee2"] <= np.pi + slack + 1e-9)


def test_auto_facing_searches_one_facing_for_a_traveller_and_both_in_place(monkeypatch):
    tried = []
    orig = tr.initial_pose_search

    def spy(mask, skeleton, h, params, rng, facing=0):
        tried.append(facing)
        return orig(mask, skeleton, h, params, rng, facing)
    monkeypatch.setattr(tr, "initial_pose_search", spy)
    masks = walk_truth(30, speed=2.0, x0=40.0)[0]
    fast = tr.TrackerParams(particles=20, refine=0, init=tr.InitParams(samples=100, rounds=1, sweeps=0))
    tr.track_sequence(masks, fast, 0)
    assert tried == [1]
    tried.clear()
    tr.track_sequence(masks, replace(fast, init=replace(fast.init, facing="pose")), 0)
    assert tried == [1, -1]
    tried.clear()
    tr.track_sequence(np.stack([masks[0]] * 6), fast, 0)  # in place: no clue from travel
    assert tried == [1, -1]


def test_arm_exclusion_scope_in_place_spares_a_body_that_travels(monkeypatch):
    """``in_place``: a silhouette that travels is tracked with the exclusion off, exactly as at 0, and one
    that stays is tracked with it on; ``all``: both with it on. Every body model the tracker builds
    (start search, filter, re-initialisation) sees the same weight."""
    seen = []
    orig = tr.BodyModel.__init__

    def spy(self, skeleton, shape, params, facing=0):
        seen.append(params.prior.arm_exclusion)
        orig(self, skeleton, shape, params, facing)
    monkeypatch.setattr(tr.BodyModel, "__init__", spy)
    walker = walk_truth(24, speed=2.0, x0=40.0)[0]
    still = np.stack([walker[0]] * 6)
    fast = tr.TrackerParams(particles=20, refine=0, init=tr.InitParams(samples=100, rounds=1, sweeps=1))
    on = {scope: replace(fast, prior=replace(fast.prior, arm_exclusion=1.5, arm_exclusion_scope=scope))
          for scope in tr.ARM_EXCLUSION_SCOPES}
    right = replace(on["in_place"], init=replace(fast.init, facing="right"))  # a facing given: travel still counts
    relost = replace(on["in_place"], lost_iou=1.0, reinit_after=1)  # every frame lost: re-initialised
    for masks, params, weight in ((walker, on["in_place"], 0.0), (still, on["in_place"], 1.5),
                                  (walker, on["all"], 1.5), (still, on["all"], 1.5),
                                  (walker, right, 0.0), (still, right, 1.5),
                                  (walker, relost, 0.0), (still, relost, 1.5),
                                  (walker[:8], on["in_place"], 1.5)):  # 14 px: too short a way to travel
        seen.clear()
        tr.track_sequence(masks, params, 0)
        assert len(seen) > (1000 if params is relost else 0) and set(seen) == {weight}  # (re-inits: ~20x the models)
    # with a manual pose too: the travel is measured with the pose's height
    pose = {"tx": 40.0, "ty": 72.0, "height": 80.0, **{j: np.pi for j in FULL.joints}}
    for masks, weight in ((walker, 0.0), (still, 1.5)):
        seen.clear()
        tr.track_sequence(masks, replace(on["in_place"], init=replace(fast.init, pose=pose)), 0)
        assert seen and set(seen) == {weight}
    monkeypatch.undo()
    a = tr.track_sequence(walker, on["in_place"], 5)
    b = tr.track_sequence(walker, replace(fast, prior=replace(fast.prior, arm_exclusion=0.0)), 5)
    assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
    with pytest.raises(ValueError, match="arm_exclusion_scope"):
        tr.PriorParams(arm_exclusion_scope="travelling")


def test_start_frame_is_an_ordinary_pose_near_the_start():
    """Of the first n whole frames, the one whose box height is nearest the body's height."""
    masks = np.zeros((6, 100, 40), bool)
    for t, (top, bottom) in enumerate([(5, 90), (15, 90), (20, 90), (12, 90), (40, 90), (19, 90)]):
        masks[t, top:bottom + 1, 10:20] = True
    frames = np.arange(6)
    assert tr.start_frame(masks, frames, 71.0, 4) == 2       # box 71 px: frame 2 (86, 76, 71, 79)
    assert tr.start_frame(masks, frames, 71.0, 6) == 2       # frame 5 (72) only ties-later: 71 wins
    assert tr.start_frame(masks, frames, 72.0, 6) == 5
    assert tr.start_frame(masks, frames, 71.0, 4, "first") == 0
    assert tr.start_frame(masks, frames[3:], 71.0, 4) == 5   # only the frames given
    assert tr.start_frame(masks, np.array([0, 1, 3, 4, 5]), 71.0, 6) == 1  # the first run only
    blank = masks.copy()
    blank[2] = False  # an empty frame (possible with min_area 0) is never the start
    assert tr.start_frame(blank, frames, 71.0, 4) == 1
    with pytest.raises(ValueError, match="init.start"):
        tr.InitParams(start="middle")


def test_tracker_starts_its_search_on_the_ordinary_frame(monkeypatch):
    """A walk whose first frames have a raised arm: the pose search runs on the first frame without."""
    masks = walk_truth(12, speed=0.5)[0]
    model = tr.BodyModel(FULL, 80.0, tr.TrackerParams())
    raised = _standing(model, tx=75.0, ty=0.5 * H, shoulder=1.45 * np.pi)
    raised_mask = _render(model, raised)
    masks = masks.copy()
    masks[:3] |= raised_mask  # an arm above the head: the boxes of frames 0-2 are taller
    seen = []
    orig = tr.initial_pose_search

    def spy(mask, *a, **k):
        seen.append(next(t for t in range(len(masks)) if np.array_equal(masks[t], mask)))
        return orig(mask, *a, **k)
    monkeypatch.setattr(tr, "initial_pose_search", spy)
    fast = tr.TrackerParams(particles=20, refine=0, init=tr.InitParams(samples=100, rounds=1, sweeps=0, facing="right"))
    tr.track_sequence(masks, fast, 0)
    assert seen and seen[0] >= 3
    seen.clear()
    tr.track_sequence(masks, replace(fast, init=replace(fast.init, start="first")), 0)
    assert seen[0] == 0


@pytest.mark.parametrize("facing", ["auto", "pose", "none"])
def test_a_manual_pose_or_nothing_seen_leaves_the_knees_free_with_any_unfixed_facing(facing, monkeypatch):
    """facing auto / pose / none with a manual start, or with no silhouette at all: facing 0 (the
    knees' full limits), never a string handed on to the body model."""
    masks, truth = walk_truth(6)
    r = truth.iloc[0]
    pose = {"height": 80.0, **{k: float(r[k]) for k in ["tx", "ty", *FULL.joints]}}
    free = tr.BodyModel(FULL, 80.0, tr.TrackerParams())
    seen = []
    orig = tr.BodyModel.__init__

    def spy(self, skeleton, shape, params, facing=0):
        seen.append(facing)
        orig(self, skeleton, shape, params, facing)
    monkeypatch.setattr(tr.BodyModel, "__init__", spy)
    for m, init in ((masks, tr.InitParams(pose=pose, facing=facing)),
                    (np.zeros_like(masks), tr.InitParams(facing=facing))):
        seen.clear()
        out = tr.track_sequence(m, tr.TrackerParams(particles=10, refine=0, init=init), 0)
        assert seen and set(seen) == {0}
        assert np.isfinite(out["knee"]).all() and np.all(out["knee"] <= free.hi[6] + 1e-9)


def test_the_tracker_scores_thin_parts_of_its_body_height_only_when_weighed(monkeypatch):
    """Every frame the tracker scores (start search and filter) has the thin parts of a disc of
    ``thin_radius`` x the body height when ``w_thin`` > 0 and the body is in scope (``thin_scope``:
    ``in_place``, a silhouette that does not travel, or ``all``); none otherwise, as at 0."""
    radii = []
    orig = lk.prepare_frame

    def spy(mask, edge_clip, thin_radius=0.0, off_image=True):
        radii.append(thin_radius)
        return orig(mask, edge_clip, thin_radius, off_image)
    monkeypatch.setattr(lk, "prepare_frame", spy)
    walker = walk_truth(24, speed=2.0, x0=40.0)[0]
    still = np.stack([walker[0]] * 6)
    fast = tr.TrackerParams(particles=20, refine=0, init=tr.InitParams(samples=100, rounds=1, sweeps=1))
    thin = {scope: replace(fast, likelihood=replace(fast.likelihood, w_thin=3.0, thin_radius=0.05, thin_scope=scope))
            for scope in lk.THIN_SCOPES}
    off = replace(fast, likelihood=replace(fast.likelihood, w_thin=0.0))
    for masks, params, weighed in ((still, thin["in_place"], True), (walker, thin["in_place"], False),
                                   (still, thin["all"], True), (walker, thin["all"], True),
                                   (still, off, False)):
        radii.clear()
        out = tr.track_sequence(masks, params, 0)
        assert len(radii) >= len(masks) + 1
        if not weighed:
            assert set(radii) == {0.0}
            continue
        height = out["len_trunk"][0] / sk.PROPORTIONS["trunk"]  # the body's height, as tracked
        # the filter's frames: the body's height; the start search's: the sequence's estimate
        np.testing.assert_allclose(radii[-len(masks):], 0.05 * height, rtol=1e-9)
        assert min(radii) > 0 and abs(radii[0] / (0.05 * height) - 1) < 0.25
    monkeypatch.undo()
    # a travelling body out of scope is tracked as with the term off, bit for bit
    a = tr.track_sequence(walker, thin["in_place"], 5)
    b = tr.track_sequence(walker, off, 5)
    assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
    # the frame's thin parts are the silhouette's for that radius (the walker's limbs)
    frame = tr.prepare_frame(walker[3], thin["all"].likelihood, 80.0)
    assert frame.thin_area > 0
    np.testing.assert_array_equal(frame.thin, lk.thin_parts(walker[3], 0.05 * 80.0))
    with pytest.raises(ValueError, match="w_thin"):
        lk.LikelihoodParams(w_thin=-1.0)
    with pytest.raises(ValueError, match="thin_radius"):
        lk.LikelihoodParams(thin_radius=float("inf"))
    with pytest.raises(ValueError, match="thin_scope"):
        lk.LikelihoodParams(thin_scope="travelling")


# --- body scale per frame, bodies partly in view -----------------------------------------------

def test_frame_heights_follow_the_body_and_ignore_flat_blobs():
    """Standing bodies growing from 60 to 90 px: each frame's height is the window's percentile of
    the per-frame heights (oracle: sequence_height over that window); a flat blob (a shadow left on the
    ground) is no whole body; limit_rate holds every change to the rate, outwards from t0."""
    hs = np.linspace(60, 90, 16)
    masks = np.stack([_render(tr.BodyModel(FULL, h, tr.TrackerParams()), _standing(
        tr.BodyModel(FULL, h, tr.TrackerParams()), ty=130 - 0.55 * h)) for h in hs])
    frames = np.arange(len(masks))
    got = tr.frame_heights(masks, frames, len(masks), 75.0, 0.11, 5)
    for t in frames:
        near = frames[np.abs(frames - t) <= 2]
        assert got[t] == pytest.approx(tr.sequence_height(masks, near, 75.0, 0.11))
    assert np.all(np.diff(got) >= 0) and got[-1] > 1.3 * got[0]
    flat = np.zeros((1, H, W), bool)
    flat[0, 120:128, 20:100] = True  # wider than tall
    tiny = np.zeros((1, H, W), bool)
    tiny[0, 60:70, 60:66] = True  # upright, but far shorter than the body
    both = np.concatenate([masks, flat, tiny])
    keep = tr.plausible_frames(both, np.arange(len(both)), 75.0, 1.6)
    assert list(keep) == list(frames)
    jump = np.r_[np.full(5, 80.0), np.full(5, 40.0)]
    lim = tr.limit_rate(jump, 2, 0.02)
    assert lim[2] == 80.0 and np.all(np.abs(np.diff(lim)) <= 0.02 * lim[:-1] + 1e-9)


def zoom_walk(T, h0=60.0, rate=0.01, speed=1.0):
    """A walk whose body grows by ``rate`` per frame (a person nearing the camera), feet on one line."""
    masks, df = walk_truth(T, height=h0, speed=speed)
    heights = h0 * (1 + rate) ** np.arange(T)
    t = np.arange(T)
    a = {j: np.asarray(df[j], float) for j in FULL.joints}
    out = np.zeros_like(masks)
    for k in range(T):
        L, R = lk.body_dimensions(heights[k])
        ty = 125.0 - (L["thigh"] + L["shank"])
        caps = lk.particle_capsules({j: a[j][k:k + 1] for j in a}, df.tx.to_numpy()[k:k + 1], np.array([ty]),
                                    L, R, FULL)
        out[k] = lk.rasterize(caps[0], (H, W))
    return out, heights, t


def test_scale_frame_follows_a_body_nearing_the_camera():
    """The body grows 40 % over the sequence: with scale frame the drawn trunk grows with it and the
    model overlaps the silhouettes better than with one height for the sequence."""
    masks, heights, _ = zoom_walk(34)
    out = tr.track_sequence(masks, _params(scale="frame"), 1)
    one = tr.track_sequence(masks, _params(scale="sequence"), 1)
    trunk = out["len_trunk"] / sk.PROPORTIONS["trunk"]
    assert np.corrcoef(trunk, heights)[0, 1] > 0.9
    assert np.median(np.abs(trunk / heights - 1)) < 0.12
    assert np.ptp(one["len_trunk"]) == 0
    assert out["iou"].mean() > one["iou"].mean() + 0.02


def test_scale_auto_is_frame_for_a_travelling_body_that_grows_and_sequence_for_one_that_does_not():
    """auto: the walker nearing the camera (40 % over the sequence) is tracked as with scale frame;
    a walker of one size, one growing by less than scale_change, and one that grows but stays nearly in
    place (travels 0.3 of its height: a bend's height changes too), as with scale sequence (bit for
    bit: the same columns)."""
    grows, _, _ = zoom_walk(34, speed=1.5)  # travels 50 px, 0.6 of its height
    for masks, like in ((grows, "frame"), (zoom_walk(34, rate=0.002, speed=1.5)[0], "sequence"),
                        (walk_truth(30, height=60.0, speed=1.5)[0], "sequence"), (zoom_walk(34)[0], "sequence")):
        auto = tr.track_sequence(masks, _params(scale="auto"), 1)
        ref = tr.track_sequence(masks, _params(scale=like), 1)
        assert auto.keys() == ref.keys()
        for k in ref:
            np.testing.assert_array_equal(auto[k], ref[k], err_msg=f"{like}: {k}")
    assert tr.scale_changes(np.array([60.0, 68.9]), 0.15) is False
    assert tr.scale_changes(np.array([60.0, 69.1]), 0.15) is True
    assert tr.scale_changes(np.array([]), 0.15) is False


# --- the condensation step's pieces ----------------------------------------------------------------


def test_weights_are_the_softmax_of_the_scores_and_the_frame_likelihood_their_log_mean():
    """Normalised weights ``exp(ll_i) / sum_j exp(ll_j)`` and ``log mean_i exp(ll_i)`` (oracle:
    scipy.special), also for scores whose exponentials underflow; uniform weights for an empty frame."""
    from scipy.special import logsumexp, softmax

    rng = np.random.default_rng(0)
    for ll in (rng.normal(0, 3, 50), rng.normal(-2000, 5, 50), np.r_[-1e4, np.zeros(9)]):
        w, loglik = tr._weights(ll, False)
        np.testing.assert_allclose(w, softmax(ll), rtol=1e-12)
        assert loglik == pytest.approx(logsumexp(ll) - np.log(ll.size), rel=1e-12)
        w, loglik_empty = tr._weights(ll, True)
        assert np.array_equal(w, np.full(ll.size, 1.0 / ll.size)) and loglik_empty == loglik


def test_a_body_lost_for_reinit_after_frames_is_searched_again_where_it_reappears(walk, monkeypatch):
    """Four empty frames (lost) then the body again: with ``reinit_after`` 4 the pose search reruns
    on the first frame it reappears in; with 20 only the start frame is searched."""
    masks = walk[0][:16].copy()
    masks[6:10] = False
    seen = []
    orig = tr.initial_pose_search

    def spy(mask, *a, **k):
        seen.append(next(t for t in range(len(masks)) if np.array_equal(masks[t], mask)))
        return orig(mask, *a, **k)
    monkeypatch.setattr(tr, "initial_pose_search", spy)
    fast = _params(particles=60, init=tr.InitParams(samples=200, rounds=1, keep=20, sweeps=0))
    for after, again in ((4, True), (20, False)):
        seen.clear()
        out = tr.track_sequence(masks, replace(fast, reinit_after=after), 0)
        assert out["lost"][6:10].all() and seen and seen[0] < 6  # (the start)
        later = [t for t in seen if t >= 6]
        assert (later[:1] == [10]) if again else not later, (after, seen)


@pytest.mark.parametrize("scale", ["sequence", "auto"])
def test_min_area_zero_treats_empty_frames_as_empty(walk, scale):
    """min_area 0 lets every non-empty silhouette count, but an empty frame stays empty: tracked as
    with min_area 1 (it coasts and is lost), not a crash."""
    masks = walk[0][:24].copy()
    masks[8:11] = False
    zero = tr.track_sequence(masks, _params(min_area=0, scale=scale), 2)
    one = tr.track_sequence(masks, _params(min_area=1, scale=scale), 2)
    for k in one:
        np.testing.assert_array_equal(zero[k], one[k], err_msg=k)
    assert zero["lost"][8:11].all()


def test_the_drawn_estimates_iou_counts_the_image_only():
    """A body half out of the frame, drawn exactly where its visible half is: IoU 1 within the image
    (the silhouette off the image is unknown), whatever the likelihood does with off-image pixels;
    the same body fully in view: IoU 1 too. Oracle: the masks rasterised on a wider canvas."""
    model = tr.BodyModel(FULL, 80.0, tr.TrackerParams())
    inside, edge = _standing(model, tx=90.0), _standing(model, tx=2.0)
    wide = np.zeros((H, W + 200), bool)
    shifted = edge.copy()
    shifted[0] += 100.0
    full = lk.rasterize(model.capsules(shifted[None])[0], wide.shape)
    visible = full[:, 100:100 + W]
    assert 0.2 < visible.sum() / full.sum() < 0.8  # (partly in view)
    frames = [lk.prepare_frame(_render(model, inside), 8.0), lk.prepare_frame(visible, 8.0)]
    iou, _, _ = tr._drawn(np.stack([inside, edge]), frames, model, None)
    np.testing.assert_allclose(iou, 1.0, atol=1e-9)
