"""Long videos cut into actions: sliding-window recognition over one track, smoothed over time.

The clip is tracked once; each window of ``window`` seconds, every ``step`` seconds, has its QNT built
from the track's rows in it (:func:`fqhma.recognition.footage.sequence_qnt`, as a template is) and its
distance to each class's nearest template (the recogniser's class distances, averaged over the
tracker runs). The labels are then smoothed by a Viterbi over the windows (ours): the path of classes
that minimises the sum of the windows' class distances plus ``switch_cost`` for every change of
class. A window's label belongs to its centre; a boundary between two windows of different labels is
put half way between their centres, so a boundary is found to within half a step of where the
windows' evidence changes.

Shots (:mod:`fqhma.data.shots`): a video that joins clips of different scenes is cut at its scene
cuts first. Each shot is a clip of its own: its silhouettes are taken against its own background
(:func:`fqhma.recognition.inputs.read_footage`), the tracker starts afresh at its first frame
(:func:`analyse_shots`), its windows lie inside it (:func:`shot_windows`) and its Viterbi is its own
(:func:`segment_shots`), so a cut is always a segment boundary. A shot shorter than a window is one
window of what it has; one shorter than :data:`MIN_SHOT` frames, or with no silhouette, is a segment
with no activity.

Streaming (:class:`OnlineSegmenter`): the same Viterbi, run on the windows seen so far, decides a
window once ``lag`` windows have followed it (fixed-lag decoding, its earlier decisions held fixed);
with ``lag = floor((window / 2 - step / 2) / step)`` a segment's end is printed at most one window
after its last frame arrived (plus the computing time). Deciding that early, a window straddling two
activities can read as a third for a few windows: a short segment that the batch Viterbi, seeing
what follows, does not make.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Default window (s), step (s) and switching cost (QNT distance units); chosen on synthetic data
#: (docs/footage.md, "Choosing the window").
DEFAULT_WINDOW_S = 0.8
DEFAULT_STEP_S = 0.2
DEFAULT_SWITCH_COST = 1.0


def window_bounds(n_frames: int, fps: float, window_s: float, step_s: float) -> np.ndarray:
    """``(n, 2)`` frame bounds ``[start, stop)`` of the windows of ``window_s`` seconds every ``step_s``
    seconds that fit in ``n_frames`` frames (one window of the whole clip when it is shorter)."""
    W, S = window_frames(fps, window_s, step_s)
    if n_frames <= W:
        return np.array([[0, n_frames]])
    starts = np.arange(0, n_frames - W + 1, S)
    return np.stack([starts, starts + W], axis=1)


def window_frames(fps: float, window_s: float, step_s: float) -> tuple[int, int]:
    """Window and step in frames (at least 4 and 1)."""
    if not (window_s > 0 and step_s > 0 and step_s <= window_s):
        raise ValueError(f"window {window_s} s and step {step_s} s: need 0 < step <= window")
    return max(4, int(round(window_s * fps))), max(1, int(round(step_s * fps)))


#: A hip moving farther than this between two frames (body heights) is a cut (clips joined end to end).
CUT_JUMP = 0.3


def mark_cuts(track, max_jump: float = CUT_JUMP):
    """The track with the two frames either side of each cut flagged lost: a hip that moves more than
    ``max_jump`` body heights between frames is a cut between clips, not motion, and with the frames
    dropped (``qnt.lost_frames = drop``) the jump enters no window's velocity features."""
    from fqhma.skeleton import PROPORTIONS

    t = track.copy()
    height = t["len_trunk"].to_numpy(float) / PROPORTIONS["trunk"]
    step = np.hypot(np.diff(t["H_x"].to_numpy(float)), np.diff(t["H_y"].to_numpy(float))) / height[1:]
    cut = np.flatnonzero(step > max_jump)
    lost = t["lost"].to_numpy(bool).copy() if "lost" in t.columns else np.zeros(len(t), bool)
    lost[cut] = lost[cut + 1] = True
    t["lost"] = lost
    return t


