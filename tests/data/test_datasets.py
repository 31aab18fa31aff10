"""fqhma.data.datasets: Weizmann, KTH and synthetic layouts, naming quirks, the official files, clear errors."""
from __future__ import annotations

import re

from collections import Counter

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import scipy.io as sio

from fqhma.data.datasets import (DatasetError, list_sequences, load_weizmann_masks, parse_kth_name,
                            parse_kth_sequences, parse_weizmann_name, part_sources)
from fqhma.data.video import write_dib_avi

TINY = np.zeros((2, 8, 8, 3), np.uint8)


@pytest.mark.parametrize("stem,want", [("daria_walk", ("daria", "walk", 1)), ("lena_walk2", ("lena", "walk", 2)),
                                       ("lena_run1", ("lena", "run", 1)), ("ido_wave1", ("ido", "wave1", 1)),
                                       ("ido_wave2", ("ido", "wave2", 1)), ("Eli_PJump", ("eli", "pjump", 1))])
def test_weizmann_names(stem, want):
    assert parse_weizmann_name(stem) == want


@pytest.mark.parametrize("stem", ["daria_dance", "daria", "lena_walk12", "x_y_z"])
def test_weizmann_bad_names(stem):
    with pytest.raises(DatasetError, match=stem):
        parse_weizmann_name(stem, where=f"/d/{stem}.avi")


@pytest.mark.parametrize("stem,want", [("person01_walking_d1_uncomp", ("person01", "walking", "d1")),
                                       ("person01_walking_d1", ("person01", "walking", "d1")),
                                       ("person15_handwaving", ("person15", "handwaving", "d3")),
                                       ("person7_boxing_d4_uncomp", ("person07", "boxing", "d4"))])
def test_kth_names(stem, want):
    assert parse_kth_name(stem, default_scenario="d3") == want


def test_kth_bad_names():
    with pytest.raises(DatasetError, match="person01_dancing_d1.avi: unknown KTH action"):
        parse_kth_name("person01_dancing_d1", where="person01_dancing_d1.avi")
    with pytest.raises(DatasetError, match="not a KTH clip"):
        parse_kth_name("clip7")


def test_kth_sequences_file_crlf_and_missing(tmp_path):
    p = tmp_path / "00sequences.txt"
    p.write_bytes(b"header text\r\nTraining: person11, 12\r\n\r\n"
                  b"person01_walking_d1\t\tframes\t1-75, 152-225, 325-400, 480-555\r\n"
                  b"person13_handclapping_d3\t*missing*\r\n")
    got = parse_kth_sequences(p)
    assert got == {"person01_walking_d1": [(0, 75), (151, 225), (324, 400), (479, 555)],
                   "person13_handclapping_d3": []}
    p.write_text("person01_walking_d1\tframes\t1-75, 90-80\n")
    with pytest.raises(DatasetError, match="00sequences.txt:1: empty or negative"):
        parse_kth_sequences(p)


def test_real_kth_sequences_file(kth_dir):
    got = parse_kth_sequences(kth_dir / "00sequences.txt")
    assert len(got) == 600  # 25 persons x 6 actions x 4 scenarios
    assert [k for k, v in got.items() if not v] == ["person13_handclapping_d3"]
    assert all(len(v) in (3, 4) for v in got.values() if v)  # five clips list three repetitions
    assert sum(len(v) == 3 for v in got.values()) == 5


def test_real_kth_clips(kth_dir):
    with pytest.raises(DatasetError, match=r"00sequences.txt:\d+: no clip person\d\d_\w+_d\d under"):
        list_sequences({"name": "kth", "root": str(kth_dir), "activities": ["walk", "jog", "run"]})
    problems = []  # a partial copy of KTH: the lines of the clips not copied are reported, not errors
    seqs = list_sequences({"name": "kth", "root": str(kth_dir), "activities": ["walk", "jog", "run"]},
                          problems=problems)
    assert len(problems) == 3 * 25 * 4 - 15 and all("no clip" in p["reason"] for p in problems)
    assert Counter(s.activity for s in seqs) == {"walk": 28, "run": 24, "jog": 8}  # data README
    assert len({s.subject for s in seqs}) == 10
    assert {s.environment for s in seqs} == {"d1", "d2", "d3", "d4"}
    s = [x for x in seqs if x.sequence_id == "person01_walking_d1_2"][0]
    assert (s.start, s.stop, s.video.name) == (151, 225, "person01_walking_d1.avi")
    d1 = list_sequences({"name": "kth", "root": str(kth_dir), "scenarios": ["d1"], "activities": ["walk"]},
                        problems=[])
    assert {x.environment for x in d1} == {"d1"} and len(d1) == 12
    allacts = list_sequences({"name": "kth", "root": str(kth_dir), "activities": None}, problems=[])
    assert "handwave" in {x.activity for x in allacts}
    assert any(x.subject == "person15" and x.environment == "d1" for x in allacts)


