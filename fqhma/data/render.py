"""Rendering of the synthetic dataset: textured static backgrounds, the body as filled capsules of the
skeleton's segment widths plus a head disc (Sec. II-A body model), sensor noise, AVI files.

Pixel convention: pixel ``(row i, column j)`` has its centre at image point ``(x, y) = (j, i)``; a
landmark at ``(x, y)`` lies in pixel ``(round(y), round(x))``. Colours are RGB 0-255 inside this
module; AVI files hold BGR, as OpenCV reads and writes them.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from fqhma import skeleton as sk

#: Minimum RGB distance between a clothing colour and the background behind the body, so that the
#: body stays recognisable and background subtraction is possible.
MIN_CONTRAST = 70.0


def _smooth_noise(rng, shape, scales, weights):
    """Multi-scale value noise in about [-1, 1]: random grids at ``scales`` (px) upsampled bicubically."""
    import cv2

    h, w = shape
    out = np.zeros(shape, np.float32)
    for s, wt in zip(scales, weights):
        gh, gw = max(2, int(np.ceil(h / s)) + 2), max(2, int(np.ceil(w / s)) + 2)
        grid = rng.uniform(-1, 1, (gh, gw)).astype(np.float32)
        up = cv2.resize(grid, (int(gw * s), int(gh * s)), interpolation=cv2.INTER_CUBIC)
        out += wt * up[:h, :w]
    return out / max(sum(weights), 1e-9)


def make_background(style: str, width: int, height: int, horizon: float, rng) -> np.ndarray:
    """A textured static background (H, W, 3) float32 RGB 0-255.

    ``wall``: a brick wall above a pavement (``horizon`` = fraction of the height where the ground
    starts); ``field``: sky, a tree line and grass; ``ground``: a textured ground seen from above with a strip of distant scenery (KTH outdoors);
    ``room``: a painted wall over a floor. ``rng``: numpy Generator.
    """
    h, w = height, width
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    img = np.zeros((h, w, 3), np.float32)
    hz = int(round(horizon * h))
    if style == "wall":
        base = np.array([176, 160, 138], np.float32) * rng.uniform(0.92, 1.05)
        bh, bw = int(rng.integers(6, 9)), int(rng.integers(13, 19))
        row = (yy // bh).astype(int)
        col = ((xx + (row % 2) * bw / 2) // bw).astype(int)
        shade = rng.normal(0, 9, (row.max() + 1, col.max() + 2)).astype(np.float32)[row, col]
        mortar = ((yy % bh) < 1) | (((xx + (row % 2) * bw / 2) % bw) < 1)
        img[:] = base + shade[..., None] + 8 * _smooth_noise(rng, (h, w), (3, 12), (1, 1))[..., None]
        img[mortar] = base * 0.72
        # a window and a door-like dark patch break the wall's regularity
        for _ in range(2):
            x0, y0 = int(rng.integers(0, w - 30)), int(rng.integers(4, max(5, hz - 40)))
            img[y0:y0 + int(rng.integers(18, 34)), x0:x0 + int(rng.integers(14, 28))] = \
                np.array([70, 80, 95], np.float32) * rng.uniform(0.8, 1.2)
        ground = np.array([128, 126, 118], np.float32) * rng.uniform(0.9, 1.1)
        g = ground + 14 * _smooth_noise(rng, (h, w), (2, 6, 20), (1, 1, 1))[..., None]
        img[hz:] = g[hz:]
        img[hz:hz + 2] = ground * 0.6                       # kerb line
    elif style == "field":
        sky_top, sky_low = np.array([120, 160, 215], np.float32), np.array([215, 225, 235], np.float32)
        t = np.clip(yy / max(hz, 1), 0, 1)[..., None]
        img[:] = sky_top * (1 - t) + sky_low * t + 5 * _smooth_noise(rng, (h, w), (25,), (1,))[..., None]
        # tree line: a wavy band of dark green above the horizon
        top = hz - 14 - 10 * _smooth_noise(rng, (1, w), (30,), (1,))[0] - 5 * _smooth_noise(rng, (1, w), (6,), (1,))[0]
        trees = yy >= top[None, :]
        tree_col = np.array([45, 75, 40], np.float32) + 18 * _smooth_noise(rng, (h, w), (2, 5), (1, 1))[..., None]
        img[trees] = tree_col[trees]
        grass = np.array([95, 140, 60], np.float32) * rng.uniform(0.9, 1.1)
        streak = _smooth_noise(rng, (h, 4 * w), (1.5, 4), (1, 1))[:, ::4]   # thin vertical streaks
        g = grass + 22 * streak[..., None] + 12 * _smooth_noise(rng, (h, w), (15,), (1,))[..., None]
        img[hz:] = g[hz:]
    elif style == "ground":
        # KTH's outdoor scenes: the camera looks down on a wide textured ground (gravel, short grass)
        # with a strip of distant scenery at the top
        base = np.array([150, 146, 134], np.float32) * rng.uniform(0.85, 1.1)
        tone = rng.uniform(-18, 18, 3).astype(np.float32)
        g = base + tone + 26 * _smooth_noise(rng, (h, w), (1, 2, 6, 40), (1.2, 1, 0.6, 1))[..., None]
        img[:] = g
        far = np.array([105, 112, 100], np.float32) + 12 * _smooth_noise(rng, (h, w), (3, 9), (1, 1))[..., None]
        img[:hz] = far[:hz]
    elif style == "room":
        # indoors (KTH d4): a plain painted wall with a skirting board over a smooth lit floor
        wall = np.array([196, 188, 170], np.float32) * rng.uniform(0.9, 1.05)
        light = 1.0 + 0.10 * np.exp(-(((xx - rng.uniform(0.2, 0.8) * w) / (0.5 * w)) ** 2))
        img[:] = wall * light[..., None] + 4 * _smooth_noise(rng, (h, w), (4, 30), (1, 1))[..., None]
        x0 = int(rng.integers(0, w - 40))
        img[int(0.15 * h):int(0.45 * h), x0:x0 + int(rng.integers(22, 36))] = \
            np.array([120, 130, 150], np.float32) * rng.uniform(0.8, 1.2)   # a picture or a window
        floor = np.array([150, 120, 90], np.float32) * rng.uniform(0.85, 1.1)
        depth = np.clip((yy - hz) / max(h - hz, 1), 0, 1)[..., None]
        g = floor * (0.85 + 0.25 * depth) + 6 * _smooth_noise(rng, (h, w), (2, 10), (1, 1))[..., None]
        img[hz:] = g[hz:]
        img[max(hz - 3, 0):hz] = wall * 0.55                 # skirting board
    else:
        raise ValueError(f"unknown background style {style!r}: allowed 'wall', 'field', 'ground', 'room'")
    return np.clip(img, 0, 255)


def contrast_colour(colour, references, min_distance: float = MIN_CONTRAST) -> np.ndarray:
    """``colour`` (RGB) made at least ``min_distance`` away from every colour of ``references``
    ((k, 3) RGB): unchanged if it already is, else the smallest blend towards black or white (or a
    hue-keeping push away from the nearest reference) that is; the farthest candidate if none is."""
    c = np.asarray(colour, float)
    refs = np.atleast_2d(np.asarray(references, float))

    def margin(x):
        return np.linalg.norm(refs - x, axis=1).min()

    if margin(c) >= min_distance:
        return c
    cands = []
    for target in (np.zeros(3), np.full(3, 255.0)):
        for t in np.linspace(0.02, 1, 50):
            cands.append((t, c * (1 - t) + target * t))
    r = refs[np.argmin(np.linalg.norm(refs - c, axis=1))]
    for t in np.linspace(0.02, 3, 150):
        x = c + (c - r) * t
        if np.all((x >= 0) & (x <= 255)):
            cands.append((t / 3, x))
    ok = [(t, x) for t, x in cands if margin(x) >= min_distance]
    if ok:
        return min(ok, key=lambda tx: tx[0])[1]
    return max(cands, key=lambda tx: margin(tx[1]))[1]


def background_references(background, x_lo: int, x_hi: int, y_top: int, bands: int = 4) -> np.ndarray:
    """Mean colours (bands, 3) of horizontal bands of ``background`` behind a body occupying columns
    ``x_lo:x_hi`` and rows from ``y_top`` down: the colours its clothes must stand out from."""
    h = background.shape[0]
    edges = np.linspace(y_top, h, bands + 1).astype(int)
    patch = background[:, x_lo:max(x_hi, x_lo + 1)]
    return np.stack([patch[a:max(b, a + 1)].reshape(-1, 3).mean(0) for a, b in zip(edges[:-1], edges[1:])])


def draw_capsule(canvas, cover, p0, p1, radius: float, colour) -> None:
    """Paint a filled capsule (segment ``p0 -> p1``, image px, ``radius`` px) onto ``canvas``
    (H, W, 3 float) with anti-aliased edges; ``cover`` (H, W bool) gets the pixels within ``radius``."""
    h, w = cover.shape
    x0, x1 = min(p0[0], p1[0]) - radius - 1, max(p0[0], p1[0]) + radius + 1
    y0, y1 = min(p0[1], p1[1]) - radius - 1, max(p0[1], p1[1]) + radius + 1
    c0, c1 = max(int(np.floor(x0)), 0), min(int(np.ceil(x1)) + 1, w)
    r0, r1 = max(int(np.floor(y0)), 0), min(int(np.ceil(y1)) + 1, h)
    if c0 >= c1 or r0 >= r1:
        return
    yy, xx = np.mgrid[r0:r1, c0:c1].astype(np.float64)
    d = np.subtract(p1, p0, dtype=float)
    dd = d @ d
    px, py = xx - p0[0], yy - p0[1]
    t = np.clip((px * d[0] + py * d[1]) / dd, 0, 1) if dd > 1e-12 else np.zeros_like(px)
    dist = np.hypot(px - t * d[0], py - t * d[1])
    alpha = np.clip(radius + 0.5 - dist, 0, 1)[..., None]
    sub = canvas[r0:r1, c0:c1]
    sub *= 1 - alpha
    sub += alpha * np.asarray(colour, float)
    cover[r0:r1, c0:c1] |= dist <= radius


def render_motion(motion, subject, background, noise: float, blur: float, rng):
    """Frames (T, H, W, 3) uint8 RGB and true silhouettes (T, H, W) bool of a
    :class:`fqhma.data.synthetic.Motion` over ``background`` (H, W, 3 RGB float), with Gaussian sensor
    noise of ``noise`` grey levels (luminance, plus a third of it per channel) after an optical blur of
    ``blur`` px (std)."""
    import cv2

    h, w = background.shape[:2]
    lm = motion.landmarks()
    T = motion.n_frames
    frontal = motion.view == "frontal"
    # clothing colours contrasted against the background behind the body
    y_top = int(max(0, np.floor(min(v[:, 1].min() for v in lm.values()))))
    x_lo = int(max(0, np.floor(min(v[:, 0].min() for v in lm.values()))))
    x_hi = int(min(w, np.ceil(max(v[:, 0].max() for v in lm.values())) + 1))
    refs = background_references(background, x_lo, x_hi, y_top)
    col = {k: contrast_colour(v, refs) for k, v in subject.colours.items()}
    fore = col["shirt"] if subject.sleeves else col["skin"]
    colour_of = {"trunk": col["shirt"], "upper_arm": col["shirt"], "forearm": fore,
                 "thigh": col["trousers"], "shank": col["trousers"]}
    caps = sk.capsules(sk.get_skeleton("full"))
    near = [c for c in caps if not c[2].endswith("2")]
    far = [c for c in caps if c[2].endswith("2")]
    trunk = [c for c in near if c[0] == "trunk"]
    limbs = [c for c in near if c[0] != "trunk"]
    if frontal:   # legs, trunk, head, arms (in front of the trunk)
        order = ([(c, 1.0) for c in caps if c[0] in ("thigh", "shank")] + [(trunk[0], 1.0)] + ["head"]
                 + [(c, 1.0) for c in caps if c[0] in ("upper_arm", "forearm")])
    else:         # the far side in shade, then trunk and head, then the near side
        order = [(c, 0.78) for c in far] + [(trunk[0], 1.0), "head"] + [(c, 1.0) for c in limbs]
    frames = np.empty((T, h, w, 3), np.uint8)
    masks = np.zeros((T, h, w), bool)
    hr = motion.lengths["head_radius"]
    for t in range(T):
        canvas = background.astype(np.float64, copy=True)
        for item in order:
            if item == "head":
                c = lm["Hd"][t]
                draw_capsule(canvas, masks[t], c, c, hr, col["skin"])
                continue
            (key, a, b), shade = item
            draw_capsule(canvas, masks[t], lm[a][t], lm[b][t], motion.widths[key] / 2,
                         colour_of[key] * shade)
        if blur > 0:
            canvas = cv2.GaussianBlur(canvas, (0, 0), blur)
        n = rng.normal(0, noise, (h, w, 1)) + rng.normal(0, noise / 3, (h, w, 3))
        frames[t] = np.clip(np.rint(canvas + n), 0, 255).astype(np.uint8)
    return frames, masks


#: Codecs of the pinned OpenCV wheel: FFV1 lossless; MJPG (per-frame JPEG) and mp4v (MPEG-4 part 2,
#: KTH's DivX family, with motion compensation) lossy.
FOURCCS = ("FFV1", "MJPG", "mp4v")


def write_avi(path, frames, fps: float, fourcc: str = "FFV1") -> None:
    """Write RGB frames (T, H, W, 3) uint8 to an AVI file (one of :data:`FOURCCS`) with the
    project's writer (:func:`fqhma.data.video.write_video`). ``path`` must end in ``.avi``; the caller makes it atomic."""
    from fqhma.data.video import write_video

    frames = np.asarray(frames)
    if frames.ndim != 4 or frames.shape[-1] != 3 or frames.dtype != np.uint8:
        raise ValueError(f"{path}: frames must be (T, H, W, 3) uint8, got {frames.shape} {frames.dtype}")
    if fourcc not in FOURCCS:
        raise ValueError(f"codec {fourcc!r}: allowed {list(FOURCCS)}")
    write_video(path, frames[..., ::-1], fps=fps, fourcc=fourcc)  # OpenCV writes BGR


def read_avi(path) -> np.ndarray:
    """All frames of a video file as RGB (T, H, W, 3) uint8 (:func:`fqhma.data.video.read_frames`);
    ValueError (VideoError) naming the file if unreadable or truncated."""
    from fqhma.data.video import read_frames

    return read_frames(path, color="rgb")


def write_masks(path, masks) -> None:
    """True silhouettes in the format of ``data/silhouettes`` (:func:`fqhma.io.save_masks`)."""
    from fqhma.io import save_masks

    save_masks(Path(path), np.asarray(masks, bool))
