"""fqhma.data.video: frame-exact decoding of uncompressed DIB AVIs (guards the OpenCV pin), clear errors,
crash isolation."""
from __future__ import annotations

import os
import shutil
import struct
import time

import numpy as np
import pytest

from fqhma.data import video
from fqhma.data.video import (Decoder, DecoderCrash, VideoError, avi_header, probe, read_frames, read_video,
                         write_dib_avi)


def parse_dib_avi(path) -> np.ndarray:
    """Independent oracle: walk the RIFF chunks of an uncompressed 24-bit AVI and unpack the frames."""
    data = open(path, "rb").read()
    i = data.find(b"strf")
    _, w, h, _, bits, comp = struct.unpack("<IiiHHI", data[i + 8:i + 28])
    assert bits == 24 and comp == 0
    stride = (w * 3 + 3) & ~3
    movi = data.find(b"movi")
    frames, pos = [], movi + 4
    while pos + 8 <= len(data):
        tag, size = data[pos:pos + 4], struct.unpack("<I", data[pos + 4:pos + 8])[0]
        if tag == b"idx1" or tag == b"LIST":
            break
        if tag[2:] in (b"db", b"dc") and size == stride * abs(h):
            rows = np.frombuffer(data[pos + 8:pos + 8 + size], np.uint8).reshape(abs(h), stride)[:, :w * 3]
            img = rows.reshape(abs(h), w, 3)
            frames.append(img[::-1] if h > 0 else img)  # positive height = bottom-up rows
        pos += 8 + size + (size & 1)
    return np.stack(frames)


@pytest.fixture
def dib_file(tmp_path, request):
    """A real Weizmann DIB AVI when the shared data is present, else one written here."""
    try:
        src = request.getfixturevalue("weizmann_dir") / "videos" / "ido_walk.avi"
    except pytest.skip.Exception:
        src = None
    if src is not None and src.exists():
        return src
    rng = np.random.default_rng(0)
    p = tmp_path / "written.avi"
    write_dib_avi(p, rng.integers(0, 256, (12, 144, 180, 3), dtype=np.uint8))
    return p


def test_uncompressed_dib_avi_decodes_frame_for_frame(dib_file):
    """The hazard of issue 6: OpenCV 4.13+ abort on these files. Decoded (isolated) == raw chunk bytes."""
    truth = parse_dib_avi(dib_file)
    got = read_video(dib_file, isolate=True)
    assert got.dtype == np.uint8 and got.shape == truth.shape
    assert np.array_equal(got, truth)
    assert avi_header(dib_file)["total_frames"] == len(truth)


@pytest.mark.parametrize("width", [180, 181])
def test_written_dib_round_trips_exactly(tmp_path, width):
    frames = np.random.default_rng(width).integers(0, 256, (5, 20, width, 3), dtype=np.uint8)
    p = tmp_path / "x.avi"
    write_dib_avi(p, frames)
    assert np.array_equal(parse_dib_avi(p), frames)  # the writer agrees with the oracle
    assert np.array_equal(read_frames(p), frames)  # and OpenCV agrees with both
    info = probe(p)
    assert (info.n_frames, info.height, info.width, info.fps) == (5, 20, width, 25.0)


def test_color_modes(tmp_path):
    frames = np.zeros((2, 8, 8, 3), np.uint8)
    frames[..., 2] = 200  # pure red in BGR
    p = tmp_path / "red.avi"
    write_dib_avi(p, frames)
    assert (read_frames(p, "rgb")[..., 0] == 200).all()
    g = read_frames(p, "gray")
    assert g.shape == (2, 8, 8) and abs(int(g[0, 0, 0]) - round(0.299 * 200)) <= 1
    with pytest.raises(ValueError, match="color"):
        read_frames(p, "hsv")


def test_missing_file_is_named(tmp_path):
    p = tmp_path / "nope.avi"
    with pytest.raises(FileNotFoundError, match="nope.avi"):
        read_frames(p)
    with Decoder() as dec, pytest.raises(FileNotFoundError, match="nope.avi"):
        dec.read(p)  # the child's exception crosses the process boundary


def test_empty_file(tmp_path):
    p = tmp_path / "empty.avi"
    p.write_bytes(b"")
    with pytest.raises(VideoError, match=r"empty.avi.*0 bytes"):
        read_frames(p)


