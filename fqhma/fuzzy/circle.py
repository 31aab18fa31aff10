"""The fuzzy qualitative unit circle (Sec. II-C, eqs. 3-8) and the quantisation of tracked motion.

Orientation: ``r`` states (default 16) over a joint angle normalised by ``2 pi`` (eq. 8); the space
is cut at ``0 = 2 pi``, so state 1 and state ``r`` are neighbours and distances between orientation
states are circular (docs/paper-reading.md §3). Translation: ``s`` states (default 12) over a landmark's
distance from the hip normalised by the total segment length of its chain (eq. 8 with the sum, not
the average, of eq. 7): arm = trunk + upper arm + forearm, leg = thigh + shank; clipped to ``[0, 1]``.

``data/states.parquet`` (docs/architecture.md) has one row per (sequence, frame, part, component):
``part`` is a joint (``component = orientation``) or a landmark (``component = translation``);
``value`` is the crisp input (radians, or pixels from the hip), ``normalized`` its position on the
circle in ``[0, 1]``, ``state`` the 1-based state of largest membership and ``membership`` its degree.
Three extra columns carry the speed that time normalisation of the QNT would throw away (the paper's
``phi_t`` holds velocities): ``velocity`` (central difference over frames of the crisp input:
rad/frame for orientation, normalised-length/frame for translation), ``hip_speed`` (speed of the
hip in leg lengths per frame) and ``hip_vertical_speed`` (the absolute vertical component of that
velocity, in the same unit).
"""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from typing import ClassVar

import numpy as np

from fqhma.config import check_fields, from_config, integer, number, param
from fqhma.fuzzy.numbers import QuantitySpace, quantity_space
from fqhma.skeleton import TWO_PI, Skeleton, angle_difference, get_skeleton, wrap

#: Segments summed into each chain's total length (the translation normaliser of eq. 8).
CHAIN_SEGMENTS = {
    "arm": ("trunk", "upper_arm", "forearm"),
    "arm2": ("trunk", "upper_arm", "forearm"),
    "leg": ("thigh", "shank"),
    "leg2": ("thigh", "shank"),
}

ID_COLUMNS = ("sequence_id", "subject", "activity", "environment")


def tracker_runs(table) -> np.ndarray:
    """The ``run`` column of a tracks, states or QNT table (``tracking.runs``) as int64; all 0 for a
    table without one (written before there were runs: one run)."""
    if "run" in table.columns:
        return table["run"].to_numpy().astype(np.int64)
    return np.zeros(len(table), np.int64)


def sequence_run_codes(sequence_ids, runs) -> np.ndarray:
    """One integer per row for each (sequence_id, run) pair, increasing in (sequence_id, run) order:
    each tracker run of a sequence is a sequence of its own for what follows."""
    seq_codes = np.unique(np.asarray(sequence_ids), return_inverse=True)[1].ravel()
    runs = np.asarray(runs, np.int64)
    return seq_codes * (int(runs.max(initial=0)) + 1) + runs


