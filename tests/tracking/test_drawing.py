"""fqhma.tracking.drawing: contact sheets draw the skeleton where the landmarks are, and PNGs round-trip."""
from __future__ import annotations

import cv2
import numpy as np

from fqhma import skeleton as sk
from fqhma.tracking import drawing as vz
from tests.tracking.test_tracking import walk_truth


def test_contact_sheet_layout_and_drawing(tmp_path):
    masks, truth = walk_truth(8)
    full = sk.get_skeleton("full")
    poses = [vz.landmarks_from_row(truth.iloc[i], full) for i in range(5)]
    sheet = vz.contact_sheet(list(masks[:5]), poses, full, labels=list(range(5)), cols=3, scale=2)
    H, W = masks.shape[1:]
    assert sheet.shape == (2 * (2 * H + 2), 3 * (2 * W + 2), 3) and sheet.dtype == np.uint8
    # a joint marker (white) sits on every landmark of the first tile, e.g. the hip and the ankle
    for name in ("H", "A", "W2"):
        x, y = poses[0][name]
        c, r = int(round((x + 0.5) * 2)), int(round((y + 0.5) * 2))
        assert (sheet[r - 1:r + 2, c - 1:c + 2] == 255).all(axis=-1).any(), name
    # far from the body the tile is the background grey
    assert (sheet[2, 2] == 40).all()
    p = tmp_path / "s.png"
    vz.write_png(p, sheet)
    assert (cv2.imread(str(p)) == sheet).all()


def test_track_contact_sheet_from_track_rows():
    masks, truth = walk_truth(10)
    t = truth.copy()
    for k, v in sk.segment_lengths(80.0).items():
        t[f"len_{k}"] = float(v)
    t["iou"], t["lost"] = 0.9, False
    t.loc[3, "lost"] = True
    sheet = vz.track_contact_sheet(masks, t, "full", n=4, cols=4, scale=1)
    assert sheet.shape[0] == masks.shape[1] + 2 and sheet.shape[1] == 4 * (masks.shape[2] + 2)
    # the model outline (yellow) is drawn
    assert ((sheet[..., 0] < 50) & (sheet[..., 1] > 200) & (sheet[..., 2] > 200)).any()
