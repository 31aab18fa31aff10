"""Crisp product of exponentials vs scipy's expm and the closed form; the fuzzy form contains the crisp one."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

from fqhma import skeleton as sk
from fqhma.fuzzy.circle import UnitCircle, chain_length
from fqhma.fuzzy.kinematics import chain_model, exp_twist, fuzzy_forward, fuzzy_sin, hat, poe_forward, revolute_twist
from fqhma.fuzzy.numbers import FuzzyNumber


def test_exp_twist_matches_scipy_expm():
    rng = np.random.default_rng(0)
    w = rng.normal(size=(30, 3))
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    w[:3] = 0  # pure translations too
    xi = np.concatenate([rng.normal(size=(30, 3)) * 40, w], axis=1)
    th = rng.uniform(-7, 7, 30)
    got = exp_twist(xi, th)
    for k in range(30):
        assert np.allclose(got[k], expm(hat(xi[k]) * th[k]), atol=1e-9, rtol=0)


@pytest.mark.parametrize("skeleton", ["half", "full"])
def test_poe_matches_expm_product_and_skeleton_forward(skeleton):
    rng = np.random.default_rng(1)
    skel = sk.get_skeleton(skeleton)
    B = 12
    ang = {j: rng.uniform(0, 2 * np.pi, B) for j in skel.joints}
    L = sk.segment_lengths(rng.uniform(40, 200, B))
    got = poe_forward(ang, L, skeleton)
    ref = sk.forward(ang, L)
    for ch in skel.chains:
        xis, theta0, p0 = chain_model(ch, L)
        for b in range(B):
            G = np.eye(4)
            for k, j in enumerate(ch.joints):
                G = G @ expm(hat(xis[b, k]) * (ang[j][b] - theta0[k]))
                lm = ch.landmarks[k]
                assert np.allclose((G @ p0[b, k])[:2], got[lm][b], atol=1e-9, rtol=0)
                assert np.allclose(got[lm][b], ref[lm][b], atol=1e-9, rtol=0)


def test_twist_is_minus_omega_cross_q():
    xi = revolute_twist([0, 0, 1], [0, 2.0, 0])
    assert np.allclose(xi, [2.0, 0, 0, 0, 0, 1])  # -(z x (0,2,0)) = (2, 0, 0)


def test_fuzzy_sin_contains_sin_of_members():
    rng = np.random.default_rng(2)
    a = rng.uniform(-10, 10, 300)
    f = FuzzyNumber(a, a + rng.uniform(0, 3, 300), rng.uniform(0, 2, 300), rng.uniform(0, 2, 300))
    s = fuzzy_sin(f)
    for level, (lo, hi) in ((0, f.support), (1, f.core)):
        x = lo[:, None] + (hi - lo)[:, None] * np.linspace(0, 1, 4001)  # a dense grid with both ends
        slo, shi = s.cut(level)
        assert np.all((np.sin(x) >= slo[:, None] - 1e-12) & (np.sin(x) <= shi[:, None] + 1e-12))
        # tight: the bounds are attained (to the grid's resolution)
        assert np.allclose(np.sin(x).max(axis=1), shi, atol=1e-5)
        assert np.allclose(np.sin(x).min(axis=1), slo, atol=1e-5)


@pytest.mark.parametrize("skeleton,offset", [("half", 0.0), ("full", 0.0), ("full", 0.5)])
def test_fuzzy_kinematics_contains_crisp_poses_drawn_inside_the_states(skeleton, offset):
    rng = np.random.default_rng(3)
    skel = sk.get_skeleton(skeleton)
    circ = UnitCircle(orientation_offset=offset)
    qs = circ.orientation
    B = 3000
    states = {j: rng.integers(1, qs.n + 1, B) for j in skel.joints}
    L = sk.segment_lengths(rng.uniform(50, 150, B))
    fz = fuzzy_forward(states, L, skeleton, circ)
    p = qs.params
    chains = {lm: ch.name for ch in reversed(skel.chains) for lm in ch.landmarks}
    for where in ("support", "core"):
        ang = {}
        for j, s in states.items():
            a, b, al, be = p[s - 1].T
            lo, hi = (a - al, b + be) if where == "support" else (a, b)
            ang[j] = (rng.uniform(lo, hi) - circ.orientation_shift) * 2 * np.pi
        crisp = sk.forward(ang, L)
        for lm, res in fz.items():
            tot = chain_length(chains[lm], L)
            x, y = crisp[lm][:, 0] / tot, crisp[lm][:, 1] / tot
            level = 0.0 if where == "support" else 1.0
            for fzv, v in ((res["x"], x), (res["y"], y), (res["distance"], np.hypot(x, y))):
                lo, hi = fzv.cut(level)
                assert np.all((v >= lo - 1e-12) & (v <= hi + 1e-12)), (lm, where)
            # the crisp landmark's own states are possible
            t_state = circ.translation.state(np.clip(np.hypot(x, y), 0, 1))
            o_state = qs.state(circ.normalize_orientation(np.arctan2(x, -y)))
            tp = np.take_along_axis(res["translation"], t_state[:, None] - 1, 1)[:, 0]
            op = np.take_along_axis(res["orientation"], o_state[:, None] - 1, 1)[:, 0]
            assert np.all(tp > 0) and np.all(op > 0), (lm, where)
            if where == "core":  # the crisp point is in the result's core: possibility >= its membership
                assert np.all(tp >= circ.translation.state_membership(np.clip(np.hypot(x, y), 0, 1)) - 1e-9)
        for lm, res in fz.items():  # the reported state is always a possible one
            ts = np.take_along_axis(res["translation"], res["translation_state"][:, None] - 1, 1)
            os_ = np.take_along_axis(res["orientation"], res["orientation_state"][:, None] - 1, 1)
            assert np.all(ts >= 0.5 - 1e-9) and np.all(os_ >= 0.5 - 1e-9)


def test_fuzzy_kinematics_of_crisp_angles_is_the_crisp_result():
    rng = np.random.default_rng(4)
    skel = sk.get_skeleton("full")
    ang = {j: rng.uniform(0, 2 * np.pi, 20) for j in skel.joints}
    L = sk.segment_lengths(np.full(20, 100.0))
    fz = fuzzy_forward({j: FuzzyNumber.crisp(v) for j, v in ang.items()}, L, "full")
    crisp = sk.forward(ang, L)
    circ = UnitCircle(orientation_offset=0.0)
    for lm, res in fz.items():
        tot = chain_length("arm" if lm in ("S", "E", "W", "E2", "W2") else "leg", L)
        assert np.allclose(res["x"].a, crisp[lm][:, 0] / tot) and np.allclose(res["x"].b, res["x"].a)
        d = np.hypot(*(crisp[lm] / tot[:, None]).T)
        assert np.array_equal(res["translation_state"], circ.translation.state(np.clip(d, 0, 1)))