@dataclass(frozen=True)
class UnitCircle:
    """The fuzzy qualitative unit circle: ``r`` orientation and ``s`` translation states (eq. 3).

    ``orientation_offset`` (*ours*, in units of the state spacing ``(kappa0 + 1) alpha``) turns the
    orientation quantity space on the circle: 0 puts the cut ``0 = 2 pi`` on the edge between states
    ``r`` and 1 and the crossings at ``((kappa0 + 1) i - 1/2) alpha`` (eq. 6 corrected; for even ``r``
    one of them is ``pi``, the upright trunk and the straight knee and hip of :mod:`fqhma.skeleton`);
    0.5 centres a state on ``pi`` instead.
    """

    GROUP: ClassVar[str] = "circle"

    r: int = param(16, integer(2))
    s: int = param(12, integer(2))
    kappa0: float = param(5.0, number(0, lo_open=True))
    orientation_offset: float = param(0.5, number(0, 1, hi_open=True, unit="state spacings"))

    def __post_init__(self):
        check_fields(self)

    @property
    def orientation(self) -> QuantitySpace:
        """Quantity space of the orientation component (``r`` states over ``angle / 2 pi``)."""
        return quantity_space(self.r, self.kappa0)

    @property
    def translation(self) -> QuantitySpace:
        """Quantity space of the translation component (``s`` states over length / chain length)."""
        return quantity_space(self.s, self.kappa0)

    @property
    def orientation_shift(self) -> float:
        """The turn of the orientation space in normalised units: ``orientation_offset (kappa0+1) alpha_r``."""
        return float(self.orientation_offset) * (self.kappa0 + 1.0) * self.orientation.alpha

    def normalize_orientation(self, angle) -> np.ndarray:
        """Angle (radians) to its position on the circle ``wrap(angle) / 2 pi + shift`` mod 1, in ``[0, 1)`` (eq. 8)."""
        v = np.mod(wrap(np.asarray(angle, dtype=float)) / TWO_PI + self.orientation_shift, 1.0)
        return np.where(v >= 1.0, 0.0, v)  # mod can round 1 - ulp up to exactly 1

    def state_angles(self, states):
        """Orientation states (1-based) as fuzzy angles in radians: ``(QS(i) - shift) * 2 pi``."""
        from fqhma.fuzzy.numbers import FuzzyNumber

        p = self.orientation.params[np.asarray(states) - 1]
        return (FuzzyNumber(p[..., 0], p[..., 1], p[..., 2], p[..., 3]) - self.orientation_shift) * TWO_PI

    @staticmethod
    def normalize_translation(distance, chain_length) -> np.ndarray:
        """Distance (pixels) over the chain's total length (pixels), clipped to ``[0, 1]`` (eq. 8)."""
        return np.clip(np.asarray(distance, dtype=float) / np.asarray(chain_length, dtype=float), 0.0, 1.0)

    def quantize_orientation(self, angle):
        """``(state, membership, normalized)`` of angles (radians): 1-based states of the ``r`` space."""
        v = self.normalize_orientation(angle)
        qs = self.orientation
        st = qs.state(v)
        return st, qs.state_membership(v, st), v

    def quantize_translation(self, distance, chain_length):
        """``(state, membership, normalized)`` of distances from the hip (pixels) for a chain length."""
        v = self.normalize_translation(distance, chain_length)
        qs = self.translation
        st = qs.state(v)
        return st, qs.state_membership(v, st), v


def circular_state_distance(i, j, r: int) -> np.ndarray:
    """Number of steps between orientation states ``i`` and ``j`` (1-based) on a circle of ``r`` states."""
    d = np.mod(np.asarray(i) - np.asarray(j), r)
    return np.minimum(d, r - d)


def chain_length(chain: str, lengths: dict) -> np.ndarray:
    """Total segment length (pixels) of ``chain`` (``arm``/``arm2``/``leg``/``leg2``) from ``len`` values."""
    return sum(np.asarray(lengths[k], dtype=float) for k in CHAIN_SEGMENTS[chain])


def landmark_chains(skeleton: Skeleton) -> dict:
    """Landmark name -> name of the (first) chain it belongs to, for every landmark of ``skeleton``."""
    out = {}
    for ch in skeleton.chains:
        for lm in ch.landmarks:
            out.setdefault(lm, ch.name)
    return out


def parts(skeleton: Skeleton) -> tuple[tuple[str, str], ...]:
    """``(part, component)`` of every row of one frame in states.parquet, in order: joints, landmarks."""
    return tuple((j, "orientation") for j in skeleton.joints) + tuple(
        (lm, "translation") for lm in skeleton.landmarks)


def required_columns(skeleton: Skeleton) -> list[str]:
    """Columns of a tracks/truth table that :func:`quantize_track` reads."""
    cols = list(ID_COLUMNS) + ["frame"] + list(skeleton.joints)
    cols += [f"len_{k}" for k in ("trunk", "upper_arm", "forearm", "thigh", "shank")]
    for lm in tuple(skeleton.landmarks) + ("H",):
        cols += [f"{lm}_x", f"{lm}_y"]
    return cols


