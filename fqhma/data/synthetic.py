"""The embedded synthetic dataset: 2-D kinematic people performing the activities of KTH and Weizmann.

Issue 2, "The embedded default dataset". Subjects are bodies of the ``full`` skeleton of
:mod:`fqhma.skeleton` (its conventions, its :func:`~fqhma.skeleton.forward`) with their own segment
lengths, widths, stature, colours and style; the motion generators give, per frame, the joint angles
(rad, ``[0, 2 pi)``) and the hip position in the image (pixels, y down). :mod:`fqhma.data.render` draws them.

How the motions are built
-------------------------
Each generator returns the absolute *segment directions* (``phi``, :mod:`fqhma.skeleton`) of a person
seen from the side facing image-right (or from the front), as functions of the activity's phase; a
person walking right-to-left is the mirror image (``phi -> -phi``); :func:`joint_angles` inverts
:func:`fqhma.skeleton.segment_directions`. The hip height comes from ground contact (the lowest ankle
touches the ground). In gaits and jumps the feet are planted: a leg is in stance for a fixed part of
the cycle (the duty factor), the hip stands on the stance leg that touched down last (over a double
support its height passes smoothly from the other leg's), and in flight phases (jog, run, jump; the
little hop of jack) it moves from the take-off height to the touch-down height plus a ballistic lift
``g tau (t_f - tau) / 2`` (``g`` scaled to pixels by the body height, 1.75 m). Legs that would reach
below the ground are drawn in towards the hip along their hip-ankle line (two-link inverse
kinematics: the knee flexes, the thigh lifts), which is continuous in time: the joint angles change
between frames at most as fast as real people's (knee ~15-20 deg per frame at 25 fps walking, ~35
running). The speed is not drawn but follows from the legs: the hip moves over the planted ankle,
plus the roll over the (undrawn) foot, and in flight at the mean stance speed; stride = speed / cadence.

Walk, jog and run differ as people's do (gait literature: Novacheck 1998, "The biomechanics of
running", Gait & Posture 7): cadence, duty factor (walk > 0.5, double support; jog and run < 0.5, a
flight phase), thigh excursion (stride), swing-phase knee flexion, elbow flexion, arm swing, trunk lean.
Each style parameter has a range per activity (:data:`STYLE`) and adjacent activities' ranges overlap;
a subject has one quantile per parameter, shared across activities (a brisk walker is a brisk runner),
mixed 3:1 with a per-repetition draw, so that the classes overlap across subjects.

Frontal views draw the trunk 1.45 times as wide as :data:`fqhma.skeleton.WIDTHS` (shoulders seen
from the front are wider than deep); the joint angles themselves never depart from the skeleton's limits
(:func:`clamp_to_limits`; only the mirrored arm of a deep bend needs it).

Visibility (the brief's choice to document): the camera is static, and a clip of a travelling activity
(walk, jog, run, jump) lasts while the whole body is in view: its length is the configured number of
frames, shortened when needed so that the body, widths included, stays inside the frame in every frame,
and its start position is drawn inside the feasible range. A runner's clip is therefore shorter than a
walker's: in the default config, run 22-36 frames (mean 29) at 66 px body height (environment A),
31-46 at 54 px (B); jog 33-52 in A; walk 38-57; jump and the stationary activities keep their 42-58.
"""
from __future__ import annotations

import zlib
from dataclasses import dataclass, field, fields
from typing import ClassVar

import numpy as np

from fqhma import skeleton as sk
from fqhma.config import BOOLEAN, Spec, check_fields, integer, invalid, names, number, one_of, param
from fqhma.data.render import FOURCCS

ACTIVITIES = ("walk", "jog", "run", "bend", "jack", "jump", "wave1", "wave2")
#: Camera view per activity, as in KTH and Weizmann: frontal for the arm-spreading activities.
VIEW = {"walk": "side", "jog": "side", "run": "side", "jump": "side", "bend": "side",
        "jack": "frontal", "wave1": "frontal", "wave2": "frontal"}
#: Activities whose clips cross the frame; their direction alternates with the repetition.
TRAVELLING = ("walk", "jog", "run", "jump")
STYLES = ("wall", "field", "ground", "room")
G = 9.81            # m/s^2
BODY_M = 1.75       # metres of a body, to scale g to pixels
FULL = sk.get_skeleton("full")

#: Style parameter ranges ``(low, high)`` per activity: degrees, Hz, fractions of the cycle or of the
#: body height. Adjacent gaits overlap on purpose.
STYLE = {
    "walk": dict(freq=(0.80, 1.10), duty=(0.57, 0.64), thigh_mean=(4, 9), thigh_amp=(18, 29),
                 knee_base=(2, 6), knee_stance=(8, 18), knee_swing=(52, 74), arm_mean=(-4, 4),
                 arm_swing=(10, 30), elbow=(10, 48), elbow_swing=(4, 12), lean=(0, 6),
                 foot_roll=(0.12, 0.26)),
    "jog": dict(freq=(1.00, 1.36), duty=(0.35, 0.46), thigh_mean=(7, 13), thigh_amp=(14, 33),
                knee_base=(6, 12), knee_stance=(20, 32), knee_swing=(54, 92), arm_mean=(-8, 2),
                arm_swing=(12, 38), elbow=(34, 86), elbow_swing=(6, 16), lean=(3, 10),
                foot_roll=(0.08, 0.24)),
    "run": dict(freq=(1.20, 1.56), duty=(0.27, 0.38), thigh_mean=(10, 17), thigh_amp=(19, 38),
                knee_base=(8, 16), knee_stance=(22, 34), knee_swing=(78, 124), arm_mean=(-12, 0),
                arm_swing=(10, 46), elbow=(66, 100), elbow_swing=(8, 20), lean=(6, 15),
                foot_roll=(0.03, 0.18)),
    # forward two-footed hops (Weizmann `jump`)
    "jump": dict(freq=(1.5, 2.1), duty=(0.50, 0.64), hop=(0.22, 0.40), crouch_knee=(45, 75),
                 crouch_hip=(30, 50), tuck_knee=(15, 40), tuck_hip=(15, 35), lean=(8, 16),
                 crouch_lean=(15, 35), arm_back=(30, 55), arm_fwd=(40, 80), elbow=(15, 35)),
    # one slow bend to the ground and back (Weizmann `bend`)
    "bend": dict(freq=(0.38, 0.55), lean=(75, 105), hip_shift=(6, 14), knee=(5, 25),
                 arm_fwd=(5, 20), elbow=(8, 22)),
    "jack": dict(freq=(1.15, 1.65), arm_low=(6, 14), arm_high=(160, 176), leg_low=(2, 5),
                 leg_high=(14, 22), knee=(4, 14), elbow=(5, 20)),
    "wave1": dict(freq=(1.5, 2.5), arm_mean=(115, 140), arm_amp=(8, 18), elbow=(30, 55),
                  elbow_amp=(20, 40), rest_arm=(4, 10), rest_elbow=(5, 15)),
    "wave2": dict(freq=(0.9, 1.5), arm_mean=(95, 115), arm_amp=(40, 60), elbow=(5, 20),
                  elbow_amp=(5, 15), lag=(0.0, 0.05)),
}

