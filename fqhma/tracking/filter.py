"""Condensation tracking of the articulated skeleton (Sec. II-B, eqs. 1-2; docs/paper-reading.md §6).

State ``phi_t`` of every particle: the hip position ``(tx, ty)`` (image pixels, y down) and the joint
angles of the skeleton (radians, conventions of :mod:`fqhma.skeleton`), with their velocities
(pixels/frame, rad/frame). Dynamics: constant velocity plus Gaussian noise, joint limits enforced (a
joint that hits its limit stops there). An upper arm's range stops where it is held out level on one
side, or (``shoulder_stop: up``) where it points straight up (:data:`SHOULDER_STOPS`). Weights
``w_i ~ p(O_t | x_i)`` from the silhouette likelihood of :mod:`fqhma.tracking.likelihood`, normalised;
systematic resampling driven by the caller's seed.

Each frame (default) the best particle is also refined by a few rounds of local search (each limb's
two joints on a small grid, the torso's coordinates one at a time), and the result replaces the
weakest particle (a hybrid of condensation and local optimisation, as in "smart" particle filters;
``refine: 0`` is plain condensation). Before that search (default) the best particle is also tried
with data-driven jumps (:mod:`fqhma.tracking.proposals`): its arms on the arms the silhouette shows and the
model leaves uncovered (a wave outruns the dynamics, and a thin arm is a needle no grid finds), a
leg on an uncovered foot (a shank kicked back), and its hip moved with the feet held and the trunk
aimed at the old shoulder (a crouch bends hip, knees and trunk at once, which no search of one limb
at a time follows). Weights are the likelihood times a soft pose prior (a joint bent past a free
range pays a quadratic penalty, an upper arm a tilt towards hanging, :class:`PriorParams`): a
silhouette alone cannot tell a leg folded away behind the body from one overlapping the other leg,
nor where an arm hidden by the trunk points. Finally (default) the
per-frame estimates are smoothed over past and future frames (Savitzky-Golay, :func:`smooth_estimates`),
the velocities taken from the same fit. Options: a fraction of particles with
wider noise on one body part; partitioned sampling (torso, then each limb: noise, weights,
resampling in turn); annealed layers.

Filtering starts at the first frame whose silhouette is whole (clear of the image border: a body
entering the view is cut) and runs forward; the frames before it are filtered backwards in time from
that frame's posterior. The body's segment lengths come from its height, estimated over all whole
silhouettes from the head's top to the sole (:func:`sequence_height`: arms raised above the head do
not count) and refined, with the drawn widths, by the initial pose search, which finds the starting position and
angles automatically (a manual initial pose may be given instead). Knees bend one way: a body
that travels faces the way it goes (:func:`travel_facing`); for one that stays in place the search
tries it facing right and facing left and keeps the knee limits of the better fit. Frames whose
silhouette is empty (or too small) are
coasted on the dynamics and flagged ``lost``; so are frames where the estimate's overlap with the
silhouette falls below a threshold. The output never contains NaN.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, replace
from typing import ClassVar

import numba as nb
import numpy as np

from fqhma import skeleton as sk
from fqhma.config import (BOOLEAN, MAPPING, Spec, build, check_fields, from_config, integer, invalid, is_int, number,
                          one_of, param)
from fqhma.tracking import likelihood as lk
from fqhma.tracking.proposals import ARMS, LEGS, arm_proposals, leg_proposals, root_proposals
from fqhma.tracking.resampling import SCHEMES, resample

#: Keys of ``len_<k>`` columns.
LENGTH_KEYS = ("trunk", "upper_arm", "forearm", "thigh", "shank", "head_radius", "neck")

#: Angle convention stored in the tracks' schema metadata.
ANGLE_CONVENTION = (
    "radians in [0, 2 pi), fqhma.skeleton: phi measured from the downward direction counter-clockwise "
    "(world y up); trunk upright = pi; shoulder arm down = pi/2; elbow/knee straight = pi; hip thigh "
    "down = pi, forward (image right) = 3 pi/2; second side mirrored"
)


# ----------------------------------------------------------------------------------------------
# Parameters


@dataclass(frozen=True)
class NoiseParams:
    """Standard deviations of the dynamics' Gaussian noise per frame (pixels, radians)."""

    GROUP: ClassVar[str] = "tracking.noise"

    translation: float = param(1.0, number(0, unit="px"))            # on tx and ty
    angle: float = param(0.06, number(0, unit="rad"))                 # on limb joints
    trunk: float = param(0.02, number(0, unit="rad"))                 # on the trunk angle
    translation_velocity: float = param(0.5, number(0, unit="px/frame"))
    angle_velocity: float = param(0.04, number(0, unit="rad/frame"))
    wide_fraction: float = param(0.0, number(0, 1))  # fraction of particles whose noise is wide_factor times wider
    wide_factor: float = param(4.0, number(0))

    def __post_init__(self):
        check_fields(self)


#: Rules for the frame the filter starts from (:func:`start_frame`).
STARTS = ("height", "first")
#: How the body's height is measured (:attr:`InitParams.height`).
HEIGHTS = ("sequence", "first")

#: Facing of the body in the image: +1 right, -1 left, 0 unknown. Facing right, a knee bends its
#: shank backwards: ``knee < pi`` and (mirrored) ``knee2 > pi`` (synthetic truth agrees). ``auto``:
#: the way the body travels (:func:`travel_facing`), else as ``pose``: the initial pose search tries both
#: (with a manual initial pose, ``auto`` and ``pose`` leave the knees free: facing 0).
FACINGS = {"auto": None, "pose": "pose", "right": 1, "left": -1, "none": 0}


@dataclass(frozen=True)
class InitParams:
    """Automatic initialisation: body height from the first silhouettes, then a pose search."""

    GROUP: ClassVar[str] = "tracking.init"

    height_frames: int = param(10, integer(1, unit="frames"))  # first non-empty frames (height: first; and the initial velocity)
    height: str = param("sequence", one_of(HEIGHTS))  # sequence (head-top to sole over all whole frames) | first (boxes)
    height_percentile: float = param(75.0, number(0, 100))  # sequence: percentile of the per-frame heights
    head_width: float = param(0.11, number(0, 1, hi_open=True))  # sequence: a row's run narrower than this x its box height is an arm
    samples: int = param(3000, integer(1))  # random poses of the first search round
    rounds: int = param(6, integer(0))      # refinement rounds (shrinking Gaussian around the best poses)
    keep: int = param(60, integer(1))       # poses kept between rounds
    sweeps: int = param(3, integer(0))      # shape, limb and coordinate sweeps on the best pose
    grid: int = param(24, integer(1))       # grid values per joint in a sweep (limbs: grid x grid)
    spread: float = param(0.05, number(0, unit="rad; px for translation: times 20"))  # initial particle spread
    pose: dict | None = param(None, MAPPING.or_null().with_words("null or a mapping {tx, ty, height, <joint>: rad}"))
    facing: str = param("auto", one_of(FACINGS))  # auto (travel, else pose) | pose (search both) | right | left | none
    facing_travel: float = param(0.5, number(0, unit="body heights"))  # auto: travel needed to face that way (and to count as travelling for prior.arm_exclusion_scope and likelihood.thin_scope)
    shape: bool = param(True, BOOLEAN)   # also search the body's height and limb/trunk width scales
    facing_slack: float = param(0.1, number(0, math.pi, hi_open=True, unit="rad"))  # a knee may bend the wrong way past straight
    start: str = param("height", one_of(STARTS))  # height (of the first height_frames whole frames, the one whose box is nearest the body's height) | first

    def __post_init__(self):
        check_fields(self)


#: Bodies :attr:`PriorParams.arm_exclusion` applies to.
ARM_EXCLUSION_SCOPES = ("in_place", "all")
#: A prior joint's free range: none (null) or an angle in [0, pi].
_FREE = number(0, math.pi, unit="rad").or_null(" (no prior)")


@dataclass(frozen=True)
class PriorParams:
    """Soft pose prior ``log p(x)`` (nats) added to the likelihood: a joint turned further from its
    rest angle (hip, knee, elbow: pi, straight or hanging; shoulder: pi/2, arm down) than its free
    range pays ``(excess / scale)^2``. The silhouette alone cannot tell
    a leg folded away behind the body from one overlapping the other leg; this tells it."""

    GROUP: ClassVar[str] = "tracking.prior"

    hip: float | None = param(1.05, _FREE)       # rad: free deviation of a thigh from hanging down
    knee: float | None = param(1.9, _FREE)       # rad: free knee flexion
    shoulder: float | None = param(None, _FREE)  # rad: free deviation of an upper arm from hanging down
    elbow: float | None = param(2.0, _FREE)      # rad: free elbow flexion
    scale: float = param(0.25, number(0, lo_open=True, unit="rad"))  # rad of excess that costs one nat
    shoulder_tilt: float = param(1.0, number(0, unit="nats"))  # an upper arm pointing along the trunk to the head rather than along it to the hips pays this, (1 - cos)/2
    #: nats two raised arms pay lying on one another (:func:`arm_overlap`, 0 apart to 1 one on the
    #: other): two model arms on one silhouette arm explain it as well as one does, while the other
    #: silhouette arm, hanging in front of the trunk, needs no model arm of its own. 0: off
    arm_exclusion: float = param(1.0, number(0, unit="nats"))
    #: which bodies it applies to: ``in_place`` (a silhouette that does not travel ``init.facing_travel``
    #: body heights, :func:`travel_facing`: bend, jack, jump in place, waves; a walk, jog, run, skip, side
    #: step or forward jump is tracked as with the term off) | ``all``. :func:`track_sequence` applies the
    #: scope; a :class:`BodyModel` built directly has the term whenever ``arm_exclusion`` > 0
    arm_exclusion_scope: str = param("in_place", one_of(ARM_EXCLUSION_SCOPES))

    def __post_init__(self):
        check_fields(self)


#: The angle each prior joint's deviation is measured from: hanging down / straight.
_PRIOR_REST = {"hip": np.pi, "knee": np.pi, "shoulder": 0.5 * np.pi, "elbow": np.pi}


#: The shoulders' range in the tracker (rad, fqhma.skeleton's angle: pi/2 hangs, 3 pi/2 points along
#: the trunk past the head), by where it stops. ``level``: fqhma.skeleton's limits, a stop at the
#: upper arm held out level on one side, so that an arm raised on that side has to jump the stop
#: (in a jumping jack an arm may be on either side). ``up``: a stop at the arm pointing straight up,
#: which arms reach but rarely pass (they come down the side they went up; the arm proposals then
#: do not move an arm over the head either); the range then starts below 0, and angles are wrapped
#: into [0, 2 pi) on output.
SHOULDER_STOPS = {"level": None, "up": (-0.5 * np.pi + 0.10, 1.5 * np.pi - 0.10)}  # (None: the skeleton's)
#: How :func:`smooth_estimates` treats the angles: ``plain`` numbers, or the ``shoulders`` unwrapped.
SMOOTH_WRAPS = ("plain", "shoulders")
#: The local search's moves (``refine_by``): a ``limb``'s two joints on a grid, or one ``coordinate`` at a time.
REFINE_BYS = ("limb", "coordinate")
#: Estimates of a frame's pose: the weighted ``mean`` of the particles or the ``map`` (best) particle.
ESTIMATES = ("mean", "map")


