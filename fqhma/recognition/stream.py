"""Streaming segmentation: frames as they arrive (a camera, a video or a folder of masks being written),
segments as soon as they are decided.

Frames are brought to the templates' rate and height as they come, and each is checked for a scene
cut as it arrives (:class:`fqhma.data.shots.CutDetector`, the batch's rule); a cut closes the shot
(its last segments decided at once) and the next starts afresh. Within a shot, a video's silhouettes
are taken against ``--background`` or against the median of the shot's frames seen so far (up to
``extract.background_frames``). The track is built in chunks: the shot's first window with the
tracker's own initial pose search, then every step's new frames starting from the pose the track had
just before them (``tracking.init.pose``; the tracker's smoothing sees :data:`CONTEXT` frames before
the chunk, whose rows are then dropped). Each window is recognised once it is tracked, and
:class:`~fqhma.recognition.segment.OnlineSegmenter` decides it ``lag`` windows later.
"""
from __future__ import annotations

import copy
import logging
import time
from pathlib import Path

import numpy as np

from fqhma.recognition.inputs import IMAGE_SUFFIXES, InputError, mask_files, read_mask_image

log = logging.getLogger("fqhma.recognition.stream")

#: Frames before a chunk tracked again with it (the tracker's Savitzky-Golay smoothing needs them).
CONTEXT = 8
#: Seconds between polls of a growing file or folder.
POLL_S = 0.05


class Source:
    """Frames of a camera, a growing video file or a growing folder of mask images: :meth:`frames`
    yields ``(image, arrival time)`` (BGR uint8 (H, W, 3), or bool (H, W) for masks) and stops after
    ``idle`` seconds without a new one (a camera: when it stops giving frames)."""

    def __init__(self, spec: str, idle: float = 5.0, clock=time.monotonic):
        self.spec, self.idle, self.clock = spec, float(idle), clock
        self.camera = spec.isdigit()
        path = Path(spec)
        if not self.camera and not path.exists():
            raise InputError(f"{spec}: no such file or folder (nor a camera index)")
        if not self.camera and path.is_file() and path.suffix.lower() in IMAGE_SUFFIXES:
            raise InputError(f"{spec}: a single image is not a motion: give a video, a folder of mask images or a camera index")
        self.masks = not self.camera and path.is_dir()
        self.fps = None
        if not self.masks:
            import cv2

            cap = cv2.VideoCapture(int(spec) if self.camera else spec)
            if not cap.isOpened():
                raise InputError(f"{spec}: OpenCV cannot open it (not a video, or no such camera)")
            fps = cap.get(cv2.CAP_PROP_FPS)
            self.fps = float(fps) if fps and np.isfinite(fps) and fps > 0 else None
            cap.release()

    def frames(self):
        if self.camera:
            yield from self._camera()
        elif self.masks:
            yield from self._folder()
        else:
            yield from self._file()

    def _camera(self):
        import cv2

        cap = cv2.VideoCapture(int(self.spec))
        try:
            while True:
                ok, f = cap.read()
                if not ok:
                    return
                yield f, self.clock()
        finally:
            cap.release()

    def _folder(self):
        seen, shape, last = 0, None, self.clock()
        while True:
            files = mask_files(Path(self.spec))
            new = files[seen:]
            for f in new:
                try:
                    m = read_mask_image(f, shape)
                except InputError:
                    time.sleep(POLL_S)  # (being written: read again)
                    m = read_mask_image(f, shape)
                shape = m.shape
                seen += 1
                last = self.clock()
                yield m, last
            if not new:
                if self.clock() - last > self.idle:
                    return
                time.sleep(POLL_S)

    def _file(self):
        import cv2

        seen, last = 0, self.clock()
        while True:
            cap = cv2.VideoCapture(self.spec)
            k, got = 0, False
            while True:
                ok, f = cap.read()
                if not ok:
                    break
                if k >= seen:
                    seen, got, last = seen + 1, True, self.clock()
                    yield f, last
                k += 1
            cap.release()
            if not got:
                if self.clock() - last > self.idle:
                    return
                time.sleep(POLL_S)


def open_source(spec: str, options, templates_fps, templates_height, idle: float = 5.0) -> Source:
    """The source ``spec`` (a camera index, a video or a folder), checked against ``options``."""
    if options.frames is not None:
        raise InputError("--frames does not apply to --follow")
    return Source(spec, idle)


