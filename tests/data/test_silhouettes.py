"""fqhma.data.silhouettes: mask files, IoU, background subtraction (moving and stationary people, shadows,
illumination, noise), background repair from donors; the real Weizmann masks as ground truth."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fqhma.data.silhouettes import (ECC_MIN_SIDE, SubtractionParams, _fill_small_holes, extract_silhouettes, iou,
                                    median_background, motion_span, never_free_fraction, person_cover,
                                    register_background, repair_background, segment)
from fqhma.io import load_masks, save_masks
from tests._scenes import render

P = SubtractionParams()


# -- files ---------------------------------------------------------------------------------------------

@settings(max_examples=25, deadline=None)
@given(t=st.integers(1, 4), h=st.integers(1, 9), w=st.integers(1, 21), seed=st.integers(0, 99))
def test_masks_round_trip(tmp_path_factory, t, h, w, seed):
    m = np.random.default_rng(seed).random((t, h, w)) < 0.5
    p = tmp_path_factory.mktemp("m") / "a.npz"
    save_masks(p, m)
    with np.load(p) as z:  # the documented layout: packbits along W plus shape
        assert tuple(z["shape"]) == (t, h, w)
        assert np.array_equal(z["masks"], np.packbits(m, axis=-1))
    back = load_masks(p)
    assert back.dtype == bool and np.array_equal(back, m)


def test_load_masks_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="gone.npz"):
        load_masks(tmp_path / "gone.npz")
    bad = tmp_path / "garbage.npz"
    bad.write_bytes(b"PK\x03\x04 not really a zip")
    with pytest.raises(ValueError, match="garbage.npz: unreadable"):
        load_masks(bad)
    other = tmp_path / "other.npz"
    np.savez(other, x=np.zeros(3))
    with pytest.raises(ValueError, match="other.npz: not a silhouette file"):
        load_masks(other)
    wrong = tmp_path / "wrong.npz"
    np.savez(wrong, masks=np.zeros((2, 4, 3), np.uint8), shape=np.array([2, 4, 40]))
    with pytest.raises(ValueError, match="wrong.npz: packed masks"):
        load_masks(wrong)
    with pytest.raises(ValueError, match="x.npz"):
        save_masks(tmp_path / "x.npz", np.zeros((4, 4), bool))


# -- IoU -------------------------------------------------------------------------------------------------

@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_iou_against_set_oracle(seed):
    rng = np.random.default_rng(seed)
    a, b = rng.random((3, 5, 6)) < 0.4, rng.random((3, 5, 6)) < 0.4
    v = iou(a, b)
    for k in range(3):
        sa = {tuple(x) for x in np.argwhere(a[k])}
        sb = {tuple(x) for x in np.argwhere(b[k])}
        want = len(sa & sb) / len(sa | sb) if sa | sb else 1.0
        assert v[k] == pytest.approx(want)
    assert np.allclose(v, iou(b, a))


def test_iou_edge_cases():
    z = np.zeros((2, 3, 3), bool)
    o = np.ones((2, 3, 3), bool)
    assert np.all(iou(z, z) == 1) and np.all(iou(o, o) == 1) and np.all(iou(z, o) == 0)
    with pytest.raises(ValueError, match="shapes differ"):
        iou(z, np.zeros((2, 3, 4), bool))


# -- pieces ---------------------------------------------------------------------------------------------

def test_fill_small_holes_keeps_large_loops():
    m = np.zeros((30, 30), bool)
    m[2:10, 2:10] = True
    m[5, 5] = False  # 1-px hole: filled
    m[12:28, 12:28] = True
    m[15:25, 15:25] = False  # 100-px loop: kept open
    out = _fill_small_holes(m, 50)
    assert out[5, 5] and not out[20, 20] and out.sum() == m.sum() + 1


def test_motion_span():
    m = np.zeros((3, 10, 100), bool)
    m[0, :, 10] = m[1, :, 40] = m[2, :, 60] = True
    assert motion_span(m) == pytest.approx(0.5)
    assert motion_span(np.zeros((4, 5, 5), bool)) == 0.0


def test_median_background_removes_a_passing_person():
    frames, masks = render("walk", t=40, seed=1)
    bg = median_background(frames)
    assert bg.shape == frames.shape[1:] and bg.dtype == np.float32
    from tests._scenes import background

    wall = background(96 + 8, 128 + 8, 0)[4:-4, 4:-4]  # the scene without anybody (noise-free)
    assert np.abs(bg - wall).mean() < 2.0  # the person covered every pixel in < half of the frames
    assert np.abs(median_background(frames, max_frames=5) - wall).mean() < 4.0


# -- segmentation ------------------------------------------------------------------------------------

def test_walking_person_with_shadow_and_noise():
    frames, truth = render("walk", t=30, seed=3, shadow=True)
    masks = segment(frames, median_background(frames), P)
    # (the scene's wall is grey to is_monochrome, its channels a constant offset apart: the grey
    # defaults, chosen where the ground's texture is under the noise, keep some of this grainy shadow)
    assert iou(masks, truth).mean() > 0.8
    # the cast shadow is not foreground
    no_shadow = segment(frames, median_background(frames), dataclasses.replace(P, shadow_chroma=0.0))
    assert (masks & ~truth).sum() < (no_shadow & ~truth).sum()


def test_only_the_largest_blob_is_kept_and_noise_is_dropped():
    frames, truth = render("walk", t=20, seed=4)
    frames[:, 5:8, 5:8] = 0  # a small distractor blob in every frame
    masks = segment(frames, median_background(frames[:, :, :, :]), P)
    assert not masks[:, 5:8, 5:8].any()
    assert iou(masks, truth).mean() > 0.85


def test_empty_scene_gives_empty_masks():
    frames, _ = render("walk", t=12, seed=6)
    bg = median_background(frames)
    still = np.repeat(np.clip(bg + 0.0, 0, 255).astype(np.uint8)[None], 5, 0)
    noisy = np.clip(still + np.random.default_rng(0).normal(0, 3, still.shape), 0, 255).astype(np.uint8)
    assert not segment(noisy, bg, P).any()


def test_illumination_change_is_not_foreground():
    frames, truth = render("walk", t=30, seed=7)
    bright = frames.copy()
    bright[15:] = np.clip(bright[15:].astype(np.float32) * 1.15, 0, 255).astype(np.uint8)
    with_gain = segment(bright, median_background(bright), P)
    without = segment(bright, median_background(bright), dataclasses.replace(P, illumination_window=0))
    assert iou(with_gain, truth).mean() > 0.8
    assert iou(with_gain, truth).mean() > iou(without, truth).mean()


def test_registration_recovers_shift_and_gain():
    a, _ = render("walk", t=25, seed=8)
    b, _ = render("walk", t=25, seed=9, shift=(2, -3), gain=1.1)
    ba, bb = median_background(a), median_background(b)
    _assert_registered(ba, bb, margin=8)  # (here 0.48 -> 0.94)
    assert register_background(ba, bb[:-1])[1] == -1.0


def _assert_registered(donor, target, margin):
    """``register_background(donor, target)`` succeeds and its warped donor matches the target far better
    than the donor does. ECC's own correlation follows the CPU's code path (the small images' fell from
    about 0.85 to 0.75 on another CPU), so the claim is made on the images: correlation with the target up
    by 0.2 at least, mean difference (``margin`` px in from the border) halved at least."""
    import cv2

    warped, cc = register_background(donor, target)
    assert cc > 0
    grey = [cv2.cvtColor(np.asarray(x, np.float32), cv2.COLOR_BGR2GRAY).ravel() for x in (donor, warped, target)]
    assert np.corrcoef(grey[1], grey[2])[0, 1] > np.corrcoef(grey[0], grey[2])[0, 1] + 0.2
    inner = (slice(margin, -margin), slice(margin, -margin))
    assert np.abs(warped[inner] - target[inner]).mean() < 0.5 * np.abs(donor[inner] - target[inner]).mean()


@pytest.mark.parametrize("scale, refine_fails", [(0.75, False), (0.5, False), (0.5, True)])
def test_registration_of_small_images(scale, refine_fails, monkeypatch):
    """Backgrounds brought down to 72 x 96 and 48 x 64 px (the recogniser at a small --height): a side's
    half would be under ECC_MIN_SIDE px, so both ECC passes run at full resolution, and the shift and gain
    are still recovered (at 48 x 64 the half-resolution pass, as before, does not). When the refinement
    does not converge, the first pass's warp stands."""
    import cv2

    if refine_fails:
        ecc, calls = cv2.findTransformECC, []

        def second_fails(*a, **k):
            calls.append(1)
            if len(calls) == 2:
                a[2][:] = 0.0  # (OpenCV changes the warp in place before it gives up)
                raise cv2.error("did not converge")
            return ecc(*a, **k)

        monkeypatch.setattr(cv2, "findTransformECC", second_fails)

    a, _ = render("walk", t=25, seed=8)
    b, _ = render("walk", t=25, seed=9, shift=(2, -3), gain=1.1)
    size = (round(a.shape[2] * scale), round(a.shape[1] * scale))
    ba, bb = (cv2.resize(median_background(v), size, interpolation=cv2.INTER_AREA) for v in (a, b))
    assert min(ba.shape[:2]) < 2 * ECC_MIN_SIDE
    _assert_registered(ba, bb, margin=6)  # (here 0.55 -> 0.93, mean difference 17.8 -> 3.1 grey levels)
    if refine_fails:
        assert len(calls) == 2


