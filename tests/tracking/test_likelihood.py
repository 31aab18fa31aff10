"""fqhma.tracking.likelihood against references written here with plain numpy, scipy and opencv: every pixel
centre near a capsule tested against it (in exact integer arithmetic where float round-off could
decide), the outline by 4-neighbour shifts, scipy's Euclidean distance transform of an opencv-eroded
edge map, fqhma.skeleton.forward for the capsules, the likelihood's formula in numpy; and the
likelihood's shape (the true pose scores best)."""
from __future__ import annotations

import cv2
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy import ndimage

from fqhma.tracking import likelihood as lk
from fqhma import skeleton as sk

H, W = 144, 180


# ----------------------------------------------------------------------------------------------
# References

#: Relative margin of a pixel's squared distance to a capsule's radius within which float round-off
#: (the kernel's or this test's) may decide; such pixels are resolved in exact integer arithmetic.
TIE = 1e-9
TIE_INV = round(1 / TIE)
#: Side (px) of the tiles a capsule's bounding box is cut into; only tiles near the axis are tested.
TILE = 16


def _exact_within(cap, ys, xs):
    """``(inside, unsure)`` of pixel centres ``(xs, ys)`` (ints) for capsule ``cap`` in exact integer
    arithmetic (every float is a ratio of integers): the squared distance to the segment (to the
    nearer end point, or over the segment to its line) against the squared radius. ``unsure``:
    within the relative margin ``TIE`` of the edge and either not on it or on an oblique side (whose
    distance involves the segment's irrational length): float round-off may decide those."""
    ratios = [float(v).as_integer_ratio() for v in cap]
    scale = max(d for _, d in ratios)  # a power of two: every coordinate times it is an integer
    ax, ay, bx, by, r = (n * (scale // d) for n, d in ratios)
    X = np.array([int(v) * scale for v in xs], dtype=object)
    Y = np.array([int(v) * scale for v in ys], dtype=object)
    dx, dy, r2 = bx - ax, by - ay, r * r
    L2 = dx * dx + dy * dy
    to_a = (X - ax) ** 2 + (Y - ay) ** 2
    side = np.zeros(len(X), bool)
    if L2 == 0:
        num, den = to_a, 1  # squared distance = num / den
    else:
        along = (X - ax) * dx + (Y - ay) * dy
        cross2 = ((X - ax) * dy - (Y - ay) * dx) ** 2  # = L2 x the squared distance to the line
        to_b = (X - bx) ** 2 + (Y - by) ** 2
        num, den = np.where(along < 0, to_a * L2, np.where(along > L2, to_b * L2, cross2)), L2
        if dx != 0 and dy != 0:
            side = ((along >= 0) & (along <= L2)).astype(bool)
    gap = num - r2 * den
    one = scale * scale * den  # 1 px^2 in the units of num
    near = np.array([abs(g) * TIE_INV <= n + r2 * den + one for g, n in zip(gap, num)], bool)
    return (gap <= 0).astype(bool), near & ((gap != 0).astype(bool) | side)


def _capsule_pixels(cap):
    """``((ys, xs), (ys_unsure, xs_unsure))``: the pixels surely in one capsule (centre within its
    radius of the segment), and those so close to its edge that a float computation may go either
    way (:func:`_exact_within`). Only the tiles of the bounding box near the segment are tested."""
    ax, ay, bx, by, r = cap
    y0, y1 = int(np.floor(min(ay, by) - r)), int(np.ceil(max(ay, by) + r))
    x0, x1 = int(np.floor(min(ax, bx) - r)), int(np.ceil(max(ax, bx) + r))
    ty, tx = (a.ravel() for a in np.meshgrid(np.arange(y0, y1 + 1, TILE), np.arange(x0, x1 + 1, TILE),
                                             indexing="ij"))
    # a tile holds a pixel within r of the segment only if its centre is within r + TILE of it
    # (a pixel is at most (TILE - 1) / sqrt(2) from its tile's centre)
    cy, cx = ty + 0.5 * (TILE - 1), tx + 0.5 * (TILE - 1)
    dx, dy = bx - ax, by - ay
    L2 = dx * dx + dy * dy
    t = np.clip(((cx - ax) * dx + (cy - ay) * dy) / L2, 0, 1) if L2 > 0 else 0.0
    near = np.hypot(cx - ax - t * dx, cy - ay - t * dy) <= r + TILE
    k = np.arange(TILE)
    ys = np.broadcast_to(ty[near, None, None] + k[:, None], (near.sum(), TILE, TILE))
    xs = np.broadcast_to(tx[near, None, None] + k[None, :], (near.sum(), TILE, TILE))
    keep = (ys <= y1) & (xs <= x1)
    ys, xs = ys[keep], xs[keep]
    X, Y, r2 = xs - ax, ys - ay, r * r
    to_a, to_b = X * X + Y * Y, (xs - bx) ** 2 + (ys - by) ** 2
    inside = (to_a <= r2) | (to_b <= r2)
    # candidates for the exact test: a comparison within a few times TIE of equality
    tie = (np.abs(to_a - r2) <= 4 * TIE * (to_a + r2 + 1)) | (np.abs(to_b - r2) <= 4 * TIE * (to_b + r2 + 1))
    if L2 > 0:
        along = X * dx + Y * dy
        cross2 = (X * dy - Y * dx) ** 2
        inside |= (along >= 0) & (along <= L2) & (cross2 <= r2 * L2)
        tie |= np.abs(cross2 - r2 * L2) <= 4 * TIE * (cross2 + r2 * L2 + L2)
    unsure = np.zeros_like(tie)
    if tie.any():
        inside[tie], unsure[tie] = _exact_within(cap, ys[tie], xs[tie])
    sure = inside & ~unsure
    return (ys[sure], xs[sure]), (ys[unsure], xs[unsure])


def _stats_of_pixels(ys, xs, mask, dt, thin):
    """(5,) :data:`fqhma.tracking.likelihood.STATS` of the model made of pixels ``(ys, xs)`` (anywhere)."""
    h, w = mask.shape
    area = np.unique((ys.astype(np.int64) << 32) + (xs.astype(np.int64) + (1 << 31))).size
    ring = np.zeros((h + 2, w + 2), bool)  # the image and a one-pixel ring around it
    sel = (ys >= -1) & (ys <= h) & (xs >= -1) & (xs <= w)
    ring[ys[sel] + 1, xs[sel] + 1] = True
    model = ring[1:-1, 1:-1]
    surrounded = ring[:-2, 1:-1] & ring[2:, 1:-1] & ring[1:-1, :-2] & ring[1:-1, 2:]
    outline = model & ~surrounded
    return np.array([area, (model & mask).sum(), outline.sum(), dt[outline].sum(), (model & thin).sum()], float)


def reference_dt(mask, clip):
    """Distance (px) from every pixel to the nearest silhouette edge pixel (a silhouette pixel with a
    4-neighbour in the background or off the image), clipped at ``clip``: scipy's exact EDT, rounded
    to multiples of 2^-20 px as the module keeps it."""
    m = np.asarray(mask, np.uint8)
    cross = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
    eroded = cv2.erode(m, cross, borderType=cv2.BORDER_CONSTANT, borderValue=0)
    edges = (m > 0) & (eroded == 0)
    d = np.minimum(ndimage.distance_transform_edt(~edges), clip) if edges.any() else np.full(m.shape, float(clip))
    return np.round(d * 2.0 ** 20) / 2.0 ** 20


def reference_thin(mask, radius):
    """Thin parts by the definition, with scipy: the pixels of ``mask`` that no disc of ``radius``
    (pixel offsets within it) lying wholly in the mask or off the image covers."""
    if radius < 1:
        return np.zeros(mask.shape, bool)
    k = int(np.floor(radius))
    yy, xx = np.mgrid[-k:k + 1, -k:k + 1]
    disc = yy ** 2 + xx ** 2 <= radius ** 2
    big = np.pad(mask, k, constant_values=True)  # (discs centred off the image count)
    centres = ndimage.binary_erosion(big, structure=disc, border_value=1)  # discs wholly in
    return mask & ~ndimage.binary_dilation(centres, structure=disc)[k:k + mask.shape[0], k:k + mask.shape[1]]


def check_stats(stats, caps, mask, dt, thin=None):
    """``stats`` (P, 5) of :func:`fqhma.tracking.likelihood.render_stats` against the pixel-by-pixel reference
    (``thin``: the frame's thin parts, none by default): exact counts (outline distance to 1e-9); for
    a particle with pixels a float computation may decide either way, its area and overlaps between
    the model without and with them."""
    thin = np.zeros(mask.shape, bool) if thin is None else thin
    for p in range(len(caps)):
        drawn, unsure = zip(*(_capsule_pixels(c) for c in caps[p]))
        ys = np.concatenate([d[0] for d in drawn])
        xs = np.concatenate([d[1] for d in drawn])
        ref = _stats_of_pixels(ys, xs, mask, dt, thin)
        if sum(u[0].size for u in unsure) == 0:
            np.testing.assert_array_equal(stats[p, [0, 1, 2, 4]], ref[[0, 1, 2, 4]], err_msg=f"particle {p}")
            np.testing.assert_allclose(stats[p, 3], ref[3], rtol=1e-9, atol=1e-9, err_msg=f"particle {p}")
        else:
            hi = _stats_of_pixels(np.concatenate([ys] + [u[0] for u in unsure]),
                                  np.concatenate([xs] + [u[1] for u in unsure]), mask, dt, thin)
            assert all(ref[k] <= stats[p, k] <= hi[k] for k in (0, 1, 4)), (p, stats[p], ref, hi)


def reference_log_likelihood(stats, fg_area, params, thin_area=0):
    """The module doc's formula in numpy."""
    area, inter, nout, sout, inter_thin = stats.T
    model_bg = (area - inter) / np.maximum(area, 1.0)
    fg_uncovered = (fg_area - inter) / max(float(fg_area), 1.0)
    edge = np.where(nout > 0, sout / np.maximum(nout, 1.0), params.edge_clip)
    thin_uncovered = (thin_area - inter_thin) / max(float(fg_area), 1.0)
    return -params.beta * (params.w_bg * model_bg + params.w_fg * fg_uncovered
                           + params.w_edge * edge / params.edge_clip + params.w_thin * thin_uncovered)


def _arm_mask():
    """A trunk 24 px wide with a raised arm 4 px wide (rows 20-23 from column 100 on)."""
    m = np.zeros((H, W), bool)
    m[30:110, 70:94] = True
    m[20:24, 94:150] = True
    m[20:30, 90:98] = True
    return m


def _blob_mask(rng):
    m = np.zeros((H, W), bool)
    for _ in range(4):
        y, x = rng.integers(20, H - 20), rng.integers(20, W - 20)
        m[y - rng.integers(3, 20):y + rng.integers(3, 20), x - rng.integers(3, 15):x + rng.integers(3, 15)] = True
    return m


def _random_caps(rng, n, inside=True):
    caps = np.empty((n, 11, 5))
    lo, hi = (25, W - 25) if inside else (-10, W + 10)
    caps[..., 0] = rng.uniform(lo, hi, (n, 11))
    caps[..., 1] = rng.uniform(25 if inside else -10, H - 25 if inside else H + 10, (n, 11))
    caps[..., 2] = caps[..., 0] + rng.normal(0, 8, (n, 11))
    caps[..., 3] = caps[..., 1] + rng.normal(0, 8, (n, 11))
    caps[..., 4] = rng.uniform(0.3, 6.0, (n, 11))
    caps[: n // 4, :3, 2] = caps[: n // 4, :3, 0]   # vertical segments
    caps[: n // 4, 3:5, 3] = caps[: n // 4, 3:5, 1]  # horizontal segments
    caps[: n // 4, 5, 2:4] = caps[: n // 4, 5, 0:2]  # discs
    return caps


# ----------------------------------------------------------------------------------------------
# The references themselves


def test_reference_pixels_of_known_capsules():
    # a horizontal capsule from (50, 60) to (80, 60), radius 5: its rows' pixel counts in closed form
    (ys, xs), unsure = _capsule_pixels(np.array([50.0, 60.0, 80.0, 60.0, 5.0]))
    expected = sum(int(np.floor(80 + np.sqrt(25 - dy * dy))) - int(np.ceil(50 - np.sqrt(25 - dy * dy))) + 1
                   for dy in range(-5, 6))
    assert ys.size == expected and unsure[0].size == 0
    got = set(zip(ys.tolist(), xs.tolist()))
    assert {(60, 45), (60, 85), (55, 65), (65, 50)} <= got and not {(60, 86), (54, 65), (56, 45)} & got
    # a radius-0 diagonal through pixel centres: the centres on it, all on an oblique side (unsure)
    (ys, xs), (uy, ux) = _capsule_pixels(np.array([2.0, 3.0, 12.0, 8.0, 0.0]))
    assert ys.size == 0 and sorted(zip(ux.tolist(), uy.tolist())) == [(2 * k + 2, k + 3) for k in range(6)]
    # a disc of radius 5: its rim (3-4-5 triangles, on the edge) is in; a hair off 5, the rim is unsure
    for r, n, u in ((5.0, 81, 0), (np.nextafter(5.0, 6), 69, 12), (np.nextafter(5.0, 4), 69, 12)):
        (ys, _), unsure = _capsule_pixels(np.array([0.0, 0.0, 0.0, 0.0, r]))
        assert (ys.size, unsure[0].size) == (n, u)
    # a long thin capsule far off the image: its pixels are found through the tiles
    (ys, xs), _ = _capsule_pixels(np.array([-3000.0, -2000.0, 3000.0, -2000.0, 1.0]))
    assert ys.size == 6003 + 2 * 6001  # the axis' row and its neighbours (at distance 1: on the edge)


def test_reference_dt_is_the_distance_to_the_nearest_edge_pixel():
    m = np.zeros((9, 12), bool)
    m[2:7, 3:9] = True  # edge: the box's border; interior 3 x 4
    dt = reference_dt(m, 10.0)
    assert dt[4, 5] == 2.0 and dt[3, 4] == 1.0 and dt[2, 3] == 0.0
    assert dt[0, 0] == np.round(np.hypot(2, 3) * 2.0 ** 20) / 2.0 ** 20 and abs(dt[0, 0] - np.hypot(2, 3)) <= 2.0 ** -21
    assert dt[4, 11] == 3.0 and reference_dt(m, 1.5)[0, 0] == 1.5
    m[:, :] = True  # a full image: every border pixel is an edge (off the image is background)
    assert reference_dt(m, 10.0)[4, 5] == 4.0
    assert (reference_dt(np.zeros((4, 4), bool), 3.0) == 3.0).all()


# ----------------------------------------------------------------------------------------------
# Thin parts


def test_thin_parts_are_the_arm_not_the_trunk():
    mask = _arm_mask()
    thin = lk.thin_parts(mask, 4.0)
    assert thin[20:24, 100:150].all()          # the arm, narrower than the disc
    assert not thin[40:100, 75:89].any()       # the trunk's inside
    assert not (thin & ~mask).any()
    # what a disc of the radius reaches is kept: the trunk is wide enough, the arm is not
    np.testing.assert_array_equal(thin, reference_thin(mask, 4.0))
    assert not lk.thin_parts(mask, 0.9).any()  # a one-pixel disc reaches every pixel
    assert lk.thin_parts(mask, 1.5).sum() < thin.sum() < lk.thin_parts(mask, 13.0).sum()


def test_thin_parts_count_off_the_image_as_silhouette():
    # a body cut by the frame: the cut does not make its edge thin
    mask = np.zeros((40, 50), bool)
    mask[:, 10:30] = True     # 20 px wide, from the top row to the bottom one
    mask[:3, 30:] = True      # a bar 3 px thick along the top edge to the right one (the rest is off it)
    thin = lk.thin_parts(mask, 5.0)
    assert not thin[:, 10:30].any() and not thin[:3, 30:].any()
    np.testing.assert_array_equal(thin, reference_thin(mask, 5.0))
    mask[:3, 45:] = False     # the bar now ends in the image: its end's corners are thin
    thin = lk.thin_parts(mask, 5.0)
    assert thin[:3, 40:45].any()
    np.testing.assert_array_equal(thin, reference_thin(mask, 5.0))


def test_thin_parts_rejects_bad_input():
    with pytest.raises(ValueError, match="thin radius"):
        lk.thin_parts(np.zeros((5, 5), bool), -1.0)
    with pytest.raises(ValueError, match="thin radius"):
        lk.thin_parts(np.zeros((5, 5), bool), float("nan"))
    with pytest.raises(ValueError, match="2-D"):
        lk.thin_parts(np.zeros((2, 5, 5), bool), 2.0)
    assert not lk.prepare_frame(np.zeros((5, 5), bool), 5.0, 3.0).thin.any()


def test_an_uncovered_thin_arm_costs_w_thin_times_its_share():
    # a model of the trunk alone against one that covers the arm too: with the term, leaving the
    # arm uncovered costs beta * w_thin * (its thin pixels) / (silhouette pixels) more
    mask = _arm_mask()
    frame = lk.prepare_frame(mask, 8.0, 4.0)
    trunk = [[82.0, 30.0, 82.0, 109.0, 11.0]]
    caps = np.array([trunk + [[82.0, 30.0, 82.0, 30.0, 1.0]], trunk + [[96.0, 21.5, 149.0, 21.5, 1.9]]])
    st = lk.render_stats(caps, frame)
    off = lk.LikelihoodParams(w_thin=0.0)
    on = lk.LikelihoodParams(w_thin=2.0)
    d_off = np.diff(lk.log_likelihood_from_stats(st, frame.fg_area, off, frame.thin_area))[0]
    d_on = np.diff(lk.log_likelihood_from_stats(st, frame.fg_area, on, frame.thin_area))[0]
    gain = on.beta * 2.0 * (st[1, 4] - st[0, 4]) / frame.fg_area
    assert st[1, 4] - st[0, 4] > 150 and d_off > 0
    np.testing.assert_allclose(d_on - d_off, gain, rtol=1e-12)


# ----------------------------------------------------------------------------------------------
# Kernels against the references


@pytest.mark.parametrize("inside", [True, False])
def test_render_stats_matches_reference(inside):
    rng = np.random.default_rng(7 + inside)
    mask = _blob_mask(rng)
    frame = lk.prepare_frame(mask, 6.0)
    caps = _random_caps(rng, 40, inside)
    check_stats(lk.render_stats(caps, frame), caps, mask, reference_dt(mask, 6.0))


@pytest.mark.parametrize("w_thin, radius, off_image", [(0.0, 0.0, True), (2.5, 4.0, True), (0.0, 0.0, False),
                                                       (2.5, 4.0, False)])
def test_loop_equals_vectorised_likelihood(w_thin, radius, off_image):
    rng = np.random.default_rng(11)
    mask = _blob_mask(rng) | _arm_mask()
    params = lk.LikelihoodParams(beta=10.0, w_edge=0.7, edge_clip=7.0, w_thin=w_thin)
    caps = np.concatenate([_random_caps(rng, 8, True), _random_caps(rng, 8, False)])
    frame = lk.prepare_frame(mask, params.edge_clip, radius, off_image=off_image)
    assert (frame.thin_area > 0) == (radius > 0)
    a = lk.log_likelihood(caps, frame, params)
    b = lk.loop_log_likelihood(caps, mask, params, radius, off_image=off_image)
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9)


def test_off_image_pixels_not_counted_when_unseen():
    """With ``off_image`` False the area is the model's pixels on the image (brute-force raster),
    the other statistics are the same as with it True."""
    rng = np.random.default_rng(5)
    mask = _blob_mask(rng)
    caps = _random_caps(rng, 12, False)
    seen = lk.render_stats(caps, lk.prepare_frame(mask, 6.0, off_image=False))
    every = lk.render_stats(caps, lk.prepare_frame(mask, 6.0))
    for p in range(len(caps)):
        assert seen[p, 0] == lk.rasterize(caps[p], mask.shape).sum()
    np.testing.assert_array_equal(seen[:, 1:], every[:, 1:])
    assert (seen[:, 0] <= every[:, 0]).all() and (seen[:, 0] < every[:, 0]).any()


def test_rasterize_is_distance_to_segment():
    rng = np.random.default_rng(4)
    for cap in _random_caps(rng, 3, False).reshape(-1, 5):
        (ys, xs), _ = _capsule_pixels(cap)
        ok = (ys >= 0) & (ys < H) & (xs >= 0) & (xs < W)
        ref = np.zeros((H, W), bool)
        ref[ys[ok], xs[ok]] = True
        np.testing.assert_array_equal(lk.rasterize(cap[None], (H, W)), ref)


def _body(angles, tx, ty, height=80.0, skel="full"):
    s = sk.get_skeleton(skel)
    L, R = lk.body_dimensions(height)
    a = {j: np.atleast_1d(np.asarray(angles[j], float)) for j in s.joints}
    return lk.particle_capsules(a, np.atleast_1d(tx), np.atleast_1d(ty), L, R, s)


POSE = {"trunk": np.pi, "shoulder": np.pi / 2 + 0.3, "elbow": np.pi + 0.4, "hip": np.pi + 0.4,
        "knee": np.pi - 0.3, "shoulder2": np.pi / 2 + 0.3, "elbow2": np.pi + 0.4, "hip2": np.pi + 0.4,
        "knee2": np.pi - 0.5}


def test_true_pose_scores_best_and_iou_one():
    caps = _body(POSE, 90.0, 75.0)
    mask = lk.rasterize(caps[0], (H, W))
    params = lk.LikelihoodParams()
    frame = lk.prepare_frame(mask, params.edge_clip)
    st = lk.render_stats(caps, frame)
    assert lk.iou_from_stats(st, frame.fg_area)[0] == 1.0
    # the truth scores strictly above shifted and bent poses, and the score falls with the shift
    shifts = [0, 1, 2, 4, 8]
    ll = [lk.log_likelihood(_body(POSE, 90.0 + d, 75.0), frame, params)[0] for d in shifts]
    assert all(a > b for a, b in zip(ll, ll[1:]))
    for j in POSE:
        bent = dict(POSE, **{j: POSE[j] + 0.4})
        assert lk.log_likelihood(_body(bent, 90.0, 75.0), frame, params)[0] < ll[0]


@pytest.mark.parametrize("skel", ["full", "half"])
def test_particle_capsules_follow_forward_kinematics(skel):
    s = sk.get_skeleton(skel)
    rng = np.random.default_rng(2)
    L, R = lk.body_dimensions(73.0, 1.3)
    R["trunk"] *= 1.4
    for P in (1, 7, 300):
        X = rng.uniform(-7, 7, (P, 2 + len(s.joints)))
        X[P // 2:, 2:5] = X[0, 2:5]  # shared joints: the kernel reuses sines and cosines
        X[:P // 2 + 1, :3] = np.where(rng.random((P // 2 + 1, 3)) < 0.5, 0.0, -0.0)  # zeros of either sign
        angles = {j: X[:, 2 + i] for i, j in enumerate(s.joints)}  # strided views, as the tracker's
        tx, ty = X[:, 0] * 30, X[:, 1] * 30
        caps = lk.particle_capsules(angles, tx, ty, L, R, s)
        lm = {k: sk.to_image(v, tx, ty) for k, v in sk.forward(angles, L).items()}
        assert caps.shape == (P, len(sk.capsules(s)) + 1, 5)
        # every capsule joins its two landmarks of fqhma.skeleton.forward; the head disc sits on Hd
        for c, (wk, a, b) in enumerate(sk.capsules(s)):
            np.testing.assert_allclose(caps[:, c, :2], lm[a], rtol=0, atol=1e-9)
            np.testing.assert_allclose(caps[:, c, 2:4], lm[b], rtol=0, atol=1e-9)
            assert (caps[:, c, 4] == R[wk]).all()
        np.testing.assert_allclose(caps[:, -1, :2], lm["Hd"], rtol=0, atol=1e-9)
        np.testing.assert_array_equal(caps[:, -1, 2:4], caps[:, -1, :2])
        assert (caps[:, -1, 4] == L["head_radius"]).all()
        # particles computed together equal particles computed one at a time, to the bit
        alone = np.concatenate([lk.particle_capsules({j: v[i:i + 1] for j, v in angles.items()},
                                                     tx[i:i + 1], ty[i:i + 1], L, R, s) for i in range(P)])
        np.testing.assert_array_equal(caps.view(np.int64), alone.view(np.int64))



@pytest.mark.parametrize("name", ["half", "full"])
def test_state_capsules_equal_particle_capsules_bit_for_bit(name):
    s = sk.get_skeleton(name)
    L, R = lk.body_dimensions(70.0, 1.2)
    rng = np.random.default_rng(11)
    X = rng.uniform(-3 * np.pi, 5 * np.pi, (400, 2 + s.n_joints))
    X[:40] = 0.0
    X[40:80] = np.round(X[40:80] / (0.5 * np.pi)) * (0.5 * np.pi)
    ref = lk.particle_capsules({j: X[:, 2 + i] for i, j in enumerate(s.joints)}, X[:, 0], X[:, 1], L, R, s)
    np.testing.assert_array_equal(lk.state_capsules(X, L, R, s), ref)
    np.testing.assert_array_equal(lk.state_capsules(np.asfortranarray(X[::3]), L, R, s), ref[::3])

def test_bad_input_is_refused():
    frame = lk.prepare_frame(np.zeros((H, W), bool), 5.0)
    with pytest.raises(ValueError, match="shape"):
        lk.render_stats(np.zeros((3, 4)), frame)
    with pytest.raises(ValueError, match="non-finite"):
        lk.render_stats(np.full((1, 2, 5), np.nan), frame)
    caps = np.ones((3, 2, 5))
    caps[2, 1, 4] = -0.5
    with pytest.raises(ValueError, match="negative radius"):
        lk.render_stats(caps, frame)
    caps[2, 1, 4] = 3.0
    caps[2, 0, 1] = -2e9
    with pytest.raises(ValueError, match="beyond"):
        lk.render_stats(caps, frame)
    with pytest.raises(ValueError, match="edge_clip"):
        lk.LikelihoodParams(edge_clip=0)
    for bad in (np.inf, np.nan, 1e4):
        with pytest.raises(ValueError, match="edge_clip"):
            lk.LikelihoodParams(edge_clip=bad)
        with pytest.raises(ValueError, match="edge_clip"):
            lk.prepare_frame(np.zeros((H, W), bool), bad)
    with pytest.raises(ValueError, match="2-D"):
        lk.prepare_frame(np.zeros((2, 3, 4), bool), 5.0)


def test_empty_silhouette_is_finite():
    params = lk.LikelihoodParams()
    frame = lk.prepare_frame(np.zeros((H, W), bool), params.edge_clip)
    ll = lk.log_likelihood(_body(POSE, 90.0, 75.0), frame, params)
    assert np.isfinite(ll).all()
    far = lk.log_likelihood(_body(POSE, 1e4, -1e4), frame, params)  # wholly off the image
    assert np.isfinite(far).all()


# ----------------------------------------------------------------------------------------------
# Properties on any input

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _capsule_batch(seed, kind, P, C):
    """Capsules of one of several kinds: on a quarter-pixel grid (spans ending on pixel centres),
    integer, free, huge, far off the image (and long ones crossing it from there); with zero-length,
    vertical, horizontal and nearly vertical ones, and runs of particles sharing capsules."""
    rng = np.random.default_rng(seed)
    if kind == "grid":
        caps = rng.integers(-60, 4 * W + 60, (P, C, 5)) / 4.0
        caps[..., 4] = rng.integers(0, 30, (P, C)) / 4.0
    elif kind == "integer":
        caps = rng.integers(-15, W + 15, (P, C, 5)).astype(float)
        caps[..., 4] = rng.integers(0, 7, (P, C))
    elif kind == "huge":
        caps = rng.normal(90, 120, (P, C, 5))
        caps[..., 4] = np.abs(rng.normal(0, 15, (P, C)))
    elif kind == "far":
        caps = rng.normal(0, 3000, (P, C, 5))
        caps[..., 2:4] = caps[..., 0:2] + rng.normal(0, 25, (P, C, 2))
        crossing = rng.random((P, C)) < 0.1  # from far off, through the image, to far off
        caps[..., 2:4][crossing] = np.array([W, H]) - caps[..., 0:2][crossing]
        caps[..., 4] = rng.uniform(0, 3, (P, C))
    else:
        caps = np.empty((P, C, 5))
        caps[..., 0] = rng.uniform(-20, W + 20, (P, C))
        caps[..., 1] = rng.uniform(-20, H + 20, (P, C))
        caps[..., 2:4] = caps[..., 0:2] + rng.normal(0, 15, (P, C, 2))
        caps[..., 4] = rng.uniform(0, 8, (P, C))
    for col, frac in ((2, 0.2), (3, 0.2)):  # vertical and horizontal axes, and discs (both)
        sel = rng.random((P, C)) < frac
        caps[..., col][sel] = caps[..., col - 2][sel]
    sel = rng.random((P, C)) < 0.05  # nearly vertical
    caps[..., 2][sel] = caps[..., 0][sel] + 1e-13
    if P > 1:  # runs of repeated particles, some one bit apart (the kernel keeps unchanged capsules)
        rep = rng.random(P) < 0.5
        rep[0] = False
        caps[rep] = caps[np.flatnonzero(rep) - 1]
        c = rng.integers(0, C, P)
        m = rng.integers(0, 5, P)  # which of the capsule's five numbers changes
        nudge = rep & (rng.random(P) < 0.3)
        caps[nudge, c[nudge], m[nudge]] = np.nextafter(caps[nudge, c[nudge], m[nudge]], np.inf)
        move = rep & ~nudge & (rng.random(P) < 0.5)
        caps[move, c[move], m[move]] += rng.choice([-1.5, 0.75, 2.0], move.sum())
    caps[..., 4] = np.abs(caps[..., 4])
    return caps


def _mask(seed, kind):
    rng = np.random.default_rng(seed)
    if kind == "noise":
        return rng.random((H, W)) < rng.uniform(0.0, 0.4)
    if kind == "empty":
        return np.zeros((H, W), bool)
    if kind == "full":
        return np.ones((H, W), bool)
    m = _blob_mask(rng)
    if kind == "border":
        m[: rng.integers(1, 5)] = True
        m[:, -rng.integers(1, 5):] = True
    return m


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), kind=st.sampled_from(["grid", "integer", "free", "huge", "far"]),
       P=st.integers(1, 16), C=st.integers(1, 11),
       mask_kind=st.sampled_from(["blobs", "noise", "border", "empty", "full"]),
       clip=st.sampled_from([8.0, 6.0, 2.5, 0.6, 11.3]), thin=st.sampled_from([0.0, 1.0, 2.5, 4.2]))
def test_render_stats_equals_reference(seed, kind, P, C, mask_kind, clip, thin):
    mask = _mask(seed, mask_kind)
    caps = _capsule_batch(seed, kind, P, C)
    frame = lk.prepare_frame(mask, clip, thin)
    np.testing.assert_array_equal(frame.thin, reference_thin(mask, thin))
    check_stats(lk.render_stats(caps, frame), caps, mask, reference_dt(mask, clip), frame.thin)


def test_kept_capsules_do_not_leak_between_particles():
    # a batch of particles that share most capsules equals the particles scored one at a time
    rng = np.random.default_rng(5)
    mask = _blob_mask(rng)
    frame = lk.prepare_frame(mask, 8.0)
    base = _random_caps(rng, 1, True)[0]
    caps = np.repeat(base[None], 30, axis=0)
    for p in range(1, 30):
        c, m = p % 11, p % 5  # one number of one capsule changes: each of the five in turn
        caps[p, c, m] += 1.5 if p % 2 else -0.75
    together = lk.render_stats(caps, frame)
    alone = np.concatenate([lk.render_stats(caps[p:p + 1], frame) for p in range(30)])
    np.testing.assert_array_equal(together, alone)
    check_stats(together, caps, mask, reference_dt(mask, 8.0))


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), kind=st.sampled_from(["grid", "integer", "free", "huge", "far"]),
       P=st.integers(2, 24), C=st.integers(1, 11),
       mask_kind=st.sampled_from(["blobs", "noise", "border", "empty", "full"]))
def test_batch_equals_each_particle_alone(seed, kind, P, C, mask_kind):
    # the kernel draws a particle whole, or only the rows that changed since the last one, or takes
    # the last one's figures: bit for bit the same as the particle drawn alone
    frame = lk.prepare_frame(_mask(seed, mask_kind), 8.0, 2.5)
    caps = _capsule_batch(seed, kind, P, C)
    together = lk.render_stats(caps, frame)
    alone = np.concatenate([lk.render_stats(caps[p:p + 1], frame) for p in range(P)])
    np.testing.assert_array_equal(together, alone)


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), joints=st.lists(st.sampled_from(sorted(POSE)), min_size=1, max_size=3),
       steps=st.integers(2, 30), span=st.floats(0.01, 1.5), jump=st.floats(0.0, 0.3),
       clip=st.sampled_from([8.0, 2.5, 11.3]))
