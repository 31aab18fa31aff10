"""Stage `evaluate` end to end on small hand-made inputs (tests/evaldata.py)."""
from __future__ import annotations

import csv
import json
import subprocess
import sys

import numpy as np
import pyarrow as pa
import pytest
from omegaconf import OmegaConf

from stages._common import ConfigError
from stages.evaluate import run
from tests.conftest import ROOT
from tests.evaldata import make_inputs


def _cfg(**eval_over):
    cfg = OmegaConf.load(ROOT / "params.yaml")
    cfg.eval.permutations = 3
    cfg.eval.n_jobs = 1
    cfg.eval.hmm.n_iter = 5
    cfg.eval.fhmm.lambdas = [0.0, 1.0]
    cfg.dataset.sets = {
        "t": {"activities": ["walk", "jog", "run"], "train_environments": ["A"], "test_environments": ["A"]},
        "x": {"activities": ["walk", "jog", "run"], "train_environments": ["A"], "test_environments": ["B"]},
    }
    for k, v in eval_over.items():
        OmegaConf.update(cfg, f"eval.{k}", v)
    return cfg


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    d = tmp_path_factory.mktemp("evaluate")
    make_inputs(d, subjects=4, environments=("A", "B"), frames=24)
    return d


def test_writes_metrics_and_plots(workdir, monkeypatch):
    monkeypatch.chdir(workdir)
    m = run(_cfg(), "t")
    saved = json.loads((workdir / "metrics" / "t.json").read_text())
    assert saved["n_sequences"] == 12 and saved["n_permutations"] == 3
    for p in ("", "hmm.", "fhmm.", "mhi."):
        for c in ("walk", "jog", "run"):
            assert 0 <= saved[f"{p}ccr.{c}"] <= 1 and 0 <= saved[f"{p}auc.{c}"] <= 1
        assert saved[f"{p}ccr_mean"] == pytest.approx(np.mean([saved[f"{p}ccr.{c}"] for c in ("walk", "jog", "run")]))
        for pct in ("1", "20", "50"):
            per_class = [saved[f"{p}train_pct_{pct}.ccr.{c}"] for c in ("walk", "jog", "run")]
            assert all(0 <= v <= 1 for v in per_class)
            assert saved[f"{p}train_pct_{pct}.ccr_mean"] == pytest.approx(np.mean(per_class))
        # the main fraction's per-class rates are Tables III-V's
        assert all(saved[f"{p}train_pct_50.ccr.{c}"] == saved[f"{p}ccr.{c}"] for c in ("walk", "jog", "run"))
        assert saved[f"{p}one_subject.worst"] <= saved[f"{p}one_subject.mean"] <= saved[f"{p}one_subject.best"]
        assert saved[f"{p}time_per_recognition_s"] > 0
    assert saved["train_pct_1.n_train_subjects"] == 1 and saved["n_train_subjects"] == 2
    assert m["ccr_mean"] == saved["ccr_mean"]
    rows = list(csv.DictReader(open(workdir / "plots" / "t" / "confusion.csv")))
    assert len(rows) == 3 * 6  # 2 test subjects x 3 activities, 3 permutations
    assert {r["actual"] for r in rows} == {"walk", "jog", "run"}
    roc = list(csv.DictReader(open(workdir / "plots" / "t" / "roc.csv")))
    assert {r["class"] for r in roc} == {"walk", "jog", "run"} and set(roc[0]) == {"class", "fpr", "tpr"}
    for png in ("confusion.png", "roc.png"):
        assert (workdir / "plots" / "t" / png).read_bytes()[:4] == b"\x89PNG"


def test_cross_environment_set(workdir, monkeypatch):
    monkeypatch.chdir(workdir)
    m = run(_cfg(methods=["hmm", "mhi"], train_fractions=[0.5]), "x")
    assert m["n_sequences"] == 24 and "ccr_mean" not in m and "hmm.ccr_mean" in m
    rows = list(csv.DictReader(open(workdir / "plots" / "x" / "confusion.csv")))
    assert len(rows) == 3 * 6  # tested on the 2 held-out subjects' environment-B sequences


@pytest.mark.parametrize("key,value,match", [
    ("permutations", 0, "eval.permutations"),
    ("verification", "ratio", "eval.verification"),
    ("train_fraction", 0.0, "eval.train_fraction"),
    ("train_fraction", 1.5, "eval.train_fraction"),
    ("methods", ["qnt", "svm"], "eval.methods"),
    ("fhmm.lambdas", [-1.0], "eval.fhmm.lambdas"),
    ("hmm.codebook_size", 1, "eval.hmm.codebook_size"),
    ("hmm.lost_frames", "skip", "eval.hmm.lost_frames"),
    ("hmm.sides", "canonical", "eval.hmm.sides"),
    ("hmm.sides", None, "eval.hmm.sides"),
])
def test_validates_before_any_work(tmp_path, monkeypatch, key, value, match):
    monkeypatch.chdir(tmp_path)  # no data here: a ConfigError, not a missing file, proves the order
    with pytest.raises(ConfigError, match=match):
        run(_cfg(**{key: value}), "t")
    with pytest.raises(ConfigError, match="dataset.sets"):
        run(_cfg(), "s9")


