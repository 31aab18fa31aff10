"""fqhma.recognition.inputs and .templates without a pipeline: reading mask folders and backgrounds,
checking inputs before any work, the check of the templates' record against the configuration, and
the tracker runs of a query. The command end to end: tests/stages/test_pipeline.py."""
from __future__ import annotations

import cv2
import numpy as np
import pytest

from fqhma.config import ConfigError
from fqhma.recognition.inputs import (FootageOptions, InputError, inspect_input, read_background, read_footage,
                                      read_mask_folder)
from fqhma.recognition.templates import check_templates


def test_read_mask_folder_in_name_order(tmp_path):
    rng = np.random.default_rng(0)
    masks = rng.random((4, 20, 30)) > 0.5
    for i, m in enumerate(masks):  # names sort as frames; the non-image file is ignored
        cv2.imwrite(str(tmp_path / f"f{i:03d}.png"), m.astype(np.uint8) * 255)
    (tmp_path / "notes.txt").write_text("not a mask")
    np.testing.assert_array_equal(read_mask_folder(tmp_path), masks)


def test_read_mask_folder_errors_name_the_file(tmp_path):
    with pytest.raises(InputError, match="no mask images"):
        read_mask_folder(tmp_path)
    cv2.imwrite(str(tmp_path / "a.png"), np.zeros((20, 30), np.uint8))
    cv2.imwrite(str(tmp_path / "b.png"), np.zeros((21, 30), np.uint8))
    with pytest.raises(InputError, match=r"b\.png: 30x21 px"):
        read_mask_folder(tmp_path)
    (tmp_path / "b.png").write_bytes(b"not a png")
    with pytest.raises(InputError, match=r"b\.png: not a readable image"):
        read_mask_folder(tmp_path)


def test_read_background_scales_an_image_and_refuses_another_aspect(tmp_path):
    img = np.full((72, 90, 3), 100, np.uint8)
    cv2.imwrite(str(tmp_path / "bg.png"), img)
    bg = read_background(tmp_path / "bg.png", (144, 180))
    assert bg.shape == (144, 180, 3) and bg.dtype == np.float32 and np.allclose(bg, 100)
    with pytest.raises(InputError, match="aspect"):
        read_background(tmp_path / "bg.png", (144, 300))
    with pytest.raises(InputError, match="no such background"):
        read_background(tmp_path / "none.png", (144, 180))


def test_check_templates_names_the_differing_key():
    info = {"m": 24, "r": 16, "s": 12, "kappa0": 5.0, "skeleton": "full", "sides": "sorted",
            "symmetry_joints": ["hip", "knee"], "velocity_features": {"hip_speed_weight": 4.0}}
    circle = {"r": 16, "s": 12, "kappa0": 5.0}
    qnt = {"m": 24, "sides": "sorted", "symmetry_joints": ("hip", "knee"), "hip_speed_weight": 4}
    check_templates(info, circle, qnt, "full")  # equal (a tuple is a list, 4 is 4.0)
    with pytest.raises(ConfigError, match="r = 16.*says 8"):
        check_templates(info, {**circle, "r": 8}, qnt, "full")
    with pytest.raises(ConfigError, match="hip_speed_weight"):
        check_templates(info, circle, {**qnt, "hip_speed_weight": 2.0}, "full")
    with pytest.raises(ConfigError, match="skeleton"):
        check_templates(info, circle, qnt, "half")


def _scene(T=40, H=144, W=180, fps=50.0):
    """A grey scene with a dark box walking across it: frames, the empty background, the box's masks."""
    bg = np.full((H, W, 3), 170, np.uint8)
    bg[:, :, 1] = 150
    frames = np.repeat(bg[None], T, axis=0)
    masks = np.zeros((T, H, W), bool)
    for t in range(T):
        x = 10 + 3 * t
        frames[t, 40:110, x:x + 18] = 30
        masks[t, 40:110, x:x + 18] = True
    return frames, bg, masks, fps