def window_qnts(track, bounds, settings) -> np.ndarray:
    """QNTs ``(n_windows, m, F)`` of the windows ``bounds`` of one track table (rows in frame order):
    each window's rows quantised and built into a QNT, all windows at once."""
    import pandas as pd

    from fqhma.fuzzy.circle import UnitCircle, quantize_track
    from fqhma.recognition.qnt import build_qnts
    from fqhma.skeleton import get_skeleton

    idx = np.concatenate([np.arange(a, b) for a, b in bounds])
    win = np.repeat(np.arange(len(bounds)), [b - a for a, b in bounds])
    rows = track.iloc[idx].reset_index(drop=True)
    rows["sequence_id"] = pd.Series([f"w{k:06d}" for k in win])  # (sorts as the windows)
    states = quantize_track(rows, get_skeleton(settings.skeleton), UnitCircle(**settings.circle)).to_pandas()
    _, X, _ = build_qnts(states, **settings.circle, **settings.qnt)
    return X


def window_costs(analysis, bounds, templates, settings) -> np.ndarray:
    """Each window's distance to each class's nearest template, ``(n_windows, n_classes)``: per
    tracker run :meth:`QNTClassifier.class_distances`, then the mean over the runs."""
    clf = templates.clf
    D = [clf.class_distances(clf.distances(window_qnts(mark_cuts(t), bounds, settings))) for t in analysis.tracks]
    return np.mean(D, axis=0)


def viterbi(costs: np.ndarray, switch_cost: float, start=None) -> np.ndarray:
    """The labels ``(n,)`` minimising ``sum_t costs[t, label_t] + switch_cost * #changes``; ``start``: a
    label the path is taken to come from (a change away from it costs too)."""
    costs = np.asarray(costs, float)
    n, K = costs.shape
    if n == 0:
        return np.zeros(0, np.int64)
    acc = costs[0] + (0.0 if start is None else switch_cost * (np.arange(K) != start))
    back = np.zeros((n, K), np.int64)
    for t in range(1, n):
        best = int(np.argmin(acc))
        stay = acc
        move = acc[best] + switch_cost
        back[t] = np.where(stay <= move, np.arange(K), best)
        acc = np.minimum(stay, move) + costs[t]
    labels = np.empty(n, np.int64)
    labels[-1] = int(np.argmin(acc))
    for t in range(n - 1, 0, -1):
        labels[t - 1] = back[t, labels[t]]
    return labels


@dataclass
class Segment:
    """Frames ``[start, end)`` of one activity; ``margin``: the mean over its windows of the next
    class's distance minus this class's (QNT distance units; < 0 where smoothing overrode a window);
    ``shot``: the shot it lies in (0-based); ``activity`` None: not recognised, ``note`` says why."""

    start: int
    end: int
    activity: str | None
    margin: float
    windows: int
    shot: int = 0
    note: str = ""

    def as_dict(self, fps: float) -> dict:
        d = {"start": int(self.start), "end": int(self.end), "start_s": round(self.start / fps, 3),
             "end_s": round(self.end / fps, 3), "activity": self.activity, "margin": float(self.margin),
             "windows": int(self.windows), "shot": int(self.shot)}
        if self.note:
            d["note"] = self.note
        return d


def _centre(bounds, i) -> float:
    return 0.5 * (bounds[i][0] + bounds[i][1])


def _margin(costs, label) -> float:
    other = np.delete(costs, label)
    return float(other.min() - costs[label]) if other.size else float("inf")


