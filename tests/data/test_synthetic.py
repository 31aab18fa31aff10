"""Tests of the embedded synthetic dataset (fqhma/data/synthetic.py, fqhma/data/render.py, stages/synthesize.py)."""
from __future__ import annotations

import json

import numpy as np
import pyarrow.parquet as pq
import pytest
from omegaconf import OmegaConf

from fqhma.data import render as rd
from fqhma import skeleton as sk
from fqhma.data import synthetic as sy

SEED = 2009


def _env(name="A", **kw):
    return sy.make_environment(name, **kw)


def _motion(activity, i=0, rep=1, env=None, n=30, seed=SEED):
    env = env or _env()
    return sy.simulate(sy.make_subject(seed, i), activity, env, rep, n, seed)


# ---------------------------------------------------------------------------------------------
# kinematics


def test_joint_angles_invert_segment_directions():
    rng = np.random.default_rng(0)
    keys = ("trunk", "upper_arm", "forearm", "thigh", "shank", "upper_arm2", "forearm2", "thigh2", "shank2")
    dirs = {k: rng.uniform(-7, 7, 50) for k in keys}
    ang = sy.joint_angles(dirs)
    assert set(ang) == set(sk.get_skeleton("full").joints)
    for v in ang.values():
        assert np.all((v >= 0) & (v < 2 * np.pi))
    back = sk.segment_directions(ang)
    for k in keys:
        np.testing.assert_allclose(sk.angle_difference(back[k], dirs[k]), 0, atol=1e-9)


@pytest.mark.parametrize("activity", sy.ACTIVITIES)
def test_motions_are_plausible(activity):
    """Angles in [0, 2 pi) and inside the skeleton's limits; body inside the frame; feet on or above
    the ground and touching it at least once; no NaN."""
    env = _env()
    full = sk.get_skeleton("full")
    for i in range(3):
        m = _motion(activity, i=i, n=40, env=env)
        assert m.n_frames >= 10
        for j, v in m.angles.items():
            lo, hi = full.limits[j]
            assert np.all(np.isfinite(v)) and np.all((v >= lo) & (v <= hi)), (activity, j)
        lm = m.landmarks()
        xs = np.stack([v[:, 0] for v in lm.values()])
        ys = np.stack([v[:, 1] for v in lm.values()])
        assert xs.min() >= 0 and xs.max() <= env.width - 1
        assert ys.min() >= 0
        feet = np.maximum(lm["A"][:, 1], lm["A2"][:, 1])      # the lower ankle (image y down)
        assert np.all(feet <= env.ground_y + 1e-9)
        assert np.isclose(feet.max(), env.ground_y)


#: Bounds on the joint angular speed (deg/s) of the truth, about 1.1-1.4 times the peaks of gait
#: data: knee ~350-450 deg/s walking and ~800-1000 deg/s running or jumping, hip (thigh) ~200-250
#: deg/s walking and ~500-700 deg/s running (Winter 2009; Novacheck 1998). At 25 fps the knee bound
#: is 25 deg per frame walking and 45 running; a swing leg that snaps to clear the ground breaks it.
KNEE_SPEED = {"walk": 625.0, "jog": 1125.0, "run": 1125.0, "jump": 1125.0}
HIP_SPEED = {"walk": 375.0, "jog": 750.0, "run": 750.0, "jump": 750.0}


@pytest.mark.parametrize("activity", sy.ACTIVITIES)
def test_joint_speeds_stay_human(activity):
    """Hip and knee angles change between frames by no more than real people's joints do, for
    several subjects, both directions and both environments (stationary activities: the walking
    bounds)."""
    for env in (_env(width=4000), _env("B", width=4000)):
        for i in range(4):
            for rep in (1, 2):
                m = _motion(activity, i=i, rep=rep, env=env, n=60)
                for joint, bound in (("knee", KNEE_SPEED), ("hip", HIP_SPEED)):
                    for j in (joint, joint + "2"):
                        v = m.angles[j]
                        speed = np.degrees(np.abs(sk.angle_difference(v[1:], v[:-1]))).max() * m.fps
                        assert speed <= bound.get(activity, bound["walk"]), (activity, i, rep, j, speed)