#: Presets of the two named rendering environments, the scene keys (:class:`Scene`) that are not given
#: take them (a new name: ``A``'s): ``A`` a brick wall over a pavement (Weizmann-like; the keys'
#: defaults, and the feet's row), ``B`` a field under a sky (KTH outdoor-like), smaller, blurred, noisier.
ENVIRONMENTS = {
    "A": dict(ground=0.92),
    "B": dict(style="field", body_height=54.0, noise=6.0, blur=0.7, ground=0.86),
}


def _code(name: str) -> int:
    """A stable integer for a name, to key random streams (independent of the other sequences)."""
    return zlib.crc32(name.encode())


@dataclass(frozen=True)
class Subject:
    """A synthetic person: body, appearance and style (Sec. II-A body model).

    ``stature`` scales the environment's body height (dimensionless); ``lengths``/``widths`` are
    fractions of body height; ``quantiles`` place the person in each style range of :data:`STYLE`;
    ``colours`` are RGB 0-255.
    """

    name: str
    index: int
    stature: float
    lengths: dict
    widths: dict
    quantiles: dict
    first_direction: int
    wave_side: int
    colours: dict
    sleeves: bool


def subject_name(index: int) -> str:
    """``s01`` for index 0, ``s02`` for 1, ..."""
    return f"s{index + 1:02d}"


_SHIRTS = [(200, 40, 40), (40, 70, 170), (230, 200, 40), (30, 140, 60), (240, 240, 235), (20, 20, 25),
           (150, 50, 160), (240, 120, 30), (60, 180, 200), (120, 30, 40)]
_TROUSERS = [(30, 40, 90), (20, 20, 20), (90, 70, 50), (60, 60, 70), (150, 130, 90), (40, 60, 40),
             (110, 20, 30), (200, 200, 200)]
_SKINS = [(240, 200, 170), (215, 165, 125), (175, 120, 85), (120, 80, 55), (90, 60, 40)]


def make_subject(seed: int, index: int) -> Subject:
    """Subject number ``index`` (0-based) of the dataset drawn from ``seed``; the same in every
    environment and independent of how many subjects there are."""
    rng = np.random.default_rng([seed, 11, index])
    stature = float(rng.uniform(0.90, 1.10))
    lengths = {k: v * float(rng.normal(1.0, 0.04)) for k, v in sk.PROPORTIONS.items()}
    build = float(rng.uniform(0.85, 1.25))      # slim to broad, all segments together
    widths = {k: v * build * float(rng.normal(1.0, 0.05)) for k, v in sk.WIDTHS.items()}
    params = sorted({p for ranges in STYLE.values() for p in ranges})
    quantiles = {p: float(u) for p, u in zip(params, rng.random(len(params)))}
    colours = {
        "shirt": np.array(_SHIRTS[rng.integers(len(_SHIRTS))], float) * rng.uniform(0.85, 1.1),
        "trousers": np.array(_TROUSERS[rng.integers(len(_TROUSERS))], float) * rng.uniform(0.85, 1.1),
        "skin": np.array(_SKINS[rng.integers(len(_SKINS))], float) * rng.uniform(0.95, 1.05),
    }
    colours = {k: tuple(np.clip(v, 0, 255).round(1)) for k, v in colours.items()}
    return Subject(
        name=subject_name(index), index=index, stature=stature, lengths=lengths, widths=widths,
        quantiles=quantiles, first_direction=int(rng.choice([-1, 1])),
        wave_side=int(rng.choice([1, 1, 1, -1])), colours=colours, sleeves=bool(rng.random() < 0.5),
    )


#: The keys of a scene that draw what cameras do (docs/synthetic.md): away from their defaults, the
#: scene is drawn by :mod:`fqhma.data.wild`. Units: fractions of the body height for lengths.
WILD_KEYS = ("body", "outfit", "shadow", "shadow_length", "shadow_direction", "shadow_softness", "depth_change",
             "zoom", "shake", "light_drift", "edges", "contrast", "grey", "exposure")


@dataclass(frozen=True)
class Scene:
    """What a rendering environment looks like: the keys of ``synthetic.environments.<name>`` that the
    renderer reads (meanings: conf/synthetic/default.yaml, docs/synthetic.md): body height of a stature-1
    subject (px), sensor noise (grey levels, std), optical blur (px, std), background ``style`` (one of
    :data:`STYLES`), ground row (fraction of the frame height; None: the preset of the environment's name,
    :data:`ENVIRONMENTS`) and what cameras do (:data:`WILD_KEYS`). An optional key given as None takes its
    default, as if left out."""

    GROUP: ClassVar[str] = "synthetic.environments.<name>"

    body_height: float = param(66.0, number(16, unit="px, at most 0.6 x synthetic.height"))
    noise: float = param(3.0, number(0, 40, unit="grey levels"))
    blur: float = param(0.0, number(0, 5, unit="px"))
    style: str = param("wall", one_of(STYLES))
    ground: float | None = param(None, number(0.5, 1, unit="fraction of the frame height").or_null(), optional=True)
    # what cameras do (issue 26, :mod:`fqhma.data.wild`); the defaults leave the scene as A's and B's
    body: str = param("capsules", one_of(("capsules", "figure"))
                      .with_words("capsules (the tracker's model) | figure (fqhma.data.body)").or_null(), optional=True)
    outfit: str = param("plain", one_of(("plain", "varied")).or_null(), optional=True)
    shadow: float = param(0.0, number(0, 0.9, unit="darkening of the floor in the shadow; 0: none").or_null(),
                          optional=True)
    shadow_length: float = param(0.8, number(0.1, 3, unit="shadow length / body height").or_null(), optional=True)
    shadow_direction: float = param(60.0, number(-180, 180, unit="degrees: 0 image-right, 90 up, -90 down")
                                    .or_null(), optional=True)
    shadow_softness: float = param(0.03, number(0, 0.5, unit="blur std / body height").or_null(), optional=True)
    depth_change: float = param(1.0, number(1, 4, unit="largest end/start scale ratio; 1: none").or_null(),
                                optional=True)
    zoom: float = param(1.0, number(1, 4, unit="largest zoom ratio in a clip; 1: none").or_null(), optional=True)
    shake: float = param(0.0, number(0, 10, unit="px, std of the camera's translation").or_null(), optional=True)
    light_drift: float = param(0.0, number(0, 0.5, unit="amplitude of the gain's slow change").or_null(),
                               optional=True)
    edges: float = param(0.0, number(0, 1, unit="fraction of travelling clips entering or leaving").or_null(),
                         optional=True)
    edge_visible: float = param(0.3, number(0, 1, lo_open=True, unit="least fraction of the body's width in view "
                                             "in an entering or leaving clip's frames").or_null(), optional=True)
    contrast: float = param(70.0, number(0, 200, unit="least RGB distance clothes-background").or_null(),
                            optional=True)
    exposure: float = param(0.0, number(0, 1, unit="fraction of the frame interval the shutter is open "
                                        "(motion blur); 0: an instant").or_null(), optional=True)
    grey: bool = param(False, BOOLEAN.with_words("true | false (a monochrome camera, as KTH's)").or_null(),
                       optional=True)

    def __post_init__(self):
        for f in fields(Scene):  # an optional key given as None: its default
            if f.metadata.get("optional") and getattr(self, f.name) is None:
                object.__setattr__(self, f.name, f.default)
        check_fields(self)


