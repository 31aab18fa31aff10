"""The qualitative normalised template (QNT, eq. 15) and nearest-template recognition (Sec. III-B).

Reading (docs/paper-reading.md §5): the QNT of a sequence is an ``(m, F)`` array, ``m`` time-normalised
frames (default 24); each frame concatenates (the ``+`` of eq. 15) the arm block and the leg block:
the normalised orientation state ``state / r`` of every joint angle and the normalised translation
state ``state / s`` of every landmark (eq. 7); the landmarks' states are those of the tracked
landmarks or (``translation = kinematics``) those the fuzzy qualitative kinematics of the orientation
states gives. Time normalisation (``qnt.normalization``):

* ``resample`` (the default): the crisp normalised track is linearly resampled to ``m`` frames
  (angles unwrapped, so the interpolation never crosses the cut the long way), then quantised;
* ``shift`` (the project's default): as ``resample``; the classifier takes the minimum distance over
  the ``m`` circular time shifts of each template (periodic actions start at any phase);
* ``cycle``: one cycle, its period estimated by autocorrelation and its start at the maximum of the
  most varying signal, is cut out and resampled to ``m`` frames (the whole sequence when no period).

Velocity features (``qnt.velocity``), because time normalisation throws speed away: every joint's
angular velocity (rad/frame), per frame mapped to ``0.5 + 0.5 clip(omega / angular_velocity_scale,
-1, 1)`` (``qnt.angular_velocity_mode = frame``) or as the sequence's mean absolute value ``clip(mean
|omega| / angular_velocity_scale, 0, 1)`` repeated on every frame (``mean``), and the sequence's mean
hip speed (leg lengths per frame) as ``clip(v / hip_speed_scale, 0, 1)`` repeated on every frame,
and (``qnt.hip_vertical_weight`` > 0; ours) its mean absolute vertical speed likewise; each block
multiplied by its weight (the angular velocities' may be one per joint).

Choices of ours on top: which limb of each pair comes first (``qnt.sides``: :func:`canonical_sides`
per sequence, :func:`sorted_sides` per frame), the legs' symmetry features (:func:`symmetry_features`),
and the weights of the trunk's and the arms' orientation states in the metric (``qnt.trunk_weight``,
``qnt.arm_weight``). Recognition: nearest template with the Euclidean metric on these arrays; score of
a class = minus the distance to its nearest template.
"""
from __future__ import annotations

import json
import logging
from dataclasses import asdict, dataclass
from typing import ClassVar

import numpy as np

from fqhma.config import BOOLEAN, check_fields, from_config, integer, names, number, one_of, param
from fqhma.fuzzy.circle import UnitCircle, sequence_run_codes, tracker_runs
from fqhma.fuzzy.numbers import quantity_space
from fqhma.skeleton import TWO_PI

NORMALIZATIONS = ("resample", "shift", "cycle")
ANGULAR_VELOCITY_MODES = ("frame", "mean")
TRANSLATIONS = ("tracked", "kinematics")
LOST_FRAMES = ("drop", "keep")
#: ``qnt.orientation_distance``: orientation states compared on the circle (:func:`circular_orientations`)
#: or as their positions ``state / r`` on ``[0, 1]``.
ORIENTATION_DISTANCES = ("circular", "linear")

#: Defaults of the velocity features (the stage passes the config's values).
DEFAULT_ANGULAR_VELOCITY_SCALE = 0.3  # rad/frame: a running hip at 25 fps peaks near this
DEFAULT_HIP_SPEED_SCALE = 0.25  # leg lengths/frame: faster than a sprint at 25 fps
DEFAULT_HIP_VERTICAL_SCALE = 0.05  # leg lengths/frame: above the real Weizmann jumps' mean bounce (0.03)
#: Joints whose two sides' difference in the image the asymmetry features summarise (``qnt.asymmetry_joints``).
ASYMMETRY_JOINTS = ("shoulder", "elbow", "hip", "knee")
DEFAULT_ASYMMETRY_SCALE = 1.0  # rad: above the real Weizmann skips' median knee asymmetry (0.9)


# ------------------------------------------------------------------------------- time normalisation
def _unwrap_unit(x, periodic):
    """Unwrap columns of normalised angles (period 1) along time; other columns unchanged."""
    x = np.array(x, dtype=float, copy=True)
    if np.any(periodic):
        x[:, periodic] = np.unwrap(x[:, periodic] * 2 * np.pi, axis=0) / (2 * np.pi)
    return x


def resample(x, m: int, periodic=None) -> np.ndarray:
    """Linear resampling of ``x`` ``(T, K)`` to ``(m, K)`` at ``m`` evenly spaced times over ``[0, T-1]``.

    ``periodic``: bool ``(K,)``, columns with period 1 (normalised angles), unwrapped before and
    wrapped back into ``[0, 1)`` after. A one-frame sequence is repeated.
    """
    x = np.asarray(x, dtype=float)
    if x.ndim != 2 or x.shape[0] < 1:
        raise ValueError(f"resample: expected a (T >= 1, K) array, got shape {x.shape}")
    per = np.zeros(x.shape[1], bool) if periodic is None else np.asarray(periodic, bool)
    T = x.shape[0]
    if T == 1:
        out = np.repeat(x, m, axis=0)
    else:
        u = _unwrap_unit(x, per)
        pos = np.linspace(0.0, T - 1.0, m)
        i0 = np.minimum(np.floor(pos).astype(int), T - 2)
        w = (pos - i0)[:, None]
        out = (1.0 - w) * u[i0] + w * u[i0 + 1]
    if np.any(per):
        out[:, per] = np.mod(out[:, per], 1.0)
    return out


