"""Reading a user's footage for the recogniser: videos, silhouette files and folders of mask images.

An input is one person's motion: a video (any format OpenCV decodes), a silhouette file (``.npz`` as
``data/silhouettes/`` holds them) or a folder of mask images (one per frame, in name order,
foreground non-zero). :func:`inspect_input` checks an input against the options without decoding it
(so that a command can refuse every bad argument before any work); :func:`read_footage` brings it to
the templates' frame rate and frame height and returns its silhouettes (and, for a video, its frames
at that size, for drawing).
"""
from __future__ import annotations

import logging
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from fqhma.recognition.footage import match_frame_rate, resize_frames, resize_masks

log = logging.getLogger("fqhma.recognition.inputs")

IMAGE_SUFFIXES = (".png", ".bmp", ".jpg", ".jpeg", ".tif", ".tiff", ".pgm", ".ppm")


class InputError(ValueError):
    """One input cannot be used; the message names the file and the problem."""


@dataclass(frozen=True)
class FootageOptions:
    """How an input is read. ``frames``: ``(start, stop)`` 0-based, ``stop`` excluded or None (the
    end); ``fps``: the input's frame rate (None: the container's, masks: the templates'); ``match_fps``:
    resample in time to the templates' rate; ``height``: ``"auto"`` (shrink to the templates' frame
    height), ``"none"`` or rows (int >= 16); ``background``: an image of the empty scene or a video of
    the same scene (None: the video's own median)."""

    background: Path | None = None
    frames: tuple | None = None
    fps: float | None = None
    match_fps: bool = True
    height: str | int = "auto"

    def __post_init__(self):
        if self.frames is not None:
            start, stop = self.frames
            if start < 0 or (stop is not None and stop < start + 2):
                raise InputError(f"frames {start}:{stop}: needs 0 <= START and STOP >= START + 2 (at least two frames)")
        if self.fps is not None and not (np.isfinite(self.fps) and self.fps > 0):
            raise InputError(f"fps {self.fps}: must be a number > 0 (frames per second)")
        if self.height not in ("auto", "none") and not (isinstance(self.height, int) and self.height >= 16):
            raise InputError(f"height {self.height!r}: auto, none or an integer >= 16 (rows)")


@dataclass
class InputInfo:
    """What :func:`inspect_input` learnt of an input: ``kind`` (video | npz | folder), its frame count
    (a video: as the container declares it, 0 when it does not), the container's frame rate (None
    for masks) and the frame size in pixels."""

    path: Path
    kind: str
    n_frames: int
    fps: float | None
    width: int
    height: int
    files: list = field(default_factory=list, repr=False)


@dataclass
class Footage:
    """An input at the templates' rate and size: silhouettes bool ``(T, H, W)``, the video's frames
    uint8 ``(T, H, W, 3)`` (None for masks), ``fps`` (frames/s of these frames) and ``info``
    (JSON-ready: source frame rate, frames, height, how the silhouettes were made)."""

    masks: np.ndarray
    frames: np.ndarray | None
    fps: float
    info: dict
    #: for each of these frames, the input frame it is (0-based, within ``--frames``)
    source_index: np.ndarray | None = None
    #: the frames (of these) that start a new shot (:mod:`fqhma.data.shots`); empty: one shot
    cuts: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))


def _natural(path: Path):
    """Sort key that puts frame_2 before frame_10."""
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", path.name)]


def mask_files(folder: Path) -> list[Path]:
    """The mask images of a folder in frame order (numbers as numbers: frame_2 before frame_10)."""
    return sorted((p for p in Path(folder).iterdir() if p.suffix.lower() in IMAGE_SUFFIXES), key=_natural)


def read_mask_image(path: Path, shape=None) -> np.ndarray:
    """One mask image -> bool (H, W), foreground grey level >= 128 (not > 0: JPEG noise around a black
    background); ``shape`` (H, W) it must have."""
    import cv2

    m = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    if m is None:
        raise InputError(f"{path}: not a readable image")
    if shape is not None and m.shape != tuple(shape):
        raise InputError(f"{path}: {m.shape[1]}x{m.shape[0]} px, the folder's first mask is {shape[1]}x{shape[0]}")
    return m >= 128


def read_mask_folder(folder: Path) -> np.ndarray:
    """Mask images of a folder, one per frame in name order -> bool (T, H, W)."""
    files = mask_files(folder)
    if not files:
        raise InputError(f"{folder}: no mask images ({', '.join(IMAGE_SUFFIXES)}) in the folder")
    first = read_mask_image(files[0])
    return np.stack([first] + [read_mask_image(f, first.shape) for f in files[1:]])