@dataclass(frozen=True, kw_only=True)
class Environment(Scene):
    """A rendering environment: the :class:`Scene` of environment ``name`` (its ground row resolved) in
    frames of ``width`` x ``height`` px at ``fps`` frames/s (``synthetic.*``)."""

    name: str
    width: int
    height: int
    fps: float

    def __post_init__(self):
        ground = ENVIRONMENTS.get(self.name, ENVIRONMENTS["A"])["ground"] if self.ground is None else self.ground
        object.__setattr__(self, "ground", float(ground))
        super().__post_init__()

    @property
    def ground_y(self) -> float:
        return self.ground * self.height

    @property
    def wild(self) -> bool:
        """True when any key of :data:`WILD_KEYS` departs from its default: the scene is then drawn
        by :mod:`fqhma.data.wild` (else by :func:`render`, as the environments A and B)."""
        return any(getattr(self, f.name) != f.default for f in fields(Scene) if f.name in WILD_KEYS)


def make_environment(name: str, **keys) -> Environment:
    """Environment ``name`` with the :class:`Scene` keys and the frame's ``width``, ``height`` and ``fps``
    given in ``keys`` (None values ignored); a scene key not given takes the preset of ``name``
    (:data:`ENVIRONMENTS`; a new name: ``A``'s), else its default; the frame, ``synthetic.*``'s defaults."""
    frame = {f.name: f.default for f in fields(SyntheticParams) if f.name in ("width", "height", "fps")}
    return Environment(name=name, **{**frame, **ENVIRONMENTS.get(name, ENVIRONMENTS["A"]),
                                     **{k: v for k, v in keys.items() if v is not None}})


def environment(name: str, params: EnvironmentParams, synthetic: SyntheticParams) -> Environment:
    """The renderer's environment of ``synthetic.environments.<name>`` (``params``) in ``synthetic``'s frames."""
    return Environment(name=name, width=synthetic.width, height=synthetic.height, fps=synthetic.fps,
                       **{f.name: getattr(params, f.name) for f in fields(Scene)})


@dataclass
class Motion:
    """Ground truth of one sequence: joint angles (rad, ``[0, 2 pi)``, (T,) each, the ``full``
    skeleton), segment lengths (px), drawn widths (px), hip position ``tx, ty`` (image px, y down),
    ``direction`` (+1 facing/moving image-right, -1 left; +1 for frontal views), ``view``."""

    sequence_id: str
    subject: str
    activity: str
    environment: str
    repetition: int
    fps: float
    angles: dict
    lengths: dict
    widths: dict
    tx: np.ndarray
    ty: np.ndarray
    direction: int
    view: str
    style: dict = field(default_factory=dict)
    #: per-frame image scale of ``lengths`` (T,), None for 1 (:mod:`fqhma.data.wild`: depth and zoom)
    scale: np.ndarray | None = None
    #: per-frame camera truth of :mod:`fqhma.data.wild` (``zoom``, ``shift_x``, ``shift_y``, ``ground_y``,
    #: ``visible``: arrays (T,)), None for a static camera and a body wholly in view
    camera: dict | None = None

    @property
    def n_frames(self) -> int:
        return len(self.tx)

    def world_landmarks(self) -> dict:
        """Landmarks relative to the hip (px, y up), (T, 2) each, via :func:`fqhma.skeleton.forward`."""
        return sk.forward(self.angles, self.lengths)

    def landmarks(self) -> dict:
        """Landmarks in the image (px, y down), (T, 2) each: ``S, E, W, K, A, E2, W2, K2, A2, H, Hd``."""
        world = self.world_landmarks()
        if self.scale is not None:
            world = {k: v * self.scale[:, None] for k, v in world.items()}
        return {k: sk.to_image(v, self.tx, self.ty) for k, v in world.items()}


def sequence_id(subject: str, activity: str, environment: str, repetition: int) -> str:
    """``<subject>_<activity>_<env>_<rep>``, e.g. ``s03_walk_A_1``."""
    return f"{subject}_{activity}_{environment}_{repetition}"


def joint_angles(dirs: dict) -> dict:
    """Joint angles (rad, ``[0, 2 pi)``) of the ``full`` skeleton from absolute segment directions
    ``phi`` (rad): the inverse of :func:`fqhma.skeleton.segment_directions`."""
    hp = 0.5 * np.pi
    t = np.asarray(dirs["trunk"], float)
    a = {
        "trunk": t,
        "shoulder": dirs["upper_arm"] - t - hp,
        "elbow": dirs["forearm"] - dirs["upper_arm"] + np.pi,
        "hip": dirs["thigh"] + np.pi,
        "knee": dirs["shank"] - dirs["thigh"] + np.pi,
        "shoulder2": t - dirs["upper_arm2"] - hp,
        "elbow2": dirs["upper_arm2"] - dirs["forearm2"] + np.pi,
        "hip2": np.pi - dirs["thigh2"],
        "knee2": dirs["thigh2"] - dirs["shank2"] + np.pi,
    }
    return {j: sk.wrap(a[j]) for j in FULL.joints}


def clamp_to_limits(angles: dict, skeleton=FULL) -> dict:
    """Joint angles (rad, ``[0, 2 pi)``) moved into the skeleton's limits: a value beyond them lies
    near the cut at ``0 = 2 pi`` and goes to the circularly nearer limit.

    Needed for the mirrored arm in a side view: its shoulder angle is ``pi/2 - flexion`` and reaches
    the cut at 90 degrees of forward flexion relative to the trunk (arms hanging in a deep bend)."""
    out = {}
    for j, v in angles.items():
        lo, hi = skeleton.limits[j]
        v = np.asarray(v, float)
        d_lo = np.mod(lo - v, sk.TWO_PI)      # how far below lo (going up)
        d_hi = np.mod(v - hi, sk.TWO_PI)      # how far above hi (going down)
        outside = (v < lo) | (v > hi)
        out[j] = np.where(outside, np.where(d_lo <= d_hi, lo, hi), v)
    return out