@pytest.mark.parametrize("activity", [a for a in sy.ACTIVITIES if sy.VIEW[a] == "side"])
def test_knees_bend_forward_only(activity):
    """Side views: the knee is never hyper-extended: the knee point lies on the facing side of the
    hip-ankle line (cross product of the landmarks, independent of the angle conventions)."""
    for i in range(4):
        for rep in (1, 2):
            m = _motion(activity, i=i, rep=rep, env=_env(width=4000), n=60)
            w = m.world_landmarks()
            for k, a in (("K", "A"), ("K2", "A2")):
                cross = w[a][:, 0] * w[k][:, 1] - w[a][:, 1] * w[k][:, 0]
                assert np.all(m.direction * cross >= -1e-9), (activity, i, rep, k)


def _leg_ankle(th, sh, lengths):
    return (lengths["thigh"] * np.sin(th) + lengths["shank"] * np.sin(sh),
            lengths["thigh"] * np.cos(th) + lengths["shank"] * np.cos(sh))


def test_leg_to_depth_moves_the_ankle_along_the_hip_ankle_line():
    """Two-link inverse kinematics: the ankle reaches the asked depth on its own hip-ankle line, the
    knee flexes forward within its limit, legs already shallow enough are left alone (``at_most``),
    and the result is continuous in the leg pose."""
    rng = np.random.default_rng(3)
    lengths = {"thigh": 16.0, "shank": 19.0}
    n = 2000
    th = rng.uniform(-0.6, 0.9, n)
    sh = th - rng.uniform(0.0, 2.2, n)                       # knee flexed 0 to 126 degrees
    x, y = _leg_ankle(th, sh, lengths)
    below = y > 5.0                                          # ankles below the hip, as in a gait
    th, sh, x, y = th[below], sh[below], x[below], y[below]
    target = y * rng.uniform(0.6, 1.2, len(y))
    t2, s2 = sy._leg_to_depth(th, sh, target, lengths)
    x2, y2 = _leg_ankle(t2, s2, lengths)
    r_new = np.hypot(x, y) * target / y
    r_min = np.sqrt(16.0 ** 2 + 19.0 ** 2 + 2 * 16 * 19 * np.cos(2.6))   # knee at its limit
    reachable = (r_new <= 35.0 - 1e-6) & (r_new >= r_min + 1e-6)
    assert reachable.mean() > 0.8
    np.testing.assert_allclose(y2[reachable], target[reachable], atol=1e-9)
    np.testing.assert_allclose(np.arctan2(x2, y2), np.arctan2(x, y), atol=1e-9)
    assert np.all((t2 - s2 >= -1e-12) & (t2 - s2 <= 2.6 + 1e-12))
    # at most: only the legs reaching deeper than the target move
    t3, s3 = sy._leg_to_depth(th, sh, target, lengths, at_most=True)
    _, y3 = _leg_ankle(t3, s3, lengths)
    deep = y > target
    np.testing.assert_array_equal(t3[~deep], th[~deep])
    np.testing.assert_allclose(y3[deep], target[deep], atol=1e-9)
    # the same depth is the identity
    t4, s4 = sy._leg_to_depth(th, sh, y, lengths)
    np.testing.assert_allclose(t4, th, atol=1e-9)
    np.testing.assert_allclose(s4, sh, atol=1e-9)
    # continuity: a leg swinging its shank through the vertical below the target depth
    u = np.linspace(0, 1, 4001)
    th = np.full_like(u, 0.5)
    sh = -0.6 + 1.0 * u                                      # shank from behind to in front
    t5, s5 = sy._leg_to_depth(th, sh, np.full_like(u, 30.0), lengths, at_most=True)
    assert np.abs(np.diff(s5)).max() < 5 * np.abs(np.diff(sh)).max()
    assert np.abs(np.diff(t5)).max() < 5 * np.abs(np.diff(sh)).max()


def test_views_and_directions():
    """Side views for the travelling activities and bend, frontal for jack and waves; travelling
    repetitions alternate left-to-right and right-to-left and move that way."""
    for a in ("walk", "jog", "run", "jump"):
        m1, m2 = _motion(a, rep=1), _motion(a, rep=2)
        assert m1.view == m2.view == "side"
        assert m1.direction == -m2.direction
        for m in (m1, m2):
            assert np.sign(m.tx[-1] - m.tx[0]) == m.direction
    dirs = {_motion("walk", i=i).direction for i in range(9)}
    assert dirs == {-1, 1}
    assert _motion("bend").view == "side"
    for a in ("jack", "wave1", "wave2"):
        assert _motion(a).view == "frontal"


