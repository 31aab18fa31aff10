"""fqhma.evaluation.accuracy: tracking errors against ground truth, with left/right side matching."""
from __future__ import annotations

import numpy as np
import pytest

from fqhma import skeleton as sk
from fqhma.evaluation.accuracy import align_sides, tracking_errors
from fqhma.skeleton import mirror_angle
from tests.tracking.test_tracking import walk  # noqa: F401  (fixture)


def test_tracking_errors_oracles(walk):
    _, truth = walk
    e = tracking_errors(truth, truth, "full")
    assert all(v == pytest.approx(0, abs=1e-9) for v in e["angle_error_deg"].values())
    assert e["landmark_error_px"] == pytest.approx(0, abs=1e-9)
    off = truth.copy()
    off["hip"] = sk.wrap(off["hip"] + 0.1)
    off["knee"] = sk.wrap(off["knee"] - 6.2)  # circular: -6.2 rad is +0.083 rad
    e = tracking_errors(truth, off, "full")
    assert e["angle_error_deg"]["hip"] == pytest.approx(np.degrees(0.1))
    assert e["angle_error_deg"]["knee"] == pytest.approx(np.degrees(2 * np.pi - 6.2))
    rom = np.degrees(truth.hip.max() - truth.hip.min())
    assert e["angle_error_pct_rom"]["hip"] == pytest.approx(100 * np.degrees(0.1) / rom)
    # the same body with its legs labelled the other way round: zero error once sides are matched
    sw = truth.copy()
    for a, b in (("hip", "hip2"), ("knee", "knee2")):
        sw[a], sw[b] = sk.mirror_angle(b, truth[b]), sk.mirror_angle(a, truth[a])
    for a, b in (("K", "K2"), ("A", "A2")):
        for c in "xy":
            sw[f"{a}_{c}"], sw[f"{b}_{c}"] = truth[f"{b}_{c}"], truth[f"{a}_{c}"]
    e = tracking_errors(truth, sw, "full")
    assert e["angle_error_deg"]["hip"] == pytest.approx(0, abs=1e-9)
    assert e["landmark_error_px"] == pytest.approx(0, abs=1e-9)
    assert e["strict"]["angle_error_deg"]["hip"] > 10
    half = tracking_errors(truth, truth[["sequence_id", "frame", *sk.get_skeleton("half").joints,
                                            *[f"{L}_{c}" for L in "SEWKA" for c in "xy"]]], "half")
    assert set(half["angle_error_deg"]) == set(sk.get_skeleton("half").joints)
    with pytest.raises(ValueError, match="lack"):
        tracking_errors(truth, truth.drop(columns="hip"), "full")


def test_align_sides_undoes_a_left_right_swap():
    """Tracks that follow the truth with legs (and arms) relabelled give zero error once sides are matched,
    and large strict errors; the relabelled truth describes the same segment directions (forward kinematics)."""
    from tests.stages.test_stage_quantize import make_tracks

    truth = make_tracks(n_per_class=1, n_frames=30, skeleton="full", noise=0.0)
    for j in ("hip2", "knee2", "shoulder2", "elbow2"):  # make the two sides differ
        truth[j] = sk.wrap(truth[j] + 0.4)
    tracks = truth.copy()
    for a, b in (("hip", "hip2"), ("knee", "knee2"), ("shoulder", "shoulder2"), ("elbow", "elbow2")):
        tracks[a], tracks[b] = mirror_angle(b, truth[b]), mirror_angle(a, truth[a])
    for a, b in (("K", "K2"), ("A", "A2"), ("E", "E2"), ("W", "W2")):
        for c in "xy":
            tracks[f"{a}_{c}"], tracks[f"{b}_{c}"] = truth[f"{b}_{c}"], truth[f"{a}_{c}"]
    aligned = align_sides(truth, tracks, "full")
    for j in ("hip", "knee2", "shoulder", "elbow2"):
        np.testing.assert_allclose(sk.angle_difference(aligned[j], tracks[j]), 0.0, atol=1e-9)
    err = tracking_errors(truth, tracks, "full")
    assert max(err["angle_error_deg"].values()) < 1e-6 and err["landmark_error_px"] < 1e-6
    assert err["strict"]["angle_error_deg"]["hip"] > 1.0
    # mirrored angles give the same segment directions
    d_t = sk.segment_directions({j: truth[j].to_numpy() for j in sk.get_skeleton("full").joints})
    d_a = sk.segment_directions({j: aligned[j].to_numpy() for j in sk.get_skeleton("full").joints})
    np.testing.assert_allclose(sk.angle_difference(d_a["thigh"], d_t["thigh2"]), 0.0, atol=1e-9)


