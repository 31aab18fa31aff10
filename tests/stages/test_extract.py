"""Stage extract: synthetic layout end to end, Weizmann official masks, and bad inputs made from real
files (each a clear error naming the file; `skip` records it in reports/skipped.json; nothing
half-written either way)."""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import scipy.io as sio
from omegaconf import OmegaConf

from fqhma.data.datasets import DatasetError
from fqhma.data.silhouettes import iou
from fqhma.io import load_masks, save_masks
from fqhma.data.video import Decoder, write_dib_avi
from stages._common import ConfigError
from stages.compose import composed
from tests._scenes import render

ROOT = Path(__file__).resolve().parents[2]
OUT = Path("data/silhouettes")


def config(*overrides):
    """In this process (compute.n_jobs 1): some tests patch the decoder; tests/stages/test_executors.py
    runs the stage on pools and clusters."""
    return OmegaConf.create(composed(["compute.n_jobs=1", *overrides]))


def run_stage(cfg):
    from stages.extract import run

    run(cfg)


def no_leftovers(cwd: Path):
    """Nothing half-written: no silhouette folder, no temporary folders or files beside it."""
    assert not (cwd / OUT).exists()
    hidden = [p for d in (cwd / "data", cwd / "reports") if d.exists() for p in d.iterdir()]
    assert hidden == [], hidden


def write_synthetic(root: Path, with_masks: bool = False):
    """A synthetic-layout dataset: two walkers and one person who stays in place (scene A); with
    ``with_masks``, their true silhouettes under masks/ and the index's ``masks`` column."""
    (root / "videos").mkdir(parents=True)
    specs = [("s01_walk_A_1", "walk", 1), ("s02_walk_A_1", "walk", 2), ("s03_walk_A_1", "walk", 3),
             ("s01_jack_A_1", "stay", 4)]
    rows, truth = [], {}
    for sid, kind, seed in specs:
        frames, masks = render(kind, t=24, seed=seed)
        write_dib_avi(root / "videos" / f"{sid}.avi", frames)
        truth[sid] = masks
        subj, act, env, rep = sid.split("_")
        rows.append(dict(sequence_id=sid, subject=subj, activity=act, environment=env, repetition=int(rep),
                         n_frames=24, height=96, width=128, fps=25.0, video=f"videos/{sid}.avi"))
        if with_masks:
            save_masks(root / "masks" / f"{sid}.npz", masks)
            rows[-1]["masks"] = f"masks/{sid}.npz"
    schema = pa.schema([("sequence_id", pa.string()), ("subject", pa.string()), ("activity", pa.string()),
                        ("environment", pa.string()), ("repetition", pa.int32()), ("n_frames", pa.int32()),
                        ("height", pa.int32()), ("width", pa.int32()), ("fps", pa.float64()),
                        ("video", pa.string())] + ([("masks", pa.string())] if with_masks else []))
    pq.write_table(pa.Table.from_pylist(rows, schema=schema), root / "index.parquet")
    return truth


def test_synthetic_end_to_end(tmp_path, monkeypatch):
    truth = write_synthetic(tmp_path / "syn")
    monkeypatch.chdir(tmp_path)
    run_stage(config(f"dataset.root={tmp_path / 'syn'}"))
    t = pq.read_table(OUT / "index.parquet")
    want = {"sequence_id": pa.string(), "subject": pa.string(), "activity": pa.string(),
            "environment": pa.string(), "repetition": pa.int32(), "n_frames": pa.int32(),
            "height": pa.int32(), "width": pa.int32(), "fps": pa.float64()}
    for k, typ in want.items():
        assert t.schema.field(k).type == typ
    assert b"units" in t.schema.metadata and t.schema.metadata[b"source"] == b"video"
    rows = {r["sequence_id"]: r for r in t.to_pylist()}
    assert set(rows) == set(truth)
    for sid, m in truth.items():
        got = load_masks(OUT / f"{sid}.npz")
        assert got.shape == m.shape == (rows[sid]["n_frames"], rows[sid]["height"], rows[sid]["width"])
        assert iou(got, m).mean() > 0.8, sid  # the stationary one thanks to the walkers' backgrounds
    assert json.loads(Path("reports/skipped.json").read_text()) == []


