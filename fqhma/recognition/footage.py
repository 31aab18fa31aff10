"""Recognising new footage with the pipeline's templates (Sec. II-D's nearest-template recognition).

One video of one person doing one activity goes the pipeline's way: silhouettes -> condensation
track -> states on the fuzzy qualitative unit circle -> QNT; then :class:`~fqhma.recognition.qnt.QNTClassifier`
fitted on the pipeline's templates (``data/qnt.parquet``) names its nearest class. The functions here
take arrays and settings; :mod:`fqhma.recognition.inputs` reads the footage,
:mod:`fqhma.recognition.templates` the templates, and ``fqhma.cli`` is the command.

Two choices of ours make the footage comparable with the templates: its frame rate is brought to
the templates' (:func:`match_frame_rate`: the velocity features are per frame) and a large frame is
shrunk to the templates' frame height (:func:`resize_frames`: the tracker's cost grows with the
pixels; its features are in body heights, so the scale itself does not matter). And one for trust: a
query whose nearest template is farther than the templates are from their own classes' nearest
template of another subject is flagged as unlike the training data (:func:`novelty_threshold`).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fqhma.fuzzy.circle import ID_COLUMNS
from fqhma.recognition.qnt import QNTClassifier


def match_frame_rate(n_frames: int, fps: float, target_fps: float, tolerance: float = 0.05) -> np.ndarray:
    """Indices of the frames that resample ``n_frames`` frames at ``fps`` to ``target_fps`` (nearest
    frame in time). Within ``tolerance`` (relative) the frames are kept as they are."""
    if not (np.isfinite(fps) and fps > 0 and np.isfinite(target_fps) and target_fps > 0):
        raise ValueError(f"frame rates must be > 0 frames/s, got {fps!r} and {target_fps!r}")
    if n_frames <= 0:
        return np.zeros(0, np.int64)
    if abs(fps / target_fps - 1.0) <= tolerance:
        return np.arange(n_frames)
    duration = n_frames / fps  # seconds
    n_out = max(1, int(round(duration * target_fps)))
    t = np.arange(n_out) / target_fps  # the output frames' times, s
    # nearest frame, halves up (not to even: 12.5 -> 25 frames/s repeats every frame twice)
    return np.minimum(np.floor(t * fps + 0.5 + 1e-9).astype(np.int64), n_frames - 1)


def resize_frames(frames: np.ndarray, height: int) -> np.ndarray:
    """Frames ``(T, H, W[, 3])`` uint8 scaled to ``height`` rows (aspect kept; area averaging)."""
    import cv2

    frames = np.asarray(frames)
    T, H, W = frames.shape[:3]
    if height == H:
        return frames
    width = max(1, int(round(W * height / H)))
    return np.stack([cv2.resize(f, (width, height), interpolation=cv2.INTER_AREA) for f in frames])


def resize_masks(masks: np.ndarray, height: int) -> np.ndarray:
    """Bool masks ``(T, H, W)`` scaled to ``height`` rows: a pixel is foreground when at least half of
    the area it covers was."""
    masks = np.asarray(masks, bool)
    if height == masks.shape[1]:
        return masks
    return resize_frames(masks.astype(np.uint8) * 255, height) >= 128


def track_table(track: dict, sequence_id: str, skeleton: str):
    """pandas DataFrame of one sequence's tracker output (``fqhma.tracking.filter.track_sequence``) with the
    identifying columns of ``data/tracks.parquet`` (subject ``query``, activity and environment empty)."""
    import pandas as pd

    from fqhma.tracking.filter import track_columns

    n = len(track["frame"])
    cols = {"sequence_id": [sequence_id] * n, "subject": ["query"] * n, "activity": [""] * n,
            "environment": [""] * n}
    cols.update({c: np.asarray(track[c]) for c in track_columns(skeleton)})
    return pd.DataFrame(cols)


def sequence_qnt(track, skeleton: str, circle: dict, qnt: dict):
    """The QNT of one tracked sequence, built exactly as the ``quantize`` and ``qnt`` stages build the
    templates. ``track``: its :func:`track_table`; ``circle``: keyword arguments of
    :class:`fqhma.fuzzy.circle.UnitCircle`; ``qnt``: those of :func:`fqhma.recognition.qnt.build_qnts` but the circle's.
    Returns ``(qnt (m, F) float32, feature names)``."""
    from fqhma.fuzzy.circle import UnitCircle, quantize_track
    from fqhma.recognition.qnt import build_qnts
    from fqhma.skeleton import get_skeleton

    states = quantize_track(track, get_skeleton(skeleton), UnitCircle(**circle)).to_pandas()
    _, X, names = build_qnts(states, **circle, **qnt)
    return X[0], names


def novelty_threshold(clf: QNTClassifier, subjects, quantile: float = 0.95) -> float:
    """How far a template of the training data lies from its class's nearest template of another
    subject, at ``quantile`` over the templates (NaN when no class has two subjects). A query farther
    than this from every template is unlike what the templates were made of."""
    subjects = np.asarray(subjects)[clf.template_index_]
    D = clf.distances(clf.templates_)
    codes = clf.template_codes_
    other = (codes[:, None] == codes[None, :]) & (subjects[:, None] != subjects[None, :])
    d = np.where(other, D, np.inf).min(axis=1)
    d = d[np.isfinite(d)]
    return float(np.quantile(d, quantile)) if d.size else float("nan")


@dataclass
class Recognition:
    """The answer for one query: the class of the nearest template and how sure it is.

    ``distances``: per class, the distance of the query's QNT to the class's nearest template (the
    metric of :class:`~fqhma.recognition.qnt.QNTClassifier`; several tracker runs: the mean over the runs);
    ``nearest``: the row (sequence_id, subject, activity, environment, run) of the nearest template
    of the nearest class and the query's (mean) ``distance`` to it; ``margin``: second-nearest
    class's distance minus the nearest's (0 = a tie); ``novel``: the nearest class's distance
    exceeds ``novelty_threshold``.
    """

    activity: str
    distances: dict
    nearest: dict
    margin: float
    novelty_threshold: float
    novel: bool
    warnings: list = field(default_factory=list)

    def as_dict(self) -> dict:
        return {"activity": self.activity, "distances": self.distances, "nearest": self.nearest,
                "margin": self.margin, "novelty_threshold": self.novelty_threshold, "novel": self.novel,
                "warnings": list(self.warnings)}


def recognise(clf: QNTClassifier, templates, qnt: np.ndarray, threshold: float = float("nan")) -> Recognition:
    """Nearest-template recognition of one query by a fitted ``clf``; ``templates``: the DataFrame of
    its training rows (the columns of :data:`ID_COLUMNS`, in ``fit``'s order). ``qnt``: the query's QNT
    ``(m, F)``, or those of its K tracker runs ``(K, m, F)``: then a class's distance is the mean over
    the runs of the distance to its nearest template (the evaluation's sum, :class:`fqhma.evaluation.protocol.RunEnsemble`,
    divided by K), and ``nearest`` is the template of that class of least mean distance (with one run,
    the nearest template of all)."""
    q = np.asarray(qnt)
    q = q[None] if q.ndim == 2 else q
    D_runs = clf.distances(q)  # (runs, templates)
    per_class = clf.class_distances(D_runs).mean(axis=0)
    order = np.argsort(per_class, kind="stable")
    best = int(order[0])
    margin = float(per_class[order[1]] - per_class[best]) if len(order) > 1 else float("inf")
    # one run: the nearest template of all is the nearest class's (ties: the first of that class)
    D = D_runs.mean(axis=0)
    within = np.flatnonzero(clf.template_codes_ == best)
    k = int(clf.template_index_[within[np.argmin(D[within])]])
    row = templates.iloc[k]
    nearest = {c: str(row[c]) for c in ID_COLUMNS if c in templates.columns}
    if "run" in templates.columns:
        nearest["run"] = int(row["run"])
    nearest["distance"] = float(D[within].min())  # (the query's mean distance to this template)
    novel = bool(np.isfinite(threshold) and per_class[best] > threshold)
    return Recognition(str(clf.classes_[best]), {str(c): float(d) for c, d in zip(clf.classes_, per_class)},
                       nearest, margin, float(threshold), novel)


def track_quality(track, min_iou: float = 0.5, max_lost: float = 0.3) -> tuple[dict, list[str]]:
    """Summary of a track (frames, lost frames, mean IoU of the drawn model with the silhouette over
    the frames not lost) and the warnings it calls for."""
    lost = np.asarray(track["lost"], bool)
    iou = np.asarray(track["iou"], float)
    seen = iou[~lost]
    q = {"frames": int(len(lost)), "lost_frames": int(lost.sum()),
         "mean_iou": float(seen.mean()) if seen.size else 0.0}
    warn = []
    if len(lost) and lost.mean() > max_lost:
        warn.append(f"the tracker lost the body in {int(lost.sum())} of {len(lost)} frames")
    if q["mean_iou"] < min_iou:
        warn.append(f"the tracked model overlaps the silhouette poorly (mean IoU {q['mean_iou']:.2f} < {min_iou})")
    return q, warn


# ----------------------------------------------------------------------------- the recogniser's steps
@dataclass(frozen=True)
class Settings:
    """The configuration the footage goes through, validated: ``extract`` (``(SubtractionParams,
    isolate_decoder, decode_timeout)``), ``tracking`` (:func:`fqhma.tracking.filter.tracking_params`),
    ``circle`` (keyword arguments of :class:`~fqhma.fuzzy.circle.UnitCircle`) and ``qnt`` (those of
    :func:`~fqhma.recognition.qnt.build_qnts`), the same that built the templates."""

    extract: tuple
    tracking: dict
    circle: dict
    qnt: dict

    @classmethod
    def from_config(cls, cfg) -> "Settings":
        from fqhma.data.silhouettes import subtraction_params
        from fqhma.fuzzy.circle import circle_params
        from fqhma.recognition.qnt import qnt_params
        from fqhma.tracking.filter import tracking_params

        return cls(subtraction_params(cfg), tracking_params(cfg), circle_params(cfg), qnt_params(cfg))

    @property
    def skeleton(self) -> str:
        return self.tracking["params"]["skeleton"]

    @property
    def tracker(self):
        from fqhma.tracking.filter import TrackerParams

        return TrackerParams.from_dict(self.tracking["params"])


def _track_run(job):
    """Worker: one tracker run of a query (masks, tracker params dict, seed) -> column dict."""
    from fqhma.tracking.filter import TrackerParams, track_sequence

    masks, params, seed = job
    return track_sequence(masks, TrackerParams.from_dict(params), seed)


def track_runs(masks: np.ndarray, tp: dict, sequence_id: str, ex=None) -> list[dict]:
    """The ``tracking.runs`` tracks of one query, seeded as the track stage seeds its runs
    (``tp``: :func:`fqhma.tracking.filter.tracking_params`), in the runs' order; on ``ex`` when one is given
    (an executor of :mod:`fqhma.compute`, or anything whose ``map(fn, tasks)`` keeps the tasks' order), else
    here. A task that fails raises here as ``ex`` raises it (a pool worker that dies:
    ``concurrent.futures.process.BrokenProcessPool``)."""
    from fqhma.tracking.seeds import run_seed

    jobs = [(masks, tp["params"], run_seed(tp["seed"], sequence_id, r)) for r in range(tp["runs"])]
    if ex is None:
        return [_track_run(j) for j in jobs]
    return list(ex.map(_track_run, jobs))


@dataclass
class Analysis:
    """One query tracked: its ``sequence_id``, silhouettes ``masks`` (T, H, W), frame rate ``fps``
    (frames/s), the tracker's outputs of its runs (``runs``, column dicts) and their track tables
    (``tracks``, :func:`track_table`)."""

    sequence_id: str
    masks: np.ndarray
    fps: float
    runs: list
    tracks: list

    @property
    def track(self):
        """The first run's track table (the one drawn and described)."""
        return self.tracks[0]


def analyse(masks, fps: float, settings: Settings, sequence_id: str, ex=None, what: str = "") -> Analysis:
    """Track one query's silhouettes ``tracking.runs`` times (on ``ex``, see :func:`track_runs`); ValueError
    naming ``what`` when no frame has a silhouette or a track is not finite."""
    what = what or sequence_id
    seen = int((masks.reshape(len(masks), -1).sum(1) >= settings.tracker.min_area).sum())
    if seen == 0:
        raise ValueError(f"{what}: no silhouette in any frame")
    outs = track_runs(masks, settings.tracking, sequence_id, ex)
    tracks = []
    for out in outs:
        track = track_table(out, sequence_id, settings.skeleton)
        if not np.isfinite(track.drop(columns=list(ID_COLUMNS)).to_numpy(float)).all():
            raise ValueError(f"{what}: the track has non-finite values")
        tracks.append(track)
    return Analysis(sequence_id, masks, float(fps), outs, tracks)


def run_qnts(analysis: Analysis, settings: Settings) -> np.ndarray:
    """The QNTs ``(runs, m, F)`` of a tracked query, one per tracker run."""
    return np.stack([sequence_qnt(t, settings.skeleton, settings.circle, settings.qnt)[0] for t in analysis.tracks])


def recognise_analysis(analysis: Analysis, templates, settings: Settings) -> tuple[Recognition, dict]:
    """Nearest-template answer for a tracked query against ``templates``
    (:class:`fqhma.recognition.templates.Templates`), with the first run's track quality (and the
    warnings it and novelty call for): ``(Recognition, quality)``."""
    res = recognise(templates.clf, templates.ids, run_qnts(analysis, settings), templates.threshold)
    quality, warn = track_quality(analysis.runs[0])
    quality["runs"] = len(analysis.runs)
    if res.novel:
        warn.append(f"unlike every template: nearest at {res.distances[res.activity]:.3g}, beyond the "
                    f"templates' own {templates.threshold:.3g} (the activity may be none of "
                    f"{', '.join(templates.classes)})")
    res.warnings = warn
    return res, quality


def confidence(res: Recognition) -> float:
    """How sure an answer is, in [0, 1]: the margin over the next class's distance (0: a tie, 1: the
    query is one of the templates); 1 with a single class."""
    d = sorted(res.distances.values())
    if len(d) < 2 or not np.isfinite(d[1]) or d[1] <= 0:
        return 1.0
    return float(np.clip((d[1] - d[0]) / d[1], 0.0, 1.0))