@pytest.mark.parametrize("sides", ["tracked", "sorted"])
def test_hmm_sides_reach_the_track_features(workdir, monkeypatch, sides):
    import fqhma.recognition.baselines as B

    seen = []
    real = B.frame_features

    def spy(*args, **kw):
        seen.append(kw.get("sides"))
        return real(*args, **kw)

    monkeypatch.setattr(B, "frame_features", spy)
    monkeypatch.chdir(workdir)
    run(_cfg(methods=["hmm"], **{"hmm.sides": sides}), "t")
    assert seen == [sides]


def test_missing_input_is_named(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(FileNotFoundError, match="qnt.parquet"):
        run(_cfg(), "t")


def test_command_line_exits_with_the_message(tmp_path):
    p = subprocess.run([sys.executable, "-m", "stages.evaluate", "nosuchset"], cwd=tmp_path,
                       capture_output=True, text=True,
                       env={"PYTHONPATH": str(ROOT), "FQHMA_PARAMS": str(ROOT / "params.yaml"),
                            "PATH": "/usr/bin:/bin"})
    assert p.returncode == 2 and "nosuchset" in p.stderr


def _without(workdir, activity, environment):
    """Drop one class of one environment from the QNT table (evaluate uses the sequences all inputs have)."""
    import pyarrow.parquet as pq

    t = pq.read_table(workdir / "data" / "qnt.parquet")
    keep = [not (a == activity and e == environment)
            for a, e in zip(t.column("activity").to_pylist(), t.column("environment").to_pylist())]
    pq.write_table(t.filter(keep), workdir / "data" / "qnt.parquet")


def test_cross_set_with_a_class_only_one_side_has(tmp_path_factory, monkeypatch):
    """S3 across datasets: a test class that never trains is left out and counted; a trained class
    without test sequences competes but has no rate."""
    d = tmp_path_factory.mktemp("evaluate_s3")
    make_inputs(d, subjects=4, environments=("A", "B"), frames=24)
    _without(d, "jog", "B")  # environment B has no jogging, as Weizmann
    monkeypatch.chdir(d)
    cfg = _cfg(methods=["qnt", "mhi"], train_fractions=[0.5])
    cfg.dataset.sets = {"b_to_a": {"activities": ["walk", "jog", "run"], "train_environments": ["B"],
                                   "test_environments": ["A"]},
                        "a_to_b": {"activities": ["walk", "jog", "run"], "train_environments": ["A"],
                                   "test_environments": ["B"]}}
    m = json.loads(json.dumps(run(cfg, "b_to_a")))
    saved = json.loads((d / "metrics" / "b_to_a.json").read_text())
    assert saved["n_untrained_test_sequences"] == 4 and saved["untrained.jog"] == 4  # 4 subjects' jogging in A
    assert "ccr.jog" not in saved and set(k for k in saved if k.startswith("ccr.")) == {"ccr.walk", "ccr.run"}
    assert saved["n_classes"] == saved["n_tested_classes"] == 2 and m["ccr_mean"] == saved["ccr_mean"]
    rows = list(csv.DictReader(open(d / "plots" / "b_to_a" / "confusion.csv")))
    assert {r["actual"] for r in rows} == {"walk", "run"}
    run(cfg, "a_to_b")
    saved = json.loads((d / "metrics" / "a_to_b.json").read_text())
    assert saved["n_untrained_test_sequences"] == 0 and saved["n_classes"] == 3 and saved["n_tested_classes"] == 2
    for p in ("", "mhi."):
        assert saved[f"{p}ccr.jog"] is None and saved[f"{p}auc.jog"] is None
        assert saved[f"{p}ccr_mean"] == pytest.approx((saved[f"{p}ccr.walk"] + saved[f"{p}ccr.run"]) / 2)
    rows = list(csv.DictReader(open(d / "plots" / "a_to_b" / "confusion.csv")))
    assert {r["actual"] for r in rows} == {"walk", "run"}  # a B sequence may still be taken for jog


def test_tracker_runs_are_ensembled(workdir, tmp_path, monkeypatch):
    """With every sequence tracked twice (tracking.runs = 2; here the second run a copy of the first)
    the QNT answers as with one run (its distances doubled), and every tracked method takes both."""
    import shutil

    import pandas as pd
    import pyarrow.parquet as pq

    monkeypatch.chdir(workdir)
    one = run(_cfg(), "t")
    shutil.copytree(workdir / "data", tmp_path / "data")
    for name in ("qnt.parquet", "tracks.parquet"):
        t = pq.read_table(workdir / "data" / name)
        df = t.to_pandas()
        df = pd.concat([df.assign(run=0), df.assign(run=1)], ignore_index=True)
        pq.write_table(pa.Table.from_pandas(df, preserve_index=False).replace_schema_metadata(t.schema.metadata),
                       tmp_path / "data" / name)
    monkeypatch.chdir(tmp_path)
    two = run(_cfg(), "t")
    assert one["tracker_runs"] == 1 and two["tracker_runs"] == 2
    for k in ("ccr_mean", "one_subject.mean", "train_pct_1.ccr_mean"):
        assert two[k] == pytest.approx(one[k])
    assert 0 <= two["hmm.ccr_mean"] <= 1 and 0 <= two["fhmm.ccr_mean"] <= 1
    # runs missing for one sequence: named, not guessed
    df = pq.read_table(tmp_path / "data" / "qnt.parquet")
    bad = df.to_pandas()
    bad = bad[~((bad["run"] == 1) & (bad["sequence_id"] == bad["sequence_id"].iloc[0]))]
    pq.write_table(pa.Table.from_pandas(bad, preserve_index=False).replace_schema_metadata(df.schema.metadata),
                   tmp_path / "data" / "qnt.parquet")
    with pytest.raises(ValueError, match="different tracker runs"):
        run(_cfg(), "t")


def test_read_tracks_gives_each_run_to_its_own_sequence(workdir, tmp_path):
    """The HMMs' inputs (``_read_tracks``): each run's frame features go to its own sequence, in run
    order. Run 1 of every sequence is here the track of another sequence (a derangement), so a run
    attached to the wrong sequence, or runs exchanged, would show (oracle: the one-run features of the
    sequence the rows came from)."""
    import pandas as pd

    from fqhma.recognition.baselines import frame_features
    from stages.evaluate import _read_tracks

    tracks = pd.read_parquet(workdir / "data" / "tracks.parquet")
    ids = sorted(tracks["sequence_id"].unique())
    donor = dict(zip(ids, ids[1:] + ids[:1]))  # run 1 of sequence i: the rows of the next one
    per_seq = {i: g for i, g in tracks.groupby("sequence_id")}
    run1 = []
    for i in ids:
        rows = per_seq[donor[i]].copy()
        rows[["sequence_id", "subject", "activity", "environment"]] = per_seq[i][
            ["sequence_id", "subject", "activity", "environment"]].iloc[0].to_numpy()
        run1.append(rows.assign(run=1))
    both = pd.concat([tracks.assign(run=0), *run1], ignore_index=True).sample(frac=1.0, random_state=0)
    path = tmp_path / "tracks.parquet"
    both.to_parquet(path, index=False)
    for sides in ("tracked", "sorted"):
        meta, feats = _read_tracks(path, "keep", sides)
        assert sorted(meta["sequence_id"]) == ids
        one = frame_features(tracks, sides=sides)
        for i in ids:
            assert len(feats[i]) == 2
            np.testing.assert_array_equal(feats[i][0], one[i])
            np.testing.assert_array_equal(feats[i][1], one[donor[i]])


def test_fractions_with_the_same_training_subjects_are_recognised_once(workdir, monkeypatch):
    # 4 subjects: 1 % and 20 % both train on one subject, so they draw the same splits; 50 % on two
    from fqhma.evaluation import protocol as P

    monkeypatch.chdir(workdir)
    calls = []
    real = P.run_splits

    def spy(fac, X, y, splits, *a, **kw):
        calls.append(tuple(tuple(s.train) for s in splits))
        return real(fac, X, y, splits, *a, **kw)

    monkeypatch.setattr(P, "run_splits", spy)
    m = run(_cfg(methods=["qnt"], train_fractions=[0.01, 0.2, 0.5]), "t")
    assert m["train_pct_1.n_train_subjects"] == m["train_pct_20.n_train_subjects"] == 1
    # main (= 50 %), one list for 1 % and 20 %, one subject in turn, leave one subject out: no list twice
    assert len(calls) == 4 and len(set(calls)) == 4
    for k in ("ccr_mean", "ccr.walk", "ccr.jog", "ccr.run"):
        assert m[f"train_pct_1.{k}"] == m[f"train_pct_20.{k}"]
