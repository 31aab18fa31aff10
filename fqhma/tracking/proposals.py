"""Data-driven proposals for the tracker's per-frame local search (:mod:`fqhma.tracking.filter`).

The condensation filter explores by small random steps and the local search by small grids; some of
what a body does is out of their reach in one frame. Each proposal here builds a few candidate states
from the best particle ``x`` and the frame's silhouette, scores them all at once, and returns the best
of them when it beats ``x`` (``(state, score)``; otherwise ``x`` and its score unchanged):

* :func:`arm_proposals`: an arm moved onto the arm the silhouette shows and the model leaves uncovered
  (a wave outruns the dynamics, and a thin arm is a needle no grid finds);
* :func:`leg_proposals`: a leg moved onto the foot the silhouette shows and the model leaves uncovered
  (a shank kicked back in a stride, a stance leg the model has lifted);
* :func:`root_proposals`: the hip moved with the feet kept where they are and the trunk aimed at the
  old shoulder, and the trunk turned about the hip; the arms keep their directions (a crouch, a
  lean). The state is hierarchical: a step of the hip or the trunk alone moves every limb hanging
  from it, so a grid over one coordinate at a time cannot follow a body that bends at several
  joints together.

Limbs are placed by two-link inverse kinematics (:func:`two_link_solutions`). Directions ``phi`` are
those of :mod:`fqhma.skeleton` (radians, 0 down, pi/2 image right); positions are image pixels.
"""
from __future__ import annotations

import numba as nb
import numpy as np

from fqhma.tracking import likelihood as lk
from fqhma import skeleton as sk

#: Each arm's and each leg's two joints (the skeleton has the second side only when ``full``).
ARMS = (("shoulder", "elbow"), ("shoulder2", "elbow2"))
LEGS = (("hip", "knee"), ("hip2", "knee2"))

#: Hip steps of :func:`root_proposals` per axis, in body heights (chosen on the synthetic data:
#: 0.02 steps alone reach too little, 0.03 / 0.06 did no better).
ROOT_STEPS = (-0.04, -0.02, 0.0, 0.02, 0.04)
#: Trunk turns of :func:`root_proposals` (rad).
TRUNK_STEPS = (-0.2, -0.1, -0.05, 0.05, 0.1, 0.2)

_LAYOUTS: dict = {}


def _layout(skeleton: sk.Skeleton):
    """Capsule indices (fqhma.skeleton.capsules order) of the arms, of the capsule ending at each
    landmark (``S``: the trunk, ``W``: a forearm, ``A``: a shank, ...), and of the drawn capsules that
    are not an arm's (the head included); computed once per skeleton (the tracker asks every frame)."""
    lay = _LAYOUTS.get(skeleton.name)
    if lay is None:
        caps = sk.capsules(skeleton)
        arm = [c for c, (k, _, _) in enumerate(caps) if k in ("upper_arm", "forearm")]
        end = {b: c for c, (_, _, b) in enumerate(caps)}
        rest = [c for c in range(len(caps) + 1) if c not in arm]  # (+ 1: the head)
        lay = _LAYOUTS[skeleton.name] = (np.array(arm, np.int64), end, np.array(rest, np.int64))
    return lay


def _limbs(model, pairs):
    """``(first joint index, second joint index, second side?)`` in the state of each limb of ``pairs``
    the model's skeleton has (cached on the model)."""
    key = ("limbs", pairs)
    limbs = model._plans.get(key)
    if limbs is None:
        names = model.names
        limbs = model._plans[key] = [(names.index(a), names.index(b), a.endswith("2")) for a, b in pairs
                                     if a in names]
    return limbs