def test_travelling_clip_keeps_the_whole_body_in_view():
    """A fast run is cut to the frames in which the body (with its widths) is inside the frame."""
    env = _env()
    m = _motion("run", n=200, env=env)
    assert 8 <= m.n_frames < 200
    pad = max(max(m.widths.values()) / 2, m.lengths["head_radius"])
    xs = np.stack([v[:, 0] for v in m.landmarks().values()])
    assert xs.min() - pad >= 0 and xs.max() + pad <= env.width


def test_determinism_and_independence():
    """Same seed -> identical motion and frames; another seed -> different; a sequence does not
    depend on which other sequences are made."""
    a = _motion("jog", i=2)
    b = _motion("jog", i=2)
    for j in a.angles:
        np.testing.assert_array_equal(a.angles[j], b.angles[j])
    np.testing.assert_array_equal(a.tx, b.tx)
    c = _motion("jog", i=2, seed=SEED + 1)
    assert not np.allclose(a.angles["knee"][: c.n_frames], c.angles["knee"][: a.n_frames][: c.n_frames])
    # a subject is the same whether made first or after others
    _ = [sy.make_subject(SEED, k) for k in range(5)]
    s2 = sy.make_subject(SEED, 2)
    assert s2 == sy.make_subject(SEED, 2)
    env = _env(width=120, height=100, body_height=40.0)
    bg = sy.background(env, SEED)
    m = sy.simulate(s2, "wave2", env, 1, 6, SEED)
    f1, k1 = sy.render(m, s2, env, bg, SEED)
    f2, k2 = sy.render(m, s2, env, bg, SEED)
    np.testing.assert_array_equal(f1, f2)
    np.testing.assert_array_equal(k1, k2)
    f3, _ = sy.render(m, s2, env, bg, SEED + 1)
    assert not np.array_equal(f1, f3)


def test_subjects_differ():
    subs = [sy.make_subject(SEED, i) for i in range(9)]
    assert [s.name for s in subs] == [f"s{i:02d}" for i in range(1, 10)]
    assert len({round(s.stature, 6) for s in subs}) == 9
    assert len({round(s.lengths["thigh"], 6) for s in subs}) == 9
    assert len({round(s.widths["trunk"], 6) for s in subs}) == 9


# ---------------------------------------------------------------------------------------------
# walk, jog, run differ as people's do, with overlapping ranges


def _gait_stats(m, env):
    """Statistics measured from the truth only (an oracle independent of the style parameters)."""
    H = sum(m.lengths[k] for k in ("shank", "thigh", "trunk", "neck", "head_radius"))   # standing height
    T, fps = m.n_frames, m.fps
    hip = sk.angle_difference(m.angles["hip"], np.pi)
    n = 4096
    spec = np.abs(np.fft.rfft((hip - hip.mean()) * np.hanning(T), n))
    lm = m.landmarks()
    above = np.minimum(env.ground_y - lm["A"][:, 1], env.ground_y - lm["A2"][:, 1])
    ua = np.unwrap(sk.segment_directions(m.angles)["upper_arm"])
    return dict(
        cadence=np.fft.rfftfreq(n, 1 / fps)[np.argmax(spec)],                  # Hz
        speed=abs(np.polyfit(np.arange(T), m.tx, 1)[0]) * fps / H,             # heights/s
        knee=np.abs(sk.angle_difference(m.angles["knee"], np.pi)).max(),       # rad
        elbow=np.abs(sk.angle_difference(m.angles["elbow"], np.pi)).mean(),    # rad
        lean=np.abs(sk.angle_difference(m.angles["trunk"], np.pi)).mean(),     # rad
        swing=np.ptp(ua),                                                      # rad
        flight=np.mean(above > 0.5),                                           # fraction of frames
        bounce=np.ptp(m.ty) / H,                                               # heights
    )


@pytest.fixture(scope="module")
def gait_stats():
    env = _env(width=4000)              # wide, so that no clip is cut
    out = {}
    for a in ("walk", "jog", "run"):
        rows = [_gait_stats(_motion(a, i=i, rep=r, env=env, n=100), env) for i in range(9) for r in (1, 2)]
        out[a] = {k: np.array([d[k] for d in rows]) for k in rows[0]}
    return out


def test_gaits_differ_on_average(gait_stats):
    s = gait_stats
    for k in ("cadence", "speed", "knee", "elbow", "lean", "swing", "flight", "bounce"):
        assert s["walk"][k].mean() < s["jog"][k].mean() < s["run"][k].mean(), k
    assert np.all(s["walk"]["flight"] == 0)           # walking always has a foot on the ground
    assert np.all(s["run"]["flight"] > 0)             # running always has a flight phase


