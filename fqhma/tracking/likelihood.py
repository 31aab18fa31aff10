"""Silhouette likelihood ``p(O_t | x)`` of the condensation tracker (Sec. II-B; docs/paper-reading.md §6).

The body at a particle's pose is drawn as capsules (segments of the widths of
:func:`fqhma.skeleton.segment_widths`, round ends) plus a disc for the head, and scored against the
frame's foreground silhouette by

* ``model_bg``: the fraction of the model's pixels that fall on background,
* ``fg_uncovered``: the fraction of the silhouette's pixels that the model leaves uncovered,
* ``edge``: the mean distance (pixels, clipped at ``edge_clip``) from the model's outline pixels to the
  nearest silhouette edge pixel (distance transform of the edge map),
* ``thin_uncovered``: the silhouette's thin-part pixels (:func:`thin_parts`: what a disc of
  ``thin_radius`` body heights lying in the silhouette does not reach, such as an arm held out)
  that the model leaves uncovered, over the silhouette's pixels (a choice of ours),

``log p(O | x) = -beta * (w_bg * model_bg + w_fg * fg_uncovered + w_edge * edge / edge_clip
+ w_thin * thin_uncovered)``.

A thin arm covers few pixels: without the last term, an arm the silhouette shows raised and the model
leaves hanging in front of the trunk costs only its share of ``fg_uncovered``; with it, the arm's
pixels count ``1 + w_thin / w_fg`` times.

Pixel convention: pixel ``(row i, column j)`` has its centre at image coordinates ``(x = j, y = i)``
(y down); a pixel belongs to a capsule when its centre is within the capsule's radius of the segment.

All particles are scored at once by :func:`render_stats`, a numba kernel that rasterises each
particle's capsules row by row (a capsule's slice by a pixel row is one interval, in closed form) into
64-bit words aligned with the packed silhouette's, so that the model's area, its overlaps with the
silhouette and with its thin parts, and its outline (model pixels with a 4-neighbour outside: shifts
and ANDs of the word rows) are popcounts; only the outline's few pixels are visited one by one to add their edge distances.
A capsule's row spans are kept while the following particles carry the same capsule (bit for bit),
and a particle that differs from the one before it in a limb only (the tracker's local search) has
only the rows that limb covered and covers cleared, drawn and counted again; edge distances are
kept to multiples of 2^-20 px so that those sums are exact, and a particle's figures do not depend
on how it was drawn. :func:`particle_capsules` (forward kinematics) and :func:`prepare_frame`
(packing and the exact, clipped edge distance transform, separable: column distances, then a row
pass) are numba kernels too. tests/tracking/test_likelihood.py checks them against brute-force references (every pixel centre
tested against every capsule, scipy's distance transform, :func:`fqhma.skeleton.forward`).
:func:`loop_log_likelihood` is the straightforward per-particle loop of the same likelihood on
full-image masks: the speed baseline of benchmarks/bench_tracking.py.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import cv2
import numba as nb
import numpy as np
from numba import types
from numba.extending import intrinsic
from scipy import ndimage

from fqhma import skeleton as sk
from fqhma.config import check_fields, number, one_of, param

#: Statistic columns returned by :func:`render_stats`.
STATS = ("area", "inter", "outline_n", "outline_dist", "inter_thin")
#: Largest edge clip (px): the sums of edge distances (multiples of 2^-20 px) stay exact, whatever
#: their order, for up to 2^33 / MAX_EDGE_CLIP (8.6 million) outline pixels.
MAX_EDGE_CLIP = 1000.0
#: Values of :attr:`LikelihoodParams.thin_scope`.
THIN_SCOPES = ("in_place", "all")
#: Values of :attr:`LikelihoodParams.off_image`.
OFF_IMAGE = ("background", "unseen")


@dataclass(frozen=True)
class LikelihoodParams:
    """Weights of the likelihood terms (dimensionless), edge clip (pixels) and sharpness ``beta``."""

    GROUP: ClassVar[str] = "tracking.likelihood"

    beta: float = param(25.0, number(0))
    w_bg: float = param(1.0, number(0))
    w_fg: float = param(1.0, number(0))
    w_edge: float = param(0.5, number(0))
    edge_clip: float = param(8.0, number(0, MAX_EDGE_CLIP, lo_open=True, unit="px"))
    #: Drawn widths are ``segment_widths(height, width_scale)``.
    width_scale: float = param(1.0, number(0))
    #: Weight of the silhouette's thin parts left uncovered (their pixels, over the silhouette's):
    #: a thin part's pixel counts ``1 + w_thin / w_fg`` times a core pixel in ``fg_uncovered``.
    w_thin: float = param(1.0, number(0))
    #: Radius of the disc whose opening of the silhouette is its core (a fraction of the body's
    #: height; :func:`thin_parts`): what the disc does not reach is thin.
    thin_radius: float = param(0.03, number(0, unit="body heights"))
    #: Bodies the tracker weighs thin parts for (:data:`THIN_SCOPES`; it sets ``w_thin`` to 0 for the
    #: others): ``in_place``, a silhouette that does not travel (fqhma.tracking.filter.travel_facing), or ``all``.
    thin_scope: str = param("in_place", one_of(THIN_SCOPES))
    #: Model pixels off the image (:data:`OFF_IMAGE`): ``background`` (they count as model on the
    #: background: the body is pushed into the view) or ``unseen`` (not counted: a body partly out of
    #: the frame is drawn where it is).
    off_image: str = param("background", one_of(OFF_IMAGE))

    def __post_init__(self):
        check_fields(self)


@dataclass(frozen=True)
class Frame:
    """One silhouette prepared for scoring: the mask packed in 64-bit words, and the edge distance."""

    mask: np.ndarray        # (H, W) bool
    dt: np.ndarray          # (H, W) float64: distance to the nearest edge pixel, clipped, to 2^-20 (px)
    fg_bits: np.ndarray     # (H, NW) uint64: bit j of word k = column 64 k + j
    valid_bits: np.ndarray  # (1, NW) uint64: the image's columns
    fg_area: int            # silhouette pixels
    fg_cols: np.ndarray = None  # (NW, H) uint64: fg_bits transposed (the kernel reads word columns)
    thin: np.ndarray = None     # (H, W) bool: the silhouette's thin parts (:func:`thin_parts`; None: none)
    thin_cols: np.ndarray = None  # (NW, H) uint64: ``thin`` packed as fg_cols
    thin_area: int = field(init=False, default=0)  # thin-part pixels (counted from ``thin``)
    off_image: bool = True  # model pixels off the image count in ``area`` (False: only those on it)

    def __post_init__(self):
        if self.fg_cols is None:
            object.__setattr__(self, "fg_cols", np.ascontiguousarray(self.fg_bits.T))
        if self.thin is None:
            object.__setattr__(self, "thin", np.zeros(self.mask.shape, bool))
        area = int(np.count_nonzero(self.thin))
        object.__setattr__(self, "thin_area", area)
        if self.thin_cols is None:
            # (no thin parts, as for every body that travels: nothing to pack)
            cols = (np.ascontiguousarray(_pack_rows(self.thin).T) if area
                    else np.zeros((self.fg_bits.shape[1], self.mask.shape[0]), np.uint64))
            object.__setattr__(self, "thin_cols", cols)

    @property
    def shape(self):
        return self.mask.shape


# ----------------------------------------------------------------------------------------------
# Bit operations (LLVM intrinsics)


def _bit_intrinsic(op: str, doc: str):
    """A numba intrinsic ``uint64 -> uint64``: LLVM's ``op`` (ctpop; cttz, ctlz of a non-zero word)."""

    def impl(typingctx, x):
        sig = types.uint64(types.uint64)

        def codegen(context, builder, signature, args):
            from llvmlite import ir

            if op == "ctpop":
                return builder.ctpop(args[0])
            return getattr(builder, op)(args[0], ir.Constant(ir.IntType(1), 1))  # (zero: undefined)

        return sig, codegen

    impl.__name__, impl.__doc__ = f"_{op}", doc
    return intrinsic(impl)