#: Values of ``tracking.scale``: one body height per sequence, one per frame, or per frame for a body
#: that travels and changes size (:func:`scale_changes`).
SCALES = ("sequence", "frame", "auto")


@dataclass(frozen=True)
class TrackerParams:
    """Everything :func:`track_sequence` needs (see conf/tracking/default.yaml for the meanings)."""

    GROUP: ClassVar[str] = "tracking"

    particles: int = param(400, integer(1))
    skeleton: str = param("full", sk.SKELETON)
    noise: NoiseParams = param(factory=NoiseParams)
    damping: float = param(0.8, number(0, 1))       # joint velocity kept per frame (1 = constant velocity)
    likelihood: lk.LikelihoodParams = param(factory=lk.LikelihoodParams)
    init: InitParams = param(factory=InitParams)
    limits: dict | None = param(None, MAPPING.or_null().with_words("null or a mapping {joint: [lo, hi]} (rad)"))
    shoulder_stop: str = param("level", one_of(SHOULDER_STOPS))  # where an upper arm's range ends: level (out on one side) | up (past the head)
    smooth_wrap: str = param("shoulders", one_of(SMOOTH_WRAPS))  # shoulders (the shoulders unwrapped first) | plain (every angle a plain number)
    prior: PriorParams = param(factory=PriorParams)
    min_area: int = param(20, integer(0, unit="px"))             # smaller silhouettes count as empty
    lost_iou: float = param(0.2, number(0, 1))                   # best particle's IoU below this flags the frame lost
    reinit_after: int = param(5, integer(1, unit="frames"))      # lost frames with a silhouette after which the search reruns
    scale: str = param("auto", one_of(SCALES))                   # sequence (one body height) | frame (the height follows the silhouette: :func:`frame_heights`) | auto
    scale_window: int = param(25, Spec(lambda v: is_int(v) and v >= 1 and v % 2 == 1,
                                       "an odd integer >= 1 (frames)"))  # frame: the running percentile's window
    scale_range: float = param(1.6, number(1))                   # frame: a whole body's height is within this factor of the sequence's
    scale_rate: float = param(0.02, number(0, 1, unit="per frame"))  # frame: largest relative height change per frame, away from the start frame
    scale_change: float = param(0.10, number(0))                 # auto: per frame when the windowed height changes by more than this fraction
    resample_threshold: float = param(1.0, number(0, 1))         # resample when ESS < threshold * particles
    resampling: str = param("systematic", one_of(SCHEMES))       # systematic | stratified | residual | multinomial (fqhma.tracking.resampling)
    estimate: str = param("map", one_of(ESTIMATES))              # map (best particle) | mean (weighted)
    refine: int = param(4, integer(0))                           # local sweeps on the best particle per frame (0 = off)
    refine_by: str = param("limb", one_of(REFINE_BYS))           # limb (a limb's two joints on a grid) | coordinate (one at a time)
    partitioned: bool = param(False, BOOLEAN)                    # partitioned sampling: torso, then each limb, one at a time
    layers: int = param(1, integer(1))                           # annealing layers per frame (1 = plain condensation)
    layer_noise: float = param(0.5, number(0, 1))                # noise of layer l+1 = layer_noise^(l+1) x the dynamics' noise
    smooth: int = param(7, Spec(lambda v: is_int(v) and v >= 0 and (v == 0 or v % 2 == 1),
                                "0 (off) or an odd integer >= 1 (frames)"))  # Savitzky-Golay window over the estimates
    smooth_order: int = param(2, integer(0))                     # its polynomial order (< smooth)
    arm_proposals: bool = param(True, BOOLEAN)   # arms moved onto the silhouette's uncovered arms (fqhma.tracking.proposals)
    leg_proposals: bool = param(True, BOOLEAN)   # a leg moved onto the silhouette's uncovered foot (fqhma.tracking.proposals)
    root_proposals: bool = param(True, BOOLEAN)  # hip moved / trunk turned with the limbs held (fqhma.tracking.proposals)

    def __post_init__(self):
        check_fields(self)
        if self.smooth and self.smooth_order >= self.smooth:
            raise invalid("tracking.smooth_order", self.smooth_order, f"an integer in [0, smooth = {self.smooth})")

    @classmethod
    def from_dict(cls, d: dict) -> "TrackerParams":
        """Build from a plain (config) dict of ``tracking.*`` keys but seed, runs, n_jobs; absent keys
        take their defaults, unknown keys are an error naming them."""
        return build(cls, dict(d), "tracking", partial=True)


@dataclass(frozen=True)
class TrackingConfig(TrackerParams):
    """The whole ``tracking.*`` group: the tracker's parameters, and how its runs are seeded and spread."""

    seed: int = param(0, integer())     # root seed; each run's is derived from it and the sequence id
    runs: int = param(3, integer(1))    # tracker runs per sequence, each with its own seed


# ----------------------------------------------------------------------------------------------
# Resampling


@nb.njit(cache=True)
def weighted_mean(w: np.ndarray, X: np.ndarray) -> np.ndarray:
    """``sum_i w_i X_i`` (D,) summed in particle order: BLAS's result can depend on the arrays'
    memory alignment, which would make runs differ in the last bits."""
    out = np.zeros(X.shape[1])
    for i in range(X.shape[0]):
        for d in range(X.shape[1]):
            out[d] += w[i] * X[i, d]
    return out


def effective_sample_size(weights: np.ndarray) -> float:
    """``1 / sum(w_i^2)`` of the normalised weights."""
    w = np.asarray(weights, dtype=float)
    w = w / w.sum()
    return float(1.0 / np.sum(w * w))


# ----------------------------------------------------------------------------------------------
# Model


@nb.njit(cache=True, error_model="numpy")
def _log_prior_kernel(X, index, rest, free, tilt, scale, out):
    """:meth:`BodyModel.log_prior` into ``out`` (P,): minus the sum, joint by joint in order, of
    ``(max(|angle_difference(x_d, rest)| - free, 0) / scale)^2`` (the numpy expressions' operations
    in their order: identical results)."""
    for p in range(X.shape[0]):
        acc = 0.0
        for q in range(index.shape[0]):
            # fqhma.skeleton.angle_difference(x_d, rest): np.mod(a, 2 pi) - pi. For a in [2 pi, 4 pi)
            # the modulo a - 2 pi is exact (Sterbenz), for a in (-2 pi, 0) numpy's is a + 2 pi too
            a = X[p, index[q]] - rest[q] + np.pi
            if 0.0 <= a < sk.TWO_PI:
                m = a
            elif sk.TWO_PI <= a < 2.0 * sk.TWO_PI:
                m = a - sk.TWO_PI
            elif -sk.TWO_PI < a < 0.0:
                m = a + sk.TWO_PI
            else:
                m = np.mod(a, sk.TWO_PI)
            d = m - np.pi
            excess = max(abs(d) - free[q], 0.0) / scale
            acc -= excess * excess
            if tilt[q] > 0.0:
                acc -= tilt[q] * 0.5 * (1.0 - np.cos(d))
        out[p] = acc


#: Points along an arm (fractions of the upper arm from the shoulder, then of the forearm from the
#: elbow) at which :func:`arm_overlap` looks for the other arm; the upper arm's first half is left
#: out, as both arms start at the shoulder.
_OVERLAP_U = np.array([0.5, 0.75, 1.0]), np.array([0.25, 0.5, 0.75, 1.0])


@nb.njit(cache=True)
def _point_segment_distance(px, py, ax, ay, bx, by):
    dx, dy = bx - ax, by - ay
    n = dx * dx + dy * dy
    t = ((px - ax) * dx + (py - ay) * dy) / n if n > 0 else 0.0
    t = min(max(t, 0.0), 1.0)
    ex, ey = px - (ax + t * dx), py - (ay + t * dy)
    return np.sqrt(ex * ex + ey * ey)


@nb.njit(cache=True)
def _arm_overlap_kernel(caps, arms, u_upper, u_fore, out):
    """:func:`arm_overlap` into ``out`` (P,); ``arms`` = capsule rows (upper arm, forearm, upper arm 2, forearm 2)."""
    n = u_upper.shape[0] + u_fore.shape[0]
    for p in range(caps.shape[0]):
        acc = 0.0
        for side in range(2):
            a0, a1 = arms[2 * side], arms[2 * side + 1]        # this arm's capsules
            b0, b1 = arms[2 - 2 * side], arms[3 - 2 * side]    # the other's
            for k in range(n):
                c = a0 if k < u_upper.shape[0] else a1
                u = u_upper[k] if k < u_upper.shape[0] else u_fore[k - u_upper.shape[0]]
                px = caps[p, c, 0] + u * (caps[p, c, 2] - caps[p, c, 0])
                py = caps[p, c, 1] + u * (caps[p, c, 3] - caps[p, c, 1])
                # only above the shoulders (along the trunk, hip -> shoulder = capsule 0): arms hang
                # together in a side view, two raised arms on one another are the tracker's mistake
                if ((px - caps[p, 0, 2]) * (caps[p, 0, 2] - caps[p, 0, 0])
                        + (py - caps[p, 0, 3]) * (caps[p, 0, 3] - caps[p, 0, 1])) <= 0.0:
                    continue
                best = 0.0
                for b in (b0, b1):
                    d = _point_segment_distance(px, py, caps[p, b, 0], caps[p, b, 1], caps[p, b, 2], caps[p, b, 3])
                    reach = caps[p, c, 4] + caps[p, b, 4]
                    if reach > 0:
                        best = max(best, 1.0 - d / reach)
                acc += best
        out[p] = acc / (2 * n)


def arm_overlap(caps: np.ndarray, skeleton: sk.Skeleton) -> np.ndarray:
    """How much two raised arms lie on one another (P,), from capsules ``(P, C, 5)`` of
    :func:`fqhma.tracking.likelihood.state_capsules`: at points along each arm (``_OVERLAP_U``) that lie above
    the shoulders (beyond the shoulder along the trunk's hip-to-shoulder direction), one minus the
    distance to the other arm's centre line over the two capsules' radii summed (0 when they do not
    touch); a point at or below the shoulders counts 0; the mean over the 14 points of both arms.
    1: the arms coincide with every point above the shoulders (two arms hanging on one another
    give 0). The radii enter, so at a given pose thinner arms overlap less. 0 for a skeleton with
    one arm."""
    caps = np.ascontiguousarray(caps, dtype=np.float64)
    out = np.zeros(caps.shape[0])
    arms = _arm_capsules(skeleton)
    if arms is not None:
        _arm_overlap_kernel(caps, arms, *_OVERLAP_U, out)
    return out


def _arm_capsules(skeleton: sk.Skeleton):
    """Rows of the two arms' capsules in :func:`fqhma.skeleton.capsules` (upper arm, forearm, upper arm 2,
    forearm 2), or None for a skeleton with one arm."""
    if skeleton.name != "full":
        return None
    layout = sk.capsules(skeleton)
    return np.array([layout.index(c) for c in (("upper_arm", "S", "E"), ("forearm", "E", "W"),
                                               ("upper_arm", "S", "E2"), ("forearm", "E2", "W2"))], np.int64)


