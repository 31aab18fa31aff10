"""Silhouette likelihood ``p(O_t | x)`` of the condensation tracker (Sec. II-B; reading-the-paper note 6).

The body at a particle's pose is drawn as capsules (segments of the widths of
:func:`fqhma.skeleton.segment_widths`, round ends) plus a disc for the head, and scored against the
frame's foreground silhouette by

* ``model_bg``: the fraction of the model's pixels that fall on background,
* ``fg_uncovered``: the fraction of the silhouette's pixels that the model leaves uncovered,
* ``edge``: the mean distance (pixels, clipped at ``edge_clip``) from the model's outline pixels to the
  nearest silhouette edge pixel (distance transform of the edge map),

``log p(O | x) = -beta * (w_bg * model_bg + w_fg * fg_uncovered + w_edge * edge / edge_clip)``.

Pixel convention: pixel ``(row i, column j)`` has its centre at image coordinates ``(x = j, y = i)``
(y down); a pixel belongs to a capsule when its centre is within the capsule's radius of the segment.

All particles are scored at once by :func:`render_stats`, a numba kernel that rasterises each
particle's capsules row by row (a capsule's slice by a pixel row is one interval, in closed form) into
64-bit words aligned with the packed silhouette's, so that the model's area, its overlap with the
silhouette and its outline (model pixels with a 4-neighbour outside: shifts and ANDs of the word rows)
are popcounts; only the outline's few pixels are visited one by one to add their edge distances.
:func:`loop_log_likelihood` is the straightforward per-particle loop of the same likelihood on
full-image masks: the speed baseline and an oracle in the tests.
"""
from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np
from numba import types
from numba.extending import intrinsic
from scipy import ndimage

from fqhma import skeleton as sk

#: Statistic columns returned by :func:`render_stats`.
STATS = ("area", "inter", "outline_n", "outline_dist")


@dataclass(frozen=True)
class LikelihoodParams:
    """Weights of the likelihood terms (dimensionless), edge clip (pixels) and sharpness ``beta``."""

    beta: float = 25.0
    w_bg: float = 1.0
    w_fg: float = 1.0
    w_edge: float = 0.5
    edge_clip: float = 8.0
    #: Drawn widths are ``segment_widths(height, width_scale)``.
    width_scale: float = 1.0

    def __post_init__(self):
        for k in ("beta", "w_bg", "w_fg", "w_edge", "width_scale"):
            if not (np.isfinite(getattr(self, k)) and getattr(self, k) >= 0):
                raise ValueError(f"likelihood parameter {k} = {getattr(self, k)!r} must be finite and >= 0")
        if not self.edge_clip > 0:
            raise ValueError(f"likelihood parameter edge_clip = {self.edge_clip!r} must be > 0 (pixels)")


@dataclass(frozen=True)
class Frame:
    """One silhouette prepared for scoring: the mask packed in 64-bit words, and the edge distance."""

    mask: np.ndarray        # (H, W) bool
    dt: np.ndarray          # (H, W) float64: distance to the nearest edge pixel, clipped (px)
    fg_bits: np.ndarray     # (H, NW) uint64: bit j of word k = column 64 k + j
    valid_bits: np.ndarray  # (1, NW) uint64: the image's columns
    fg_area: int            # silhouette pixels

    @property
    def shape(self):
        return self.mask.shape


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