def segments_from_labels(labels, costs, bounds, classes, n_frames: int, first: int = 0, start_frame: int = 0,
                         last: bool = True) -> list[Segment]:
    """Runs of equal labels as segments; boundaries half way between the centres of the windows that
    differ; the first segment starts at ``start_frame``, the last (``last``) ends at ``n_frames``.
    ``first``: the index of ``labels[0]`` among all windows."""
    segs = []
    i = 0
    n = len(labels)
    while i < n:
        j = i
        while j + 1 < n and labels[j + 1] == labels[i]:
            j += 1
        a = start_frame if not segs else segs[-1].end
        b = n_frames if (j == n - 1 and last) else int(round(0.5 * (_centre(bounds, first + j) + _centre(bounds, first + j + 1))))
        m = float(np.mean([_margin(costs[k], labels[i]) for k in range(i, j + 1)]))
        segs.append(Segment(int(a), int(b), str(classes[labels[i]]), m, j - i + 1))
        i = j + 1
    return segs


def segment_costs(costs, bounds, classes, n_frames: int, switch_cost: float = DEFAULT_SWITCH_COST) -> list[Segment]:
    """The segments of a clip of ``n_frames`` frames from its windows' class distances."""
    return segments_from_labels(viterbi(costs, switch_cost), costs, bounds, classes, n_frames)


# ----------------------------------------------------------------------------- shots
#: Fewest frames a shot is recognised on (the fewest a window has).
MIN_SHOT = 4


def shot_windows(shots, fps: float, window_s: float, step_s: float, skip=()) -> tuple[np.ndarray, np.ndarray]:
    """The windows of each shot (``shots``: ``(n, 2)`` frame bounds ``[start, stop)``), none across a
    cut: ``(bounds (n_windows, 2), the shot of each window (n_windows,))``; a shot shorter than a window
    has one window of its frames, one shorter than :data:`MIN_SHOT` none, nor the shots in ``skip``."""
    bounds, of = [np.zeros((0, 2), np.int64)], [np.zeros(0, np.int64)]
    for k, (a, b) in enumerate(np.asarray(shots)):
        if b - a < MIN_SHOT or k in skip:
            continue
        w = window_bounds(int(b - a), fps, window_s, step_s) + a
        bounds.append(w)
        of.append(np.full(len(w), k))
    return np.concatenate(bounds).astype(np.int64), np.concatenate(of)


def segment_shots(costs, bounds, window_shot, shots, classes, switch_cost: float = DEFAULT_SWITCH_COST,
                  empty=()) -> list[Segment]:
    """The segments of every shot, each shot smoothed on its own (a cut is a boundary, a change of
    activity at a cut costs nothing). ``costs``, ``bounds``: the windows' (:func:`shot_windows`);
    ``empty``: the shots with no silhouette (not recognised)."""
    segs = []
    for k, (a, b) in enumerate(np.asarray(shots)):
        idx = np.flatnonzero(window_shot == k)
        if k in empty or idx.size == 0:
            note = "no silhouette in the shot" if k in empty else f"shot shorter than {MIN_SHOT} frames"
            segs.append(Segment(int(a), int(b), None, float("nan"), 0, k, note))
            continue
        c = np.asarray(costs)[idx]
        part = segments_from_labels(viterbi(c, switch_cost), c, np.asarray(bounds)[idx], classes, int(b),
                                    start_frame=int(a))
        for sg in part:
            sg.shot = k
        segs += part
    return segs


