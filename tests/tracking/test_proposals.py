"""fqhma.tracking.proposals: the data-driven jumps of the tracker's local search, checked by forward kinematics
(fqhma.skeleton's landmarks) and on silhouettes rendered from known poses."""
from __future__ import annotations

import numpy as np
import pytest

from fqhma.tracking import likelihood as lk
from fqhma.tracking import proposals as pr
from fqhma import skeleton as sk
from fqhma.tracking import filter as tr
from tests.tracking.test_tracking import FULL, _render, _standing

HALF = sk.get_skeleton("half")


def _idx(name):
    return 2 + FULL.joint_index(name)


def test_two_link_solutions_reach_the_target():
    rng = np.random.default_rng(3)
    model = tr.BodyModel(FULL, 70.0, tr.TrackerParams())
    l1, l2 = model.lengths["upper_arm"], model.lengths["forearm"]
    S = np.array([50.0, 40.0])
    for _ in range(40):
        ang, r = rng.uniform(0, 2 * np.pi), rng.uniform(abs(l1 - l2) + 0.5, l1 + l2 - 0.5)
        target = S + r * np.array([np.sin(ang), np.cos(ang)])  # image: phi 0 is down (+y)
        straight, *bent = pr.two_link_solutions(S, target, l1, l2)
        np.testing.assert_allclose(straight, [ang, ang] if ang <= np.pi else [ang - 2 * np.pi] * 2, atol=1e-9)
        for pu, pl in bent:
            wrist = S + l1 * np.array([np.sin(pu), np.cos(pu)]) + l2 * np.array([np.sin(pl), np.cos(pl)])
            np.testing.assert_allclose(wrist, target, atol=1e-9)


def _proposes(propose, model, truth, x, dims):
    """``propose`` from ``x`` on the silhouette of ``truth``: a clearly better state, scored as it
    says, that differs from ``x`` in ``dims`` only; from the truth itself, nothing to change."""
    frame = lk.prepare_frame(_render(model, truth), 8.0)
    score = model.loglik(x[None], frame)[0]
    y, s = propose(x, score, model, frame)
    assert s > score + 1.0
    np.testing.assert_allclose(model.loglik(y[None], frame)[0], s)
    np.testing.assert_array_equal(np.delete(y, dims), np.delete(x, dims))
    y2, _ = propose(truth, model.loglik(truth[None], frame)[0], model, frame)
    np.testing.assert_array_equal(y2, truth)
    return y


@pytest.mark.parametrize("second", [False, True])
def test_arm_proposals_find_a_raised_arm_the_state_misses(second):
    model = tr.BodyModel(FULL, 80.0, tr.TrackerParams())
    lateral_up = 1.2 * np.pi  # an arm raised a little above lateral, its elbow straight
    # (equal angles on both sides are a mirror image: the second arm goes up on the other side)
    truth = _standing(model, **({"shoulder2": lateral_up} if second else {"shoulder": lateral_up}))
    x = _standing(model)  # both arms hanging: the raised arm is left uncovered
    y = _proposes(pr.arm_proposals, model, truth, x, [3, 4, 7, 8])  # the arms only
    # one of the two arms (they are alike to a silhouette) now ends at the raised wrist
    raised = model.landmarks_image(truth[None])["W2" if second else "W"][0]
    lm = model.landmarks_image(y[None])
    assert min(np.hypot(*(lm[w][0] - raised)) for w in ("W", "W2")) < 2.5


@pytest.mark.parametrize("limb", ["arm", "leg"])
@pytest.mark.parametrize("second", [False, True])
def test_set_limb_puts_that_limbs_own_end_on_the_target(limb, second):
    """Each limb's joint angles from absolute directions, checked by forward kinematics: that limb's
    wrist or ankle reaches the target, the other side's stays where it was."""
    rng = np.random.default_rng(5)
    model = tr.BodyModel(FULL, 70.0, tr.TrackerParams())
    arm = limb == "arm"
    j1, j2, seg1, seg2, end, base_lm = (("shoulder", "elbow", "upper_arm", "forearm", "W", "S") if arm
                                        else ("hip", "knee", "thigh", "shank", "A", "H"))
    side = "2" if second else ""
    i, k = _idx(j1 + side), _idx(j2 + side)
    l1, l2 = model.lengths[seg1], model.lengths[seg2]
    other = end + ("" if second else "2")
    for _ in range(30):
        x = _standing(model)
        x[2] = rng.uniform(0.7 * np.pi, 1.3 * np.pi)  # a leaning trunk (it moves the arms, not the legs)
        lm0 = model.landmarks_image(x[None])
        base = lm0[base_lm][0]
        ang, r = rng.uniform(0, 2 * np.pi), rng.uniform(0.3, 0.95) * (l1 + l2)
        target = base + r * np.array([np.sin(ang), np.cos(ang)])
        for p1, p2 in pr.two_link_solutions(base, target, l1, l2)[1:]:
            y = x.copy()
            if arm:
                pr.set_arm(y, (i, k, second), p1, p2, x[2])
            else:
                pr.set_leg(y, (i, k, second), p1, p2)
            lm = model.landmarks_image(y[None])
            np.testing.assert_allclose(lm[end + side][0], target, atol=1e-9)
            np.testing.assert_allclose(lm[other][0], lm0[other][0])


