"""Video decoding frame by frame into uint8 arrays, with clear errors and crash isolation.

The input side of Sec. III-A (the videos of Weizmann, KTH and the synthetic set). Every failure names the
file and the problem: missing, empty (0 bytes), truncated (the RIFF/AVI header declares more bytes or
frames than the file holds), corrupt (OpenCV cannot open it, or frames change size), no frames at all.

Some OpenCV wheels corrupt the heap and abort the process (SIGABRT) on the uncompressed DIB AVIs of
Weizmann (see pyproject.toml's pin). :class:`Decoder` therefore decodes in a child process by default;
a crash there becomes a :class:`DecoderCrash` naming the file, and the next call starts a fresh child,
so a stage keeps the work it has already done.
"""
from __future__ import annotations

import os
import pickle
import select
import signal
import struct
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np


class VideoError(ValueError):
    """A video cannot be decoded; the message names the file and the problem."""


class DecoderCrash(VideoError):
    """The decoder process died (e.g. SIGABRT from heap corruption in OpenCV) while decoding a file."""


@dataclass(frozen=True)
class VideoInfo:
    """What the container says: frames, size in pixels, frames per second, codec fourcc."""

    path: str
    n_frames: int
    height: int
    width: int
    fps: float
    fourcc: str


def avi_header(path) -> dict | None:
    """Parse the RIFF/AVI main header of ``path``; None when the file is not a RIFF AVI.

    Returns ``riff_bytes`` (file length the RIFF header declares), ``file_bytes``, ``total_frames``
    (``avih.dwTotalFrames``), ``width``, ``height`` (pixels) and ``fps`` (1e6 / dwMicroSecPerFrame).
    """
    path = Path(path)
    with open(path, "rb") as f:
        head = f.read(8192)
    if len(head) < 12 or head[:4] != b"RIFF" or head[8:12] != b"AVI ":
        return None
    out = {"riff_bytes": struct.unpack("<I", head[4:8])[0] + 8, "file_bytes": path.stat().st_size}
    i = head.find(b"avih")
    if i >= 0 and len(head) >= i + 48:
        usec, _, _, _, total, _, _, _, width, height = struct.unpack("<10I", head[i + 8:i + 48])
        out.update(total_frames=int(total), width=int(width), height=int(height),
                   fps=(1e6 / usec) if usec else 0.0)
    return out


def _check_file(path: Path) -> dict | None:
    """Errors that need no decoder: missing, empty, truncated AVI. Returns the AVI header (or None)."""
    if not path.exists():
        raise FileNotFoundError(f"{path}: video file not found")
    if not path.is_file():
        raise VideoError(f"{path}: is not a regular file")
    if path.stat().st_size == 0:
        raise VideoError(f"{path}: empty video file (0 bytes)")
    hdr = avi_header(path)
    if hdr is not None and hdr["file_bytes"] < hdr["riff_bytes"]:
        raise VideoError(f"{path}: truncated AVI: the RIFF header declares {hdr['riff_bytes']} bytes, "
                         f"the file has {hdr['file_bytes']}")
    return hdr


def _open_capture(path: Path):
    """An opened ``cv2.VideoCapture`` of ``path`` after the file checks; VideoError naming the file."""
    import cv2

    _check_file(path)
    cap = cv2.VideoCapture(str(path))
    if not cap.isOpened():
        cap.release()
        raise VideoError(f"{path}: OpenCV cannot open it (not a video, or corrupt, or an unknown codec)")
    return cap


def probe(path) -> VideoInfo:
    """Frame count, size and frame rate as the container declares them (in process, no decoding)."""
    import cv2

    path = Path(path)
    cap = _open_capture(path)
    try:
        fcc = int(cap.get(cv2.CAP_PROP_FOURCC))
        return VideoInfo(str(path), int(cap.get(cv2.CAP_PROP_FRAME_COUNT)),
                         int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT)), int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)),
                         float(cap.get(cv2.CAP_PROP_FPS)),
                         fcc.to_bytes(4, "little").decode("latin-1").strip("\x00"))
    finally:
        cap.release()