def test_a_moving_limb_is_drawn_as_its_particles_alone(seed, joints, steps, span, jump, clip):
    # the local search's batches: a body whose limbs move a little from particle to particle (the
    # rows that changed are drawn again), now and then moved whole or out of the box (drawn whole,
    # in a new box), against the reference pixels and against each particle alone
    rng = np.random.default_rng(seed)
    a = {j: np.full(steps, POSE[j]) for j in POSE}
    for j in joints:
        a[j] = a[j] + rng.uniform(-span, span, steps)
    tx = 90.0 + np.where(rng.random(steps) < jump, rng.normal(0, 40, steps), 0.0)
    ty = 75.0 + np.where(rng.random(steps) < jump, rng.normal(0, 30, steps), 0.0)
    caps = _body(a, tx, ty)
    mask = lk.rasterize(_body(POSE, 92.0, 74.0)[0], (H, W)) | _blob_mask(rng)
    frame = lk.prepare_frame(mask, clip, 3.5)  # (the body's limbs are thin parts)
    assert frame.thin_area > 0
    together = lk.render_stats(caps, frame)
    alone = np.concatenate([lk.render_stats(caps[p:p + 1], frame) for p in range(steps)])
    np.testing.assert_array_equal(together, alone)
    check_stats(together, caps, mask, reference_dt(mask, clip), frame.thin)