def _bump(p, mu, width):
    """A smooth bump of height 1 at phase ``mu`` (cycles), Gaussian in the circular phase distance."""
    d = np.mod(p - mu + 0.5, 1.0) - 0.5
    return np.exp(-0.5 * (d / width) ** 2)


def _flight_windows(p, flight):
    """For phases ``p`` (cycles) and a flight spec ``(period, start, end)`` (cycles; flight while
    ``p mod period`` is in ``[start, end)``): inside (bool), take-off and touch-down phases."""
    period, start, end = flight
    q = np.mod(p, period)
    inside = (q >= start) & (q < end)
    p_off = p - (q - start)
    return inside, p_off, p_off + (end - start)


def _depth(dirs, lengths):
    """Height (px) of the hip over the lowest ankle, from segment directions (rad)."""
    w = sk.forward(joint_angles(dirs), lengths)
    return np.maximum(-w["A"][..., 1], -w["A2"][..., 1])


_R = np.deg2rad


def _swing_window(p, start, peak, end):
    """A smooth one-sided bump (0 outside ``[start, end]``, 1 at ``peak``; cycles, ``start < peak <
    end <= start + 1``): ``sin^2`` of the time-warped window position, zero slope at both ends."""
    u = np.clip(np.mod(p - start, 1.0) / (end - start), 0.0, 1.0)
    a = np.log(0.5) / np.log((peak - start) / (end - start))     # the warp puts the peak at u_peak
    return np.sin(np.pi * u ** a) ** 2


def _gait_legs(p, s):
    """Thigh and shank directions (rad, facing right) of one leg at phases ``p`` (cycles, 0 =
    touch-down): the thigh swings between its most backward position near toe-off and its most
    forward one in terminal swing; the knee flexes a little in stance (loading) and much in swing.

    Swing flexion timing as in gait data (Perry 1992 for walking, Novacheck 1998 for running): the
    knee starts to flex shortly before the other foot's touch-down when walking (pre-swing) and at
    toe-off when running, peaks 30 % (walk) to 45 % (run) into the swing and is extended again at
    touch-down, so that the stance leg carries the hip at toe-off. Runners load the knee from just
    before touch-down to 35 % of stance, which keeps the hip falling after touch-down."""
    duty = s["duty"]
    walking = duty > 0.5                  # double support, no flight
    p_back = 0.75 * duty + 0.05           # phase of the thigh's most backward position
    p_front = 0.92 if walking else 0.85   # ... and most forward, in terminal swing
    # the thigh swings forward in a fraction r of the cycle and back in 1 - r (half-cosines, smooth
    # at the turns), so that it is still well forward when the shank swings through the vertical
    r = p_front - p_back
    x = np.mod(p - p_back, 1.0)
    thigh = _R(s["thigh_mean"]) - _R(s["thigh_amp"]) * np.where(
        x < r, np.cos(np.pi * x / r), np.cos(np.pi * (1.0 - x) / (1.0 - r)))
    start = min(duty, 0.5) - 0.02        # swing flexion starts (walking: before the other's touch-down)
    peak = duty + float(np.clip(0.3 + 0.5 * (0.6 - duty), 0.3, 0.45)) * (1.0 - duty)
    if not walking:     # running: the knee starts flexing just before touch-down, the leg a spring
        loading = _swing_window(p, -0.1, 0.35 * duty, duty)
    else:
        loading = _bump(p, 0.4 * duty, 0.12 * duty + 0.03)
    swing = _swing_window(p, start, peak, 1.0)
    knee = _R(s["knee_base"] + s["knee_stance"] * loading + s["knee_swing"] * swing)
    return thigh, thigh - knee


def _gait(p, s, lengths, height, g_px):
    """Walk, jog, run: segment directions (rad, facing right) and the contact spec: leg 1 in stance
    for phases ``[0, duty)``, leg 2 half a cycle later (double support if duty > 0.5, else flight)."""
    d = {}
    d["thigh"], d["shank"] = _gait_legs(p, s)
    d["thigh2"], d["shank2"] = _gait_legs(p + 0.5, s)
    p_back = 0.75 * s["duty"] + 0.05
    for arm, pp in (("", p + 0.5), ("2", p)):        # each arm swings with the opposite leg
        c = np.cos(2 * np.pi * (pp - p_back - 0.5))
        d["upper_arm" + arm] = _R(s["arm_mean"]) + _R(s["arm_swing"]) * c
        d["forearm" + arm] = d["upper_arm" + arm] + _R(s["elbow"]) + _R(s["elbow_swing"]) * c
    d["trunk"] = np.pi - _R(s["lean"]) - _R(1.0) * np.cos(4 * np.pi * p)
    return d, ("stance", (0.0, 0.5), s["duty"], s["foot_roll"])


def _jump(p, s, lengths, height, g_px):
    """Forward two-footed hops: crouch in stance ``[0, duty)`` while the legs sweep back under the
    body (``hop`` body heights per cycle), tuck and swing forward in flight."""
    duty = s["duty"]
    q = np.mod(p, 1.0)
    crouch = np.where(q < duty, np.sin(np.pi * q / duty), 0.0)
    tuck = np.where(q >= duty, np.sin(np.pi * (q - duty) / (1 - duty)), 0.0)
    # stance sweep (rad) so that the hip advances about hop * duty heights over the planted feet
    sweep = s["hop"] * duty * height / (lengths["thigh"] + lengths["shank"])
    fwd = np.where(q < duty, 0.5 - q / duty, -0.5 + (q - duty) / (1 - duty)) * sweep
    # arms swing back while crouching, forward at take-off and in flight
    swing = np.where(q < duty, -np.sin(np.pi * q / duty) ** 2, np.sin(np.pi * (q - duty) / (1 - duty)))
    d = {}
    for side, off in (("", 1.0), ("2", -1.0)):
        knee = _R(8.0 + s["crouch_knee"] * crouch + s["tuck_knee"] * tuck)
        thigh = _R(4.0 + 2.0 * off + s["crouch_hip"] * crouch + s["tuck_hip"] * tuck) + fwd
        d["thigh" + side], d["shank" + side] = thigh, thigh - knee
        ua = np.where(swing < 0, _R(s["arm_back"]) * swing, _R(s["arm_fwd"]) * swing) + _R(3.0 * off)
        d["upper_arm" + side] = ua
        d["forearm" + side] = ua + _R(s["elbow"])
    d["trunk"] = np.pi - _R(s["lean"] + s["crouch_lean"] * crouch)
    return d, ("stance", (0.0, 0.0), duty, 0.0)