def test_kth_layouts_and_whole_clips(tmp_path):
    (tmp_path / "walking").mkdir()
    write_dib_avi(tmp_path / "walking" / "person02_walking_d2_uncomp.avi", TINY)
    write_dib_avi(tmp_path / "person03_running_d1_uncomp.avi", TINY)
    seqs = list_sequences({"name": "kth", "root": str(tmp_path), "whole_clips": True})
    assert [(s.sequence_id, s.start, s.stop) for s in seqs] == [("person02_walking_d2_1", 0, None),
                                                                ("person03_running_d1_1", 0, None)]
    write_dib_avi(tmp_path / "person02_walking_d2.avi", TINY)
    with pytest.raises(DatasetError, match="duplicate KTH clip"):
        list_sequences({"name": "kth", "root": str(tmp_path), "whole_clips": True})


def _kth_root(tmp_path, lines: str):
    for clip in ("person01_walking_d1", "person02_walking_d1", "person03_running_d1"):
        write_dib_avi(tmp_path / f"{clip}_uncomp.avi", TINY)
    (tmp_path / "00sequences.txt").write_text(lines)
    return {"name": "kth", "root": str(tmp_path), "activities": ["walk", "run"]}


GOOD = ("person01_walking_d1\tframes\t1-2, 3-4\nperson02_walking_d1\tframes\t1-4\n"
        "person03_running_d1\tframes\t1-3\nperson04_boxing_d1\tframes\t1-3\n")


@pytest.mark.parametrize("lines,reason,n", [
    (None, r"00sequences.txt: no sequences file.*dataset.whole_clips: true", 0),
    (GOOD.replace("\tframes\t1-4", "\tframes"), r"00sequences.txt:2: clip person02_walking_d1 is listed without frame ranges", 1),
    (GOOD.replace("\tframes\t1-4", ""), r"00sequences.txt:2: clip person02_walking_d1 is listed without frame ranges", 1),
    # a misspelled line: its clip has no line, and the line no clip
    (GOOD.replace("person02_walking_d1", "person02_walkng_d1"),
     r"person02_walking_d1_uncomp.avi: clip person02_walking_d1 has no line in .*00sequences.txt", 2),
    (GOOD + "person05_running_d1\tframes\t1-3\n", r"00sequences.txt:5: no clip person05_running_d1 under", 1),
])
def test_kth_sequences_file_is_a_contract(tmp_path, lines, reason, n):
    """Every clip has a line with ranges, every line (of the activities wanted) a clip: else an error
    (on_error=fail), or the clip left out with its reason (skip). Lines of activities not wanted
    (boxing here) and *missing* lines need no clip."""
    cfg = _kth_root(tmp_path, GOOD)
    assert [s.sequence_id for s in list_sequences(cfg)] == [
        "person01_walking_d1_1", "person01_walking_d1_2", "person02_walking_d1_1", "person03_running_d1_1"]
    if lines is None:
        (tmp_path / "00sequences.txt").unlink()
    else:
        (tmp_path / "00sequences.txt").write_text(lines)
    with pytest.raises(DatasetError, match=reason):
        list_sequences(cfg)
    if lines is not None:
        problems = []
        seqs = list_sequences(cfg, problems=problems)
        assert len(problems) == n and re.search(reason, problems[0]["reason"])
        assert not {p["sequence_id"] for p in problems} & {s.scene for s in seqs}
        assert len(seqs) == 4 - any(p["sequence_id"] == "person02_walking_d1" for p in problems)