def prepare_frame(mask: np.ndarray, edge_clip: float) -> Frame:
    """``mask`` (H, W) bool packed in 64-bit words, with its edge distance transform (pixels, clipped
    at ``edge_clip``)."""
    m = np.asarray(mask, dtype=bool)
    if m.ndim != 2:
        raise ValueError(f"silhouette must be a 2-D (H, W) array, got shape {m.shape}")
    H, W = m.shape
    dt = np.full((H, W), float(edge_clip))
    rows = np.flatnonzero(m.any(axis=1))
    if rows.size:
        # distances beyond the clip are constant: transform only the silhouette's box plus the clip
        cols = np.flatnonzero(m.any(axis=0))
        c = int(np.ceil(edge_clip)) + 1
        r0, r1 = max(rows[0] - c, 0), min(rows[-1] + c + 1, H)
        c0, c1 = max(cols[0] - c, 0), min(cols[-1] + c + 1, W)
        sub = m[r0:r1, c0:c1]
        p = np.pad(sub, 1, constant_values=False)  # off-image counts as background
        edges = sub & ~(p[:-2, 1:-1] & p[2:, 1:-1] & p[1:-1, :-2] & p[1:-1, 2:])
        # exact Euclidean distance to the nearest edge pixel, up to the clip: every edge pixel
        # stamps its distance disc (4x faster than a full transform here, and deterministic,
        # unlike OpenCV's multi-threaded float32 one)
        ys, xs = np.nonzero(edges)
        _stamp_distances(ys + r0, xs + c0, float(edge_clip), dt)
    valid = _pack_rows(np.ones((1, W), bool))
    return Frame(m, dt, _pack_rows(m), valid, int(m.sum()))


@nb.njit(cache=True)
def _stamp_distances(ys, xs, clip, dt):
    """``dt = min(dt, distance to (ys, xs))`` for every pixel within ``clip`` of an edge pixel."""
    H, W = dt.shape
    c = int(np.ceil(clip))
    for n in range(ys.size):
        y0 = ys[n]
        x0 = xs[n]
        for y in range(max(y0 - c, 0), min(y0 + c + 1, H)):
            dy = y - y0
            for x in range(max(x0 - c, 0), min(x0 + c + 1, W)):
                dx = x - x0
                d = np.sqrt(dx * dx + dy * dy)
                if d < dt[y, x]:
                    dt[y, x] = d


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
    tx = np.asarray(tx, dtype=float)
    ty = np.asarray(ty, dtype=float)
    dirs = sk.segment_directions(angles)
    caps = sk.capsules(skeleton)
    P = tx.shape[0]
    out = np.empty((P, len(caps) + 1, 5))
    pos = {"H": (tx, ty)}  # image coordinates: x right, y down
    for c, (wk, a, b) in enumerate(caps):
        # the direction of the segment ending at b: the second side's segments carry a "2"
        seg = wk + ("2" if b.endswith("2") else "")
        phi = dirs[seg]
        ax, ay = pos[a]
        # u(phi) = (sin phi, -cos phi) in world coordinates (y up): image y = -world y
        bx = ax + lengths[wk] * np.sin(phi)
        by = ay + lengths[wk] * np.cos(phi)
        pos[b] = (bx, by)
        out[:, c, 0], out[:, c, 1], out[:, c, 2], out[:, c, 3] = ax, ay, bx, by
        out[:, c, 4] = radii[wk]
    sx, sy = pos["S"]
    pt = dirs["trunk"]
    out[:, -1, 0] = out[:, -1, 2] = sx + lengths["neck"] * np.sin(pt)
    out[:, -1, 1] = out[:, -1, 3] = sy + lengths["neck"] * np.cos(pt)
    out[:, -1, 4] = lengths["head_radius"]
    return out


# ----------------------------------------------------------------------------------------------
# numba kernel


@intrinsic
def _popcount(typingctx, x):
    """Number of set bits of a uint64 (LLVM ctpop: one instruction on CPUs with POPCNT)."""
    sig = types.uint64(types.uint64)

    def codegen(context, builder, signature, args):
        return builder.ctpop(args[0])

    return sig, codegen


@intrinsic
def _trailing_zeros(typingctx, x):
    """Index of the lowest set bit of a non-zero uint64 (LLVM cttz)."""
    sig = types.uint64(types.uint64)

    def codegen(context, builder, signature, args):
        from llvmlite import ir

        return builder.cttz(args[0], ir.Constant(ir.IntType(1), 1))

    return sig, codegen


_ZERO = np.uint64(0)
_ONES = np.uint64(0xFFFFFFFFFFFFFFFF)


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