@nb.njit(cache=True)
def _free_pixels(mask, body, Sx, Sy, d_lo, d_hi, out):
    """Offsets ``(dx, dy)`` from ``(Sx, Sy)`` of the ``mask`` pixels at a distance in ``(d_lo, d_hi]``
    outside every capsule of ``body`` (C, 5) (a pixel centre within a capsule's radius of its segment
    is inside, as :func:`fqhma.tracking.likelihood.rasterize`), into ``out``; returns their number."""
    H, W = mask.shape
    i0, i1 = max(0, int(np.floor(Sy - d_hi))), min(H - 1, int(np.ceil(Sy + d_hi)))
    j0, j1 = max(0, int(np.floor(Sx - d_hi))), min(W - 1, int(np.ceil(Sx + d_hi)))
    n = 0
    for i in range(i0, i1 + 1):
        for j in range(j0, j1 + 1):
            if not mask[i, j]:
                continue
            dx, dy = j - Sx, i - Sy
            d2 = dx * dx + dy * dy
            if d2 <= d_lo * d_lo or d2 > d_hi * d_hi:
                continue
            inside = False
            for c in range(body.shape[0]):
                ax, ay, ex, ey, r = body[c, 0], body[c, 1], body[c, 2], body[c, 3], body[c, 4]
                vx, vy = ex - ax, ey - ay
                L2 = vx * vx + vy * vy
                t = 0.0
                if L2 > 0:
                    t = min(max(((j - ax) * vx + (i - ay) * vy) / L2, 0.0), 1.0)
                qx, qy = j - ax - t * vx, i - ay - t * vy
                if qx * qx + qy * qy <= r * r:
                    inside = True
                    break
            if not inside:
                out[n, 0], out[n, 1] = dx, dy
                n += 1
    return n


def free_pixels(mask: np.ndarray, body: np.ndarray, centre, d_lo: float, d_hi: float) -> np.ndarray:
    """``(n, 2)`` offsets (image px) from ``centre`` of the silhouette pixels at a distance in
    ``(d_lo, d_hi]`` that no capsule of ``body`` (C, 5) covers."""
    side = int(2 * d_hi) + 3
    out = np.empty((side * side, 2))
    n = _free_pixels(mask, np.ascontiguousarray(body, float), float(centre[0]), float(centre[1]),
                     float(d_lo), float(d_hi), out)
    return out[:n]


def two_link_solutions(base, target, l1: float, l2: float):
    """Absolute directions ``(phi first link, phi second link)`` (radians) of the two-link chain from
    ``base`` reaching ``target`` (image px; clamped into reach): straight, then both bends."""
    vx, vy = target[0] - base[0], target[1] - base[1]
    theta = np.arctan2(vx, vy)  # image (dx, dy) -> phi: 0 down, pi/2 image right
    r = float(np.clip(np.hypot(vx, vy), abs(l1 - l2) + 1e-6, l1 + l2 - 1e-6))
    a = np.arccos(np.clip((l1 * l1 + r * r - l2 * l2) / (2 * l1 * r), -1.0, 1.0))
    out = [(theta, theta)]
    for sgn in (1.0, -1.0):
        p1 = theta + sgn * a
        ex, ey = l1 * np.sin(p1), l1 * np.cos(p1)
        out.append((p1, np.arctan2(vx - ex, vy - ey)))
    return out


def set_arm(x: np.ndarray, arm, pu: float, pl: float, pt: float) -> None:
    """Set in state ``x`` the joints of ``arm`` ``(shoulder index, elbow index, second side?)`` so that
    its upper arm and forearm point along ``pu`` and ``pl`` with the trunk at ``pt`` (absolute
    directions, rad): fqhma.skeleton.segment_directions solved for the joints (not wrapped)."""
    i, j, second = arm
    if second:
        x[i], x[j] = pt - pu - 0.5 * np.pi, pu - pl + np.pi
    else:
        x[i], x[j] = pu - pt - 0.5 * np.pi, pl - pu + np.pi


def set_leg(x: np.ndarray, leg, ps: float, pv: float) -> None:
    """Set in state ``x`` the joints of ``leg`` ``(hip index, knee index, second side?)`` so that its
    thigh and shank point along ``ps`` and ``pv`` (absolute directions, rad; not wrapped)."""
    i, j, second = leg
    if second:
        x[i], x[j] = np.pi - ps, ps - pv + np.pi
    else:
        x[i], x[j] = ps + np.pi, pv - ps + np.pi


def turn_trunk(x: np.ndarray, model, trunk) -> None:
    """Set the trunk angle of state(s) ``x`` (D,) or (K, D) to ``trunk`` (rad; one, or (K,)), the arms
    keeping their directions."""
    names = model.names
    i = names.index("trunk")
    d = trunk - x[..., i]
    x[..., i] = trunk
    if "shoulder" in names:
        x[..., names.index("shoulder")] -= d
    if "shoulder2" in names:
        x[..., names.index("shoulder2")] += d


