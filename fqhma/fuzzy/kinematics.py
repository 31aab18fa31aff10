"""Crisp and fuzzy qualitative forward kinematics of the body's chains (Sec. II-D, eqs. 9-14).

Crisp form: the product of exponentials ``g(theta) = exp(xi_1 (theta_1 - theta_1^0)) ... exp(xi_k
(theta_k - theta_k^0)) g(0)`` (eq. 12 read as a product: docs/paper-reading.md §4), with revolute twists
``xi = (-omega x q, omega)`` (eq. 10) about axes along the camera's z axis. The reference
configuration ``theta^0`` is the upright pose of :mod:`fqhma.skeleton` (trunk up, arms and legs
straight down); in it the joints sit at the hip, the shoulder ``S`` and the elbow ``E``, and at the
hip and the knee ``K``. The second side of the full skeleton turns the other way (``omega = -z``), as
its angle convention mirrors the first. The result equals :func:`fqhma.skeleton.forward`.

Fuzzy qualitative form: four-tuple joint angles (orientation states of the unit circle times
``2 pi``) are propagated through the same chain: segment directions are fuzzy sums of the joint
angles, their sines and cosines are the exact ranges at the 0-cut and the 1-cut (linear between, as
the rest of the arithmetic), lengths are normalised by the chain's total length, and each landmark's
fuzzy position is mapped back onto the translation states (its fuzzy distance from the hip) and the
orientation states (its fuzzy direction from the hip) by the possibility of each state.
"""
from __future__ import annotations

import numpy as np

from fqhma.fuzzy.circle import CHAIN_SEGMENTS, UnitCircle
from fqhma.fuzzy.numbers import FuzzyNumber, QuantitySpace
from fqhma.skeleton import TWO_PI, Chain, get_skeleton

#: Joint angles of the reference configuration g(0): the upright pose, limbs straight down (radians).
REFERENCE_ANGLES = {"trunk": np.pi, "shoulder": 0.5 * np.pi, "elbow": np.pi, "hip": np.pi, "knee": np.pi}

#: Direction (radians, fqhma.skeleton convention) of each segment in the reference configuration g(0).
REFERENCE_DIRECTIONS = {"trunk": np.pi, "upper_arm": 0.0, "forearm": 0.0, "thigh": 0.0, "shank": 0.0}

#: Direction of each joint's rotation axis along z: the second side mirrors the first.
AXIS_SIGN = {"trunk": 1.0, "shoulder": 1.0, "elbow": 1.0, "hip": 1.0, "knee": 1.0,
             "shoulder2": -1.0, "elbow2": -1.0, "hip2": -1.0, "knee2": -1.0}


