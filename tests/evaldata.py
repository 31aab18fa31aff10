"""Hand-made evaluation inputs (qnt.parquet, tracks.parquet, silhouettes/) in the formats of
docs/architecture.md, with class-dependent motion so recognisers have something to learn.

Used by tests/stages/test_stage_evaluate.py and benchmarks/bench_evaluate.py only."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow as pa

from fqhma.io import write_npz, write_parquet
from fqhma.skeleton import SKELETONS

JOINTS = SKELETONS["full"].joints
ACTIVITIES = ("walk", "jog", "run", "wave1", "bend", "jack", "jump", "wave2")


def _angles(activity, T, rng, phase):
    """(T, J) joint angles in radians: each activity its own cadence and amplitude pattern."""
    k = ACTIVITIES.index(activity)
    freq = (0.08 + 0.03 * k) * rng.uniform(0.9, 1.1)
    amp = np.linspace(0.2, 0.6, len(JOINTS))[::(1 if k % 2 == 0 else -1)] * (1 + 0.25 * k)
    t = np.arange(T)[:, None]
    base = np.array([np.pi, np.pi / 2, np.pi, np.pi, np.pi, np.pi / 2, np.pi, np.pi, np.pi])
    return np.mod(base + amp * np.sin(2 * np.pi * freq * t + phase + 0.5 * np.arange(len(JOINTS)))
                  + rng.normal(0, 0.03, (T, len(JOINTS))), 2 * np.pi), k


def make_inputs(root, subjects=5, activities=ACTIVITIES[:3], environments=("A",), repetitions=1,
                frames=30, m=8, seed=0, size=(24, 32)) -> list[dict]:
    """Write ``root/data/{qnt.parquet, tracks.parquet, silhouettes/}``; return the sequence rows."""
    rng = np.random.default_rng(seed)
    data = Path(root) / "data"
    seqs, track_rows = [], []
    sil = data / "silhouettes"
    for s in range(subjects):
        for a in activities:
            for e in environments:
                for rep in range(repetitions):
                    sid = f"p{s:02d}_{a}_{e}_{rep}"
                    T = int(frames + rng.integers(-5, 6))
                    ang, k = _angles(a, T, rng, rng.uniform(0, 2 * np.pi))
                    vel = np.diff(ang, axis=0, prepend=ang[:1])
                    speed = 1.0 + 0.8 * k
                    row = dict(sequence_id=sid, subject=f"p{s:02d}", activity=a, environment=e,
                               repetition=rep, n_frames=T, height=size[0], width=size[1], fps=25.0)
                    seqs.append(row)
                    cols = {"sequence_id": [sid] * T, "subject": [row["subject"]] * T, "activity": [a] * T,
                            "environment": [e] * T, "frame": np.arange(T, dtype=np.int32),
                            "tx_vel": np.full(T, speed) + rng.normal(0, 0.1, T), "ty_vel": rng.normal(0, 0.1, T),
                            "len_trunk": np.full(T, 20.0), "len_thigh": np.full(T, 16.0), "len_shank": np.full(T, 18.0)}
                    for j, name in enumerate(JOINTS):
                        cols[name] = ang[:, j]
                        cols[f"{name}_vel"] = vel[:, j]
                    track_rows.append(cols)
                    # silhouettes: a box whose width and position oscillate with the class's cadence
                    H, W = size
                    masks = np.zeros((T, H, W), bool)
                    for t in range(T):
                        w = 3 + int(2 + 2 * np.sin(ang[t, 3]) * (k + 1))
                        x0 = int(W / 2 + (k + 1) * 2 * np.sin(0.3 * t)) % (W - w - 1)
                        masks[t, 4:H - 2 - (k % 3), x0:x0 + w] = True
                        if k == 3:
                            masks[t, 2:6, x0 + w: min(W, x0 + w + 2 + int(3 * abs(np.sin(0.4 * t))))] = True
                    write_npz(sil / f"{sid}.npz", masks=np.packbits(masks, axis=-1),
                              shape=np.array(masks.shape, np.int64))
                    # QNT: class pattern on m frames of F = 5 features, plus subject noise
                    q = np.linspace(0, 1, m)[:, None] * (k + 1) / 4 + 0.1 * np.arange(5)
                    q = np.clip(q + rng.normal(0, 0.05, q.shape), 0, 1).astype(np.float32)
                    row["qnt"] = q.ravel().tolist()
    meta = {"sequence_id": pa.string(), "subject": pa.string(), "activity": pa.string(),
            "environment": pa.string()}
    qschema = pa.schema([*(pa.field(n, t) for n, t in meta.items()), pa.field("n_frames", pa.int32()),
                         pa.field("qnt", pa.list_(pa.float32()))],
                        metadata={"m": str(m), "features": json.dumps([f"f{i}" for i in range(5)]),
                                  "normalization": "resample"})
    write_parquet(data / "qnt.parquet", pa.Table.from_pylist(
        [{k: r[k] for k in ("sequence_id", "subject", "activity", "environment", "n_frames", "qnt")}
         for r in seqs], schema=qschema))
    tracks = {k: np.concatenate([np.asarray(r[k]) for r in track_rows]) for k in track_rows[0]}
    write_parquet(data / "tracks.parquet", pa.table(tracks))
    idx = [{k: v for k, v in r.items() if k != "qnt"} for r in seqs]
    write_parquet(sil / "index.parquet", pa.Table.from_pylist(idx))
    return seqs


class NearestTemplate:
    """Trivial nearest-neighbour recogniser on flattened arrays (tests only, QNT stand-in)."""

    def fit(self, X, y):
        self.X_, self.y_ = np.asarray(X, float).reshape(len(X), -1), np.asarray(y).astype(str)
        self.classes_ = np.unique(self.y_)
        return self

    def decision_function(self, X):
        d = np.linalg.norm(np.asarray(X, float).reshape(len(X), -1)[:, None] - self.X_[None], axis=2)
        return np.stack([-d[:, self.y_ == c].min(axis=1) for c in self.classes_], axis=1)

    def predict(self, X):
        return self.classes_[np.argmax(self.decision_function(X), axis=1)]