def test_rows_and_words_next_to_the_redrawn_ones_are_counted_again():
    # directed cases the random batches seldom reach: a disc moving just above and just below a bar
    # (the bar's edge row is the row next to the redrawn ones: its outline changes), an arm reaching
    # into the next 64-pixel word and back, either way, and a particle without rows in between
    mask = np.zeros((80, 130), bool)
    mask[15:30, 20:50] = True
    mask[40:60, 60:75] = True
    mask[32:35, 20:110] = True  # a thin bar (rows 32-34) across both words
    frame = lk.prepare_frame(mask, 8.0, 2.0)
    assert frame.thin[32:35, 20:110].any() and not frame.thin[18:28, 23:47].any()
    batches = []
    for y in (14.0, 26.0, 20.0):
        bar, trunk = [10, 20, 60, 20, 3], [80, 20, 80, 70, 2]
        batches.append([[bar, trunk, [x, y, x, y, 2.5]] for x in (35.0, 35.4, 36.3, 37.5, 36.0, 61.5, 64.2)])
    for x0, ends in ((30, (100.0, 50.0, 55.0, 99.0, 20.0, 127.0)), (80, (10.0, 70.0, 75.0, 12.0, 90.0, 63.5))):
        batches.append([[[x0, 10, x0, 75, 3], [x0, 40, xe, 41, 2], [x0, 8, x0, 8, 3]] for xe in ends])
    nothing = [[0.5, 0.5, 0.5, 0.5, 0.0], [0.5, 0.5, 0.5, 0.5, 0.0], [0.5, 0.5, 0.5, 0.5, 0.0]]
    batches.append([batches[-1][0], nothing, batches[-1][1], batches[-1][2], nothing, batches[-1][2]])
    for caps in map(np.array, batches):
        together = lk.render_stats(caps, frame)
        alone = np.concatenate([lk.render_stats(caps[p:p + 1], frame) for p in range(len(caps))])
        np.testing.assert_array_equal(together, alone)
        check_stats(together, caps, mask, reference_dt(mask, 8.0), frame.thin)


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), mask_kind=st.sampled_from(["blobs", "noise", "border", "empty", "full"]),
       clip=st.floats(0.3, 12.0), shape=st.sampled_from([(H, W), (37, 64), (20, 130), (1, 1), (5, 200)]))