def _central_difference(x, seq_codes, frames, circular: bool):
    """d x / d frame within each sequence (rows sorted by sequence then frame); central inside, one-sided at ends.

    ``x``: (N, K); returns (N, K) per frame. A one-frame sequence gets 0.
    """
    n = x.shape[0]
    idx = np.arange(n)
    prev = np.where((idx > 0) & (np.roll(seq_codes, 1) == seq_codes), idx - 1, idx)
    nxt = np.where((idx < n - 1) & (np.roll(seq_codes, -1) == seq_codes), idx + 1, idx)
    dt = (frames[nxt] - frames[prev]).astype(float)
    dx = angle_difference(x[nxt], x[prev]) if circular else x[nxt] - x[prev]
    with np.errstate(divide="ignore", invalid="ignore"):
        v = np.where(dt[:, None] > 0, dx / dt[:, None], 0.0)
    return v


def quantize_arrays(tracks, skeleton: Skeleton, circle: UnitCircle) -> dict:
    """Quantise a track table (pandas DataFrame, docs/architecture.md) into wide per-frame arrays.

    Returns a dict of arrays over the frames in (sequence_id, run, frame) order (``run``: the tracker
    run, 0 when the table has no such column): ``frame_index`` (row
    order into ``tracks``), ``value``, ``normalized``, ``velocity`` (float, (N, P)), ``state``
    (int, (N, P)), ``membership`` (N, P), ``hip_speed`` and ``hip_vertical_speed`` (N,) and ``parts``
    (the P (part, component) pairs). Joint columns are radians, landmark columns image pixels.
    """
    missing = [c for c in required_columns(skeleton) if c not in tracks.columns]
    if missing:
        raise ValueError(f"track table lacks columns {missing} needed for skeleton {skeleton.name!r}")
    seq = tracks["sequence_id"].to_numpy()
    frames = tracks["frame"].to_numpy().astype(np.int64)
    runs = tracker_runs(tracks)
    order = np.lexsort((frames, runs, seq))
    t = tracks.iloc[order]
    seq, frames, runs = seq[order], frames[order], runs[order]
    seq_codes = sequence_run_codes(seq, runs)  # (the velocities stay within a run)
    dup = (seq_codes[1:] == seq_codes[:-1]) & (frames[1:] == frames[:-1])
    if np.any(dup):
        i = int(np.flatnonzero(dup)[0])
        raise ValueError(f"track table has duplicate rows for sequence {seq[i]!r} run {runs[i]} frame {frames[i]}")

    num = [c for c in required_columns(skeleton) if c not in ID_COLUMNS]
    block = t[num].to_numpy(dtype=float)
    if not np.all(np.isfinite(block)):
        bad = [c for c, ok in zip(num, np.isfinite(block).all(axis=0)) if not ok]
        raise ValueError(f"track table has NaN/inf in columns {bad}")

    ang = t[list(skeleton.joints)].to_numpy(dtype=float)
    o_state, o_mu, o_norm = circle.quantize_orientation(ang)
    o_vel = _central_difference(ang, seq_codes, frames, circular=True)

    lengths = {k: t[f"len_{k}"].to_numpy(dtype=float) for k in ("trunk", "upper_arm", "forearm", "thigh", "shank")}
    if any(np.any(v <= 0) for v in lengths.values()):
        raise ValueError("track table has non-positive segment lengths (len_*)")
    hx, hy = t["H_x"].to_numpy(dtype=float), t["H_y"].to_numpy(dtype=float)
    chains = landmark_chains(skeleton)
    lms = list(skeleton.landmarks)
    dist = np.stack([np.hypot(t[f"{lm}_x"].to_numpy(dtype=float) - hx, t[f"{lm}_y"].to_numpy(dtype=float) - hy)
                     for lm in lms], axis=1)
    clen = np.stack([chain_length(chains[lm], lengths) for lm in lms], axis=1)
    t_state, t_mu, t_norm = circle.quantize_translation(dist, clen)
    t_vel = _central_difference(t_norm, seq_codes, frames, circular=False)

    hip_v = _central_difference(np.stack([hx, hy], axis=1), seq_codes, frames, circular=False)
    leg = chain_length("leg", lengths)
    hip_speed = np.hypot(hip_v[:, 0], hip_v[:, 1]) / leg

    return {
        "frame_index": order,
        "parts": parts(skeleton),
        "value": np.concatenate([ang, dist], axis=1),
        "normalized": np.concatenate([o_norm, t_norm], axis=1),
        "state": np.concatenate([o_state, t_state], axis=1),
        "membership": np.concatenate([o_mu, t_mu], axis=1),
        "velocity": np.concatenate([o_vel, t_vel], axis=1),
        "hip_speed": hip_speed,
        "hip_vertical_speed": np.abs(hip_v[:, 1]) / leg,
    }


