"""Synthetic static-camera scenes with known silhouettes, for tests of fqhma.data.silhouettes and the
extract stage (independent of the synthesize stage)."""
from __future__ import annotations

import numpy as np


def background(h=96, w=128, seed=0) -> np.ndarray:
    """A textured, wall-like background (float32 BGR in 0..255): tiles of varying beige plus grain."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:h, 0:w]
    tiles = rng.uniform(-18, 18, (h // 8 + 1, w // 12 + 1))[yy // 8, xx // 12]
    base = np.stack([150 + tiles, 170 + tiles, 185 + tiles], -1)
    return (base + rng.normal(0, 4, (h, w, 1))).astype(np.float32)


def person_mask(h, w, cx, cy, arm_phase=0.0, spread=0.0) -> np.ndarray:
    """Body (torso, head, legs) centred at (cx, cy) plus two arms raised by ``arm_phase`` in [0, 1];
    the feet ``spread`` px further apart each."""
    yy, xx = np.mgrid[0:h, 0:w]
    m = (abs(xx - cx) <= 5) & (yy >= cy - 14) & (yy <= cy + 6)  # torso
    m |= (xx - cx) ** 2 + (yy - (cy - 20)) ** 2 <= 25  # head
    for side in (-1, 1):  # legs, leaning out by ``spread`` at the feet
        lx = cx + side * (3 + spread * (yy - cy - 6) / 18.0)
        m |= (abs(xx - lx) <= 2) & (yy > cy + 6) & (yy <= cy + 24)
    ang = np.pi * (0.1 + 0.8 * arm_phase)  # from hanging down to raised
    for side in (-1, 1):
        for s in np.linspace(0, 16, 33):
            px = cx + side * (6 + s * np.sin(ang))
            py = cy - 12 + s * np.cos(ang)
            m |= (xx - px) ** 2 + (yy - py) ** 2 <= 4
    return m


def render(kind="walk", t=30, h=96, w=128, seed=0, shift=(0, 0), gain=1.0, shadow=False, noise=3.0,
           bg_seed=0):
    """Frames uint8 (T, H, W, 3) and true masks bool (T, H, W).

    ``walk``: the person crosses the field; ``stay``: torso fixed at the centre, arms waving; ``jack``:
    a jumping jack at the centre: arms waving, feet spreading by up to 8 px, the body rising by 3 px.
    ``shift`` moves the camera by whole pixels, ``gain`` scales the exposure, ``shadow`` casts a
    darker, same-chroma patch beside the feet.
    """
    rng = np.random.default_rng(seed)
    bg = np.roll(background(h + 8, w + 8, bg_seed), shift, axis=(0, 1))[4:4 + h, 4:4 + w] * gain
    frames = np.empty((t, h, w, 3), np.uint8)
    masks = np.empty((t, h, w), bool)
    cloth = np.array([120, 60, 40], np.float32)  # blue-ish shirt in BGR
    for k in range(t):
        if kind == "walk":
            cx, phase = int(15 + (w - 30) * k / max(t - 1, 1)), 0.1
        else:
            cx, phase = w // 2, 0.5 + 0.5 * np.sin(2 * np.pi * k / 12)
        jack = kind == "jack"
        cy = h // 2 - (int(round(3 * phase)) if jack else 0)
        m = person_mask(h, w, cx, cy, phase, 8.0 * phase if jack else 0.0)
        img = bg.copy()
        if shadow:
            yy, xx = np.mgrid[0:h, 0:w]
            sh = (abs(yy - (cy + 25)) <= 2) & (xx > cx + 4) & (xx < cx + 30) & ~m
            img[sh] *= 0.75
        img[m] = cloth
        frames[k] = np.clip(img + rng.normal(0, noise, img.shape), 0, 255).astype(np.uint8)
        masks[k] = m
    return frames, masks