def test_prepare_frame_equals_reference(seed, mask_kind, clip, shape):
    mask = _mask(seed, mask_kind)
    mask = np.ascontiguousarray(np.resize(mask, shape)) if shape != (H, W) else mask
    f = lk.prepare_frame(mask, clip)
    np.testing.assert_array_equal(f.dt, reference_dt(mask, clip))
    nw = -(-shape[1] // 64)
    bits = np.unpackbits(f.fg_bits.view(np.uint8), axis=1, bitorder="little")
    assert f.fg_bits.shape == (shape[0], nw) and f.valid_bits.shape == (1, nw)
    np.testing.assert_array_equal(bits[:, :shape[1]], mask)
    assert not bits[:, shape[1]:].any()
    valid = np.unpackbits(f.valid_bits.view(np.uint8), axis=1, bitorder="little")[0]
    assert valid[:shape[1]].all() and not valid[shape[1]:].any()
    np.testing.assert_array_equal(f.fg_cols, f.fg_bits.T)
    assert f.fg_area == int(mask.sum())


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), fg_area=st.sampled_from([0, 1, 537, 4000]),
       beta=st.floats(0, 50), w=st.tuples(st.floats(0, 2), st.floats(0, 2), st.floats(0, 2)),
       clip=st.floats(0.1, 20), w_thin=st.sampled_from([0.0, 0.5, 3.0]))