@dataclass(frozen=True)
class BodyShape:
    """A body's size: height (px; segment lengths from fqhma.skeleton.PROPORTIONS) and the scales of
    the drawn widths (limbs: ``width_scale`` x fqhma.skeleton.WIDTHS; trunk: times ``trunk_scale`` too,
    as a trunk seen from the front is wider than from the side)."""

    height: float
    width_scale: float = 1.0
    trunk_scale: float = 1.0


class BodyModel:
    """The state layout (``tx, ty`` + joints) and drawing of one body of a given shape."""

    def __init__(self, skeleton: sk.Skeleton, shape, params: TrackerParams, facing: int = 0):
        if not isinstance(shape, BodyShape):
            shape = BodyShape(float(shape), params.likelihood.width_scale)
        self.skeleton = skeleton
        self.facing = facing
        self.shape = shape
        self.height = float(shape.height)
        self.params = params
        self.lengths, self.radii = lk.body_dimensions(shape.height, shape.width_scale)
        self.radii["trunk"] *= shape.trunk_scale
        self.names = ("tx", "ty") + skeleton.joints
        limits = _joint_limits(skeleton, params, facing)
        pr = params.prior
        self._prior_index, self._prior_rest, self._prior_free, self._prior_tilt = _prior_terms(skeleton, pr)
        # the arms' capsule rows, when their exclusion term is on (looked up once: the local search
        # scores one state at a time)
        self._arm_caps = _arm_capsules(skeleton) if pr.arm_exclusion > 0 else None
        self._plans = {}  # local-search candidate layouts (:func:`_limb_plan`)
        self._capsule_plan = None  # the drawing's constants (fqhma.tracking.likelihood.state_capsule_plan)
        self._last_caps = None  # (state bytes, its capsules): BodyModel.state_capsules
        self.lo = np.array([-np.inf, -np.inf] + [limits[j][0] for j in skeleton.joints])
        self.hi = np.array([np.inf, np.inf] + [limits[j][1] for j in skeleton.joints])
        # a joint's angles are kept in [cut, cut + 2 pi), the cut in the middle of its range's gap
        self.cut = np.r_[0.0, 0.0, [range_cut(*limits[j]) for j in skeleton.joints]]

    @property
    def dim(self) -> int:
        return len(self.names)

    def set_height(self, height: float) -> None:
        """Draw the same body ``height`` px tall from here on (segment lengths and widths scale
        with it; the state's angles and hip position mean the same)."""
        height = float(height)
        if height == self.height:
            return
        self.height = height
        self.lengths, self.radii = lk.body_dimensions(height, self.shape.width_scale)
        self.radii["trunk"] *= self.shape.trunk_scale
        self._plans, self._capsule_plan, self._last_caps = {}, None, None

    def angles(self, X: np.ndarray) -> dict:
        return {j: X[:, 2 + i] for i, j in enumerate(self.skeleton.joints)}

    def capsules(self, X: np.ndarray) -> np.ndarray:
        if self._capsule_plan is None:
            self._capsule_plan = lk.state_capsule_plan(self.lengths, self.radii, self.skeleton)
        return lk.state_capsules_with(self._capsule_plan, X)

    def state_capsules(self, x: np.ndarray) -> np.ndarray:
        """The capsules (C, 5) of one state ``x`` (D,), kept for the last state asked (the proposals
        ask for the same state in turn). A read-only array."""
        key = np.asarray(x, float).tobytes()
        if self._last_caps is None or self._last_caps[0] != key:
            caps = self.capsules(np.asarray(x, float)[None])[0]
            caps.flags.writeable = False
            self._last_caps = (key, caps)
        return self._last_caps[1]

    def landmarks_image(self, X: np.ndarray) -> dict:
        """Landmark -> (P, 2) image pixels (y down), including ``H`` and ``Hd``."""
        world = sk.forward(self.angles(X), self.lengths)
        return {k: sk.to_image(v, X[:, 0], X[:, 1]) for k, v in world.items()}

    def stats(self, X: np.ndarray, frame: lk.Frame) -> np.ndarray:
        return lk.render_stats(self.capsules(X), frame)

    def log_prior(self, X: np.ndarray, caps: np.ndarray | None = None) -> np.ndarray:
        """``log p(x)`` (P,) nats of the soft pose prior (:class:`PriorParams`): the joints' terms (0 inside
        their free ranges), the shoulders' tilt and the arms' exclusion (``arm_exclusion`` x :func:`arm_overlap`).
        ``caps``: the capsules of ``X`` (:meth:`capsules`) if already drawn."""
        X = np.asarray(X, dtype=float)
        if caps is not None and (caps.ndim != 3 or caps.shape[0] != X.shape[0]):
            raise ValueError(f"log_prior: capsules {caps.shape} for {X.shape[0]} states")
        out = np.empty(X.shape[0])
        _log_prior_kernel(X, self._prior_index, self._prior_rest, self._prior_free, self._prior_tilt,
                          float(self.params.prior.scale), out)
        if self._arm_caps is not None:
            overlap = np.empty(X.shape[0])
            _arm_overlap_kernel(self.capsules(X) if caps is None else caps, self._arm_caps, *_OVERLAP_U, overlap)
            out -= self.params.prior.arm_exclusion * overlap
        return out

    def score(self, stats: np.ndarray, X: np.ndarray, frame: lk.Frame, caps: np.ndarray | None = None) -> np.ndarray:
        """``log p(O | x) + log p(x)`` (P,) from :func:`fqhma.tracking.likelihood.render_stats` output (``caps``: as
        :meth:`log_prior`'s)."""
        return (lk.log_likelihood_from_stats(stats, frame.fg_area, self.params.likelihood, frame.thin_area)
                + self.log_prior(X, caps))

    def stats_and_score(self, X: np.ndarray, frame: lk.Frame) -> tuple[np.ndarray, np.ndarray]:
        """``(stats (P, 5), score (P,))``: :meth:`stats` and :meth:`score` of ``X``, its capsules drawn
        once (the arms' exclusion measures them too)."""
        caps = self.capsules(X)
        stats = lk.render_stats(caps, frame)
        return stats, self.score(stats, X, frame, caps)

    def loglik(self, X: np.ndarray, frame: lk.Frame) -> np.ndarray:
        """Posterior score ``log p(O | x) + log p(x)`` (P,) of states ``X`` against ``frame``."""
        return self.stats_and_score(X, frame)[1]

    def wrap(self, X: np.ndarray) -> np.ndarray:
        """States ``X`` (P, D) with every angle outside its range wrapped into ``[cut, cut + 2 pi)``
        (:func:`range_cut`; still to be clipped); the others left bit for bit as they are."""
        X = np.asarray(X, float)
        return np.where((X >= self.lo) & (X <= self.hi), X, np.mod(X - self.cut, sk.TWO_PI) + self.cut)

    def clip(self, X: np.ndarray) -> np.ndarray:
        """``X`` (P, D) clipped to the limits, as ``np.clip`` (a numba kernel: np.clip's overhead
        is most of its cost on the tracker's small arrays)."""
        X = np.asarray(X, float)
        out = np.empty(X.shape)
        _clip_kernel(X.reshape(-1, X.shape[-1]), self.lo, self.hi, out.reshape(-1, X.shape[-1]))
        return out


def _joint_limits(skeleton: sk.Skeleton, params: TrackerParams, facing: int) -> dict:
    """Each joint's range ``{joint: (lo, hi)}`` rad in the tracker: the skeleton's, the shoulders'
    stop (:data:`SHOULDER_STOPS`), ``tracking.limits`` over them, and for a body facing right (+1) or
    left (-1) the knees bent one way (up to ``init.facing_slack``)."""
    limits = dict(skeleton.limits)
    stop = SHOULDER_STOPS[params.shoulder_stop]
    for j in ("shoulder", "shoulder2"):
        if j in limits and stop is not None:
            limits[j] = stop
    for j, v in (params.limits or {}).items():
        if j not in limits:
            raise ValueError(f"tracking.limits: {j!r} is not a joint of skeleton {skeleton.name!r}")
        lo, hi = float(v[0]), float(v[1])
        if not (0.0 <= lo < hi < sk.TWO_PI):
            raise ValueError(f"tracking.limits.{j} = {v!r}: need 0 <= lo < hi < 2 pi")
        limits[j] = (lo, hi)
    if facing:
        # knees bend one way: facing right, knee <= pi and knee2 >= pi (up to the slack)
        slack = params.init.facing_slack
        for j, sign in (("knee", 1), ("knee2", -1)):
            if j in limits:
                lo, hi = limits[j]
                if sign * facing > 0:
                    limits[j] = (lo, max(lo + 1e-6, min(hi, np.pi + slack)))
                else:
                    limits[j] = (min(hi - 1e-6, max(lo, np.pi - slack)), hi)
    return limits


def _prior_terms(skeleton: sk.Skeleton, pr: PriorParams):
    """The joints' terms of the pose prior (:meth:`BodyModel.log_prior`): per joint it covers, its
    state index, rest angle (rad), free range (rad, inf: none) and tilt (nats), as four arrays."""
    prior = []
    for i, j in enumerate(skeleton.joints):
        base = j.rstrip("2")
        free = getattr(pr, base) if base in _PRIOR_REST else None
        tilt = pr.shoulder_tilt if base == "shoulder" else 0.0
        if free is not None or tilt > 0:
            prior.append((2 + i, _PRIOR_REST[base], np.inf if free is None else free, tilt))
    return (np.array([p[0] for p in prior], np.int64), np.array([p[1] for p in prior], float),
            np.array([p[2] for p in prior], float), np.array([p[3] for p in prior], float))


# ----------------------------------------------------------------------------------------------
# Initialisation


def bounding_box(mask: np.ndarray):
    """``(top, bottom, left, right)`` inclusive pixel bounds of a non-empty mask."""
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    return rows[0], rows[-1], cols[0], cols[-1]


def touches_border(mask: np.ndarray) -> bool:
    """Whether a silhouette reaches the image's outermost rows or columns (a body cut by the frame)."""
    return bool(mask[0].any() or mask[-1].any() or mask[:, 0].any() or mask[:, -1].any())


def box_height(mask: np.ndarray) -> int:
    """Rows (px) of a non-empty mask's bounding box."""
    top, bottom, _, _ = bounding_box(mask)
    return int(bottom - top + 1)


def estimate_height(masks: np.ndarray, frames, n: int) -> float:
    """Body height (pixels) from the bounding boxes of the first ``n`` of ``frames`` (their maximum:
    a walking person's box is shorter than the standing height, never taller)."""
    return float(max(box_height(masks[t]) for t in frames[:n]))


def head_top(mask: np.ndarray, min_run: float) -> int:
    """First row (from the top) of a non-empty mask holding a horizontal run of at least ``min_run``
    pixels: the top of the head when arms raised above it are narrower than the head."""
    rows = np.flatnonzero(mask.any(axis=1))
    m = mask[rows].astype(np.int8)
    d = np.diff(np.pad(m, ((0, 0), (1, 1))), axis=1)
    # per row, the longest run: run ends minus run starts, in order along the row
    r, start = np.nonzero(d == 1)
    _, end = np.nonzero(d == -1)
    longest = np.zeros(len(rows))
    np.maximum.at(longest, r, end - start)
    ok = np.flatnonzero(longest >= min_run)
    return int(rows[ok[0]] if ok.size else rows[0])