def iter_frames(path, color: str = "bgr"):
    """Yield the frames of ``path`` one by one as uint8 arrays (H, W, 3) (``bgr``/``rgb``) or (H, W) (``gray``).

    Runs in the calling process. Raises :class:`VideoError` (naming the file) on any problem found
    while decoding; truncation is only detected by :func:`read_frames`, which knows the frame count.
    """
    import cv2

    if color not in ("bgr", "rgb", "gray"):
        raise ValueError(f"color must be 'bgr', 'rgb' or 'gray', not {color!r}")
    path = Path(path)
    cap = _open_capture(path)
    try:
        shape = None
        k = 0
        while True:
            ok, frame = cap.read()
            if not ok or frame is None:
                break
            if frame.dtype != np.uint8 or frame.ndim != 3 or frame.shape[2] != 3:
                raise VideoError(f"{path}: frame {k} decodes as {frame.dtype} {frame.shape}, expected uint8 HxWx3")
            if shape is None:
                shape = frame.shape
            elif frame.shape != shape:
                raise VideoError(f"{path}: corrupt: frame {k} is {frame.shape[:2]}, earlier frames {shape[:2]}")
            if color == "rgb":
                frame = frame[:, :, ::-1]
            elif color == "gray":
                frame = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
            yield np.ascontiguousarray(frame)
            k += 1
    finally:
        cap.release()


def scaled_width(height: int, width: int, rows: int) -> int:
    """The width of a ``height`` x ``width`` image scaled to ``rows`` rows, aspect kept (px, at least 1)."""
    return max(1, int(round(width * rows / height)))


def shrink(frame: np.ndarray, rows: int | None) -> np.ndarray:
    """``frame`` (H, W[, 3]) scaled down to ``rows`` rows by area averaging (aspect kept); unchanged when
    ``rows`` is None or not below H (frames are never enlarged)."""
    if rows is None or rows >= frame.shape[0]:
        return frame
    import cv2

    size = (scaled_width(frame.shape[0], frame.shape[1], rows), int(rows))
    return cv2.resize(frame, size, interpolation=cv2.INTER_AREA)


def read_frames(path, color: str = "bgr", max_frames: int | None = None, height: int | None = None) -> np.ndarray:
    """Decode all frames of ``path`` (in this process) into one uint8 array (T, H, W[, 3]).

    ``height``: each frame is shrunk to that many rows as soon as it is decoded (:func:`shrink`, area
    averaging, aspect kept; a smaller video is left as it is), so that memory follows the working size,
    not the input's: a 1080p clip never stands at full size as a whole. Errors (:class:`VideoError`,
    naming the file): no frames decoded; fewer frames decoded than the AVI header declares (truncated
    or corrupt). ``max_frames`` stops early (no truncation check then).
    """
    path = Path(path)
    hdr = _check_file(path)
    if height is not None and not (isinstance(height, (int, np.integer)) and height >= 1):
        raise ValueError(f"height must be a number of rows >= 1, not {height!r}")
    frames = []
    for frame in iter_frames(path, color):
        frames.append(shrink(frame, height))
        if max_frames is not None and len(frames) >= max_frames:
            return np.stack(frames)
    if not frames:
        raise VideoError(f"{path}: no frames could be decoded (empty or corrupt video)")
    declared = (hdr or {}).get("total_frames", 0)
    if declared and len(frames) < declared:
        raise VideoError(f"{path}: truncated or corrupt: the AVI header declares {declared} frames, "
                         f"only {len(frames)} decoded")
    return np.stack(frames)


# ---------------------------------------------------------------------------------------------------
# Crash isolation: a long-lived child interpreter that runs the decoder. A plain subprocess (not
# multiprocessing's spawn) so that the caller's __main__ module is never re-imported in the child.

_CHILD = "from fqhma.data.video import _child_main; _child_main()"


def _send(f, obj) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    f.write(struct.pack("<Q", len(data)))
    f.write(data)
    f.flush()


def _recv(f):
    head = f.read(8)
    if len(head) < 8:
        raise EOFError("decoder pipe closed")
    n = struct.unpack("<Q", head)[0]
    data = f.read(n)
    if len(data) < n:
        raise EOFError("decoder pipe closed mid-message")
    return pickle.loads(data)


def _child_main() -> None:
    """Child loop: read (fn, args, kwargs) from stdin, write ('ok', result) or ('err', exception)."""
    out = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)  # anything a library prints goes to stderr, never into the protocol
    inp = sys.stdin.buffer
    _send(out, ("ready", None))  # started and imported: the parent's call timeouts count from here
    while True:
        try:
            msg = _recv(inp)
        except EOFError:
            return
        if msg is None:
            return
        fn, args, kwargs = msg
        try:
            reply = ("ok", fn(*args, **kwargs))
        except Exception as e:  # re-raised in the parent
            reply = ("err", e)
        try:
            _send(out, reply)
        except Exception as e:  # an exception that does not pickle
            _send(out, ("err", VideoError(f"{type(e).__name__}: {e}")))