def test_log_likelihood_from_stats_equals_numpy(seed, fg_area, beta, w, clip, w_thin):
    rng = np.random.default_rng(seed)
    area = rng.integers(0, 3000, 40).astype(float)
    inter = np.minimum(area, rng.integers(0, 3000, 40))
    nout = np.where(rng.random(40) < 0.2, 0, rng.integers(0, 500, 40)).astype(float)
    thin_area = int(rng.integers(0, fg_area + 1))
    inter_thin = np.minimum(inter, rng.integers(0, thin_area + 1, 40))
    stats = np.stack([area, inter, nout, nout * rng.uniform(0, clip, 40), inter_thin], axis=1)
    params = lk.LikelihoodParams(beta=beta, w_bg=w[0], w_fg=w[1], w_edge=w[2], edge_clip=clip, w_thin=w_thin)
    np.testing.assert_array_equal(lk.log_likelihood_from_stats(stats, fg_area, params, thin_area),
                                  reference_log_likelihood(stats, fg_area, params, thin_area))
    np.testing.assert_array_equal(lk.log_likelihood_from_stats(stats[3:4], fg_area, params, thin_area),
                                  reference_log_likelihood(stats[3:4], fg_area, params, thin_area))
    if w_thin == 0:  # the term off: the three-term sum, bit for bit, whatever the thin parts
        area_, inter_, nout_, sout_ = stats[:, :4].T
        three = -beta * (w[0] * ((area_ - inter_) / np.maximum(area_, 1.0))
                         + w[1] * ((fg_area - inter_) / max(float(fg_area), 1.0))
                         + w[2] * np.where(nout_ > 0, sout_ / np.maximum(nout_, 1.0), clip) / clip)
        np.testing.assert_array_equal(lk.log_likelihood_from_stats(stats, fg_area, params, thin_area), three)