def estimate_period(x, periodic=None, min_period: int = 4, min_correlation: float = 0.3):
    """Period (frames) of a multivariate signal ``(T, K)`` by autocorrelation, or None when aperiodic.

    Periodic columns (normalised angles) enter as ``(cos, sin)`` of ``2 pi x``. The period is the
    first local maximum of the normalised autocorrelation at lags in ``[min_period, T // 2 ... T - 2]``
    whose value reaches ``min_correlation``.
    """
    x = np.asarray(x, dtype=float)
    T = x.shape[0]
    per = np.zeros(x.shape[1], bool) if periodic is None else np.asarray(periodic, bool)
    sig = np.concatenate([np.cos(2 * np.pi * x[:, per]), np.sin(2 * np.pi * x[:, per]), x[:, ~per]], axis=1)
    sig = sig - sig.mean(axis=0)
    if T < 2 * min_period or np.sum(sig ** 2) <= 1e-12 * T:  # too short, or constant
        return None
    # autocorrelation per lag, all columns at once (FFT, zero padded)
    f = np.fft.rfft(sig, n=2 * T, axis=0)
    ac = np.fft.irfft(f * np.conj(f), axis=0)[:T].sum(axis=1)
    ac = ac / np.arange(T, 0, -1)  # unbiased
    if ac[0] <= 0:
        return None
    ac = ac / ac[0]
    for lag in range(min_period, T - 1):
        if ac[lag] >= min_correlation and ac[lag] >= ac[lag - 1] and ac[lag] >= ac[lag + 1]:
            return lag
    return None


def cut_cycle(x, periodic=None, min_period: int = 4) -> slice:
    """The frames of one cycle of ``x`` ``(T, K)``: ``[t0, t0 + period]``, starting at the maximum of
    the most varying column within the first period; the whole sequence when it is aperiodic."""
    x = np.asarray(x, dtype=float)
    T = x.shape[0]
    per = np.zeros(x.shape[1], bool) if periodic is None else np.asarray(periodic, bool)
    p = estimate_period(x, per, min_period)
    if p is None or p >= T:
        return slice(0, T)
    u = _unwrap_unit(x, per)
    k = int(np.argmax(u.var(axis=0)))
    last = min(p, T - 1 - p)  # the cut [t0, t0 + p] must fit
    t0 = int(np.argmax(u[: last + 1, k]))
    return slice(t0, t0 + p + 1)


# ------------------------------------------------------------------------------------- the QNT
def feature_names(parts, joints, velocity: bool, vertical: bool = False) -> list[str]:
    """Names of the ``F`` features of a QNT frame: ``<part>.<component>`` then velocity features
    (``vertical``: with the hip's vertical speed last)."""
    names = [f"{p}.{c}" for p, c in parts]
    if velocity:
        names += [f"{j}.velocity" for j in joints] + ["hip.speed"] + (["hip.vertical_speed"] if vertical else [])
    return names


def build_qnt(normalized, periodic, n_states, *, kappa0: float = 5.0, m: int = 24,
              normalization: str = "resample", angular_velocity=None, hip_speed=None,
              angular_velocity_scale: float = DEFAULT_ANGULAR_VELOCITY_SCALE,
              hip_speed_scale: float = DEFAULT_HIP_SPEED_SCALE, velocity_weight: float = 1.0,
              hip_speed_weight: float = 1.0, angular_velocity_mode: str = "frame", hip_vertical_speed=None,
              hip_vertical_scale: float = DEFAULT_HIP_VERTICAL_SCALE, hip_vertical_weight: float = 1.0) -> np.ndarray:
    """The QNT ``(m, F)`` (float32) of one sequence (eq. 15 as read in docs/paper-reading.md §5).

    ``normalized``: ``(T, P)`` crisp positions on the circle in ``[0, 1]`` (angle / 2 pi, distance /
    chain length); ``periodic``: bool ``(P,)`` (True for orientation columns); ``n_states``: ``(P,)``
    number of states of each column's quantity space (``r`` or ``s``). With ``angular_velocity``
    ``(T, J)`` rad/frame and ``hip_speed`` ``(T,)`` leg lengths/frame the velocity features are appended:
    ``angular_velocity_mode = frame`` the signed per-frame velocities (time-normalised with the states),
    ``mean`` each joint's mean absolute velocity over the sequence, ``clip(mean / scale, 0, 1)``,
    repeated on every frame (a phase-free cadence). ``hip_vertical_speed`` ``(T,)`` (leg lengths/frame,
    with the velocity features) appends ``hip_vertical_weight * clip(mean / hip_vertical_scale, 0, 1)`` on
    every frame: how much the body bounces (a choice of ours, not the paper's).
    """
    if angular_velocity_mode not in ANGULAR_VELOCITY_MODES:
        raise ValueError(f"angular_velocity_mode {angular_velocity_mode!r} unknown: "
                         f"allowed {ANGULAR_VELOCITY_MODES}")
    if normalization not in NORMALIZATIONS:
        raise ValueError(f"normalization {normalization!r} unknown: allowed {NORMALIZATIONS}")
    if m < 2:
        raise ValueError(f"m must be >= 2, got {m}")
    x = np.asarray(normalized, dtype=float)
    per = np.asarray(periodic, bool)
    ns = np.asarray(n_states, dtype=int)
    if x.ndim != 2 or x.shape[1] != per.size or per.size != ns.size:
        raise ValueError(f"build_qnt: normalized {x.shape}, periodic {per.shape}, n_states {ns.shape} disagree")
    vel = angular_velocity is not None
    if vel:
        w = np.asarray(angular_velocity, dtype=float)
        if w.shape[0] != x.shape[0] or hip_speed is None or np.shape(hip_speed) != (x.shape[0],):
            raise ValueError("build_qnt: angular_velocity (T, J) and hip_speed (T,) must match normalized's T")
        x_all = np.concatenate([x, w], axis=1)
        per_all = np.concatenate([per, np.zeros(w.shape[1], bool)])
    else:
        x_all, per_all = x, per
    if normalization == "cycle":
        x_all = x_all[cut_cycle(x, per)]
    xr = resample(x_all, m, per_all)
    P = x.shape[1]
    # quantise each column with its own space; spaces are few (r and s), so loop over distinct n
    st = np.empty((m, P))
    for n in np.unique(ns):
        cols = ns == n
        qs = quantity_space(int(n), kappa0)
        st[:, cols] = qs.position(qs.state(np.clip(xr[:, :P][:, cols], 0.0, 1.0)))
    feats = [st]
    if vel:
        if angular_velocity_mode == "frame":
            wv = 0.5 + 0.5 * np.clip(xr[:, P:] / angular_velocity_scale, -1.0, 1.0)
        else:
            cadence = np.clip(np.abs(w).mean(axis=0) / angular_velocity_scale, 0.0, 1.0)
            wv = np.broadcast_to(cadence, (m, w.shape[1]))
        feats.append(velocity_weight * wv)
        hs = float(np.clip(np.mean(hip_speed) / hip_speed_scale, 0.0, 1.0))
        feats.append(np.full((m, 1), hip_speed_weight * hs))
        if hip_vertical_speed is not None:
            if np.shape(hip_vertical_speed) != (x.shape[0],):
                raise ValueError("build_qnt: hip_vertical_speed (T,) must match normalized's T")
            hv = float(np.clip(np.mean(hip_vertical_speed) / hip_vertical_scale, 0.0, 1.0))
            feats.append(np.full((m, 1), hip_vertical_weight * hv))
    return np.concatenate(feats, axis=1).astype(np.float32)