def test_stationary_person_needs_donors():
    """Torso never moves: it is part of its own median. Donor videos of the same (shifted, brighter)
    scene in which people cross repair the background; an unrelated scene is rejected."""
    frames, truth = render("stay", t=36, seed=10)
    own, _ = extract_silhouettes(frames, dataclasses.replace(P, inplace="off"))
    donors = [median_background(render("walk", t=30, seed=11 + i, shift=(i, -i), gain=1 + 0.05 * i)[0])
              for i in range(3)]
    fixed, info = extract_silhouettes(frames, P, donors=donors)
    assert info["donors_used"] == 3 and info["repaired_fraction"] > 0
    assert iou(fixed, truth).mean() > 0.8
    assert iou(fixed, truth).mean() > iou(own, truth).mean() + 0.2
    other = [median_background(render("walk", t=20, seed=12, bg_seed=99)[0])]  # another wall
    bg, repaired, info = repair_background(median_background(frames), other, P)
    assert info["donors_used"] == 0 and not repaired.any()


def test_stationary_person_from_its_own_video():
    """No donor: the in-place rule fires for a person who stays (much of his cover is never free) and
    not for one who crosses; the background re-estimated from the video alone recovers the torso."""
    frames, truth = render("jack", t=36, seed=10)
    median_only, _ = extract_silhouettes(frames, dataclasses.replace(P, inplace="off"))
    alone, info = extract_silhouettes(frames, P)
    assert info["in_place"] and info["never_free"] > P.inplace_never_free
    assert iou(alone, truth).mean() > max(0.6, iou(median_only, truth).mean() + 0.2)
    cut, _ = extract_silhouettes(frames, dataclasses.replace(P, inplace_refine="grabcut"))
    assert iou(cut, truth).mean() > 0.8  # (this scene's plain colours: 0.72 -> 0.87)
    walk, wtruth = render("walk", t=30, seed=3)
    m, winfo = extract_silhouettes(walk, P)
    assert not winfo["in_place"] and winfo["never_free"] < P.inplace_never_free
    off, _ = extract_silhouettes(walk, dataclasses.replace(P, inplace="off"))
    assert np.array_equal(m, off)  # a crossing person's silhouettes are today's