def test_unknown_activity_in_config(tmp_path):
    write_dib_avi(tmp_path / "person03_running_d1_uncomp.avi", TINY)
    with pytest.raises(DatasetError, match=r"unknown activity name\(s\) \['sprint'\]"):
        list_sequences({"name": "kth", "root": str(tmp_path), "activities": ["sprint"]})
    with pytest.raises(DatasetError, match="unknown dataset name"):
        list_sequences({"name": "ucf", "root": str(tmp_path)})
    with pytest.raises(FileNotFoundError, match="nowhere"):
        list_sequences({"name": "kth", "root": str(tmp_path / "nowhere")})


def test_weizmann_layouts(tmp_path):
    (tmp_path / "walk").mkdir()
    write_dib_avi(tmp_path / "walk" / "lena_walk1.avi", TINY)
    write_dib_avi(tmp_path / "walk" / "lena_walk2.avi", TINY)
    write_dib_avi(tmp_path / "daria_wave1.avi", TINY)  # flat and nested together
    seqs = list_sequences({"name": "weizmann", "root": str(tmp_path)})
    assert [(s.sequence_id, s.subject, s.activity, s.repetition) for s in seqs] == [
        ("daria_wave1", "daria", "wave1", 1), ("lena_walk1", "lena", "walk", 1), ("lena_walk2", "lena", "walk", 2)]
    assert list_sequences({"name": "weizmann", "root": str(tmp_path), "activities": ["walk"]})[0].subject == "lena"
    write_dib_avi(tmp_path / "daria_dance.avi", TINY)
    with pytest.raises(DatasetError, match="daria_dance.avi: unknown Weizmann action 'dance'"):
        list_sequences({"name": "weizmann", "root": str(tmp_path)})


def test_real_weizmann_masks(weizmann_dir):
    seqs = list_sequences({"name": "weizmann", "root": str(weizmann_dir)}, source="masks")
    assert len(seqs) == 63 and len({s.activity for s in seqs}) == 10
    s2 = [s for s in seqs if s.activity in {"bend", "walk", "jack", "jump", "wave1", "wave2"}]
    assert len(s2) == 37  # 6 subjects x 6 actions + lena's second walk
    with_video = {s.sequence_id: s.video for s in seqs if s.video is not None}
    assert set(with_video) == {"daria_run", "denis_run", "denis_skip", "eli_jack", "ido_walk", "ira_skip"}
    m = load_weizmann_masks(weizmann_dir / "classification_masks.mat", keys={"lena_walk2"})
    assert list(m) == ["lena_walk2"] and m["lena_walk2"].dtype == bool
    assert m["lena_walk2"].shape[1:] == (144, 180)


def test_weizmann_mask_file_errors(tmp_path):
    bad = tmp_path / "garbage.mat"
    bad.write_bytes(b"MATLAB 5.0 MAT-file, but then nothing sensible" + bytes(200))
    with pytest.raises(DatasetError, match="garbage.mat: unreadable"):
        load_weizmann_masks(bad)
    novar = tmp_path / "novar.mat"
    sio.savemat(novar, {"aligned_masks": {"a_walk": np.zeros((4, 4, 2), np.uint8)}})
    with pytest.raises(DatasetError, match="novar.mat: unreadable or not the official file: no variable 'original_masks'"):
        load_weizmann_masks(novar)
    flat = tmp_path / "flat.mat"
    sio.savemat(flat, {"original_masks": {"daria_walk": np.zeros((144, 180), np.uint8)}})
    with pytest.raises(DatasetError, match=r"flat.mat: original_masks.daria_walk has shape \(144, 180\)"):
        load_weizmann_masks(flat)
    with pytest.raises(FileNotFoundError, match="absent.mat"):
        load_weizmann_masks(tmp_path / "absent.mat")


def _index(root, rows):
    schema = pa.schema([("sequence_id", pa.string()), ("subject", pa.string()), ("activity", pa.string()),
                        ("environment", pa.string()), ("repetition", pa.int32()), ("n_frames", pa.int32()),
                        ("height", pa.int32()), ("width", pa.int32()), ("fps", pa.float64()),
                        ("video", pa.string())])
    pq.write_table(pa.Table.from_pylist(rows, schema=schema), root / "index.parquet")