def states_schema(circle: UnitCircle, skeleton: Skeleton):
    """The pyarrow schema of states.parquet, with units, meanings and ``s, r, kappa0, skeleton``."""
    import pyarrow as pa

    units = {
        "run": "tracker run of the sequence (tracking.runs), 0-based",
        "frame": "frame index, 0-based",
        "value": "orientation: radians in [0, 2 pi) (joint angle, fqhma.skeleton conventions); "
                 "translation: pixels (landmark distance from the hip H)",
        "normalized": "orientation: angle / 2 pi + orientation shift, mod 1, in [0, 1); "
                      "translation: distance / chain length in [0, 1]",
        "state": "1-based state of largest membership (r orientation states, s translation states)",
        "membership": "membership degree of the value in its state, in [0, 1]",
        "velocity": "orientation: rad/frame; translation: normalized units/frame (central difference)",
        "hip_speed": "hip speed in leg lengths (thigh + shank) per frame (central difference)",
        "hip_vertical_speed": "absolute vertical component of the hip's velocity, leg lengths per frame "
                              "(central difference): the body's bounce",
        "lost": "the tracker's flag: the frame's silhouette was empty or the body lost (the track coasts there)",
    }
    meta = {
        "s": str(circle.s), "r": str(circle.r), "kappa0": repr(float(circle.kappa0)),
        "orientation_offset": repr(float(circle.orientation_offset)),
        "skeleton": skeleton.name,
        "parts": json.dumps([list(p) for p in parts(skeleton)]),
        "chain_segments": json.dumps({k: list(v) for k, v in CHAIN_SEGMENTS.items()}),
        "units": json.dumps(units),
        "equations": "eqs. 3-8 of Chan & Liu 2009; eq. 6 corrected (docs/paper-reading.md §2)",
    }
    return pa.schema([
        ("sequence_id", pa.string()), ("subject", pa.string()), ("activity", pa.string()),
        ("environment", pa.string()), ("run", pa.int32()), ("frame", pa.int32()), ("part", pa.string()),
        ("component", pa.string()), ("value", pa.float64()), ("state", pa.int16()),
        ("membership", pa.float64()), ("normalized", pa.float64()), ("velocity", pa.float64()),
        ("hip_speed", pa.float64()), ("hip_vertical_speed", pa.float64()), ("lost", pa.bool_()),
    ], metadata=meta)


