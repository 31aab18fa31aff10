"""A second body for the synthetic data, independent of the tracker's model (issue 26).

:mod:`fqhma.data.render` draws the tracker's own capsules (:func:`fqhma.skeleton.capsules`), which
the likelihood fits by construction. This module draws a person from the same joint positions with a
shape of its own: tapered limbs (round cones), a torso wider at the shoulders than at the hips (seen
from the front) and deeper at the chest than at the waist (from the side), shoulders and hips a
body-width apart in frontal views (the arms and legs hang from there, not from one shoulder point),
an elliptic head, hair, hands, feet and shoes, and clothes: fitted or loose trousers, shorts, a
skirt whose hem follows the knees, a coat down to mid-thigh. Every shape is a signed distance field
(px) evaluated on the pixel grid around the body; coverage is ``clip(0.5 - d, 0, 1)`` (an antialiased
edge one pixel wide); layers are composited back to front.

Sizes are fractions of the body height ``h`` (px in the image, per frame), so the same figure can
approach or recede. Pixel convention as :mod:`fqhma.data.render`: pixel ``(i, j)`` is centred at
``(x, y) = (j, i)``, y down.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Outfits an environment can dress its people in: ``plain`` (shirt and fitted trousers) or ``varied``
#: (a per-subject choice of coat, skirt, loose trousers or shorts, as in KTH's scenario d3).
OUTFITS = ("plain", "varied")
TOPS = ("shirt", "coat")
BOTTOMS = ("trousers", "loose", "skirt", "shorts")
HAIRS = ("short", "long", "none")
_HAIR_COLOURS = [(25, 20, 18), (60, 40, 25), (110, 75, 40), (190, 160, 100), (150, 150, 150)]
_COATS = [(60, 55, 50), (30, 35, 55), (120, 95, 60), (140, 30, 35), (200, 195, 185), (45, 70, 50)]
_SHOES = [(25, 25, 25), (70, 50, 35), (120, 115, 110)]


@dataclass(frozen=True)
class Figure:
    """Body shape and clothes of one person. Lengths are fractions of the body height; ``limbs``
    holds (proximal, distal) radii per segment; colours are RGB 0-255."""

    shoulder: float      # half-width of the shoulders, frontal view
    hip: float           # half-width of the hips, frontal view
    chest: float         # half-depth of the chest, side view
    waist: float         # half-depth of the waist, side view
    seat: float          # half-depth at the hips, side view
    limbs: dict
    head: tuple          # (half-width, half-height) of the head ellipse
    neck: float          # neck radius
    hand: float          # hand length
    foot: float          # foot length
    hair: str
    top: str
    bottom: str
    long_sleeves: bool
    colours: dict


def make_figure(seed: int, index: int, colours: dict, outfit: str = "plain") -> Figure:
    """Figure of subject ``index`` (0-based) from ``seed``: its body shape is the same in every
    environment; ``outfit`` picks its clothes (:data:`OUTFITS`). ``colours``: the subject's ``shirt``,
    ``trousers`` and ``skin`` (RGB, :func:`fqhma.data.synthetic.make_subject`)."""
    if outfit not in OUTFITS:
        raise ValueError(f"outfit {outfit!r}: allowed {list(OUTFITS)}")
    rng = np.random.default_rng([seed, 61, index])
    u = lambda lo, hi: float(rng.uniform(lo, hi))   # noqa: E731
    build = u(0.85, 1.2)                           # slim to broad
    female = rng.random() < 0.4
    limbs = {"upper_arm": (0.030 * build, 0.023 * build), "forearm": (0.023 * build, 0.017 * build),
             "thigh": (0.050 * build, 0.032 * build), "shank": (0.032 * build, 0.021 * build)}
    hair = str(rng.choice(HAIRS, p=[0.55, 0.3, 0.15] if female else [0.8, 0.05, 0.15]))
    w = np.random.default_rng([seed, 67, index])     # the varied wardrobe, apart from the body
    top, bottom, long_sleeves = "shirt", "trousers", bool(rng.random() < 0.5)
    if outfit == "varied":
        top = str(w.choice(TOPS, p=[0.45, 0.55]))
        bottom = str(w.choice(BOTTOMS, p=[0.25, 0.3, 0.3, 0.15] if female else [0.35, 0.45, 0.0, 0.2]))
        long_sleeves = top == "coat" or bool(w.random() < 0.5)
    col = dict(colours)
    col["hair"] = tuple(np.array(_HAIR_COLOURS[rng.integers(len(_HAIR_COLOURS))], float))
    col["shoes"] = tuple(np.array(_SHOES[rng.integers(len(_SHOES))], float))
    col["coat"] = tuple(np.array(_COATS[w.integers(len(_COATS))], float) * w.uniform(0.85, 1.1))
    return Figure(shoulder=u(0.115, 0.135) * build ** 0.5, hip=u(0.085, 0.10) * (1.1 if female else 1.0),
                  chest=u(0.070, 0.085) * build, waist=u(0.060, 0.072) * build, seat=u(0.065, 0.078) * build,
                  limbs=limbs, head=(u(0.050, 0.058), u(0.064, 0.072)), neck=u(0.022, 0.027),
                  hand=u(0.045, 0.055), foot=u(0.13, 0.15), hair=hair, top=top, bottom=bottom,
                  long_sleeves=long_sleeves, colours=col)


# ----------------------------------------------------------------------------------------------
# signed distance fields (px) on a grid X, Y


def sd_round_cone(X, Y, a, b, r1, r2):
    """Distance to the convex hull of a disc of radius ``r1`` at ``a`` and one of ``r2`` at ``b``
    (a tapered limb), negative inside (Quilez's exact round-cone distance in the plane)."""
    ba = np.subtract(b, a, dtype=float)
    l2 = max(float(ba @ ba), 1e-9)
    rr = r1 - r2
    a2 = l2 - rr * rr
    if a2 <= 0:          # one disc contains the other
        return np.minimum(np.hypot(X - a[0], Y - a[1]) - r1, np.hypot(X - b[0], Y - b[1]) - r2)
    px, py = X - a[0], Y - a[1]
    y = px * ba[0] + py * ba[1]
    z = y - l2
    qx, qy = px * l2 - ba[0] * y, py * l2 - ba[1] * y
    x2 = qx * qx + qy * qy
    y2, z2 = y * y * l2, z * z * l2
    k = np.sign(rr) * rr * rr * x2
    d_mid = (np.sqrt(x2 * a2 / l2) + y * rr) / l2 - r1
    d = np.where(np.sign(z) * a2 * z2 > k, np.sqrt(x2 + z2) / l2 - r2, d_mid)
    return np.where(np.sign(y) * a2 * y2 < k, np.sqrt(x2 + y2) / l2 - r1, d)


def sd_polygon(X, Y, pts):
    """Signed distance to a simple polygon with vertices ``pts`` (k, 2), negative inside."""
    pts = np.asarray(pts, float)
    d = np.full(X.shape, np.inf)
    inside = np.zeros(X.shape, bool)
    for i in range(len(pts)):
        a, b = pts[i - 1], pts[i]
        e = b - a
        wx, wy = X - a[0], Y - a[1]
        t = np.clip((wx * e[0] + wy * e[1]) / max(float(e @ e), 1e-12), 0.0, 1.0)
        d = np.minimum(d, np.hypot(wx - e[0] * t, wy - e[1] * t))
        c1, c2 = Y >= a[1], Y < b[1]
        c3 = e[0] * wy > e[1] * wx
        flip = (c1 & c2 & c3) | (~c1 & ~c2 & ~c3)
        inside ^= flip
    return np.where(inside, -d, d)


def sd_ellipse(X, Y, c, axis, ra, rb):
    """Approximate signed distance (px) to an ellipse centred at ``c`` with half-axis ``ra`` along the
    unit vector ``axis`` and ``rb`` across it (exact on the axes; good to a fraction of a pixel at the
    sizes drawn here)."""
    px, py = X - c[0], Y - c[1]
    qa = (px * axis[0] + py * axis[1]) / ra
    qb = (-px * axis[1] + py * axis[0]) / rb
    k0 = np.hypot(qa, qb)
    k1 = np.hypot(qa / ra, qb / rb)
    return k0 * (k0 - 1.0) / np.maximum(k1, 1e-9)


# ----------------------------------------------------------------------------------------------
# the figure's layers


def _unit(v):
    v = np.asarray(v, float)
    n = np.hypot(v[0], v[1])
    return v / n if n > 1e-9 else np.array([0.0, -1.0])


def layers(fig: Figure, lm: dict, h: float, facing: int, view: str, shade: float = 0.78):
    """The figure's layers back to front: ``[(rgb, [shape, ...]), ...]`` for one frame; a shape is
    ``("cone", a, b, r1, r2)``, ``("poly", points, rounding)`` or ``("ellipse", centre, axis, ra, rb)``
    (px, see :func:`shape_sdf`).

    ``lm``: landmark name -> image position (px, y down) of the ``full`` skeleton (``H, S, Hd, E, W,
    K, A, E2, W2, K2, A2``); ``h``: body height in the image (px); ``facing``: +1 image-right, -1 left;
    ``view``: ``side`` or ``frontal``; ``shade``: brightness of the far limbs in a side view."""
    H, S, Hd = (np.asarray(lm[k], float) for k in ("H", "S", "Hd"))
    u = _unit(S - H)                                   # up the trunk
    n = facing * np.array([-u[1], u[0]])                # forward (side view) / image-right (frontal)
    lt = float(np.hypot(*(S - H)))
    c = {k: np.asarray(v, float) for k, v in fig.colours.items()}
    top = c["coat"] if fig.top == "coat" else c["shirt"]
    bottom = c["trousers"]
    frontal = view == "frontal"

    def P(a, b):                                        # a point of the trunk frame
        return H + u * (a * lt) + n * (b * h)

    # torso profile: (position along the trunk, back/left edge, front/right edge), body heights
    if frontal:
        prof = [(-0.10, -fig.hip, fig.hip), (0.40, -0.85 * fig.hip, 0.85 * fig.hip),
                (0.85, -fig.shoulder, fig.shoulder), (1.02, -0.8 * fig.shoulder, 0.8 * fig.shoulder)]
    else:
        prof = [(-0.10, -fig.seat, 0.9 * fig.seat), (0.40, -fig.waist, fig.waist),
                (0.78, -0.85 * fig.chest, fig.chest), (1.02, -0.7 * fig.chest, 0.6 * fig.chest)]
    if fig.top == "coat":   # a coat down to mid-thigh, flared
        hem = -0.75 * (0.245 / 0.288)  # mid-thigh, in trunk lengths
        w0 = 1.4 * (fig.hip if frontal else fig.seat)
        prof = [(hem, -w0, w0)] + [(a, lo * 1.2, hi * 1.2) for a, lo, hi in prof]
    torso_pts = [P(a, hi) for a, _, hi in prof] + [P(a, lo) for a, lo, _ in reversed(prof)]
    torso = [("poly", np.array(torso_pts), 0.012 * h)]

    sleeve = 0.014 if fig.top == "coat" else 0.004
    limb = dict(fig.limbs)
    if fig.bottom == "loose":
        limb["thigh"], limb["shank"] = (0.060, 0.050), (0.050, 0.047)

    def limb_sdf(key, a, b, extra=0.0):
        r1, r2 = limb[key]
        return ("cone", a, b, (r1 + extra) * h, (r2 + extra) * h)

    def arm(side, off):
        E, W = np.asarray(lm["E" + side], float) + off, np.asarray(lm["W" + side], float) + off
        Sx = S + off
        d = _unit(W - E)
        upper = [limb_sdf("upper_arm", Sx, E, sleeve)]
        fore = [limb_sdf("forearm", E, W, sleeve if fig.long_sleeves else 0.0)]
        hand = [("ellipse", W + d * (0.45 * fig.hand * h), d, 0.5 * fig.hand * h, 0.022 * h)]
        return [(top, upper), (top if fig.long_sleeves else c["skin"], fore), (c["skin"], hand)]

    def leg(side, off):
        K, A = np.asarray(lm["K" + side], float) + off, np.asarray(lm["A" + side], float) + off
        Hx = H + off
        d = _unit(A - K)
        if frontal:
            shoe = [("ellipse", A + d * (0.02 * h), np.array([1.0, 0.0]), 0.035 * h, 0.025 * h)]
        else:
            fw = facing * np.array([d[1], -d[0]])       # along the foot, towards the toes
            pts = [A - fw * (0.035 * fig.foot / 0.14 * h) + d * (0.03 * h), A + fw * (fig.foot * h) + d * (0.03 * h),
                   A + fw * (0.5 * fig.foot * h) - d * (0.005 * h), A - fw * (0.02 * h) - d * (0.01 * h)]
            shoe = [("poly", np.array(pts), 0.008 * h)]
        shank_col = c["skin"] if fig.bottom in ("skirt", "shorts") else bottom
        return [(bottom, [limb_sdf("thigh", Hx, K)]), (shank_col, [limb_sdf("shank", K, A)]),
                (c["shoes"], shoe)]

    if frontal:   # arms and legs hang from shoulders and hips a body-width apart
        sgn = {s: (1.0 if float((np.asarray(lm["E" + s]) - S) @ n) >= 0 else -1.0) for s in ("", "2")}
        if sgn[""] == sgn["2"]:
            sgn["2"] = -sgn[""]
        arm_off = {s: n * (sgn[s] * (fig.shoulder - limb["upper_arm"][0]) * h) for s in sgn}
        lsg = {s: (1.0 if float((np.asarray(lm["K" + s]) - H) @ n) >= 0 else -1.0) for s in ("", "2")}
        if lsg[""] == lsg["2"]:
            lsg["2"] = -lsg[""]
        leg_off = {s: n * (lsg[s] * 0.55 * fig.hip * h) for s in lsg}
        near_arm, far_arm = arm("", arm_off[""]), arm("2", arm_off["2"])
        near_leg, far_leg = leg("", leg_off[""]), leg("2", leg_off["2"])
        far_shade = 1.0
    else:         # the far shoulder a little behind the near one
        near_arm, far_arm = arm("", 0.0 * n), arm("2", -n * (0.015 * h))
        near_leg, far_leg = leg("", 0.0 * n), leg("2", -n * (0.01 * h))
        far_shade = shade

    head_axis = -u
    head_c = Hd + u * (0.012 * h)
    head = [("ellipse", head_c, head_axis, fig.head[1] * h, fig.head[0] * h)]
    neck = [limb_sdf_fixed(S, head_c, fig.neck * h)]
    hair_back = 0.0 if frontal else 0.012
    hair_c = head_c + u * (0.012 * h) - n * (hair_back * h)
    hair = [("ellipse", hair_c, head_axis, (fig.head[1] + 0.006) * h, (fig.head[0] + 0.007) * h)]
    long_hair = [limb_sdf_fixed(head_c - n * (hair_back * h), S + u * (0.02 * lt) - n * (1.5 * hair_back * h),
                                0.9 * fig.head[0] * h, 0.8 * fig.head[0] * h)]

    out = []
    out += [(np.asarray(col) * far_shade, f) for col, f in far_arm if not frontal]
    out += [(np.asarray(col) * far_shade, f) for col, f in far_leg]
    out += near_leg
    if fig.hair == "long":
        out.append((c["hair"], long_hair))
    out.append((top, torso))
    if fig.bottom == "skirt":
        out.append((bottom, [_skirt(lm, H, u, n, lt, h, fig, frontal)]))
    out.append((c["skin"], neck))
    if fig.hair != "none":
        out.append((c["hair"], hair))
    out.append((c["skin"], head))
    if frontal:
        out += far_arm
    out += near_arm
    return out


def limb_sdf_fixed(a, b, r1, r2=None):
    """A round cone from ``a`` (radius ``r1`` px) to ``b`` (``r2``, default ``r1``) as a shape."""
    return ("cone", np.asarray(a, float), np.asarray(b, float), r1, r1 if r2 is None else r2)


def _skirt(lm, H, u, n, lt, h, fig, frontal):
    """A skirt from the waist to just below the knees, its hem spanning both knees."""
    K = np.stack([np.asarray(lm["K"], float), np.asarray(lm["K2"], float)])
    along = (K - H) @ u                       # negative: below the hip
    across = (K - H) @ n
    hem = along.mean() - 0.06 * h
    lo = min(across.min(), -fig.hip * h if frontal else -fig.seat * h) - 0.045 * h
    hi = max(across.max(), fig.hip * h if frontal else fig.seat * h) + 0.045 * h
    w = (fig.hip if frontal else fig.seat) * h * 1.05
    pts = [H + u * (0.30 * lt) + n * w, H + u * hem + n * hi, H + u * hem + n * lo, H + u * (0.30 * lt) - n * w]
    return ("poly", np.array(pts), 0.008 * h)


def capsule_layers(lm: dict, widths: dict, head_radius: float, colours: dict, view: str, shade: float = 0.78):
    """The tracker's own body (:func:`fqhma.skeleton.capsules` plus a head disc) as layers of the same
    form as :func:`layers`, for a like-for-like comparison of the two bodies under one camera."""
    from fqhma import skeleton as sk

    caps = sk.capsules(sk.get_skeleton("full"))
    fore = colours["shirt"]
    col = {"trunk": colours["shirt"], "upper_arm": colours["shirt"], "forearm": fore,
           "thigh": colours["trousers"], "shank": colours["trousers"]}
    far = [c for c in caps if c[2].endswith("2")]
    near = [c for c in caps if not c[2].endswith("2")]
    s = 1.0 if view == "frontal" else shade
    mk = lambda key, a, b: limb_sdf_fixed(np.asarray(lm[a], float), np.asarray(lm[b], float), widths[key] / 2)  # noqa: E731
    out = [(np.asarray(col[k]) * s, [mk(k, a, b)]) for k, a, b in far]
    out += [(np.asarray(col[k]), [mk(k, a, b)]) for k, a, b in near if k == "trunk"]
    out.append((np.asarray(colours["skin"]), [limb_sdf_fixed(np.asarray(lm["Hd"], float),
                                                             np.asarray(lm["Hd"], float), head_radius)]))
    out += [(np.asarray(col[k]), [mk(k, a, b)]) for k, a, b in near if k != "trunk"]
    return out


def shape_box(shape):
    """Bounding box ``(xmin, ymin, xmax, ymax)`` (px) of a shape of :func:`layers`."""
    kind = shape[0]
    if kind == "cone":
        _, a, b, r1, r2 = shape
        lo = np.minimum(np.asarray(a) - r1, np.asarray(b) - r2)
        hi = np.maximum(np.asarray(a) + r1, np.asarray(b) + r2)
    elif kind == "poly":
        pts, r = shape[1], shape[2]
        lo, hi = pts.min(0) - r, pts.max(0) + r
    else:
        c, ra, rb = np.asarray(shape[1]), shape[3], shape[4]
        lo, hi = c - max(ra, rb), c + max(ra, rb)
    return lo[0], lo[1], hi[0], hi[1]


def shape_sdf(shape, X, Y):
    """Signed distance (px) of the grid ``X, Y`` to a shape of :func:`layers`."""
    kind = shape[0]
    if kind == "cone":
        return sd_round_cone(X, Y, *shape[1:])
    if kind == "poly":
        return sd_polygon(X, Y, shape[1]) - shape[2]
    return sd_ellipse(X, Y, *shape[1:])


def rasterise(layer_list, x0: int, y0: int, width: int, height: int):
    """Composite ``layer_list`` (:func:`layers`) on the pixel grid of columns ``x0 .. x0+width-1`` and
    rows ``y0 .. y0+height-1`` (which may lie partly outside the frame). Returns premultiplied colour
    (height, width, 3) float and coverage alpha (height, width) in [0, 1]. Each layer is evaluated
    on the part of the grid within a pixel of its shapes' bounding boxes only."""
    col = np.zeros((height, width, 3))
    alpha = np.zeros((height, width))
    for rgb, shapes in layer_list:
        boxes = np.array([shape_box(sh) for sh in shapes])
        c0 = int(np.clip(np.floor(boxes[:, 0].min()) - 1 - x0, 0, width))
        r0 = int(np.clip(np.floor(boxes[:, 1].min()) - 1 - y0, 0, height))
        c1 = int(np.clip(np.ceil(boxes[:, 2].max()) + 2 - x0, 0, width))
        r1 = int(np.clip(np.ceil(boxes[:, 3].max()) + 2 - y0, 0, height))
        if c1 <= c0 or r1 <= r0:
            continue
        X, Y = np.meshgrid(np.arange(x0 + c0, x0 + c1, dtype=float), np.arange(y0 + r0, y0 + r1, dtype=float))
        d = shape_sdf(shapes[0], X, Y)
        for sh in shapes[1:]:
            d = np.minimum(d, shape_sdf(sh, X, Y))
        a = np.clip(0.5 - d, 0.0, 1.0)
        sub = col[r0:r1, c0:c1]
        sub *= 1 - a[..., None]
        sub += a[..., None] * np.asarray(rgb, float)
        al = alpha[r0:r1, c0:c1]
        al *= 1 - a
        al += a
    return col, alpha


def bounding_box(lm: dict, h: float, pad: float = 0.22):
    """Integer grid ``(x0, y0, width, height)`` covering the landmarks ``lm`` (px) plus ``pad`` body
    heights on every side: the figure (hair, feet, coat, hands) lies inside it."""
    pts = np.stack([np.asarray(v, float) for v in lm.values()])
    lo = np.floor(pts.min(0) - pad * h).astype(int)
    hi = np.ceil(pts.max(0) + pad * h).astype(int)
    return int(lo[0]), int(lo[1]), int(hi[0] - lo[0] + 1), int(hi[1] - lo[1] + 1)
