"""Tests of the second body and of what cameras do (fqhma/data/body.py, fqhma/data/wild.py, issue 26)."""
from __future__ import annotations

import hashlib

import numpy as np
import pyarrow.parquet as pq
import pytest
from omegaconf import OmegaConf

from fqhma import skeleton as sk
from fqhma.data import body as bd
from fqhma.data import render as rd
from fqhma.data import synthetic as sy
from fqhma.data import wild
from fqhma.data.silhouettes import iou

SEED = 2009


def _env(name="X", **kw):
    base = dict(style="ground", body_height=60.0, noise=0.0, blur=0.0, body="figure")
    base.update(kw)
    return sy.make_environment(name, **base)


def _clip(env, activity="walk", i=0, rep=1, n=24, figure=True):
    subject = sy.make_subject(SEED, i)
    m = wild.simulate(subject, activity, env, rep, n, SEED)
    fig = bd.make_figure(SEED, i, subject.colours, env.outfit) if figure else None
    frames, masks, vis = wild.render(m, subject, env, wild.background(env, SEED), SEED, fig)
    return m, frames, masks, vis


# ---------------------------------------------------------------------------------------------
# distance fields against brute-force oracles


def test_round_cone_matches_sampled_hull():
    """Inside/outside of the tapered limb equals membership in the union of the discs swept from
    (a, r1) to (b, r2) (the hull of two discs is that union when the radii vary linearly)."""
    X, Y = np.meshgrid(np.arange(0, 60, 0.5), np.arange(0, 40, 0.5))
    a, b, r1, r2 = np.array([10.0, 12.0]), np.array([48.0, 28.0]), 7.0, 3.0
    d = bd.sd_round_cone(X, Y, a, b, r1, r2)
    ts = np.linspace(0, 1, 400)
    inside = np.zeros(X.shape, bool)
    for t in ts:
        c = a + t * (b - a)
        inside |= np.hypot(X - c[0], Y - c[1]) <= r1 + t * (r2 - r1)
    far = np.abs(d) > 0.15         # away from the edge, where the sampled union is exact enough
    assert np.array_equal((d < 0)[far], inside[far])


def test_polygon_sdf_sign_and_distance():
    X, Y = np.meshgrid(np.arange(-5, 25, 0.25), np.arange(-5, 25, 0.25))
    square = [(0, 0), (20, 0), (20, 20), (0, 20)]
    d = bd.sd_polygon(X, Y, square)
    inside = (X > 0) & (X < 20) & (Y > 0) & (Y < 20)
    edge = np.minimum.reduce([np.abs(X), np.abs(X - 20), np.abs(Y), np.abs(Y - 20)])
    np.testing.assert_allclose(np.abs(d[inside]), edge[inside], atol=1e-9)
    assert (d[inside] < 0).all() and (d[~inside & (edge > 0)] > 0).all()


# ---------------------------------------------------------------------------------------------
# the body is not the tracker's model


def test_figure_silhouette_differs_from_the_trackers_capsules():
    """Same motion, same camera: the capsule path reproduces the old renderer's silhouette, the
    figure's differs from it by a measurable amount (mean IoU well below the capsules' own)."""
    env = _env(noise=0.0)
    m, _, fig_masks, _ = _clip(env, "walk", n=16)
    _, _, cap_masks, _ = _clip(env, "walk", n=16, figure=False)
    # oracle for the capsules: the old renderer (fqhma.data.render) at the same landmarks
    subject = sy.make_subject(SEED, 0)
    bg = wild.base_view(wild.background(env, SEED)).astype(np.float32)
    m1 = sy.Motion(**{**m.__dict__, "widths": {k: v * m.scale[0] for k, v in m.widths.items()},
                      "lengths": {k: v * m.scale[0] for k, v in m.lengths.items()}, "scale": None})
    _, old = rd.render_motion(m1, subject, bg, 0.0, 0.0, np.random.default_rng(0))
    assert iou(cap_masks, old).mean() > 0.95
    gap = iou(fig_masks, cap_masks).mean()
    assert 0.3 < gap < 0.8
    assert fig_masks.sum() != cap_masks.sum()