def test_person_cover_and_never_free_oracle():
    """The cover is the blobs' joint box grown and unioned over the window; the never-free share
    counts covered pixels free in fewer than min_free frames (brute force)."""
    weak = np.zeros((5, 20, 30), bool)
    weak[2, 5:10, 8:12] = True  # one blob in frame 2
    weak[2, 12:14, 20:22] = True  # 4 px: under min_blob, ignored
    p = dataclasses.replace(P, inplace_min_blob=10, inplace_grow=1, inplace_window=1, open_radius=0)
    cover = person_cover(weak, p)
    box = np.zeros((20, 30), bool)
    box[4:11, 7:13] = True
    for t in range(5):
        assert np.array_equal(cover[t], box if t in (1, 2, 3) else np.zeros_like(box))
    for mf in (1, 2, 3):
        free = (~cover).sum(0)
        want = (free[cover.any(0)] < mf).mean()
        assert never_free_fraction(cover, mf) == pytest.approx(want)
    assert never_free_fraction(np.zeros((3, 4, 4), bool)) == 0.0


def test_soft_shadow_on_a_plain_wall():
    """A soft (blurred) shadow on an untextured wall: the texture test cannot tell it, the plain-wall
    rule removes it (and, the scene being grey, the uniform ratio); a person in uniform grey clothes on
    the same wall stays."""
    import cv2

    h, w, t = 60, 80, 6
    bg = np.full((h, w, 3), 170.0, np.float32)
    rng = np.random.default_rng(0)
    frames = np.empty((t, h, w, 3), np.uint8)
    truth = np.zeros((t, h, w), bool)
    for k in range(t):
        shade = np.zeros((h, w), np.float32)
        shade[15:50, 40 + k:65 + k] = 1.0
        shade = cv2.GaussianBlur(shade, (0, 0), 4.0)
        img = bg * (1 - 0.3 * shade)[..., None]
        img[10:50, 20 + k:30 + k] = (90, 90, 90)  # the person: flat grey, sharp edges
        truth[k, 10:50, 20 + k:30 + k] = True
        frames[k] = np.clip(img + rng.normal(0, 1.0, img.shape), 0, 255).astype(np.uint8)
    off = segment(frames, bg, dataclasses.replace(P, shadow_flat=0.0, shadow_uniform_grey=0.0))
    for on in (segment(frames, bg, P), segment(frames, bg, dataclasses.replace(P, shadow_uniform_grey=0.0)),
               segment(frames, bg, dataclasses.replace(P, shadow_flat=0.0))):
        assert iou(on, truth).mean() > 0.85
        assert iou(on, truth).mean() > iou(off, truth).mean() + 0.2