def test_per_environment_metrics_and_silhouette_agreement(tmp_path):
    """Two environments: perfect tracks in one, a knee offset in the other; the extraction's IoU
    counted directly on masks written to disk."""
    import pandas as pd
    import pyarrow as pa
    import pyarrow.parquet as pq

    from fqhma.evaluation.accuracy import per_environment, silhouette_agreement
    from fqhma.fuzzy.circle import UnitCircle
    from fqhma.io import save_masks
    from tests.stages.test_stage_quantize import make_tracks

    truth = make_tracks(n_per_class=1, noise=0.0)
    seqs = sorted(truth["sequence_id"].unique())
    env_of = {s: ("A" if i % 2 else "wild") for i, s in enumerate(seqs)}
    truth["environment"] = truth["sequence_id"].map(env_of)
    truth["visible"] = np.where(truth["environment"] == "wild", 0.5, 1.0)
    tracks = truth.copy()
    off = tracks["environment"] == "wild"
    tracks.loc[off, "knee"] = sk.wrap(tracks.loc[off, "knee"] + 0.2)
    # masks: the truth a 4x4 square, the extraction its 4x2 half in the wild sequences
    (tmp_path / "sil").mkdir()
    (tmp_path / "root" / "masks").mkdir(parents=True)
    rows = []
    for s in seqs:
        T = int((truth["sequence_id"] == s).sum())
        want = np.zeros((T, 8, 8), bool)
        want[:, 2:6, 2:6] = True
        got = want.copy()
        if env_of[s] == "wild":
            got[:, :, 4:] = False
        save_masks(tmp_path / "root" / "masks" / f"{s}.npz", want)
        save_masks(tmp_path / "sil" / f"{s}.npz", got)
        rows.append({"sequence_id": s, "environment": env_of[s], "start_frame": 0, "masks": f"masks/{s}.npz"})
    df = pd.DataFrame(rows)
    pq.write_table(pa.Table.from_pandas(df.drop(columns="masks"), preserve_index=False), tmp_path / "sil" / "index.parquet")
    pq.write_table(pa.Table.from_pandas(df, preserve_index=False), tmp_path / "root" / "index.parquet")
    sil = silhouette_agreement(tmp_path / "sil", tmp_path / "root")
    assert set(sil.groupby("environment")["iou"].mean().round(9).items()) == {("A", 1.0), ("wild", 0.5)}
    out = per_environment(truth, tracks, "full", UnitCircle(), sil)
    assert out["env.A.knee.mae_deg"] == pytest.approx(0, abs=1e-9)
    assert out["env.wild.knee.mae_deg"] == pytest.approx(np.degrees(0.2))
    assert out["env.wild.hip.mae_deg"] == pytest.approx(0, abs=1e-9)
    assert out["env.wild.silhouette_iou"] == pytest.approx(0.5) and out["env.A.silhouette_iou"] == 1.0
    assert out["env.wild.partial_pct"] == 100.0 and out["env.A.partial_pct"] == 0.0
    assert out["env.A.n_sequences"] + out["env.wild.n_sequences"] == len(seqs)


def test_view_report_counts_what_each_frame_shows(tmp_path):
    """Two sequences, their frames empty, cut by the border or whole, and lost flags: the report's
    percentages against counts made by hand."""
    import pandas as pd
    import pyarrow as pa
    import pyarrow.parquet as pq

    from fqhma.evaluation.accuracy import view_frames, view_report
    from fqhma.io import save_masks

    m = np.zeros((4, 20, 30), bool)
    m[1, 5:10, 5:10] = True     # whole
    m[2, 5:10, 0:4] = True      # touches the left border
    m[3, 15:20, 10:12] = True   # touches the bottom
    n = np.zeros((2, 20, 30), bool)
    n[:, 3:8, 10:15] = True     # whole, both frames
    save_masks(tmp_path / "a.npz", m)
    save_masks(tmp_path / "b.npz", n)
    pq.write_table(pa.table({"sequence_id": ["a", "b"], "activity": ["walk", "run"], "environment": ["d1", "d2"]}),
                   tmp_path / "index.parquet")
    views = view_frames(tmp_path)
    assert views["empty"].tolist() == [True, False, False, False, False, False]
    assert views["edge"].tolist() == [False, False, True, True, False, False]
    tracks = pd.DataFrame({"sequence_id": ["a"] * 4 + ["b"] * 2, "frame": [0, 1, 2, 3, 0, 1],
                           "iou": [0.0, 0.8, 0.4, 0.6, 0.9, 0.7], "lost": [True, False, True, False, True, False]})
    r = view_report(tracks, views)
    assert r["view.empty_pct"] == pytest.approx(100 / 6)
    assert r["view.edge_pct"] == pytest.approx(200 / 6)
    assert r["view.lost_pct"] == pytest.approx(50.0)
    assert r["view.lost_whole_pct"] == pytest.approx(100 / 3)   # frames a1, b0, b1: b0 lost
    assert r["view.mean_iou"] == pytest.approx(np.mean([0.8, 0.4, 0.6, 0.9, 0.7]))
    assert r["view.mean_iou_whole"] == pytest.approx(np.mean([0.8, 0.9, 0.7]))   # a1, b0, b1
    assert r["activity.walk.view.lost_whole_pct"] == 0.0 and r["env.d2.view.lost_whole_pct"] == 50.0
    assert r["activity.walk.view.mean_iou"] == pytest.approx(0.6)