def quantize_track(tracks, skeleton, circle: UnitCircle):
    """Map every tracked joint angle and landmark of ``tracks`` to long-format state rows (pyarrow Table).

    ``tracks``: pandas DataFrame following docs/architecture.md (one or many sequences);
    ``skeleton``: a :class:`~fqhma.skeleton.Skeleton` or its name. Rows are ordered by
    (sequence_id, run, frame, part) with the parts of :func:`parts`; schema :func:`states_schema`.
    """
    import pyarrow as pa

    sk = get_skeleton(skeleton) if isinstance(skeleton, str) else skeleton
    q = quantize_arrays(tracks, sk, circle)
    n, p = q["value"].shape
    t = tracks.iloc[q["frame_index"]]
    cols = {c: np.repeat(t[c].astype(str).to_numpy(), p) for c in ID_COLUMNS}
    cols["run"] = np.repeat(tracker_runs(t).astype(np.int32), p)
    cols["frame"] = np.repeat(t["frame"].to_numpy().astype(np.int32), p)
    cols["part"] = np.tile(np.array([a for a, _ in q["parts"]], dtype=object), n)
    cols["component"] = np.tile(np.array([b for _, b in q["parts"]], dtype=object), n)
    cols["value"] = q["value"].ravel()
    cols["state"] = q["state"].ravel().astype(np.int16)
    cols["membership"] = q["membership"].ravel()
    cols["normalized"] = q["normalized"].ravel()
    cols["velocity"] = q["velocity"].ravel()
    cols["hip_speed"] = np.repeat(q["hip_speed"], p)
    cols["hip_vertical_speed"] = np.repeat(q["hip_vertical_speed"], p)
    lost = t["lost"].to_numpy(bool) if "lost" in t else np.zeros(n, bool)
    cols["lost"] = np.repeat(lost, p)
    schema = states_schema(circle, sk)
    return pa.Table.from_arrays([pa.array(cols[f.name], type=f.type) for f in schema], schema=schema)


# ------------------------------------------------------------------------------- Tables I and II
def state_disagreement(truth, tracked, circle: UnitCircle | None = None) -> np.ndarray:
    """Percentage of frames whose orientation state differs from the ground truth's (Table II, "after").

    ``truth``, ``tracked``: joint angles in radians, shape ``(T,)`` or ``(T, J)`` (frames first);
    orientation states of ``circle`` (default :class:`UnitCircle`). Returns a percentage per column
    (a scalar for 1-D input).
    """
    c = circle or UnitCircle()
    qs = c.orientation
    a = qs.state(c.normalize_orientation(truth))
    b = qs.state(c.normalize_orientation(tracked))
    if a.shape != b.shape:
        raise ValueError(f"state_disagreement: truth {a.shape} and tracked {b.shape} differ in shape")
    if a.shape[0] == 0:
        raise ValueError("state_disagreement: no frames")
    return 100.0 * np.mean(a != b, axis=0)


def angle_error(truth, tracked) -> np.ndarray:
    """Mean absolute circular difference (radians) per column of joint angles ``(T, ...)`` (Table II, "before")."""
    d = np.abs(angle_difference(np.asarray(tracked, dtype=float), np.asarray(truth, dtype=float)))
    return d.mean(axis=0)


def joint_ranges(skeleton) -> dict:
    """Range of motion (radians) of each joint: the width of its limits in :mod:`fqhma.skeleton`."""
    sk = get_skeleton(skeleton) if isinstance(skeleton, str) else skeleton
    return {j: float(hi - lo) for j, (lo, hi) in sk.limits.items()}


def quantization_accuracy(truth, tracks, skeleton, circle: UnitCircle, ranges: dict | None = None) -> dict:
    """Table II: per joint, tracking error before quantisation and state disagreement after it.

    ``truth`` and ``tracks``: DataFrames with ``sequence_id, frame`` and the joint columns (radians),
    matched on (sequence_id, frame). ``ranges``: joint -> range (radians) for the percentage
    (default :func:`joint_ranges`). Returns ``{joint: {mae_deg, mae_pct_range, state_disagreement_pct,
    n_frames}}``.
    """
    sk = get_skeleton(skeleton) if isinstance(skeleton, str) else skeleton
    joints = list(sk.joints)
    for name, df in (("truth", truth), ("tracks", tracks)):
        miss = [c for c in ["sequence_id", "frame"] + joints if c not in df.columns]
        if miss:
            raise ValueError(f"{name} table lacks columns {miss}")
    m = truth[["sequence_id", "frame"] + joints].merge(
        tracks[["sequence_id", "frame"] + joints], on=["sequence_id", "frame"], suffixes=("_truth", "_track"))
    if len(m) == 0:
        raise ValueError("truth and tracks share no (sequence_id, frame)")
    rng = ranges or joint_ranges(sk)
    ta = m[[f"{j}_truth" for j in joints]].to_numpy(float)
    tr = m[[f"{j}_track" for j in joints]].to_numpy(float)
    mae = angle_error(ta, tr)
    dis = state_disagreement(ta, tr, circle)
    return {j: {"mae_deg": float(np.degrees(mae[k])), "mae_pct_range": float(100 * mae[k] / rng[j]),
                "state_disagreement_pct": float(dis[k]), "n_frames": int(len(m))}
            for k, j in enumerate(joints)}


