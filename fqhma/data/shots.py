"""Shot (scene-cut) detection on decoded frames: where a video joins clips of different scenes.

The measure (:func:`histogram_distances`) is the Bhattacharyya distance between the colour
histograms of consecutive frames, as OpenCV's ``cv2.compareHist(h1, h2, cv2.HISTCMP_BHATTACHARYYA)``
gives it for normalised histograms (``sqrt(1 - sum sqrt(p q))``, 0 for equal histograms, 1 for
disjoint ones). Each frame's histogram has ``bins`` bins per colour channel and is taken in each cell
of a ``grid`` x ``grid`` partition of the frame; a frame's distance is the mean over the cells. A
histogram does not see where a colour is, so a person moving, a camera shaking or zooming, changes it
little; a slow change of light moves it a little every frame; a cut to another scene (another place,
framing or light) moves it at once.

Silhouettes (a mask input) show no scene; there the measure is how far the silhouette jumps between
frames (:func:`silhouette_distances`, in body heights): a cut puts the next clip's person elsewhere or
at another size. A cut that leaves the silhouette where it was is not found there, and harms little:
the tracker follows it. (A video's own silhouettes, taken against a background, jump too often, with
a shadow or a part of the body missed, to be searched for cuts this way; two takes of one scene in
one light, alike to a histogram, stay one shot.)

The threshold is adaptive (:func:`detect_cuts`): frame ``t`` starts a new shot when its distance to
frame ``t - 1`` exceeds ``floor`` (masks: ``jump``) and ``ratio`` times the median distance of the
``history`` frames before it in its shot (the history starts again at each cut), and the shot it
ends has at least ``min_frames`` frames. The rule is causal: a frame is decided when it arrives, so a
stream (:class:`CutDetector`) finds the same cuts as the whole clip.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fqhma.config import check_fields, integer, number, param

#: Frames per block when histogramming (bounds the memory of the bin indices: block x H x W int64).
BLOCK = 128


@dataclass(frozen=True)
class ShotParams:
    """The cut detector's parameters (``fqhma segment --shot-*``); frames are those the detector is
    given (the working frames: the templates' rate). The defaults were chosen on synthetic clips
    (``benchmarks/shot_defaults.py``, docs/footage.md "Scene cuts")."""

    bins: int = param(16, integer(2, 64, unit="bins per colour channel"))
    grid: int = param(1, integer(1, 8, unit="cells per side of the frame"))
    ratio: float = param(3.0, number(1, lo_open=True, unit="times the running median distance"))
    floor: float = param(0.06, number(0, 1, hi_open=True, unit="Bhattacharyya distance"))
    jump: float = param(0.3, number(0, lo_open=True, unit="body heights"))
    history: int = param(12, integer(2, unit="frames"))
    min_frames: int = param(8, integer(2, unit="frames"))

    def __post_init__(self):
        check_fields(self)


#: One line per parameter for ``--help`` (meaning; the units and range come from the field's check).
HELP = {
    "bins": "histogram bins per colour channel",
    "grid": "the frame is cut into grid x grid cells, each with its histogram",
    "ratio": "a cut's distance exceeds this many times the median of the frames before it",
    "floor": "and exceeds this (Bhattacharyya distance, 0-1)",
    "jump": "masks: a cut moves the silhouette more than this (body heights; as --shot-floor for frames)",
    "history": "frames whose median distance the ratio refers to",
    "min_frames": "shortest shot (frames): a cut closer than this to the previous one is ignored",
}


def frame_histograms(frames: np.ndarray, bins: int = 8, grid: int = 1) -> np.ndarray:
    """Normalised colour histograms ``(T, grid * grid, bins ** 3)`` float64 of frames ``(T, H, W, 3)``
    uint8 (any channel order): per cell of a ``grid`` x ``grid`` partition (row-major; cell edges at
    ``floor(i H / grid)``), the fraction of its pixels in each bin (bin of a value ``v``:
    ``floor(v bins / 256)``, as ``cv2.calcHist`` with ``ranges [0, 256]``)."""
    frames = np.asarray(frames)
    if frames.ndim != 4 or frames.shape[-1] != 3 or frames.dtype != np.uint8:
        raise ValueError(f"frames must be (T, H, W, 3) uint8, got {frames.shape} {frames.dtype}")
    T, H, W, _ = frames.shape
    if min(H, W) < grid:
        raise ValueError(f"a {W}x{H} frame cannot be cut into {grid} x {grid} cells")
    cells = grid * grid
    nb = bins ** 3
    rows = np.repeat(np.arange(grid), np.diff(np.arange(grid + 1) * H // grid))   # cell row of each pixel row
    cols = np.repeat(np.arange(grid), np.diff(np.arange(grid + 1) * W // grid))
    cell = (rows[:, None] * grid + cols[None, :]).astype(np.int64)          # (H, W)
    size = np.bincount(cell.ravel(), minlength=cells).astype(np.float64)    # pixels per cell
    out = np.empty((T, cells, nb))
    for a in range(0, T, BLOCK):
        f = frames[a:a + BLOCK].astype(np.int64) * bins >> 8                # (n, H, W, 3) bin per channel
        code = (f[..., 0] * bins + f[..., 1]) * bins + f[..., 2]
        n = len(f)
        idx = (np.arange(n)[:, None, None] * cells + cell[None]) * nb + code
        out[a:a + n] = np.bincount(idx.ravel(), minlength=n * cells * nb).reshape(n, cells, nb)
    return out / size[None, :, None]


def bhattacharyya(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Bhattacharyya distance ``sqrt(1 - sum sqrt(p q))`` over the last axis of normalised histograms
    (``cv2.HISTCMP_BHATTACHARYYA``), in [0, 1]."""
    bc = np.sqrt(p * q).sum(axis=-1)
    return np.sqrt(np.clip(1.0 - bc, 0.0, 1.0))


def histogram_distances(frames: np.ndarray, bins: int = 8, grid: int = 1) -> np.ndarray:
    """``(T,)`` distances of each frame to the one before (Bhattacharyya distance of their colour
    histograms, the mean over the grid's cells; 0 for the first frame)."""
    h = frame_histograms(frames, bins, grid)
    d = np.zeros(len(h))
    if len(h) > 1:
        d[1:] = bhattacharyya(h[1:], h[:-1]).mean(axis=1)
    return d


def silhouette_features(masks: np.ndarray) -> np.ndarray:
    """``(T, 3)`` per frame of bool masks ``(T, H, W)``: the silhouette's centroid x, y and its height
    (rows from its top to its bottom), px; NaN where a frame has no foreground."""
    masks = np.asarray(masks, bool)
    if masks.ndim != 3:
        raise ValueError(f"masks must be (T, H, W), got shape {masks.shape}")
    H, W = masks.shape[1:]
    area = masks.sum((1, 2)).astype(float)
    rows, cols = masks.any(2), masks.sum(1)
    with np.errstate(invalid="ignore", divide="ignore"):
        cx = (cols * np.arange(W)).sum(1) / area
        cy = (masks.sum(2) * np.arange(H)).sum(1) / area
    height = (H - rows[:, ::-1].argmax(1) - rows.argmax(1)).astype(float)
    out = np.stack([cx, cy, height], axis=1)
    out[area == 0] = np.nan
    return out


def feature_distances(f: np.ndarray) -> np.ndarray:
    """``(T,)`` distances of each frame's silhouette (:func:`silhouette_features`) to the one before, in
    body heights: the centroid's move over the larger of the two heights plus ``|log|`` of the heights'
    ratio; 0 for the first frame and next to a frame without a silhouette (nothing to compare)."""
    f = np.asarray(f, float)
    d = np.zeros(len(f))
    if len(f) > 1:
        a, b = f[:-1], f[1:]
        h = np.maximum(a[:, 2], b[:, 2])
        with np.errstate(invalid="ignore", divide="ignore"):
            step = np.hypot(b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]) / h + np.abs(np.log(b[:, 2] / a[:, 2]))
        d[1:] = np.nan_to_num(step, nan=0.0, posinf=0.0)
    return d