def read_background(path: Path, shape, dec=None, max_frames: int = 300) -> np.ndarray:
    """The empty scene, BGR float32 (H, W, 3), scaled to the frames' ``shape`` (H, W): an image, or
    the median of a video of the same scene (``dec`` decodes it)."""
    import cv2

    from fqhma.data.silhouettes import median_background

    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such background file")
    if path.suffix.lower() in IMAGE_SUFFIXES:
        bg = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if bg is None:
            raise InputError(f"{path}: not a readable image")
    else:
        frames = dec.read(path)
        if frames.ndim != 4 or len(frames) == 0:
            raise InputError(f"{path}: no colour frames to take a background from")
        bg = np.clip(median_background(frames, max_frames), 0, 255).astype(np.uint8)
    H, W = shape
    if bg.shape[:2] != (H, W):
        if abs(bg.shape[1] / bg.shape[0] - W / H) > 0.02:
            raise InputError(f"{path}: {bg.shape[1]}x{bg.shape[0]} px does not have the video's aspect ({W}x{H})")
        bg = cv2.resize(bg, (W, H), interpolation=cv2.INTER_AREA)
    return bg.astype(np.float32)


# ------------------------------------------------------------------------------ checks before work
def frame_range(path, frames, n: int, note: str = "") -> tuple[int, int]:
    """``--frames (start, stop)`` (stop None: to the end) within an input of ``n`` frames, as
    ``(start, stop)`` with stop cut at ``n``; InputError when it starts past the end or leaves fewer than
    two frames."""
    start, stop = frames
    if start >= n:
        raise InputError(f"{path}: --frames starts at {start}, the input has {n} frames{note}")
    stop = n if stop is None else min(stop, n)
    if stop - start < 2:
        raise InputError(f"{path}: --frames {start}:{stop} leaves {stop - start} frame(s) of {n}: at least 2 needed")
    return start, stop


def inspect_input(path, options: FootageOptions = FootageOptions(), dec=None) -> InputInfo:
    """Check one input against ``options`` without decoding it: it exists, is a video, a ``.npz`` of
    masks or a folder of mask images (a single image is refused: it is not a motion), has at least two
    frames, ``options.frames`` starts inside it, and ``options.background`` suits it. ``dec``: a
    :class:`fqhma.data.video.Decoder` to probe videos with (None: in this process). InputError naming
    the file otherwise."""
    import cv2

    from fqhma.data.video import VideoError, probe

    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such file or folder")
    if path.is_dir():
        files = mask_files(path)
        if not files:
            raise InputError(f"{path}: no mask images ({', '.join(IMAGE_SUFFIXES)}) in the folder")
        first = read_mask_image(files[0])
        info = InputInfo(path, "folder", len(files), None, first.shape[1], first.shape[0], files)
    elif path.suffix.lower() == ".npz":
        from fqhma.io import load_masks

        try:
            masks = load_masks(path)
        except Exception as e:  # noqa: BLE001 - any unreadable file: one line naming it
            raise InputError(f"{path}: not a silhouette file ({type(e).__name__}: {e})") from None
        info = InputInfo(path, "npz", len(masks), None, masks.shape[2], masks.shape[1])
    elif path.suffix.lower() in IMAGE_SUFFIXES and cv2.haveImageReader(str(path)):
        raise InputError(f"{path}: a single image is not a motion: give a video, a .npz silhouette file, "
                         "or a folder of mask images (one per frame)")
    else:
        try:
            v = dec.call(probe, path, what=str(path)) if dec is not None else probe(path)
        except (VideoError, FileNotFoundError) as e:
            raise InputError(str(e)) from None
        info = InputInfo(path, "video", max(v.n_frames, 0), v.fps, v.width, v.height)
    if info.kind != "video" and options.background is not None:
        raise InputError(f"{path}: --background applies to videos, not to masks")
    n = info.n_frames
    if options.frames is not None and n > 0:
        frame_range(path, options.frames, n, " (0-based)")
    elif 0 < n < 2:
        raise InputError(f"{path}: {n} frame: a motion needs at least 2")
    return info


def check_background(path, dec=None) -> None:
    """The ``--background`` file exists and is an image or a video (InputError otherwise)."""
    import cv2

    from fqhma.data.video import VideoError, probe

    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such background file")
    if path.suffix.lower() in IMAGE_SUFFIXES:
        if cv2.imread(str(path), cv2.IMREAD_COLOR) is None:
            raise InputError(f"{path}: not a readable image")
        return
    try:
        dec.call(probe, path, what=str(path)) if dec is not None else probe(path)
    except (VideoError, FileNotFoundError) as e:
        raise InputError(f"background {e}") from None