def _leg_depth(d, lengths, side=""):
    """Height (px) of the hip over the ankle of one leg, from segment directions (rad)."""
    return lengths["thigh"] * np.cos(d["thigh" + side]) + lengths["shank"] * np.cos(d["shank" + side])


def _leg_reach(d, lengths, side=""):
    """Horizontal position (px, forward positive) of one ankle relative to the hip."""
    return lengths["thigh"] * np.sin(d["thigh" + side]) + lengths["shank"] * np.sin(d["shank" + side])


def _smoothstep(x):
    """0 below 0, 1 above 1, ``3 x^2 - 2 x^3`` between: a ramp with zero slope at both ends."""
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def _leg_to_depth(thigh, shank, depth, lengths, at_most=False):
    """Thigh and shank directions (rad) of a leg whose ankle is moved along the hip-ankle line to
    ``depth`` px below the hip (two-link inverse kinematics, the knee flexing forward as a human
    knee does, never hyper-extended); with ``at_most`` only legs reaching deeper are pulled in.
    Continuous in its inputs, so a leg corrected this way moves smoothly (a choice between the two
    knee solutions of a fixed thigh would jump when the shank passes the vertical)."""
    lt, ls = lengths["thigh"], lengths["shank"]
    x = lt * np.sin(thigh) + ls * np.sin(shank)
    y = lt * np.cos(thigh) + ls * np.cos(shank)
    reach, psi = np.hypot(x, y), np.arctan2(x, y)
    move = (y > depth) if at_most else np.ones(np.shape(y), bool)
    r_new = np.maximum(depth, 0.0) / np.maximum(np.cos(psi), 1e-6)
    r_new = np.clip(r_new, abs(lt - ls) + 1e-9, lt + ls)
    # knee flexion from the law of cosines, capped at the skeleton's knee limit (2.6 rad)
    cos_k = np.clip((r_new ** 2 - lt ** 2 - ls ** 2) / (2 * lt * ls), np.cos(2.6), 1.0)
    knee = np.arccos(cos_k)
    th = psi + np.arctan2(ls * np.sin(knee), lt + ls * np.cos(knee))
    return np.where(move, th, thigh), np.where(move, th - knee, shank)


def _contact_pose(gen, p, f, offsets, duty, lengths, g_px, clearance):
    """Hip height (px) over the ground and segment directions (rad) with the legs fitted to it, at
    phases ``p`` (cycles): see :func:`_stance_kinematics`. Returns ``(h, dirs, stance)``."""
    sides = ("", "2")
    n = len(sides)

    def depths(pp):
        d = gen(pp)
        qq = np.stack([np.mod(pp + o, 1.0) for o in offsets])
        return d, qq, qq < duty, np.stack([_leg_depth(d, lengths, k) for k in sides])

    dirs, q, stance, dep = depths(p)
    any_st = stance.any(0)
    # the stance leg that touched down last carries the hip; over the double support (if any) the
    # height passes smoothly from the other leg's at touch-down to this leg's own
    q_in = np.where(stance, q, np.inf)
    i_in = q_in.argmin(0)
    q_since = np.where(any_st, q_in.min(0), 0.0)
    p_td = p - q_since
    _, _, st_b, dep_b = depths(p_td - 1e-9)               # just before that touch-down
    dep_td = depths(p_td)[3]
    legs = np.arange(n)[:, None]
    other = st_b & (legs != i_in)
    h_td = np.where(other.any(0), np.where(other, dep_b, -np.inf).max(0), np.choose(i_in, dep_td))
    ramp = _smoothstep(q_since / max(duty - 0.5, 1e-3))
    h = (1.0 - ramp) * h_td + ramp * np.choose(i_in, dep)
    h = np.minimum(h, np.where(stance, dep, -np.inf).max(0))   # a stance foot is on the ground
    # flight: a ballistic arc from the take-off to the touch-down height
    if not any_st.all():
        since = np.where(q >= duty, q - duty, np.inf)                  # cycles since take-off
        until = 1.0 - q                                                # cycles to touch-down
        p_off = p - np.where(any_st, 0.0, since.min(0))
        p_on = p + np.where(any_st, 1.0, until.min(0))
        d_off = np.choose(since.argmin(0), depths(p_off - 1e-9)[3])
        d_on = np.choose(until.argmin(0), depths(p_on)[3])
        t_f, tau = (p_on - p_off) / f, (p - p_off) / f
        arc = d_off + (d_on - d_off) * tau / t_f + 0.5 * g_px * tau * (t_f - tau)
        h = np.where(any_st, h, arc)
    for i, k in enumerate(sides):
        th, sh = dirs["thigh" + k], dirs["shank" + k]
        # the carrying leg is fitted to the hip height (a landing leg that reaches deeper flexes at
        # once; one that is short stretches to the ground as it takes over); other stance legs only
        # flex if they reach deeper (the outgoing foot rolls off its toes)
        carry = stance[i] & (i_in == i)
        target = np.where(carry & (dep[i] < h), dep[i] + ramp * (h - dep[i]), h)
        th_st, sh_st = _leg_to_depth(th, sh, target, lengths, at_most=True)
        th_up, sh_up = _leg_to_depth(th, sh, target, lengths)
        th_st, sh_st = np.where(carry, th_up, th_st), np.where(carry, sh_up, sh_st)
        # swing feet clear the ground by ``clearance``, faded in after toe-off and out before touch-down
        fade = _smoothstep(np.minimum(q[i] - duty, 1.0 - q[i]) / (0.15 * (1.0 - duty)))
        th_sw, sh_sw = _leg_to_depth(th, sh, h - clearance * fade, lengths, at_most=True)
        dirs["thigh" + k] = np.where(stance[i], th_st, th_sw)
        dirs["shank" + k] = np.where(stance[i], sh_st, sh_sw)
    return h, dirs, stance