def silhouette_distances(masks: np.ndarray) -> np.ndarray:
    """``(T,)`` body heights each frame's silhouette moved from the one before (:func:`feature_distances`)."""
    return feature_distances(silhouette_features(masks))


def cut_thresholds(d: np.ndarray, ratio: float, floor: float, history: int) -> np.ndarray:
    """``(T,)`` thresholds of distances ``d``: ``max(floor, ratio * median(d[t - history : t]))``, the
    median over the distances available before ``t`` from ``d[1]`` on (``d[0]`` is no distance: the
    first frame's, or a cut's); ``floor`` alone where there are none."""
    d = np.asarray(d, float)
    T = len(d)
    pad = np.concatenate([np.full(history, np.nan), d])
    pad[history] = np.nan
    win = np.lib.stride_tricks.sliding_window_view(pad[:-1], history)[:T]   # win[t] = d[t - history : t]
    some = ~np.isnan(win).all(axis=1)
    med = np.zeros(T)
    med[some] = np.nanmedian(win[some], axis=1)
    return np.maximum(floor, ratio * med)


def detect_cuts(d: np.ndarray, params: ShotParams = ShotParams(), floor: float | None = None) -> np.ndarray:
    """The cuts of distances ``d`` (:func:`histogram_distances`; :func:`silhouette_distances` with
    ``floor = params.jump``): frame indices ``t`` (int64, ascending) where a new shot starts: ``d[t]``
    above :func:`cut_thresholds` of the current shot's distances (the history starts again after each
    cut: a shot's own variation is what a cut is measured against), at least ``params.min_frames``
    frames after the shot's first frame. ``floor``: None for ``params.floor``."""
    d = np.asarray(d, float)
    floor = params.floor if floor is None else floor
    cuts, last = [], 0
    while True:                                 # (once per cut, not per frame)
        thr = cut_thresholds(d[last:], params.ratio, floor, params.history)
        over = np.flatnonzero(d[last:] > thr)
        over = over[over >= params.min_frames]
        if over.size == 0:
            return np.asarray(cuts, np.int64)
        last += int(over[0])
        cuts.append(last)