def _signal_name(code: int | None) -> str:
    if code is None:
        return "no exit code"
    if code < 0:
        try:
            return signal.Signals(-code).name
        except ValueError:
            return f"signal {-code}"
    return f"exit code {code}"


#: Seconds a fresh decoder child may take to start (interpreter and imports) before it counts as dead.
STARTUP_TIMEOUT = 120.0


class Decoder:
    """Decode videos, by default in a child process so that a decoder crash cannot end the caller.

    ``Decoder(isolate=True, timeout=None)``; ``read(path, color="bgr") -> uint8 (T, H, W[, 3])``;
    ``call(fn, *args, what=..., **kw)`` runs any picklable module-level function the same way. A dead
    child raises :class:`DecoderCrash` naming ``what`` (the file) and the signal; the next call starts a
    fresh child. ``timeout`` (seconds) bounds one call, not counting a fresh child's start: a hung child is killed and
    reported the same way.
    Use as a context manager or call :meth:`close`.
    """

    def __init__(self, isolate: bool = True, timeout: float | None = None):
        self.isolate = bool(isolate)
        self.timeout = timeout
        self._proc = None

    def _start(self) -> None:
        """A fresh child, once it says it is ready: its interpreter's start and imports (seconds on a
        loaded machine) are not charged to the first call's ``timeout``."""
        self._proc = proc = subprocess.Popen([sys.executable, "-c", _CHILD], stdin=subprocess.PIPE,
                                             stdout=subprocess.PIPE, stderr=None, cwd=os.getcwd())
        try:
            ready, _, _ = select.select([proc.stdout], [], [], STARTUP_TIMEOUT)
            if not ready:
                self._kill()
                raise DecoderCrash(f"the decoder process did not start within {STARTUP_TIMEOUT:g} s and was killed")
            _recv(proc.stdout)
        except (EOFError, BrokenPipeError, ConnectionResetError):
            raise DecoderCrash(f"the decoder process ended ({self._reap(proc)}) before it was ready") from None

    def call(self, fn, *args, what: str = "", **kwargs):
        if not self.isolate:
            return fn(*args, **kwargs)
        if self._proc is None or self._proc.poll() is not None:
            self._start()
        what = what or getattr(fn, "__name__", "call")
        proc = self._proc
        try:
            _send(proc.stdin, (fn, args, kwargs))
            if self.timeout is not None:
                ready, _, _ = select.select([proc.stdout], [], [], self.timeout)
                if not ready:
                    self._kill()
                    raise DecoderCrash(f"{what}: the decoder process did not answer within "
                                       f"{self.timeout} s and was killed")
            status, value = _recv(proc.stdout)
        except (EOFError, BrokenPipeError, ConnectionResetError):
            raise DecoderCrash(f"{what}: the decoder process crashed ({self._reap(proc)}) while decoding "
                               "this file; check the OpenCV version (pyproject.toml pins one that decodes "
                               "uncompressed AVIs) or re-encode the file") from None
        if status == "err":
            raise value
        return value

    def read(self, path, color: str = "bgr", max_frames: int | None = None, height: int | None = None) -> np.ndarray:
        """:func:`read_frames` of ``path`` in the child process (or here when ``isolate=False``); with
        ``height``, frames are shrunk there as they are decoded, so neither process holds them at full size."""
        return self.call(read_frames, os.path.abspath(path), color, max_frames, height, what=str(path))

    def _reap(self, proc) -> str:
        """How a child whose pipe closed ended (its signal or exit code; waited for up to 10 s), once it is gone."""
        try:
            code = proc.wait(10)
        except subprocess.TimeoutExpired:
            code = None
        self._kill()
        return _signal_name(code)

    def _kill(self) -> None:
        proc, self._proc = self._proc, None
        if proc is None:
            return
        if proc.poll() is None:
            proc.kill()
        proc.wait()
        for f in (proc.stdin, proc.stdout):
            try:
                f.close()
            except Exception:
                pass

    def close(self) -> None:
        if self._proc is not None and self._proc.poll() is None:
            try:
                _send(self._proc.stdin, None)
                self._proc.wait(5)
            except (BrokenPipeError, OSError, subprocess.TimeoutExpired):
                pass
        self._kill()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):  # pragma: no cover - best effort
        try:
            self._kill()
        except Exception:
            pass