def test_frame_without_word_columns_builds_them():
    f = lk.prepare_frame(_blob_mask(np.random.default_rng(1)) | _arm_mask(), 5.0, 3.0)
    assert f.thin_area > 0
    g = lk.Frame(f.mask, f.dt, f.fg_bits, f.valid_bits, f.fg_area, thin=f.thin)
    np.testing.assert_array_equal(g.fg_cols, f.fg_cols)
    np.testing.assert_array_equal(g.thin_cols, f.thin_cols)
    assert g.thin_area == f.thin_area
    caps = _random_caps(np.random.default_rng(2), 10, False)
    np.testing.assert_array_equal(lk.render_stats(caps, g), lk.render_stats(caps, f))
    bare = lk.Frame(f.mask, f.dt, f.fg_bits, f.valid_bits, f.fg_area)  # no thin parts given: none
    assert bare.thin_area == 0 and not lk.render_stats(caps, bare)[:, 4].any()


def test_thin_statistics_scored_without_their_area_are_refused():
    f = lk.prepare_frame(_arm_mask(), 8.0, 4.0)
    st = lk.render_stats(np.array([[[96.0, 21.5, 149.0, 21.5, 1.9]]]), f)
    assert st[0, 4] > 0
    with pytest.raises(ValueError, match="thin_area"):
        lk.log_likelihood_from_stats(st, f.fg_area, lk.LikelihoodParams(w_thin=1.0))
    lk.log_likelihood_from_stats(st, f.fg_area, lk.LikelihoodParams(w_thin=0.0))  # the term off: nothing to miss