# ------------------------------------------------------------------------------------- reading
def read_footage(path, options: FootageOptions, extract, templates_fps: float, templates_height: int,
                 dec=None, shots=None) -> Footage:
    """The input's silhouettes at the templates' frame rate and size (and a video's frames at that
    size). ``extract``: :func:`fqhma.data.silhouettes.subtraction_params`' ``(params, isolate,
    timeout)``; ``dec``: a :class:`fqhma.data.video.Decoder` (None: one for this call); ``shots``: a
    :class:`fqhma.data.shots.ShotParams` to cut the input into shots with (``Footage.cuts``; a video's
    silhouettes are then taken per shot, each against its own background), None: one shot."""
    from fqhma.data.video import Decoder

    params, isolate, timeout = extract
    if dec is None:
        with Decoder(isolate=isolate, timeout=timeout) as d:
            return read_footage(path, options, extract, templates_fps, templates_height, d, shots)
    path = Path(path)
    info = {}
    frames = bg = None
    if path.is_dir() or path.suffix.lower() == ".npz":
        if options.background is not None:
            raise InputError(f"{path}: --background applies to videos, not to masks")
        if path.is_dir():
            masks = read_mask_folder(path)
        else:
            from fqhma.io import load_masks

            masks = load_masks(path)
        fps = options.fps or templates_fps
        info["silhouettes"] = "given"
    else:
        from fqhma.data.video import probe

        container_fps = dec.call(probe, path, what=str(path)).fps
        # (only as far as --frames needs: a long clip at full size need not fit in memory)
        frames = dec.read(path, max_frames=None if options.frames is None else options.frames[1])
        if options.background is not None:  # read now, with the same decoder; scaled once the frames are
            bg = read_background(options.background, frames.shape[1:3], dec, params.background_frames)
        fps = options.fps or container_fps
        if not (np.isfinite(fps) and fps > 0):
            log.warning("%s: the container gives no frame rate; taken as the templates' %.3g frames/s (--fps sets it)",
                        path, templates_fps)
            fps = templates_fps
        masks = None
    info["source_fps"] = float(fps)
    T = len(masks) if masks is not None else len(frames)
    if options.frames is not None:
        start, stop = frame_range(path, options.frames, T)
        if masks is not None:
            masks = masks[start:stop]
        else:
            frames = frames[start:stop]
        T = stop - start
        info["frames_range"] = [int(start), int(stop)]
    elif T < 2:
        raise InputError(f"{path}: {T} frame: a motion needs at least 2")
    keep = match_frame_rate(T, fps, templates_fps) if options.match_fps else np.arange(T)
    out_fps = float(templates_fps) if len(keep) != T or not np.array_equal(keep, np.arange(T)) else float(fps)
    info["fps"] = out_fps
    H = (masks if masks is not None else frames).shape[1]
    height = H
    if options.height == "auto":
        height = min(H, templates_height)
    elif options.height != "none":
        height = int(options.height)
    info.update(source_height=int(H), height=int(height), source_frames=int(T), frames=int(len(keep)))
    from fqhma.data.shots import shot_cuts

    if masks is not None:
        masks = resize_masks(masks[keep], height)
        cuts = np.zeros(0, np.int64) if shots is None else shot_cuts(masks, shots)
        if shots is not None:
            info["cuts"] = [int(c) for c in cuts]
        return Footage(masks, None, out_fps, info, keep, cuts)
    frames = resize_frames(frames[keep], height)
    if shots is None:
        masks, how = silhouettes_of_frames(frames, params, bg, options.background)
        info["silhouettes"] = how
        return Footage(masks, frames, out_fps, info, keep)
    cuts = shot_cuts(frames, shots)
    masks, how = _shot_silhouettes(frames, cuts, params, bg, options.background)
    info["silhouettes"] = how
    info["cuts"] = [int(c) for c in cuts]
    return Footage(masks, frames, out_fps, info, keep, cuts)


def _shot_silhouettes(frames, cuts, params, bg=None, background=None):
    """:func:`silhouettes_of_frames` of each shot that ``cuts`` make of ``frames``, joined: ``(masks, how)``."""
    from fqhma.data.shots import shot_bounds

    parts = [silhouettes_of_frames(frames[a:b], params, bg, background) for a, b in shot_bounds(cuts, len(frames))]
    how = parts[0][1] + (f", per shot ({len(parts)} shots)" if len(parts) > 1 else "")
    return np.concatenate([m for m, _ in parts]), how


#: How the silhouettes were found when the person stays in place and no background was given
#: (``extract.inplace``): the command warns with it.
IN_PLACE = ("against a background from the video alone (the person stays in place: what never moves "
            "cannot be told from the scene; --background gives the empty scene)")


def silhouettes_of_frames(frames, params, bg=None, background=None):
    """``(masks, how)``: the frames' silhouettes against ``bg`` (the ``background`` file's image, or a
    video's median used as a donor), else against the frames' own median; ``how`` says which."""
    import cv2

    from fqhma.data.silhouettes import extract_silhouettes, segment

    if bg is None:
        masks, info = extract_silhouettes(frames, params)
        if info.get("in_place"):
            return masks, IN_PLACE
        return masks, "against the video's median background"
    bg = cv2.resize(bg, (frames.shape[2], frames.shape[1]), interpolation=cv2.INTER_AREA)
    if Path(background).suffix.lower() in IMAGE_SUFFIXES:
        return segment(frames, bg, params), f"against {background}"
    # a video of the scene: its median repairs this video's median where the person stood (the
    # extract stage's donors, registered to this view)
    if params.donors == 0:
        raise InputError(f"{background}: a background video is used as a donor, and extract.donors = 0 "
                         "turns donors off; give an image of the empty scene instead")
    masks, rinfo = extract_silhouettes(frames, params, donors=[bg.astype(np.uint8)])
    how = (f"against the video's median background repaired from {background}" if rinfo["donors_used"] else
           f"against the video's median background ({background} did not register)")
    return masks, how
