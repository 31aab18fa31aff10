"""fqhma.skeleton: the documented angle conventions, against hand-computed poses."""
from __future__ import annotations

import numpy as np
import pytest

from fqhma import skeleton as sk

PI = np.pi


def _standing(**over):
    a = {"trunk": PI, "shoulder": PI / 2, "elbow": PI, "hip": PI, "knee": PI,
         "shoulder2": PI / 2, "elbow2": PI, "hip2": PI, "knee2": PI}
    a.update(over)
    return a


def test_reference_pose_is_upright_with_hanging_arms_and_straight_legs():
    L = sk.segment_lengths(100.0)
    p = sk.forward(_standing(), L)
    np.testing.assert_allclose(p["S"], [0, L["trunk"]], atol=1e-12)
    np.testing.assert_allclose(p["W"], [0, L["trunk"] - L["upper_arm"] - L["forearm"]], atol=1e-12)
    np.testing.assert_allclose(p["A"], [0, -L["thigh"] - L["shank"]], atol=1e-12)
    np.testing.assert_allclose(p["Hd"], [0, L["trunk"] + L["neck"]], atol=1e-12)


def test_documented_directions_lateral_up_and_forward():
    L = sk.segment_lengths(100.0)
    lateral = sk.forward(_standing(shoulder=PI, shoulder2=PI), L)   # both arms out to their own side
    assert lateral["E"][0] == pytest.approx(L["upper_arm"]) and lateral["E2"][0] == pytest.approx(-L["upper_arm"])
    up = sk.forward(_standing(shoulder=3 * PI / 2), L)
    assert up["E"][1] == pytest.approx(L["trunk"] + L["upper_arm"])
    fwd = sk.forward(_standing(hip=3 * PI / 2), L)                  # thigh forward = image right
    np.testing.assert_allclose(fwd["K"], [L["thigh"], 0], atol=1e-12)


def test_mirror_angle_gives_the_other_side_the_same_segment_directions():
    rng = np.random.default_rng(0)
    a = {j: rng.uniform(0, 2 * PI, 50) for j in sk.get_skeleton("full").joints}
    mirrored = dict(a)
    for j in ("shoulder", "elbow", "hip", "knee"):
        mirrored[j + "2"] = sk.mirror_angle(j, a[j])
    d = sk.segment_directions(mirrored)
    for s in ("upper_arm", "forearm", "thigh", "shank"):
        np.testing.assert_allclose(sk.angle_difference(d[s + "2"], d[s]), 0, atol=1e-9)
    for j in ("shoulder", "elbow", "hip", "knee"):  # an involution
        np.testing.assert_allclose(sk.angle_difference(sk.mirror_angle(j, sk.mirror_angle(j, a[j])), a[j]), 0,
                                   atol=1e-9)


def test_limits_stay_inside_the_cut_and_names_are_checked():
    for skel in sk.SKELETONS.values():
        for lo, hi in skel.limits.values():
            assert 0 < lo < hi < 2 * PI
    with pytest.raises(ValueError, match="half"):
        sk.get_skeleton("quarter")
    with pytest.raises(ValueError, match="no mirror"):
        sk.mirror_angle("trunk", 0.0)