def test_figures_vary_per_subject_and_are_deterministic():
    cols = sy.make_subject(SEED, 0).colours
    a, b = bd.make_figure(SEED, 0, cols), bd.make_figure(SEED, 1, sy.make_subject(SEED, 1).colours)
    assert a == bd.make_figure(SEED, 0, cols)
    assert (a.shoulder, a.hip, a.limbs) != (b.shoulder, b.hip, b.limbs)
    assert a.shoulder > a.hip * 1.05          # shoulders wider than the hips
    tops = {bd.make_figure(SEED, i, cols, "varied").bottom for i in range(20)}
    assert {"skirt", "loose"} <= tops
    with pytest.raises(ValueError, match="outfit"):
        bd.make_figure(SEED, 0, cols, "gala")


# ---------------------------------------------------------------------------------------------
# what cameras do


def test_shadow_is_in_the_video_and_not_in_the_truth():
    import cv2

    env0 = _env(noise=0.0, shadow=0.0, shadow_direction=150.0, shadow_length=1.0, shadow_softness=0.0)
    env1 = _env(noise=0.0, shadow=0.6, shadow_direction=150.0, shadow_length=1.0, shadow_softness=0.0)
    _, f0, m0, _ = _clip(env0, "walk", n=10)
    _, f1, m1, _ = _clip(env1, "walk", n=10)
    assert np.array_equal(m0, m1)                        # the truth is the body alone
    darker = (f0.astype(int) - f1.astype(int)).mean(-1) > 20
    assert darker.sum() > 0.3 * m0.sum()                 # a shadow of a good part of the body's area
    core = np.stack([cv2.erode(k.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0 for k in m0])
    assert not (darker & core).any()                     # ... off the body (its edge pixels mix)
    # the body is drawn over its shadow (only a few partly covered pixels of thin parts can change)
    assert (f0[core] != f1[core]).any(-1).mean() < 0.005


def test_scale_changes_within_a_sequence_as_configured():
    env = _env(depth_change=2.0, style="ground", ground=0.7)
    for rep in (1, 2, 3):
        m, _, masks, _ = _clip(env, "walk", rep=rep, n=40)
        ratio = m.scale.max() / m.scale.min()
        assert 2.0 ** 0.5 - 1e-6 <= ratio <= 2.0 + 1e-6
        rows = [np.nonzero(k.any(1))[0] for k in masks[[0, -1]]]
        tall = np.array([r[-1] - r[0] + 1 for r in rows], float)
        s = m.scale[[0, -1]]
        assert tall[1] / tall[0] == pytest.approx(s[1] / s[0], rel=0.15)
        # the truth's lengths follow the scale: trunk length = |S - H| in every frame
        lm = m.landmarks()
        np.testing.assert_allclose(np.hypot(*(lm["S"] - lm["H"]).T), m.lengths["trunk"] * m.scale, rtol=1e-9)


def test_zoom_scales_body_and_background():
    env = _env(zoom=1.8, noise=0.0)
    m, f, _, _ = _clip(env, "wave2", n=40)
    z = m.camera["zoom"]
    assert z.max() / z.min() >= 1.8 ** 0.5 - 1e-6
    np.testing.assert_allclose(m.scale, z)               # a standing subject: the zoom alone
    still = f[np.argmin(z)].astype(int) - f[np.argmax(z)].astype(int)
    assert np.abs(still).mean() > 3                      # the background moved too


def test_partial_view_frames_are_recorded():
    env = _env(edges=1.0, noise=0.0)
    seen = []
    for i in range(4):
        m, _, masks, vis = _clip(env, "walk", i=i, n=40)
        area = masks.sum((1, 2))
        touches = masks[:, :, 0].any(1) | masks[:, :, -1].any(1)
        assert (vis[~touches] > 0.999).all()             # a body off the edges is wholly in view
        assert (vis <= 1.0).all() and (vis[area > 0] > 0).all()
        np.testing.assert_array_equal(m.camera["visible"], vis)
        seen.append((vis < 0.95).any())
    assert any(seen)
    table = sy.truth_table([m]).to_pandas()
    np.testing.assert_allclose(table["visible"], vis)


def test_rendering_is_deterministic():
    env = _env(shadow=0.4, zoom=1.3, shake=0.8, light_drift=0.1, edges=0.5, noise=4.0, grey=True)
    a = _clip(env, "jog", i=2, n=20)
    b = _clip(env, "jog", i=2, n=20)
    np.testing.assert_array_equal(a[1], b[1])
    np.testing.assert_array_equal(a[2], b[2])
    assert (a[1][..., 0] == a[1][..., 1]).all()          # a monochrome camera


def test_lossy_codec_decodes(tmp_path):
    from fqhma.data.video import read_frames

    env = _env(noise=4.0)
    _, frames, _, _ = _clip(env, "walk", n=12)
    path = tmp_path / "x.avi"
    rd.write_avi(path, frames, 25.0, "mp4v")
    back = read_frames(path, color="rgb")
    assert back.shape == frames.shape
    err = np.abs(back.astype(int) - frames.astype(int)).mean()
    assert 0.1 < err < 8.0                              # lossy, yet the same pictures


# ---------------------------------------------------------------------------------------------
# the stage: old environments unchanged, wild keys checked

#: sha256 of the decoded videos and true masks of the six sequences of ``_cfg`` in
#: tests/data/test_synthetic.py as rendered before the camera keys existed.
OLD_BYTES = "53877d834a4cc46af71dfca5789317796ca659817e2ecba1975c237ace75c724"


def _cfg(**wild_env):
    from tests.data.test_synthetic import _cfg as base

    cfg = base()
    if wild_env:
        cfg.synthetic.environments.W = OmegaConf.create(
            {"activities": ["walk"], "repetitions": 1, "body_height": 40.0, "noise": 5.0, "blur": 0.5,
             "style": "ground", **wild_env})
    return cfg


def test_stage_keeps_old_environments_and_writes_wild_truth(tmp_path, monkeypatch):
    from fqhma.io import load_masks
    from stages import synthesize

    monkeypatch.chdir(tmp_path)
    synthesize.run(_cfg(body="figure", shadow=0.4, edges=1.0, codec="mp4v", subjects=1, grey=True))
    root = tmp_path / "data/synthetic"
    h = hashlib.sha256()
    for sid in ["s01_walk_A_1", "s01_wave2_A_1", "s02_walk_A_1", "s02_wave2_A_1", "s01_run_B_1", "s02_run_B_1"]:
        h.update(rd.read_avi(root / f"videos/{sid}.avi").tobytes())
        h.update(load_masks(root / f"masks/{sid}.npz").tobytes())
    assert h.hexdigest() == OLD_BYTES
    idx = pq.read_table(root / "index.parquet").to_pandas()
    assert list(idx[idx.environment == "W"].sequence_id) == ["s01_walk_W_1"]   # subjects: 1
    truth = pq.read_table(root / "truth.parquet").to_pandas()
    for c in sy.CAMERA_COLUMNS:
        assert c in truth.columns
    old = truth[truth.environment != "W"]
    assert (old["scale"] == 1).all() and (old["visible"] == 1).all()
    w = truth[truth.environment == "W"]
    assert len(w) == int(idx.loc[idx.environment == "W", "n_frames"].iloc[0])
    assert (w["visible"] < 1).any()


@pytest.mark.parametrize("key,value", [("shadow", 2.0), ("body", "ghost"), ("zoom", 0.5),
                                       ("codec", "H264"), ("subjects", 5), ("grey", "yes"),
                                       ("exposure", 1.5), ("edge_visible", 0.0)])
def test_stage_rejects_bad_wild_keys_before_work(tmp_path, monkeypatch, key, value):
    from stages import synthesize
    from stages._common import ConfigError

    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError, match=f"synthetic.environments.W.{key}"):
        synthesize.run(_cfg(**{key: value}))
    assert not (tmp_path / "data").exists()