def test_monochrome_video_takes_the_grey_texture_threshold():
    """A darkened patch whose 7x7 texture correlates with the ground's by about 0.4: a shadow under the
    colour threshold (0.15), foreground under the grey one (0.7); which one applies depends only on
    whether the background's channels are equal (is_monochrome)."""
    import cv2

    from fqhma.data.silhouettes import foreground_evidence, is_monochrome, patch_texture

    rng = np.random.default_rng(0)
    h, w = 40, 50
    ground = cv2.GaussianBlur(rng.normal(150, 25, (h, w)).astype(np.float32), (0, 0), 1.0)
    noise = cv2.GaussianBlur(rng.normal(0, 25, (h, w)).astype(np.float32), (0, 0), 1.0)
    frame = ground.copy()
    frame[10:30, 15:35] = 0.6 * (ground[10:30, 15:35] + 2.0 * noise[10:30, 15:35])
    for colour in (False, True):
        bg = np.repeat(ground[..., None], 3, axis=2)
        fr = np.repeat(frame[..., None], 3, axis=2)
        if colour:  # the same scene in colour: each pixel's channels scaled by its own tint (frame and
            # background alike, so that the darkened patch passes the colour test)
            u = cv2.GaussianBlur(rng.uniform(0, 1, (h, w, 2)).astype(np.float32), (0, 0), 3.0)
            tint = np.dstack([np.ones((h, w), np.float32), 0.4 + u[..., 0], 0.3 + u[..., 1]])
            bg, fr = bg * tint, fr * tint
        bg, fr = bg.astype(np.float32), np.clip(fr, 0, 255).astype(np.uint8)[None]
        assert is_monochrome(bg) is not colour
        assert is_monochrome(bg + (0.0, 1.5, -2.0)) is not colour  # (a codec's chroma offset)
        tex = patch_texture(fr, bg)[0][0, 13:27, 18:32]
        assert 0.2 < float(np.median(tex)) < 0.6
        patch = np.s_[0, 13:27, 18:32]
        low = dataclasses.replace(P, shadow_flat=0.0, shadow_texture=0.15, shadow_texture_grey=0.7)
        weak = foreground_evidence(fr, bg, low)[0]
        swapped = dataclasses.replace(low, shadow_texture=0.7, shadow_texture_grey=0.15)
        weak_swapped = foreground_evidence(fr, bg, swapped)[0]
        fg, fg_swapped = weak[patch].mean(), weak_swapped[patch].mean()
        if colour:
            assert fg < 0.3 < 0.7 < fg_swapped  # colour: shadow_texture rules
        else:
            assert fg_swapped < 0.3 < 0.7 < fg  # grey: shadow_texture_grey rules