def test_gaits_overlap_across_subjects(gait_stats):
    s = gait_stats
    for lower, upper in (("walk", "jog"), ("jog", "run")):
        for k in ("cadence", "speed", "knee", "elbow", "lean", "swing"):
            assert s[lower][k].max() > s[upper][k].min(), (lower, upper, k)


# ---------------------------------------------------------------------------------------------
# rendering and video


def test_contrast_colour():
    refs = np.array([[100.0, 120, 60], [200, 210, 220]])
    c = rd.contrast_colour([105, 118, 62], refs, 70)
    assert np.linalg.norm(refs - c, axis=1).min() >= 70 - 1e-9
    far = np.array([250.0, 0, 0])
    np.testing.assert_array_equal(rd.contrast_colour(far, refs, 70), far)


def test_draw_capsule_matches_distance_oracle():
    canvas = np.zeros((40, 50, 3))
    cover = np.zeros((40, 50), bool)
    p0, p1, r = np.array([10.3, 12.7]), np.array([35.2, 25.1]), 3.4
    rd.draw_capsule(canvas, cover, p0, p1, r, (255, 0, 0))
    yy, xx = np.mgrid[0:40, 0:50]
    pts = np.stack([xx, yy], -1).reshape(-1, 2).astype(float)
    d = p1 - p0
    t = np.clip(((pts - p0) @ d) / (d @ d), 0, 1)
    dist = np.linalg.norm(pts - (p0 + t[:, None] * d), axis=1).reshape(40, 50)
    np.testing.assert_array_equal(cover, dist <= r)
    assert np.all(canvas[dist <= r - 0.5, 0] == 255)
    assert np.all(canvas[dist >= r + 0.5] == 0)


def test_noise_level_matches_environment():
    """Away from the body, frame minus (blurred) background is the configured sensor noise."""
    import cv2

    for name in ("A", "B"):
        env = _env(name)
        bg = sy.background(env, SEED)
        s = sy.make_subject(SEED, 0)
        m = sy.simulate(s, "wave1", env, 1, 4, SEED)
        frames, masks = sy.render(m, s, env, bg, SEED)
        ref = cv2.GaussianBlur(bg.astype(np.float64), (0, 0), env.blur) if env.blur > 0 else bg
        far = ~np.any(masks, 0)
        far = cv2.erode(far.astype(np.uint8), np.ones((9, 9), np.uint8)).astype(bool)
        resid = frames.astype(float) - ref[None]
        sd = resid[:, far].std()
        expected = env.noise * np.sqrt(1 + 1 / 9)
        assert abs(sd - expected) < 0.12 * expected + 0.3, (name, sd, expected)
    assert _env("B").noise > _env("A").noise
    assert _env("B").body_height < _env("A").body_height


@pytest.mark.parametrize("activity,env_name", [("walk", "A"), ("jack", "A"), ("run", "B"), ("wave1", "B")])
def test_decoded_video_shows_the_body_at_the_truth_landmarks(tmp_path, activity, env_name):
    """The AVI decodes frame for frame (FFV1 lossless); the true silhouette contains every truth
    landmark; the decoded frame differs from the empty background there and is the background far
    from the body."""
    env = _env(env_name)
    bg = sy.background(env, SEED)
    s = sy.make_subject(SEED, 4)
    m = sy.simulate(s, activity, env, 1, 12, SEED)
    frames, masks = sy.render(m, s, env, bg, SEED)
    path = tmp_path / "v.avi"
    rd.write_avi(path, frames, env.fps, "FFV1")
    dec = rd.read_avi(path)
    assert dec.shape == frames.shape
    np.testing.assert_array_equal(dec, frames)
    lm = m.landmarks()
    t = np.arange(m.n_frames)
    diffs = []
    for name, xy in lm.items():
        c = np.rint(xy).astype(int)
        assert np.all(masks[t, c[:, 1], c[:, 0]]), name
        diffs.append(np.linalg.norm(dec[t, c[:, 1], c[:, 0]].astype(float) - bg[c[:, 1], c[:, 0]], axis=-1))
    diffs = np.concatenate(diffs)
    assert np.mean(diffs > 4 * env.noise + 8) > 0.97, np.mean(diffs > 4 * env.noise + 8)
    # the silhouette is the union of the capsules: plausible area for the body size
    area = masks.sum((1, 2)).mean()
    H = m.style["height_px"]
    assert 0.05 * H * H < area < 0.35 * H * H