def quantization_table(angles, circle: UnitCircle) -> list[dict]:
    """Table I: each angle (radians, any shape flattened) in degrees beside its orientation state."""
    a = np.asarray(angles, dtype=float).ravel()
    st, mu, _ = circle.quantize_orientation(a)
    return [{"degrees": float(np.degrees(wrap(x))), "state": int(s), "membership": float(u)}
            for x, s, u in zip(a, st, mu)]


def quantization_report(truth, tracks, skeleton, circle: UnitCircle, ranges: dict | None = None) -> dict:
    """Table II for every part: the crisp error before quantisation and the state disagreement after it.

    ``truth`` and ``tracks``: track tables (docs/architecture.md) matched on (sequence_id, frame).
    Per joint: ``mae_deg``, ``before_pct`` (mean absolute angle error as a percentage of the joint's
    range, :func:`joint_ranges` by default), ``after_pct`` (frames whose orientation state differs
    from the truth's, %), ``after_far_pct`` (frames whose state is more than one circular step away,
    %). Per landmark: ``mae_normalized`` (mean absolute error of the normalised distance from the
    hip), ``after_pct`` (translation-state disagreement, %). Plus ``n_frames``.
    """
    sk = get_skeleton(skeleton) if isinstance(skeleton, str) else skeleton
    qt = quantize_arrays(truth, sk, circle)
    qk = quantize_arrays(tracks, sk, circle)
    kt = truth.iloc[qt["frame_index"]][["sequence_id", "frame"]].astype({"sequence_id": str}).reset_index(drop=True)
    kk = tracks.iloc[qk["frame_index"]][["sequence_id", "frame"]].astype({"sequence_id": str}).reset_index(drop=True)
    kt["i_truth"] = np.arange(len(kt))
    kk["i_track"] = np.arange(len(kk))
    m = kt.merge(kk, on=["sequence_id", "frame"])
    if len(m) == 0:
        raise ValueError("truth and tracks share no (sequence_id, frame)")
    it, ik = m["i_truth"].to_numpy(), m["i_track"].to_numpy()
    rng = ranges or joint_ranges(sk)
    J = sk.n_joints
    out = {"n_frames": int(len(m))}
    err = np.abs(angle_difference(qk["value"][ik, :J], qt["value"][it, :J])).mean(axis=0)
    st_t, st_k = qt["state"][it], qk["state"][ik]
    for k, j in enumerate(sk.joints):
        far = circular_state_distance(st_t[:, k], st_k[:, k], circle.r) > 1
        out[j] = {"mae_deg": float(np.degrees(err[k])), "before_pct": float(100 * err[k] / rng[j]),
                  "after_pct": float(100 * np.mean(st_t[:, k] != st_k[:, k])),
                  "after_far_pct": float(100 * np.mean(far))}
    for k, lm in enumerate(sk.landmarks, start=J):
        out[lm] = {"mae_normalized": float(np.mean(np.abs(qk["normalized"][ik, k] - qt["normalized"][it, k]))),
                   "after_pct": float(100 * np.mean(st_t[:, k] != st_k[:, k]))}
    return out


def circle_params(cfg) -> dict:
    """Validated ``circle.*`` values as keyword arguments of :class:`fqhma.fuzzy.circle.UnitCircle`."""
    return asdict(from_config(UnitCircle, cfg, "circle"))