def _best(x: np.ndarray, score: float, cands, model, frame: lk.Frame, keep_root: bool = True):
    """The best of the candidate states (wrapped into their ranges, clipped to the limits) if it beats
    ``score``, else ``(x, score)``."""
    C = np.array(cands, dtype=float)
    X = model.wrap(C)
    X[:, :2] = x[:2] if keep_root else C[:, :2]
    X = model.clip(X)
    ll = model.loglik(X, frame)
    k = int(np.argmax(ll))
    if ll[k] > score:
        return X[k], float(ll[k])
    return x, score


# ----------------------------------------------------------------------------------------------
# Arms


def arm_targets(caps: np.ndarray, model, frame: lk.Frame, min_pixels: float) -> list:
    """Where the silhouette shows an arm beyond the model's trunk, head and legs (the model's capsules
    ``caps`` (C, 5), its arms left out: the search then also sees an arm the model already covers):
    per side of the trunk's axis at most one wrist target ``(x, y)`` (image px).

    The silhouette pixels within an arm's reach of the shoulder ``S``, more than an arm's width away
    from the model without its arms (along the model's flanks the silhouette is its width's error, not
    an arm), are split by the side of the trunk's axis they lie on; a side with at least
    ``min_pixels`` of them gives a target: the mean of its pixels in the farthest decile of distance
    from ``S`` (the hand).
    """
    body = caps[_layout(model.skeleton)[2]]  # (a copy: the arms left out)
    body[:, 4] += 2.0 * model.radii["upper_arm"]
    reach = model.lengths["upper_arm"] + model.lengths["forearm"]
    Hx, Hy, Sx, Sy = caps[0, :4].tolist()  # the trunk's capsule runs from the hip H to the shoulder S
    off = free_pixels(frame.mask, body, (Sx, Sy), 0.5 * model.lengths["upper_arm"], 1.05 * reach)
    targets = []
    if len(off) < min_pixels:
        return targets  # (neither side can have enough)
    dx, dy = off[:, 0], off[:, 1]
    d = np.hypot(dx, dy)
    side = np.sign((Sx - Hx) * dy - (Sy - Hy) * dx)
    for sgn in (-1.0, 1.0):
        on = side == sgn
        if np.count_nonzero(on) < min_pixels:
            continue
        far = d[on] >= np.quantile(d[on], 0.9)
        targets.append(np.array([Sx + dx[on][far].mean(), Sy + dy[on][far].mean()]))
    return targets


def arm_proposals(x: np.ndarray, score: float, model, frame: lk.Frame, min_fraction: float = 0.5):
    """``x`` with its arms moved onto the arms the silhouette shows and the model misses, when that
    scores better than ``score``; returns ``(state, score)``.

    Each side's target (:func:`arm_targets`) is tried with each arm, in each two-link solution, and
    both arms at once on two targets. ``min_fraction``: a side needs ``min_fraction`` x the forearm's
    drawn area of pixels.
    """
    arms = _limbs(model, ARMS)
    l1, l2 = model.lengths["upper_arm"], model.lengths["forearm"]
    min_pixels = min_fraction * 2.0 * model.radii["forearm"] * l2
    caps = model.state_capsules(x)
    targets = arm_targets(caps, model, frame, min_pixels)
    if not targets:
        return x, score
    S = caps[0, 2:4]
    end = _layout(model.skeleton)[1]
    pt = x[model.names.index("trunk")]
    configs = [two_link_solutions(S, t, l1, l2) for t in targets]
    cands = []
    for arm in arms:
        for cf in configs:
            for pu, pl in cf:
                y = x.copy()
                set_arm(y, arm, pu, pl, pt)
                cands.append(y)
    if len(arms) == 2 and len(configs) == 2:
        # both arms at once, each to the target nearer its wrist: the arms are interchangeable to
        # the silhouette, and swapping them between frames would break the track's continuity
        W1, W2 = caps[end["W"], 2:4], caps[end["W2"], 2:4]
        cost = [np.hypot(*(W1 - targets[a])) + np.hypot(*(W2 - targets[1 - a])) for a in (0, 1)]
        a = int(np.argmin(cost))
        for pu0, pl0 in configs[a]:
            for pu1, pl1 in configs[1 - a]:
                y = x.copy()
                set_arm(y, arms[0], pu0, pl0, pt)
                set_arm(y, arms[1], pu1, pl1, pt)
                cands.append(y)
    if model.params.shoulder_stop == "up":
        # an arm does not pass over the head: no jump from one side of the stop to the other (in the
        # range, a move of more than pi). Otherwise the two arms, overlapping above the head, would
        # change sides there (both come down as they went up: the silhouette cannot tell them apart)
        C = model.wrap(np.array(cands))
        sh = [a[0] for a in arms]
        cands = C[np.all(np.abs(C[:, sh] - x[sh]) <= np.pi, axis=1)]
        if not len(cands):
            return x, score
    return _best(x, score, cands, model, frame)


