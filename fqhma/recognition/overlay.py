"""The annotated video of a recognised query: its frames with the silhouette's outline, the tracked
skeleton (:mod:`fqhma.tracking.drawing`), the answer with its margin, the frame number and, beside the
picture, each joint's fuzzy qualitative state as a dial (the circle's states as ticks, the state the
angle is quantised to as a shaded sector, the angle as a needle).

:func:`write_overlay` writes it with OpenCV (``mp4v`` in ``.mp4``, ``MJPG`` in ``.avi``) with one
frame per input frame at the input's frame rate (a frame that frame-rate matching dropped shows the
working frame nearest it in time); :func:`write_gif` a small preview with Pillow (matplotlib's
dependency).
"""
from __future__ import annotations

import cv2
import numpy as np

from fqhma import skeleton as sk
from fqhma.fuzzy.circle import UnitCircle
from fqhma.io import atomic_path
from fqhma.tracking.drawing import draw_pose, landmarks_from_row

_OUTLINE = (60, 220, 255)   # silhouette outline, BGR
_TEXT = (255, 255, 255)
_PANEL = (32, 32, 32)
_SECTOR = (80, 160, 80)
FOURCC = {".mp4": "mp4v", ".avi": "MJPG"}


def _canvas(foot, k: int) -> np.ndarray:
    if foot.frames is not None:
        return foot.frames[k].copy()
    return np.where(foot.masks[k][..., None], np.uint8(170), np.uint8(40)).repeat(3, axis=2)


def dial(img, centre, radius: int, angle: float, circle: UnitCircle, label: str) -> None:
    """One joint's dial on ``img``: the orientation states as ticks at their crossings, the state of
    ``angle`` (radians, fqhma.skeleton's convention: 0 down, counter-clockwise) shaded, the needle."""
    cx, cy = centre
    qs = circle.orientation
    st = int(qs.state(circle.normalize_orientation(angle)))
    cross = np.concatenate([[0.0], qs.crossings(), [1.0]])

    def pt(v, r):  # normalised position on the circle -> image point (down = 0, turning counter-clockwise)
        a = (v - circle.orientation_shift) * sk.TWO_PI
        return int(round(cx + r * np.sin(a))), int(round(cy + r * np.cos(a)))

    lo, hi = cross[st - 1], cross[st]
    poly = [centre] + [pt(v, radius) for v in np.linspace(lo, hi, 12)]
    cv2.fillPoly(img, [np.array(poly, np.int32)], _SECTOR)
    cv2.circle(img, centre, radius, (150, 150, 150), 1, cv2.LINE_AA)
    for v in cross[1:-1]:
        cv2.line(img, pt(v, radius - 3), pt(v, radius), (150, 150, 150), 1)
    cv2.line(img, centre, pt(float(circle.normalize_orientation(angle)), radius), _TEXT, 1, cv2.LINE_AA)
    for k, text in enumerate((label, f"state {st}/{qs.n}")):
        cv2.putText(img, text, (cx - radius - 6, cy + radius + 11 + 11 * k), cv2.FONT_HERSHEY_SIMPLEX, 0.33,
                    _TEXT, 1, cv2.LINE_AA)