def test_a_uniform_ratio_marks_a_grey_shadow_where_noise_hides_the_texture():
    """Monochrome: a soft shadow (the ground times 0.8) on a ground whose texture is under the noise is a
    shadow by its uniform ratio, not by the texture test; a grey person at the same mean ratio, whose grey
    level does not follow the ground's, is not; in colour the key changes nothing. ``uniform_ratio``
    against a brute-force std over each 5x5 patch."""
    import cv2

    from fqhma.data.silhouettes import UNIFORM_WINDOW, foreground_evidence, uniform_ratio

    rng = np.random.default_rng(2)
    h, w = 50, 80
    ground = 150 + cv2.GaussianBlur(rng.normal(0, 1.5, (h, w)).astype(np.float32), (0, 0), 1.0)
    frame = ground + rng.normal(0, 0.6, (h, w)).astype(np.float32)
    shadow, person = np.s_[10:40, 5:35], np.s_[10:40, 45:75]
    frame[shadow] *= 0.8
    frame[person] = 110 + 20 * (np.indices((30, 30)).sum(0) % 2)  # a fine check: ratio 0.8 +- 0.07
    bg = np.repeat(ground[..., None], 3, axis=2)
    fr = np.clip(np.repeat(frame[..., None], 3, axis=2), 0, 255).round().astype(np.uint8)[None]
    base = dataclasses.replace(P, shadow_flat=0.0, illumination_window=0, low=10.0, high=15.0)
    on = foreground_evidence(fr, bg, base)[0][0]
    off = foreground_evidence(fr, bg, dataclasses.replace(base, shadow_uniform_grey=0.0))[0][0]
    core = lambda sl: np.s_[sl[0].start + 3:sl[0].stop - 3, sl[1].start + 3:sl[1].stop - 3]  # noqa: E731
    assert off[core(shadow)].mean() > 0.9 and on[core(shadow)].mean() < 0.05
    assert on[core(person)].mean() > 0.95 and off[core(person)].mean() > 0.95
    u = cv2.GaussianBlur(rng.uniform(0, 1, (h, w, 2)).astype(np.float32), (0, 0), 3.0)  # a tint per pixel
    tint = np.dstack([np.ones((h, w), np.float32), 0.4 + u[..., 0], 0.3 + u[..., 1]])
    colour = [foreground_evidence(np.clip(fr * tint, 0, 255).astype(np.uint8), (bg * tint).astype(np.float32),
                                  dataclasses.replace(base, shadow_uniform_grey=v))[0] for v in (0.0, 0.06)]
    assert np.array_equal(*colour)
    got = uniform_ratio(fr, bg, 0.02, 0.7, 0.95)[0]
    r = np.pad(fr[0, ..., 0].astype(np.float64) / np.maximum(ground.astype(np.float32), 1.0), 2, mode="reflect")
    k = UNIFORM_WINDOW
    sd = np.array([[r[i:i + k, j:j + k].std() for j in range(w)] for i in range(h)])
    ratio = r[2:-2, 2:-2]
    want = (sd < 0.02) & (ratio > 0.7) & (ratio < 0.95)
    close = np.abs(sd - 0.02) > 1e-4  # (float32 box sums against float64)
    assert np.array_equal(got[close], want[close]) and 0 < want.sum() < want.size


def _body_and_streak(t=5, h=80, w=420, streak=120):
    """Frames (T, H, W) bool: a standing body 60 px tall (a trunk 16 px wide, thighs 6 px wide, shanks 3
    px wide, an upper arm 6 px thick held out level and a forearm 3 px thick beyond it) with a streak 3 px
    thick going ``streak`` px left and up from the feet at 15 degrees, a low sun's shadow."""
    m = np.zeros((t, h, w), bool)
    m[:, 10:20, 146:154] = True        # head
    m[:, 20:45, 142:158] = True        # trunk
    m[:, 45:57, 143:149] = m[:, 45:57, 151:157] = True  # thighs
    m[:, 57:70, 145:148] = m[:, 57:70, 152:155] = True  # shanks
    m[:, 22:28, 158:168] = True        # upper arm
    m[:, 23:26, 168:185] = True        # forearm
    for x in range(145 - int(streak * np.cos(np.pi / 12)), 145):  # 3 px tall in every column
        y = int(round(68 - (145 - x) * np.tan(np.pi / 12)))
        m[:, y - 1:y + 2, x] = True
    return m