def _args(*argv):
    """FootageOptions from the command's arguments."""
    from fqhma.cli import parse_args

    a = parse_args(["recognise", "in.avi", *argv])
    return FootageOptions(a.background, a.frames, a.fps, a.match_fps, a.height)


def silhouettes(path, options, extract, fps, height):
    f = read_footage(path, options, extract, fps, height)
    return f.masks, f.info


@pytest.fixture
def extract_params():
    from omegaconf import OmegaConf

    from fqhma.data.silhouettes import subtraction_params
    from tests.conftest import ROOT

    return subtraction_params(OmegaConf.load(ROOT / "params.yaml"))


def test_silhouettes_of_a_video_at_the_templates_rate_and_size(tmp_path, extract_params):
    from fqhma.data.silhouettes import iou
    from fqhma.data.video import write_dib_avi

    frames, bg, masks, fps = _scene()
    video = tmp_path / "walk.avi"
    write_dib_avi(video, frames, fps=fps)
    m, info = silhouettes(video, _args(), extract_params, 25.0, 144)
    assert m.shape == (20, 144, 180) and info["source_fps"] == 50.0 and info["fps"] == 25.0
    assert iou(m, masks[::2]).mean() > 0.9  # 50 -> 25 frames/s: every other frame
    # a frame range (0-based, end excluded) of the source, then the rate; a numeric height
    m, info = silhouettes(video, _args("--frames", "10:30", "--height", "72"), extract_params, 25.0, 144)
    assert m.shape == (10, 72, 90) and info["frames_range"] == [10, 30]
    assert iou(m[0], masks[10, ::2, ::2]).mean() > 0.8
    # the templates' rate kept out: every frame; auto height never enlarges
    m, info = silhouettes(video, _args("--no-match-fps"), extract_params, 25.0, 288)
    assert m.shape == (40, 144, 180) and info["fps"] == 50.0
    # an empty-scene image: segmented against it
    cv2.imwrite(str(tmp_path / "empty.png"), bg)
    m, info = silhouettes(video, _args("--background", str(tmp_path / "empty.png")), extract_params, 25.0, 144)
    assert info["silhouettes"].startswith("against") and iou(m, masks[::2]).mean() > 0.9
    with pytest.raises(InputError, match="leaves 1 frame"):
        silhouettes(video, _args("--frames", "39:"), extract_params, 25.0, 144)