def test_synthetic_frame_count_mismatch_and_missing_video(tmp_path, monkeypatch):
    write_synthetic(tmp_path / "syn")
    write_dib_avi(tmp_path / "syn" / "videos" / "s02_walk_A_1.avi", render("walk", t=20, seed=2)[0])
    (tmp_path / "syn" / "videos" / "s03_walk_A_1.avi").unlink()
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ValueError, match=r"s02_walk_A_1.avi: decoded 20 frames.*index says 24"):
        run_stage(config(f"dataset.root={tmp_path / 'syn'}"))
    no_leftovers(tmp_path)
    run_stage(config(f"dataset.root={tmp_path / 'syn'}", "dataset.on_error=skip"))
    skipped = {s["sequence_id"]: s["reason"] for s in json.loads(Path("reports/skipped.json").read_text())}
    assert set(skipped) == {"s02_walk_A_1", "s03_walk_A_1"}
    assert "s03_walk_A_1.avi: video file not found" in skipped["s03_walk_A_1"]
    assert {p.stem for p in OUT.glob("*.npz")} == {"s01_walk_A_1", "s01_jack_A_1"}


def test_synthetic_true_silhouettes(tmp_path, monkeypatch):
    truth = write_synthetic(tmp_path / "syn", with_masks=True)
    monkeypatch.chdir(tmp_path)
    run_stage(config(f"dataset.root={tmp_path / 'syn'}", "extract=masks"))
    t = pq.read_table(OUT / "index.parquet")
    assert t.schema.metadata[b"source"] == b"masks"
    assert json.loads(t.schema.metadata[b"sources"]) == {"synthetic": "masks"}
    for sid, m in truth.items():
        assert np.array_equal(load_masks(OUT / f"{sid}.npz"), m), sid
    shutil.rmtree(OUT)
    Path("reports/skipped.json").unlink()
    # a file that does not match its index row: named, nothing half-written; skip leaves it out
    save_masks(tmp_path / "syn" / "masks" / "s02_walk_A_1.npz", truth["s02_walk_A_1"][:20])
    with pytest.raises(DatasetError, match=r"s02_walk_A_1.npz: true silhouettes of shape \(20, 96, 128\), "
                                           r"the index says \(24, 96, 128\)"):
        run_stage(config(f"dataset.root={tmp_path / 'syn'}", "extract=masks"))
    no_leftovers(tmp_path)
    run_stage(config(f"dataset.root={tmp_path / 'syn'}", "extract=masks", "dataset.on_error=skip"))
    assert [s["sequence_id"] for s in json.loads(Path("reports/skipped.json").read_text())] == ["s02_walk_A_1"]
    shutil.rmtree(OUT)
    Path("reports/skipped.json").unlink()
    write_synthetic(tmp_path / "plain")  # no masks column: the synthesize stage ran with synthetic.masks false
    with pytest.raises(DatasetError, match=r"plain/index.parquet: no 'masks' column"):
        run_stage(config(f"dataset.root={tmp_path / 'plain'}", "extract=masks"))
    no_leftovers(tmp_path)