def test_wild_environment_is_detected():
    assert not sy.make_environment("A").wild and not sy.make_environment("B").wild
    assert sy.make_environment("A", shadow=0.2).wild and sy.make_environment("Q", body="figure").wild
    assert set(sy.WILD_KEYS) <= set(sy.Environment.__dataclass_fields__)
    assert sk.get_skeleton("full")  # the truth's skeleton


def test_edge_clips_begin_or_end_with_a_fragment_of_the_body():
    # the hip starts (ends) past the edge: the clip's end frame shows little of the body, and a higher
    # edge_visible keeps fewer frames
    ends, lengths = [], {}
    for ev in (0.3, 0.6):
        env = _env(edges=1.0, noise=0.0, edge_visible=ev)
        for i in range(4):
            m, _, masks, vis = _clip(env, "walk", i=i, n=40)
            lengths.setdefault(i, []).append(len(vis))
            if ev == 0.3:
                area = masks.sum((1, 2))
                whole = area[vis > 0.999]
                k = 0 if vis[0] < vis[-1] else -1
                ends.append(area[k] / np.median(whole) if len(whole) else area[k] / area.max())
    assert all(a >= b for a, b in lengths.values()) and any(a > b for a, b in lengths.values())
    assert np.median(ends) < 0.3


def test_edge_visible_is_checked():
    with pytest.raises(ValueError, match="edge_visible"):
        _env(edges=1.0, edge_visible=0.0)