def test_synthetic_index(tmp_path):
    row = dict(sequence_id="s01_walk_A_1", subject="s01", activity="walk", environment="A", repetition=1,
               n_frames=2, height=8, width=8, fps=25.0, video="videos/s01_walk_A_1.avi")
    _index(tmp_path, [row])
    (s,) = list_sequences({"name": "synthetic", "root": str(tmp_path)})
    assert s.video == tmp_path / "videos" / "s01_walk_A_1.avi" and s.scene == "synthetic-A"
    assert s.extra == {"n_frames": 2, "height": 8, "width": 8}
    pq.write_table(pa.table({"sequence_id": ["a"]}), tmp_path / "index.parquet")
    with pytest.raises(DatasetError, match=r"index.parquet: missing column\(s\)"):
        list_sequences({"name": "synthetic", "root": str(tmp_path)})
    (tmp_path / "index.parquet").unlink()
    with pytest.raises(FileNotFoundError, match="index.parquet: synthetic index not found"):
        list_sequences({"name": "synthetic", "root": str(tmp_path)})
    _index(tmp_path, [row])
    with pytest.raises(DatasetError, match="index.parquet: no 'masks' column"):
        list_sequences({"name": "synthetic", "root": str(tmp_path)}, source="masks")
    pq.write_table(pq.read_table(tmp_path / "index.parquet").append_column("masks", pa.array(["masks/a.npz"])),
                   tmp_path / "index.parquet")
    (s,) = list_sequences({"name": "synthetic", "root": str(tmp_path)}, source="masks")
    assert s.mask_file == tmp_path / "masks" / "a.npz"
    assert list_sequences({"name": "synthetic", "root": str(tmp_path)})[0].mask_file is None
    pq.write_table(pq.read_table(tmp_path / "index.parquet").set_column(10, "masks", pa.array([""])),
                   tmp_path / "index.parquet")
    with pytest.raises(DatasetError, match=r"no true silhouettes written \(synthetic.masks is false\)"):
        list_sequences({"name": "synthetic", "root": str(tmp_path)}, source="masks")


# ---------------------------------------------------------------------------------------------------
# combined datasets (S3: KTH + Weizmann)

def _combined_cfg(root, **over):
    cfg = {"name": "kth_weizmann", "root": str(root), "parts": {"kth": "kth", "weizmann": "weiz"},
           "activities": ["walk", "jog", "run"], "masks_file": "classification_masks.mat",
           "scenarios": None, "default_scenario": "d1", "sequences_file": "00sequences.txt", "activity_names": None}
    cfg.update(over)
    return cfg


def _write_combined(root):
    """A KTH part (two clips, one split in two repetitions) and a Weizmann part (masks + one video)."""
    (root / "kth").mkdir(parents=True)
    (root / "weiz").mkdir()
    frames = np.zeros((6, 8, 8, 3), np.uint8)
    write_dib_avi(root / "kth" / "person02_walking_d2_uncomp.avi", frames)
    write_dib_avi(root / "kth" / "person03_jogging_d1_uncomp.avi", frames)
    write_dib_avi(root / "kth" / "person03_boxing_d1_uncomp.avi", frames)
    (root / "kth" / "00sequences.txt").write_text("person02_walking_d2\tframes\t1-3, 4-6\n"
                                                   "person03_jogging_d1\tframes\t1-6\n")
    masks = {k: np.zeros((8, 8, 6), np.uint8) for k in ("daria_walk", "lena_run1", "lena_run2", "ido_bend")}
    sio.savemat(root / "weiz" / "classification_masks.mat", {"original_masks": masks})
    write_dib_avi(root / "weiz" / "daria_walk.avi", frames)