def silhouette_heights(masks: np.ndarray, frames, head_width: float = 0.11) -> np.ndarray:
    """Per frame of ``frames`` (with a silhouette pixel each), the body height it shows (px): the
    sole's row minus :func:`head_top` with runs of ``head_width`` x the box height, raised by the depth
    at which a round head of the model's proportions is that wide (see :func:`sequence_height`)."""
    hs = np.empty(len(frames))
    for i, t in enumerate(frames):
        top, bottom, _, _ = bounding_box(masks[t])
        box = bottom - top + 1
        run = head_width * box
        radius = sk.PROPORTIONS["head_radius"] * box
        depth = radius - np.sqrt(max(radius * radius - 0.25 * run * run, 0.0))
        hs[i] = bottom - head_top(masks[t], run) + depth + 1
    return hs


def plausible_frames(masks: np.ndarray, whole, reference: float, scale_range: float,
                     head_width: float = 0.11) -> np.ndarray:
    """The frames of ``whole`` whose silhouette may be the whole body: upright (box taller than half
    its width, even in a stride) and showing a height within ``scale_range`` times ``reference`` px
    either way (a fragment, or a shadow left behind on the ground, is not the body)."""
    whole = np.asarray(whole, int)
    if whole.size == 0:
        return whole
    hs = silhouette_heights(masks, whole, head_width)
    upright = np.array([_box_aspect(masks[t]) >= 0.5 for t in whole])
    ok = upright & (hs >= reference / scale_range) & (hs <= reference * scale_range)
    return whole[ok]


def frame_heights(masks: np.ndarray, whole, T: int, percentile: float = 75.0, head_width: float = 0.11,
                  window: int = 25) -> np.ndarray:
    """Body height per frame (T,) px, following a person who nears the camera or a zoom: the
    ``percentile`` of the :func:`silhouette_heights` of the ``whole`` frames (whole bodies:
    :func:`plausible_frames`) within ``window`` frames centred on each frame (the nearest whole
    frame's window where it holds none). A percentile over a window as over a sequence: a stride or a
    bend does not shrink the body, a few frames with a shadow do not stretch it."""
    whole = np.asarray(whole, int)
    if whole.size == 0:
        raise ValueError("body height: no whole silhouette to measure")
    hs = silhouette_heights(masks, whole, head_width)
    half = window // 2
    out = np.empty(T)
    for t in range(T):
        near = np.abs(whole - t) <= half
        if not near.any():  # outside every window: the nearest whole frame's
            c = whole[int(np.argmin(np.abs(whole - t)))]
            near = np.abs(whole - c) <= half
        out[t] = np.percentile(hs[near], percentile)
    return out


def scale_changes(heights: np.ndarray, change: float) -> bool:
    """Whether a body's windowed heights (px, :func:`frame_heights` on its whole frames) change by more
    than ``change`` (a fraction): their largest over their smallest exceeds ``1 + change``."""
    h = np.asarray(heights, float)
    return bool(h.size) and float(h.max()) > (1.0 + change) * float(h.min())


def _box_aspect(mask: np.ndarray) -> float:
    """Height over width of a non-empty mask's bounding box."""
    top, bottom, left, right = bounding_box(mask)
    return (bottom - top + 1) / (right - left + 1)


def limit_rate(h: np.ndarray, t0: int, rate: float) -> np.ndarray:
    """``h`` (T,) with its relative change per frame held to ``rate``, outwards from frame ``t0`` (whose
    value stands): a body nears the camera or a zoom runs smoothly; a run of frames whose silhouette is
    something else (a shadow left behind, a body half in view) cannot make it jump."""
    out = np.array(h, float, copy=True)
    for t in range(t0 + 1, len(out)):
        out[t] = np.clip(out[t], out[t - 1] * (1 - rate), out[t - 1] * (1 + rate))
    for t in range(t0 - 1, -1, -1):
        out[t] = np.clip(out[t], out[t + 1] * (1 - rate), out[t + 1] * (1 + rate))
    return out


def sequence_height(masks: np.ndarray, frames, percentile: float = 75.0, head_width: float = 0.11) -> float:
    """Body height (pixels, head top to sole) from all of ``frames``: per frame the sole's row minus
    :func:`head_top` with runs of ``head_width`` x the box height (raised by the depth at which a round
    head of the model's proportions is that wide), then the ``percentile`` over frames.
    Raised arms do not count (a box-based height grows 20 % with them), and no single frame decides
    (a stride or a bend makes a frame's silhouette shorter than the body)."""
    frames = [t for t in frames if masks[t].any()]
    if not frames:
        raise ValueError("body height: none of the frames has a silhouette pixel")
    return float(np.percentile(silhouette_heights(masks, frames, head_width), percentile))


def prepare_frame(mask: np.ndarray, params: lk.LikelihoodParams, height: float) -> lk.Frame:
    """``mask`` prepared for scoring a body ``height`` px tall: its thin parts (``params.thin_radius``
    body heights) only when they are weighed (``w_thin`` > 0)."""
    radius = params.thin_radius * height if params.w_thin > 0 else 0.0
    return lk.prepare_frame(mask, params.edge_clip, radius, off_image=params.off_image == "background")