@nb.njit(cache=True, error_model="numpy", boundscheck=False)
def _render_stats_kernel(caps, fg, valid, dt, out):
    P, C, _ = caps.shape
    H = fg.shape[0]
    nwi = fg.shape[1]
    # buffer for the tallest and widest particle: rows with an empty row above and below, words
    # of the particle's own columns starting one empty column left of it
    rmax = 1
    wmax = 1
    for p in range(P):
        ylo, yhi, xlo, xhi = _extent(caps, p)
        if yhi >= ylo:
            rmax = max(rmax, int(np.floor(yhi)) - int(np.ceil(ylo)) + 1)
            x0 = ((int(np.floor(xlo)) - 1) >> 6) << 6
            wmax = max(wmax, ((int(np.floor(xhi)) + 1 - x0) >> 6) + 1)
    bits = np.zeros((rmax + 2, wmax), np.uint64)
    for p in range(P):
        ylo, yhi, xlo, xhi = _extent(caps, p)
        y0 = int(np.ceil(ylo))
        nrows = int(np.floor(yhi)) - y0 + 1
        if nrows <= 0:
            out[p, 0] = 0.0
            out[p, 1] = 0.0
            out[p, 2] = 0.0
            out[p, 3] = 0.0
            continue
        # the particle's columns in whole image words (from one empty column left of it): image
        # words are then read without shifts
        x0 = ((int(np.floor(xlo)) - 1) >> 6) << 6
        nw = ((int(np.floor(xhi)) + 1 - x0) >> 6) + 1
        q0 = x0 >> 6
        xa = int(np.ceil(xlo))
        xb = int(np.floor(xhi))
        for i in range(nrows + 2):
            for k in range(nw):
                bits[i, k] = _ZERO
        for c in range(C):
            ax = caps[p, c, 0]
            ay = caps[p, c, 1]
            bx = caps[p, c, 2]
            by = caps[p, c, 3]
            r = caps[p, c, 4]
            dx = bx - ax
            dyy = by - ay
            L = np.sqrt(dx * dx + dyy * dyy)
            # the slab between the end caps and the band around the axis are linear in the row:
            # x - ax in [dy * s1 + c1lo, dy * s1 + c1hi] and [dy * s2 - c2, dy * s2 + c2]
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
            for y in range(cy0, cy1 + 1):
                lo = np.inf
                hi = -np.inf
                dy = y - ay
                if abs(dy) <= r:
                    h = np.sqrt(r2 - dy * dy)
                    lo = ax - h
                    hi = ax + h
                dyb = y - by
                if abs(dyb) <= r:
                    h = np.sqrt(r2 - dyb * dyb)
                    lo = min(lo, bx - h)
                    hi = max(hi, bx + h)
                if has_rect:
                    ok = True
                    if uy_l != 0.0:
                        sv = dy * uy_l
                        ok = 0.0 <= sv <= L
                    if ux_l != 0.0:
                        ok = ok and abs(dy * ux_l) <= r
                    if ok:
                        t = dy * s1
                        rlo = t + c1lo
                        rhi = t + c1hi
                        t = dy * s2
                        rlo = max(rlo, t - c2)
                        rhi = min(rhi, t + c2)
                        if rlo <= rhi:
                            lo = min(lo, ax + rlo)
                            hi = max(hi, ax + rhi)
                if lo <= hi:
                    # clamped to the particle's extent: round-off must never write past the buffer
                    a = max(int(np.ceil(lo)), xa) - x0
                    b = min(int(np.floor(hi)), xb) - x0
                    if a <= b:
                        i = y - y0 + 1
                        for k in range(a >> 6, (b >> 6) + 1):
                            lo_b = max(a, 64 * k) - 64 * k
                            hi_b = min(b, 64 * k + 63) - 64 * k
                            bits[i, k] |= (_ONES >> np.uint64(63 - (hi_b - lo_b))) << np.uint64(lo_b)
        area = _ZERO
        inter = _ZERO
        nout = _ZERO
        sout = 0.0
        for i in range(1, nrows + 1):
            y = y0 + i - 1
            inimg = 0 <= y < H
            for k in range(nw):
                m = bits[i, k]
                if m == _ZERO:
                    continue
                area += _popcount(m)
                if not inimg:
                    continue
                q = q0 + k
                if q < 0 or q >= nwi:
                    continue  # off the image: no silhouette, no outline counted
                c = 64 * q
                inter += _popcount(m & fg[y, q])
                # outline: model pixels with a 4-neighbour outside the model
                left = m << np.uint64(1)
                if k > 0:
                    left |= bits[i, k - 1] >> np.uint64(63)
                right = m >> np.uint64(1)
                if k + 1 < nw:
                    right |= bits[i, k + 1] << np.uint64(63)
                o = m & ~(bits[i - 1, k] & bits[i + 1, k] & left & right) & valid[0, q]
                if o != _ZERO:
                    nout += _popcount(o)
                    while o != _ZERO:  # the outline's few pixels: add their edge distances
                        sout += dt[y, c + np.int64(_trailing_zeros(o))]
                        o &= o - np.uint64(1)
        out[p, 0] = float(area)
        out[p, 1] = float(inter)
        out[p, 2] = float(nout)
        out[p, 3] = sout


