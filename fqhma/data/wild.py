"""What cameras do, for the synthetic data (issue 26): depth, zoom, shake, light, shadows, edges.

An environment with any key of :data:`fqhma.data.synthetic.WILD_KEYS` set is drawn here instead of
by :func:`fqhma.data.synthetic.render`. A clip is simulated as before (:func:`~fqhma.data.synthetic.
simulate`, on an unbounded floor) and then staged (:func:`stage`):

- *depth* (``depth_change``): a travelling subject walks towards or away from the camera; its scale
  ``s`` changes by up to that ratio over the clip, ``1 / s`` linear in time (constant speed in depth),
  and its feet move on the floor between the horizon and the ground row as perspective has them;
- *edges*: that fraction of the travelling clips enters or leaves through the frame's side edges,
  from or to out of view; the clip keeps the longest run of frames in which at least ``edge_visible``
  of the body's width is in view;
- *zoom*: the camera zooms in or out by up to that ratio, smoothly over part of the clip, about a
  point near the frame's centre (background and body alike, as KTH's d2);
- *shake*: a smooth random translation of the camera (std px), background and body alike;

and rendered (:func:`render`): the background warped by the camera, the subject's cast shadow on the
floor (an affine projection of its silhouette from the feet's ground row, of ``shadow_length`` body
heights towards ``shadow_direction``, blurred by ``shadow_softness`` body heights, darkening the floor
by ``shadow`` at its core), the body (:mod:`fqhma.data.body`, or the tracker's capsules; blurred by
its motion while the shutter is open, ``exposure`` of the frame interval), a slow drift
of the light (``light_drift``: gain amplitude), optical blur, a monochrome sensor (``grey``) and noise. The true silhouette is
the body alone, never its shadow; ``visible`` is the fraction of it inside the frame. Joint angles
are unchanged by all of this (zoom and shake are a scale and a translation, not a rotation).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from fqhma.data import body as bd

#: Background margin (px) beyond the frame on every side, for the shake.
MARGIN = 12
#: Most sub-frame poses a frame's motion blur averages (``exposure``; a pixel of travel apart or less
#: up to this many).
MAX_EXPOSURE_SAMPLES = 16
#: Rec. 601 luma weights of a monochrome camera (``grey``).
LUMA = np.array([0.299, 0.587, 0.114])


def _smoothstep(x):
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def _slice(motion, a: int, b: int):
    """The frames ``a:b`` of a Motion."""
    return replace(motion, angles={k: v[a:b] for k, v in motion.angles.items()}, tx=motion.tx[a:b],
                   ty=motion.ty[a:b], scale=None if motion.scale is None else motion.scale[a:b],
                   camera=None if motion.camera is None else {k: v[a:b] for k, v in motion.camera.items()})


def _horizontal_extent(motion, s):
    """Extent (px) of the body relative to its hip per frame at scale ``s`` (T,): (lo, hi)."""
    h = motion.style["height_px"]
    xs = np.stack([v[:, 0] for v in motion.world_landmarks().values()])
    return s * (xs.min(0) - 0.2 * h), s * (xs.max(0) + 0.2 * h)


def _depth_scale(env, motion, rng):
    """Per-frame scale of the subject (T,) from ``depth_change``."""
    from fqhma.data.synthetic import TRAVELLING

    T = motion.n_frames
    if env.depth_change <= 1.0:
        return np.ones(T)
    if motion.activity not in TRAVELLING:    # stands at one depth of the range
        return np.full(T, env.depth_change ** rng.uniform(-0.5, 0.5))
    r = env.depth_change ** rng.uniform(0.5, 1.0)
    r = r if rng.random() < 0.5 else 1.0 / r    # approaching or receding
    s0, s1 = r ** -0.5, r ** 0.5
    return 1.0 / (1.0 / s0 + (1.0 / s1 - 1.0 / s0) * np.arange(T) / max(T - 1, 1))


def _longest_run(ok: np.ndarray) -> tuple[int, int]:
    """``(a, b)``: the longest run ``ok[a:b]`` of True (the first of the longest; ``ok`` has a True)."""
    edges = np.diff(np.concatenate([[0], ok.astype(np.int8), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    j = int(np.argmax(ends - starts))
    return int(starts[j]), int(ends[j])


def _camera(env, T, rng):
    """Zoom (T,), its centre (2,) and the shake (T, 2) of one clip."""
    z = np.ones(T)
    centre = np.array([env.width, env.height], float) / 2
    if env.zoom > 1.0:
        zr = env.zoom ** rng.uniform(0.5, 1.0)
        a, d = rng.uniform(0.0, 0.4) * T, max(rng.uniform(0.3, 0.6) * T, 1.0)
        ramp = _smoothstep((np.arange(T) - a) / d)
        z = 1.0 + (zr - 1.0) * (ramp if rng.random() < 0.5 else 1.0 - ramp)
        centre = centre * (1.0 + rng.uniform(-0.15, 0.15, 2))
    shift = np.zeros((T, 2))
    if env.shake > 0:
        k = np.exp(-0.5 * (np.arange(-6, 7) / 2.0) ** 2)       # smooth over a few frames
        w = rng.normal(0, 1, (T + 12, 2))
        sm = np.stack([np.convolve(w[:, i], k, "valid") for i in range(2)], 1)
        shift = env.shake * sm / max(sm.std(), 1e-9)
    return z, centre, shift


def stage(motion, env, rng):
    """``motion`` (simulated on an unbounded floor at the environment's scale) placed in ``env``'s
    frame with depth, edges, zoom and shake: a Motion in frame coordinates with ``scale`` and
    ``camera`` set (``visible`` is filled by :func:`render`). Deterministic from ``rng``."""
    from fqhma.data.synthetic import HORIZON, TRAVELLING

    T = motion.n_frames
    s = _depth_scale(env, motion, rng)
    hz = HORIZON[env.style] * (env.height + 2 * MARGIN) - MARGIN     # the horizon row of the base view
    ground = hz + (env.ground_y - hz) * s                              # the feet's row, perspective
    hip_height = env.ground_y - motion.ty
    dx = np.diff(motion.tx, prepend=motion.tx[0])
    x = np.cumsum(s * dx)                                              # travel, relative to frame 0
    lo, hi = _horizontal_extent(motion, s)
    lo, hi = x + lo, x + hi
    W, h0 = float(env.width), motion.style["height_px"]
    travelling = motion.activity in TRAVELLING
    mode = "inside"
    if travelling and env.edges > 0:
        u = rng.random()
        mode = "enter" if u < env.edges / 2 else ("exit" if u < env.edges else "inside")
    d = motion.direction
    # an entering body starts out of view, a leaving one ends out of view (the hip 0.3-0.7 body
    # heights past the edge, at most half as far as the body gets from there), so that the clip
    # begins or ends with a fragment of the body in view, as KTH's clips do
    if mode in ("enter", "exit"):
        # k: the clip's end out of view; its edge; the way out of view from it
        k, edge, away = (0, 0.0 if d > 0 else W, -d) if mode == "enter" else (-1, W if d > 0 else 0.0, d)
        reach = float(np.max(-away * (x - x[k])))        # how far in the body gets from that end
        out = min(rng.uniform(0.3, 0.7) * h0 * s[k], 0.5 * max(reach, 0.0))
        x0 = edge + away * out - x[k]
    else:
        left_need = np.maximum.accumulate(2.0 - lo)
        right_allow = np.minimum.accumulate(W - 2.0 - hi)
        fits = np.nonzero(left_need <= right_allow)[0]
        if len(fits) == 0:
            raise ValueError(f"{motion.sequence_id}: the body does not fit the frame")
        n = int(fits[-1]) + 1
        x0 = left_need[n - 1] + rng.random() * (right_allow[n - 1] - left_need[n - 1])
    vis = (np.clip(hi + x0, 0, W) - np.clip(lo + x0, 0, W)) / np.maximum(hi - lo, 1e-9)
    need = env.edge_visible if mode != "inside" else 1.0 - 1e-9
    ok = vis >= need
    if not ok.any():
        raise ValueError(f"{motion.sequence_id}: no frame with {need:.2f} of the body's width in view "
                         f"(synthetic.environments.{env.name}.edge_visible; a longer clip, or a lower value)")
    a, b = _longest_run(ok)
    z, centre, shift = _camera(env, T, rng)
    tx_s, ty_s, gy_s = x0 + x, ground - s * hip_height, ground
    tx = z * (tx_s - centre[0]) + centre[0] + shift[:, 0]
    ty = z * (ty_s - centre[1]) + centre[1] + shift[:, 1]
    gy = z * (gy_s - centre[1]) + centre[1] + shift[:, 1]
    cam = {"zoom": z, "shift_x": shift[:, 0], "shift_y": shift[:, 1], "ground_y": gy,
           "centre_x": np.full(T, centre[0]), "centre_y": np.full(T, centre[1]), "visible": np.ones(T)}
    staged = replace(motion, tx=tx, ty=ty, scale=s * z, camera=cam)
    return _slice(staged, a, b)


def background(env, seed: int) -> np.ndarray:
    """The static scene of ``env`` with :data:`MARGIN` px beyond the frame on every side:
    (H + 2 MARGIN, W + 2 MARGIN, 3) float32 RGB 0-255, deterministic from ``seed``."""
    from fqhma.data.render import make_background
    from fqhma.data.synthetic import HORIZON, _code

    rng = np.random.default_rng([seed, 31, _code(env.name)])
    return make_background(env.style, env.width + 2 * MARGIN, env.height + 2 * MARGIN,
                           HORIZON[env.style], rng)


def base_view(big: np.ndarray) -> np.ndarray:
    """The frame-sized centre of :func:`background`: the scene as the unmoved camera sees it."""
    return big[MARGIN:-MARGIN, MARGIN:-MARGIN]


def _shadow_matrix(env, gy: float):
    """Affine map (2, 3) of image points onto their floor shadow below the ground row ``gy``: a point
    ``g`` px above that row moves ``shadow_length g`` px along ``shadow_direction``."""
    th = np.deg2rad(env.shadow_direction)
    c, s = env.shadow_length * np.cos(th), env.shadow_length * np.sin(th)
    if abs(s) < 0.05:            # a shadow along the ground row still has some height in the image
        s = 0.05 if s >= 0 else -0.05
    return np.array([[1.0, -c, c * gy], [0.0, s, gy * (1.0 - s)]])


def _colours(subject, figure, env, bg, motion):
    """The subject's clothing colours kept ``env.contrast`` away from the background behind them."""
    from fqhma.data.render import background_references, contrast_colour

    w = bg.shape[1]
    xs = motion.tx
    x_lo = int(np.clip(np.floor(xs.min() - 20), 0, w - 1))
    x_hi = int(np.clip(np.ceil(xs.max() + 20), x_lo + 1, w))
    refs = background_references(bg, x_lo, x_hi, int(np.clip(motion.ty.min() - 40, 0, bg.shape[0] - 1)))
    col = dict(figure.colours if figure is not None else subject.colours)
    if env.grey:     # a monochrome camera sees luminance only: keep that apart
        refs = np.repeat(refs @ LUMA[:, None], 3, axis=1)
    for k in ("shirt", "trousers", "coat", "skin"):
        if k in col:
            c = np.asarray(col[k], float)
            col[k] = tuple(contrast_colour(np.full(3, c @ LUMA) if env.grey else c, refs, env.contrast))
    return col


def _drawer(motion, figure, colours, h: float, scale: float):
    """``lt -> layers`` of one frame's body (:mod:`fqhma.data.body`) at landmarks ``lt`` (px): the
    figure, or the tracker's capsules when ``figure`` is None."""
    if figure is not None:
        return lambda lt: bd.layers(figure, lt, h, motion.direction, motion.view)
    widths = {k: v * scale for k, v in motion.widths.items()}
    rgb = {k: np.asarray(v) for k, v in colours.items()}
    return lambda lt: bd.capsule_layers(lt, widths, motion.lengths["head_radius"] * scale, rgb, motion.view)


def _exposed(draw, lm: dict, t: int, exposure: float, h: float):
    """The body of frame ``t`` as the sensor sees it while the shutter is open for ``exposure`` of
    the frame interval, centred on the frame's instant: premultiplied colour and coverage averaged over
    sub-frame poses (landmarks ``lm`` (T, 2) px each, linear between frames and extrapolated past the
    clip's ends, at the midpoints of at most :data:`MAX_EXPOSURE_SAMPLES` equal parts of the exposure,
    each part a pixel of travel or less where that many suffice), the sharp body at the frame's instant
    (coverage >= 0.5: the truth) and their common grid ``(x0, y0, width, height)`` px. ``h``: the body
    height (px) that pads the grid."""
    lt = {k: v[t] for k, v in lm.items()}
    T = len(next(iter(lm.values())))
    if exposure <= 0 or T < 2:
        box = bd.bounding_box(lt, h)
        pre, alpha = bd.rasterise(draw(lt), *box)
        return pre, alpha, alpha >= 0.5, box
    # the fastest landmark's travel per frame, on whichever side of the frame it is faster
    speed = max(float(np.abs(np.diff(v[max(t - 1, 0):t + 2], axis=0)).max()) for v in lm.values())
    n = int(np.clip(np.ceil(speed * exposure), 1, MAX_EXPOSURE_SAMPLES))
    poses = [_pose_at(lm, u, T) for u in t + exposure * ((np.arange(n) + 0.5) / n - 0.5)]
    boxes = np.array([bd.bounding_box(p, h) for p in poses + [lt]])
    x0, y0 = boxes[:, 0].min(), boxes[:, 1].min()
    x1, y1 = (boxes[:, 0] + boxes[:, 2]).max(), (boxes[:, 1] + boxes[:, 3]).max()
    box = (int(x0), int(y0), int(x1 - x0), int(y1 - y0))
    pre, alpha = np.zeros((box[3], box[2], 3)), np.zeros((box[3], box[2]))
    for p in poses:
        c, a = bd.rasterise(draw(p), *box)
        pre += c / len(poses)
        alpha += a / len(poses)
    return pre, alpha, bd.rasterise(draw(lt), *box)[1] >= 0.5, box


def _pose_at(lm: dict, u: float, T: int) -> dict:
    """Landmarks at the time ``u`` (frames): linear between the frames about it, the first or last
    pair's line beyond the clip's ends."""
    i = int(np.clip(np.floor(u), 0, T - 2))
    return {k: v[i] + (u - i) * (v[i + 1] - v[i]) for k, v in lm.items()}


def render(motion, subject, env, big, seed: int, figure=None):
    """Frames (T, H, W, 3) uint8 RGB, true silhouettes (T, H, W) bool (the body without its shadow)
    and the visible fraction (T,) of a staged ``motion`` (:func:`stage`) over ``big``
    (:func:`background`). ``figure``: a :class:`fqhma.data.body.Figure`, or None for the tracker's
    capsules. Noise is deterministic from ``seed`` and the sequence id."""
    import cv2

    from fqhma.data.synthetic import _code

    rng = np.random.default_rng([seed, 47, _code(motion.sequence_id)])
    H, W = env.height, env.width
    T = motion.n_frames
    lm = motion.landmarks()
    cam = motion.camera
    h_px = motion.style["height_px"] * motion.scale
    col = _colours(subject, figure, env, base_view(big), motion)
    if figure is not None:
        figure = replace(figure, colours=col)
    frames = np.empty((T, H, W, 3), np.uint8)
    masks = np.zeros((T, H, W), bool)
    visible = np.ones(T)
    t_s = np.arange(T) / env.fps
    period, phase = rng.uniform(3.0, 6.0), rng.uniform(0, 2 * np.pi, 4)
    gain = 1.0 + env.light_drift * np.sin(2 * np.pi * t_s[:, None] / period + phase[None, :3]
                                          + np.array([0.0, 0.15, 0.3]))[..., :]
    gain = gain * (1.0 + env.light_drift * np.sin(2 * np.pi * t_s / (1.7 * period) + phase[3]))[:, None]
    for t in range(T):
        z = cam["zoom"][t]
        c = np.array([cam["centre_x"][t], cam["centre_y"][t]])
        d = np.array([cam["shift_x"][t], cam["shift_y"][t]])
        M = np.array([[z, 0.0, -z * (MARGIN + c[0]) + c[0] + d[0]],
                      [0.0, z, -z * (MARGIN + c[1]) + c[1] + d[1]]])
        if z == 1.0 and not d.any():
            img = base_view(big).astype(np.float64)
        else:
            img = cv2.warpAffine(big, M, (W, H), flags=cv2.INTER_LINEAR,
                                 borderMode=cv2.BORDER_REFLECT).astype(np.float64)
        draw = _drawer(motion, figure, col, h_px[t], motion.scale[t])
        pre, alpha, sharp, (x0, y0, bw, bh) = _exposed(draw, lm, t, env.exposure, h_px[t])
        if env.shadow > 0:
            Ms = _shadow_matrix(env, cam["ground_y"][t]) @ np.array([[1.0, 0, x0], [0, 1.0, y0], [0, 0, 1]])
            sh = cv2.warpAffine(alpha.astype(np.float32), Ms, (W, H), flags=cv2.INTER_LINEAR)
            sig = env.shadow_softness * h_px[t]
            if sig > 0.3:
                sh = cv2.GaussianBlur(sh, (0, 0), sig)
            img *= (1.0 - env.shadow * np.clip(sh, 0, 1))[..., None]
        # the body's grid cut to the frame
        fx0, fy0, fx1, fy1 = max(x0, 0), max(y0, 0), min(x0 + bw, W), min(y0 + bh, H)
        full = float(sharp.sum())
        if fx1 > fx0 and fy1 > fy0:
            a = alpha[fy0 - y0:fy1 - y0, fx0 - x0:fx1 - x0]
            p = pre[fy0 - y0:fy1 - y0, fx0 - x0:fx1 - x0]
            sub = img[fy0:fy1, fx0:fx1]
            img[fy0:fy1, fx0:fx1] = sub * (1 - a[..., None]) + p
            masks[t, fy0:fy1, fx0:fx1] = sharp[fy0 - y0:fy1 - y0, fx0 - x0:fx1 - x0]
        visible[t] = masks[t].sum() / full if full > 0 else 0.0
        img *= gain[t]
        if env.blur > 0:
            img = cv2.GaussianBlur(img, (0, 0), env.blur)
        if env.grey:
            img = np.repeat(img @ LUMA[:, None], 3, axis=2)
            n = rng.normal(0, env.noise, (H, W, 1))
        else:
            n = rng.normal(0, env.noise, (H, W, 1)) + rng.normal(0, env.noise / 3, (H, W, 3))
        frames[t] = np.clip(np.rint(img + n), 0, 255).astype(np.uint8)
    cam["visible"] = visible
    return frames, masks, visible


def simulate(subject, activity, env, repetition: int, n_frames: int, seed: int):
    """A staged Motion (:func:`stage`) of ``subject`` doing ``activity`` in the wild environment
    ``env``: simulated on an unbounded floor, then placed. Deterministic from ``seed`` and the keys."""
    from fqhma.data import synthetic as sy

    floor = replace(env, width=100000)
    m = sy.simulate(subject, activity, floor, repetition, n_frames, seed)
    rng = np.random.default_rng([seed, 43, subject.index, sy._code(activity), sy._code(env.name), repetition])
    return stage(m, env, rng)


def figure_for(subject, env, seed: int):
    """The body drawn for ``subject`` in ``env``: a :class:`fqhma.data.body.Figure` for ``body:
    figure``, None for the tracker's capsules."""
    if env.body != "figure":
        return None
    return bd.make_figure(seed, subject.index, subject.colours, env.outfit)