def test_truncated_real_video(tmp_path, dib_file):
    data = open(dib_file, "rb").read()
    p = tmp_path / "cut.avi"
    p.write_bytes(data[:len(data) // 2])
    with pytest.raises(VideoError, match=r"cut.avi: truncated"):
        read_frames(p)


def test_truncated_frames_detected_by_count(tmp_path, dib_file):
    """RIFF size patched to match a cut file: the frame count in the header still tells."""
    data = bytearray(open(dib_file, "rb").read())
    cut = data[:len(data) * 2 // 3]
    cut[4:8] = struct.pack("<I", len(cut) - 8)
    p = tmp_path / "cut2.avi"
    p.write_bytes(bytes(cut))
    with pytest.raises(VideoError, match=r"cut2.avi: (truncated|no frames)"):
        read_frames(p)


def test_corrupt_video(tmp_path, dib_file):
    data = bytearray(open(dib_file, "rb").read())
    rng = np.random.default_rng(1)
    data[:4096] = rng.integers(0, 256, 4096, dtype=np.uint8).tobytes()  # header destroyed
    p = tmp_path / "corrupt.avi"
    p.write_bytes(bytes(data))
    with pytest.raises(VideoError, match="corrupt.avi"):
        read_frames(p)


def test_zero_frames(tmp_path):
    p = tmp_path / "zero.avi"
    write_dib_avi(p, np.zeros((0, 16, 16, 3), np.uint8))
    with pytest.raises(VideoError, match=r"zero.avi.*(no frames|cannot open)"):
        read_frames(p)


def test_crash_in_decoder_does_not_take_the_caller_down(dib_file):
    with Decoder() as dec:
        with pytest.raises(DecoderCrash, match=r"some.avi: the decoder process crashed \(SIGABRT\)"):
            dec.call(os.abort, what="some.avi")
        assert len(dec.read(dib_file)) == len(parse_dib_avi(dib_file))  # a fresh child took over


def test_hung_decoder_is_killed():
    with Decoder(timeout=0.5) as dec:
        t0 = time.monotonic()
        with pytest.raises(DecoderCrash, match="did not answer"):
            dec.call(time.sleep, 30, what="slow.avi")
        assert time.monotonic() - t0 < 20
        assert dec.call(abs, -3) == 3


def test_a_childs_start_does_not_count_against_the_call_timeout(monkeypatch):
    # a child slower to start (a loaded machine) than the call timeout still answers the call, and a
    # child that never gets ready is reported, not waited for
    monkeypatch.setattr(video, "_CHILD", "import time; time.sleep(1.5); " + video._CHILD)
    with Decoder(timeout=0.5) as dec:
        assert dec.call(abs, -3) == 3
    monkeypatch.setattr(video, "_CHILD", "import sys; sys.exit(3)")
    with Decoder(timeout=0.5) as dec:
        with pytest.raises(DecoderCrash, match=r"ended \(exit code 3\) before it was ready"):
            dec.call(abs, -3)
    monkeypatch.setattr(video, "_CHILD", "import time; time.sleep(30)")
    monkeypatch.setattr(video, "STARTUP_TIMEOUT", 0.5)
    with Decoder() as dec:
        t0 = time.monotonic()
        with pytest.raises(DecoderCrash, match="did not start within 0.5 s"):
            dec.call(abs, -3)
        assert time.monotonic() - t0 < 20


def test_not_isolated_runs_in_process(tmp_path):
    frames = np.full((3, 10, 12, 3), 7, np.uint8)
    p = tmp_path / "a.avi"
    write_dib_avi(p, frames)
    with Decoder(isolate=False) as dec:
        assert np.array_equal(dec.read(p), frames)


def test_real_kth_mpeg4_clip(kth_dir, tmp_path):
    p = kth_dir / "person08_running_d4_uncomp.avi"
    frames = read_video(p)
    assert frames.shape == (avi_header(p)["total_frames"], 120, 160, 3)
    cut = tmp_path / "person08_cut.avi"
    shutil.copy(p, cut)
    with open(cut, "r+b") as f:
        f.truncate(p.stat().st_size // 3)
    with pytest.raises(VideoError, match="person08_cut.avi: truncated"):
        read_video(cut)


def _moving_box(T=24, H=240, W=330):
    frames = np.full((T, H, W, 3), 40, np.uint8)
    for t in range(T):
        frames[t, 60:200, 10 + 9 * t:60 + 9 * t] = (200, 120, 30)
    return frames


def test_shrinking_while_decoding_equals_the_recognisers_resize(tmp_path):
    """read_frames(height=h) gives the very frames the recogniser's resize gives after a full decode."""
    from fqhma.recognition.footage import resize_frames

    path = tmp_path / "box.avi"
    write_dib_avi(path, _moving_box())
    full = read_frames(path)
    for h in (144, 97, 240, 500):  # smaller, odd, the same, larger (never enlarged)
        np.testing.assert_array_equal(read_frames(path, height=h), resize_frames(full, min(h, full.shape[1])))
    with Decoder(isolate=True) as dec:
        np.testing.assert_array_equal(dec.read(path, height=97, max_frames=5), resize_frames(full[:5], 97))
    with pytest.raises(ValueError, match="height"):
        read_frames(path, height=0)


def test_memory_follows_the_working_size_not_the_input(tmp_path):
    """Peak memory of the frames (numpy's allocations, traced) while decoding a 640x480 clip to 48 rows
    stays below a quarter of the clip at full size: frames are never all held at the input's size."""
    import tracemalloc

    path = tmp_path / "vga.avi"
    frames = np.zeros((40, 480, 640, 3), np.uint8)
    frames[:, 100:400, 200:300] = 255
    write_dib_avi(path, frames)
    full_bytes = frames.nbytes
    del frames
    tracemalloc.start()
    try:
        small = read_frames(path, height=48)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert small.shape == (40, 48, 64, 3)
    assert peak < full_bytes / 4, (peak, full_bytes)