def render_frame(foot, an, k: int, source_frame: int, circle: UnitCircle, caption: str, scale: int = 3,
                 width_scale: float = 1.0) -> np.ndarray:
    """Working frame ``k`` annotated, BGR uint8, ``scale`` times the working size plus the dials' panel."""
    skel = sk.get_skeleton("full" if "knee2" in an.track.columns else "half")
    row = an.track.iloc[k]
    img = cv2.resize(_canvas(foot, k), None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
    m = cv2.resize(foot.masks[k].astype(np.uint8), None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
    contours, _ = cv2.findContours(m, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    cv2.drawContours(img, contours, -1, _OUTLINE, 1)
    height = float(row["len_trunk"]) / sk.PROPORTIONS["trunk"]
    radii = {s: 0.5 * float(v) for s, v in sk.segment_widths(height, width_scale).items()}
    draw_pose(img, landmarks_from_row(row, skel), skel, scale, radii, float(row["len_head_radius"]))
    lost = " LOST" if bool(row["lost"]) else ""
    cv2.putText(img, f"frame {source_frame}{lost}", (6, img.shape[0] - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                _TEXT, 1, cv2.LINE_AA)
    cv2.putText(img, caption, (6, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.5, _TEXT, 1, cv2.LINE_AA)
    # the dials: one per joint, three per row
    r, cols = 20, 3
    rows = -(-skel.n_joints // cols)
    pitch_x, pitch_y = 2 * r + 34, 2 * r + 36
    panel = np.full((max(img.shape[0], rows * pitch_y + 8), cols * pitch_x + 8, 3), _PANEL, np.uint8)
    for i, j in enumerate(skel.joints):
        gy, gx = divmod(i, cols)
        centre = (14 + r + gx * pitch_x, 8 + r + gy * pitch_y)
        if centre[1] + r + 24 < panel.shape[0]:
            dial(panel, centre, r, float(row[j]), circle, j)
    if panel.shape[0] > img.shape[0]:
        img = np.concatenate([img, np.full((panel.shape[0] - img.shape[0], img.shape[1], 3), _PANEL, np.uint8)])
    out = np.concatenate([img, panel], axis=1)
    return out[: out.shape[0] // 2 * 2, : out.shape[1] // 2 * 2]  # (even sizes for the codecs)


def _caption(recognition, labels, k) -> str:
    if labels is not None:
        return str(labels[k])
    if recognition is None:
        return ""
    return f"{recognition.activity} (margin {recognition.margin:.2f})" + (" ?" if recognition.novel else "")


def source_frames(foot) -> tuple[np.ndarray, float]:
    """For each input frame the working frame shown (nearest in time), and the input's frame rate."""
    idx = np.arange(len(foot.masks)) if foot.source_index is None else np.asarray(foot.source_index)
    n_src = int(foot.info.get("source_frames", idx.max() + 1))
    fps = float(foot.info.get("source_fps", foot.fps))
    shown = np.clip(np.searchsorted(idx, np.arange(n_src), side="right") - 1, 0, len(idx) - 1)
    nxt = np.minimum(shown + 1, len(idx) - 1)
    shown = np.where(np.abs(idx[nxt] - np.arange(n_src)) < np.abs(idx[shown] - np.arange(n_src)), nxt, shown)
    return shown, fps


def frames_iter(foot, an, circle=None, recognition=None, labels=None, scale=3, width_scale=1.0):
    circ = UnitCircle(**(circle or {}))
    shown, fps = source_frames(foot)
    start = int((foot.info.get("frames_range") or [0])[0])
    for i, k in enumerate(shown):
        yield render_frame(foot, an, int(k), start + i, circ, _caption(recognition, labels, int(k)), scale, width_scale)


def write_overlay(path, foot, an, circle=None, recognition=None, labels=None, scale: int = 3,
                  width_scale: float = 1.0) -> None:
    """Write the annotated video (atomically): one frame per input frame, at the input's frame rate."""
    from pathlib import Path

    path = Path(path)
    _, fps = source_frames(foot)
    fourcc = cv2.VideoWriter_fourcc(*FOURCC[path.suffix.lower()])
    with atomic_path(path, path.suffix) as tmp:
        writer = None
        try:
            for img in frames_iter(foot, an, circle, recognition, labels, scale, width_scale):
                if writer is None:
                    writer = cv2.VideoWriter(str(tmp), fourcc, fps, (img.shape[1], img.shape[0]))
                    if not writer.isOpened():
                        raise ValueError(f"{path}: OpenCV cannot write {FOURCC[path.suffix.lower()]} video")
                writer.write(img)
        finally:
            if writer is not None:
                writer.release()


def write_gif(path, foot, an, circle=None, recognition=None, labels=None, max_frames: int = 60,
              width_scale: float = 1.0, scale: int = 2) -> None:
    """A small animated preview (at most ``max_frames`` frames, evenly spaced, real-time speed)."""
    from pathlib import Path

    from PIL import Image

    imgs = list(frames_iter(foot, an, circle, recognition, labels, scale, width_scale))
    _, fps = source_frames(foot)
    every = max(1, -(-len(imgs) // max_frames))
    pics = [Image.fromarray(im[:, :, ::-1]).quantize(64) for im in imgs[::every]]
    path = Path(path)
    with atomic_path(path, ".gif") as tmp:
        pics[0].save(tmp, save_all=True, append_images=pics[1:], duration=int(round(1000 * every / fps)), loop=0)