def test_mjpg_also_decodes(tmp_path):
    frames = np.random.default_rng(1).integers(0, 256, (5, 48, 64, 3), dtype=np.uint8)
    path = tmp_path / "m.avi"
    rd.write_avi(path, frames, 25.0, "MJPG")
    assert rd.read_avi(path).shape == frames.shape
    with pytest.raises(ValueError, match="codec"):
        rd.write_avi(tmp_path / "x.avi", frames, 25.0, "XVID")


def test_truth_table_landmarks_equal_forward_of_truth_angles():
    motions = [_motion(a, i=i, n=10) for a in ("walk", "jack", "bend") for i in (0, 1)]
    table = sy.truth_table(motions)
    meta = table.schema.metadata
    assert b"units" in meta and b"angle_convention" in meta and json.loads(meta[b"skeleton"]) == "full"
    df = table.to_pandas()
    assert len(df) == sum(m.n_frames for m in motions)
    assert not df.isna().any().any()
    full = sk.get_skeleton("full")
    angles = {j: df[j].to_numpy() for j in full.joints}
    lengths = {k: df[f"len_{k}"].to_numpy() for k in sy.LENGTH_KEYS}
    world = sk.forward(angles, lengths)
    for name in sy.LANDMARKS:
        img = sk.to_image(world[name], df["tx"].to_numpy(), df["ty"].to_numpy())
        np.testing.assert_allclose(df[f"{name}_x"], img[:, 0], atol=1e-9)
        np.testing.assert_allclose(df[f"{name}_y"], img[:, 1], atol=1e-9)
    np.testing.assert_allclose(df["H_x"], df["tx"])
    assert df.groupby("sequence_id").frame.apply(lambda f: list(f) == list(range(len(f)))).all()


# ---------------------------------------------------------------------------------------------
# the stage


def _cfg(**over):
    c = {
        "seed": SEED, "subjects": 2, "frames": 6, "frames_jitter": 1, "width": 180, "height": 144,
        "fps": 25.0, "codec": "FFV1", "masks": True, "n_jobs": 1,
        "environments": {
            "A": {"activities": ["walk", "wave2"], "repetitions": 1, "body_height": 66.0,
                  "noise": 3.0, "blur": 0.0, "style": "wall"},
            "B": {"activities": ["run"], "repetitions": 1, "body_height": 54.0, "noise": 6.0,
                  "blur": 0.7, "style": "field"},
        },
    }
    c.update(over)
    return OmegaConf.create({"synthetic": c})


def test_an_environments_keys_are_declared_once():
    """The scene keys (name, default, check) are Scene's fields: the config's environment is a Scene plus
    what is rendered in it, the renderer's a Scene plus its name and frame. From the config, a key left out,
    a null and the default give the renderer the same environment (ground: the name's preset), ints come
    as floats; in code, a bad value is refused with the config's words."""
    from dataclasses import fields

    from fqhma.config import ConfigError, from_config

    scene = [f.name for f in fields(sy.Scene)]
    assert set(sy.WILD_KEYS) < set(scene)
    assert [f.name for f in fields(sy.EnvironmentParams)] == scene + ["activities", "repetitions", "subjects", "codec"]
    assert [f.name for f in fields(sy.Environment)] == scene + ["name", "width", "height", "fps"]
    both = {"activities": ["walk"], "repetitions": 1, "body_height": 54, "noise": 6.0, "blur": 0.7, "style": "field"}
    envs = {"B": both, "X": both, "Bn": {**both, "ground": None, "shadow": None, "grey": None},
            "Bd": {**both, "shadow": 0.0, "shadow_direction": 60, "grey": False}}
    params = from_config(sy.SyntheticParams, _cfg(environments=envs), "synthetic")
    got = {n: sy.environment(n, e, params) for n, e in params.environments.items()}
    assert got["B"] == sy.make_environment("B") and got["B"].ground == 0.86 and got["X"].ground == 0.92
    assert type(got["B"].body_height) is float and type(got["Bd"].shadow_direction) is float
    same = lambda e: {f.name: getattr(e, f.name) for f in fields(sy.Scene) if f.name != "ground"}  # noqa: E731
    assert same(got["Bn"]) == same(got["Bd"]) == same(got["B"]) and not got["Bn"].wild
    with pytest.raises(ConfigError, match=r"'synthetic.environments.<name>.shadow' = 2.0 is invalid: allowed null or "
                                          r"a number in \[0, 0.9\]"):
        sy.make_environment("A", shadow=2.0)


