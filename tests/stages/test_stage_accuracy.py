"""The accuracy stage (Table II) on a truth table and a perturbed copy of it as the tracks."""
from __future__ import annotations

import json

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from omegaconf import OmegaConf

from fqhma import skeleton as sk
from fqhma.fuzzy.circle import joint_ranges
from tests.stages.test_stage_quantize import make_tracks


def _cfg(root="data/synthetic"):
    return OmegaConf.create({"circle": {"r": 16, "s": 12, "kappa0": 5.0, "orientation_offset": 0.0}, "dataset": {"root": root},
                             "tracking": {"skeleton": "full", "particles": 400}})


def _perturb(truth, knee_offset):
    t = truth.copy()
    t["knee"] = sk.wrap(t["knee"] + knee_offset)
    ang = {j: t[j].to_numpy() for j in sk.get_skeleton("full").joints}
    L = {k: t[f"len_{k}"].to_numpy() for k in ("trunk", "upper_arm", "forearm", "thigh", "shank")}
    pts = sk.forward(ang, L)
    for lm in sk.get_skeleton("full").landmarks:
        img = sk.to_image(pts[lm], t["tx"], t["ty"])
        t[f"{lm}_x"], t[f"{lm}_y"] = img[:, 0], img[:, 1]
    return t


def test_accuracy_metrics(tmp_path, monkeypatch):
    from stages import accuracy

    monkeypatch.chdir(tmp_path)
    truth = make_tracks(n_per_class=1, noise=0.0)
    (tmp_path / "data/synthetic").mkdir(parents=True)
    pq.write_table(pa.Table.from_pandas(truth.drop(columns=["ess", "iou", "lost"]), preserve_index=False),
                   "data/synthetic/truth.parquet")
    tracks = _perturb(truth, 0.1)
    pq.write_table(pa.Table.from_pandas(tracks.sample(frac=1, random_state=1), preserve_index=False),
                   "data/tracks.parquet")
    accuracy.run(_cfg())
    q = json.loads((tmp_path / "metrics/quantization.json").read_text())
    t = json.loads((tmp_path / "metrics/tracking.json").read_text())
    assert q["hip.before_pct"] == pytest.approx(0, abs=1e-9) and q["hip.after_pct"] == 0
    assert q["knee.before_pct"] == pytest.approx(100 * 0.1 / joint_ranges("full")["knee"])
    assert t["knee.mae_deg"] == pytest.approx(np.degrees(0.1))
    # oracle for "after": states by the crossings, counted directly
    edges = np.radians([20.84, 43.58, 66.32, 89.05, 111.79, 134.53, 157.26, 180.00, 202.74, 225.47, 248.21,
                        270.95, 293.68, 316.42, 339.16])
    expect = 100 * np.mean(np.digitize(truth["knee"], edges) != np.digitize(sk.wrap(truth["knee"] + 0.1), edges))
    assert q["knee.after_pct"] == pytest.approx(expect, abs=1.0)
    assert q["knee.after_far_pct"] == 0  # 0.1 rad never jumps two states
    assert q["paper.N800.hip.before_pct"] == 6.5 and q["paper.N2000.knee.before_pct"] == 7.5
    assert t["S.error_px"] == pytest.approx(0, abs=1e-9) and t["A.error_px"] > 0  # the knee moves the ankle
    assert q["K.translation_after_pct"] == 0 and q["n_frames"] == len(truth)
    first = sorted(truth.sequence_id)[0]
    row = tracks[(tracks.sequence_id == first) & (tracks.frame == 12)].iloc[0]
    assert q["table_i.sequence_id"] == first
    assert q["table_i.shoulder.t13.degrees"] == pytest.approx(np.degrees(row.shoulder))
    assert q["table_i.shoulder.t13.state"] == 1 + np.digitize(np.degrees(row.shoulder), np.degrees(edges))


def test_accuracy_without_ground_truth(tmp_path, monkeypatch):
    from stages import accuracy

    monkeypatch.chdir(tmp_path)
    (tmp_path / "data").mkdir()
    pq.write_table(pa.Table.from_pandas(make_tracks(n_per_class=1), preserve_index=False), "data/tracks.parquet")
    accuracy.run(_cfg(root="data/weizmann"))
    assert json.loads((tmp_path / "metrics/quantization.json").read_text())["ground_truth"] is False