@pytest.mark.parametrize("second", [False, True])
def test_leg_proposals_find_a_shank_kicked_back(second):
    """A stride's back leg with its shank kicked up behind: a state with that leg swung forward
    instead leaves the foot uncovered, and the proposal puts that leg's ankle on it."""
    model = tr.BodyModel(FULL, 80.0, tr.TrackerParams(), facing=1)
    truth = _standing(model)
    if second:  # mirrored angles: the same thigh back and shank up behind on the other side
        truth[_idx("hip2")], truth[_idx("knee2")] = np.pi + 0.3, np.pi + 1.6
    else:
        truth[_idx("hip")], truth[_idx("knee")] = np.pi - 0.3, np.pi - 1.6
    x = _standing(model)
    x[_idx("hip2" if second else "hip")] = np.pi + (-0.25 if second else 0.25)  # that leg forward
    x[_idx("hip" if second else "hip2")] = truth[_idx("hip" if second else "hip2")]
    y = _proposes(pr.leg_proposals, model, truth, x, [_idx(j) for j in ("hip", "knee", "hip2", "knee2")])
    foot = model.landmarks_image(truth[None])["A2" if second else "A"][0]
    lm = model.landmarks_image(y[None])
    # that leg (the other one, moved there, would leave its own place uncovered)
    assert np.hypot(*(lm["A2" if second else "A"][0] - foot)) < 3.0

def _random_pose(model, rng):
    x = _standing(model, tx=rng.uniform(70, 110), ty=rng.uniform(60, 90))
    x[2] = rng.uniform(0.85, 1.15) * np.pi
    for j, lo, hi in (("hip", 0.7, 1.3), ("hip2", 0.7, 1.3), ("shoulder", 0.2, 1.2), ("shoulder2", 0.2, 1.2),
                      ("elbow", 0.6, 1.0), ("elbow2", 0.6, 1.0)):
        x[_idx(j)] = rng.uniform(lo, hi) * np.pi
    x[_idx("knee")] = rng.uniform(0.55, 0.97) * np.pi   # facing right: knee <= pi
    x[_idx("knee2")] = rng.uniform(1.03, 1.45) * np.pi  # and mirrored
    return x


@pytest.mark.parametrize("facing", [1, 0])
def test_root_candidates_hold_the_feet_the_shoulders_and_the_arms(facing):
    rng = np.random.default_rng(7)
    model = tr.BodyModel(FULL, 80.0, tr.TrackerParams(), facing=facing)
    dirs = sk.segment_directions
    for _ in range(10):
        x = _random_pose(model, rng)
        C = pr.root_candidates(x, model)
        n_moves, n_turns = len(pr.ROOT_STEPS) ** 2 - 1, len(pr.TRUNK_STEPS)
        bends = 1 if facing else 4
        assert C.shape == (n_moves * bends + n_turns, model.dim)
        lm0 = model.landmarks_image(x[None])
        lm = model.landmarks_image(C)
        d0 = dirs(model.angles(x[None]))
        d = dirs(model.angles(C))
        moves = slice(0, n_moves * bends)
        # hips on the grid, feet where they were (where the leg reaches them: else stretched towards)
        steps = np.array(pr.ROOT_STEPS) * model.height
        off = C[moves, :2] - x[:2]
        assert np.all(np.isclose(off[:, :, None], steps).any(axis=2))
        assert not np.any(np.all(np.isclose(off, 0.0), axis=1))
        reach = model.lengths["thigh"] + model.lengths["shank"]
        for a in ("A", "A2"):
            dist = np.hypot(*(lm0[a][0] - C[moves, :2]).T)
            near = dist < reach - 1e-3
            assert near.sum() >= 5  # (a hip moved up from a straight leg cannot keep the foot)
            np.testing.assert_allclose(lm[a][moves][near], np.broadcast_to(lm0[a][0], (near.sum(), 2)), atol=1e-9)
            np.testing.assert_allclose(np.hypot(*(lm[a][moves][~near] - C[moves][~near, :2]).T), reach, rtol=1e-6)
        # the trunk points from the new hip at the old shoulder; the arms keep their directions
        toward = lm0["S"][0] - C[moves, :2]
        np.testing.assert_allclose(np.mod(d["trunk"][moves] - np.arctan2(toward[:, 0], toward[:, 1]) + 1, 2 * np.pi),
                                   1.0, atol=1e-9)
        for seg in ("upper_arm", "forearm", "upper_arm2", "forearm2"):
            np.testing.assert_allclose(np.mod(d[seg] - d0[seg] + 1, 2 * np.pi), 1.0, atol=1e-9)
        if facing:  # the knees bend the way the facing allows
            ok = model.clip(np.mod(C, 2 * np.pi))
            for j in ("knee", "knee2"):
                np.testing.assert_allclose(ok[moves, _idx(j)], np.mod(C[moves, _idx(j)], 2 * np.pi), atol=1e-9)
        else:  # every combination of the two legs' bends, once
            knees = np.round(np.mod(C[moves][:, [_idx("knee"), _idx("knee2")]], 2 * np.pi), 9)
            assert len({tuple(k) for k in knees}) == n_moves * 4
        # trunk turns: about the hip, the arms and legs unchanged
        turns = slice(n_moves * bends, None)
        np.testing.assert_allclose(d["trunk"][turns] - d0["trunk"][0], pr.TRUNK_STEPS, atol=1e-9)
        np.testing.assert_array_equal(C[turns, :2], np.broadcast_to(x[:2], (n_turns, 2)))
        for seg in ("upper_arm", "forearm", "thigh", "shank", "thigh2", "shank2"):
            np.testing.assert_allclose(np.mod(d[seg][turns] - d0[seg] + 1, 2 * np.pi), 1.0, atol=1e-9)


