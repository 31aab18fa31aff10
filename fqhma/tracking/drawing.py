"""Contact sheets: frames with the tracked skeleton drawn over the silhouette (or the video frame).

Colours (BGR, OpenCV): side 1 limbs red, side 2 limbs blue, trunk and head green; the drawn model's
outline (capsules of fqhma.skeleton's widths) in yellow.
"""
from __future__ import annotations

import cv2
import numpy as np

from fqhma.tracking import likelihood as lk
from fqhma import skeleton as sk
from fqhma.io import atomic_path

_SIDE1 = (40, 40, 230)
_SIDE2 = (230, 120, 30)
_TRUNK = (40, 200, 40)
_OUTLINE = (0, 230, 230)


def _canvas(background, scale: int) -> np.ndarray:
    b = np.asarray(background)
    if b.ndim == 2:  # silhouette: white on dark grey
        img = np.where(b.astype(bool)[..., None], np.uint8(200), np.uint8(40)).repeat(3, axis=2)
    elif b.ndim == 3 and b.shape[2] == 3:
        img = b.astype(np.uint8)
    else:
        raise ValueError(f"background must be (H, W) or (H, W, 3), got {b.shape}")
    return cv2.resize(img, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)


def landmarks_from_row(row, skeleton: sk.Skeleton) -> dict:
    """Landmark -> (x, y) image pixels from a tracks/truth row (mapping with ``<L>_x, <L>_y``)."""
    return {L: (float(row[f"{L}_x"]), float(row[f"{L}_y"])) for L in skeleton.landmarks + ("H", "Hd")}


def draw_pose(canvas: np.ndarray, landmarks: dict, skeleton: sk.Skeleton, scale: int = 1,
              radii: dict | None = None, head_radius: float | None = None) -> np.ndarray:
    """Draw the skeleton (lines, joints, head) on ``canvas`` (BGR uint8, already ``scale`` x the image);
    with ``radii`` (segment -> px) also the drawn model's outline. Returns ``canvas``."""
    def pt(name):
        # pixel centres are at integer coordinates: shift by half a pixel into the scaled canvas
        x, y = landmarks[name]
        return (int(round((x + 0.5) * scale)), int(round((y + 0.5) * scale)))

    caps = sk.capsules(skeleton)
    if radii is not None:
        H, W = canvas.shape[0] // scale, canvas.shape[1] // scale
        arr = np.array([[*landmarks[a], *landmarks[b], radii[k]] for k, a, b in caps]
                       + ([[*landmarks["Hd"], *landmarks["Hd"], head_radius]] if head_radius else []))
        m = lk.rasterize(arr, (H, W)).astype(np.uint8)
        m = cv2.resize(m, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
        contours, _ = cv2.findContours(m, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        cv2.drawContours(canvas, contours, -1, _OUTLINE, 1)
    for k, a, b in caps:
        color = _TRUNK if k == "trunk" else _SIDE2 if b.endswith("2") else _SIDE1
        cv2.line(canvas, pt(a), pt(b), color, max(1, scale // 2 + 1), cv2.LINE_AA)
    for name in skeleton.landmarks + ("H",):
        cv2.circle(canvas, pt(name), max(1, scale), (255, 255, 255), -1, cv2.LINE_AA)
    if head_radius:
        cv2.circle(canvas, pt("Hd"), int(round(head_radius * scale)), _TRUNK, 1, cv2.LINE_AA)
    return canvas


def contact_sheet(backgrounds, poses, skeleton: sk.Skeleton, labels=None, cols: int = 6, scale: int = 2,
                  radii: dict | None = None, head_radius: float | None = None) -> np.ndarray:
    """Grid (BGR uint8) of ``backgrounds`` (each (H, W) mask or (H, W, 3) frame) with ``poses``
    (landmark dicts, image pixels) drawn over them; ``labels`` are written in each tile's corner."""
    tiles = []
    for i, (bg, lm) in enumerate(zip(backgrounds, poses)):
        c = draw_pose(_canvas(bg, scale), lm, skeleton, scale, radii, head_radius)
        if labels is not None:
            cv2.putText(c, str(labels[i]), (3, 12), cv2.FONT_HERSHEY_SIMPLEX, 0.35, (255, 255, 255), 1,
                        cv2.LINE_AA)
        tiles.append(c)
    if not tiles:
        raise ValueError("contact sheet needs at least one frame")
    h, w = tiles[0].shape[:2]
    rows = -(-len(tiles) // cols)
    sheet = np.full((rows * (h + 2), cols * (w + 2), 3), 255, np.uint8)
    for i, t in enumerate(tiles):
        r, c = divmod(i, cols)
        sheet[r * (h + 2):r * (h + 2) + h, c * (w + 2):c * (w + 2) + w] = t
    return sheet


def track_contact_sheet(masks: np.ndarray, track, skeleton_name: str, n: int = 12, cols: int = 6,
                        scale: int = 2, width_scale: float = 1.0, title: str = "") -> np.ndarray:
    """Contact sheet of ``n`` evenly spaced frames of one sequence: ``masks`` (T, H, W) and its track
    rows (a DataFrame with the tracks' columns, ordered by frame)."""
    skel = sk.get_skeleton(skeleton_name)
    T = len(masks)
    idx = np.unique(np.linspace(0, T - 1, min(n, T)).round().astype(int))
    rows = [track.iloc[i] for i in idx]
    height = float(rows[0]["len_trunk"]) / sk.PROPORTIONS["trunk"]
    radii = {k: 0.5 * float(v) for k, v in sk.segment_widths(height, width_scale).items()}
    labels = [f"{title} {i} iou {r['iou']:.2f}" + (" LOST" if r["lost"] else "") for i, r in zip(idx, rows)]
    return contact_sheet([masks[i] for i in idx], [landmarks_from_row(r, skel) for r in rows], skel,
                         labels, cols, scale, radii, float(rows[0]["len_head_radius"]))


def write_png(path, image: np.ndarray) -> None:
    """Write a BGR uint8 image as PNG, atomically."""
    ok, buf = cv2.imencode(".png", image)
    if not ok:
        raise ValueError(f"{path}: PNG encoding failed")
    with atomic_path(path, ".png") as tmp:
        tmp.write_bytes(buf.tobytes())