def read_video(path, color: str = "bgr", isolate: bool = True) -> np.ndarray:
    """Decode ``path`` into uint8 (T, H, W[, 3]), in a throw-away child process when ``isolate``."""
    with Decoder(isolate=isolate) as dec:
        return dec.read(path, color)


# ---------------------------------------------------------------------------------------------------
# Writing (fixtures and tests)


def write_dib_avi(path, frames: np.ndarray, fps: float = 25.0) -> None:
    """Write uint8 BGR frames (T, H, W, 3) as an uncompressed 24-bit DIB AVI, the format of Weizmann.

    Pure Python (RIFF ``hdrl``/``movi``/``idx1``, bottom-up rows padded to 4 bytes), so the file is
    bit-exact and independent of the OpenCV build.
    """
    frames = np.asarray(frames)
    if frames.dtype != np.uint8 or frames.ndim != 4 or frames.shape[3] != 3:
        raise ValueError(f"frames must be uint8 (T, H, W, 3), got {frames.dtype} {frames.shape}")
    t, h, w, _ = frames.shape
    stride = (w * 3 + 3) & ~3
    size = stride * h

    def chunk(tag: bytes, data: bytes) -> bytes:
        return tag + struct.pack("<I", len(data)) + data + (b"\0" if len(data) % 2 else b"")

    usec = int(round(1e6 / fps))
    avih = struct.pack("<14I", usec, size * int(fps), 0, 0x10, t, 0, 1, size, w, h, 0, 0, 0, 0)
    strh = b"vids" + b"\0\0\0\0" + struct.pack("<IHHIIIIIIIIhhhh", 0, 0, 0, 0, 100, int(round(fps * 100)),
                                                0, t, size, 0xFFFFFFFF, 0, 0, 0, w, h)
    strf = struct.pack("<IiiHHIIiiII", 40, w, h, 1, 24, 0, size, 0, 0, 0, 0)
    hdrl = b"LIST" + struct.pack("<I", 4 + len(chunk(b"avih", avih)) + 8 + 4 + len(chunk(b"strh", strh))
                                 + len(chunk(b"strf", strf))) + b"hdrl" + chunk(b"avih", avih)
    strl_body = b"strl" + chunk(b"strh", strh) + chunk(b"strf", strf)
    hdrl += b"LIST" + struct.pack("<I", len(strl_body)) + strl_body
    pad = np.zeros((h, stride - w * 3), np.uint8)
    movi = [b"movi"]
    idx = []
    offset = 4
    for f in frames:
        rows = np.ascontiguousarray(f[::-1]).reshape(h, w * 3)  # DIB rows are bottom-up
        data = np.hstack([rows, pad]).tobytes() if pad.size else rows.tobytes()
        movi.append(chunk(b"00db", data))
        idx.append(struct.pack("<4sIII", b"00db", 0x10, offset, len(data)))
        offset += 8 + len(data) + (len(data) % 2)
    movi_body = b"".join(movi)
    body = (b"AVI " + hdrl + b"LIST" + struct.pack("<I", len(movi_body)) + movi_body
            + chunk(b"idx1", b"".join(idx)))
    from fqhma.io import atomic_path

    with atomic_path(path, ".avi") as tmp:
        Path(tmp).write_bytes(b"RIFF" + struct.pack("<I", len(body)) + body)


def write_video(path, frames: np.ndarray, fps: float = 25.0, fourcc: str = "DIB ") -> None:
    """Write uint8 BGR frames (T, H, W, 3): ``DIB `` with :func:`write_dib_avi`, else with OpenCV."""
    if fourcc == "DIB ":
        return write_dib_avi(path, frames, fps)
    import cv2

    frames = np.asarray(frames, dtype=np.uint8)
    if frames.ndim != 4 or frames.shape[3] != 3:
        raise ValueError(f"frames must be (T, H, W, 3) uint8, got {frames.shape}")
    t, h, w, _ = frames.shape
    wr = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*fourcc), float(fps), (w, h))
    if not wr.isOpened():
        raise VideoError(f"{path}: OpenCV cannot write a video with fourcc {fourcc!r}")
    try:
        for f in frames:
            wr.write(np.ascontiguousarray(f))
    finally:
        wr.release()
    if not os.path.exists(path) or os.path.getsize(path) == 0:
        raise VideoError(f"{path}: OpenCV wrote no data")