def analyse_shots(masks, fps: float, settings, sequence_id: str, shots, ex=None, what: str = ""):
    """Track each shot of silhouettes ``masks`` (T, H, W) on its own (``tracking.runs`` times), the
    tracker starting afresh at the shot's first frame: an :class:`~fqhma.recognition.footage.Analysis`
    of the whole clip (the shots' tracks joined, frames numbered through) and the shots with no
    silhouette. Shot 0 is seeded as the clip (one shot tracks as :func:`~fqhma.recognition.footage.analyse`
    tracks it), shot ``k`` from ``sequence_id@start``. ValueError naming ``what`` when no frame has a
    silhouette or a track is not finite."""
    from fqhma.fuzzy.circle import ID_COLUMNS
    from fqhma.recognition.footage import Analysis, track_runs, track_table

    what = what or sequence_id
    area = masks.reshape(len(masks), -1).sum(1) >= settings.tracker.min_area
    if not area.any():
        raise ValueError(f"{what}: no silhouette in any frame")
    runs, empty = [], []
    for k, (a, b) in enumerate(np.asarray(shots)):
        if not area[a:b].any():
            empty.append(k)
        sid = sequence_id if a == 0 else f"{sequence_id}@{a}"
        outs = track_runs(masks[a:b], settings.tracking, sid, ex)
        for out in outs:
            out["frame"] = (np.asarray(out["frame"]) + a).astype(np.int32)
        runs.append(outs)
    joined = [{c: np.concatenate([np.asarray(shot[r][c]) for shot in runs]) for c in runs[0][r]}
              for r in range(len(runs[0]))]
    tracks = [track_table(out, sequence_id, settings.skeleton) for out in joined]
    for t in tracks:
        if not np.isfinite(t.drop(columns=list(ID_COLUMNS)).to_numpy(float)).all():
            raise ValueError(f"{what}: the track has non-finite values")
    return Analysis(sequence_id, masks, float(fps), joined, tracks), empty


def decision_lag(fps: float, window_s: float, step_s: float) -> int:
    """Windows a streaming decision waits for: the most that keeps a segment's latency within one
    window (``(lag + 1/2) step + window / 2 <= window``, in frames)."""
    W, S = window_frames(fps, window_s, step_s)
    return max(0, math.floor((W / 2 - S / 2) / S))


class OnlineSegmenter:
    """Streaming segmentation: :meth:`push` each window's class distances as it completes, get back
    the segments decided by it; :meth:`finish` at the end of the stream gives the last ones."""

    def __init__(self, classes, switch_cost: float = DEFAULT_SWITCH_COST, lag: int = 3):
        self.classes = list(classes)
        self.switch_cost = float(switch_cost)
        self.lag = int(lag)
        self.costs, self.bounds = [], []
        self.labels = []          # the decided windows' labels
        self.printed = 0          # windows already in printed segments
        self.start_frame = 0

    def push(self, costs, bounds) -> list[Segment]:
        self.costs.append(np.asarray(costs, float))
        self.bounds.append(tuple(int(b) for b in bounds))
        upto = len(self.costs) - self.lag  # windows [len(labels), upto) are decided now
        if upto <= len(self.labels):
            return []
        start = self.labels[-1] if self.labels else None
        path = viterbi(np.array(self.costs[len(self.labels):]), self.switch_cost, start)
        self.labels += [int(v) for v in path[:upto - len(self.labels)]]
        return self._emit(final=False)

    def _runs(self):
        """Runs ``[a, b, label]`` of the decided labels not yet printed."""
        runs, i, lab = [], self.printed, self.labels
        while i < len(lab):
            j = i
            while j + 1 < len(lab) and lab[j + 1] == lab[i]:
                j += 1
            runs.append((i, j + 1, lab[i]))
            i = j + 1
        return runs

    def _emit(self, final: bool, n_frames: int | None = None) -> list[Segment]:
        runs = self._runs()
        out = []
        for k, (a, b, c) in enumerate(runs):
            last = k == len(runs) - 1
            if not final and last:
                break  # the open run
            end = n_frames if (final and last) else int(round(0.5 * (_centre(self.bounds, b - 1) + _centre(self.bounds, b))))
            m = float(np.mean([_margin(self.costs[i], c) for i in range(a, b)]))
            out.append(Segment(self.start_frame, int(end), self.classes[c], m, b - a))
            self.start_frame, self.printed = int(end), b
        return out

    def finish(self, n_frames: int) -> list[Segment]:
        """The windows still undecided, decided, and every segment left printed, the last closed at
        ``n_frames``."""
        if not self.costs:
            return []
        if len(self.labels) < len(self.costs):
            start = self.labels[-1] if self.labels else None
            self.labels += [int(v) for v in viterbi(np.array(self.costs[len(self.labels):]), self.switch_cost, start)]
        return self._emit(final=True, n_frames=n_frames)