def test_combined_dataset_prefixes_and_keeps_environments(tmp_path):
    _write_combined(tmp_path)
    seqs = list_sequences(_combined_cfg(tmp_path), source="masks")
    got = {s.sequence_id: (s.subject, s.activity, s.environment) for s in seqs}
    assert got == {"kth_person02_walking_d2_1": ("kth_person02", "walk", "d2"),
                   "kth_person02_walking_d2_2": ("kth_person02", "walk", "d2"),
                   "kth_person03_jogging_d1_1": ("kth_person03", "jog", "d1"),
                   "weizmann_daria_walk": ("weizmann_daria", "walk", "weizmann"),
                   "weizmann_lena_run1": ("weizmann_lena", "run", "weizmann"),
                   "weizmann_lena_run2": ("weizmann_lena", "run", "weizmann")}  # no boxing, no bend
    by = {s.sequence_id: s for s in seqs}
    # masks for the Weizmann part (it has them), video for KTH (it has none)
    assert by["weizmann_lena_run1"].mask_file == tmp_path / "weiz" / "classification_masks.mat"
    assert by["weizmann_daria_walk"].video == tmp_path / "weiz" / "daria_walk.avi"
    assert by["kth_person02_walking_d2_2"].mask_file is None and by["kth_person02_walking_d2_2"].start == 3
    assert by["kth_person03_jogging_d1_1"].scene != by["weizmann_daria_walk"].scene
    # from video: the Weizmann part is its one video
    vid = list_sequences(_combined_cfg(tmp_path), source="video")
    assert sorted(s.sequence_id for s in vid if s.environment == "weizmann") == ["weizmann_daria_walk"]
    assert all(s.mask_file is None for s in vid)
    assert part_sources(_combined_cfg(tmp_path), "masks") == {"kth": "video", "weizmann": "masks"}
    assert part_sources(_combined_cfg(tmp_path), "video") == {"kth": "video", "weizmann": "video"}
    assert part_sources({"name": "weizmann"}, "masks") == {"weizmann": "masks"}


def test_combined_dataset_errors(tmp_path):
    _write_combined(tmp_path)
    with pytest.raises(DatasetError, match="unknown part 'ucf'"):
        list_sequences(_combined_cfg(tmp_path, parts={"kth": "kth", "ucf": "weiz"}))
    with pytest.raises(DatasetError, match=r"parts.weizmann = '\.\./x'"):
        list_sequences(_combined_cfg(tmp_path, parts={"kth": "kth", "weizmann": "../x"}))
    with pytest.raises(DatasetError, match="share a folder"):
        list_sequences(_combined_cfg(tmp_path, parts={"kth": "kth", "weizmann": "kth/"}))
    with pytest.raises(DatasetError, match="needs its own name"):
        list_sequences(_combined_cfg(tmp_path, name="kth"))
    with pytest.raises(FileNotFoundError, match=r"weizmann-dev: folder of part 'weizmann'.*dataset.parts.weizmann"):
        list_sequences(_combined_cfg(tmp_path, parts={"kth": "kth", "weizmann": "weizmann-dev"}))
    with pytest.raises(DatasetError, match=r"unknown activity name\(s\) \['sprint'\]"):
        list_sequences(_combined_cfg(tmp_path, activities=["walk", "sprint"]))
    with pytest.raises(DatasetError, match="part 'weizmann' has no sequences of the activities"):
        list_sequences(_combined_cfg(tmp_path, activities=["jog"]))
    with pytest.raises(DatasetError, match="no official silhouettes"):
        part_sources(_combined_cfg(tmp_path, parts={"kth": "kth"}), "masks")


def test_real_kth_plus_weizmann(kth_dir, weizmann_dir, tmp_path):
    """The real S3 data: the shared KTH clips and Weizmann masks under one root (links)."""
    (tmp_path / "kth").symlink_to(kth_dir, target_is_directory=True)
    (tmp_path / "weizmann-dev").symlink_to(weizmann_dir, target_is_directory=True)
    cfg = _combined_cfg(tmp_path, parts={"kth": "kth", "weizmann": "weizmann-dev"},
                        scenarios=["d1", "d2", "d3", "d4"])
    problems = []  # (the lines of the KTH clips not copied)
    seqs = list_sequences(cfg, source="masks", problems=problems)
    assert problems and all(p["sequence_id"].startswith("kth_") and "no clip" in p["reason"] for p in problems)
    assert Counter((s.environment == "weizmann", s.activity) for s in seqs) == {
        (False, "walk"): 28, (False, "run"): 24, (False, "jog"): 8,  # data README
        (True, "walk"): 7, (True, "run"): 7}  # 6 subjects, lena twice
    assert len({s.subject for s in seqs}) == 16 and len({s.sequence_id for s in seqs}) == len(seqs)
    assert {s.environment for s in seqs} == {"d1", "d2", "d3", "d4", "weizmann"}