def test_limb_reach_cuts_a_long_shadow_and_keeps_the_limbs():
    """A streak from the feet is cut where it is ``reach`` body heights (Euclidean) from the core
    (trunk and thighs: the opening by a disc of CORE_RADIUS body heights); the shanks and the forearm,
    thinner than the disc, are outside the core and within reach, and stay whole, as does the head; a
    frame with no core (only a thin streak) is left as it is; reach 0 changes nothing. Distances
    against scipy's exact EDT from a core opened by scipy."""
    from scipy import ndimage

    from fqhma.data.silhouettes import CORE_RADIUS, box_heights, limb_reach

    m = _body_and_streak()
    m[4] = False
    m[4, 66:70, 20:143] = True         # the shadow alone, its person gone
    assert np.array_equal(limb_reach(m, 0.0), m)
    h = box_heights(m)
    assert np.allclose(h, 60)          # (frame 4's own 4 px is outvoted in the median)
    got = limb_reach(m, 0.5)
    body = _body_and_streak(streak=0)[0]
    assert np.all(got[0][body]) and np.array_equal(got[4], m[4])
    r = int(round(CORE_RADIUS * 60))
    yy, xx = np.mgrid[-r:r + 1, -r:r + 1]
    core = ndimage.binary_opening(m[0], yy ** 2 + xx ** 2 <= r * r)
    assert not core[60:64, 143:157].any() and not core[23:26, 170:185].any()  # shanks, forearm: not core
    dist = ndimage.distance_transform_edt(~core)
    streak = m[0] & ~body
    far, near = streak & (dist > 0.5 * 60 + 1.5), streak & (dist < 0.5 * 60 - 1.5)
    assert far.sum() > 50 and near.any() and not got[0][far].any() and got[0][near].all()
    assert np.array_equal(got[0], got[1])


def test_extraction_applies_the_limb_reach():
    """``extract.reach`` cuts a dark streak from a walking body's feet in the extracted silhouettes
    (0: kept)."""
    T = 9
    fig = _body_and_streak(T, streak=60)
    fig = np.stack([np.roll(f, 25 * t, axis=1) for t, f in enumerate(fig)])  # walking right
    rng = np.random.default_rng(0)
    frames = np.where(fig[..., None], 30, 160 + rng.normal(0, 2, fig.shape + (3,))).clip(0, 255).astype(np.uint8)
    kept = extract_silhouettes(frames, dataclasses.replace(P, reach=0.0))[0]
    cut = extract_silhouettes(frames, dataclasses.replace(P, reach=0.5))[0]
    body = np.stack([np.roll(f, 25 * t, axis=1) for t, f in enumerate(_body_and_streak(T, streak=0))])
    assert iou(kept, fig).min() > 0.9 and (cut & body).sum() > 0.95 * body.sum()
    assert (cut <= kept).all() and ((kept & ~cut).sum((1, 2)) > 40).all()