def shot_cuts(frames: np.ndarray, params: ShotParams = ShotParams()) -> np.ndarray:
    """The cuts (first frames of the shots after the first) of frames ``(T, H, W, 3)`` uint8 (colour
    histograms), or of silhouettes ``(T, H, W)`` bool (their jumps: masks show no scene; a cut that
    leaves the silhouette in place is not found, and harms little: the tracker follows it)."""
    frames = np.asarray(frames)
    if frames.dtype == bool:
        return detect_cuts(silhouette_distances(frames), params, params.jump)
    return detect_cuts(histogram_distances(frames, params.bins, params.grid), params)


def shot_bounds(cuts, n_frames: int) -> np.ndarray:
    """``(n_shots, 2)`` frame bounds ``[start, stop)`` of the shots that ``cuts`` make of ``n_frames``."""
    edges = np.concatenate([[0], np.asarray(cuts, np.int64), [n_frames]])
    return np.stack([edges[:-1], edges[1:]], axis=1)


class CutDetector:
    """:func:`shot_cuts` frame by frame, for a stream: :meth:`push` a frame (uint8 (H, W, 3)) or a mask
    (bool (H, W)), get True when it starts a new shot. The same decisions as :func:`shot_cuts` on the
    frames pushed."""

    def __init__(self, params: ShotParams = ShotParams()):
        self.params = params
        self.prev = None            # the last frame's histograms or silhouette features
        self.d = []                 # the current shot's last ``history`` distances
        self.n = 0                  # frames pushed
        self.last = 0               # the last cut (or 0)

    def push(self, frame: np.ndarray) -> bool:
        p = self.params
        frame = np.asarray(frame)
        mask = frame.dtype == bool
        f = silhouette_features(frame[None])[0] if mask else frame_histograms(frame[None], p.bins, p.grid)[0]
        t, prev, self.prev = self.n, self.prev, f
        self.n += 1
        if prev is None:
            return False
        d = float(feature_distances(np.stack([prev, f]))[1] if mask else bhattacharyya(f, prev).mean())
        floor = p.jump if mask else p.floor
        thr = max(floor, p.ratio * float(np.median(self.d))) if self.d else floor
        if d > thr and t - self.last >= p.min_frames:
            self.last, self.d = t, []
            return True
        self.d = (self.d + [d])[-p.history:]
        return False