def _stance_kinematics(gen, p, t, s, spec, lengths, height, g_px, fps, clearance):
    """Hip height (px) and forward travel (px) of a gait with planted feet, and the legs fitted to
    the ground.

    ``spec = ("stance", offsets, duty, roll)``: leg ``i`` is in stance while ``(p + offset_i) mod 1``
    is in ``[0, duty)``. Stance: the hip stands on the leg that touched down last; over a double
    support its height passes smoothly from the other leg's to this leg's, which is fitted to it
    (:func:`_leg_to_depth`); the outgoing foot rolls off its toes (it may leave the ground before
    toe-off but never goes below it). Flight: a ballistic arc from the take-off height to the
    touch-down height. Swing legs whose ankle would go below the ground are drawn in towards the hip
    (knee flexes, thigh lifts) to clear it by ``clearance`` px, faded in after toe-off and out before
    touch-down so that the legs move continuously.
    Travel: the hip moves over the planted ankle (minus the ankle's dip under the hip) plus the roll
    over the foot (``roll`` heights per stance), and in flight at the mean stance speed.
    Returns ``(hip_height (T,), travel (T,), dirs)`` with the legs fitted in ``dirs``.
    """
    _, offsets, duty, roll = spec
    f = s["freq"]
    h, dirs, _ = _contact_pose(gen, p, f, offsets, duty, lengths, g_px, clearance)
    # forward travel on a fine time grid over at least one cycle, from the fitted legs
    K = 8
    n_fine = max(len(t), int(np.ceil(fps / f)) + 2) * K
    tf = np.arange(n_fine) / (fps * K)
    pf = p[0] + f * tf
    _, df, st_f = _contact_pose(gen, pf, f, offsets, duty, lengths, g_px, clearance)
    v_leg = np.stack([-np.gradient(_leg_reach(df, lengths, k), tf) for k in ("", "2")])
    n_st = st_f.sum(0)
    v = np.where(st_f, v_leg, 0.0).sum(0) / np.maximum(n_st, 1) + roll * height * f / duty
    v = np.where(n_st > 0, v, v[n_st > 0].mean())
    travel = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(tf))])
    return h, np.interp(t, tf, travel), dirs


def _bend(p, s, lengths, height, g_px):
    """One bend to the ground and back per cycle; the feet stay put (the hips move back)."""
    b = 0.5 * (1 - np.cos(2 * np.pi * p))
    knee = _R(3.0 + s["knee"] * b)
    d = {}
    for side, off in (("", 1.0), ("2", -1.0)):
        thigh = _R(s["hip_shift"]) * b + 0.7 * knee + _R(1.5 * off)
        d["thigh" + side], d["shank" + side] = thigh, thigh - knee
        d["upper_arm" + side] = _R(s["arm_fwd"]) * b + _R(2.0 * off)
        d["forearm" + side] = d["upper_arm" + side] + _R(s["elbow"])
    d["trunk"] = np.pi - _R(s["lean"]) * b - _R(2.0)
    return d, None


def _frontal_legs(d, spread, knee):
    """Both legs of a frontal view, mirror-symmetric: leg 1 to image right."""
    d["thigh"] = spread
    d["shank"] = spread - 0.3 * knee      # knees bend towards the camera: little sideways motion
    d["thigh2"], d["shank2"] = -d["thigh"], -d["shank"]


def _jack(p, s, lengths, height, g_px):
    """Jumping jack, frontal: arms from the sides to overhead while the legs spread, a hop per half."""
    o = 0.5 * (1 - np.cos(2 * np.pi * p))              # 0 closed, 1 open
    d = {}
    ua = _R(s["arm_low"] + (s["arm_high"] - s["arm_low"]) * o)
    d["upper_arm"], d["forearm"] = ua, ua + _R(s["elbow"]) * (0.3 + 0.7 * o)
    d["upper_arm2"], d["forearm2"] = -d["upper_arm"], -d["forearm"]
    _frontal_legs(d, _R(s["leg_low"] + (s["leg_high"] - s["leg_low"]) * o), _R(s["knee"]) * o)
    d["trunk"] = np.full_like(p, np.pi)
    # a little hop at each half cycle: flight in the last 40 % of every half
    return d, ("flight", (0.5, 0.3, 0.5))


def _wave1(p, s, lengths, height, g_px, side=1):
    """One-hand waving above the head, frontal; the other arm hangs."""
    c = np.sin(2 * np.pi * p)
    wave_u = _R(s["arm_mean"] + s["arm_amp"] * c)
    wave_f = wave_u + _R(s["elbow"] + s["elbow_amp"] * np.sin(2 * np.pi * p + 0.6))
    rest_u = np.full_like(p, _R(s["rest_arm"]))
    rest_f = rest_u - _R(s["rest_elbow"])
    d = {}
    if side > 0:
        d["upper_arm"], d["forearm"] = wave_u, wave_f
        d["upper_arm2"], d["forearm2"] = -rest_u, -rest_f
    else:
        d["upper_arm"], d["forearm"] = rest_u, rest_f
        d["upper_arm2"], d["forearm2"] = -wave_u, -wave_f
    _frontal_legs(d, np.full_like(p, _R(4.0)), np.full_like(p, _R(3.0)))
    d["trunk"] = np.pi + _R(1.5) * np.sin(2 * np.pi * p) * side
    return d, None


def _wave2(p, s, lengths, height, g_px):
    """Two-hands waving in large arcs, frontal, mirror-symmetric up to a small lag."""
    d = {}
    for side, lag in (("", 0.0), ("2", s["lag"])):
        c = np.sin(2 * np.pi * (p - lag))
        ua = _R(s["arm_mean"] + s["arm_amp"] * c)
        fa = ua + _R(s["elbow"] + s["elbow_amp"] * c)
        sign = 1.0 if side == "" else -1.0
        d["upper_arm" + side], d["forearm" + side] = sign * ua, sign * fa
    _frontal_legs(d, np.full_like(p, _R(4.0)), np.full_like(p, _R(3.0)))
    d["trunk"] = np.full_like(p, np.pi)
    return d, None


_GENERATORS = {"walk": _gait, "jog": _gait, "run": _gait, "jump": _jump, "bend": _bend,
               "jack": _jack, "wave1": _wave1, "wave2": _wave2}


def style_parameters(subject: Subject, activity: str, rng) -> dict:
    """The activity's style values for this subject and repetition: ``low + (high - low) u`` with
    ``u = 0.75 u_subject + 0.25 u_repetition`` (units of :data:`STYLE`)."""
    out = {}
    for k, (lo, hi) in STYLE[activity].items():
        u = 0.75 * subject.quantiles[k] + 0.25 * rng.random()
        out[k] = lo + (hi - lo) * u
    return out


def _extent(world: dict, lengths: dict, widths: dict):
    """Horizontal extent (px, relative to the hip) of the drawn body per frame: (lo, hi), each (T,)."""
    pad = max(max(widths.values()) / 2, lengths["head_radius"]) + 1.0
    xs = np.stack([v[..., 0] for v in world.values()])
    return xs.min(0) - pad, xs.max(0) + pad