def test_weizmann_official_masks(weizmann_dir, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    run_stage(config("dataset=weizmann", f"dataset.root={weizmann_dir}", "extract.source=masks"))
    t = pq.read_table(OUT / "index.parquet").to_pandas()
    assert len(t) == 63 and set(t.environment) == {"weizmann"}
    mat = sio.loadmat(weizmann_dir / "classification_masks.mat")["original_masks"][0, 0]
    for sid in ("lena_walk2", "eli_jack"):
        m = load_masks(OUT / f"{sid}.npz")
        assert np.array_equal(m, np.moveaxis(mat[sid], 2, 0) != 0)
        assert t.set_index("sequence_id").loc[sid, "n_frames"] == mat[sid].shape[2]
    row = t.set_index("sequence_id").loc["lena_walk2"]
    assert (row.subject, row.activity, row.repetition) == ("lena", "walk", 2)


# -- bad inputs from real files ------------------------------------------------------------------------

@pytest.fixture
def wroot(weizmann_dir, tmp_path):
    """A Weizmann folder with two real videos (copies) in the per-action layout."""
    root = tmp_path / "wz"
    for name in ("ido_walk", "denis_run"):
        d = root / name.split("_")[1]
        d.mkdir(parents=True, exist_ok=True)
        shutil.copy(weizmann_dir / "videos" / f"{name}.avi", d / f"{name}.avi")
    return root


def _truncate(p: Path):
    data = p.read_bytes()
    p.write_bytes(data[:len(data) // 2])


def _corrupt(p: Path):
    data = bytearray(p.read_bytes())
    data[:2048] = np.random.default_rng(0).integers(0, 256, 2048, dtype=np.uint8).tobytes()
    p.write_bytes(bytes(data))


def _zero_frames(p: Path):
    write_dib_avi(p, np.zeros((0, 144, 180, 3), np.uint8))


@pytest.mark.parametrize("damage,pattern", [(_truncate, r"denis_run.avi: truncated"),
                                            (_corrupt, r"denis_run.avi: (OpenCV cannot open|no frames|truncated)"),
                                            (_zero_frames, r"denis_run.avi: (no frames|OpenCV cannot open)")])
def test_broken_video(wroot, tmp_path, monkeypatch, damage, pattern):
    damage(wroot / "run" / "denis_run.avi")
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ValueError, match=pattern):
        run_stage(config("dataset=weizmann", f"dataset.root={wroot}"))
    no_leftovers(tmp_path)
    run_stage(config("dataset=weizmann", f"dataset.root={wroot}", "dataset.on_error=skip"))
    (s,) = json.loads(Path("reports/skipped.json").read_text())
    assert s["sequence_id"] == "denis_run" and s["video"].endswith("denis_run.avi")
    assert __import__("re").search(pattern, s["reason"])
    assert [p.name for p in sorted(OUT.iterdir())] == ["ido_walk.npz", "index.parquet"]


def test_decoder_crash_is_skipped_and_other_work_kept(wroot, tmp_path, monkeypatch):
    import stages.extract as ex

    class CrashOnDenis(Decoder):
        def read(self, path, color="bgr", max_frames=None):
            if "denis" in str(path):
                return self.call(os.abort, what=str(path))  # a real SIGABRT in the child
            return super().read(path, color, max_frames)

    monkeypatch.setattr(ex, "Decoder", CrashOnDenis)
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ValueError, match=r"denis_run.avi: the decoder process crashed \(SIGABRT\)"):
        run_stage(config("dataset=weizmann", f"dataset.root={wroot}"))
    no_leftovers(tmp_path)
    run_stage(config("dataset=weizmann", f"dataset.root={wroot}", "dataset.on_error=skip"))
    (s,) = json.loads(Path("reports/skipped.json").read_text())
    assert "SIGABRT" in s["reason"] and (OUT / "ido_walk.npz").exists()


def test_unknown_action(wroot, tmp_path, monkeypatch):
    shutil.copy(wroot / "walk" / "ido_walk.avi", wroot / "ido_dance.avi")
    monkeypatch.chdir(tmp_path)
    for mode in ("fail", "skip"):  # a file the dataset does not define is a dataset error in both modes
        with pytest.raises(ValueError, match="ido_dance.avi: unknown Weizmann action 'dance'"):
            run_stage(config("dataset=weizmann", f"dataset.root={wroot}", f"dataset.on_error={mode}"))
        no_leftovers(tmp_path)


def test_mask_video_frame_count_mismatch(weizmann_dir, tmp_path, monkeypatch):
    root = tmp_path / "wz"
    root.mkdir()
    os.symlink(weizmann_dir / "classification_masks.mat", root / "classification_masks.mat")
    shutil.copy(weizmann_dir / "videos" / "daria_run.avi", root / "daria_walk.avi")  # 42 frames, mask 84
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ValueError, match=r"daria_walk.avi: has 42 frames.*has 84: mask and video disagree"):
        run_stage(config("dataset=weizmann", f"dataset.root={root}", "extract.source=masks"))
    no_leftovers(tmp_path)
    run_stage(config("dataset=weizmann", f"dataset.root={root}", "extract.source=masks", "dataset.on_error=skip"))
    (s,) = json.loads(Path("reports/skipped.json").read_text())
    assert s["sequence_id"] == "daria_walk" and "disagree" in s["reason"]
    assert len(list(OUT.glob("*.npz"))) == 62


