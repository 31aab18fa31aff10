"""Baseline recognisers the paper compares the QNT against (Sec. III-C), on the same splits.

- :mod:`fqhma.recognition.baselines.hmm`: 4-state left-right discrete HMM per class (hmmlearn ``CategoricalHMM``).
- :mod:`fqhma.recognition.baselines.fhmm`: fuzzy HMM of Mohamed & Gader (Choquet integrals, Sugeno lambda-measures).
- :mod:`fqhma.recognition.baselines.mhi`: Bobick & Davis motion energy / motion history images with Hu moments.

This module holds what the two HMMs share: per-frame features of the tracks, the k-means codebook
that turns them into discrete symbols, and the left-right initialisation (docs/paper-reading.md
§7).
"""
from __future__ import annotations

import functools

import numpy as np

from fqhma.skeleton import SKELETONS

#: Body-length columns of tracks.parquet whose sum (pixels) scales the hip velocity.
_BODY = ("len_trunk", "len_thigh", "len_shank")


#: ``eval.hmm.sides``: the tracker's side labels, or per frame the more raised arm and thigh first (as the
#: QNT's ``qnt.sides = sorted``).
SIDES = ("tracked", "sorted")


def sort_sides(ang: np.ndarray, vel: np.ndarray, joints) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles and velocities ``(T, J)`` (columns ``joints``) with, per frame, the two arms'
    columns (shoulder, elbow) and separately the two legs' (hip, knee) exchanged when side 2's upper arm
    or thigh is raised further from hanging down (:func:`fqhma.recognition.qnt.second_raised_further`; the second
    side's angles are mirrored, so the columns compare like with like). Ties keep the tracker's order
    (the QNT's :func:`fqhma.recognition.qnt.sorted_sides` breaks them by its per-sequence canonical order). New arrays."""
    from fqhma.recognition.qnt import SIDE_GROUPS, SORT_KEYS, second_raised_further

    ang, vel = np.array(ang, float), np.array(vel, float)
    col = {j: k for k, j in enumerate(joints)}
    for group, (key, down) in zip(SIDE_GROUPS, SORT_KEYS):
        if key not in col or f"{key}2" not in col:
            continue
        swap = second_raised_further(ang[:, col[key]], ang[:, col[f"{key}2"]], down)
        pairs = [(col[a], col[b]) for a, b in group if a in col and b in col]  # (its joints: no landmarks here)
        for a, b in pairs:
            for arr in (ang, vel):
                arr[np.ix_(swap, [a, b])] = arr[np.ix_(swap, [b, a])]
    return ang, vel


def frame_features(tracks, joints=None, lost_frames: str = "keep", sides: str = "tracked") -> dict:
    """Per-frame features of every tracked sequence: ``sequence_id -> (T, D)`` float64, frames in order.

    Per frame: ``cos`` and ``sin`` of every joint angle (circular, so no cut at 0 = 2 pi), every joint
    velocity (rad/frame) and the hip velocity ``tx_vel, ty_vel`` divided by the body length
    ``len_trunk + len_thigh + len_shank`` (1/frame), so that speed (walk, jog, run) is kept and
    image scale is not. ``tracks`` is the tracks table (pandas DataFrame, columns as in
    docs/architecture.md); ``joints`` defaults to those of the ``full`` skeleton present in it.
    ``lost_frames``: ``keep``, or ``drop`` the frames the tracker flagged ``lost`` (it coasts there),
    unless fewer than two of a sequence's frames would remain (:func:`fqhma.recognition.qnt.observed_frames`).
    ``sides``: ``tracked`` (the tracker's labels) or ``sorted`` (:func:`sort_sides`, per frame).
    """
    from fqhma.recognition.qnt import LOST_FRAMES, observed_frames

    if lost_frames not in LOST_FRAMES:
        raise ValueError(f"lost_frames {lost_frames!r} unknown: allowed {', '.join(LOST_FRAMES)}")
    if sides not in SIDES:
        raise ValueError(f"sides {sides!r} unknown: allowed {', '.join(SIDES)}")
    if joints is None:
        joints = [j for j in SKELETONS["full"].joints if j in tracks.columns]
    need = ["sequence_id", "frame", "tx_vel", "ty_vel", *_BODY, *joints, *(f"{j}_vel" for j in joints)]
    missing = [c for c in need if c not in tracks.columns]
    if missing or not joints:
        raise ValueError(f"tracks table lacks columns {missing or ['<joint angles>']}")
    if "run" in tracks.columns and tracks["run"].nunique() > 1:
        raise ValueError("tracks table has several tracker runs: pass one run at a time (frames would interleave)")
    t = tracks.sort_values(["sequence_id", "frame"], kind="stable")
    ang = t[list(joints)].to_numpy(float)
    vel = t[[f"{j}_vel" for j in joints]].to_numpy(float)
    if sides == "sorted":
        ang, vel = sort_sides(ang, vel, joints)
    body = t[list(_BODY)].to_numpy(float).sum(axis=1)
    if np.any(body <= 0):
        raise ValueError("tracks table: non-positive body length (len_trunk + len_thigh + len_shank)")
    hip = t[["tx_vel", "ty_vel"]].to_numpy(float) / body[:, None]
    feats = np.concatenate([np.cos(ang), np.sin(ang), vel, hip], axis=1)
    ids = t["sequence_id"].to_numpy()
    starts = np.flatnonzero(np.r_[True, ids[1:] != ids[:-1]])
    out = {ids[s]: f for s, f in zip(starts, np.split(feats, starts[1:]))}
    if lost_frames == "drop" and "lost" in t.columns:
        lost = dict(zip(ids[starts], np.split(t["lost"].to_numpy(bool), starts[1:])))
        out = {sid: f[observed_frames(lost[sid])] for sid, f in out.items()}
    return out


@functools.lru_cache(maxsize=1)
def _controller():
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()  # scanning the loaded libraries is slow: once per process


def _one_thread():
    return _controller().limit(limits=1)


class Codebook:
    """k-means vector quantiser of standardised frame features (the HMMs' discrete symbols).

    ``size`` codewords (fewer if there are fewer training frames), scikit-learn ``KMeans`` seeded by
    ``seed``; features are z-scored with the training frames' mean and standard deviation. At most
    ``max_fit_frames`` training frames (a seeded random subset) fit the codewords, which keeps the
    50 permutations fast without changing the codebook's meaning.
    """

    def __init__(self, size: int = 16, seed: int = 0, n_init: int = 1, max_fit_frames: int = 3000):
        self.size, self.seed, self.n_init = int(size), int(seed), int(n_init)
        self.max_fit_frames = int(max_fit_frames)

    def fit(self, frames: np.ndarray) -> "Codebook":
        from sklearn.cluster import KMeans

        frames = np.asarray(frames, float)
        self.mean_ = frames.mean(axis=0)
        self.scale_ = np.maximum(frames.std(axis=0), 1e-9)
        z = (frames - self.mean_) / self.scale_
        if len(z) > self.max_fit_frames:
            z = z[np.random.default_rng(self.seed).choice(len(z), self.max_fit_frames, replace=False)]
        k = int(min(self.size, len(z)))
        # one thread: on a few thousand frames OpenMP's start-up costs more than it saves (~4x)
        with _one_thread():
            self.kmeans_ = KMeans(n_clusters=k, n_init=self.n_init, max_iter=100,
                                  random_state=self.seed).fit(z)
        return self

    def encode(self, frames: np.ndarray) -> np.ndarray:
        """Symbol (codeword index, int64) of every frame."""
        z = (np.asarray(frames, float) - self.mean_) / self.scale_
        with _one_thread():
            return self.kmeans_.predict(z).astype(np.int64)

    def encode_all(self, sequences) -> list:
        """Symbols of every sequence of a list of ``(T_i, D)`` arrays (one k-means call)."""
        lengths = np.cumsum([len(x) for x in sequences])[:-1]
        return np.split(self.encode(np.concatenate(list(sequences))), lengths)


def concat(symbol_lists) -> tuple[np.ndarray, np.ndarray]:
    """Concatenated symbols and the ``(n + 1,)`` offsets of the sequences in it."""
    lengths = np.array([len(s) for s in symbol_lists], dtype=np.int64)
    if np.any(lengths < 1):
        raise ValueError("a sequence has no frames")
    offsets = np.r_[0, np.cumsum(lengths)].astype(np.int64)
    return np.concatenate([np.asarray(s, np.int64) for s in symbol_lists]), offsets


def left_right_init(symbol_lists, n_states: int, n_symbols: int, pseudocount: float):
    """Initial ``(pi, A, B)`` of a left-right model (docs/paper-reading.md §7).

    ``pi = [1, 0, ...]``; ``A`` upper bidiagonal with the stay probability ``1 - 1/d`` for the mean
    state duration ``d = mean(T) / n_states`` (the last state absorbs); ``B`` from the uniform
    segmentation of every training sequence into ``n_states`` equal parts, plus ``pseudocount``.
    Deterministic, so the HMM and the FHMM start from the same model.
    """
    pi = np.zeros(n_states)
    pi[0] = 1.0
    mean_t = float(np.mean([len(s) for s in symbol_lists]))
    stay = 1.0 - 1.0 / max(mean_t / n_states, 1.0 + 1e-9)
    stay = min(max(stay, 0.05), 0.95)
    A = np.zeros((n_states, n_states))
    idx = np.arange(n_states - 1)
    A[idx, idx] = stay
    A[idx, idx + 1] = 1.0 - stay
    A[-1, -1] = 1.0
    B = np.full((n_states, n_symbols), float(pseudocount))
    for s in symbol_lists:
        s = np.asarray(s, np.int64)
        seg = np.minimum((np.arange(len(s)) * n_states) // len(s), n_states - 1)
        np.add.at(B, (seg, s), 1.0)
    B /= B.sum(axis=1, keepdims=True)
    return pi, A, B