def simulate(subject: Subject, activity: str, env: Environment, repetition: int, n_frames: int,
             seed: int, margin: float = 2.0) -> Motion:
    """Ground-truth motion of ``subject`` performing ``activity`` in ``env`` (repetition 1, 2, ...).

    ``n_frames`` is the wanted length; a travelling clip is cut to the frames in which the whole body
    is in view (module docstring). Deterministic from ``seed`` and the sequence's keys only.
    """
    if activity not in _GENERATORS:
        raise ValueError(f"unknown activity {activity!r}: allowed {list(ACTIVITIES)}")
    if n_frames < 2:
        raise ValueError(f"n_frames = {n_frames}: need at least 2")
    rng = np.random.default_rng([seed, 23, subject.index, _code(activity), _code(env.name), repetition])
    s = style_parameters(subject, activity, rng)
    height = env.body_height * subject.stature
    lengths = {k: v * height for k, v in subject.lengths.items()}
    widths = {k: v * height for k, v in subject.widths.items()}
    view = VIEW[activity]
    if view == "frontal":
        widths["trunk"] *= 1.45               # shoulders seen from the front are wider than deep
    if activity in TRAVELLING:
        direction = subject.first_direction * (1 if repetition % 2 == 1 else -1)
    elif view == "side":
        direction = subject.first_direction * (1 if (repetition + subject.index) % 2 else -1)
    else:
        direction = 1
    g_px = G * height / BODY_M
    t = np.arange(n_frames) / env.fps
    phase0 = rng.random() if activity != "bend" else rng.uniform(-0.12, 0.05)
    p = phase0 + s["freq"] * t
    kw = {"side": subject.wave_side} if activity == "wave1" else {}

    def gen(pp):
        return _GENERATORS[activity](pp, s, lengths, height, g_px, **kw)[0]

    dirs, spec = _GENERATORS[activity](p, s, lengths, height, g_px, **kw)
    travel = None
    if spec is not None and spec[0] == "stance":
        hip_height, travel, dirs = _stance_kinematics(gen, p, t, s, spec, lengths, height, g_px,
                                                      env.fps, clearance=0.01 * height)
    if view == "side" and direction < 0:
        dirs = {k: -v for k, v in dirs.items()}   # the mirror image walks right-to-left
    angles = clamp_to_limits(joint_angles(dirs))
    world = sk.forward(angles, lengths)
    depth = np.maximum(-world["A"][:, 1], -world["A2"][:, 1])   # the lowest ankle on the ground
    if travel is None:
        hip_height = depth
    if spec is not None and spec[0] == "flight":
        # a hop: the hip leaves the take-off height for the touch-down height on a ballistic arc
        inside, p_off, p_on = _flight_windows(p, spec[1])
        d_off = _depth(gen(p_off), lengths)
        d_on = _depth(gen(p_on), lengths)
        t_f = (p_on - p_off) / s["freq"]
        tau = (p - p_off) / s["freq"]
        arc = d_off + (d_on - d_off) * tau / t_f + 0.5 * g_px * tau * (t_f - tau)
        hip_height = np.where(inside, np.maximum(arc, depth), depth)
    feet_x = 0.5 * (world["A"][:, 0] + world["A2"][:, 0])
    offset = direction * travel if travel is not None else -(feet_x - feet_x[0])
    lo, hi = _extent(world, lengths, widths)
    lo, hi = lo + offset, hi + offset
    # longest prefix of the clip in which the body fits between the margins
    left_need = np.maximum.accumulate(margin - lo)           # x0 >= this
    right_allow = np.minimum.accumulate(env.width - margin - hi)   # x0 <= this
    fits = np.nonzero(left_need <= right_allow)[0]
    if len(fits) == 0:
        raise ValueError(f"{subject.name} {activity} in {env.name}: the body does not fit the frame")
    T = int(fits[-1]) + 1
    x0 = left_need[T - 1] + rng.random() * (right_allow[T - 1] - left_need[T - 1])
    tx = x0 + offset[:T]
    ty = env.ground_y - hip_height[:T]
    angles = {k: v[:T] for k, v in angles.items()}
    sid = sequence_id(subject.name, activity, env.name, repetition)
    speed = float(travel[T - 1] / max(t[T - 1], 1e-9)) if travel is not None else 0.0
    style = dict(s, speed_px_s=speed, height_px=float(height))
    return Motion(sid, subject.name, activity, env.name, repetition, env.fps, angles, lengths, widths,
                  tx, ty, direction, view, style)


# ----------------------------------------------------------------------------------------------
# Tables (docs/architecture.md: "Sequence index" and "Ground truth")

LANDMARKS = FULL.landmarks + ("H", "Hd")
LENGTH_KEYS = ("trunk", "upper_arm", "forearm", "thigh", "shank", "head_radius", "neck")
#: Per-frame camera truth in ``truth.parquet`` (units in its schema's metadata).
CAMERA_COLUMNS = ("scale", "zoom", "shift_x", "shift_y", "visible")


def truth_schema():
    """Explicit pyarrow schema of ``truth.parquet`` with units and conventions in its metadata."""
    import json

    import pyarrow as pa

    cols = [pa.field(c, pa.string()) for c in ("sequence_id", "subject", "activity", "environment")]
    cols.append(pa.field("frame", pa.int32()))
    cols += [pa.field("tx", pa.float64()), pa.field("ty", pa.float64())]
    cols += [pa.field(c, pa.float64()) for c in CAMERA_COLUMNS]
    cols += [pa.field(j, pa.float64()) for j in FULL.joints]
    cols += [pa.field(f"len_{k}", pa.float64()) for k in LENGTH_KEYS]
    for lm in LANDMARKS:
        cols += [pa.field(f"{lm}_x", pa.float64()), pa.field(f"{lm}_y", pa.float64())]
    units = {"frame": "0-based frame index", "tx,ty": "hip position in the image, px, y down",
             "joints": "rad in [0, 2 pi), conventions of fqhma/skeleton.py",
             "len_*": "segment length in this frame, px",
             "<L>_x,<L>_y": "landmark position in the image, px, y down",
             "scale": "image scale of the body in this frame relative to the environment's body_height "
                      "x stature (depth and zoom; 1 for a static scene)",
             "zoom": "camera zoom in this frame (1: the environment's base view)",
             "shift_x,shift_y": "camera shake in this frame, px",
             "visible": "fraction of the true silhouette inside the frame (1: wholly in view)"}
    meta = {"units": json.dumps(units), "skeleton": json.dumps("full"),
            "angle_convention": json.dumps("fqhma.skeleton: phi from the downward direction, "
                                           "counter-clockwise in the world frame (y up)"),
            "landmarks": json.dumps(list(LANDMARKS))}
    return pa.schema(cols, metadata=meta)