def render_stats(caps: np.ndarray, frame: Frame) -> np.ndarray:
    """Per-particle ``(P, 4)`` statistics :data:`STATS` of the drawn model against ``frame``.

    ``area``: model pixels (including those off the image); ``inter``: model pixels on the
    silhouette; ``outline_n``: model outline pixels inside the image (model pixels with a 4-neighbour
    outside the model); ``outline_dist``: sum of their clipped edge distances (pixels).
    """
    caps = np.ascontiguousarray(caps, dtype=np.float64)
    if caps.ndim != 3 or caps.shape[2] != 5:
        raise ValueError(f"capsules must have shape (P, C, 5), got {caps.shape}")
    if not np.isfinite(caps).all():
        raise ValueError("capsules contain non-finite coordinates")
    out = np.empty((caps.shape[0], 4))
    _render_stats_kernel(caps, frame.fg_bits, frame.valid_bits, frame.dt, out)
    return out


def log_likelihood_from_stats(stats: np.ndarray, fg_area: int, params: LikelihoodParams) -> np.ndarray:
    """``log p(O | x)`` (P,) from :func:`render_stats` output; finite for any input (see module doc)."""
    area, inter, nout, sout = stats.T
    model_bg = (area - inter) / np.maximum(area, 1.0)
    fg_uncovered = (fg_area - inter) / max(float(fg_area), 1.0)
    edge = np.where(nout > 0, sout / np.maximum(nout, 1.0), params.edge_clip)
    return -params.beta * (params.w_bg * model_bg + params.w_fg * fg_uncovered
                           + params.w_edge * edge / params.edge_clip)


def iou_from_stats(stats: np.ndarray, fg_area: int) -> np.ndarray:
    """Intersection over union (P,) of the drawn model with the silhouette (0 when both are empty)."""
    area, inter = stats[:, 0], stats[:, 1]
    union = area + fg_area - inter
    return np.where(union > 0, inter / np.maximum(union, 1.0), 0.0)


def log_likelihood(caps: np.ndarray, frame: Frame, params: LikelihoodParams) -> np.ndarray:
    """``log p(O | x)`` for all particles' capsules ``(P, C, 5)`` at once (the numba kernel)."""
    return log_likelihood_from_stats(render_stats(caps, frame), frame.fg_area, params)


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


def loop_log_likelihood(caps: np.ndarray, mask: np.ndarray, params: LikelihoodParams) -> np.ndarray:
    """The same likelihood as :func:`log_likelihood`, one particle at a time on full-image masks
    (the straightforward implementation: the speed baseline and an oracle for the kernel). The canvas
    grows to hold a model that leaves the image, so off-image pixels count as in the kernel."""
    m = np.asarray(mask, dtype=bool)
    H, W = m.shape
    edges = silhouette_edges(m)
    dt = (np.minimum(ndimage.distance_transform_edt(~edges), params.edge_clip) if edges.any()
          else np.full(m.shape, float(params.edge_clip)))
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
        stats = np.array([[big.sum(), (model & m).sum(), outline.sum(), dt[outline].sum()]], float)
        out[p] = log_likelihood_from_stats(stats, fg, params)[0]
    return out