def test_root_candidates_of_the_half_skeleton():
    model = tr.BodyModel(HALF, 80.0, tr.TrackerParams(), facing=-1)
    x = np.array([90.0, 80.0] + [np.pi] * HALF.n_joints)
    x[2 + HALF.joint_index("shoulder")] = 0.5 * np.pi
    x[2 + HALF.joint_index("knee")] = 1.2 * np.pi  # facing left: knee >= pi
    C = pr.root_candidates(x, model)
    assert C.shape == (24 + len(pr.TRUNK_STEPS), model.dim)  # one leg, one bend per hip move
    A0 = model.landmarks_image(x[None])["A"][0]
    near = np.hypot(*(A0 - C[:24, :2]).T) < model.lengths["thigh"] + model.lengths["shank"] - 1e-3
    assert near.sum() >= 5
    lm = model.landmarks_image(C[:24][near])
    np.testing.assert_allclose(lm["A"], np.broadcast_to(A0, (near.sum(), 2)), atol=1e-9)
    k = np.mod(C[:24, 2 + HALF.joint_index("knee")], 2 * np.pi)
    assert np.all(k >= np.pi - 0.1 - 1e-9)  # facing left


def test_root_proposals_find_a_crouch():
    """Knees bent and the hip lowered, the feet where they were: from the straight-legged state the
    hip moves, each joint alone would lift a foot or the head."""
    model = tr.BodyModel(FULL, 80.0, tr.TrackerParams(), facing=1)
    x = _standing(model)
    x[_idx("knee")], x[_idx("knee2")] = 0.92 * np.pi, 1.08 * np.pi  # a little bent, facing right
    h = model.height
    H = x[:2] + np.array([-0.04, 0.04]) * h  # down and back
    truth = x.copy()
    truth[:2] = H
    for (hi, ki, second), a in (((_idx("hip"), _idx("knee"), False), "A"), ((_idx("hip2"), _idx("knee2"), True), "A2")):
        ankle = model.landmarks_image(x[None])[a][0]
        sols = pr.two_link_solutions(H, ankle, model.lengths["thigh"], model.lengths["shank"])[1:]
        for ps, pv in sols:
            y = truth.copy()
            pr.set_leg(y, (hi, ki, second), ps, pv)
            if np.allclose(model.clip(np.mod(y, 2 * np.pi))[ki], np.mod(y[ki], 2 * np.pi)):
                truth = y
                break
    toward = model.landmarks_image(x[None])["S"][0] - H
    pr.turn_trunk(truth, model, np.arctan2(toward[0], toward[1]))
    truth = np.mod(truth, 2 * np.pi)
    truth[:2] = H
    frame = lk.prepare_frame(_render(model, truth), 8.0)
    score = model.loglik(x[None], frame)[0]
    y, s = pr.root_proposals(x, score, model, frame)
    assert s > score + 1.0
    np.testing.assert_allclose(y[:2], H, atol=1e-9)
    np.testing.assert_allclose(model.landmarks_image(y[None])["K"][0], model.landmarks_image(truth[None])["K"][0], atol=1e-6)