_popcount = _bit_intrinsic("ctpop", "Number of set bits of a uint64 (one instruction on CPUs with POPCNT).")
_trailing_zeros = _bit_intrinsic("cttz", "Index of the lowest set bit of a non-zero uint64.")
_leading_zeros = _bit_intrinsic("ctlz", "Number of zero bits above the highest set bit of a non-zero uint64.")

_ZERO = np.uint64(0)
_ONES = np.uint64(0xFFFFFFFFFFFFFFFF)
#: Span ends are clamped to +-_BIG before conversion to integers (an empty row has lo = inf).
_BIG = 1e15
#: Edge distances are rounded to multiples of 1 / _DT_SCALE px (2^-20): sums of them are then exact
#: in any order, so that the kernel may add and take out rows of a particle's outline.
_DT_SCALE = 2.0 ** 20
#: Capsule coordinates and radii beyond +-_MAX_COORD px are refused: the kernel's integer rows and
#: columns would overflow (a body that far from any image is a lost track, not a pose to draw).
_MAX_COORD = 1e9


# ----------------------------------------------------------------------------------------------
# Frames


def _pack_rows(bits: np.ndarray) -> np.ndarray:
    """(..., H, W) bool -> (..., H, ceil(W / 64)) uint64, column c at bit c % 64 of word c // 64."""
    W = bits.shape[-1]
    nw = -(-W // 64)
    b = np.zeros(bits.shape[:-1] + (nw * 64,), bool)
    b[..., :W] = bits
    packed = np.packbits(b, axis=-1, bitorder="little")
    return np.ascontiguousarray(packed).view("<u8").astype(np.uint64, copy=False)


def silhouette_edges(mask: np.ndarray) -> np.ndarray:
    """Edge pixels of a silhouette: foreground pixels with a 4-neighbour in the background (or off-image)."""
    m = np.asarray(mask, dtype=bool)
    p = np.pad(m, 1, constant_values=False)
    interior = p[:-2, 1:-1] & p[2:, 1:-1] & p[1:-1, :-2] & p[1:-1, 2:]
    return m & ~interior


def disc(radius: float) -> np.ndarray:
    """Structuring element (2k+1, 2k+1) bool, k = floor(radius): the offsets within ``radius`` px."""
    se = _DISCS.get(radius)
    if se is None:
        k = int(np.floor(radius))
        yy, xx = np.mgrid[-k:k + 1, -k:k + 1]
        se = _DISCS[radius] = yy * yy + xx * xx <= radius * radius
        se.flags.writeable = False
    return se


_DISCS: dict = {}  # radius -> disc


def thin_parts(mask: np.ndarray, radius: float) -> np.ndarray:
    """The silhouette's thin parts (H, W) bool: its pixels that no disc of ``radius`` px lying wholly
    in it covers (``mask`` minus its morphological opening by :func:`disc`; off the image counts as
    silhouette, so that a body cut by the frame's edge keeps its core). Arms and shanks narrower than
    the disc, a hand or a foot, remain; the trunk, the head and what is as wide do not.
    ``radius`` < 1 px: none (a disc of one pixel covers every pixel)."""
    m = np.asarray(mask, dtype=bool)
    if m.ndim != 2:
        raise ValueError(f"silhouette must be a 2-D (H, W) array, got shape {m.shape}")
    if not (np.isfinite(radius) and radius >= 0):
        raise ValueError(f"thin radius = {radius!r} must be finite and >= 0 (pixels)")
    if radius < 1 or not m.any():
        return np.zeros(m.shape, bool)
    se = disc(radius).view(np.uint8)
    k = se.shape[0] // 2
    rows = np.flatnonzero(m.any(axis=1))
    cols = np.flatnonzero(m.any(axis=0))
    r0, r1, c0, c1 = rows[0], rows[-1], cols[0], cols[-1]
    # the image in a ring of silhouette 2k wide (discs centred off the image count); of it only the
    # silhouette's box with 2k around it: there the erosion is exact within k of the box, which is
    # all that the dilation of the box's pixels reads (a third of the cost of the whole frame)
    big = cv2.copyMakeBorder(m.view(np.uint8), 2 * k, 2 * k, 2 * k, 2 * k, cv2.BORDER_CONSTANT, value=1)
    box = np.ascontiguousarray(big[r0:r1 + 4 * k + 1, c0:c1 + 4 * k + 1])
    centres = cv2.erode(box, se, borderType=cv2.BORDER_CONSTANT, borderValue=1)
    core = cv2.dilate(centres, se, borderType=cv2.BORDER_CONSTANT, borderValue=0)
    thin = np.zeros(m.shape, bool)
    inner = core[2 * k:2 * k + r1 - r0 + 1, 2 * k:2 * k + c1 - c0 + 1]
    thin[r0:r1 + 1, c0:c1 + 1] = m[r0:r1 + 1, c0:c1 + 1] & (inner == 0)
    return thin


def prepare_frame(mask: np.ndarray, edge_clip: float, thin_radius: float = 0.0, off_image: bool = True) -> Frame:
    """``mask`` (H, W) bool packed in 64-bit words, with its edge distance transform (pixels, clipped
    at ``edge_clip``): the exact Euclidean distance to the nearest :func:`silhouette_edges` pixel;
    and its :func:`thin_parts` for a disc of ``thin_radius`` px (0: none). ``off_image``: whether the
    model's pixels off the image count in its area (see :func:`render_stats`)."""
    m = np.asarray(mask, dtype=bool)
    if m.ndim != 2:
        raise ValueError(f"silhouette must be a 2-D (H, W) array, got shape {m.shape}")
    if not 0 < edge_clip <= MAX_EDGE_CLIP:
        raise ValueError(f"edge_clip = {edge_clip!r} must be in (0, {MAX_EDGE_CLIP:g}] (pixels)")
    H, W = m.shape
    nw = -(-W // 64)
    m = np.ascontiguousarray(m)
    dt = np.empty((H, W))
    fg_bits = np.empty((H, nw), np.uint64)
    fg_cols = np.empty((nw, H), np.uint64)
    area = _frame_kernel(m.view(np.uint8), float(edge_clip), dt, fg_bits, fg_cols)
    valid = _VALID.get(W)
    if valid is None:
        valid = _VALID[W] = _pack_rows(np.ones((1, W), bool))
        valid.flags.writeable = False  # (shared by every frame of that width)
    thin = thin_parts(m, thin_radius)
    return Frame(m, dt, fg_bits, valid, int(area), fg_cols, thin, off_image=bool(off_image))


_VALID: dict = {}  # image width -> the valid-column words of prepare_frame


@nb.njit(cache=True, error_model="numpy", boundscheck=False)
def _frame_kernel(m, clip, dt, fg_bits, fg_cols):
    """Pack ``m`` (H, W) into ``fg_bits`` (H, NW) and ``fg_cols`` (NW, H); fill ``dt`` with the edge
    distance clipped at ``clip``; return the silhouette's pixel count."""
    H, W = m.shape
    nw = fg_bits.shape[1]
    area = 0
    r0 = H
    r1 = -1
    c0 = W
    c1 = -1
    for y in range(H):
        for q in range(nw):
            w = np.uint64(0)
            for j in range(min(64, W - 64 * q)):
                w |= np.uint64(m[y, 64 * q + j] != 0) << np.uint64(j)
            fg_bits[y, q] = w
            fg_cols[q, y] = w
            if w != np.uint64(0):
                n = np.int64(_popcount(w))
                area += n
                r0 = min(r0, y)
                r1 = max(r1, y)
                c0 = min(c0, 64 * q + np.int64(_trailing_zeros(w)))
                c1 = max(c1, 64 * q + 63 - np.int64(_leading_zeros(w)))
    clip_q = np.round(clip * _DT_SCALE) / _DT_SCALE
    for y in range(H):
        for x in range(W):
            dt[y, x] = clip_q
    if area == 0:
        return area
    # distances beyond the clip are constant: only the silhouette's box plus the clip is transformed;
    # the window of the exact distance is |dx|, |dy| <= ceil(clip) (farther pixels are beyond the clip)
    c = int(np.ceil(clip))
    r0 = max(r0 - c - 1, 0)
    r1 = min(r1 + c + 1, H - 1)
    c0 = max(c0 - c - 1, 0)
    c1 = min(c1 + c + 1, W - 1)
    bh = r1 - r0 + 1
    bw = c1 - c0 + 1
    far = c + 1
    # edge pixels (silhouette pixels with a 4-neighbour in the background or off the image), a
    # word at a time
    nwb = fg_bits.shape[1]
    edge = np.zeros((H, nwb), np.uint64)
    for y in range(r0, r1 + 1):
        for q in range(nwb):
            w = fg_bits[y, q]
            if w == _ZERO:
                continue
            up = fg_bits[y - 1, q] if y > 0 else _ZERO
            down = fg_bits[y + 1, q] if y < H - 1 else _ZERO
            left = w << np.uint64(1)
            if q > 0:
                left |= fg_bits[y, q - 1] >> np.uint64(63)
            right = w >> np.uint64(1)
            if q + 1 < nwb:
                right |= fg_bits[y, q + 1] << np.uint64(63)
            edge[y, q] = w & ~(up & down & left & right)
    # g: rows to the nearest edge pixel in the same column (far: none within c rows), by a sweep
    # down and one up; then per row the squared distance min over |dx| <= c of dx^2 + g^2
    g = np.empty((bh, bw), np.int64)
    d = np.full(bw, far, np.int64)
    for y in range(bh):
        erow = edge[r0 + y]
        grow = g[y]
        for x in range(bw):
            xx = c0 + x
            e = (erow[xx >> 6] >> np.uint64(xx & 63)) & np.uint64(1)
            d[x] = 0 if e != _ZERO else min(d[x] + 1, far)
            grow[x] = d[x]
    d[:] = far
    for y in range(bh - 1, -1, -1):
        grow = g[y]
        for x in range(bw):
            d[x] = 0 if grow[x] == 0 else min(d[x] + 1, far)
            grow[x] = min(grow[x], d[x])
    big = far * far * 4
    d2 = np.empty(bw, np.int64)
    g2 = np.empty(bw, np.int64)
    for y in range(bh):
        grow = g[y]
        for x in range(bw):
            gy = grow[x]
            g2[x] = gy * gy if gy <= c else big
            d2[x] = big
        for dx in range(-c, c + 1):
            ddx = dx * dx
            lo = max(0, -dx)
            hi = min(bw, bw - dx)
            if lo >= hi:
                continue
            dst = d2[lo:hi]
            src = g2[lo + dx:hi + dx]
            for x in range(hi - lo):
                dst[x] = min(dst[x], ddx + src[x])
        drow = dt[r0 + y, c0:c0 + bw]
        for x in range(bw):
            # the exact distance sqrt(dx^2 + dy^2) where below the clip
            dd = np.sqrt(float(d2[x]))
            drow[x] = np.round((dd if dd < clip else clip) * _DT_SCALE) / _DT_SCALE
    return area


# ----------------------------------------------------------------------------------------------
# Capsules of particles


def body_dimensions(height: float, width_scale: float = 1.0) -> tuple[dict, dict]:
    """Segment lengths and capsule radii (pixels) for a body ``height`` px tall (radius = width / 2)."""
    lengths = sk.segment_lengths(float(height))
    widths = sk.segment_widths(float(height), width_scale)
    radii = {k: 0.5 * float(v) for k, v in widths.items()}
    return {k: float(v) for k, v in lengths.items()}, radii


def particle_capsules(angles: dict, tx, ty, lengths: dict, radii: dict, skeleton: sk.Skeleton) -> np.ndarray:
    """Capsules ``(P, C, 5)`` = ``(ax, ay, bx, by, radius)`` in image pixels for every particle.

    ``angles``: joint -> (P,) radians; ``tx, ty``: (P,) hip in image pixels; ``lengths``/``radii``:
    pixels. The capsules are those of :func:`fqhma.skeleton.capsules`, in its order, each drawn from
    its start landmark along its segment's direction (:func:`fqhma.skeleton.segment_directions`) for
    the segment's length: the closed-form forward kinematics of :func:`fqhma.skeleton.forward`
    without its per-landmark array stacking. The last capsule is the head disc (``A = B = Hd``,
    radius ``head_radius``, ``neck`` above the shoulder along the trunk).
    """
    tx = np.ascontiguousarray(tx, dtype=float)
    ty = np.ascontiguousarray(ty, dtype=float)
    segs, start, end, width_keys, s_index = _capsule_layout(sk.capsules(skeleton))
    dirs = sk.segment_directions(angles)
    P = tx.shape[0]
    # row c: the direction of capsule c's segment; the last row: the trunk's (the neck's)
    phi = np.empty((len(segs) + 1, P))
    for i, s in enumerate(segs):
        phi[i] = dirs[s]
    phi[-1] = dirs["trunk"]
    length = np.array([lengths[wk] for wk in width_keys], dtype=float)
    radius = np.array([radii[wk] for wk in width_keys], dtype=float)
    out = np.empty((P, len(width_keys) + 1, 5))
    _capsules_kernel(phi, tx, ty, start, end, length, radius, s_index, float(lengths["neck"]),
                     float(lengths["head_radius"]), out)
    return out


#: How each segment's direction follows from the state (fqhma.skeleton.segment_directions, written as
#: ``phi = (base + sign * joint) + constant``, ``base`` another segment's direction or a number), so
#: that :func:`state_capsules` does the same operations in the same order: identical results.
_DIRECTION_TERMS = {
    "trunk": (None, 0.0, "trunk", 1.0, 0.0),
    "upper_arm": ("trunk", 0.0, "shoulder", 1.0, 0.5 * np.pi),
    "forearm": ("upper_arm", 0.0, "elbow", 1.0, -np.pi),
    "thigh": (None, 0.0, "hip", 1.0, -np.pi),
    "shank": ("thigh", 0.0, "knee", 1.0, -np.pi),
    "upper_arm2": ("trunk", 0.0, "shoulder2", -1.0, -0.5 * np.pi),
    "forearm2": ("upper_arm2", 0.0, "elbow2", -1.0, np.pi),
    "thigh2": (None, np.pi, "hip2", -1.0, 0.0),
    "shank2": ("thigh2", 0.0, "knee2", -1.0, np.pi),
}
_STATE_PLANS: dict = {}


def state_capsules(X: np.ndarray, lengths: dict, radii: dict, skeleton: sk.Skeleton) -> np.ndarray:
    """:func:`particle_capsules` of states ``X`` (P, 2 + joints): ``tx, ty`` (image px), then the
    joint angles (radians) in ``skeleton.joints`` order; the directions are computed in a numba
    kernel (same operations, same order: identical results), not by way of a dict of arrays."""
    return state_capsules_with(state_capsule_plan(lengths, radii, skeleton), X)


def state_capsule_plan(lengths: dict, radii: dict, skeleton: sk.Skeleton) -> tuple:
    """The constants :func:`state_capsules_with` needs for one body (lengths, radii px) and skeleton:
    computed once per body by a caller that draws it often (the tracker)."""
    caps = sk.capsules(skeleton)
    segs, start, end, width_keys, s_index = _capsule_layout(caps)
    key = (caps, skeleton.joints)
    dirs = _STATE_PLANS.get(key)
    if dirs is None:
        rows = list(segs) + ["trunk"]  # the last row: the trunk's direction again (the neck's)
        terms = [_DIRECTION_TERMS[r] for r in rows]
        dirs = (np.array([-1 if t[0] is None else rows.index(t[0]) for t in terms], np.int64),
                np.array([t[1] for t in terms]), np.array([2 + skeleton.joints.index(t[2]) for t in terms], np.int64),
                np.array([t[3] for t in terms]), np.array([t[4] for t in terms]))
        _STATE_PLANS[key] = dirs
    length = np.array([lengths[wk] for wk in width_keys], dtype=float)
    radius = np.array([radii[wk] for wk in width_keys], dtype=float)
    return (dirs, start, end, length, radius, s_index, float(lengths["neck"]), float(lengths["head_radius"]))


def state_capsules_with(plan: tuple, X: np.ndarray) -> np.ndarray:
    """:func:`state_capsules` with the body's constants from :func:`state_capsule_plan`."""
    dirs, start, end, length, radius, s_index, neck, head_radius = plan
    X = np.ascontiguousarray(X, dtype=float)
    P = X.shape[0]
    phi = np.empty((start.shape[0] + 1, P))
    _directions_kernel(X, *dirs, phi)
    out = np.empty((P, start.shape[0] + 1, 5))
    _capsules_kernel(phi, X[:, 0], X[:, 1], start, end, length, radius, s_index, neck, head_radius, out)
    return out


@nb.njit(cache=True, error_model="numpy", boundscheck=False)
def _directions_kernel(X, base_row, base_const, col, sign, const, phi):
    """``phi[r, p] = (base + sign[r] * X[p, col[r]]) + const[r]``, ``base`` row ``base_row[r]`` of
    ``phi`` (computed before it) or ``base_const[r]`` when that is -1."""
    for r in range(phi.shape[0]):
        for p in range(X.shape[0]):
            b = phi[base_row[r], p] if base_row[r] >= 0 else base_const[r]
            phi[r, p] = (b + sign[r] * X[p, col[r]]) + const[r]


_LAYOUTS: dict = {}


def _capsule_layout(caps: tuple):
    """For the capsules of :func:`fqhma.skeleton.capsules`: each one's segment (the segment ending at
    its end landmark: the second side's carry a "2"), its start and end landmark indices (0 = the
    hip ``H``), its length/width key, and the index of the shoulder ``S``."""
    lay = _LAYOUTS.get(caps)
    if lay is None:
        landmarks = ["H"]
        segs, start, end, keys = [], [], [], []
        for wk, a, b in caps:
            if a not in landmarks:
                raise ValueError(f"capsule {wk} starts at {a!r}, which no earlier capsule reaches")
            if b not in landmarks:
                landmarks.append(b)
            segs.append(wk + ("2" if b.endswith("2") else ""))
            start.append(landmarks.index(a))
            end.append(landmarks.index(b))
            keys.append(wk)
        if "S" not in landmarks:
            raise ValueError(f"capsules {caps} do not reach the shoulder S (the head sits above it)")
        lay = (tuple(segs), np.array(start, np.int64), np.array(end, np.int64), tuple(keys), landmarks.index("S"))
        _LAYOUTS[caps] = lay
    return lay


@nb.njit(cache=True, error_model="numpy", boundscheck=False)
def _capsules_kernel(phi, tx, ty, start, end, length, radius, s_index, neck, head_radius, out):
    """Forward kinematics of :func:`particle_capsules` for every particle (same operations, same
    order: identical results)."""
    C = start.shape[0]
    P = tx.shape[0]
    px = np.empty(C + 2)
    py = np.empty(C + 2)
    # the last particle's directions and their sines and cosines: particles that differ in one
    # joint (the local search) share the others
    last = np.full(C + 1, np.nan)
    sin_last = np.zeros(C + 1)
    cos_last = np.zeros(C + 1)
    for p in range(P):
        px[0] = tx[p]
        py[0] = ty[p]
        for c in range(C + 1):
            if phi[c, p] != last[c] or phi[c, p] == 0.0:  # (sin keeps the sign of a zero)
                last[c] = phi[c, p]
                sin_last[c] = np.sin(last[c])
                cos_last[c] = np.cos(last[c])
        for c in range(C):
            ax = px[start[c]]
            ay = py[start[c]]
            # u(phi) = (sin phi, -cos phi) in world coordinates (y up): image y = -world y
            bx = ax + length[c] * sin_last[c]
            by = ay + length[c] * cos_last[c]
            px[end[c]] = bx
            py[end[c]] = by
            out[p, c, 0] = ax
            out[p, c, 1] = ay
            out[p, c, 2] = bx
            out[p, c, 3] = by
            out[p, c, 4] = radius[c]
        hx = px[s_index] + neck * sin_last[C]
        hy = py[s_index] + neck * cos_last[C]
        out[p, C, 0] = hx
        out[p, C, 1] = hy
        out[p, C, 2] = hx
        out[p, C, 3] = hy
        out[p, C, 4] = head_radius


# ----------------------------------------------------------------------------------------------
# The rendering kernel


@nb.njit(cache=True, inline="always")
def _extent(caps, p):
    C = caps.shape[1]
    ylo = np.inf
    yhi = -np.inf
    xlo = np.inf
    xhi = -np.inf
    for c in range(C):
        r = caps[p, c, 4]
        ylo = min(ylo, min(caps[p, c, 1], caps[p, c, 3]) - r)
        yhi = max(yhi, max(caps[p, c, 1], caps[p, c, 3]) + r)
        xlo = min(xlo, min(caps[p, c, 0], caps[p, c, 2]) - r)
        xhi = max(xhi, max(caps[p, c, 0], caps[p, c, 2]) + r)
    return ylo, yhi, xlo, xhi


@nb.njit(cache=True, error_model="numpy", boundscheck=False, inline="always")
def _rows_stats(bits, outline, fg_cols, thin_cols, valid, dt, Y0, qb, s_lo, s_hi, ka, kb, off_image):
    """Statistics ``(area, inter, outline_n, outline_dist, inter_thin)`` of the pixels in box rows ``s_lo .. s_hi``
    and words ``ka .. kb`` of ``bits`` (:func:`_render_stats_kernel`'s box: row ``i`` is image row
    ``Y0 + i - 1``, word ``k`` image word ``qb + k``); the outline of a row depends on the rows above
    and below it. ``outline`` is scratch space. ``off_image``: the area counts pixels off the image."""
    nwi = fg_cols.shape[0]
    H = fg_cols.shape[1]
    area = 0
    if off_image:
        for k in range(ka, kb + 1):
            col = bits[k, s_lo:s_hi + 1]
            for j in range(s_hi - s_lo + 1):
                area += np.int64(_popcount(col[j]))
    # the rows and words inside the image: off it there is no silhouette and no outline counted
    inter = 0
    thin = 0
    nout = 0
    i_lo = max(s_lo, 1 - Y0)
    i_hi = min(s_hi, H - Y0)
    k_lo = max(ka, -qb)
    k_hi = min(kb, nwi - 1 - qb)
    ni = i_hi - i_lo + 1
    for k in range(k_lo, k_hi + 1):
        q = qb + k
        vq = valid[0, q]
        # the rows i_lo .. i_hi as views indexed from 0 (no negative-index fix-ups in the loop)
        cur = bits[k, i_lo:i_hi + 1]
        up = bits[k, i_lo - 1:i_hi]
        down = bits[k, i_lo + 1:i_hi + 2]
        col_left = bits[k - 1, i_lo:i_hi + 1]
        col_right = bits[k + 1, i_lo:i_hi + 1]
        ocol = outline[k, i_lo:i_hi + 1]
        fgc = fg_cols[q, Y0 + i_lo - 1:Y0 + i_hi]
        thc = thin_cols[q, Y0 + i_lo - 1:Y0 + i_hi]
        for j in range(ni):
            m = cur[j]
            if not off_image:
                area += np.int64(_popcount(m & vq))
            inter += np.int64(_popcount(m & fgc[j]))
            thin += np.int64(_popcount(m & thc[j]))
            # outline: model pixels with a 4-neighbour outside the model
            left = (m << np.uint64(1)) | (col_left[j] >> np.uint64(63))
            right = (m >> np.uint64(1)) | (col_right[j] << np.uint64(63))
            o = m & ~(up[j] & down[j] & left & right) & vq
            ocol[j] = o
            nout += np.int64(_popcount(o))
    sout = 0.0
    for i in range(i_lo, i_hi + 1):  # row by row: the outline's few pixels add their edge distances
        y = Y0 + i - 1
        for k in range(k_lo, k_hi + 1):
            o = outline[k, i]
            c0 = 64 * (qb + k)
            while o != _ZERO:
                sout += dt[y, c0 + np.int64(_trailing_zeros(o))]
                o &= o - np.uint64(1)
    return area, inter, nout, sout, thin


@nb.njit(cache=True, error_model="numpy", boundscheck=False)
def _render_stats_kernel(caps, fg_cols, thin_cols, valid, dt, out, off_image):
    """:func:`render_stats` into ``out`` (P, 5); returns 0, or (nothing done) 1 if a coordinate is not
    finite, 2 if a radius is negative, 3 if a coordinate is beyond +-_MAX_COORD px.

    The particles are drawn one after another into a box of 64-bit word columns (``bits[k, i]``: word
    ``k`` of box row ``i``; the outermost words and rows stay empty) that holds a particle with spare
    rows above and below it and a spare word either side; the box holds the last particle drawn. A
    particle that fits in the box and differs from the last one in a few rows only (a limb moved: the
    rows its capsules covered and cover) is drawn by clearing and drawing those rows again, its
    statistics the last one's minus those rows' before plus after; any other is drawn whole (in a
    new box if it does not fit). The sums are exact (integer counts; edge distances are multiples of
    2^-20 px, see :func:`prepare_frame`), so a particle's figures are the same bit for bit whichever
    way it was drawn and whatever was drawn before it.
    """
    P, C, _ = caps.shape
    for p in range(P):
        for c in range(C):
            for m in range(5):
                if not np.isfinite(caps[p, c, m]):
                    return 1
                if abs(caps[p, c, m]) > _MAX_COORD:
                    return 3
            if caps[p, c, 4] < 0.0:
                return 2
    rmax = 1
    wmax = 1
    for p in range(P):
        ylo, yhi, xlo, xhi = _extent(caps, p)
        if yhi >= ylo:
            rmax = max(rmax, int(np.floor(yhi)) - int(np.ceil(ylo)) + 1)
            x0 = ((int(np.floor(xlo)) - 1) >> 6) << 6
            wmax = max(wmax, ((int(np.floor(xhi)) + 1 - x0) >> 6) + 1)
    mr = rmax // 8 + 2  # spare rows above and below a particle in a new box
    RB = rmax + 2 * mr
    WB = wmax + 2
    bits = np.zeros((WB + 2, RB + 2), np.uint64)
    outline = np.zeros((WB + 2, RB + 2), np.uint64)
    slo = np.empty(rmax + 2)
    shi = np.empty(rmax + 2)
    # each capsule's spans (clamped to its own bounding box: independent of the other capsules) are
    # kept while the next particles have the same capsule (bit for bit)
    span_a = np.empty((C, rmax + 2), np.int64)
    span_b = np.empty((C, rmax + 2), np.int64)
    key = np.full((C, 5), np.nan)
    crow = np.zeros(C, np.int64)
    cn = np.zeros(C, np.int64)
    cmin = np.zeros(C, np.int64)
    cmax = np.zeros(C, np.int64)
    # the box: row i is image row Y0 + i - 1, word k image word qb + k; the last particle drawn
    # there: its rows li0 .. li1, words lk0 .. lk1, statistics
    have = False
    Y0 = 0
    X0 = 0
    li0 = 1
    li1 = 0
    lk0 = 1
    lk1 = 0
    l_area = 0
    l_inter = 0
    l_nout = 0
    l_sout = 0.0
    l_thin = 0
    for p in range(P):
        ylo, yhi, xlo, xhi = _extent(caps, p)
        y0 = int(np.ceil(ylo))
        nrows = int(np.floor(yhi)) - y0 + 1
        if nrows <= 0:  # nothing drawn (the box keeps the last particle)
            out[p, 0] = 0.0
            out[p, 1] = 0.0
            out[p, 2] = 0.0
            out[p, 3] = 0.0
            out[p, 4] = 0.0
            continue
        x0 = ((int(np.floor(xlo)) - 1) >> 6) << 6
        nw = ((int(np.floor(xhi)) + 1 - x0) >> 6) + 1
        fits = have and y0 >= Y0 and y0 + nrows <= Y0 + RB and x0 >= X0 and x0 + 64 * nw <= X0 + 64 * WB
        # the rows of the capsules that changed, before and after (box rows; meaningful if it fits)
        ra = 1 << 62
        rb = -(1 << 62)
        changed = 0
        for c in range(C):
            if not (caps[p, c, 0] == key[c, 0] and caps[p, c, 1] == key[c, 1] and caps[p, c, 2] == key[c, 2]
                    and caps[p, c, 3] == key[c, 3] and caps[p, c, 4] == key[c, 4]):
                changed += 1
                ra = min(ra, crow[c] - Y0 + 1)
                rb = max(rb, crow[c] - Y0 + cn[c])
                for m in range(5):
                    key[c, m] = caps[p, c, m]
                # the capsule's row spans: rows cy0 .. cy0 + n - 1, pixel columns span_a[c, j] ..
                # span_b[c, j] (a > b: none). A row's slice of a capsule is one interval, the union
                # of the two end discs' chords and the slice of the rectangle between them (the
                # band around the axis within the slab between the end caps, both linear in the
                # row). (Written out here: numba's inlining of a function made the kernel 15 % slower.)
                ax = caps[p, c, 0]
                ay = caps[p, c, 1]
                bx = caps[p, c, 2]
                by = caps[p, c, 3]
                r = caps[p, c, 4]
                dx = bx - ax
                dyy = by - ay
                L = np.sqrt(dx * dx + dyy * dyy)
                # x - ax in [dy * s1 + c1lo, dy * s1 + c1hi] (slab) and [dy * s2 - c2, dy * s2 + c2] (band)
                has_rect = L > 0.0
                s1 = 0.0
                c1lo = -np.inf
                c1hi = np.inf
                s2 = 0.0
                c2 = np.inf
                uy_l = 0.0
                ux_l = 0.0
                if has_rect:
                    ux = dx / L
                    uy = dyy / L
                    if abs(ux) > 1e-12:
                        s1 = -uy / ux
                        c1lo = 0.0
                        c1hi = L / ux
                        if c1lo > c1hi:
                            c1lo, c1hi = c1hi, c1lo
                    else:
                        uy_l = uy  # vertical axis: the slab is a range of rows
                    if abs(uy) > 1e-12:
                        s2 = ux / uy
                        c2 = abs(r / uy)
                    else:
                        ux_l = ux  # horizontal axis: the band is a range of rows
                r2 = r * r
                cy0 = int(np.ceil(min(ay, by) - r))
                cy1 = int(np.floor(max(ay, by) + r))
                n = cy1 - cy0 + 1
                # the rectangle's slice on every row, then the end discs' chords on their rows
                if has_rect:
                    for j in range(n):
                        dy = float(cy0 + j) - ay
                        sv = dy * uy_l
                        ok = (uy_l == 0.0 or (0.0 <= sv and sv <= L)) and (ux_l == 0.0 or abs(dy * ux_l) <= r)
                        t = dy * s1
                        rlo = t + c1lo
                        rhi = t + c1hi
                        t = dy * s2
                        rlo = max(rlo, t - c2)
                        rhi = min(rhi, t + c2)
                        ok = ok and rlo <= rhi
                        slo[j] = ax + rlo if ok else np.inf
                        shi[j] = ax + rhi if ok else -np.inf
                else:
                    for j in range(n):
                        slo[j] = np.inf
                        shi[j] = -np.inf
                # a disc's rows are those with |y - ey| <= r, found exactly as tested (once if A = B)
                for e in range(2 if (ax != bx or ay != by) else 1):
                    ex = ax if e == 0 else bx
                    ey = ay if e == 0 else by
                    ya = max(int(np.ceil(ey - r)), cy0)
                    while ya > cy0 and abs(float(ya - 1) - ey) <= r:
                        ya -= 1
                    while ya <= cy1 and not abs(float(ya) - ey) <= r:
                        ya += 1
                    yb = min(int(np.floor(ey + r)), cy1)
                    while yb < cy1 and abs(float(yb + 1) - ey) <= r:
                        yb += 1
                    while yb >= ya and not abs(float(yb) - ey) <= r:
                        yb -= 1
                    dlo = slo[ya - cy0:yb - cy0 + 1]
                    dhi = shi[ya - cy0:yb - cy0 + 1]
                    for j in range(yb - ya + 1):
                        dy = float(ya + j) - ey
                        h = np.sqrt(r2 - dy * dy)
                        dlo[j] = min(dlo[j], ex - h)
                        dhi[j] = max(dhi[j], ex + h)
                # integer columns within the capsule's bounding box, computed as _extent does (an
                # empty row, lo = inf > hi = -inf, gets a > b): round-off never puts a pixel outside
                # it, so a capsule's pixels do not depend on the other capsules
                cxa = int(np.ceil(min(ax, bx) - r))
                cxb = int(np.floor(max(ax, bx) + r))
                sa = span_a[c]
                sb = span_b[c]
                amin = 1 << 62
                bmax = -(1 << 62)
                for j in range(n):
                    a = max(int(np.ceil(min(max(slo[j], -_BIG), _BIG))), cxa)
                    b = min(int(np.floor(min(max(shi[j], -_BIG), _BIG))), cxb)
                    sa[j] = a
                    sb[j] = b
                    amin = min(amin, a)
                    bmax = max(bmax, b)
                crow[c] = cy0
                cn[c] = n
                cmin[c] = amin
                cmax[c] = bmax
                ra = min(ra, cy0 - Y0 + 1)
                rb = max(rb, cy0 - Y0 + n)
        if have and changed == 0:  # the last particle again
            out[p, 0] = float(l_area)
            out[p, 1] = float(l_inter)
            out[p, 2] = float(l_nout)
            out[p, 3] = l_sout
            out[p, 4] = float(l_thin)
            continue
        qb = (X0 >> 6) - 1
        s_lo = max(ra - 1, 1)
        s_hi = min(rb + 1, RB)
        delta = fits and 2 * (s_hi - s_lo + 1) < nrows
        o_area = 0
        o_inter = 0
        o_nout = 0
        o_sout = 0.0
        o_thin = 0
        if delta:
            # a few rows changed: take their statistics out, draw them again, put them back in
            pi0 = y0 - Y0 + 1
            pk0 = ((x0 - X0) >> 6) + 1
            ka = min(pk0, lk0)
            kb = max(pk0 + nw - 1, lk1)
            o_area, o_inter, o_nout, o_sout, o_thin = _rows_stats(bits, outline, fg_cols, thin_cols, valid, dt, Y0,
                                                                  qb, s_lo, s_hi, ka, kb, off_image)
            row_a = max(ra, 1)
            row_b = min(rb, RB)
            for k in range(ka, kb + 1):
                bits[k, row_a:row_b + 1] = _ZERO
        else:
            # the whole particle: clear the last one, in a new box if this one does not fit
            for k in range(lk0, lk1 + 1):
                bits[k, li0:li1 + 1] = _ZERO
            if not fits:
                Y0 = y0 - mr
                X0 = x0 - 64
                qb = (X0 >> 6) - 1
            pi0 = y0 - Y0 + 1
            pk0 = ((x0 - X0) >> 6) + 1
            ka = pk0
            kb = pk0 + nw - 1
            s_lo = pi0
            s_hi = pi0 + nrows - 1
            row_a = s_lo
            row_b = s_hi
        # every capsule's pixels on box rows row_a .. row_b
        for c in range(C):
            alo = cmin[c] - X0
            bhi = cmax[c] - X0
            if alo > bhi:
                continue
            i0 = crow[c] - Y0 + 1
            ja = max(0, row_a - i0)
            jb = min(cn[c] - 1, row_b - i0)
            if ja > jb:
                continue
            # (zero-based loops over views: numba vectorises those)
            sa = span_a[c, ja:jb + 1]
            sb = span_b[c, ja:jb + 1]
            nj = jb - ja + 1
            for k in range(alo >> 6, (bhi >> 6) + 1):
                base = X0 + 64 * k
                row = bits[k + 1, i0 + ja:i0 + jb + 1]
                for j in range(nj):
                    # bits lo_b .. hi_b - 1 of word k (shifts by 64 give no bits)
                    lo_b = np.uint64(min(max(sa[j] - base, 0), 64))
                    hi_b = np.uint64(min(max(sb[j] - base + 1, 0), 64))
                    m1 = (_ONES << (lo_b & np.uint64(63))) if lo_b < np.uint64(64) else _ZERO
                    m2 = (_ONES << (hi_b & np.uint64(63))) if hi_b < np.uint64(64) else _ZERO
                    row[j] |= m1 & ~m2
        n_area, n_inter, n_nout, n_sout, n_thin = _rows_stats(bits, outline, fg_cols, thin_cols, valid, dt, Y0, qb,
                                                              s_lo, s_hi, ka, kb, off_image)
        if delta:
            l_area = l_area - o_area + n_area
            l_inter = l_inter - o_inter + n_inter
            l_nout = l_nout - o_nout + n_nout
            l_sout = (l_sout - o_sout) + n_sout
            l_thin = l_thin - o_thin + n_thin
        else:
            l_area, l_inter, l_nout, l_sout, l_thin = n_area, n_inter, n_nout, n_sout, n_thin
        have = True
        li0 = pi0
        li1 = pi0 + nrows - 1
        lk0 = pk0
        lk1 = pk0 + nw - 1
        out[p, 0] = float(l_area)
        out[p, 1] = float(l_inter)
        out[p, 2] = float(l_nout)
        out[p, 3] = l_sout
        out[p, 4] = float(l_thin)
    return 0


def render_stats(caps: np.ndarray, frame: Frame) -> np.ndarray:
    """Per-particle ``(P, 5)`` statistics :data:`STATS` of the drawn model against ``frame``.

    ``area``: model pixels (including those off the image, unless ``frame.off_image`` is False); ``inter``: model pixels on the
    silhouette; ``outline_n``: model outline pixels inside the image (model pixels with a 4-neighbour
    outside the model); ``outline_dist``: sum of their clipped edge distances (pixels);
    ``inter_thin``: model pixels on the silhouette's thin parts (``frame.thin``).
    """
    caps = np.ascontiguousarray(caps, dtype=np.float64)
    if caps.ndim != 3 or caps.shape[2] != 5:
        raise ValueError(f"capsules must have shape (P, C, 5), got {caps.shape}")
    out = np.empty((caps.shape[0], len(STATS)))
    bad = _render_stats_kernel(caps, frame.fg_cols, frame.thin_cols, frame.valid_bits, frame.dt, out,
                               bool(frame.off_image))
    if bad:
        raise ValueError({1: "capsules contain non-finite coordinates", 2: "capsules have a negative radius",
                          3: f"capsule coordinates beyond +-{_MAX_COORD:g} px"}[bad])
    return out


def log_likelihood_from_stats(stats: np.ndarray, fg_area: int, params: LikelihoodParams,
                              thin_area: int = 0) -> np.ndarray:
    """``log p(O | x)`` (P,) from :func:`render_stats` output (``thin_area``: the frame's thin-part
    pixels, ``Frame.thin_area``); finite for any input (see module doc)."""
    stats = np.ascontiguousarray(stats, dtype=np.float64)
    if stats.ndim != 2 or stats.shape[1] != len(STATS):
        raise ValueError(f"statistics must have shape (P, {len(STATS)}), got {stats.shape}")
    if params.w_thin > 0 and stats.shape[0] and stats[:, 4].max() > thin_area:
        # (a frame's thin parts scored without its thin_area would reward leaving them uncovered)
        raise ValueError(f"statistics cover {stats[:, 4].max():g} thin-part pixels, more than thin_area = "
                         f"{thin_area}: pass the frame's thin_area")
    out = np.empty(stats.shape[0])
    _log_likelihood_kernel(stats, float(fg_area), float(thin_area), float(params.beta), float(params.w_bg),
                           float(params.w_fg), float(params.w_edge), float(params.edge_clip),
                           float(params.w_thin), out)
    return out


@nb.njit(cache=True, error_model="numpy")
def _log_likelihood_kernel(stats, fg_area, thin_area, beta, w_bg, w_fg, w_edge, edge_clip, w_thin, out):
    """The module doc's formula per particle, in the operation order of the numpy expression
    ``-beta * (w_bg * model_bg + w_fg * fg_uncovered + w_edge * edge / edge_clip + w_thin * thin_uncovered)``
    (with ``w_thin * thin_uncovered`` = +0.0 the sum is that of the three terms, bit for bit)."""
    fg_norm = max(fg_area, 1.0)
    for p in range(stats.shape[0]):
        area = stats[p, 0]
        inter = stats[p, 1]
        nout = stats[p, 2]
        model_bg = (area - inter) / max(area, 1.0)
        fg_uncovered = (fg_area - inter) / fg_norm
        edge = stats[p, 3] / max(nout, 1.0) if nout > 0 else edge_clip
        thin_uncovered = (thin_area - stats[p, 4]) / fg_norm
        out[p] = -beta * (w_bg * model_bg + w_fg * fg_uncovered + w_edge * edge / edge_clip
                          + w_thin * thin_uncovered)


def log_likelihood(caps: np.ndarray, frame: Frame, params: LikelihoodParams) -> np.ndarray:
    """``log p(O | x)`` for all particles' capsules ``(P, C, 5)`` at once (the numba kernel)."""
    return log_likelihood_from_stats(render_stats(caps, frame), frame.fg_area, params, frame.thin_area)


def iou_from_stats(stats: np.ndarray, fg_area: int) -> np.ndarray:
    """Intersection over union (P,) of the drawn model with the silhouette (0 when both are empty)."""
    area, inter = stats[:, 0], stats[:, 1]
    union = area + fg_area - inter
    return np.where(union > 0, inter / np.maximum(union, 1.0), 0.0)




# ----------------------------------------------------------------------------------------------
# Straightforward reference: one full-image mask per particle


def rasterize(caps: np.ndarray, shape) -> np.ndarray:
    """Model mask (H, W) bool of one particle's capsules ``(C, 5)``: pixel centres within radius."""
    H, W = shape
    yy, xx = np.mgrid[0:H, 0:W].astype(float)
    m = np.zeros((H, W), bool)
    for ax, ay, bx, by, r in np.asarray(caps, dtype=float):
        dx, dy = bx - ax, by - ay
        L2 = dx * dx + dy * dy
        t = np.zeros_like(xx) if L2 == 0 else np.clip(((xx - ax) * dx + (yy - ay) * dy) / L2, 0, 1)
        d2 = (xx - ax - t * dx) ** 2 + (yy - ay - t * dy) ** 2
        m |= d2 <= r * r
    return m


def loop_log_likelihood(caps: np.ndarray, mask: np.ndarray, params: LikelihoodParams,
                        thin_radius: float = 0.0, off_image: bool = True) -> np.ndarray:
    """The same likelihood as :func:`log_likelihood` (of ``prepare_frame(mask, params.edge_clip,
    thin_radius)``), one particle at a time on full-image masks (the straightforward implementation:
    the speed baseline and an oracle for the kernel). The canvas grows to hold a model that leaves
    the image, so off-image pixels count as in the kernel."""
    m = np.asarray(mask, dtype=bool)
    thin = thin_parts(m, thin_radius)
    H, W = m.shape
    edges = silhouette_edges(m)
    dt = (np.minimum(ndimage.distance_transform_edt(~edges), params.edge_clip) if edges.any()
          else np.full(m.shape, float(params.edge_clip)))
    dt = np.round(dt * _DT_SCALE) / _DT_SCALE  # as prepare_frame keeps it
    fg = int(m.sum())
    out = np.empty(len(caps))
    for p in range(len(caps)):
        c = np.asarray(caps[p], dtype=float)
        r = c[:, 4].max()
        left = max(0, int(np.ceil(r - min(c[:, 0].min(), c[:, 2].min()))) + 1)
        top = max(0, int(np.ceil(r - min(c[:, 1].min(), c[:, 3].min()))) + 1)
        right = max(0, int(np.ceil(max(c[:, 0].max(), c[:, 2].max()) + r)) - W + 2)
        bottom = max(0, int(np.ceil(max(c[:, 1].max(), c[:, 3].max()) + r)) - H + 2)
        shifted = c + np.array([left, top, left, top, 0.0])
        big = rasterize(shifted, (H + top + bottom, W + left + right))
        outline_big = big & ~ndimage.binary_erosion(big, border_value=0)
        model = big[top:top + H, left:left + W]
        outline = outline_big[top:top + H, left:left + W]
        stats = np.array([[big.sum() if off_image else model.sum(), (model & m).sum(), outline.sum(), dt[outline].sum(), (model & thin).sum()]],
                         float)
        out[p] = log_likelihood_from_stats(stats, fg, params, int(thin.sum()))[0]
    return out