def initial_pose_search(mask: np.ndarray, skeleton: sk.Skeleton, height0: float, params: TrackerParams,
                        rng: np.random.Generator, facing: int = 0):
    """Best ``(state (D,), BodyShape, log-likelihood)`` for one silhouette.

    For each of several body heights around ``height0`` (the bounding-box estimate, which raised arms
    inflate): random poses refined by a shrinking search around the best ones, then sweeps of the
    body shape (:func:`shape_sweep`) and of the limbs and coordinates (:func:`coordinate_sweeps`);
    the best final pose wins. Knees bend as ``facing`` allows (see :class:`BodyModel`).
    """
    ip = params.init
    frame = prepare_frame(mask, params.likelihood, height0)  # (one frame for every height tried)
    top, bottom, left, right = bounding_box(mask)
    best = None
    for scale in (0.8, 0.9, 1.0, 1.1):
        h = height0 * scale
        shape = BodyShape(h, params.likelihood.width_scale)
        model = BodyModel(skeleton, shape, params, facing)
        D = model.dim
        hip_y = top + (sk.PROPORTIONS["head_radius"] + sk.PROPORTIONS["neck"] + sk.PROPORTIONS["trunk"]) * h
        cols = np.flatnonzero(mask[int(top):int(min(bottom, hip_y)) + 1].any(axis=0))
        cx = 0.5 * (cols[0] + cols[-1]) if cols.size else 0.5 * (left + right)
        n = ip.samples
        X = np.empty((n, D))
        X[:, 0] = rng.normal(cx, 0.08 * h, n)
        X[:, 1] = rng.normal(hip_y, 0.05 * h, n)
        lo, hi = model.lo[2:], model.hi[2:]
        X[:, 2:] = rng.uniform(lo, hi, (n, D - 2))
        ti = 2 + skeleton.joint_index("trunk")
        X[:, ti] = rng.normal(np.pi, 0.15, n)
        X = model.clip(X)
        ll = model.loglik(X, frame)
        sig = np.concatenate([[0.04 * h, 0.04 * h], np.full(D - 2, 0.4)])
        for _ in range(ip.rounds):
            order = np.argsort(-ll)[:ip.keep]
            elite = X[order]
            Y = model.clip(elite[rng.integers(0, len(elite), n // 2)] + rng.normal(0, 1, (n // 2, D)) * sig)
            X = np.concatenate([elite, Y])
            ll = np.concatenate([ll[order], model.loglik(Y, frame)])
            sig = sig * 0.6
        x = X[int(np.argmax(ll))].copy()
        for _ in range(ip.sweeps):
            if ip.shape:
                x, shape = shape_sweep(x, shape, skeleton, params, facing, frame)
                model = BodyModel(skeleton, shape, params, facing)
            x = coordinate_sweeps(x, model, frame, 1, ip.grid)
        score = float(model.loglik(x[None], frame)[0])
        if best is None or score > best[2]:
            best = (x, shape, score)
    return best


def shape_sweep(x: np.ndarray, shape: BodyShape, skeleton: sk.Skeleton, params: TrackerParams, facing: int,
                frame: lk.Frame, grid: int = 13):
    """Improve the body shape for pose ``x`` one scale at a time (height +-20 %, limb widths 0.7-1.6,
    trunk 0.8-1.9 times the limbs'); the hip height follows a height change so the feet stay put."""
    cur = BodyModel(skeleton, shape, params, facing).loglik(x[None], frame)[0]
    for field_name, vals in (("height", shape.height * np.linspace(0.8, 1.2, grid)),
                             ("width_scale", np.linspace(0.7, 1.6, grid)),
                             ("trunk_scale", np.linspace(0.8, 1.9, grid))):
        for v in vals:
            cand = replace(shape, **{field_name: float(v)})
            y = x.copy()
            if field_name == "height":  # legs scale with the height: keep the feet on the ground
                y[1] = x[1] - (sk.PROPORTIONS["thigh"] + sk.PROPORTIONS["shank"]) * (v - shape.height) * 0.95
            ll = BodyModel(skeleton, cand, params, facing).loglik(y[None], frame)[0]
            if ll > cur:
                cur, best = ll, (y, cand)
                x, shape = best
    return x, shape


#: The limbs, each a chain of two joints, in the order the searches and partitions visit them.
LIMBS = (ARMS[0], LEGS[0], ARMS[1], LEGS[1])


def _limb_dims(model: BodyModel) -> list[tuple[int, int]]:
    """State indices of each limb's two joints (:data:`LIMBS` the skeleton has)."""
    names = model.names
    return [(names.index(a), names.index(b)) for a, b in LIMBS if a in names]


def _limb_grid(model: BodyModel, i: int, j: int, grid: int) -> np.ndarray:
    """``(grid * grid, 2)`` values of joints ``i``, ``j`` spanning their limits."""
    gi, gj = np.meshgrid(np.linspace(model.lo[i], model.hi[i], grid),
                         np.linspace(model.lo[j], model.hi[j], grid), indexing="ij")
    return np.stack([gi.ravel(), gj.ravel()], axis=1)


def coordinate_sweeps(x: np.ndarray, model: BodyModel, frame: lk.Frame, sweeps: int, grid: int) -> np.ndarray:
    """Improve state ``x`` block by block: each limb's two joints on a ``grid`` x ``grid`` grid over
    their limits (a whole arm or leg can move), then each coordinate alone (joints over their limits,
    tx and ty over +-0.1 height); all values of a block are scored at once; the best is kept."""
    x = x.copy()
    cur = model.loglik(x[None], frame)[0]
    for _ in range(sweeps):
        blocks = [((i, j), _limb_grid(model, i, j, grid)) for i, j in _limb_dims(model)]
        for d in range(model.dim):
            if d < 2:
                vals = x[d] + np.linspace(-0.1, 0.1, grid) * model.height
            else:
                vals = np.linspace(model.lo[d], model.hi[d], grid)
            blocks.append(((d,), vals[:, None]))
        for dims, vals in blocks:
            X = np.repeat(x[None], len(vals), axis=0)
            X[:, list(dims)] = vals
            ll = model.loglik(X, frame)
            k = int(np.argmax(ll))
            if ll[k] > cur:
                cur, x = ll[k], X[k].copy()
    return x


def local_sweeps(x: np.ndarray, model: BodyModel, frame: lk.Frame, sweeps: int, n: int = 9) -> np.ndarray:
    """``sweeps`` rounds of local search around ``x``: every coordinate's ``n`` values in a window
    (joints +-0.25 rad, tx and ty +-0.04 body heights) scored at once, one coordinate changed at a
    time; then the state combining every coordinate's best value is tried too. The best is kept."""
    x = x.copy()
    D = model.dim
    span = np.full(D, 0.25)
    span[:2] = 0.04 * model.height
    offsets = np.linspace(-1.0, 1.0, n)
    rows = np.repeat(np.arange(D), n)
    for _ in range(sweeps):
        X = np.repeat(x[None], D * n, axis=0)
        X[np.arange(D * n), rows] += np.tile(offsets, D) * span[rows]
        X = model.clip(X)
        ll = model.loglik(X, frame).reshape(D, n)
        combined = model.clip(X.reshape(D, n, D)[np.arange(D), np.argmax(ll, axis=1), np.arange(D)][None])
        l_comb = model.loglik(combined, frame)[0]
        k = int(np.argmax(ll))
        x = combined[0] if l_comb > ll.flat[k] else X[k].copy()
    return x


def limb_sweeps(x: np.ndarray, model: BodyModel, frame: lk.Frame, sweeps: int, n: int = 5,
                span: float = 0.15, torso_span: tuple = (0.04, 0.1)) -> np.ndarray:
    """``sweeps`` rounds of local search around ``x`` by body part: each limb's two joints on an
    ``n`` x ``n`` grid (+-``span`` rad), tx, ty and the trunk one at a time (9 values, +-``torso_span``
    = (body heights, rad)), all candidates scored at once; then the state combining every part's
    best is tried too. A thigh and its shank move together, as they do in a stride. The best is kept.
    (Spans chosen on the synthetic data: finer grids beat wider reach; the filter's particles reach.)"""
    return limb_search(x, model, frame, sweeps, n, span, torso_span)[0]


def limb_search(x: np.ndarray, model: BodyModel, frame: lk.Frame, sweeps: int, n: int = 5,
                span: float = 0.15, torso_span: tuple = (0.04, 0.1)):
    """:func:`limb_sweeps`, returning ``(state (D,), its render_stats row (5,), its score
    log p(O | x) + log p(x))``: those of the states it tried, not computed again. The candidates of a
    round are built and combined by numba kernels from a layout cached on the model (:func:`_limb_plan`)."""
    cand_dims, cand_off, block_start, block_dims = _limb_plan(model, n, span, torso_span)
    x = np.array(x, dtype=float)
    X = np.empty((len(cand_dims), model.dim))
    comb = np.empty((1, model.dim))
    if sweeps < 1:
        st, ll = model.stats_and_score(x[None], frame)
        return x, st[0], ll[0]
    for _ in range(sweeps):
        _sweep_candidates(x, cand_dims, cand_off, model.lo, model.hi, X)
        stats, ll = model.stats_and_score(X, frame)
        k = _sweep_combine(x, X, ll, block_start, block_dims, model.lo, model.hi, comb[0])
        x_prev = x
        x, best = X[k].copy(), (stats[k], ll[k])
        # the state combining every block's best; when it is that candidate itself (one block
        # moved, or none) it has its score already (bit for bit the same state)
        if comb[0].tobytes() != x.tobytes():
            stats_c, l_comb = model.stats_and_score(comb, frame)
            l_comb = l_comb[0]
            if l_comb > ll[k]:
                x, best = comb[0].copy(), (stats_c[0], l_comb)
        if (x == x_prev).all():
            break  # nothing moved: every further round would try the same candidates again
    return x, best[0], best[1]


def _limb_plan(model: BodyModel, n: int, span: float, torso_span: tuple):
    """The candidates of one :func:`limb_sweeps` round as offsets from the state: per candidate the
    (up to two) dimensions changed and by how much (-1: none), per block its first candidate and
    dimensions. Cached on the model."""
    key = (n, float(span), tuple(torso_span))
    plan = model._plans.get(key)
    if plan is None:
        limbs = _limb_dims(model)
        torso = [d for d in range(model.dim) if all(d not in lb for lb in limbs)]
        g = np.linspace(-span, span, n)
        gi, gj = (a.ravel() for a in np.meshgrid(g, g, indexing="ij"))
        one = np.linspace(-1.0, 1.0, 9)
        dims, off, bdims, start = [], [], [], [0]
        for d in torso:
            step = one * (torso_span[0] * model.height if d < 2 else torso_span[1])
            dims += [(d, -1)] * 9
            off += [(v, 0.0) for v in step]
            bdims.append((d, -1))
            start.append(start[-1] + 9)
        for i, j in limbs:
            dims += [(i, j)] * (n * n)
            off += list(zip(gi, gj))
            bdims.append((i, j))
            start.append(start[-1] + n * n)
        plan = (np.array(dims, np.int64), np.array(off, float), np.array(start, np.int64),
                np.array(bdims, np.int64))
        model._plans[key] = plan
    return plan


@nb.njit(cache=True)
def _sweep_candidates(x, dims, off, lo, hi, X):
    """Candidates ``X`` (R, D): ``x`` with ``x[dims[r, c]] + off[r, c]`` (c = 0, 1; dims -1: none),
    clipped to ``[lo, hi]`` (as ``np.clip``)."""
    D = x.shape[0]
    for r in range(X.shape[0]):
        for d in range(D):
            X[r, d] = x[d]
        for c in range(2):
            d = dims[r, c]
            if d >= 0:
                X[r, d] = x[d] + off[r, c]
        for d in range(D):
            v = X[r, d]
            v = lo[d] if v < lo[d] else v
            X[r, d] = hi[d] if v > hi[d] else v


@nb.njit(cache=True)
def _sweep_combine(x, X, ll, start, dims, lo, hi, comb):
    """``comb`` (D,): ``x`` with each block's dimensions from its best candidate (the first of equal
    scores, as ``np.argmax``), clipped; returns the index of the best candidate of all."""
    comb[:] = x
    for b in range(dims.shape[0]):
        k = start[b]
        for i in range(start[b] + 1, start[b + 1]):
            if ll[i] > ll[k]:
                k = i
        for c in range(2):
            d = dims[b, c]
            if d >= 0:
                comb[d] = X[k, d]
    for d in range(comb.shape[0]):
        v = comb[d]
        v = lo[d] if v < lo[d] else v
        comb[d] = hi[d] if v > hi[d] else v
    k = 0
    for i in range(1, ll.shape[0]):
        if ll[i] > ll[k]:
            k = i
    return k


def centroid_velocity(masks: np.ndarray, frames, n: int) -> np.ndarray:
    """Initial translation velocity (px/frame): median frame-to-frame motion of the silhouette's
    centroid over the first ``n`` consecutive non-empty ``frames`` (zero with fewer than two)."""
    f = np.asarray(frames[:n])
    if f.size < 2:
        return np.zeros(2)
    c = np.array([_centroid(masks[t]) for t in f])
    step = np.diff(f)
    ok = step == 1
    if not ok.any():
        return np.zeros(2)
    return np.median(np.diff(c, axis=0)[ok], axis=0)


def start_frame(masks: np.ndarray, frames, height: float, n: int, rule: str = "height") -> int:
    """The frame the filter starts from (its pose found by the initial search), of ``frames`` (whole
    silhouettes, in order): ``first``, or ``height``: of the first ``n`` (as far as they follow each
    other without a gap), the one whose bounding box's height is nearest ``height`` (px; the first of
    equals; an empty frame, possible with min_area 0, counts as height 0). A box taller than the body
    has arms raised above the head, a shorter one bent legs: the search does best on an ordinary pose
    (189 synthetic sequences, N=400, first -> height: hip/knee 4.6/5.2 -> 4.1/4.4 deg)."""
    f = np.asarray(frames)
    if rule not in STARTS:
        raise ValueError(f"init.start = {rule!r}: allowed are {', '.join(STARTS)}")
    if rule == "first" or f.size <= 1:
        return int(f[0])
    cand = f[:n]
    gap = np.flatnonzero(np.diff(cand) != 1)
    if gap.size:  # the first run only
        cand = cand[:gap[0] + 1]
    box = np.array([box_height(masks[t]) if masks[t].any() else 0 for t in cand], float)
    return int(cand[int(np.argmin(np.abs(box - height)))])


def travel_facing(masks: np.ndarray, frames, distance: float, n: int = 3):
    """+1 (right) or -1 (left): the way the silhouette travels, if its centroid's column moves at
    least ``distance`` px between the first and the last ``n`` of ``frames`` (medians); else None.
    People walk, jog, run and jump forwards; one staying in place gives no clue (the pose search
    decides)."""
    f = np.asarray(frames)
    f = f[[masks[t].any() for t in f]] if f.size else f  # an empty frame has no centroid
    if f.size < 2:
        return None
    k = min(n, f.size // 2)
    start = np.median([_centroid(masks[t])[0] for t in f[:k]])
    end = np.median([_centroid(masks[t])[0] for t in f[-k:]])
    if abs(end - start) < max(distance, 1e-9):
        return None
    return 1 if end > start else -1


def travel_distance(masks: np.ndarray, frames, n: int = 3) -> float:
    """Distance (px, in the image plane) between the silhouette's centroid over the first and over the
    last ``n`` of ``frames`` (medians; 0 with fewer than two non-empty frames): a body walking towards
    the camera travels too, though its column may hardly change."""
    f = np.asarray(frames)
    f = f[[masks[t].any() for t in f]] if f.size else f
    if f.size < 2:
        return 0.0
    k = min(n, f.size // 2)
    start = np.median([_centroid(masks[t]) for t in f[:k]], axis=0)
    end = np.median([_centroid(masks[t]) for t in f[-k:]], axis=0)
    return float(np.hypot(*(end - start)))


def _centroid(mask: np.ndarray) -> tuple[float, float]:
    """Mean column and row (px) of a non-empty mask's pixels: exact integer sums over the count (the
    value ``np.mean`` of the pixels' indices gives)."""
    cols, rows = np.count_nonzero(mask, axis=0), np.count_nonzero(mask, axis=1)
    n = float(cols.sum())
    if n == 0:
        return np.nan, np.nan
    return float(cols @ np.arange(cols.size)) / n, float(rows @ np.arange(rows.size)) / n


def manual_pose(pose: dict, skeleton: sk.Skeleton):
    """``(state (D,), BodyShape)`` from a manual initial pose dict (tx, ty, height, every joint;
    optionally width_scale and trunk_scale, default 1)."""
    need = ("tx", "ty", "height") + skeleton.joints
    missing = [k for k in need if k not in pose]
    if missing:
        raise ValueError(f"tracking.init.pose lacks {missing} (needs {list(need)})")
    x = np.array([float(pose["tx"]), float(pose["ty"])] + [float(pose[j]) for j in skeleton.joints])
    if not np.isfinite(x).all() or not float(pose["height"]) > 0:
        raise ValueError(f"tracking.init.pose has non-finite values or height <= 0: {pose}")
    shape = BodyShape(float(pose["height"]), float(pose.get("width_scale", 1.0)),
                      float(pose.get("trunk_scale", 1.0)))
    if not (shape.width_scale > 0 and shape.trunk_scale > 0):
        raise ValueError(f"tracking.init.pose: width_scale and trunk_scale must be > 0: {pose}")
    return x, shape


# ----------------------------------------------------------------------------------------------
# Tracking


def _noise_vectors(model: BodyModel, noise: NoiseParams):
    D = model.dim
    sx = np.full(D, noise.angle)
    sv = np.full(D, noise.angle_velocity)
    sx[:2] = noise.translation
    sv[:2] = noise.translation_velocity
    ti = 2 + model.skeleton.joint_index("trunk")
    sx[ti] = noise.trunk
    sv[ti] = noise.angle_velocity * noise.trunk / max(noise.angle, 1e-12)
    return sx, sv


def _in_scope(params: TrackerParams, travel) -> TrackerParams:
    """``params`` with the terms for bodies in place off for a body that travels (``travel``:
    :func:`travel_facing`'s answer): the arms' exclusion (:attr:`PriorParams.arm_exclusion_scope`) and
    the thin parts' weight (:attr:`fqhma.tracking.likelihood.LikelihoodParams.thin_scope`)."""
    if travel is None:
        return params
    pr, li = params.prior, params.likelihood
    if pr.arm_exclusion > 0 and pr.arm_exclusion_scope == "in_place":
        params = replace(params, prior=replace(pr, arm_exclusion=0.0))
    if li.w_thin > 0 and li.thin_scope == "in_place":
        params = replace(params, likelihood=replace(li, w_thin=0.0))
    return params


def track_sequence(masks: np.ndarray, params: TrackerParams, seed) -> dict:
    """Track one sequence of silhouettes ``masks`` (T, H, W) bool; returns column arrays (T,).

    ``seed``: an int or ``np.random.SeedSequence``; everything random is drawn from it, so the result
    is a function of (masks, params, seed) only. Columns: see :func:`track_columns`.

    The start (:func:`_start`: frame, body height and scale, facing, initial pose), the particles
    scattered around the initial pose, condensation frame by frame (:func:`_condensation_step`)
    forward from the start frame and backward before it (:func:`_filter_sequence`), then the
    smoothed estimates drawn and written out (:func:`_outputs`).
    """
    masks = _checked_masks(masks)
    T = masks.shape[0]
    skel = sk.get_skeleton(params.skeleton)
    rng = np.random.default_rng(seed)
    areas = np.count_nonzero(masks.reshape(T, -1), axis=1)
    present = np.flatnonzero(areas >= max(params.min_area, 1))  # (an empty frame is never a silhouette)
    start = _start(masks, present, skel, params, rng)
    flt = _new_filter(masks, areas, start, skel, rng)
    X, V = _initial_particles(flt, start)
    track = _Track.zeros(T, flt.model.dim)
    # with nothing ever seen the particles stay where initialised
    _filter_sequence(flt, track, X, V, start.t0, moving=present.size > 0)
    return _outputs(flt, track)


def _checked_masks(masks) -> np.ndarray:
    """``masks`` as a (T, H, W) bool array with T >= 1; a clear error otherwise."""
    masks = np.asarray(masks)
    if masks.ndim != 3:
        raise ValueError(f"silhouettes must be (T, H, W), got shape {masks.shape}")
    masks = masks.astype(bool, copy=False)
    if masks.shape[0] == 0:
        raise ValueError("silhouettes have no frames: nothing to track")
    return masks


# --- the start: frame, body height and scale, facing, initial pose


@dataclass(frozen=True)
class _Start:
    """Where and how the filter of one sequence starts (:func:`_start`)."""

    params: TrackerParams  # the tracker's, in scope for this body (:func:`_in_scope`), scale resolved
    t0: int                # the start frame
    whole: np.ndarray      # the frames of whole silhouettes (those after t0 give the initial velocity)
    x0: np.ndarray         # initial state (D,), before clipping to the limits
    shape: BodyShape       # the body's size (at the start frame)
    facing: int            # +1 right, -1 left, 0 free (:data:`FACINGS`)
    heights: np.ndarray | None  # body height per frame (T,) px; None: ``shape.height`` throughout


def _start(masks: np.ndarray, present: np.ndarray, skel: sk.Skeleton, params: TrackerParams,
           rng: np.random.Generator) -> _Start:
    """The filter's start: from a manual pose (``init.pose``), from the initial pose search on the
    silhouettes (``present``: the frames not empty), or, with nothing to see, a standing body."""
    facing = FACINGS[params.init.facing]
    if params.init.pose is not None:
        return _manual_start(masks, present, skel, params, facing)
    if present.size:
        return _search_start(masks, _whole_frames(masks, present), skel, params, rng, facing)
    return _unseen_start(masks, present, skel, params, facing)


def _manual_start(masks, present, skel, params, facing) -> _Start:
    """The manual pose, for the first seen frame; the knees free unless a facing is given."""
    x0, shape = manual_pose(params.init.pose, skel)
    params = _in_scope(params, travel_facing(masks, present, params.init.facing_travel * shape.height))
    t0 = int(present[0]) if present.size else 0
    return _Start(params, t0, present, x0, shape, facing if facing in (1, -1) else 0, None)


def _unseen_start(masks, present, skel, params, facing) -> _Start:
    """Nothing to see anywhere: an upright body of half the frame's height, centred, arms hanging."""
    H, W = masks.shape[1:]
    shape = BodyShape(0.5 * H, params.likelihood.width_scale)
    x0 = np.array([0.5 * W, 0.5 * H] + [np.pi] * skel.n_joints)
    for j, v in (("shoulder", 0.5 * np.pi), ("shoulder2", 0.5 * np.pi)):
        if j in skel.joints:
            x0[2 + skel.joint_index(j)] = v
    return _Start(params, 0, present, x0, shape, facing if facing in (1, -1) else 0, None)


def _whole_frames(masks: np.ndarray, present: np.ndarray) -> np.ndarray:
    """The frames of ``present`` whose silhouette is clear of the image border (a body entering the
    view would give too short a height); all of ``present`` when none is."""
    whole = present[[not touches_border(masks[t]) for t in present]]
    return whole if whole.size else present


def _search_start(masks, whole, skel, params, rng, facing) -> _Start:
    """The start found on the silhouettes: the body's height over the ``whole`` frames, its scale
    (``tracking.scale``), the terms in scope for a body that travels or not, the start frame (an
    ordinary pose near the first whole frame, :func:`start_frame`) and the initial pose search there;
    ``facing`` None (auto) takes the way the body travels, and without one both are searched."""
    ip = params.init
    if ip.height == "sequence":
        h0 = sequence_height(masks, whole, ip.height_percentile, ip.head_width)
    else:
        h0 = estimate_height(masks, whole, ip.height_frames)
    params, whole, seen = _body_scale(masks, whole, h0, params)
    travel = travel_facing(masks, whole, ip.facing_travel * h0)
    params = _in_scope(params, travel)
    t0 = start_frame(masks, whole, h0, ip.height_frames, ip.start)
    if seen is not None:  # the search starts from the height near the start frame
        h0 = float(seen[t0])
    x0, shape, facing = _best_start_pose(masks[t0], skel, h0, params, rng, travel if facing is None else facing)
    heights = None
    if seen is not None:  # the searched shape's, scaled as the silhouette's height changes from t0's
        heights = shape.height * limit_rate(seen, t0, params.scale_rate) / seen[t0]
    return _Start(params, t0, whole, x0, shape, facing, heights)


def _body_scale(masks, whole, h0, params):
    """``(params, whole, seen)``: whether the body's height is followed frame by frame
    (``tracking.scale``: ``frame``, or ``auto`` and a body that travels and changes size,
    :func:`scale_changes`). If so, ``params`` with ``scale: frame``, the whole bodies among the whole
    silhouettes (:func:`plausible_frames`) and their heights per frame (T,) px (:func:`frame_heights`);
    else ``params`` and ``whole`` as given and None."""
    if params.scale == "sequence":
        return params, whole, None
    ip = params.init
    body = plausible_frames(masks, whole, h0, params.scale_range, ip.head_width)
    body = body if body.size else whole
    seen = frame_heights(masks, body, masks.shape[0], ip.height_percentile, ip.head_width, params.scale_window)
    moves = travel_distance(masks, whole) >= ip.facing_travel * h0
    if params.scale == "frame" or (moves and scale_changes(seen[body], params.scale_change)):
        return replace(params, scale="frame"), body, seen
    return params, whole, None


def _best_start_pose(mask, skel, h0, params, rng, facing):
    """``(state, BodyShape, facing)`` of the best :func:`initial_pose_search` on ``mask``: facing
    ``facing``, or, for None or ``pose``, right then left (the first of equal scores)."""
    best = None
    for f in ((1, -1) if facing in (None, "pose") else (facing,)):
        x, shape, score = initial_pose_search(mask, skel, h0, params, rng, f)
        if best is None or score > best[2]:
            best = (x, shape, score, f)
    return best[0], best[1], best[3]


# --- the filter: its constants, the particles, the per-frame results


@dataclass(frozen=True)
class _Filter:
    """The condensation filter of one sequence: its silhouettes, body model, random generator and
    the dynamics' constants (Sec. II-B)."""

    masks: np.ndarray            # (T, H, W) bool
    areas: np.ndarray            # silhouette pixels per frame (T,)
    params: TrackerParams        # in scope for the body (:class:`_Start`)
    model: BodyModel
    rng: np.random.Generator
    heights: np.ndarray | None   # body height per frame (px), None: the model's throughout
    sx: np.ndarray               # the position noise's standard deviations (D,) px, rad
    sv: np.ndarray               # the velocity noise's (D,) px/frame, rad/frame
    damp: np.ndarray             # velocity kept per frame (D,): the joints' damping, 1 for tx, ty
    spread: np.ndarray           # the initial particles' spread (D,) px, rad
    parts: np.ndarray            # body part of each dimension (D,) (:func:`limb_partition`)
    groups: list                 # the dimensions sampled in turn: one group, or the parts (partitioned)

    @property
    def n(self) -> int:
        return self.params.particles


def _new_filter(masks, areas, start: _Start, skel: sk.Skeleton, rng) -> _Filter:
    """The filter for ``start``'s body."""
    params = start.params
    model = BodyModel(skel, start.shape, params, start.facing)
    sx, sv = _noise_vectors(model, params.noise)
    spread = np.full(model.dim, params.init.spread)
    spread[:2] = params.init.spread * 20.0
    parts = limb_partition(model)
    # damping applies to the joints only: a body's translation keeps its speed
    damp = np.full(model.dim, params.damping)
    damp[:2] = 1.0
    groups = [np.flatnonzero(parts == k) for k in range(parts.max() + 1)] if params.partitioned \
        else [np.arange(model.dim)]
    return _Filter(masks, areas, params, model, rng, start.heights, sx, sv, damp, spread, parts, groups)


def _particles_around(flt: _Filter, x: np.ndarray) -> np.ndarray:
    """``n`` particles (n, D) scattered around state ``x`` (clipped first) with the initial spread."""
    x = flt.model.clip(x)
    return flt.model.clip(x + flt.rng.normal(0, 1, (flt.n, flt.model.dim)) * flt.spread)


def _initial_particles(flt: _Filter, start: _Start):
    """``(X, V)``: the particles around the initial pose ("initialized ... with a Gaussian
    distribution at time t = 0", Sec. II-B), at rest but for the silhouette's initial translation
    velocity (:func:`centroid_velocity` over the whole frames from the start frame)."""
    X = _particles_around(flt, start.x0)
    V = np.zeros_like(X)
    whole = start.whole
    V[:, :2] = centroid_velocity(flt.masks, whole[whole >= start.t0], flt.params.init.height_frames)
    return X, V


@dataclass(frozen=True)
class _Track:
    """The filter's results per frame, filled in by :func:`_condensation_step`."""

    est: np.ndarray       # (T, D) state estimate
    est_v: np.ndarray     # (T, D) its velocity, forward in time
    ess: np.ndarray       # (T,) effective sample size of the weights
    loglik: np.ndarray    # (T,) log of the mean particle score
    lost: np.ndarray      # (T,) bool
    frames: list          # (T,) the prepared frames (lk.Frame)

    @classmethod
    def zeros(cls, T: int, D: int) -> _Track:
        return cls(np.zeros((T, D)), np.zeros((T, D)), np.zeros(T), np.zeros(T), np.zeros(T, bool), [None] * T)


def _filter_sequence(flt: _Filter, track: _Track, X, V, t0: int, moving: bool) -> None:
    """Condensation forward from the start frame ``t0`` (no prediction there: the particles are the
    initial ones); then, from its posterior with the velocities reversed, backward over the frames
    before it (a body entering the view: the filter starts where it is whole, and follows it out
    backwards). ``moving`` False: no prediction at all."""
    T = len(track.frames)
    lost_run = 0
    for t in range(t0, T):
        X, V, lost_run = _condensation_step(flt, track, t, X, V, moving and t > t0, lost_run, 1.0)
        if t == t0:
            X0, V0 = X.copy(), V.copy()
    X, V, lost_run = X0, -V0, 0
    for t in range(t0 - 1, -1, -1):
        X, V, lost_run = _condensation_step(flt, track, t, X, V, moving, lost_run, -1.0)


# --- one condensation step


def _condensation_step(flt: _Filter, track: _Track, t: int, X, V, predict: bool, lost_run: int, sign: float):
    """Filter frame ``t`` into ``track``; returns ``(X, V, lost_run)`` for the next frame. Predict
    with the dynamics (unless ``predict`` is False), re-initialise after ``reinit_after`` lost
    frames, weigh by likelihood times pose prior (annealed layers first), refine the best particle,
    estimate, judge lost, resample. An empty frame is coasted on the dynamics with uniform weights.
    ``sign`` -1 runs backwards in time: the particles' velocities then point to the past."""
    params, model = flt.params, flt.model
    if flt.heights is not None:
        model.set_height(flt.heights[t])
    frame = prepare_frame(flt.masks[t], params.likelihood, model.height)
    empty = flt.areas[t] < max(params.min_area, 1)
    if predict:
        X, V = _predict(flt, X, V, frame, empty)
    if not empty and lost_run >= params.reinit_after and params.init.pose is None:
        X, V = _reinitialised(flt, t)
        lost_run = 0
    if not empty:
        X, V = _annealed(flt, X, V, frame)
    stats, ll = model.stats_and_score(X, frame)
    if params.refine and not empty:
        _refine_best(flt, X, V, stats, ll, frame)
    w, track.loglik[t] = _weights(ll, empty)
    track.ess[t] = 1.0 / np.sum(w * w)
    track.est[t], track.est_v[t] = _estimate(params.estimate, w, X, V, empty, sign)
    track.frames[t] = frame
    # lost: judged online by the best particle's overlap (the estimate's is computed at the end)
    best_iou = lk.iou_from_stats(stats[int(np.argmax(w))][None], frame.fg_area)[0]
    track.lost[t] = empty or best_iou < params.lost_iou
    lost_run = lost_run + 1 if track.lost[t] else 0
    if not empty and track.ess[t] < params.resample_threshold * flt.n + 1e-9:
        idx = resample(params.resampling, w, flt.rng)
        X, V = X[idx], V[idx]
    return X, V, lost_run


def _dynamics_noise(flt: _Filter):
    """``(nv, nx)`` (n, D): one frame's Gaussian noise on the velocities and on the positions; a
    fraction of the particles draws it wider on one body part (they catch fast limb motions)."""
    params, n, D = flt.params, flt.n, flt.model.dim
    wide = params.noise.wide_fraction > 0  # (otherwise the scale is 1: nothing drawn)
    part = wide_noise_parts(n, flt.parts, params.noise, flt.rng) if wide else None
    nv = flt.rng.standard_normal((n, D))
    nv *= flt.sv
    nx = flt.rng.standard_normal((n, D))
    nx *= flt.sx
    if wide:
        widen_noise(nv, nx, part, flt.parts, float(params.noise.wide_factor))
    return nv, nx


def _predict(flt: _Filter, X, V, frame: lk.Frame, empty: bool):
    """``(X, V)`` predicted by the dynamics: damped constant velocity plus Gaussian noise, the limits
    stopping a joint. With partitioned sampling (MacCormick & Isard) one part's noise is added, the
    particles weighed and resampled, then the next part's, so each step searches a few dimensions."""
    nv, nx = _dynamics_noise(flt)
    model, groups = flt.model, flt.groups
    # the deterministic drift first, for every part: the parts not yet sampled are then at their
    # predicted place while an earlier part is weighed
    V = V * flt.damp
    X = X + V
    for g, dims in enumerate(groups):
        _add_noise(X, V, nv, nx, dims, model.lo, model.hi)
        if not empty and g < len(groups) - 1:
            ll = model.loglik(X, frame)
            idx = resample(flt.params.resampling, np.exp(ll - ll.max()), flt.rng)
            X, V, nv, nx = X[idx], V[idx], nv[idx], nx[idx]
    return X, V


def _reinitialised(flt: _Filter, t: int):
    """``(X, V)`` at rest around the initial pose search's answer on frame ``t`` (the body was lost)."""
    model = flt.model
    x_new, _, _ = initial_pose_search(flt.masks[t], model.skeleton, model.height, flt.params, flt.rng, model.facing)
    X = _particles_around(flt, x_new)
    return X, np.zeros_like(X)


def _annealed(flt: _Filter, X, V, frame: lk.Frame):
    """``(X, V)`` after ``layers - 1`` annealed layers (Deutscher et al.): softened weights,
    resampling, a shrinking diffusion."""
    params, model = flt.params, flt.model
    for layer in range(params.layers - 1):
        ll = model.loglik(X, frame) * 0.5 ** (params.layers - 1 - layer)
        w = np.exp(ll - ll.max())
        idx = resample(params.resampling, w, flt.rng)
        X, V = X[idx], V[idx]
        X = model.clip(X + flt.rng.normal(0, 1, (flt.n, model.dim)) * flt.sx * params.layer_noise ** (layer + 1))
    return X, V


def _refine_best(flt: _Filter, X, V, stats, ll, frame: lk.Frame) -> None:
    """Local search from the best particle (after the data-driven proposals); the refined state
    replaces the weakest particle, in place in ``X``, ``V``, ``stats`` and ``ll``, with its own score."""
    b, k = int(np.argmax(ll)), int(np.argmin(ll))
    x_start, v_start = _proposed(flt, X[b], ll[b], V[b], frame)
    x_ref, stats_ref, ll_ref = _local_search(flt, x_start, frame)
    X[k], V[k] = x_ref, v_start + (x_ref - x_start)
    stats[k], ll[k] = stats_ref, ll_ref


def _proposed(flt: _Filter, x, score, v, frame: lk.Frame):
    """``(state, velocity)`` of particle ``x`` (of score ``score``) after the data-driven jumps that
    are on (:mod:`fqhma.tracking.proposals`): arms, then a leg, then the hip."""
    params, model = flt.params, flt.model
    x_start, s_start = x, score
    if params.arm_proposals:
        x_start, s_start = arm_proposals(x_start, s_start, model, frame)
    # an arm that jumped starts at rest; a leg or the hip keeps its velocity (a stride
    # goes on: 189 synthetic sequences, at rest -> kept: hip/knee 5.4/6.5 -> 4.8/5.9 deg)
    v_start = np.where(x_start != x, 0.0, v)
    if params.leg_proposals:
        x_start, s_start = leg_proposals(x_start, s_start, model, frame)
    if params.root_proposals:
        x_start, s_start = root_proposals(x_start, s_start, model, frame)
    return x_start, v_start


def _local_search(flt: _Filter, x, frame: lk.Frame):
    """``(state, render_stats row, score)`` after ``refine`` rounds of local search from ``x``
    (``refine_by``: :func:`limb_search` or :func:`local_sweeps`)."""
    params, model = flt.params, flt.model
    if params.refine_by == "limb":
        return limb_search(x, model, frame, params.refine)
    x_ref = local_sweeps(x, model, frame, params.refine)
    stats_ref, ll_ref = model.stats_and_score(x_ref[None], frame)
    return x_ref, stats_ref[0], ll_ref[0]


def _weights(ll: np.ndarray, empty: bool):
    """``(w, log-likelihood)`` from the particles' scores ``ll`` (P,): the normalised weights
    ``w_i ~ exp(ll_i)`` (uniform for an empty frame: no observation) and the frame's
    ``log mean_i exp(ll_i)``."""
    m = ll.max()
    lik = np.exp(ll - m)
    loglik = m + np.log(np.mean(lik))
    if empty:
        w = np.full(ll.shape[0], 1.0 / ll.shape[0])  # no observation: coast on the dynamics
    else:
        w = lik / lik.sum()
    return w, loglik


def _estimate(rule: str, w, X, V, empty: bool, sign: float):
    """``(state, velocity forward in time)`` of a frame from the weighted particles: ``rule`` ``map``
    (the best particle; the mean for an empty frame) or ``mean``."""
    if rule == "map" and not empty:
        i = int(np.argmax(w))
        return X[i], sign * V[i]
    return weighted_mean(w, X), sign * weighted_mean(w, V)


# --- the output columns


def _outputs(flt: _Filter, track: _Track) -> dict:
    """The columns (:func:`track_columns`): the estimates smoothed and wrapped, drawn at each frame's
    body height for their lengths, landmarks and overlap with the silhouette."""
    model, params = flt.model, flt.params
    T = len(track.frames)
    est, est_v = track.est, track.est_v
    w = smoothing_window(T, params.smooth, params.smooth_order) if params.smooth else 0
    if w:
        est, est_v = smooth_estimates(est, model, w, params.smooth_order)
    est[:, 2:] = np.mod(est[:, 2:], sk.TWO_PI)  # (the shoulders' range may start below 0)
    iou, lengths, lm = _drawn(est, track.frames, model, flt.heights)
    out = {"frame": np.arange(T, dtype=np.int32)}
    for i, name in enumerate(model.names):
        out[name] = est[:, i]
    out["tx_vel"], out["ty_vel"] = est_v[:, 0], est_v[:, 1]
    for i, j in enumerate(model.skeleton.joints):
        out[f"{j}_vel"] = est_v[:, 2 + i]
    for k in LENGTH_KEYS:
        out[f"len_{k}"] = lengths[k]
    for name in landmark_names(model.skeleton):
        out[f"{name}_x"], out[f"{name}_y"] = lm[name][:, 0], lm[name][:, 1]
    out["ess"], out["log_likelihood"], out["iou"], out["lost"] = track.ess, track.loglik, iou, track.lost
    for k, v in out.items():  # the contract: never a NaN
        if v.dtype.kind == "f" and not np.isfinite(v).all():
            raise FloatingPointError(f"tracking produced non-finite values in column {k!r}")
    return out


def _drawn(est: np.ndarray, frames: list, model: BodyModel, heights):
    """``(iou (T,), lengths {k: (T,)} px, landmarks {name: (T, 2)} image px)`` of the estimates
    ``est`` (T, D) drawn at each frame's body height (``heights``, None: the model's), all capsules
    of one height drawn at once; ``iou``: the drawn estimate's overlap with the frame's silhouette within
    the image (model pixels off the image are not counted: the silhouette there is unknown, and a body
    partly in view, tracked right, overlaps what is in view)."""
    T = len(frames)
    body = np.full(T, model.height) if heights is None else heights
    iou = np.zeros(T)
    lengths = {k: np.zeros(T) for k in LENGTH_KEYS}
    lm = {}
    for h in np.unique(body):
        sel = np.flatnonzero(body == h)
        model.set_height(h)
        caps = model.capsules(est[sel])
        for i, t in enumerate(sel):
            on_image = replace(frames[t], off_image=False)
            iou[t] = lk.iou_from_stats(lk.render_stats(caps[i:i + 1], on_image), on_image.fg_area)[0]
        for k in LENGTH_KEYS:
            lengths[k][sel] = model.lengths[k]
        for name, v in model.landmarks_image(est[sel]).items():
            lm.setdefault(name, np.zeros((T, 2)))[sel] = v
    return iou, lengths, lm


@nb.njit(cache=True)
def _clip_kernel(X, lo, hi, out):
    """``out = np.clip(X, lo, hi)`` for ``X`` (P, D), ``lo``, ``hi`` (D,) (a NaN stays NaN)."""
    for i in range(X.shape[0]):
        for d in range(X.shape[1]):
            v = X[i, d]
            v = lo[d] if v < lo[d] else v
            out[i, d] = hi[d] if v > hi[d] else v


@nb.njit(cache=True)
def _add_noise(X, V, nv, nx, dims, lo, hi):
    """The dynamics' noise on dimensions ``dims``, in place: ``V += nv``, ``X + nv + nx`` clipped to
    ``[lo, hi]`` (as ``np.clip``); a clipped coordinate's velocity is zeroed (it stopped at its limit)."""
    for i in range(X.shape[0]):
        for d in dims:
            V[i, d] += nv[i, d]
            xn = X[i, d] + nv[i, d] + nx[i, d]
            xc = lo[d] if xn < lo[d] else xn
            xc = hi[d] if xc > hi[d] else xc
            if xc != xn:
                V[i, d] = 0.0
            X[i, d] = xc


#: Joints whose jumps the smoothing takes the short way round the circle: a shoulder is a ball joint,
#: and the arm proposals move an upper arm anywhere at once, across its stop too (SHOULDER_STOPS).
#: The other joints' stops are a leg pointing up or a limb folded onto itself, which no move crosses.
CIRCULAR_JOINTS = ("shoulder", "shoulder2")


def range_cut(lo: float, hi: float) -> float:
    """The angle (rad) in the middle of the gap a joint range ``[lo, hi]`` leaves on the circle,
    below ``lo``: 0 for a range within (0, 2 pi) centred on pi."""
    c = 0.5 * (lo + hi) - np.pi
    return 0.0 if abs(c) < 1e-9 else float(c)


def wrap_into_limits(x: np.ndarray, lo, hi) -> np.ndarray:
    """Angles ``x`` (rad) wrapped into the joint ranges ``[lo, hi]`` (broadcast with ``x``): those in
    the gap a range leaves on the circle moved to the nearer limit."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    cut = np.vectorize(range_cut)(lo, hi) if lo.ndim else range_cut(float(lo), float(hi))
    return np.clip(np.mod(x - cut, sk.TWO_PI) + cut, lo, hi)


def smooth_estimates(est: np.ndarray, model: BodyModel, window: int, order: int):
    """Fixed-interval smoothing of the per-frame estimates ``est`` (T, D): a Savitzky-Golay filter
    (``scipy.signal.savgol_filter``, ``window`` frames, polynomial ``order``) over tx, ty and the
    angles, velocities from the same fit's derivative (px/frame, rad/frame); the fit held to the joint
    limits. The filter sees past and future frames alike, so the lag of the forward filter on fast
    limbs cancels. With ``smooth_wrap: shoulders`` (the default) the shoulders
    (:data:`CIRCULAR_JOINTS`) are unwrapped first, as an arm may jump across its stop, and wrapped
    back into their range after (:func:`wrap_into_limits`: a fit in the gap goes to the nearer limit
    on the circle). The other joints (with ``plain``, all) are smoothed as plain numbers: no
    unwrapping (a jump of more than pi is a real move through pi) and no wrapping (an overshoot below
    a lower limit must not reappear at the upper one)."""
    from scipy.signal import savgol_filter

    circ = [i for i, n in enumerate(model.names) if n in CIRCULAR_JOINTS] \
        if model.params.smooth_wrap == "shoulders" else []
    x = np.array(est, dtype=float, copy=True)
    if circ:
        x[:, circ] = np.unwrap(x[:, circ], axis=0)
    fit = savgol_filter(x, window, order, axis=0, mode="interp")
    vel = savgol_filter(x, window, order, deriv=1, axis=0, mode="interp")
    if circ:
        fit[:, circ] = wrap_into_limits(fit[:, circ], model.lo[circ], model.hi[circ])
    return model.clip(fit), vel


def smoothing_window(T: int, window: int, order: int) -> int:
    """The window used for a sequence of ``T`` frames: ``window``, shrunk to the largest odd number
    <= T for a short sequence; 0 (no smoothing) when that is not above ``order``."""
    w = min(window, T if T % 2 else T - 1)
    return w if w > order else 0


def limb_partition(model: BodyModel) -> np.ndarray:
    """Part index (D,) of every state dimension: 0 torso (tx, ty, trunk), then one per limb."""
    part = np.zeros(model.dim, np.int64)
    for k, dims in enumerate(_limb_dims(model), start=1):
        part[list(dims)] = k
    return part


def wide_noise_parts(n: int, parts: np.ndarray, noise: NoiseParams, rng: np.random.Generator) -> np.ndarray:
    """Which body part (an index of ``parts``' values) each of ``n`` particles draws wide noise on,
    -1 for none: a ``wide_fraction`` of them, one part each drawn at random (a limb, or the torso). A
    whole-body wide step would spoil the other limbs; one part at a time lets a lost limb jump back."""
    n_parts = int(parts.max()) + 1
    wide = rng.random(n) < noise.wide_fraction
    which = rng.integers(0, n_parts, n)
    return np.where(wide, which, -1)


@nb.njit(cache=True)
def widen_noise(nv, nv2, part, parts, factor):
    """Multiply, in place, the noise ``nv`` and ``nv2`` (n, D) of particle ``i`` by ``factor`` on the
    dimensions ``d`` with ``parts[d] == part[i]`` (:func:`wide_noise_parts`)."""
    for i in range(nv.shape[0]):
        if part[i] < 0:
            continue
        for d in range(nv.shape[1]):
            if parts[d] == part[i]:
                nv[i, d] *= factor
                nv2[i, d] *= factor


def landmark_names(skeleton: sk.Skeleton) -> tuple[str, ...]:
    """Landmarks written per frame: the skeleton's plus the hip ``H`` and the head centre ``Hd``."""
    return skeleton.landmarks + ("H", "Hd")


def track_columns(skeleton_name: str) -> list[str]:
    """Column order of the pose part of ``data/tracks.parquet`` (after the sequence columns)."""
    skel = sk.get_skeleton(skeleton_name)
    cols = ["frame", "tx", "ty", "tx_vel", "ty_vel", *skel.joints, *(f"{j}_vel" for j in skel.joints)]
    cols += [f"len_{k}" for k in LENGTH_KEYS]
    for name in landmark_names(skel):
        cols += [f"{name}_x", f"{name}_y"]
    return cols + ["ess", "log_likelihood", "iou", "lost"]


def tracks_schema(skeleton_name: str):
    """pyarrow schema of ``data/tracks.parquet`` with units, angle convention and skeleton metadata."""
    import pyarrow as pa

    skel = sk.get_skeleton(skeleton_name)
    flds = [pa.field(c, pa.string()) for c in ("sequence_id", "subject", "activity", "environment")]
    flds.append(pa.field("run", pa.int32()))
    for c in track_columns(skeleton_name):
        typ = pa.int32() if c == "frame" else pa.bool_() if c == "lost" else pa.float64()
        flds.append(pa.field(c, typ))
    units = {"run": "tracker run of the sequence (tracking.runs; 0-based, each with its own seed)",
             "frame": "index (0-based)", "tx": "px", "ty": "px (y down)", "tx_vel": "px/frame",
             "ty_vel": "px/frame", "joint angles": "rad in [0, 2 pi)", "<joint>_vel": "rad/frame",
             "len_*": "px", "<L>_x, <L>_y": "image px (y down)",
             "ess": "effective sample size (particles)",
             "log_likelihood": "log of the mean unnormalised particle score (likelihood times pose prior)",
             "iou": "intersection over union of the drawn estimate with the silhouette, within the image",
             "lost": "silhouette empty or body lost (coasting on the dynamics)"}
    meta = {"units": json.dumps(units), "angle_convention": json.dumps(ANGLE_CONVENTION),
            "skeleton": json.dumps({"name": skel.name, "joints": list(skel.joints),
                                    "landmarks": list(landmark_names(skel))})}
    return pa.schema(flds, metadata=meta)


# ----------------------------------------------------------------------------------------------
# Errors against ground truth


def tracking_params(cfg) -> dict:
    """Validated ``tracking.*``: ``{"params": plain dict for TrackerParams.from_dict, "seed", "runs", "n_jobs"}``
    (``n_jobs`` from ``compute.n_jobs``, for callers that size a pool by it)."""
    from omegaconf import OmegaConf

    from fqhma.compute import compute_params

    from_config(TrackingConfig, cfg, "tracking")  # every check, before any work
    d = OmegaConf.to_container(cfg.tracking, resolve=True)
    seed, runs = d.pop("seed"), d.pop("runs")
    n_jobs = compute_params(cfg).n_jobs
    return {"params": d, "seed": seed, "n_jobs": n_jobs, "runs": runs}