def test_stage_writes_the_dataset(tmp_path, monkeypatch):
    from stages import synthesize

    monkeypatch.chdir(tmp_path)
    synthesize.run(_cfg())
    root = tmp_path / "data" / "synthetic"
    idx = pq.read_table(root / "index.parquet")
    assert b"units" in idx.schema.metadata
    idx = idx.to_pandas()
    assert list(idx.sequence_id) == ["s01_walk_A_1", "s01_wave2_A_1", "s02_walk_A_1", "s02_wave2_A_1",
                                     "s01_run_B_1", "s02_run_B_1"]
    for col in ("sequence_id", "subject", "activity", "environment", "repetition", "n_frames",
                "height", "width", "fps", "video"):
        assert col in idx.columns
    assert idx.sequence_id.is_unique
    truth = pq.read_table(root / "truth.parquet").to_pandas()
    assert not truth.isna().any().any()
    assert truth.groupby("sequence_id").size().to_dict() == dict(zip(idx.sequence_id, idx.n_frames))
    for _, r in idx.iterrows():
        frames = rd.read_avi(root / r.video)
        assert frames.shape == (r.n_frames, r.height, r.width, 3)
        z = np.load(root / r.masks)
        masks = np.unpackbits(z["masks"], axis=-1)[..., : z["shape"][2]].astype(bool)
        assert masks.shape == tuple(z["shape"]) == frames.shape[:3]
        assert (root / r.background).exists()
    assert not any(p.name.startswith(".") for p in (tmp_path / "data").iterdir())


def test_stage_is_deterministic(tmp_path, monkeypatch):
    from stages import synthesize

    cfg = _cfg(subjects=1, environments={"A": {"activities": ["jump"], "repetitions": 2,
                                                "body_height": 60.0, "noise": 2.0, "blur": 0.0,
                                                "style": "wall"}})
    tables, videos = [], []
    for k in range(2):      # the second run in two worker processes: same output
        d = tmp_path / str(k)
        d.mkdir()
        monkeypatch.chdir(d)
        cfg.synthetic.n_jobs = 1 + k
        synthesize.run(cfg)
        tables.append(pq.read_table(d / "data/synthetic/truth.parquet"))
        videos.append(rd.read_avi(d / "data/synthetic/videos/s01_jump_A_2.avi"))
    assert tables[0].equals(tables[1])
    np.testing.assert_array_equal(videos[0], videos[1])


@pytest.mark.parametrize("key,value,match", [
    ("subjects", 0, "synthetic.subjects"),
    ("codec", "XVID", "synthetic.codec"),
    ("frames_jitter", 5, "synthetic.frames_jitter"),
    ("environments", {"A": {"activities": ["swim"], "repetitions": 1, "body_height": 60.0,
                            "noise": 2.0, "blur": 0.0, "style": "wall"}}, "synthetic.environments.A.activities"),
    ("environments", {"A": {"activities": ["walk"], "repetitions": 1, "body_height": 200.0,
                            "noise": 2.0, "blur": 0.0, "style": "wall"}}, "synthetic.environments.A.body_height"),
])
def test_stage_rejects_bad_config_before_work(tmp_path, monkeypatch, key, value, match):
    from stages import synthesize
    from stages._common import ConfigError

    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError, match=match):
        synthesize.run(_cfg(**{key: value}))
    assert not (tmp_path / "data").exists()


def test_clamp_to_limits():
    full = sk.get_skeleton("full")
    lo, hi = full.limits["shoulder2"]
    v = np.array([0.02, 0.05, lo, 3.0, hi, 6.25])
    out = sy.clamp_to_limits({"shoulder2": v})["shoulder2"]
    np.testing.assert_allclose(out, [lo, lo, lo, 3.0, hi, hi])


@pytest.mark.parametrize("activity", ["walk", "jog", "run", "jump"])
def test_planted_feet_do_not_skate(activity):
    """A foot on the ground in two consecutive frames moves at most by the roll over the foot
    (a few hundredths of the body height per frame), while the body travels several times that."""
    env = _env(width=4000)
    for i in range(4):
        m = _motion(activity, i=i, n=60, env=env)
        H = m.style["height_px"]
        lm = m.landmarks()
        for k in ("A", "A2"):
            on = env.ground_y - lm[k][:, 1] < 0.3
            both = on[1:] & on[:-1]
            assert both.any()
            slip = np.abs(np.diff(lm[k][:, 0]))[both]
            assert slip.max() < 0.035 * H, (activity, i, k, slip.max() / H)
        assert np.abs(np.diff(m.tx)).mean() > 0.015 * H