def sequences_from_states(states, parts=None):
    """Wide per-sequence arrays from a states table (pandas DataFrame of data/states.parquet).

    Returns ``(ids, seqs, parts)``: ``ids`` a DataFrame (sequence_id, subject, activity, environment,
    run, n_frames) in (sequence_id, run) order, one row per tracker run of a sequence (``run`` 0 when
    the table has no such column); ``seqs`` a list of dicts with ``normalized`` ``(T, P)``,
    ``velocity`` ``(T, P)``, ``hip_speed`` and ``hip_vertical_speed`` ``(T,)`` (the latter None when the
    table has no such column: one written before it existed), ``frames`` and ``lost`` ``(T,)`` (the
    tracker's flag; all False when the table has no ``lost`` column); ``parts`` the P (part, component) pairs.
    """
    import pandas as pd

    need = ["sequence_id", "subject", "activity", "environment", "frame", "part", "component",
            "normalized", "velocity", "hip_speed"]
    miss = [c for c in need if c not in states.columns]
    if miss:
        raise ValueError(f"states table lacks columns {miss}")
    if parts is None:
        first = states.drop_duplicates(["part", "component"])
        parts = list(zip(first["part"], first["component"]))
    parts = [tuple(p) for p in parts]
    key = {p: i for i, p in enumerate(parts)}
    pc = pd.Series(list(zip(states["part"], states["component"]))).map(key)
    if pc.isna().any():
        raise ValueError(f"states table has parts outside {parts}")
    pidx = pc.to_numpy(dtype=int)
    seq = states["sequence_id"].to_numpy().astype(str)
    frame = states["frame"].to_numpy().astype(np.int64)
    run = tracker_runs(states)
    order = np.lexsort((pidx, frame, run, seq))
    seq, frame, pidx, run = seq[order], frame[order], pidx[order], run[order]
    P = len(parts)
    # one group per (sequence, tracker run), in that order
    _, start, counts = np.unique(sequence_run_codes(seq, run), return_index=True, return_counts=True)
    uniq = seq[start]
    norm = states["normalized"].to_numpy(float)[order]
    velo = states["velocity"].to_numpy(float)[order]
    hips = states["hip_speed"].to_numpy(float)[order]
    hipv = states["hip_vertical_speed"].to_numpy(float)[order] if "hip_vertical_speed" in states.columns else None
    lost = (states["lost"].to_numpy(bool) if "lost" in states.columns else np.zeros(len(states), bool))[order]
    seqs, rows = [], []
    meta = states.iloc[order[start]]
    for k, (sid, s0, c) in enumerate(zip(uniq, start, counts)):
        if c % P or np.any(pidx[s0:s0 + c] != np.tile(np.arange(P), c // P)):
            raise ValueError(f"states of sequence {sid!r}: every frame needs exactly the {P} parts {parts}")
        T = c // P
        sl = slice(s0, s0 + c)
        seqs.append({"normalized": norm[sl].reshape(T, P), "velocity": velo[sl].reshape(T, P),
                     "hip_speed": hips[sl].reshape(T, P)[:, 0], "frames": frame[sl].reshape(T, P)[:, 0],
                     "hip_vertical_speed": None if hipv is None else hipv[sl].reshape(T, P)[:, 0],
                     "lost": lost[sl].reshape(T, P)[:, 0]})
        r = meta.iloc[k]
        rows.append({"sequence_id": sid, "subject": str(r["subject"]), "activity": str(r["activity"]),
                     "environment": str(r["environment"]), "run": int(run[s0]), "n_frames": int(T)})
    return pd.DataFrame(rows), seqs, parts


def kinematic_translation_states(orientation_states: dict, landmarks, r: int, s: int, kappa0: float,
                                 orientation_offset: float = 0.0) -> dict:
    """Translation states of landmarks by fuzzy qualitative kinematics of orientation states (eqs. 13-15).

    ``orientation_states``: joint -> 1-based states (arrays of one shape); the skeleton is ``full``
    when the second side's joints are present, else ``half``. Segment lengths are the body model's
    proportions (only their ratios matter once normalised by the chain length). Returns landmark ->
    1-based translation states.
    """
    from fqhma.fuzzy.circle import UnitCircle
    from fqhma.fuzzy.kinematics import fuzzy_forward
    from fqhma.skeleton import segment_lengths

    skel = "full" if "shoulder2" in orientation_states else "half"
    circle = UnitCircle(r=r, s=s, kappa0=kappa0, orientation_offset=orientation_offset)
    fz = fuzzy_forward(orientation_states, segment_lengths(1.0), skel, circle)
    return {lm: fz[lm]["translation_state"] for lm in landmarks}


#: ``qnt.sides``: keep the tracker's left/right labels, put the more mobile limb of each pair first
#: (per sequence), or the more raised limb of each pair first (per frame).
SIDES = ("tracked", "canonical", "sorted")
_SIDE_PAIRS = (("shoulder", "shoulder2"), ("elbow", "elbow2"), ("E", "E2"), ("W", "W2"),
               ("hip", "hip2"), ("knee", "knee2"), ("K", "K2"), ("A", "A2"))
#: The arms' pairs and the legs' pairs of :data:`_SIDE_PAIRS` (joints and landmarks), one group per limb kind:
#: the columns that move together when the sides are exchanged.
SIDE_GROUPS = (_SIDE_PAIRS[:4], _SIDE_PAIRS[4:])


def observed_frames(lost) -> np.ndarray:
    """Which frames of one sequence count as observed motion, from the tracker's ``lost`` flags (T,):
    the frames not lost, or all of them when fewer than two would remain (a template or an HMM needs
    frames, and such a track says nothing anyway). Shared by the QNT and the HMM features."""
    keep = ~np.asarray(lost, bool)
    return keep if keep.sum() >= 2 else np.ones_like(keep)


def drop_lost(seq: dict) -> dict:
    """A sequence's arrays (:func:`sequences_from_states`) without the frames flagged ``lost``
    (:func:`observed_frames`)."""
    keep = observed_frames(seq["lost"])
    if keep.all():
        return seq
    return {k: (v[keep] if isinstance(v, np.ndarray) and v.shape[:1] == keep.shape else v) for k, v in seq.items()}


def canonical_sides(seq: dict, parts) -> dict:
    """A sequence's arrays with, for the arms and separately the legs, side 1 and side 2 exchanged when
    side 2 moves more (sum over the limb's parts of the standard deviation of ``normalized``).

    A silhouette cannot tell which arm is the left one, and people wave either hand: this labels the
    limbs by what they do instead. The second side's angles use the mirrored convention of
    :mod:`fqhma.skeleton`, so exchanging columns compares like with like. ``parts``: the (part,
    component) pairs of the columns; a half skeleton is returned unchanged.
    """
    col = {p: k for k, (p, _) in enumerate(parts)}
    out = {k: (v.copy() if isinstance(v, np.ndarray) and v.ndim == 2 else v) for k, v in seq.items()}
    for group in SIDE_GROUPS:
        pairs = [(col[a], col[b]) for a, b in group if a in col and b in col]
        if not pairs:
            continue
        motion = lambda side: sum(float(np.std(seq["normalized"][:, c[side]])) for c in pairs)  # noqa: E731
        if motion(1) > motion(0):
            for a, b in pairs:
                for key in ("normalized", "velocity"):
                    out[key][:, [a, b]] = seq[key][:, [b, a]]
    return out


#: Per limb group of :data:`SIDE_GROUPS`, the joint whose angle orders the sides with ``sides = sorted``
#: and that angle's value when the limb hangs straight down (fqhma.skeleton: upper arm down = pi/2,
#: thigh down = pi, on both sides).
SORT_KEYS = (("shoulder", np.pi / 2), ("hip", np.pi))


def second_raised_further(a1, a2, down: float) -> np.ndarray:
    """Per frame, whether side 2's limb is raised further from hanging straight down than side 1's:
    the circular distance of its angle ``a2`` (rad) from ``down`` larger than that of ``a1`` (the rule of
    :func:`sorted_sides`, shared with the HMMs' features)."""
    d1 = np.abs(np.mod(np.asarray(a1, float) - down + np.pi, TWO_PI) - np.pi)
    d2 = np.abs(np.mod(np.asarray(a2, float) - down + np.pi, TWO_PI) - np.pi)
    return d2 > d1


def sorted_sides(seq: dict, parts, orientation_shift: float = 0.0) -> dict:
    """A sequence's arrays with, in every frame and for the arms and separately the legs, side 1 and
    side 2 exchanged when side 2's limb is raised further from hanging straight down (the circular
    distance of its shoulder or hip angle from the downward one). Ties keep :func:`canonical_sides`'
    order, which is applied first.

    Per frame, so that it also undoes the tracker's side labels swapping within a sequence (an arm in
    front of the body, legs crossing), which no per-sequence order can: the QNT then follows the raised
    arm and the swinging leg, whichever they are. ``orientation_shift``: the circle's
    (:attr:`fqhma.fuzzy.circle.UnitCircle.orientation_shift`, normalised units), taken off ``normalized`` to
    get the angles back. A half skeleton is returned unchanged.
    """
    out = canonical_sides(seq, parts)
    col = {p: k for k, (p, _) in enumerate(parts)}
    for group, (key, down) in zip(SIDE_GROUPS, SORT_KEYS):
        pairs = [(col[a], col[b]) for a, b in group if a in col and b in col]
        if not pairs or key not in col or f"{key}2" not in col:
            continue
        ang = TWO_PI * (out["normalized"][:, [col[key], col[f"{key}2"]]] - orientation_shift)
        swap = second_raised_further(ang[:, 0], ang[:, 1], down)
        if not swap.any():
            continue
        for a, b in pairs:
            for k in ("normalized", "velocity"):
                out[k][np.ix_(swap, [a, b])] = out[k][np.ix_(swap, [b, a])]
    return out


#: The arms' joints, both sides (``qnt.arm_weight``, ``qnt.arm_velocity_weight``).
ARM_JOINTS = ("shoulder", "elbow", "shoulder2", "elbow2")

#: Joints the full skeleton has on both sides (the symmetry features' choices).
SYMMETRY_JOINTS = ("shoulder", "elbow", "hip", "knee")


def symmetry_features(X: np.ndarray, features, weight: float, joints=SYMMETRY_JOINTS):
    """Bilateral symmetry features of QNTs ``X`` (n, m, F) with feature names ``features``: per frame,
    for each of ``joints`` (of :data:`SYMMETRY_JOINTS`) the QNT has on both sides, ``weight`` times
    the circular distance (in circle turns, 0 .. 0.5) between the two sides' orientation states.

    The second side's angles are the mirror images of the first's (:mod:`fqhma.skeleton`), so the
    distance is 0 when the limbs are mirror images of each other about the trunk (both arms of a
    jack or of a two-handed wave; in a side view, legs in a stride) and large when they move
    alike or one moves alone (the legs of a jump seen from the side; a one-handed wave). It does not
    depend on which side is labelled first. Returns ``(features (n, m, k) float32, names)``; none
    for a half skeleton."""
    bad = sorted(set(joints) - set(SYMMETRY_JOINTS))
    if bad:
        raise ValueError(f"symmetry joints {bad} unknown: allowed {SYMMETRY_JOINTS}")
    names, cols = [], []
    for j in joints:
        a, b = f"{j}.orientation", f"{j}2.orientation"
        if a in features and b in features:
            d = np.abs(X[:, :, features.index(a)].astype(float) - X[:, :, features.index(b)])
            cols.append(weight * np.minimum(d, 1.0 - d))
            names.append(f"{j}.symmetry")
    shape = X.shape[:2] + (len(cols),)
    return (np.stack(cols, axis=2) if cols else np.zeros(shape)).astype(np.float32), names


def build_qnts(states, *, r: int, s: int, kappa0: float, m: int = 24, normalization: str = "resample",
               velocity: bool = True, translation: str = "tracked", orientation_offset: float = 0.0,
               sides: str = "tracked", lost_frames: str = "keep", arm_velocity_weight: float | None = None,
               symmetry_weight: float = 0.0, symmetry_joints=SYMMETRY_JOINTS, trunk_weight: float = 1.0,
               hip_vertical_weight: float = 0.0, hip_vertical_scale: float = DEFAULT_HIP_VERTICAL_SCALE,
               arm_weight: float = 1.0, asymmetry_weight: float = 0.0, asymmetry_joints=("hip", "knee"),
               asymmetry_scale: float = DEFAULT_ASYMMETRY_SCALE, orientation_distance: str = "circular",
               **velocity_kw):
    """QNTs of every sequence of a states table: ``(ids DataFrame, X (n, m, F) float32, feature names)``.

    ``translation``: ``tracked`` (the states of the tracked landmarks' distances) or ``kinematics``
    (the landmarks' states derived from the QNT's own orientation states by fuzzy qualitative
    kinematics, :func:`kinematic_translation_states`: eq. 15 read literally, ``g(QS(theta))``);
    ``orientation_offset``: that of the circle the states were quantised with (``circle.orientation_offset``).
    ``sides``: ``tracked``, ``canonical`` (:func:`canonical_sides`) or ``sorted`` (:func:`sorted_sides`). ``lost_frames``: ``keep``, or
    ``drop`` the frames the tracker flagged lost (it coasts there: no evidence of the motion), unless
    fewer than two frames would remain (then the sequence keeps all; see :func:`drop_lost`).
    ``velocity_kw``: ``angular_velocity_scale, hip_speed_scale, velocity_weight, hip_speed_weight,
    angular_velocity_mode``; ``arm_velocity_weight`` replaces ``velocity_weight`` for the arms' joints
    (shoulders, elbows; None: the same), whose tracked velocities are mostly the tracker's noise.
    ``symmetry_weight`` > 0 appends :func:`symmetry_features` with that weight, of ``symmetry_joints``
    (a choice of ours). ``trunk_weight`` multiplies the trunk's orientation states in the metric (a
    choice of ours: the trunk is the joint the tracker follows best); ``arm_weight`` those of the
    shoulders and elbows (both sides; a choice of ours: the joints it follows worst), after the symmetry
    features are taken from them. ``hip_vertical_weight`` > 0 (with
    ``velocity``) appends the hip's mean vertical speed (:func:`build_qnt`; the states table must have
    the ``hip_vertical_speed`` column); 0 = none. ``asymmetry_weight`` > 0 appends
    :func:`asymmetry_features` of ``asymmetry_joints`` (scale ``asymmetry_scale`` rad) times that weight,
    repeated on every frame (a choice of ours); 0 = none. ``orientation_distance``: ``circular`` (the
    orientation columns as points of a circle, :func:`circular_orientations`, after the kinematics and the
    symmetry features are taken from the state positions) or ``linear`` (the positions ``state / r``).
    """
    for key, val in (("trunk_weight", trunk_weight), ("arm_weight", arm_weight),
                     ("symmetry_weight", symmetry_weight), ("hip_vertical_weight", hip_vertical_weight),
                     ("asymmetry_weight", asymmetry_weight)):
        if not (np.isfinite(val) and val >= 0):
            raise ValueError(f"{key} must be a number >= 0, got {val!r}")
    if not (np.isfinite(hip_vertical_scale) and hip_vertical_scale > 0):
        raise ValueError(f"hip_vertical_scale must be a number > 0, got {hip_vertical_scale!r}")
    if translation not in TRANSLATIONS:
        raise ValueError(f"translation {translation!r} unknown: allowed {TRANSLATIONS}")
    if orientation_distance not in ORIENTATION_DISTANCES:
        raise ValueError(f"orientation_distance {orientation_distance!r} unknown: allowed {ORIENTATION_DISTANCES}")
    if sides not in SIDES:
        raise ValueError(f"sides {sides!r} unknown: allowed {SIDES}")
    if lost_frames not in LOST_FRAMES:
        raise ValueError(f"lost_frames {lost_frames!r} unknown: allowed {LOST_FRAMES}")
    ids, seqs, parts = sequences_from_states(states)
    vertical = bool(velocity and hip_vertical_weight > 0)
    if vertical and seqs and seqs[0]["hip_vertical_speed"] is None:
        raise ValueError("states table lacks the hip_vertical_speed column (an older quantize stage wrote it): "
                         "rerun the quantize stage, or set qnt.hip_vertical_weight = 0")
    if lost_frames == "drop":
        seqs = [drop_lost(q) for q in seqs]
        ids = ids.assign(n_frames=[len(q["frames"]) for q in seqs])
    shift = UnitCircle(r=r, s=s, kappa0=kappa0, orientation_offset=orientation_offset).orientation_shift
    if asymmetry_weight > 0:  # (before the sides are ordered: it does not depend on their order)
        asym = [asymmetry_features(q, parts, shift, asymmetry_joints, asymmetry_scale) for q in seqs]
    if sides == "canonical":
        seqs = [canonical_sides(q, parts) for q in seqs]
    elif sides == "sorted":
        seqs = [sorted_sides(q, parts, shift) for q in seqs]
    comp = np.array([c for _, c in parts])
    if not set(comp) <= {"orientation", "translation"}:
        raise ValueError(f"states table has unknown components {sorted(set(comp))}")
    periodic = comp == "orientation"
    n_states = np.where(periodic, r, s)
    joints = [p for p, c in parts if c == "orientation"]
    if arm_velocity_weight is not None:
        w = float(velocity_kw.pop("velocity_weight", 1.0))
        velocity_kw["velocity_weight"] = np.array(
            [arm_velocity_weight if j in ARM_JOINTS else w for j in joints])
    X = np.stack([
        build_qnt(q["normalized"], periodic, n_states, kappa0=kappa0, m=m, normalization=normalization,
                  angular_velocity=q["velocity"][:, periodic] if velocity else None,
                  hip_speed=q["hip_speed"] if velocity else None,
                  hip_vertical_speed=q["hip_vertical_speed"] if vertical else None,
                  hip_vertical_scale=hip_vertical_scale, hip_vertical_weight=hip_vertical_weight, **velocity_kw)
        for q in seqs]) if seqs else np.zeros((0, m, 0), np.float32)
    if translation == "kinematics" and len(X):
        ost = {p: np.rint(X[:, :, k].astype(float) * r).astype(int) for k, (p, c) in enumerate(parts) if periodic[k]}
        lms = [p for p, c in parts if c == "translation"]
        tst = kinematic_translation_states(ost, lms, r, s, kappa0, orientation_offset)
        for k, (p, c) in enumerate(parts):
            if c == "translation":
                X[:, :, k] = tst[p] / s
    names = feature_names(parts, joints, velocity, vertical)
    if symmetry_weight > 0:  # from the unweighted states: their distances are in circle turns
        sym, sym_names = symmetry_features(X, names, symmetry_weight, symmetry_joints)
        X, names = np.concatenate([X, sym], axis=2), names + sym_names
    if asymmetry_weight > 0 and asym and asym[0][1]:
        A = asymmetry_weight * np.stack([a for a, _ in asym])
        X = np.concatenate([X, np.repeat(A[:, None, :], X.shape[1], axis=1).astype(X.dtype)], axis=2)
        names = names + asym[0][1]
    if orientation_distance == "circular":
        X, names = circular_orientations(X, names, r)
    trunk = [k for k, n in enumerate(names) if n.split(".")[:2] == ["trunk", "orientation"]]
    if trunk_weight != 1.0 and trunk:
        X[:, :, trunk] *= trunk_weight
    arms = [k for k, n in enumerate(names) if n.split(".")[0] in ARM_JOINTS and n.split(".")[1:2] == ["orientation"]]
    if arm_weight != 1.0 and arms:
        X[:, :, arms] *= arm_weight
    return ids, X, names


def circular_orientations(X: np.ndarray, features, r: int):
    """QNTs whose orientation columns (``<joint>.orientation``, state positions ``state / r`` in
    ``(0, 1]``) are replaced by the point of a circle, ``rho (cos 2 pi x, sin 2 pi x)`` with ``rho =
    1 / (2 r sin(pi / r))`` (columns ``<joint>.orientation.cos`` and ``.sin``, in place of the one).

    The Euclidean distance between two such points is the chord ``2 rho sin(pi k / r)`` of the ``k``
    states between them the short way round: one state's step costs ``1 / r`` (as between linear
    positions), across the circle's cut too, where the linear positions of states ``r`` and 1 are
    ``(r - 1) / r`` apart (docs/paper-reading.md §5). The metric stays Euclidean, so the classifier's
    inner products and its FFT over time shifts are unchanged. Returns ``(X', names')``.
    """
    cols = [k for k, n in enumerate(features) if n.endswith(".orientation")]
    if not cols:
        return X, list(features)
    rho = 1.0 / (2.0 * r * np.sin(np.pi / r))
    ang = 2.0 * np.pi * X[:, :, cols].astype(float)
    pieces, names, last = [], [], 0
    for j, k in enumerate(cols):
        pieces.append(X[:, :, last:k])
        pieces.append(np.stack([rho * np.cos(ang[:, :, j]), rho * np.sin(ang[:, :, j])], axis=2).astype(X.dtype))
        names += list(features[last:k]) + [f"{features[k]}.cos", f"{features[k]}.sin"]
        last = k + 1
    pieces.append(X[:, :, last:])
    names += list(features[last:])
    return np.concatenate(pieces, axis=2), names


def asymmetry_features(seq: dict, parts, orientation_shift: float = 0.0, joints=("hip", "knee"),
                       scale: float = DEFAULT_ASYMMETRY_SCALE):
    """The limbs' asymmetry over one sequence (a choice of ours): for each of ``joints`` the skeleton
    has on both sides, the mean over the frames of ``|a1 - mirror(a2)|`` (rad, the circular distance),
    ``a1`` the first side's angle and ``mirror(a2)`` the second's in the first side's convention
    (:func:`fqhma.skeleton.mirror_angle`), mapped to ``clip(mean / scale, 0, 1)``.

    The distance is 0 when the two limbs look the same in the image (the knees of a jump seen from
    the side, the legs of a wave) and large when one is bent while the other is straight (a skip's
    knees; a run's) or when they part (a jack's hips).
    Averaged over the sequence it does not depend on the phase, nor on which side is labelled first.
    ``seq``: :func:`sequences_from_states`' arrays; ``orientation_shift`` (normalised units) as in
    :func:`sorted_sides`. Returns ``(values (k,), names)``, ``<joint>.asymmetry``; none for a half skeleton.
    """
    from fqhma.skeleton import angle_difference, mirror_angle

    if not (np.isfinite(scale) and scale > 0):
        raise ValueError(f"asymmetry scale must be a number > 0 (rad), got {scale!r}")
    bad = sorted(set(joints) - set(ASYMMETRY_JOINTS))
    if bad:
        raise ValueError(f"asymmetry joints {bad} unknown: allowed {ASYMMETRY_JOINTS}")
    col = {(p, c): k for k, (p, c) in enumerate(parts)}
    vals, names = [], []
    for j in joints:
        a, b = (j, "orientation"), (f"{j}2", "orientation")
        if a not in col or b not in col:
            continue
        ang = TWO_PI * (seq["normalized"][:, [col[a], col[b]]] - orientation_shift)
        d = np.abs(angle_difference(ang[:, 0], mirror_angle(f"{j}2", ang[:, 1])))
        vals.append(float(np.clip(np.mean(d) / scale, 0.0, 1.0)))
        names.append(f"{j}.asymmetry")
    return np.array(vals, float), names


# --------------------------------------------------------------------------------- qnt.parquet
def qnt_table(ids, X, features, info: dict):
    """pyarrow Table of data/qnt.parquet: one row per tracker run of a sequence, ``qnt`` list<float32>
    row-major (m, F)."""
    import pyarrow as pa

    n, m, F = X.shape
    if F != len(features):
        raise ValueError(f"qnt_table: {F} features but {len(features)} names")
    meta = {"m": str(m), "features": json.dumps(list(features)), "normalization": str(info["normalization"])}
    meta.update({k: json.dumps(v) for k, v in info.items() if k != "normalization"})
    meta["units"] = json.dumps({"qnt": "state positions state/n in (0, 1] (eq. 7; orientation_distance circular: "
                                       "<joint>.orientation.cos/.sin, points of a circle of radius 1/(2 r sin(pi/r))) "
                                       "and velocity features (fqhma.recognition.qnt docstring), row-major (m, F)",
                                "n_frames": "frames the template was built from (lost ones dropped with qnt.lost_frames = drop)"})
    schema = pa.schema([("sequence_id", pa.string()), ("subject", pa.string()), ("activity", pa.string()),
                        ("environment", pa.string()), ("run", pa.int32()), ("n_frames", pa.int32()),
                        ("qnt", pa.list_(pa.float32()))], metadata=meta)
    flat = np.asarray(X, np.float32).reshape(n, m * F)
    qarr = pa.ListArray.from_arrays(pa.array(np.arange(0, n * m * F + 1, m * F, dtype=np.int32)),
                                    pa.array(flat.ravel(), pa.float32()))
    cols = [pa.array(ids[c].astype(str).tolist(), pa.string()) for c in ("sequence_id", "subject", "activity", "environment")]
    cols += [pa.array(tracker_runs(ids).astype(np.int32)), pa.array(ids["n_frames"].to_numpy().astype(np.int32)), qarr]
    return pa.Table.from_arrays(cols, schema=schema)


def read_qnt(path):
    """Read data/qnt.parquet: ``(X (n, m, F) float32, ids DataFrame, info dict)``.

    ``info`` holds ``m``, ``features``, ``normalization`` and the other metadata (json-decoded).
    """
    import pyarrow.parquet as pq

    t = pq.read_table(path)
    md = {k.decode(): v.decode() for k, v in (t.schema.metadata or {}).items()}
    for k in ("m", "features", "normalization"):
        if k not in md:
            raise ValueError(f"{path}: qnt table metadata lacks {k!r}")
    info = {}
    for k, v in md.items():
        try:
            info[k] = json.loads(v)
        except json.JSONDecodeError:
            info[k] = v
    m, F = int(info["m"]), len(info["features"])
    flat = t.column("qnt").combine_chunks().flatten().to_numpy(zero_copy_only=False)
    if flat.size != t.num_rows * m * F:
        raise ValueError(f"{path}: qnt lists are not all of length m*F = {m * F}")
    X = flat.astype(np.float32).reshape(t.num_rows, m, F)
    ids = t.drop_columns(["qnt"]).to_pandas()
    if "run" not in ids.columns:  # a table written before tracking.runs: one run
        ids.insert(4, "run", np.zeros(len(ids), np.int32))
    return X, ids, info


# ------------------------------------------------------------------------------- recognition
class QNTClassifier:
    """Nearest-template recogniser on QNTs with the Euclidean metric (Sec. III-B).

    ``fit(X (n, m, F), y)`` keeps every training QNT as a template of its class;
    ``decision_function(X) -> (n, n_classes)`` is minus the distance to the class's nearest
    template; ``predict`` the class of largest score (ties to the first class). After ``fit``,
    ``templates_`` holds the QNTs ordered by class, ``template_index_`` their rows of fit's ``X`` and
    ``template_codes_`` their classes' indices into ``classes_``. ``shift=True``
    takes the minimum over the ``m`` circular time shifts of each template (``qnt.normalization =
    shift``).
    """

    def __init__(self, shift: bool = False):
        self.shift = shift

    @classmethod
    def from_info(cls, info: dict) -> "QNTClassifier":
        """The classifier that matches a qnt.parquet's metadata (``read_qnt``'s ``info``)."""
        return cls(shift=info.get("normalization") == "shift")

    def get_params(self, deep: bool = True) -> dict:
        return {"shift": self.shift}

    def set_params(self, **params):
        for k, v in params.items():
            setattr(self, k, v)
        return self

    @staticmethod
    def _check(X) -> np.ndarray:
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 3:
            raise ValueError(f"QNTClassifier: X must be (n, m, F), got shape {X.shape}")
        return X

    def fit(self, X, y):
        X = self._check(X)
        y = np.asarray(y)
        if len(y) != len(X) or len(X) == 0:
            raise ValueError(f"QNTClassifier.fit: {len(X)} QNTs and {len(y)} labels")
        self.classes_, codes = np.unique(y, return_inverse=True)
        order = np.argsort(codes, kind="stable")
        self.templates_ = X[order]
        self.template_index_ = order  # templates_[i] is fit's X[template_index_[i]]
        self._codes = self.template_codes_ = codes[order]
        self._starts = np.searchsorted(self._codes, np.arange(len(self.classes_)))
        m, F = X.shape[1:]
        self._shape = (m, F)
        self._flat = self.templates_.reshape(-1, m * F)
        self._sq = np.einsum("ij,ij->i", self._flat, self._flat)
        if self.shift:
            # correlations over all circular shifts at once: the spectra of the templates along time
            # laid out (frequency, F, template) for one batched matmul per query batch
            self._spec = np.ascontiguousarray(np.conj(np.fft.rfft(self.templates_, axis=1)).transpose(1, 2, 0))
        return self

    def distances(self, X) -> np.ndarray:
        """Euclidean distance of each QNT to each template (min over shifts): ``(n, n_templates)``."""
        X = self._check(X)
        if X.shape[1:] != self._shape:
            raise ValueError(f"QNTClassifier: X frames/features {X.shape[1:]} differ from fit's {self._shape}")
        q = X.reshape(len(X), -1)
        if self.shift:
            # max over shifts k of sum_t,f x[t+k, f] template[t, f], by the correlation theorem
            prod = np.matmul(np.fft.rfft(X, axis=1).transpose(1, 0, 2), self._spec)  # (freq, n, templates)
            cross = np.fft.irfft(prod, n=self._shape[0], axis=0).max(axis=0)
        else:
            cross = q @ self._flat.T
        d2 = np.einsum("ij,ij->i", q, q)[:, None] + self._sq[None, :] - 2.0 * cross
        return np.sqrt(np.maximum(d2, 0.0))

    def class_distances(self, D) -> np.ndarray:
        """``(..., n_classes)``: each class's least distance of ``D`` ``(..., n_templates)`` (as :meth:`distances`)."""
        return np.minimum.reduceat(D, self._starts, axis=-1)

    def decision_function(self, X) -> np.ndarray:
        """Scores ``(n, n_classes)``: minus the distance to each class's nearest template."""
        return -self.class_distances(self.distances(X))

    def predict(self, X) -> np.ndarray:
        return self.classes_[np.argmax(self.decision_function(X), axis=1)]


@dataclass(frozen=True)
class QNTParams:
    """The ``qnt.*`` group: the keyword arguments of :func:`build_qnts` beside the circle's (the meanings,
    units and ranges are in conf/qnt/default.yaml; :func:`build_qnts`'s own defaults are the paper's
    template with none of our additions)."""

    GROUP: ClassVar[str] = "qnt"

    m: int = param(24, integer(2, unit="frames"))
    normalization: str = param("shift", one_of(NORMALIZATIONS))
    translation: str = param("tracked", one_of(TRANSLATIONS))
    sides: str = param("sorted", one_of(SIDES))
    lost_frames: str = param("drop", one_of(LOST_FRAMES))
    orientation_distance: str = param("circular", one_of(ORIENTATION_DISTANCES))
    velocity: bool = param(True, BOOLEAN)
    angular_velocity_mode: str = param("mean", one_of(ANGULAR_VELOCITY_MODES))
    angular_velocity_scale: float = param(0.3, number(0, lo_open=True, unit="rad/frame"))
    hip_speed_scale: float = param(0.25, number(0, lo_open=True, unit="leg lengths/frame"))
    velocity_weight: float = param(2.0, number(0))
    arm_velocity_weight: float | None = param(0.75, number(0).or_null(" (= velocity_weight)"))
    hip_speed_weight: float = param(4.0, number(0))
    symmetry_weight: float = param(3.0, number(0))
    symmetry_joints: tuple = param(("hip", "knee"), names(SYMMETRY_JOINTS, what="joints"))
    trunk_weight: float = param(3.0, number(0))
    hip_vertical_weight: float = param(1.5, number(0))
    hip_vertical_scale: float = param(0.05, number(0, lo_open=True, unit="leg lengths/frame"))
    arm_weight: float = param(0.5, number(0))
    asymmetry_weight: float = param(1.0, number(0))
    asymmetry_joints: tuple = param(("hip", "knee"), names(ASYMMETRY_JOINTS, what="joints"))
    asymmetry_scale: float = param(1.0, number(0, lo_open=True, unit="rad"))

    def __post_init__(self):
        check_fields(self)


def qnt_params(cfg) -> dict:
    """Validated ``qnt.*`` values as keyword arguments of :func:`fqhma.recognition.qnt.build_qnts`."""
    p = asdict(from_config(QNTParams, cfg, "qnt"))
    if p["hip_vertical_weight"] > 0 and not p["velocity"]:
        logging.getLogger("fqhma").warning("qnt.hip_vertical_weight = %g does nothing with qnt.velocity = false (the vertical speed is "
                    "one of the velocity features)", p["hip_vertical_weight"])
    return p