# ----------------------------------------------------------------------------------------------
# Legs


def leg_target(caps: np.ndarray, model, frame: lk.Frame, min_pixels: float):
    """Where the silhouette shows a foot the model (capsules ``caps`` (C, 5)) misses: an ankle target
    ``(x, y)`` (image px), or None.

    The silhouette pixels within a leg's reach of the hip ``H``, on the far side of the hip from the
    shoulder, and more than a shank's width away from the whole model (along its outline the
    silhouette is the drawn widths' error), count if there are at least ``min_pixels``; the target is
    the mean of those in the farthest decile of distance from ``H`` (the foot).
    """
    body = np.array(caps, dtype=float)
    body[:, 4] += model.radii["shank"]
    reach = model.lengths["thigh"] + model.lengths["shank"]
    Hx, Hy, Sx, Sy = caps[0, :4].tolist()
    off = free_pixels(frame.mask, body, (Hx, Hy), 0.5 * model.lengths["thigh"], 1.05 * reach)
    off = off[off @ np.array([Sx - Hx, Sy - Hy]) < 0]
    if len(off) < max(min_pixels, 1):
        return None
    d = np.hypot(off[:, 0], off[:, 1])
    far = off[d >= np.quantile(d, 0.9)]
    return np.array([Hx, Hy]) + far.mean(axis=0)


def leg_proposals(x: np.ndarray, score: float, model, frame: lk.Frame, min_fraction: float = 0.5):
    """``x`` with a leg moved onto the foot the silhouette shows and the model misses
    (:func:`leg_target`), each leg tried in each two-link solution, when that scores better than
    ``score``; returns ``(state, score)``. ``min_fraction``: the uncovered pixels must be at least
    ``min_fraction`` x the shank's drawn area."""
    legs = _limbs(model, LEGS)
    l1, l2 = model.lengths["thigh"], model.lengths["shank"]
    caps = model.state_capsules(x)
    target = leg_target(caps, model, frame, min_fraction * 2.0 * model.radii["shank"] * l2)
    if target is None or not legs:
        return x, score
    cands = []
    for leg in legs:
        for ps, pv in two_link_solutions(caps[0, :2], target, l1, l2):
            y = x.copy()
            set_leg(y, leg, ps, pv)
            cands.append(y)
    return _best(x, score, cands, model, frame)


def root_proposals(x: np.ndarray, score: float, model, frame: lk.Frame,
                   steps=ROOT_STEPS, trunk_steps=TRUNK_STEPS):
    """``x`` with its hip moved (the feet held, the trunk aimed at the old shoulder), or its trunk
    turned (:func:`root_candidates`; the arms keep their directions), when that scores better than
    ``score``; returns ``(state, score)``."""
    return _best(x, score, root_candidates(x, model, steps, trunk_steps), model, frame, keep_root=False)


def root_candidates(x: np.ndarray, model, steps=ROOT_STEPS, trunk_steps=TRUNK_STEPS) -> np.ndarray:
    """Candidate states (K, D) (joints not wrapped) around ``x``: hip moves, then trunk turns.

    Hip moves: every ``(dx, dy)`` of ``steps`` x ``steps`` (body heights) but ``(0, 0)``; each leg
    re-solved by two-link inverse kinematics to keep its ankle where it was, the trunk aimed from
    the new hip at the old shoulder, the arms keeping their directions. With the body's facing known
    each leg takes the bend its knee limits allow, otherwise both bends of both legs are tried. A
    crouch is the hip going down and back while the feet stay. Trunk turns: each of ``trunk_steps``
    (rad) about the hip, the arms keeping their directions.
    """
    dx, dy, it, arms, leg, ankle_caps, s_cap, bends, trunk_dt = _root_plan(model, steps, trunk_steps)
    x = np.asarray(x, float)
    caps = model.state_capsules(x)
    X = np.empty((dx.size * bends + trunk_dt.size, model.dim))
    _hip_moves(x, dx, dy, it, arms, leg, caps[s_cap, 2:4], caps[ankle_caps, 2:4], model.lengths["thigh"],
               model.lengths["shank"], model.lo, model.hi, bool(model.facing), X)
    T = X[dx.size * bends:]  # the trunk turns, all at once
    T[:] = x
    turn_trunk(T, model, x[it] + trunk_dt)
    return X