def test_box_heights_skip_bodies_cut_at_the_top_or_bottom():
    """Box heights, median over +-HEIGHT_WINDOW frames, of silhouettes clear of the top and bottom rows;
    none clear: 0."""
    from fqhma.data.silhouettes import HEIGHT_WINDOW, box_heights

    T = 3 * HEIGHT_WINDOW
    m = np.zeros((T, 100, 40), bool)
    for t in range(T):
        m[t, 10:10 + 20 + t, 5:10] = True  # 20 + t px tall
    m[0, 0:50, 20:25] = True               # frame 0 touches the top: not counted
    got = box_heights(m)
    for t in (0, 1, T // 2, T - 1):
        near = [u for u in range(1, T) if abs(u - t) <= HEIGHT_WINDOW]
        assert got[t] == np.median([20 + u for u in near])
    assert not box_heights(np.ones((2, 5, 5), bool)).any()
    far = np.zeros((3 * HEIGHT_WINDOW, 100, 40), bool)
    far[0, 10:30, 5:10] = far[-1, 10:50, 5:10] = True  # only the first and the last frames counted
    got = box_heights(far)
    assert got[1] == 20 and got[-2] == 40 and got[len(far) // 2] in (20, 40)


def test_uniform_ratio_is_divided_by_the_illumination_gain():
    """A shadow at 0.8 of the ground under light 1.2 times brighter has a raw ratio of 0.96, out of
    (0.7, 0.95); divided by the gain it is 0.8 again, in the range; the spread is the raw ratio's."""
    from fqhma.data.silhouettes import uniform_ratio

    rng = np.random.default_rng(3)
    ground = 150 + rng.normal(0, 1.0, (30, 40)).astype(np.float32)
    frame = np.clip(ground * 1.2 * 0.8, 0, 255).round().astype(np.uint8)
    bg = np.repeat(ground[..., None], 3, axis=2)
    fr = np.repeat(frame[..., None], 3, axis=2)[None]
    raw = uniform_ratio(fr, bg, 0.06, 0.7, 0.95)[0]
    gained = uniform_ratio(fr, bg, 0.06, 0.7, 0.95, np.full((1, 30, 40), 1.2, np.float32))[0]
    assert not raw.any() and gained.all()


def test_grey_converts_as_opencv_and_passes_grey_images():
    """uint8 BGR frames: cv2's own uint8 conversion (whole grey levels), frame by frame for a video;
    float images: cv2's float32 conversion; grey images pass unchanged."""
    import cv2

    from fqhma.data.silhouettes import grey

    rng = np.random.default_rng(4)
    video = rng.integers(0, 256, (3, 6, 7, 3), dtype=np.uint8)
    got = grey(video)
    assert got.dtype == np.uint8 and np.array_equal(got, np.stack([cv2.cvtColor(f, cv2.COLOR_BGR2GRAY) for f in video]))
    bg = rng.uniform(0, 255, (6, 7, 3))
    assert np.allclose(grey(bg), cv2.cvtColor(bg.astype(np.float32), cv2.COLOR_BGR2GRAY)) and grey(bg).dtype == np.float32
    assert grey(got) is got


def test_params_validation():
    SubtractionParams()
    for bad, key in [(dict(low=0), "low"), (dict(high=1.0), "high"), (dict(illumination_window=4), "illumination_window"),
                     (dict(shadow_min=0.99), "shadow_max"), (dict(inplace="sometimes"), "inplace"),
                     (dict(inplace_never_free=1.5), "inplace_never_free"), (dict(inplace_refine="snake"), "inplace_refine"),
                     (dict(shadow_flat=0.1), "shadow_flat"), (dict(inplace_min_free=0), "inplace_min_free"),
                     (dict(shadow_uniform_min=0.96), "shadow_uniform_max"), (dict(reach=-0.1), "reach")]:
        with pytest.raises(ValueError, match=f"extract.{key}"):
            SubtractionParams(**bad)


# -- real data ------------------------------------------------------------------------------------------

def test_real_weizmann_against_official_masks(weizmann_dir):
    from fqhma.data.datasets import load_weizmann_masks
    from fqhma.data.video import read_video

    names = ["ido_walk", "daria_run", "eli_jack"]
    truth = load_weizmann_masks(weizmann_dir / "classification_masks.mat", keys=set(names))
    frames = {n: read_video(weizmann_dir / "videos" / f"{n}.avi") for n in names}
    m, _ = extract_silhouettes(frames["ido_walk"], P)
    assert iou(m, truth["ido_walk"]).mean() > 0.85
    donors = [median_background(frames[n]) for n in ("ido_walk", "daria_run")]
    own, _ = extract_silhouettes(frames["eli_jack"], P)
    fixed, info = extract_silhouettes(frames["eli_jack"], P, donors=donors)
    assert info["donors_used"] == 2
    median_only, _ = extract_silhouettes(frames["eli_jack"], dataclasses.replace(P, inplace="off"))
    assert iou(fixed, truth["eli_jack"]).mean() > max(0.75, iou(median_only, truth["eli_jack"]).mean() + 0.1)
    # from its own video alone (issue 22): the in-place background, the torso back (0.795; with
    # GrabCut in the uncertain area 0.844)
    assert iou(own, truth["eli_jack"]).mean() > 0.75
    cut, _ = extract_silhouettes(frames["eli_jack"], dataclasses.replace(P, inplace_refine="grabcut"))
    assert iou(cut, truth["eli_jack"]).mean() > 0.8
