"""stages/recognise.py without a pipeline: reading mask folders and backgrounds, the arguments, and the
check of the templates' record against the configuration. The command end to end: tests/test_pipeline.py."""
from __future__ import annotations

import cv2
import numpy as np
import pytest

from stages._common import ConfigError
from stages.recognise import InputError, check_templates, parse_args, read_background, read_mask_folder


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


def test_arguments():
    a = parse_args(["v.avi", "--frames", "10:50", "--exclude-subject", "daria", "--exclude-subject", "eli"])
    assert a.frames == (10, 50) and a.exclude_subject == ["daria", "eli"] and a.match_fps and a.height == "auto"
    assert parse_args(["v.avi", "--frames", "5:"]).frames == (5, None)
    for bad in (["v.avi", "--frames", "9:10"], ["v.avi", "--frames", "a:b"], ["v.avi", "--fps", "0"],
                ["v.avi", "--height", "3"], ["a.avi", "b.avi", "--id", "x"]):
        with pytest.raises(SystemExit):
            parse_args(bad)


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