# --------------------------------------------------------------------------- twists and exponentials
def hat(xi) -> np.ndarray:
    """The 4x4 matrix ``xi^ = [[omega^, v], [0, 0]]`` of twists ``xi = (v, omega)`` of shape ``(..., 6)``."""
    xi = np.asarray(xi, dtype=float)
    v, w = xi[..., :3], xi[..., 3:]
    out = np.zeros(xi.shape[:-1] + (4, 4))
    out[..., 0, 1], out[..., 0, 2] = -w[..., 2], w[..., 1]
    out[..., 1, 0], out[..., 1, 2] = w[..., 2], -w[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -w[..., 1], w[..., 0]
    out[..., :3, 3] = v
    return out


def revolute_twist(omega, q) -> np.ndarray:
    """Twist ``(-omega x q, omega)`` (eq. 10) of a revolute joint about unit axis ``omega`` through ``q``."""
    omega = np.asarray(omega, dtype=float)
    q = np.asarray(q, dtype=float)
    omega, q = np.broadcast_arrays(omega, q)
    return np.concatenate([-np.cross(omega, q), omega], axis=-1)


def exp_twist(xi, theta) -> np.ndarray:
    """``exp(xi^ theta)`` in closed form (Rodrigues), batched: ``xi (..., 6)`` with unit or zero ``omega``.

    For a revolute twist through ``q`` this is ``[[R, (I - R) q], [0, 1]]``.
    """
    xi = np.asarray(xi, dtype=float)
    th = np.asarray(theta, dtype=float)
    xi, th = np.broadcast_arrays(xi, th[..., None])
    th = th[..., 0]
    v, w = xi[..., :3], xi[..., 3:]
    W = hat(np.concatenate([np.zeros_like(w), w], axis=-1))[..., :3, :3]
    s, c = np.sin(th)[..., None, None], np.cos(th)[..., None, None]
    eye = np.eye(3)
    R = eye + s * W + (1.0 - c) * (W @ W)
    wv = np.cross(w, v)
    p = np.einsum("...ij,...j->...i", eye - R, wv) + w * np.sum(w * v, axis=-1, keepdims=True) * th[..., None]
    rot = np.linalg.norm(w, axis=-1, keepdims=True) > 0
    p = np.where(rot, p, v * th[..., None])  # a zero omega is a pure translation
    out = np.zeros(th.shape + (4, 4))
    out[..., :3, :3] = np.where(rot[..., None], R, eye)
    out[..., :3, 3] = p
    out[..., 3, 3] = 1.0
    return out


def chain_model(chain: Chain, lengths: dict):
    """Twists, reference angles and reference landmarks of ``chain`` (eqs. 13-14 in our conventions).

    ``lengths``: segment name -> pixels, arrays broadcastable to ``B``. Returns ``(xis (B, k, 6),
    theta0 (k,), p0 (B, k_landmarks, 4) homogeneous)``; landmark ``i`` follows joint ``i``.
    """
    L = {k: np.asarray(lengths[k], dtype=float) for k in chain.segments}
    B = np.broadcast_shapes(*(v.shape for v in L.values()))
    L = {k: np.broadcast_to(v, B) for k, v in L.items()}
    zero = np.zeros(B)
    pts, y = [], zero
    if chain.name.startswith("arm"):
        # S above the hip, then E and W straight down from S
        y = L["trunk"]
        pts.append(y)
        y = y - L["upper_arm"]
        pts.append(y)
        y = y - L["forearm"]
        pts.append(y)
        axes = [zero, pts[0], pts[1]]
    else:
        y = -L["thigh"]
        pts.append(y)
        y = y - L["shank"]
        pts.append(y)
        axes = [zero, pts[0]]
    q = np.stack([np.stack([zero, a, zero], axis=-1) for a in axes], axis=-2)  # (B, k, 3)
    omega = np.array([[0.0, 0.0, AXIS_SIGN[j]] for j in chain.joints])
    xis = revolute_twist(omega, q)
    p0 = np.stack([np.stack([zero, p, zero, np.ones(B)], axis=-1) for p in pts], axis=-2)
    theta0 = np.array([REFERENCE_ANGLES[j.rstrip("2")] for j in chain.joints])
    return xis, theta0, p0


def poe_forward(angles: dict, lengths: dict, skeleton="full") -> dict:
    """Crisp forward kinematics by the product of exponentials (eqs. 11-14 as read in docs/paper-reading.md §4).

    ``angles``: joint -> radians and ``lengths``: segment -> pixels, broadcastable to ``B``.
    Returns landmark -> world position relative to the hip ``B + (2,)`` (pixels, y up), as
    :func:`fqhma.skeleton.forward`; ``H`` is the hip (zeros).
    """
    sk = get_skeleton(skeleton) if isinstance(skeleton, str) else skeleton
    out = {}
    for ch in sk.chains:
        xis, theta0, p0 = chain_model(ch, lengths)
        th = np.stack(np.broadcast_arrays(*[np.asarray(angles[j], dtype=float) for j in ch.joints]), axis=-1)
        B = np.broadcast_shapes(th.shape[:-1], xis.shape[:-2])
        G = np.broadcast_to(np.eye(4), B + (4, 4))
        for k in range(len(ch.joints)):
            G = G @ exp_twist(xis[..., k, :], th[..., k] - theta0[k])
            lm = ch.landmarks[k]
            if lm not in out:
                out[lm] = np.einsum("...ij,...j->...i", G, np.broadcast_to(p0[..., k, :], B + (4,)))[..., :2]
    out["H"] = np.zeros_like(out["S"])
    return out


# --------------------------------------------------------------------------- fuzzy qualitative form
def _contains(lo, hi, c):
    """Whether ``[lo, hi]`` holds a point ``c + 2 pi k`` for some integer k."""
    return np.floor((hi - c) / TWO_PI) >= np.ceil((lo - c) / TWO_PI)


def _interval_sin(lo, hi):
    """Exact range of ``sin`` over ``[lo, hi]`` (radians)."""
    s1, s2 = np.sin(lo), np.sin(hi)
    full = (hi - lo) >= TWO_PI
    mn = np.where(full | _contains(lo, hi, 1.5 * np.pi), -1.0, np.minimum(s1, s2))
    mx = np.where(full | _contains(lo, hi, 0.5 * np.pi), 1.0, np.maximum(s1, s2))
    return mn, mx


def fuzzy_sin(x: FuzzyNumber) -> FuzzyNumber:
    """``sin`` of a fuzzy angle (radians): exact ranges at the 0-cut and the 1-cut, linear between."""
    c = _interval_sin(*x.core)
    s = _interval_sin(*x.support)
    return FuzzyNumber.from_cuts(c, (np.minimum(s[0], c[0]), np.maximum(s[1], c[1])))


def fuzzy_cos(x: FuzzyNumber) -> FuzzyNumber:
    """``cos`` of a fuzzy angle (radians), as :func:`fuzzy_sin` of ``x + pi/2``."""
    return fuzzy_sin(x + 0.5 * np.pi)


def _box_distance(xlo, xhi, ylo, yhi):
    """Range of the distance from the origin over the box ``[xlo, xhi] x [ylo, yhi]``."""
    dx = np.where(xlo > 0, xlo, np.where(xhi < 0, -xhi, 0.0))
    dy = np.where(ylo > 0, ylo, np.where(yhi < 0, -yhi, 0.0))
    return np.hypot(dx, dy), np.hypot(np.maximum(np.abs(xlo), np.abs(xhi)), np.maximum(np.abs(ylo), np.abs(yhi)))


def _direction(x, y):
    """Direction ``phi`` (radians) of world vectors in the skeleton's convention (from down, CCW)."""
    return np.arctan2(x, -y)


def _box_direction(box, ref):
    """Range of directions over a box, unwrapped around ``ref``: ``(lo, hi, holds_origin)``."""
    xlo, xhi, ylo, yhi = box
    holds = (xlo <= 0) & (xhi >= 0) & (ylo <= 0) & (yhi >= 0)
    rel = np.stack([np.mod(_direction(cx, cy) - ref + np.pi, TWO_PI) - np.pi
                    for cx in (xlo, xhi) for cy in (ylo, yhi)])
    return ref + rel.min(axis=0), ref + rel.max(axis=0), holds


def fuzzy_direction(x: FuzzyNumber, y: FuzzyNumber) -> FuzzyNumber:
    """Fuzzy direction (radians, unwrapped around the support's centre) of the fuzzy point ``(x, y)``.

    Exact ranges over the box of the 0-cut and of the 1-cut; a box that holds the origin gives
    every direction (a support 2 pi wide).
    """
    sup = (*x.support, *y.support)
    cor = (*x.core, *y.core)
    ref = _direction(0.5 * (sup[0] + sup[1]), 0.5 * (sup[2] + sup[3]))
    # a box that holds the origin has no meaningful centre direction: centre on the core's instead
    s_lo, s_hi, s_holds = _box_direction(sup, ref)
    ref_c = _direction(0.5 * (cor[0] + cor[1]), 0.5 * (cor[2] + cor[3]))
    ref = np.where(s_holds, ref_c, ref)
    s_lo, s_hi, _ = _box_direction(sup, ref)
    c_lo, c_hi, c_holds = _box_direction(cor, ref)
    s_lo, s_hi = np.where(s_holds, ref - np.pi, s_lo), np.where(s_holds, ref + np.pi, s_hi)
    c_lo, c_hi = np.where(c_holds, ref - np.pi, c_lo), np.where(c_holds, ref + np.pi, c_hi)
    return FuzzyNumber.from_cuts((c_lo, c_hi), (np.minimum(s_lo, c_lo), np.maximum(s_hi, c_hi)))


def state_possibility(fz: FuzzyNumber, space: QuantitySpace, periodic: bool = False) -> np.ndarray:
    """Possibility of each state of ``space`` for a fuzzy value ``fz`` (normalised): ``fz.shape + (n,)``.

    ``periodic``: the value lives on a circle of period 1 (orientation), so shifted copies count.
    """
    p = space.params
    st = FuzzyNumber(p[:, 0], p[:, 1], p[:, 2], p[:, 3])
    f = fz[..., None]
    out = st.possibility(f)
    if periodic:
        for k in (-1.0, 1.0):
            out = np.maximum(out, FuzzyNumber(st.a + k, st.b + k, st.alpha, st.beta).possibility(f))
    return out


def angle_states(states, circle: UnitCircle | None = None) -> FuzzyNumber:
    """Fuzzy joint angles (radians) of orientation states (1-based): the state's four-tuple times 2 pi
    (less the circle's orientation shift)."""
    return (circle or UnitCircle()).state_angles(states)


def fuzzy_forward(angles: dict, lengths: dict, skeleton="full", circle: UnitCircle | None = None) -> dict:
    """Fuzzy qualitative forward kinematics (Sec. II-D): four-tuples through the chains, back to states.

    ``angles``: joint -> :class:`FuzzyNumber` in radians, or integer orientation states (1-based,
    converted with :func:`angle_states` on ``circle``); ``lengths``: segment -> pixels (crisp). Returns landmark ->
    dict with ``x``, ``y`` (fuzzy world position relative to the hip in units of the chain's total
    length), ``distance`` (fuzzy, normalised, clipped to [0, 1]), ``direction`` (fuzzy, radians),
    ``translation`` ``(..., s)`` and ``orientation`` ``(..., r)`` state possibilities, and the
    1-based ``translation_state`` / ``orientation_state`` of the centre of the position's core
    (always a state of non-zero possibility).
    """
    sk = get_skeleton(skeleton) if isinstance(skeleton, str) else skeleton
    circ = circle or UnitCircle()
    fa = {j: (v if isinstance(v, FuzzyNumber) else angle_states(v, circ)) for j, v in angles.items()}
    out = {}
    for ch in sk.chains:
        total = sum(np.asarray(lengths[k], dtype=float) for k in CHAIN_SEGMENTS[ch.name])
        xs = FuzzyNumber.crisp(0.0)
        ys = FuzzyNumber.crisp(0.0)
        turn = FuzzyNumber.crisp(0.0)
        for k, (j, seg) in enumerate(zip(ch.joints, ch.segments)):
            # segment direction = its direction in g(0) plus the signed joint rotations up to it
            turn = turn + AXIS_SIGN[j] * (fa[j] - REFERENCE_ANGLES[j.rstrip("2")])
            phi = turn + REFERENCE_DIRECTIONS[seg]
            lk = np.asarray(lengths[seg], dtype=float) / total
            # u(phi) = (sin phi, -cos phi)
            xs = xs + fuzzy_sin(phi) * lk
            ys = ys - fuzzy_cos(phi) * lk
            lm = ch.landmarks[k]
            if lm in out:
                continue
            dlo0, dhi0 = _box_distance(*xs.support, *ys.support)
            dlo1, dhi1 = _box_distance(*xs.core, *ys.core)
            dist = FuzzyNumber.from_cuts((np.clip(dlo1, 0, 1), np.clip(dhi1, 0, 1)),
                                         (np.clip(dlo0, 0, 1), np.clip(dhi0, 0, 1)))
            direc = fuzzy_direction(xs, ys)
            tp = state_possibility(dist, circ.translation)
            op = state_possibility(direc * (1.0 / TWO_PI) + circ.orientation_shift, circ.orientation, periodic=True)
            # back to one state each: that of the centre of the fuzzy position's core (the argmax
            # of the possibilities is often a tie over several states)
            cx, cy = 0.5 * (xs.core[0] + xs.core[1]), 0.5 * (ys.core[0] + ys.core[1])
            t_state = circ.translation.state(np.clip(np.hypot(cx, cy), 0.0, 1.0))
            o_state = circ.orientation.state(circ.normalize_orientation(_direction(cx, cy)))
            out[lm] = {"x": xs, "y": ys, "distance": dist, "direction": direc,
                       "translation": tp, "orientation": op,
                       "translation_state": t_state, "orientation_state": o_state}
    return out