def test_exposure_blurs_the_moving_body_and_keeps_its_truth():
    # the shutter open for most of the frame interval smears a runner along its path; the truth is
    # the body at the frame's instant, the same as without blur
    sharp_env, blur_env = _env(noise=0.0), _env(noise=0.0, exposure=0.8)
    _, f0, m0, v0 = _clip(sharp_env, "run", n=12)
    _, f1, m1, v1 = _clip(blur_env, "run", n=12)
    np.testing.assert_array_equal(m0, m1)
    np.testing.assert_array_equal(v0, v1)
    bg = wild.base_view(wild.background(sharp_env, SEED)).astype(float)
    touched0 = (np.abs(f0 - bg).max(-1) > 8).sum()
    touched1 = (np.abs(f1 - bg).max(-1) > 8).sum()
    assert touched1 > 1.1 * touched0                  # the smear covers more of the background
    gx0 = np.abs(np.diff(f0.astype(float).mean(-1), axis=2))[m0[:, :, 1:] | m0[:, :, :-1]].mean()
    gx1 = np.abs(np.diff(f1.astype(float).mean(-1), axis=2))[m1[:, :, 1:] | m1[:, :, :-1]].mean()
    assert gx1 < 0.9 * gx0                            # edges across the motion are softer


def _bar(lt):
    """A bright upright bar between the landmarks ``S`` and ``H`` (layers of fqhma.data.body)."""
    return [((200.0, 200.0, 200.0), [("cone", np.asarray(lt["S"], float), np.asarray(lt["H"], float), 2.0, 2.0)])]


def test_exposure_smears_the_first_and_last_frames_as_the_others():
    # a bar moving 6 px/frame: every frame's smear is as wide, the clip's ends included (the path is
    # extrapolated there, not clamped), centred on the frame's instant, whose sharp bar is the truth
    T = 5
    xs = 40.0 + 6.0 * np.arange(T)
    lm = {"S": np.stack([xs, np.full(T, 20.0)], 1), "H": np.stack([xs, np.full(T, 50.0)], 1)}
    widths, centres = [], []
    for t in range(T):
        pre, alpha, sharp, (x0, y0, w, h) = wild._exposed(_bar, lm, t, 1.0, 30.0)
        cols = np.flatnonzero(alpha[15 + 20 - y0] > 0.05) + x0
        widths.append(cols[-1] - cols[0])
        centres.append((alpha[15 + 20 - y0] * (np.arange(w) + x0)).sum() / alpha[15 + 20 - y0].sum())
        sharp_cols = np.flatnonzero(sharp[15 + 20 - y0]) + x0
        assert abs(sharp_cols.mean() - xs[t]) < 0.6
    assert max(widths) - min(widths) <= 1
    np.testing.assert_allclose(centres, xs, atol=0.3)
    still = wild._exposed(_bar, lm, 2, 0.0, 30.0)
    row = still[1][15 + 20 - still[3][1]]
    cols = np.flatnonzero(row > 0.05)
    assert min(widths) >= (cols[-1] - cols[0]) + 4     # smeared over about the frame's 6 px of travel


def test_pose_between_and_beyond_frames():
    lm = {"H": np.array([[0.0, 0.0], [2.0, 1.0], [4.0, 4.0]])}
    np.testing.assert_allclose(wild._pose_at(lm, 0.5, 3)["H"], [1.0, 0.5])
    np.testing.assert_allclose(wild._pose_at(lm, -0.25, 3)["H"], [-0.5, -0.25])
    np.testing.assert_allclose(wild._pose_at(lm, 2.25, 3)["H"], [4.5, 4.75])


#: sha256 of a grey, shaken, shadowed run entering or leaving, without and with a motion blur: a
#: change of the wild renderer's bytes must be meant (and the records made again).
WILD_BYTES = "3cc7b659c59cec05e2960dfede8a023bcea24374fb21f873067a29fba4bc74ca"


def test_wild_rendering_bytes_are_pinned():
    h = hashlib.sha256()
    for exposure in (0.0, 0.6):
        env = _env(shadow=0.4, shake=0.5, edges=1.0, exposure=exposure, noise=2.0, grey=True)
        _, f, k, v = _clip(env, "run", n=12)
        for a in (f, k, v):
            h.update(np.ascontiguousarray(a).tobytes())
    assert h.hexdigest() == WILD_BYTES