@pytest.mark.parametrize("scale", [1, 2])
def test_a_background_video_repairs_the_median_of_a_body_that_stays_in_place(tmp_path, extract_params, scale,
                                                                            monkeypatch):
    """--background given a video: its median (the scene, the walker gone) repairs the median of a video
    in which the body never leaves its place (there the median holds the body, and its silhouette
    is lost), as the extract stage's donors do; with extract.donors = 0 that is refused with the reason.
    ``scale`` 2: both videos twice the templates' height, brought down to it."""
    from dataclasses import replace

    import fqhma.data.silhouettes
    from fqhma.data.silhouettes import iou
    from fqhma.data.video import write_dib_avi

    given = []
    extract = fqhma.data.silhouettes.extract_silhouettes

    def spy(frames, params, **kw):
        given.append(kw.get("donors"))
        return extract(frames, params, **kw)

    monkeypatch.setattr(fqhma.data.silhouettes, "extract_silhouettes", spy)
    rng = np.random.default_rng(0)
    T, H, W = 40, 144, 180
    scene = np.clip(120 + 60 * rng.random((H // 8, W // 8, 3)), 0, 255).astype(np.uint8)  # a textured wall
    scene = cv2.resize(scene, (W, H), interpolation=cv2.INTER_LINEAR)
    walker = np.repeat(scene[None], T, axis=0)
    for t in range(T):  # another person crossing the same scene
        walker[t, 40:110, 10 + 3 * t:28 + 3 * t] = 30
    still = np.repeat(scene[None], T, axis=0)
    masks = np.zeros((T, H, W), bool)
    for t in range(T):  # a body in place, one arm up and down
        masks[t, 40:110, 80:98] = True
        arm = 45 + int(20 * abs(np.sin(0.3 * t)))
        masks[t, arm:arm + 25, 98:103] = True
    still[masks] = 30
    big = lambda v: np.repeat(np.repeat(v, scale, axis=1), scale, axis=2)  # noqa: E731
    write_dib_avi(tmp_path / "still.avi", big(still), fps=25.0)
    write_dib_avi(tmp_path / "walker.avi", big(walker), fps=25.0)
    alone, info = silhouettes(tmp_path / "still.avi", _args(), extract_params, 25.0, 144)
    from fqhma.recognition.inputs import IN_PLACE

    # (from the video alone: a trunk that never moves is part of every background it can give)
    assert info["silhouettes"] == IN_PLACE and given == [None]
    assert alone.shape == masks.shape and iou(alone, masks).mean() < 0.5
    m, info = silhouettes(tmp_path / "still.avi", _args("--background", str(tmp_path / "walker.avi")),
                          extract_params, 25.0, 144)
    assert info["silhouettes"] == f"against the video's median background repaired from {tmp_path / 'walker.avi'}"
    assert m.shape == masks.shape and iou(m, masks).mean() > 0.9
    # the donor is the background video's median, at the frames' size
    assert len(given) == 2 and len(given[1]) == 1 and given[1][0].shape == (H, W, 3)
    assert np.abs(given[1][0].astype(float) - scene).mean() < 3.0
    with pytest.raises(InputError, match="donors = 0"):
        silhouettes(tmp_path / "still.avi", _args("--background", str(tmp_path / "walker.avi")),
                    (replace(extract_params[0], donors=0), *extract_params[1:]), 25.0, 144)


def test_silhouettes_of_a_mask_folder_and_file(tmp_path, extract_params):
    from fqhma.io import save_masks

    _, _, masks, _ = _scene(T=12)
    folder = tmp_path / "masks"
    folder.mkdir()
    for i, m in enumerate(masks):  # unpadded numbers: frame_10 after frame_9
        cv2.imwrite(str(folder / f"frame_{i}.png"), m.astype(np.uint8) * 255)
    got, info = silhouettes(folder, _args("--fps", "25"), extract_params, 25.0, 144)
    np.testing.assert_array_equal(got, masks)
    assert info["silhouettes"] == "given"
    save_masks(tmp_path / "m.npz", masks)
    got, _ = silhouettes(tmp_path / "m.npz", _args("--height", "72"), extract_params, 25.0, 144)
    assert got.shape == (12, 72, 90)
    with pytest.raises(InputError, match="applies to videos"):
        silhouettes(folder, _args("--background", "x.png"), extract_params, 25.0, 144)


EXECUTORS = [("processes", 2)]
try:
    import distributed  # noqa: F401

    EXECUTORS += [("dask", 1)]
except ImportError:
    pass


@pytest.mark.parametrize("executor,n_jobs", EXECUTORS, ids=lambda v: str(v))
def test_a_querys_runs_tracked_on_an_executor_are_the_serial_ones(executor, n_jobs):
    """track_runs: the tracking.runs tracks of a query, seeded as the track stage seeds them (run r of
    sequence q is fqhma.tracking.seeds.run_seed(seed, q, r)); on fqhma.compute's executors (the ones the
    command opens: a process pool, a local dask cluster) they come out the same, in order, from one map."""
    from omegaconf import OmegaConf

    from fqhma.compute import Compute
    from fqhma.compute import executor as open_executor
    from fqhma.recognition.footage import track_runs
    from fqhma.tracking.filter import TrackerParams, track_sequence, tracking_params
    from fqhma.tracking.seeds import run_seed
    from tests.conftest import ROOT

    cfg = OmegaConf.load(ROOT / "params.yaml")
    cfg.tracking.particles, cfg.tracking.runs = 40, 3
    cfg.tracking.init.samples, cfg.tracking.init.rounds = 200, 1
    tp = tracking_params(cfg)
    _, _, masks, _ = _scene(T=6)
    serial = track_runs(masks, tp, "q")
    assert len(serial) == 3
    direct = track_sequence(masks, TrackerParams.from_dict(tp["params"]), run_seed(tp["seed"], "q", 2))
    for k in direct:
        np.testing.assert_array_equal(serial[2][k], direct[k])
    assert not np.array_equal(serial[0]["tx"], serial[1]["tx"])  # the runs differ
    calls = []

    class Spy:  # the executor's map, counted
        def __init__(self, ex):
            self.ex = ex

        def map(self, fn, jobs):
            calls.append(len(jobs))
            return self.ex.map(fn, jobs)

    with open_executor(Compute(executor, None, n_jobs), n_tasks=tp["runs"]) as ex:
        assert type(ex).__name__ == {"processes": "Processes", "dask": "Dask"}[executor]
        parallel = track_runs(masks, tp, "q", Spy(ex))
    assert calls == [3]
    for a, b in zip(serial, parallel, strict=True):
        assert a.keys() == b.keys()
        for k in a:
            np.testing.assert_array_equal(a[k], b[k])


def test_inspect_input_refuses_before_any_decoding(tmp_path):
    """Checked without decoding: a missing file, a single image (not a motion), a --frames range that
    starts past the end or leaves one frame, --background given with masks; a good video passes with
    its frame count and rate."""
    from fqhma.data.video import write_dib_avi
    from fqhma.io import save_masks

    frames, bg, masks, fps = _scene(T=12)
    video = tmp_path / "walk.avi"
    write_dib_avi(video, frames, fps=fps)
    info = inspect_input(video)
    assert (info.kind, info.n_frames, info.fps, info.width, info.height) == ("video", 12, 50.0, 180, 144)
    png = tmp_path / "still.png"
    cv2.imwrite(str(png), bg)
    with pytest.raises(InputError, match=r"still\.png: a single image is not a motion"):
        inspect_input(png)
    with pytest.raises(InputError, match="no such file"):
        inspect_input(tmp_path / "none.avi")
    with pytest.raises(InputError, match="starts at 20, the input has 12"):
        inspect_input(video, FootageOptions(frames=(20, None)))
    with pytest.raises(InputError, match="leaves 1 frame"):
        inspect_input(video, FootageOptions(frames=(11, None)))
    save_masks(tmp_path / "m.npz", masks)
    assert inspect_input(tmp_path / "m.npz").n_frames == 12
    with pytest.raises(InputError, match="applies to videos"):
        inspect_input(tmp_path / "m.npz", FootageOptions(background=png))
    (tmp_path / "text.avi").write_text("not a video")
    with pytest.raises(InputError, match="text.avi"):
        inspect_input(tmp_path / "text.avi")
    save_masks(tmp_path / "one.npz", masks[:1])
    with pytest.raises(InputError, match="1 frame: a motion needs at least 2"):
        inspect_input(tmp_path / "one.npz")


def test_templates_of_a_set_without_a_subject():
    import pandas as pd

    from fqhma.recognition.templates import select

    ids = pd.DataFrame({"subject": ["a", "a", "b", "b"], "activity": ["walk", "run", "walk", "jack"],
                        "environment": ["A", "A", "B", "A"]})
    sets = {"s": {"activities": ["walk", "run"], "train_environments": ["A"]}}
    assert select(ids, sets, "s").tolist() == [True, True, False, False]
    assert select(ids, None, None, ["a"]).tolist() == [False, False, True, True]
    with pytest.raises(ConfigError, match="no templates left"):
        select(ids, sets, "s", ["a"])
    with pytest.raises(ConfigError, match="is not a key of dataset.sets"):
        select(ids, sets, "t")
    with pytest.raises(ConfigError, match="no template has that subject"):
        select(ids, sets, None, ["c"])