class StreamSegmenter:
    """Segments of a :class:`Source` as they are decided (:meth:`run` yields
    :class:`~fqhma.recognition.segment.Segment` with ``latency_s``: seconds from the arrival of the
    segment's last frame to its decision, and ``lag_frames``: frames arrived past its end by then).
    ``shots``: a :class:`fqhma.data.shots.ShotParams` to cut the stream at its scene cuts with (None:
    one shot); each shot is then a stream of its own (its background, a fresh tracker, its windows),
    and its last segment is decided as the first frame of the next arrives."""

    def __init__(self, source: Source, templates, settings, window_s, step_s, switch_cost, background=None,
                 sequence_id: str = "stream", clock=time.monotonic, fps: float | None = None, height="auto",
                 shots=None):
        from fqhma.data.shots import CutDetector
        from fqhma.recognition.segment import decision_lag, window_frames

        self.source, self.templates, self.settings = source, templates, settings
        self.clock = clock
        self.fps = float(templates.fps)
        self.source_fps = float(fps or source.fps or templates.fps)
        self.W, self.S = window_frames(self.fps, window_s, step_s)
        self.lag = decision_lag(self.fps, window_s, step_s)
        self.switch_cost = float(switch_cost)
        self.cuts = None if shots is None else CutDetector(shots)
        self.background, self.sid, self.height = background, sequence_id, height
        self.masks, self.frames, self.arrival = [], [], []
        self.shots = []      # the finished shots: (start, stop, per run its track table)
        self.cut_frames = []  # the working frames that started a new shot
        self.n_frames = 0
        self._open_shot(0)

    def _open_shot(self, start: int) -> None:
        """A new shot from working frame ``start``: no track, no window, a fresh smoothing."""
        from fqhma.recognition.segment import OnlineSegmenter

        self.start = start           # the shot's first frame
        self.tracks = None           # per run, the shot's track table so far (frames from 0 at ``start``)
        self.n_windows = 0           # the shot's windows so far
        self.tracked = self.silhouetted = start
        self.online = OnlineSegmenter(self.templates.classes, self.switch_cost, self.lag)
        self.online.start_frame = start

    def track_tables(self) -> list:
        """Per run, the track table of every frame tracked so far (the shots' tracks, frames numbered through)."""
        import pandas as pd

        parts = [(a, t) for a, _, t in self.shots] + ([(self.start, self.tracks)] if self.tracks else [])
        out = []
        for r in range(len(parts[0][1]) if parts else 0):
            ts = [t[r].assign(frame=t[r]["frame"].to_numpy() + a) for a, t in parts]
            out.append(pd.concat(ts, ignore_index=True))
        return out

    # -------------------------------------------------------------- frames in
    def _working(self, img):
        """One image at the working height (a mask: bool)."""
        from fqhma.recognition.footage import resize_frames, resize_masks

        H = img.shape[0]
        h = min(H, self.templates.height) if self.height == "auto" else (H if self.height == "none" else int(self.height))
        if img.ndim == 2:
            return resize_masks(img[None], h)[0]
        return resize_frames(img[None], h)[0]

    def _silhouettes(self, stop: int) -> None:
        """Silhouettes of the shot's frames from the last silhouetted one to ``stop`` (a video's), against
        the background: ``--background``, or the median of the shot's latest frames."""
        from fqhma.data.silhouettes import segment
        from fqhma.recognition.inputs import read_background

        params = self.settings.extract[0]
        start = self.silhouetted
        frames = np.stack(self.frames[start:stop])
        if self.background is not None:
            bg = read_background(self.background, frames.shape[1:3])
        else:
            seen = np.stack(self.frames[max(self.start, stop - params.background_frames):stop])
            bg = np.median(seen, axis=0).astype(np.float32)
        self.masks += list(segment(frames, bg, params))
        self.silhouetted = stop

    # -------------------------------------------------------------- tracking in chunks
    def _track_chunk(self, stop: int) -> None:
        """Track the shot's frames from the last tracked one to ``stop`` (working frames)."""
        import pandas as pd

        from fqhma.recognition.footage import track_table
        from fqhma.tracking.filter import TrackerParams, track_sequence
        from fqhma.tracking.seeds import run_seed
        from fqhma.skeleton import PROPORTIONS

        tp = self.settings.tracking
        s0, start = self.start, self.tracked - self.start      # (the shot's frames from here on)
        masks = np.stack(self.masks[s0:stop])
        stop -= s0
        new = []
        for r in range(tp["runs"]):
            seed = run_seed(tp["seed"], f"{self.sid}#{self.tracked}", r)
            if self.tracks is None:
                out = track_sequence(masks[start:stop], TrackerParams.from_dict(tp["params"]), seed)
                new.append(track_table(out, self.sid, self.settings.skeleton))
                continue
            prev = self.tracks[r]
            a = max(0, start - CONTEXT)
            row = prev.iloc[a]
            params = copy.deepcopy(tp["params"])
            pose = {"tx": float(row["tx"]), "ty": float(row["ty"]),
                    "height": float(row["len_trunk"]) / PROPORTIONS["trunk"]}
            pose.update({j: float(row[j]) for j in _joints(self.settings.skeleton)})
            params.setdefault("init", {})["pose"] = pose
            out = track_sequence(masks[a:stop], TrackerParams.from_dict(params), seed)
            t = track_table(out, self.sid, self.settings.skeleton).iloc[start - a:].copy()
            t["frame"] = np.arange(start, stop)
            new.append(pd.concat([prev, t], ignore_index=True))
        self.tracks = new
        self.tracked = s0 + stop

    def _windows(self, end: bool = False):
        """Recognise the shot's windows that end by its last tracked frame and push them; the decided
        segments. ``end``: the shot ends there (a shot shorter than a window is one window)."""
        from fqhma.recognition.footage import Analysis
        from fqhma.recognition.segment import window_costs

        upto = self.tracked - self.start
        out = []
        bounds = []
        while self.n_windows * self.S + self.W <= upto:
            a = self.n_windows * self.S
            bounds.append((a, a + self.W))
            self.n_windows += 1
        if not bounds and end and self.n_windows == 0 and upto >= 4:
            bounds.append((0, upto))
            self.n_windows += 1
        if not bounds:
            return out
        an = Analysis(self.sid, None, self.fps, [None] * len(self.tracks), self.tracks)
        costs = window_costs(an, np.array(bounds), self.templates, self.settings)
        for c, (a, b) in zip(costs, bounds):
            out += self.online.push(c, (a + self.start, b + self.start))
        return out

    def _close_shot(self, stop: int):
        """The shot ends before working frame ``stop``: its remaining frames silhouetted and tracked, its
        last windows recognised and every segment of it decided."""
        from fqhma.recognition.segment import MIN_SHOT, Segment

        k = len(self.shots)
        if self.frames and self.silhouetted < stop:
            self._silhouettes(stop)
        seen = any(int(m.sum()) >= self.settings.tracker.min_area for m in self.masks[self.start:stop])
        short = stop - self.start < MIN_SHOT
        if short or not seen:
            note = f"shot shorter than {MIN_SHOT} frames" if short else "no silhouette in the shot"
            segs = [Segment(self.start, stop, None, float("nan"), 0, k, note)]
            if self.tracked < stop:
                self._track_chunk(stop)       # (tracked all the same: every frame has a track row)
        else:
            if self.tracked < stop:
                self._track_chunk(stop)
            segs = self._windows(end=True) + self.online.finish(stop)
        for s in segs:
            s.shot = k
        self.shots.append((self.start, stop, self.tracks))
        self.tracks = None
        return segs

    def _stamp(self, segs):
        """Each segment's latency: seconds from its last frame's arrival to now, and frames arrived past
        its end when it was decided (what the decision waited for, whatever the computing time)."""
        now = self.clock()
        arrived = len(self.arrival)
        for s in segs:
            s.latency_s = now - self.arrival[min(s.end, len(self.arrival)) - 1]
            s.lag_frames = max(0, arrived - s.end)
        return segs

    def _step(self):
        """After a frame arrived: silhouettes, tracking and windows of the shot as far as they go."""
        n = len(self.arrival)
        if self.frames and n - self.start >= self.W and self.silhouetted < n:
            self._silhouettes(n)
        if len(self.masks) - self.start < self.W:
            return []
        if self.tracked == self.start or len(self.masks) - self.tracked >= self.S:
            self._track_chunk(len(self.masks))
            return self._windows()
        return []

    def run(self):
        """Yield segments as they are decided, then the last ones when the source ends."""
        j = 0  # next working frame (time j / fps)
        for i, (img, t) in enumerate(self.source.frames()):
            # nearest frame in time: working frame j is source frame floor(j * src / fps + 0.5)
            while int(np.floor(j * self.source_fps / self.fps + 0.5 + 1e-9)) == i:
                w = self._working(img)
                (self.masks if w.dtype == bool else self.frames).append(w)
                self.arrival.append(t)
                if self.cuts is not None and self.cuts.push(w):
                    yield from self._stamp(self._close_shot(j))
                    self._open_shot(j)
                    self.cut_frames.append(j)
                j += 1
                yield from self._stamp(self._step())
        self.n_frames = len(self.arrival)
        if self.n_frames < 2:
            raise InputError(f"{self.source.spec}: {self.n_frames} frame(s) arrived: a motion needs at least 2")
        yield from self._stamp(self._close_shot(self.n_frames))


def _joints(skeleton: str):
    from fqhma.skeleton import get_skeleton

    return get_skeleton(skeleton).joints
