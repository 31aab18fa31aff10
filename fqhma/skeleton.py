"""Articulated 2-D body model (Sec. II-A) and its crisp forward kinematics (closed form of eqs. 13-14).

This module is the project's single source of truth for joint names, angle conventions, segment
proportions and landmark positions. Every other module (synthesis, tracking, quantisation,
kinematics) uses it, so that an angle means the same thing everywhere.

Coordinates
-----------
*World* coordinates are in pixels with the origin at the hip, x to the image's right and y **up**.
*Image* coordinates are pixels with y down: ``x_img = tx + X``, ``y_img = ty - Y`` where ``(tx, ty)``
is the hip (root) position in the image.

Directions are measured by ``phi`` from the downward direction, counter-clockwise in the world frame:
``u(phi) = (sin phi, -cos phi)``: ``phi = 0`` down, ``pi/2`` image right, ``pi`` up, ``3 pi/2`` left.

Joint angles (radians, in ``[0, 2 pi)``), chosen so that no joint's normal range straddles the cut of
the fuzzy qualitative unit circle at ``0 = 2 pi`` (docs/paper-reading.md §3):

========== ======================================= ===================================
joint      segment direction                       reference values
========== ======================================= ===================================
trunk      phi_T = trunk                           upright = pi
shoulder   phi_U = phi_T + shoulder + pi/2         arm down = pi/2, lateral = pi, up = 3 pi/2
elbow      phi_L = phi_U + elbow - pi              straight = pi
hip        phi_S = hip - pi          (absolute)    thigh down = pi, forward(right) = 3 pi/2
knee       phi_V = phi_S + knee - pi               straight = pi
========== ======================================= ===================================

The second side of the ``full`` skeleton (``shoulder2, elbow2, hip2, knee2``) is the mirror image: every
``+`` in front of its own angle term above becomes ``-`` (so ``phi_U2 = phi_T - shoulder2 - pi/2``,
``phi_S2 = pi - hip2`` etc.), which gives a symmetric pose (jumping jack) equal angles on both sides.

Landmarks (paper's letters): ``S`` shoulder (top of the trunk), ``E`` elbow, ``W`` wrist, ``K`` knee,
``A`` ankle; ``E2, W2, K2, A2`` for the second side; ``Hd`` the head's centre (rendering only).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fqhma.config import one_of

TWO_PI = 2.0 * np.pi

#: Segment lengths as fractions of body height (Drillis & Contini anthropometry, as tabulated by
#: Winter, "Biomechanics and Motor Control of Human Movement"): hip->shoulder, upper arm,
#: forearm+half hand, thigh, shank+foot height; head radius and the head centre's offset above S.
PROPORTIONS = {
    "trunk": 0.288,
    "upper_arm": 0.186,
    "forearm": 0.200,
    "thigh": 0.245,
    "shank": 0.285,
    "head_radius": 0.065,
    "neck": 0.117,
}

#: Drawn widths of the segments as fractions of body height (side view; the tracker and the
#: synthesiser draw limbs as capsules of these widths and the head as a disc).
WIDTHS = {
    "trunk": 0.150,
    "upper_arm": 0.055,
    "forearm": 0.045,
    "thigh": 0.085,
    "shank": 0.060,
}

SEGMENTS = ("trunk", "upper_arm", "forearm", "thigh", "shank")


@dataclass(frozen=True)
class Chain:
    """A kinematic chain from the hip: its joints, landmarks and segments, in order (eqs. 9-11)."""

    name: str
    joints: tuple[str, ...]
    landmarks: tuple[str, ...]
    segments: tuple[str, ...]


@dataclass(frozen=True)
class Skeleton:
    """A skeleton variant: ``half`` (the paper's 5 DOF) or ``full`` (both arms and both legs)."""

    name: str
    joints: tuple[str, ...]
    landmarks: tuple[str, ...]
    chains: tuple[Chain, ...]
    #: Default joint limits (radians, inclusive), inside (0, 2 pi) so that no range crosses the cut.
    limits: dict = field(default_factory=dict)

    @property
    def n_joints(self) -> int:
        return len(self.joints)

    def joint_index(self, name: str) -> int:
        return self.joints.index(name)


_LIMITS = {
    "trunk": (0.35, TWO_PI - 0.35),
    "shoulder": (0.10, TWO_PI - 0.10),
    "elbow": (0.45, TWO_PI - 0.45),
    "hip": (np.pi - 2.3, np.pi + 2.3),
    "knee": (np.pi - 2.6, np.pi + 2.6),
}


def _limits(joints):
    return {j: _LIMITS[j.rstrip("2")] for j in joints}


_ARM = Chain("arm", ("trunk", "shoulder", "elbow"), ("S", "E", "W"), ("trunk", "upper_arm", "forearm"))
_LEG = Chain("leg", ("hip", "knee"), ("K", "A"), ("thigh", "shank"))
_ARM2 = Chain("arm2", ("trunk", "shoulder2", "elbow2"), ("S", "E2", "W2"), ("trunk", "upper_arm", "forearm"))
_LEG2 = Chain("leg2", ("hip2", "knee2"), ("K2", "A2"), ("thigh", "shank"))

_HALF_J = ("trunk", "shoulder", "elbow", "hip", "knee")
_FULL_J = _HALF_J + ("shoulder2", "elbow2", "hip2", "knee2")

SKELETONS = {
    "half": Skeleton("half", _HALF_J, ("S", "E", "W", "K", "A"), (_ARM, _LEG), _limits(_HALF_J)),
    "full": Skeleton(
        "full", _FULL_J, ("S", "E", "W", "K", "A", "E2", "W2", "K2", "A2"),
        (_ARM, _LEG, _ARM2, _LEG2), _limits(_FULL_J),
    ),
}


#: The allowed values of ``tracking.skeleton``.
SKELETON = one_of(SKELETONS)


def get_skeleton(name: str) -> Skeleton:
    """The skeleton called ``name`` (``half`` or ``full``); ValueError naming the allowed values."""
    try:
        return SKELETONS[name]
    except KeyError:
        raise ValueError(f"unknown skeleton {name!r}: allowed are {sorted(SKELETONS)}") from None


def segment_lengths(height) -> dict:
    """Segment lengths (pixels) of a body ``height`` pixels tall, from :data:`PROPORTIONS`."""
    h = np.asarray(height, dtype=float)
    return {k: v * h for k, v in PROPORTIONS.items()}


def segment_widths(height, scale: float = 1.0) -> dict:
    """Drawn segment widths (pixels) for a body ``height`` pixels tall, times ``scale``."""
    h = np.asarray(height, dtype=float)
    return {k: v * h * scale for k, v in WIDTHS.items()}


def direction(phi):
    """Unit vector(s) ``u(phi) = (sin phi, -cos phi)`` in world coordinates; shape ``phi.shape + (2,)``."""
    phi = np.asarray(phi, dtype=float)
    return np.stack([np.sin(phi), -np.cos(phi)], axis=-1)


def segment_directions(angles: dict) -> dict:
    """Absolute direction ``phi`` (radians) of each segment present, from the joint angles.

    ``angles`` maps joint names to arrays of any common shape. Keys of the result: ``trunk,
    upper_arm, forearm, thigh, shank`` and, for the full skeleton, ``upper_arm2, forearm2, thigh2,
    shank2``.
    """
    half_pi = 0.5 * np.pi
    pt = np.asarray(angles["trunk"], dtype=float)
    out = {"trunk": pt}
    if "shoulder" in angles:
        out["upper_arm"] = pt + angles["shoulder"] + half_pi
        out["forearm"] = out["upper_arm"] + angles["elbow"] - np.pi
    if "hip" in angles:
        out["thigh"] = np.asarray(angles["hip"], dtype=float) - np.pi
        out["shank"] = out["thigh"] + angles["knee"] - np.pi
    if "shoulder2" in angles:
        out["upper_arm2"] = pt - angles["shoulder2"] - half_pi
        out["forearm2"] = out["upper_arm2"] - angles["elbow2"] + np.pi
    if "hip2" in angles:
        out["thigh2"] = np.pi - np.asarray(angles["hip2"], dtype=float)
        out["shank2"] = out["thigh2"] - angles["knee2"] + np.pi
    return out


def forward(angles: dict, lengths: dict) -> dict:
    """Crisp forward kinematics (closed form of the product of exponentials, eqs. 13-14).

    ``angles``: joint name -> radians, arrays broadcastable to a common shape ``B``;
    ``lengths``: segment name -> pixels (``trunk, upper_arm, forearm, thigh, shank``, optionally
    ``head_radius, neck``), broadcastable to ``B``.
    Returns landmark name -> world position relative to the hip, shape ``B + (2,)``, pixels, y up;
    includes ``H`` (the hip, zeros) and ``Hd`` (head centre) when ``neck`` is given.
    """
    d = segment_directions(angles)
    L = {k: np.asarray(v, dtype=float)[..., None] for k, v in lengths.items()}
    S = L["trunk"] * direction(d["trunk"])
    out = {"H": np.zeros_like(S), "S": S}
    if "neck" in L:
        out["Hd"] = S + L["neck"] * direction(d["trunk"])
    if "upper_arm" in d:
        out["E"] = S + L["upper_arm"] * direction(d["upper_arm"])
        out["W"] = out["E"] + L["forearm"] * direction(d["forearm"])
    if "thigh" in d:
        out["K"] = L["thigh"] * direction(d["thigh"])
        out["A"] = out["K"] + L["shank"] * direction(d["shank"])
    if "upper_arm2" in d:
        out["E2"] = S + L["upper_arm"] * direction(d["upper_arm2"])
        out["W2"] = out["E2"] + L["forearm"] * direction(d["forearm2"])
    if "thigh2" in d:
        out["K2"] = L["thigh"] * direction(d["thigh2"])
        out["A2"] = out["K2"] + L["shank"] * direction(d["shank2"])
    return out


def to_image(points, tx, ty):
    """World positions (``... x 2``, y up, relative to the hip) to image pixels (y down)."""
    p = np.asarray(points, dtype=float)
    tx = np.asarray(tx, dtype=float)[..., None]
    ty = np.asarray(ty, dtype=float)[..., None]
    return np.concatenate([tx + p[..., :1], ty - p[..., 1:2]], axis=-1)


#: Capsules drawn for each skeleton: (segment-width key, start landmark, end landmark).
def capsules(skeleton: Skeleton) -> tuple[tuple[str, str, str], ...]:
    """The limb capsules to draw for ``skeleton``: ``(width key, start landmark, end landmark)``."""
    caps = [("trunk", "H", "S"), ("upper_arm", "S", "E"), ("forearm", "E", "W"),
            ("thigh", "H", "K"), ("shank", "K", "A")]
    if skeleton.name == "full":
        caps += [("upper_arm", "S", "E2"), ("forearm", "E2", "W2"),
                 ("thigh", "H", "K2"), ("shank", "K2", "A2")]
    return tuple(caps)


def wrap(angle):
    """Angles (radians) wrapped into ``[0, 2 pi)``."""
    return np.mod(angle, TWO_PI)


def angle_difference(a, b):
    """Signed smallest difference ``a - b`` of angles (radians), in ``[-pi, pi)``."""
    return np.mod(np.asarray(a) - np.asarray(b) + np.pi, TWO_PI) - np.pi


def mirror_angle(joint: str, angle):
    """The angle of the other side's joint that gives the same segment directions (fqhma.skeleton's
    mirrored second side): ``pi - a`` for a shoulder, ``2 pi - a`` for an elbow, hip or knee."""
    base = joint.rstrip("2")
    if base == "shoulder":
        return wrap(np.pi - np.asarray(angle))
    if base in ("elbow", "hip", "knee"):
        return wrap(-np.asarray(angle))
    raise ValueError(f"joint {joint!r} has no mirror")