def _root_plan(model, steps, trunk_steps):
    """The constants of :func:`root_candidates` for one body model (its skeleton, height, facing):
    the hip moves (px), the trunk and shoulder indices, the legs, the capsules ending at the ankles
    and at the shoulder, the bends per move, the trunk turns. Cached on the model (asked every frame)."""
    key = ("root", tuple(steps), tuple(trunk_steps))
    plan = model._plans.get(key)
    if plan is None:
        names = model.names
        legs = _limbs(model, LEGS)
        end = _layout(model.skeleton)[1]
        g = np.asarray(steps, float) * model.height
        dx, dy = (v.ravel() for v in np.meshgrid(g, g))
        move = (dx != 0) | (dy != 0)
        leg = np.array([(i, j, second) for i, j, second in legs], np.int64).reshape(-1, 3)
        ankle_caps = np.array([end["A2" if second else "A"] for _, _, second in legs], np.int64)
        arms = np.array([names.index(a) if a in names else -1 for a in ("shoulder", "shoulder2")], np.int64)
        bends = 1 if model.facing else 2 ** len(legs)
        plan = (np.ascontiguousarray(dx[move]), np.ascontiguousarray(dy[move]), names.index("trunk"), arms, leg,
                ankle_caps, end["S"], bends, np.asarray(trunk_steps, float))
        model._plans[key] = plan
    return plan


@nb.njit(cache=True)
def _hip_moves(x, dx, dy, it, arms, legs, S, ankles, l1, l2, lo, hi, facing, out):
    """The hip moves of :func:`root_candidates` into ``out`` (M x bends, D): per move, the hip at
    ``x[:2] + (dx, dy)``, the trunk aimed at ``S``, the arms (state indices ``arms``, -1 absent)
    turned back by as much, each leg ``(hip, knee, second?)`` of ``legs`` on its ankle of ``ankles``:
    with ``facing`` the bend within the knee's limits (the nearer one if neither), otherwise every
    combination of bends (rows: move-major, the first leg's bend next)."""
    nleg = legs.shape[0]
    bends = 1 if facing else 2 ** nleg
    r_lo, r_hi = abs(l1 - l2) + 1e-6, l1 + l2 - 1e-6
    two_pi = 2.0 * np.pi
    hip = np.empty((nleg, 2))
    knee = np.empty((nleg, 2))
    for m in range(dx.shape[0]):
        hx, hy = x[0] + dx[m], x[1] + dy[m]
        d = np.arctan2(S[0] - hx, S[1] - hy) - x[it]
        for g in range(nleg):
            vx, vy = ankles[g, 0] - hx, ankles[g, 1] - hy
            theta = np.arctan2(vx, vy)
            r = min(max(np.hypot(vx, vy), r_lo), r_hi)
            a = np.arccos(min(max((l1 * l1 + r * r - l2 * l2) / (2 * l1 * r), -1.0), 1.0))
            for b in range(2):
                ps = theta + (a if b == 0 else -a)
                pv = np.arctan2(vx - l1 * np.sin(ps), vy - l1 * np.cos(ps))
                if legs[g, 2]:
                    hip[g, b], knee[g, b] = np.pi - ps, ps - pv + np.pi
                else:
                    hip[g, b], knee[g, b] = ps + np.pi, pv - ps + np.pi
        for c in range(bends):
            row = m * bends + c
            for k in range(x.shape[0]):
                out[row, k] = x[k]
            out[row, 0], out[row, 1] = hx, hy
            out[row, it] += d
            if arms[0] >= 0:
                out[row, arms[0]] -= d
            if arms[1] >= 0:
                out[row, arms[1]] += d
            for g in range(nleg):
                i, j = legs[g, 0], legs[g, 1]
                if facing:
                    best, b = np.inf, 0
                    for bb in range(2):
                        kk = knee[g, bb] % two_pi
                        o = max(lo[j] - kk, 0.0) + max(kk - hi[j], 0.0)
                        if o < best:
                            best, b = o, bb
                else:
                    b = (c >> (nleg - 1 - g)) & 1
                out[row, i], out[row, j] = hip[g, b], knee[g, b]