def truth_table(motions) -> "pa.Table":
    """One row per (sequence, frame) of the motions, in the schema :func:`truth_schema`."""
    import pyarrow as pa

    schema = truth_schema()
    data = {f.name: [] for f in schema}
    for m in motions:
        T = m.n_frames
        for c, v in (("sequence_id", m.sequence_id), ("subject", m.subject),
                     ("activity", m.activity), ("environment", m.environment)):
            data[c].append(np.full(T, v, dtype=object))
        data["frame"].append(np.arange(T, dtype=np.int32))
        data["tx"].append(m.tx)
        data["ty"].append(m.ty)
        scale = np.ones(T) if m.scale is None else np.asarray(m.scale, float)
        cam = m.camera or {}
        data["scale"].append(scale)
        data["zoom"].append(np.asarray(cam.get("zoom", np.ones(T)), float))
        data["shift_x"].append(np.asarray(cam.get("shift_x", np.zeros(T)), float))
        data["shift_y"].append(np.asarray(cam.get("shift_y", np.zeros(T)), float))
        data["visible"].append(np.asarray(cam.get("visible", np.ones(T)), float))
        for j in FULL.joints:
            data[j].append(m.angles[j])
        for k in LENGTH_KEYS:
            data[f"len_{k}"].append(m.lengths[k] * scale)
        for lm, xy in m.landmarks().items():
            data[f"{lm}_x"].append(xy[:, 0])
            data[f"{lm}_y"].append(xy[:, 1])
    arrays = [pa.array(np.concatenate(data[f.name]) if data[f.name] else [], type=f.type)
              for f in schema]
    return pa.Table.from_arrays(arrays, schema=schema)


def index_schema():
    """Explicit pyarrow schema of the synthetic ``index.parquet`` (docs/architecture.md) plus
    ``background``, ``masks`` (paths relative to the dataset root), ``view`` and ``direction``."""
    import json

    import pyarrow as pa

    fields = [("sequence_id", pa.string()), ("subject", pa.string()), ("activity", pa.string()),
              ("environment", pa.string()), ("repetition", pa.int32()), ("n_frames", pa.int32()),
              ("height", pa.int32()), ("width", pa.int32()), ("fps", pa.float64()),
              ("video", pa.string()), ("background", pa.string()), ("masks", pa.string()),
              ("view", pa.string()), ("direction", pa.int8())]
    units = {"height,width": "px", "fps": "frames per second",
             "video": "AVI path relative to the dataset root",
             "background": "PNG of the empty static background, relative to the root",
             "masks": "true silhouettes (npz: packbits masks + shape), relative to the root",
             "direction": "+1 facing/moving image-right, -1 left (frontal views: +1)"}
    return pa.schema([pa.field(n, t) for n, t in fields], metadata={"units": json.dumps(units)})


def index_table(rows) -> "pa.Table":
    """The index table from dict rows with the keys of :func:`index_schema`."""
    import pyarrow as pa

    schema = index_schema()
    return pa.Table.from_pylist(list(rows), schema=schema)


#: Where the ground starts behind the body, as a fraction of the frame height, per background style.
HORIZON = {"wall": 0.70, "field": 0.55, "ground": 0.12, "room": 0.62}


def background(env: Environment, seed: int) -> np.ndarray:
    """The static background of ``env`` (H, W, 3) float32 RGB 0-255, deterministic from ``seed``: one
    scene per environment, as in Weizmann (one scene) and KTH (one per scenario)."""
    from fqhma.data.render import make_background

    rng = np.random.default_rng([seed, 31, _code(env.name)])
    return make_background(env.style, env.width, env.height, HORIZON[env.style], rng)


def render(motion: Motion, subject: Subject, env: Environment, bg: np.ndarray, seed: int):
    """Frames (T, H, W, 3) uint8 RGB and true silhouettes (T, H, W) bool of ``motion`` in ``env`` over
    its background ``bg``; the sensor noise is deterministic from ``seed`` and the sequence."""
    from fqhma.data.render import render_motion

    rng = np.random.default_rng([seed, 37, _code(motion.sequence_id)])
    return render_motion(motion, subject, bg, env.noise, env.blur, rng)


# ---------------------------------------------------------------------------------------------------
# Configuration (the ``synthetic`` group)


@dataclass(frozen=True)
class EnvironmentParams(Scene):
    """One rendering environment of ``synthetic.environments.<name>``: its :class:`Scene` and what is rendered
    in it (meanings: conf/synthetic/default.yaml)."""

    activities: tuple = param(("walk",), names(ACTIVITIES, what="activities"))
    repetitions: int = param(1, integer(1))
    # optional (left out: all of synthetic's subjects, its codec)
    subjects: int | None = param(None, integer(1, unit="at most synthetic.subjects").or_null(" (all)"), optional=True)
    codec: str | None = param(None, one_of(FOURCCS).or_null(" (synthetic.codec)"), optional=True)


def _default_environments() -> dict:
    return {"A": EnvironmentParams(activities=ACTIVITIES, repetitions=2, **ENVIRONMENTS["A"]),
            "B": EnvironmentParams(activities=("walk", "jog", "run", "wave1", "wave2"), repetitions=1,
                                   **ENVIRONMENTS["B"])}


def _environment_names(v) -> bool:
    return isinstance(v, dict) and len(v) >= 1 and all(isinstance(k, str) and k.isalnum() for k in v)


@dataclass(frozen=True)
class SyntheticParams:
    """The ``synthetic`` group: what the synthesize stage renders (meanings: conf/synthetic/default.yaml)."""

    GROUP: ClassVar[str] = "synthetic"

    seed: int = param(2009, integer())
    subjects: int = param(9, integer(1, 99))
    frames: int = param(50, integer(4, unit="frames"))
    frames_jitter: int = param(8, integer(0, unit="frames, at most frames - 4"))
    width: int = param(180, integer(32, unit="px"))
    height: int = param(144, integer(32, unit="px"))
    fps: float = param(25.0, number(0, lo_open=True, unit="frames/s"))
    codec: str = param("FFV1", one_of(FOURCCS))
    masks: bool = param(True, BOOLEAN)
    n_jobs: int = param(2, integer(1))
    environments: dict = param(spec=Spec(_environment_names, "a non-empty mapping of alphanumeric (file-name safe) "
                                         "environment names to their settings"),
                               factory=_default_environments, each=EnvironmentParams)

    def __post_init__(self):
        check_fields(self)
        if self.frames_jitter > self.frames - 4:
            raise invalid("synthetic.frames_jitter", self.frames_jitter,
                          f"an integer in [0, frames - 4 = {self.frames - 4}]")
        for name, e in self.environments.items():
            if e.body_height > 0.6 * self.height:
                raise invalid(f"synthetic.environments.{name}.body_height", e.body_height,
                              f"a number of pixels in [16, 0.6 * height = {0.6 * self.height:g}]")
            if e.subjects is not None and e.subjects > self.subjects:
                raise invalid(f"synthetic.environments.{name}.subjects", e.subjects,
                              f"null or an integer in [1, synthetic.subjects = {self.subjects}]")