def test_bad_mask_files(weizmann_dir, tmp_path, monkeypatch):
    root = tmp_path / "wz"
    root.mkdir()
    real = (weizmann_dir / "classification_masks.mat").read_bytes()
    monkeypatch.chdir(tmp_path)
    (root / "classification_masks.mat").write_bytes(real[:len(real) // 3])  # cut: unreadable
    with pytest.raises(ValueError, match="classification_masks.mat: unreadable"):
        run_stage(config("dataset=weizmann", f"dataset.root={root}", "extract.source=masks"))
    no_leftovers(tmp_path)
    mat = sio.loadmat(weizmann_dir / "classification_masks.mat")["original_masks"][0, 0]
    sio.savemat(root / "classification_masks.mat",
                {"original_masks": {"ido_walk": mat["ido_walk"][:, :, 0]}})  # one frame, squeezed to 2-D
    with pytest.raises(ValueError, match=r"original_masks.ido_walk has shape \(144, 180\)"):
        run_stage(config("dataset=weizmann", f"dataset.root={root}", "extract.source=masks"))
    (root / "classification_masks.mat").unlink()
    with pytest.raises(FileNotFoundError, match="classification_masks.mat: Weizmann mask file not found"):
        run_stage(config("dataset=weizmann", f"dataset.root={root}", "extract.source=masks"))
    no_leftovers(tmp_path)


@pytest.mark.parametrize("override,key", [("dataset.on_error=maybe", "dataset.on_error"),
                                          ("extract.low=-1.0", "extract.low"),
                                          ("extract.source=sketch", "extract.source"),
                                          ("extract.illumination_window=4", "illumination_window")])
def test_config_errors_before_any_work(tmp_path, monkeypatch, override, key):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError, match=key):
        run_stage(config(f"dataset.root={tmp_path / 'absent'}", override))
    with pytest.raises(ConfigError, match="extract.source"):
        run_stage(config("dataset=kth", f"dataset.root={tmp_path}", "extract.source=masks"))
    no_leftovers(tmp_path)


def test_stage_cli_exit_code_and_message(wroot, tmp_path):
    _truncate(wroot / "run" / "denis_run.avi")
    from stages.compose import render as render_yaml

    (tmp_path / "params.yaml").write_text(render_yaml(composed(["dataset=weizmann", f"dataset.root={wroot}"])))
    r = subprocess.run([sys.executable, "-m", "stages.extract"], cwd=tmp_path, capture_output=True, text=True,
                       env={**os.environ, "PYTHONPATH": str(ROOT), "FQHMA_PARAMS": "params.yaml"})
    assert r.returncode == 2 and "denis_run.avi: truncated" in r.stderr
    no_leftovers(tmp_path)


def test_combined_dataset_masks_for_weizmann_video_for_kth(tmp_path, monkeypatch):
    """S3's dataset: the KTH part from video, the Weizmann part from its official masks, one index."""
    root = tmp_path / "both"
    (root / "kth").mkdir(parents=True)
    (root / "wz").mkdir()
    truth = {}
    for clip, kind, seed in (("person02_walking_d2_uncomp", "walk", 1), ("person03_running_d1_uncomp", "walk", 2)):
        frames, masks = render(kind, t=24, seed=seed)
        write_dib_avi(root / "kth" / f"{clip}.avi", frames)
        truth[clip] = masks
    rng = np.random.default_rng(0)
    official = {k: (rng.random((20, 24, 7)) < 0.3).astype(np.uint8) for k in ("daria_walk", "lena_run2", "ido_jack")}
    sio.savemat(root / "wz" / "classification_masks.mat", {"original_masks": official})
    monkeypatch.chdir(tmp_path)
    # (no 00sequences.txt here: each KTH clip is one sequence)
    run_stage(config("dataset=kth_weizmann", f"dataset.root={root}", "dataset.parts.weizmann=wz", "extract=masks",
                     "dataset.whole_clips=true"))
    t = pq.read_table(OUT / "index.parquet")
    assert json.loads(t.schema.metadata[b"sources"]) == {"kth": "video", "weizmann": "masks"}
    rows = {r["sequence_id"]: r for r in t.to_pylist()}
    assert set(rows) == {"kth_person02_walking_d2_1", "kth_person03_running_d1_1", "weizmann_daria_walk",
                         "weizmann_lena_run2"}  # jack is not an S3 activity
    assert rows["weizmann_lena_run2"]["subject"] == "weizmann_lena" and rows["weizmann_lena_run2"]["environment"] == "weizmann"
    assert rows["kth_person02_walking_d2_1"]["video"] == "kth/person02_walking_d2_uncomp.avi"
    assert (rows["kth_person02_walking_d2_1"]["environment"], rows["kth_person03_running_d1_1"]["activity"]) == ("d2", "run")
    for key in ("daria_walk", "lena_run2"):
        np.testing.assert_array_equal(load_masks(OUT / f"weizmann_{key}.npz"), np.moveaxis(official[key] != 0, 2, 0))
    assert iou(load_masks(OUT / "kth_person02_walking_d2_1.npz"), truth["person02_walking_d2_uncomp"]).mean() > 0.7
    # from video the Weizmann part has no videos here: a clear error naming its folder
    with pytest.raises(FileNotFoundError, match="wz: no Weizmann videos"):
        run_stage(config("dataset=kth_weizmann", f"dataset.root={root}", "dataset.parts.weizmann=wz",
                         "dataset.whole_clips=true"))


@pytest.mark.parametrize("overrides,key", [(["+dataset.parts.ucf=x"], "dataset.parts"),
                                           (["dataset.name=kth"], "dataset.name"),
                                           (["~dataset.parts.weizmann"], "dataset.download"),
                                           (["~dataset.parts.weizmann", "~dataset.download.weizmann"], "extract.source")])
def test_combined_config_errors_before_any_work(tmp_path, monkeypatch, overrides, key):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError, match=key):
        run_stage(config("dataset=kth_weizmann", f"dataset.root={tmp_path / 'absent'}", "extract=masks", *overrides))
    no_leftovers(tmp_path)
