"""The quantize and qnt stages end to end on a track table built from fqhma.skeleton.forward."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from omegaconf import OmegaConf

from fqhma import skeleton as sk
from fqhma.fuzzy.circle import UnitCircle, chain_length

#: Activities of the toy gait generator: (frequency in cycles/frame, hip and knee swing (rad), arm
#: swing (rad), hip speed (leg lengths/frame)).
ACTIVITIES = {"walk": (1 / 24, 0.45, 0.35, 0.05), "run": (1 / 15, 0.8, 0.9, 0.16),
              "wave": (1 / 20, 0.02, 1.4, 0.0)}


def make_tracks(n_per_class=3, n_frames=40, skeleton="full", seed=0, noise=0.02) -> pd.DataFrame:
    """A track table (docs/architecture.md) of toy periodic motions, poses put through skeleton.forward."""
    rng = np.random.default_rng(seed)
    skel = sk.get_skeleton(skeleton)
    rows = []
    for act, (f, leg, arm, speed) in ACTIVITIES.items():
        for rep in range(n_per_class):
            T = n_frames + int(rng.integers(-8, 9))
            t = np.arange(T)
            ph = 2 * np.pi * (f * (1 + 0.05 * rng.standard_normal()) * t + rng.uniform())
            height = rng.uniform(80, 120)
            L = sk.segment_lengths(np.full(T, height))
            ang = {"trunk": np.pi + 0.05 * np.sin(2 * ph), "shoulder": np.pi / 2 + arm * np.sin(ph) + (arm if act == "wave" else 0),
                   "elbow": np.pi - 0.2 - 0.2 * np.sin(ph), "hip": np.pi + leg * np.sin(ph),
                   "knee": np.pi - 0.3 * leg * (1 + np.sin(ph + 1.0))}
            if skeleton == "full":
                ang.update({"shoulder2": np.pi / 2 + arm * np.sin(ph + (0 if act == "wave" else np.pi)) + (arm if act == "wave" else 0),
                            "elbow2": ang["elbow"], "hip2": np.pi + leg * np.sin(ph + np.pi),
                            "knee2": np.pi - 0.3 * leg * (1 + np.sin(ph + np.pi + 1.0))})
            ang = {k: sk.wrap(v + noise * rng.standard_normal(T)) for k, v in ang.items()}
            tx = 30 + speed * height * 0.53 * t
            ty = 70.0 - (3.0 if act == "run" else 0.0) * np.abs(np.sin(ph))  # a runner bounces
            pts = sk.forward(ang, L)
            d = {"sequence_id": f"{act}_{rep:02d}", "subject": f"p{rep}", "activity": act,
                 "environment": "A", "frame": t.astype(np.int32), "tx": tx, "ty": ty,
                 "tx_vel": np.gradient(tx), "ty_vel": np.gradient(ty)}
            for j in skel.joints:
                d[j] = ang[j]
                d[f"{j}_vel"] = np.gradient(np.unwrap(ang[j]))
            for k, v in L.items():
                d[f"len_{k}"] = v
            for lm in tuple(skel.landmarks) + ("H", "Hd"):
                img = sk.to_image(pts[lm], tx, ty)
                d[f"{lm}_x"], d[f"{lm}_y"] = img[:, 0], img[:, 1]
            d.update(ess=np.full(T, 100.0), log_likelihood=np.zeros(T), iou=np.full(T, 0.8),
                     lost=(t % 7) == 3)  # some frames flagged lost: carried into the states
            rows.append(pd.DataFrame(d))
    return pd.concat(rows, ignore_index=True)


def _write_cfg(path, **over):
    cfg = {"tracking": {"skeleton": "full"}, "circle": {"r": 16, "s": 12, "kappa0": 5.0, "orientation_offset": 0.5},
           "qnt": {"m": 24, "normalization": "resample", "translation": "tracked", "sides": "tracked", "lost_frames": "drop", "orientation_distance": "circular", "velocity": True, "angular_velocity_mode": "frame",
                   "angular_velocity_scale": 0.3,
                   "hip_speed_scale": 0.25, "velocity_weight": 1.0, "arm_velocity_weight": None, "hip_speed_weight": 1.0,
                   "symmetry_weight": 0.0, "symmetry_joints": ["shoulder", "elbow", "hip", "knee"], "trunk_weight": 1.0, "arm_weight": 1.0,
                   "hip_vertical_weight": 1.0, "hip_vertical_scale": 0.05, "asymmetry_weight": 1.0,
                   "asymmetry_joints": ["knee"], "asymmetry_scale": 1.0}}
    c = OmegaConf.create(cfg)
    for k, v in over.items():
        OmegaConf.update(c, k, v)
    return c


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "data").mkdir()
    return tmp_path


@pytest.mark.parametrize("skeleton", ["half", "full"])
def test_quantize_then_qnt_end_to_end(workdir, skeleton):
    from stages import qnt as qnt_stage
    from stages import quantize

    tracks = make_tracks(skeleton=skeleton)
    # the half skeleton's table may still carry the full set of columns: only its own are read
    pq.write_table(pa.Table.from_pandas(tracks, preserve_index=False), "data/tracks.parquet")
    cfg = _write_cfg(workdir, **{"tracking.skeleton": skeleton})
    quantize.run(cfg)
    t = pq.read_table("data/states.parquet")
    md = {k.decode(): v.decode() for k, v in t.schema.metadata.items()}
    assert (md["r"], md["s"], md["skeleton"]) == ("16", "12", skeleton)
    assert float(md["kappa0"]) == 5.0 and "units" in md
    st = t.to_pandas()
    skel = sk.get_skeleton(skeleton)
    P = skel.n_joints + len(skel.landmarks)
    assert len(st) == len(tracks) * P
    assert set(st["component"]) == {"orientation", "translation"}
    assert not st.isna().any().any()
    flags = st.drop_duplicates(["sequence_id", "frame"]).merge(tracks, on=["sequence_id", "frame"],
                                                               suffixes=("", "_track"))
    assert flags["lost"].any() and (flags["lost"] == flags["lost_track"]).all()
    o = st[st.component == "orientation"]
    assert o["state"].between(1, 16).all() and st[st.component == "translation"]["state"].between(1, 12).all()
    # independent check of one orientation and one translation row against the track table
    row = tracks.iloc[7]
    sel = st[(st.sequence_id == row.sequence_id) & (st.frame == row.frame)]
    hip = sel[sel.part == "hip"].iloc[0]
    assert hip.value == pytest.approx(row.hip)
    shift = 0.5 * 6 / 95  # half a state spacing (kappa0 + 1) alpha, alpha = 1/95 for r=16, kappa0=5
    assert hip.normalized == pytest.approx((row.hip / (2 * np.pi) + shift) % 1.0)
    crossings_deg = np.array([20.84, 43.58, 66.32, 89.05, 111.79, 134.53, 157.26, 180.00, 202.74, 225.47,
                              248.21, 270.95, 293.68, 316.42, 339.16])
    assert hip.state == 1 + np.sum(crossings_deg < (np.degrees(row.hip) + 360 * shift) % 360)
    assert float(md["orientation_offset"]) == 0.5
    a = sel[sel.part == "A"].iloc[0]
    leg = row.len_thigh + row.len_shank
    dist = np.hypot(row.A_x - row.H_x, row.A_y - row.H_y)
    assert a.value == pytest.approx(dist) and a.normalized == pytest.approx(min(dist / leg, 1.0))
    assert 0.5 <= a.membership <= 1.0

    qnt_stage.run(cfg)
    from fqhma.recognition.qnt import QNTClassifier, read_qnt

    X, ids, info = read_qnt("data/qnt.parquet")
    full = skeleton == "full"  # + hip speed, vertical speed (+ the knees' asymmetry: both sides)
    # the orientation states as points of a circle: two columns each (qnt.orientation_distance = circular)
    assert X.shape == (tracks.sequence_id.nunique(), 24, P + skel.n_joints + skel.n_joints + 2 + full)
    assert info["orientation_distance"] == "circular"
    assert info["features"][:2] == [f"{skel.joints[0]}.orientation.cos", f"{skel.joints[0]}.orientation.sin"]
    assert info["normalization"] == "resample" and len(info["features"]) == X.shape[2]
    assert info["features"][-2 - full:] == ["hip.speed", "hip.vertical_speed"] + ["knee.asymmetry"] * full
    assert info["velocity_features"]["hip_vertical_weight"] == 1.0
    assert (info["asymmetry_weight"], info["asymmetry_joints"], info["asymmetry_scale"]) == (1.0, ["knee"], 1.0)
    assert list(ids.columns) == ["sequence_id", "subject", "activity", "environment", "run", "n_frames"]
    n_frames = (~tracks["lost"]).groupby(tracks["sequence_id"]).sum()  # qnt.lost_frames = drop
    assert (ids.set_index("sequence_id")["n_frames"] == n_frames.loc[ids.sequence_id]).all()
    # circular shifts align the random phases: leave-one-out recognition of the toy activities is perfect
    qnt_stage.run(_write_cfg(workdir, **{"tracking.skeleton": skeleton, "qnt.normalization": "shift",
                                         "qnt.angular_velocity_mode": "mean"}))
    X, ids, info = read_qnt("data/qnt.parquet")
    assert info["normalization"] == "shift"
    y = ids["activity"].to_numpy()
    correct = 0
    for i in range(len(y)):
        tr = np.arange(len(y)) != i
        correct += QNTClassifier.from_info(info).fit(X[tr], y[tr]).predict(X[i:i + 1])[0] == y[i]
    assert correct == len(y)

    # landmarks from fuzzy qualitative kinematics: the knee, one segment from the hip, has a fixed state
    qnt_stage.run(_write_cfg(workdir, **{"tracking.skeleton": skeleton, "qnt.translation": "kinematics"}))
    X, ids, info = read_qnt("data/qnt.parquet")
    k = info["features"].index("K.translation")
    assert info["translation"] == "kinematics" and np.unique(X[:, :, k]).size == 1


@pytest.mark.parametrize("key,value", [("circle.r", 1), ("circle.s", 1.5), ("circle.kappa0", 0),
                                       ("circle.orientation_offset", 1.0),
                                       ("tracking.skeleton", "both")])
def test_quantize_rejects_bad_config_before_work(workdir, key, value):
    from stages import quantize
    from stages._common import ConfigError

    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        quantize.run(_write_cfg(workdir, **{key: value}))  # no tracks file: the config fails first


@pytest.mark.parametrize("key,value", [("qnt.m", 1), ("qnt.normalization", "dtw"), ("qnt.velocity", "yes"),
                                       ("qnt.angular_velocity_mode", "max"), ("qnt.velocity_weight", -1),
                                       ("qnt.translation", "fuzzy"), ("qnt.lost_frames", "skip"), ("qnt.orientation_distance", "chord"),
                                       ("qnt.arm_velocity_weight", -0.5), ("qnt.symmetry_weight", -1.0),
                                       ("qnt.symmetry_joints", ["hip", "toe"]), ("qnt.symmetry_joints", []),
                                       ("qnt.symmetry_joints", "hip"), ("qnt.trunk_weight", -2.0), ("qnt.arm_weight", -1),
                                       ("qnt.hip_speed_scale", 0), ("qnt.hip_vertical_weight", -1),
                                       ("qnt.hip_vertical_scale", 0), ("qnt.hip_vertical_scale", "fast"),
                                       ("qnt.hip_vertical_scale", float("inf")), ("qnt.arm_weight", float("nan")),
                                       ("qnt.asymmetry_weight", -1), ("qnt.asymmetry_weight", float("inf")),
                                       ("qnt.asymmetry_scale", 0), ("qnt.asymmetry_joints", ["knee", "knee"]),
                                       ("qnt.asymmetry_joints", ["ankle"]), ("qnt.asymmetry_joints", []),
                                       ("circle.r", 0)])
def test_qnt_rejects_bad_config_before_work(workdir, key, value):
    from stages import qnt as qnt_stage
    from stages._common import ConfigError

    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        qnt_stage.run(_write_cfg(workdir, **{key: value}))


def test_quantize_names_file_and_missing_columns(workdir):
    from stages import quantize

    tracks = make_tracks(n_per_class=1).drop(columns=["knee2", "W_x"])
    pq.write_table(pa.Table.from_pandas(tracks, preserve_index=False), "data/tracks.parquet")
    with pytest.raises(ValueError, match=r"tracks\.parquet.*knee2.*W_x|tracks\.parquet.*W_x.*knee2"):
        quantize.run(_write_cfg(workdir))
    with pytest.raises(FileNotFoundError, match="states.parquet"):
        from stages import qnt as qnt_stage
        qnt_stage.run(_write_cfg(workdir))


def test_quantize_rejects_nan(workdir):
    from stages import quantize

    tracks = make_tracks(n_per_class=1)
    tracks.loc[3, "hip"] = np.nan
    pq.write_table(pa.Table.from_pandas(tracks, preserve_index=False), "data/tracks.parquet")
    with pytest.raises(ValueError, match="NaN.*hip"):
        quantize.run(_write_cfg(workdir))


def test_qnt_refuses_states_of_another_circle(workdir):
    from stages import qnt as qnt_stage
    from stages import quantize

    pq.write_table(pa.Table.from_pandas(make_tracks(n_per_class=1), preserve_index=False), "data/tracks.parquet")
    quantize.run(_write_cfg(workdir))
    with pytest.raises(ValueError, match="states.parquet.*r = 16 but circle.r = 8"):
        qnt_stage.run(_write_cfg(workdir, **{"circle.r": 8}))


def test_states_velocity_and_hip_speed_columns(workdir):
    """velocity = central difference of the crisp value; hip_speed = hip speed / leg length;
    hip_vertical_speed = |vertical hip velocity| / leg length."""
    from fqhma.fuzzy.circle import quantize_track

    tracks = make_tracks(n_per_class=1, noise=0.0)
    st = quantize_track(tracks, "full", UnitCircle(orientation_offset=0.0)).to_pandas()
    one = tracks[tracks.sequence_id == "run_00"].sort_values("frame")
    s1 = st[(st.sequence_id == "run_00") & (st.part == "knee")].sort_values("frame")
    expect = np.gradient(np.unwrap(one["knee"].to_numpy()))
    assert np.allclose(s1["velocity"].to_numpy(), expect, atol=1e-9)
    hs = np.hypot(np.gradient(one["H_x"].to_numpy()), np.gradient(one["H_y"].to_numpy()))
    leg = chain_length("leg", {"thigh": one.len_thigh.to_numpy(), "shank": one.len_shank.to_numpy()})
    assert np.allclose(s1["hip_speed"].to_numpy(), hs / leg, atol=1e-9)
    assert np.allclose(s1["hip_vertical_speed"].to_numpy(), np.abs(np.gradient(one["H_y"].to_numpy())) / leg, atol=1e-9)
    assert (s1["hip_vertical_speed"] <= s1["hip_speed"] + 1e-12).all() and s1["hip_vertical_speed"].max() > 0.01


def test_tracker_runs_stay_apart():
    """Two tracker runs of each sequence (tracking.runs): quantised and templated each on its own, as
    if they were separate sequences (velocities do not run from one run's last frame into the next's)."""
    from fqhma.fuzzy.circle import quantize_track
    from fqhma.recognition.qnt import build_qnts

    one = make_tracks(n_per_class=2, n_frames=30)
    other = make_tracks(n_per_class=2, n_frames=30, seed=1).assign(sequence_id=lambda d: "x" + d["sequence_id"])
    two = pd.concat([one.assign(run=0), other.assign(run=1, sequence_id=other["sequence_id"].str[1:])],
                    ignore_index=True)
    two = two[two["sequence_id"].isin(set(one["sequence_id"]))].sample(frac=1.0, random_state=0)  # any row order
    circle = UnitCircle(orientation_offset=0.0)
    kw = dict(r=circle.r, s=circle.s, kappa0=circle.kappa0, orientation_offset=circle.orientation_offset)
    st2 = quantize_track(two, "full", circle).to_pandas()
    assert sorted(st2["run"].unique()) == [0, 1]
    for r, alone in ((0, one), (1, other.assign(sequence_id=other["sequence_id"].str[1:]))):
        st1 = quantize_track(alone[alone["sequence_id"].isin(set(one["sequence_id"]))], "full", circle).to_pandas()
        part = st2[st2["run"] == r].reset_index(drop=True)
        pd.testing.assert_frame_equal(part.drop(columns="run"), st1.drop(columns="run"))
        ids2, X2, _ = build_qnts(part, **kw)
        ids1, X1, _ = build_qnts(st1, **kw)
        np.testing.assert_array_equal(X2, X1)
    ids, X, _ = build_qnts(st2, **kw)
    assert len(ids) == 2 * one["sequence_id"].nunique() and list(ids.columns)[4] == "run"
    assert (ids.groupby("sequence_id")["run"].apply(list) == pd.Series([[0, 1]] * len(ids.sequence_id.unique()),
                                                                        index=sorted(ids.sequence_id.unique()))).all()
