"""fqhma.likelihood: the row-span kernel against a brute-force rasteriser, and the likelihood's shape."""
from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage

from fqhma import likelihood as lk
from fqhma import skeleton as sk

H, W = 144, 180


def _random_caps(rng, n, inside=True):
    caps = np.empty((n, 11, 5))
    lo, hi = (25, W - 25) if inside else (-10, W + 10)
    caps[..., 0] = rng.uniform(lo, hi, (n, 11))
    caps[..., 1] = rng.uniform(25 if inside else -10, H - 25 if inside else H + 10, (n, 11))
    caps[..., 2] = caps[..., 0] + rng.normal(0, 8, (n, 11))
    caps[..., 3] = caps[..., 1] + rng.normal(0, 8, (n, 11))
    caps[..., 4] = rng.uniform(0.3, 6.0, (n, 11))
    caps[: n // 4, :3, 2] = caps[: n // 4, :3, 0]   # vertical segments
    caps[: n // 4, 3:5, 3] = caps[: n // 4, 3:5, 1]  # horizontal segments
    caps[: n // 4, 5, 2:4] = caps[: n // 4, 5, 0:2]  # discs
    return caps


def _oracle_stats(caps, mask, clip):
    """Independent per-pixel statistics on a padded canvas (so off-image pixels count too)."""
    pad = 40
    big = lk.rasterize(caps + np.array([pad, pad, pad, pad, 0]), (H + 2 * pad, W + 2 * pad))
    inside = np.zeros_like(big)
    inside[pad:pad + H, pad:pad + W] = True
    model = big[pad:pad + H, pad:pad + W]
    outline_big = big & ~ndimage.binary_erosion(big, border_value=0)
    outline = outline_big[pad:pad + H, pad:pad + W]
    edges = lk.silhouette_edges(mask)
    dt = np.minimum(ndimage.distance_transform_edt(~edges), clip)
    return np.array([big.sum(), (model & mask).sum(), outline.sum(), dt[outline].sum()], float)


def _blob_mask(rng):
    m = np.zeros((H, W), bool)
    for _ in range(4):
        y, x = rng.integers(20, H - 20), rng.integers(20, W - 20)
        m[y - rng.integers(3, 20):y + rng.integers(3, 20), x - rng.integers(3, 15):x + rng.integers(3, 15)] = True
    return m


def test_rasterize_is_distance_to_segment():
    # a horizontal capsule from (50, 60) to (80, 60), radius 5: known pixel count by rows
    m = lk.rasterize(np.array([[50.0, 60.0, 80.0, 60.0, 5.0]]), (H, W))
    expected = 0
    for dy in range(-5, 6):
        h = np.sqrt(25 - dy * dy)
        expected += (int(np.floor(80 + h)) - int(np.ceil(50 - h)) + 1)
    assert m.sum() == expected
    assert m[60, 50] and m[60, 85] and not m[60, 86] and m[55, 65] and not m[54, 65]


@pytest.mark.parametrize("inside", [True, False])
def test_kernel_matches_brute_force(inside):
    rng = np.random.default_rng(7 + inside)
    mask = _blob_mask(rng)
    frame = lk.prepare_frame(mask, 6.0)
    caps = _random_caps(rng, 40, inside)
    stats = lk.render_stats(caps, frame)
    for p in range(len(caps)):
        np.testing.assert_allclose(stats[p], _oracle_stats(caps[p], mask, 6.0), rtol=1e-9, atol=1e-6)


def test_prepare_frame_prefix_sums():
    rng = np.random.default_rng(3)
    mask = _blob_mask(rng)
    f = lk.prepare_frame(mask, 5.0)
    assert f.fg_area == mask.sum()
    unpacked = np.unpackbits(f.fg_bits.view(np.uint8), axis=1, bitorder="little")[:, :W]
    assert (unpacked == mask).all()
    dt = np.minimum(ndimage.distance_transform_edt(~lk.silhouette_edges(mask)), 5.0)
    np.testing.assert_allclose(f.dt, dt, atol=1e-4)
    empty = lk.prepare_frame(np.zeros((H, W), bool), 5.0)
    assert empty.fg_area == 0 and np.allclose(empty.dt, 5.0)


def test_loop_equals_vectorised_likelihood():
    rng = np.random.default_rng(11)
    mask = _blob_mask(rng)
    params = lk.LikelihoodParams(beta=10.0, w_edge=0.7, edge_clip=7.0)
    caps = np.concatenate([_random_caps(rng, 8, True), _random_caps(rng, 8, False)])
    a = lk.log_likelihood(caps, lk.prepare_frame(mask, params.edge_clip), params)
    b = lk.loop_log_likelihood(caps, mask, params)
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9)


def _body(angles, tx, ty, height=80.0, skel="full"):
    s = sk.get_skeleton(skel)
    L, R = lk.body_dimensions(height)
    a = {j: np.atleast_1d(np.asarray(angles[j], float)) for j in s.joints}
    return lk.particle_capsules(a, np.atleast_1d(tx), np.atleast_1d(ty), L, R, s)


POSE = {"trunk": np.pi, "shoulder": np.pi / 2 + 0.3, "elbow": np.pi + 0.4, "hip": np.pi + 0.4,
        "knee": np.pi - 0.3, "shoulder2": np.pi / 2 + 0.3, "elbow2": np.pi + 0.4, "hip2": np.pi + 0.4,
        "knee2": np.pi - 0.5}


def test_true_pose_scores_best_and_iou_one():
    caps = _body(POSE, 90.0, 75.0)
    mask = lk.rasterize(caps[0], (H, W))
    params = lk.LikelihoodParams()
    frame = lk.prepare_frame(mask, params.edge_clip)
    st = lk.render_stats(caps, frame)
    assert lk.iou_from_stats(st, frame.fg_area)[0] == 1.0
    # the truth scores strictly above shifted and bent poses, and the score falls with the shift
    shifts = [0, 1, 2, 4, 8]
    ll = [lk.log_likelihood(_body(POSE, 90.0 + d, 75.0), frame, params)[0] for d in shifts]
    assert all(a > b for a, b in zip(ll, ll[1:]))
    for j in POSE:
        bent = dict(POSE, **{j: POSE[j] + 0.4})
        assert lk.log_likelihood(_body(bent, 90.0, 75.0), frame, params)[0] < ll[0]


def test_half_skeleton_capsules_follow_forward_kinematics():
    half = sk.get_skeleton("half")
    caps = _body(POSE, 90.0, 75.0, skel="half")[0]
    L, _ = lk.body_dimensions(80.0)
    lm = sk.forward({j: np.array(POSE[j]) for j in half.joints}, L)
    assert caps.shape == (len(sk.capsules(half)) + 1, 5)
    for c, (_, a, b) in enumerate(sk.capsules(half)):
        np.testing.assert_allclose(caps[c, 2:4], sk.to_image(lm[b], 90.0, 75.0), atol=1e-9)


def test_capsules_follow_forward_kinematics():
    caps = _body(POSE, 90.0, 75.0)[0]
    L, _ = lk.body_dimensions(80.0)
    lm = sk.forward({j: np.array(v) for j, v in POSE.items()}, L)
    S = sk.to_image(lm["S"], 90.0, 75.0)
    np.testing.assert_allclose(caps[0, :2], [90.0, 75.0])   # trunk from the hip
    np.testing.assert_allclose(caps[0, 2:4], S)              # ... to the shoulder
    np.testing.assert_allclose(caps[-1, 4], L["head_radius"])
    # every capsule joins its two landmarks of fqhma.skeleton.forward; the head disc sits on Hd
    for c, (_, a, b) in enumerate(sk.capsules(sk.get_skeleton("full"))):
        np.testing.assert_allclose(caps[c, :2], sk.to_image(lm[a], 90.0, 75.0), atol=1e-9)
        np.testing.assert_allclose(caps[c, 2:4], sk.to_image(lm[b], 90.0, 75.0), atol=1e-9)
    np.testing.assert_allclose(caps[-1, :2], sk.to_image(lm["Hd"], 90.0, 75.0), atol=1e-9)
    assert caps.shape == (len(sk.capsules(sk.get_skeleton("full"))) + 1, 5)


def test_bad_input_is_refused():
    frame = lk.prepare_frame(np.zeros((H, W), bool), 5.0)
    with pytest.raises(ValueError, match="shape"):
        lk.render_stats(np.zeros((3, 4)), frame)
    with pytest.raises(ValueError, match="non-finite"):
        lk.render_stats(np.full((1, 2, 5), np.nan), frame)
    with pytest.raises(ValueError, match="edge_clip"):
        lk.LikelihoodParams(edge_clip=0)
    with pytest.raises(ValueError, match="2-D"):
        lk.prepare_frame(np.zeros((2, 3, 4), bool), 5.0)


def test_empty_silhouette_is_finite():
    params = lk.LikelihoodParams()
    frame = lk.prepare_frame(np.zeros((H, W), bool), params.edge_clip)
    ll = lk.log_likelihood(_body(POSE, 90.0, 75.0), frame, params)
    assert np.isfinite(ll).all()
    far = lk.log_likelihood(_body(POSE, 1e4, -1e4), frame, params)  # wholly off the image
    assert np.isfinite(far).all()
