"""The track stage end to end: silhouettes on disk -> data/tracks.parquet, any n_jobs, bad config."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from omegaconf import OmegaConf

from fqhma.config import ConfigError
from fqhma.tracking import seeds
from stages import track
from stages.compose import composed
from tests.tracking.test_tracking import walk_truth

SMALL = ["tracking.particles=60", "tracking.runs=1", "tracking.init.samples=200", "tracking.init.rounds=1",
         "tracking.init.sweeps=1", "tracking.init.grid=6"]


def _silhouettes(root, n_seq=3, T=10):
    d = root / "data" / "silhouettes"
    d.mkdir(parents=True)
    masks, _ = walk_truth(T + n_seq)
    rows = []
    for i in range(n_seq):
        m = masks[i:i + T]
        sid = f"s{i}_walk_A_1"
        np.savez_compressed(d / f"{sid}.npz", masks=np.packbits(m, axis=-1), shape=np.array(m.shape))
        rows.append(dict(sequence_id=sid, subject=f"s{i}", activity="walk", environment="A",
                         repetition=1, n_frames=T, height=m.shape[1], width=m.shape[2], fps=25.0))
    pd.DataFrame(rows).astype({"repetition": "int32", "n_frames": "int32", "height": "int32",
                               "width": "int32"}).to_parquet(d / "index.parquet")
    return rows


def _cfg(*overrides):
    return OmegaConf.create(composed([*SMALL, *overrides]))


def test_track_stage_same_for_any_n_jobs(tmp_path, monkeypatch):
    rows = _silhouettes(tmp_path)
    monkeypatch.chdir(tmp_path)
    track.run(_cfg("compute.n_jobs=1"))
    one = pq.read_table("data/tracks.parquet")
    track.run(_cfg("compute.n_jobs=2"))
    two = pq.read_table("data/tracks.parquet")
    assert one.equals(two)
    df = one.to_pandas()
    assert len(df) == sum(r["n_frames"] for r in rows)
    assert list(df.columns[:4]) == ["sequence_id", "subject", "activity", "environment"]
    assert not df.isna().any().any()
    assert {b"units", b"angle_convention", b"skeleton"} <= set(one.schema.metadata)
    # per-sequence seeds: the same silhouettes under another id track differently
    assert seeds.sequence_seed(0, "a").entropy != seeds.sequence_seed(0, "b").entropy


def test_track_stage_half_skeleton(tmp_path, monkeypatch):
    _silhouettes(tmp_path, n_seq=1, T=6)
    monkeypatch.chdir(tmp_path)
    track.run(_cfg("compute.n_jobs=1", "tracking.skeleton=half"))
    df = pd.read_parquet("data/tracks.parquet")
    assert "hip" in df and "hip2" not in df and "K2_x" not in df


@pytest.mark.parametrize("override,key", [
    ("tracking.particles=0", "tracking.particles"),
    ("compute.n_jobs=0", "compute.n_jobs"),
    ("compute.executor=ray", "compute.executor"),
    ("compute.address=tcp://h:8786", "compute.address"),
    ("tracking.runs=0", "tracking.runs"),
    ("tracking.skeleton=quarter", "tracking.skeleton"),
    ("tracking.noise.angle=-0.1", "tracking.noise.angle"),
    ("tracking.likelihood.edge_clip=0", "tracking.likelihood.edge_clip"),
    ("tracking.likelihood.edge_clip=2000", "tracking.likelihood.edge_clip"),
    ("tracking.estimate=median", "tracking.estimate"),
    ("++tracking.init.facing=up", "facing"),
    ("tracking.init.facing_travel=-1", "tracking.init.facing_travel"),
    ("tracking.init.start=last", "tracking.init.start"),
    ("tracking.init.height=tallest", "tracking.init.height"),
    ("tracking.init.height_percentile=101", "tracking.init.height_percentile"),
    ("tracking.init.head_width=1", "tracking.init.head_width"),
    ("tracking.prior.shoulder_tilt=-1", "tracking.prior.shoulder_tilt"),
    ("tracking.prior.arm_exclusion=-0.5", "tracking.prior.arm_exclusion"),
    ("tracking.prior.arm_exclusion_scope=moving", "tracking.prior.arm_exclusion_scope"),
    ("tracking.shoulder_stop=down", "tracking.shoulder_stop"),
    ("tracking.smooth_wrap=circular", "tracking.smooth_wrap"),
    ("tracking.arm_proposals=1", "tracking.arm_proposals"),
    ("tracking.leg_proposals=yes", "tracking.leg_proposals"),
    ("tracking.root_proposals=0", "tracking.root_proposals"),
])
def test_track_stage_rejects_bad_config_before_work(tmp_path, monkeypatch, override, key):
    monkeypatch.chdir(tmp_path)  # no silhouettes at all: the config must fail first
    with pytest.raises(ConfigError, match=key):
        track.run(_cfg(override))


def test_track_stage_reports_missing_input(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(FileNotFoundError, match="index.parquet"):
        track.run(_cfg())


def test_track_stage_runs(tmp_path, monkeypatch):
    """tracking.runs: run 0 is the one-run track; the other runs have seeds of their own."""
    _silhouettes(tmp_path, n_seq=2, T=8)
    monkeypatch.chdir(tmp_path)
    track.run(_cfg("compute.n_jobs=1"))
    one = pd.read_parquet("data/tracks.parquet")
    track.run(_cfg("compute.n_jobs=2", "tracking.runs=3"))
    three = pd.read_parquet("data/tracks.parquet")
    assert (one["run"] == 0).all() and sorted(three["run"].unique()) == [0, 1, 2]
    assert len(three) == 3 * len(one)
    first = three[three["run"] == 0].reset_index(drop=True)
    pd.testing.assert_frame_equal(first, one)
    poses = [three[three["run"] == r]["hip"].to_numpy() for r in range(3)]
    assert not np.array_equal(poses[0], poses[1]) and not np.array_equal(poses[1], poses[2])
    assert len({str(seeds.run_seed(0, "a", r).entropy) for r in range(3)}) == 3
    assert seeds.run_seed(0, "a", 0).entropy == seeds.sequence_seed(0, "a").entropy
