"""Foreground silhouettes for a static camera (Sec. III-A: the tracker's observation is the silhouette).

Pipeline per video (all images uint8 BGR, distances in grey levels of the 0..255 scale):

1. **Background**: the per-pixel temporal median of the frames. A person who stays in place (jack,
   wave, bend) is part of that median; when other videos of the same scene are at hand (*donors*,
   videos whose person crosses the field), each donor's median is registered onto this video's median
   (ECC affine, then a per-channel gain/offset), and the pixels where the blurred medians disagree by
   more than ``repair_threshold`` are the contaminated ones: they are filled in from the surrounding
   background (``cv2.inpaint``). See :func:`repair_background`.
2. **Foreground**: colour distance ``d = ||I - gB||_2`` to the background rescaled by a slowly varying
   illumination gain ``g`` (auto exposure, lights), with hysteresis (pixels above ``low`` kept when
   connected to pixels above ``high``), minus cast shadows (Horprasert et al.: brightness ratio
   ``a = <I,B>/<B,B>`` in ``(shadow_min, shadow_max)``, colour distortion ``||I - aB|| < shadow_chroma``,
   and the ground's texture preserved: local correlation with the background >= ``shadow_texture``,
   or ``shadow_texture_grey`` in grey-level videos such as KTH, where the colour test says nothing;
   there a patch whose ratio to the background is uniform is a shadow too, :func:`uniform_ratio`).
3. **Clean-up**: morphological opening (noise) and closing (gaps), holes up to ``max_hole`` px filled
   (not the loop between raised arms and the head), and the largest blob containing a strong pixel
   kept; a blob under ``min_area`` px means no person (empty mask).

Also: :func:`iou` per frame, and the mask file format of docs/architecture.md
(:func:`save_masks` / :func:`load_masks`).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import ClassVar

import numba
import numpy as np

from fqhma.config import (BOOLEAN, Spec, check_fields, from_config, integer, invalid, is_int, number, one_of,
                          param)


# ---------------------------------------------------------------------------------------------------
# Overlap


def iou(a, b) -> np.ndarray:
    """Per-frame intersection over union of bool masks (T, H, W) (or one (H, W) -> scalar array).

    Two empty masks agree perfectly (IoU 1).
    """
    a, b = np.asarray(a, bool), np.asarray(b, bool)
    if a.shape != b.shape:
        raise ValueError(f"iou: shapes differ {a.shape} vs {b.shape}")
    axes = (-2, -1)
    inter = (a & b).sum(axes)
    union = (a | b).sum(axes)
    return np.where(union > 0, inter / np.maximum(union, 1), 1.0)


# ---------------------------------------------------------------------------------------------------
# Parameters


#: Values of ``extract.inplace`` (see :func:`inplace_background`) and ``extract.inplace_refine``
#: (:func:`refine_uncertain`).
INPLACE_MODES = ("auto", "always", "off")
REFINES = ("grabcut", "none")


@dataclass(frozen=True)
class SubtractionParams:
    """Background subtraction parameters, the ``extract.*`` keys (distances in grey levels of 0..255,
    areas in pixels; meanings in conf/extract/default.yaml)."""

    GROUP: ClassVar[str] = "extract"

    low: float = param(18.0, number(0, lo_open=True, unit="grey levels"))
    high: float = param(30.0, number(0, lo_open=True, unit="grey levels, >= low"))
    shadow_min: float = param(0.3, number(0, 1.5, lo_open=True))
    shadow_max: float = param(0.97, number(0, 1.5, lo_open=True))
    shadow_chroma: float = param(4.0, number(0, unit="grey levels"))
    shadow_texture: float = param(0.15, number(-1, 1, hi_open=True))
    #: the same threshold in monochrome video (:func:`is_monochrome`), where the colour test says
    #: nothing and a grey person's own texture can pass for the ground's
    shadow_texture_grey: float = param(0.7, number(-1, 1, hi_open=True))
    #: monochrome video: a patch whose ratio to the background is as uniform as this (its std over 5x5 px;
    #: 0 = off), within (shadow_uniform_min, shadow_uniform_max), is a shadow too: a shadow scales the
    #: ground whatever its texture, so where noise hides the texture the ratio stays flat
    shadow_uniform_grey: float = param(0.06, number(0))
    shadow_uniform_min: float = param(0.7, number(0, 1.5))
    shadow_uniform_max: float = param(0.95, number(0, 1.5))
    #: where the background is too plain for that test: a shadow's brightness ratio is at least this
    #: (a soft shadow on a plain wall or floor), in [shadow_min, shadow_max); 0 = off
    shadow_flat: float = param(0.5, number(0, 1.5))
    #: ... and the frame's 7x7 patch stays as plain: RMS detail below this
    shadow_flat_std: float = param(2.5, number(0, unit="grey levels"))
    #: ... or below this many times the frame's median detail (its sensor and codec noise: a noisy
    #: camera's plain wall is as plain as that); 0 = shadow_flat_std alone
    shadow_flat_noise: float = param(1.3, number(0))
    open_radius: int = param(1, integer(0, unit="px"))
    close_radius: int = param(2, integer(0, unit="px"))
    max_hole: int = param(50, integer(0, unit="px"))
    min_area: int = param(80, integer(1, unit="px"))
    #: a silhouette keeps what lies within this many body heights of its core (trunk and thighs): a
    #: limb reaches no farther, a long shadow on the ground does (:func:`limb_reach`); 0 = off
    reach: float = param(0.5, number(0, unit="body heights"))
    background_frames: int = param(300, integer(1, unit="frames"))
    illumination_window: int = param(51, Spec(lambda v: is_int(v) and (v == 0 or (v >= 3 and v % 2 == 1)),
                                              "0 (off) or an odd integer >= 3 (px)"))
    repair_threshold: float = param(60.0, number(0, lo_open=True, unit="grey levels"))
    repair_threshold_min: float = param(12.0, number(0, lo_open=True, unit="grey levels, <= repair_threshold"))
    repair_k: float = param(5.0, number(0, lo_open=True))
    repair_copy_residual: float = param(3.0, number(0, unit="grey levels"))
    repair_blur: float = param(2.5, number(0, unit="px"))
    repair_dilate: int = param(5, integer(0, unit="px"))
    repair_margin: float = param(30.0, number(0, unit="grey levels"))
    donors: int = param(5, integer(0))
    donor_min_cc: float = param(0.6, number(-1, 1))
    donor_min_span: float = param(0.3, number(0, 1, unit="of the width"))
    #: background of a person who stays in place, from the video alone, when no donor repaired it
    #: (:func:`inplace_background`): auto (when inplace_never_free says so) | always | off
    inplace: str = param("auto", one_of(INPLACE_MODES))
    #: auto: re-estimate when more than this share of the person's cover is free in fewer than
    #: inplace_min_free frames
    inplace_never_free: float = param(0.1, number(0, 1))
    inplace_min_free: int = param(3, integer(1, unit="frames"))  # a pixel free in fewer frames is inpainted
    inplace_min_blob: int = param(20, integer(1, unit="px"))     # first-pass blobs this large make up the cover
    inplace_grow: int = param(4, integer(0, unit="px"))          # the cover's boxes grow by this
    inplace_window: int = param(2, integer(0, unit="frames"))    # a frame's cover: its boxes over +- this many frames
    #: in the uncertain (inpainted) area and along the silhouette's edge there: grabcut (each frame's
    #: own colour models, :func:`refine_uncertain`) | none
    inplace_refine: str = param("none", one_of(REFINES))

    def __post_init__(self):
        check_fields(self)
        for key, ok, allowed in (("high", self.high >= self.low, f"a number >= low = {self.low:g}"),
                                 ("shadow_max", self.shadow_max > self.shadow_min,
                                  f"a number in (shadow_min = {self.shadow_min:g}, 1.5]"),
                                 ("shadow_uniform_max", self.shadow_uniform_max > self.shadow_uniform_min,
                                  f"a number in (shadow_uniform_min = {self.shadow_uniform_min:g}, 1.5]"),
                                 ("shadow_flat", self.shadow_flat == 0
                                  or self.shadow_min <= self.shadow_flat < self.shadow_max,
                                  f"0 (off) or a number in [shadow_min = {self.shadow_min:g}, "
                                  f"shadow_max = {self.shadow_max:g})"),
                                 ("repair_threshold_min", self.repair_threshold_min <= self.repair_threshold,
                                  f"a number in (0, repair_threshold = {self.repair_threshold:g}]")):
            if not ok:
                raise invalid(f"{self.GROUP}.{key}", getattr(self, key), allowed)

    def as_dict(self) -> dict:
        return asdict(self)


# ---------------------------------------------------------------------------------------------------
# Background


def _check_frames(frames) -> np.ndarray:
    frames = np.asarray(frames)
    if frames.dtype != np.uint8 or frames.ndim != 4 or frames.shape[3] != 3 or frames.shape[0] == 0:
        raise ValueError(f"frames must be uint8 (T, H, W, 3) with T >= 1, got {frames.dtype} {frames.shape}")
    return frames


def median_background(frames, max_frames: int = 300) -> np.ndarray:
    """Per-pixel temporal median of (at most ``max_frames`` evenly spaced) frames -> float32 (H, W, 3)."""
    frames = _check_frames(frames)
    idx = np.unique(np.linspace(0, len(frames) - 1, min(len(frames), max_frames)).round().astype(int))
    return np.median(frames[idx], axis=0).astype(np.float32)


def register_background(donor, target):
    """Register ``donor`` (H, W, 3) onto ``target``: identity when the grey images already agree
    (median difference < 2 grey levels), else ECC affine at half resolution refined at full resolution
    without the 15 % of pixels that disagree most (an image with a side under 2 x :data:`ECC_MIN_SIDE` px:
    both passes at full resolution with 3 px smoothing, and the first pass's warp stands when the second
    does not converge); then a least-squares gain and offset per channel over
    the better-agreeing 60 % of the pixels.

    Returns ``(warped float32 (H, W, 3), ecc correlation)``; correlation -1 when ECC fails.
    """
    donor = np.asarray(donor, np.float32)
    target = np.asarray(target, np.float32)
    if donor.shape != target.shape:
        return None, -1.0
    g_d, g_t = grey(donor), grey(target)
    h, w = target.shape[:2]
    warp = np.eye(2, 3, dtype=np.float32)
    if np.median(np.abs((g_d - g_d.mean()) - (g_t - g_t.mean()))) < 2.0:
        out, cc = donor.copy(), float(np.corrcoef(g_d.ravel(), g_t.ravel())[0, 1])  # same camera already
    else:
        out, cc = _ecc(donor, g_d, g_t, warp)
        if out is None:
            return None, -1.0
    diff = np.abs(out - target).sum(-1)
    ok = diff <= np.percentile(diff, 60)
    for c in range(3):  # photometric: cameras differ in exposure between recordings
        a = np.stack([out[..., c][ok], np.ones(int(ok.sum()), np.float32)], 1)
        gain, off = np.linalg.lstsq(a, target[..., c][ok], rcond=None)[0]
        out[..., c] = gain * out[..., c] + off
    return out, float(cc)


#: Least side (px) of the half-resolution image of :func:`_ecc`'s coarse pass; a smaller image is
#: registered at full resolution only.
ECC_MIN_SIDE = 48


def _ecc(donor, g_d, g_t, warp):
    """ECC affine registration of grey ``g_d`` onto ``g_t``; returns (warped donor, correlation)."""
    import cv2

    h, w = g_t.shape
    crit = cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT
    # coarse at half resolution (ECC costs per pixel and iteration), then refined at full resolution
    # without the 15 % of pixels that disagree most (the target's own person). A small image (the
    # recogniser at a small --height) has both passes at full resolution with the narrower smoothing (on
    # test scenes the half-resolution pass failed at 36 x 45 and 24 x 32 px, and 5 px smoothing at
    # 48 x 64), and its first pass's warp stands when the refinement does not converge
    # (findTransformECC changes the warp it is given, hence the copy)
    small = min(h, w) < 2 * ECC_MIN_SIDE
    try:
        if small:
            cc, warp = cv2.findTransformECC(g_t, g_d, warp, cv2.MOTION_AFFINE, (crit, 60, 1e-4), None, 3)
        else:
            half = (w // 2, h // 2)
            cc, warp = cv2.findTransformECC(cv2.resize(g_t, half, interpolation=cv2.INTER_AREA),
                                            cv2.resize(g_d, half, interpolation=cv2.INTER_AREA), warp,
                                            cv2.MOTION_AFFINE, (crit, 60, 1e-4), None, 3)
            warp[:, 2] *= 2.0
    except cv2.error:
        return None, -1.0
    try:
        cc, warp = cv2.findTransformECC(g_t, g_d, warp.copy(), cv2.MOTION_AFFINE, (crit, 25, 1e-4),
                                        _agreeing(g_d, g_t, warp), 3 if small else 5)
    except cv2.error:
        if not small:
            return None, -1.0
    out = cv2.warpAffine(donor, warp, (w, h), flags=cv2.INTER_LINEAR + cv2.WARP_INVERSE_MAP,
                         borderMode=cv2.BORDER_REPLICATE)
    return out, float(cc)


def _agreeing(g_d, g_t, warp) -> np.ndarray:
    """uint8 mask of the 85 % of pixels where ``g_d`` warped by ``warp`` agrees best with ``g_t``."""
    import cv2

    h, w = g_t.shape
    g_w = cv2.warpAffine(g_d, warp, (w, h), flags=cv2.INTER_LINEAR + cv2.WARP_INVERSE_MAP,
                         borderMode=cv2.BORDER_REPLICATE)
    res = cv2.GaussianBlur(np.abs(g_w - g_t), (0, 0), 2.0)
    return (res <= np.percentile(res, 85)).astype(np.uint8)


def repair_background(background, donors, params: SubtractionParams = SubtractionParams()):
    """Remove a stationary person from a median ``background`` with the help of donor backgrounds.

    Each donor is registered onto ``background`` (:func:`register_background`); those with ECC
    correlation >= ``donor_min_cc`` are combined by a per-pixel median (the reference). The residual
    ``dist`` between blurred background and blurred reference has a typical level ``r`` (its median:
    most pixels are not covered by the person); contaminated pixels are those with
    ``dist > clip(repair_k * r, repair_threshold_min, repair_threshold)``, opened by a 5x5 square (texture
    misregistration does not count) and dilated by ``repair_dilate``. They are copied from the reference
    when it matches well (``r <= repair_copy_residual``: same camera, e.g. a rendered scene), else
    inpainted from their surroundings (the background there stays uncertain).

    Returns ``(background float32 (H, W, 3), repaired bool (H, W), info)`` with info ``donors_used``,
    ``residual`` (r, grey levels), ``threshold`` and ``fill`` (``copy`` | ``inpaint`` | ``none``).
    """
    import cv2

    background = np.asarray(background, np.float32)
    warped = []
    for d in donors:
        w, cc = register_background(d, background)
        if w is not None and cc >= params.donor_min_cc:
            warped.append(w)
    info = {"donors_used": len(warped), "residual": float("nan"), "threshold": float("nan"), "fill": "none"}
    none = np.zeros(background.shape[:2], bool)
    if not warped:
        return background, none, info
    ref = np.median(np.stack(warped), axis=0)
    if params.repair_blur > 0:
        blur = lambda x: cv2.GaussianBlur(x, (0, 0), params.repair_blur)  # noqa: E731
    else:
        blur = lambda x: x  # noqa: E731
    dist = np.sqrt(((blur(ref) - blur(background)) ** 2).sum(-1))
    r = float(np.median(dist))
    thr = float(np.clip(params.repair_k * r, params.repair_threshold_min, params.repair_threshold))
    info.update(residual=r, threshold=thr)
    bad = cv2.morphologyEx((dist > thr).astype(np.uint8), cv2.MORPH_OPEN, np.ones((5, 5), np.uint8))
    if params.repair_dilate > 0:
        k = params.repair_dilate
        bad = cv2.dilate(bad, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * k + 1, 2 * k + 1)))
    if not bad.any():
        return background, none, info
    if r <= params.repair_copy_residual:
        info["fill"] = "copy"
        return np.where(bad[..., None] > 0, ref, background).astype(np.float32), bad.astype(bool), info
    info["fill"] = "inpaint"
    fixed = cv2.inpaint(np.clip(background, 0, 255).astype(np.uint8), bad, INPAINT_RADIUS, cv2.INPAINT_TELEA)
    return fixed.astype(np.float32), bad.astype(bool), info


# ---------------------------------------------------------------------------------------------------
# A person who stays in place, from the video alone


def _disk(r: int) -> np.ndarray:
    import cv2

    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))


def person_cover(weak, params: SubtractionParams = SubtractionParams()) -> np.ndarray:
    """Where the person may be, per frame -> bool (T, H, W): every blob of at least ``inplace_min_blob``
    px of the (opened) first-pass foreground ``weak`` (T, H, W), taken as one bounding box grown by
    ``inplace_grow`` px, unioned over +- ``inplace_window`` frames. Boxes rather than the blobs: against
    a median that holds the person, his first-pass silhouette is fragments (limbs that moved) around
    a torso that did not."""
    import cv2

    weak = np.asarray(weak, bool)
    t_, h, w = weak.shape
    one = np.zeros(weak.shape, bool)
    g = params.inplace_grow
    for t in range(t_):
        x = weak[t].astype(np.uint8)
        if params.open_radius > 0:
            x = cv2.morphologyEx(x, cv2.MORPH_OPEN, _disk(params.open_radius))
        n, lab, stats, _ = cv2.connectedComponentsWithStats(x, connectivity=8)
        keep = np.flatnonzero(stats[1:, cv2.CC_STAT_AREA] >= params.inplace_min_blob) + 1
        if keep.size == 0:
            continue
        x0, y0 = stats[keep, cv2.CC_STAT_LEFT].min(), stats[keep, cv2.CC_STAT_TOP].min()
        x1 = (stats[keep, cv2.CC_STAT_LEFT] + stats[keep, cv2.CC_STAT_WIDTH]).max()
        y1 = (stats[keep, cv2.CC_STAT_TOP] + stats[keep, cv2.CC_STAT_HEIGHT]).max()
        one[t, max(0, y0 - g):min(h, y1 + g), max(0, x0 - g):min(w, x1 + g)] = True
    out = one.copy()
    for k in range(1, min(params.inplace_window, t_ - 1) + 1):
        out[k:] |= one[:-k]
        out[:-k] |= one[k:]
    return out


def never_free_fraction(cover, min_free: int = 3) -> float:
    """Share of the area ever covered (``cover`` bool (T, H, W)) that is free in fewer than ``min_free``
    frames: about 0 for a person who crosses the field, large for one who stays in place."""
    cover = np.asarray(cover, bool)
    union = cover.any(0)
    if not union.any():
        return 0.0
    return float(((~cover).sum(0) < min_free)[union].mean())


def inplace_background(frames, cover, params: SubtractionParams = SubtractionParams()):
    """Background of a video whose person never leaves the frame: per pixel, the median over the
    frames (at most ``background_frames``, evenly spaced) where it lies outside the person's ``cover``
    (:func:`person_cover`); pixels free in fewer than ``inplace_min_free`` frames are inpainted (Telea)
    from the rest and returned as uncertain.

    Returns ``(background float32 (H, W, 3), uncertain bool (H, W))``.
    """
    import cv2

    frames = _check_frames(frames)
    cover = np.asarray(cover, bool)
    idx = np.unique(np.linspace(0, len(frames) - 1, min(len(frames), params.background_frames)).round().astype(int))
    free = ~cover[idx]
    data = np.where(free[..., None], frames[idx].astype(np.float32), np.nan)
    unknown = free.sum(0) < params.inplace_min_free
    with np.errstate(all="ignore"):
        import warnings

        with warnings.catch_warnings():  # (all-NaN pixels: the unknown ones, inpainted below)
            warnings.simplefilter("ignore", RuntimeWarning)
            bg = np.nanmedian(data, axis=0)
    bg = np.where(unknown[..., None] | ~np.isfinite(bg), 0.0, bg)
    if unknown.any():
        bg = cv2.inpaint(np.clip(bg, 0, 255).astype(np.uint8), unknown.astype(np.uint8), INPAINT_RADIUS,
                         cv2.INPAINT_TELEA).astype(np.float32)
    return bg.astype(np.float32), unknown


def refine_uncertain(frames, masks, uncertain, edge: int = 2, iters: int = 3, pad: int = 10) -> np.ndarray:
    """Silhouettes ``masks`` (T, H, W) re-decided where the background is ``uncertain`` (H, W), and
    within ``edge`` px of their outline there, by GrabCut (``iters`` iterations) on each frame's
    own colours: the rest of the silhouette is definite person, the rest of the region (the uncertain
    area's box grown by ``pad`` px) definite background. An inpainted background is a guess; the
    person's and the scene's colours in the same frame are not. Deterministic (OpenCV's RNG seeded)."""
    import cv2

    frames = _check_frames(frames)
    out = np.asarray(masks, bool).copy()
    uncertain = np.asarray(uncertain, bool)
    if not uncertain.any():
        return out
    ys, xs = np.nonzero(uncertain)
    h, w = uncertain.shape
    y0, y1 = max(0, ys.min() - pad), min(h, ys.max() + pad + 1)
    x0, x1 = max(0, xs.min() - pad), min(w, xs.max() + pad + 1)
    unc = uncertain[y0:y1, x0:x1]
    k = _disk(edge)
    cv2.setRNGSeed(0)
    for t in range(len(out)):
        m = out[t, y0:y1, x0:x1].astype(np.uint8)
        if not m.any():
            continue
        near = cv2.dilate(unc.astype(np.uint8), _disk(2 * edge)) > 0
        free = unc | ((cv2.dilate(m, k) > 0) & ~(cv2.erode(m, k) > 0) & near)
        lab = np.where(m > 0, cv2.GC_FGD, cv2.GC_BGD).astype(np.uint8)
        lab[free] = np.where(m[free] > 0, cv2.GC_PR_FGD, cv2.GC_PR_BGD)
        if not (lab == cv2.GC_BGD).any() or not ((lab == cv2.GC_FGD) | (lab == cv2.GC_PR_FGD)).any():
            continue
        bgd, fgd = np.zeros((1, 65)), np.zeros((1, 65))
        try:
            cv2.grabCut(np.ascontiguousarray(frames[t, y0:y1, x0:x1]), lab, None, bgd, fgd, iters,
                        cv2.GC_INIT_WITH_MASK)
        except cv2.error:  # (a colour model without samples: the frame keeps its silhouette)
            continue
        fg = (lab == cv2.GC_FGD) | (lab == cv2.GC_PR_FGD)
        out[t, y0:y1, x0:x1] = np.where(free, fg, m > 0)
    return out


#: Radius (px) of the Telea inpainting of an uncertain background (donor repair and in place).
INPAINT_RADIUS = 5


# ---------------------------------------------------------------------------------------------------
# Foreground


def _fill_small_holes(mask: np.ndarray, max_hole: int) -> np.ndarray:
    """Fill background components (4-connected) of at most ``max_hole`` px that do not touch the border."""
    import cv2

    if max_hole <= 0:
        return mask.astype(bool)
    n, lab, stats, _ = cv2.connectedComponentsWithStats((~mask.astype(bool)).astype(np.uint8), connectivity=4)
    small = np.zeros(n, bool)
    small[1:] = stats[1:, cv2.CC_STAT_AREA] <= max_hole
    border = np.unique(np.concatenate([lab[0], lab[-1], lab[:, 0], lab[:, -1]]))
    small[border] = False
    return mask.astype(bool) | small[lab]


def local_correlation(frames, background, window: int = 7) -> np.ndarray:
    """Normalised cross-correlation of grey frame and background over ``window`` x ``window`` patches,
    per pixel and frame -> float32 (T, H, W) in [-1, 1]; 0 where the texture (std) a shadow would leave
    of the background patch is under 3 grey levels (not measurable above noise) or the frame patch has
    less than half of it."""
    return patch_texture(frames, background, window)[0]


#: Grey-level std under which a background patch's texture, as a shadow would leave it, is not
#: measurable above sensor noise (:func:`patch_texture`).
FLAT_STD = 2.0


def grey(images) -> np.ndarray:
    """Grey levels of BGR images (..., H, W, 3): uint8 images stay uint8 (rounded to whole grey levels,
    as a grey video would be), others become float32; grey images (..., H, W) pass as they are. (A grey
    video 3 px wide would be read as colour.)"""
    import cv2

    x = np.asarray(images)
    if x.shape[-1:] != (3,):
        return x
    if x.dtype != np.uint8:
        x = x.astype(np.float32)
    images = x.reshape(-1, *x.shape[-3:])
    out = np.empty(images.shape[:-1], x.dtype)
    for k, f in enumerate(images):
        out[k] = cv2.cvtColor(f, cv2.COLOR_BGR2GRAY)
    return out.reshape(x.shape[:-1])


def patch_texture(frames, background, window: int = 7, flat_std: float = 0.0, flat_noise: float = 0.0):
    """``(correlation, flat)``: :func:`local_correlation`'s map, and bool (T, H, W) where the background
    patch is flat (its texture as a shadow would leave it under :data:`FLAT_STD`, so the correlation
    cannot tell) and the frame patch is flat too (RMS over the patch of the frame minus its 1.5 px
    Gaussian blur under ``flat_std`` grey levels, or under ``flat_noise`` times that RMS's median over
    the frame, its noise; all False when ``flat_std`` is 0):
    a soft shadow on a plain wall darkens it and stays plain, a person brings edges and folds.
    ``frames`` and ``background`` are BGR or already grey (:func:`grey`)."""
    import cv2

    gb = grey(np.asarray(background, np.float32))
    box = lambda x: cv2.boxFilter(x, -1, (window, window), borderType=cv2.BORDER_REFLECT)  # noqa: E731
    mb = box(gb)
    vb = box(gb * gb) - mb * mb
    out = np.empty(frames.shape[:3], np.float32)
    flat = np.zeros(frames.shape[:3], bool)
    for k, f in enumerate(frames):
        g = grey(f).astype(np.float32)
        mf = box(g)
        vf = box(g * g) - mf * mf
        cov = box(g * gb) - mf * mb
        sf, sb = np.sqrt(np.maximum(vf, 0)), np.sqrt(np.maximum(vb, 0))
        # a shadow keeps the texture, attenuated like the brightness; a flat patch (uniform clothes)
        # has no texture to correlate, whatever its noise does
        shadow_sb = sb * mf / np.maximum(mb, 1.0)  # the background's texture as a shadow would leave it
        textured = (shadow_sb >= FLAT_STD) & (sf >= 0.5 * shadow_sb)  # measurable above sensor noise
        out[k] = np.where(textured, cov / np.maximum(sf * sb, 1e-6), 0.0)
        if flat_std > 0:  # the frame's detail: what a 1.5 px blur takes away (a soft shadow's gradient
            #              is not detail, a person's edges and folds are)
            hp = np.sqrt(box((g - cv2.GaussianBlur(g, (0, 0), 1.5)) ** 2))
            flat[k] = (shadow_sb < FLAT_STD) & (hp < max(flat_std, flat_noise * float(np.median(hp))))
    return out, flat


#: Side (px) of the patch over which :func:`uniform_ratio` measures the ratio's spread.
UNIFORM_WINDOW = 5


def uniform_ratio(frames, background, max_std: float, lo: float, hi: float, gain=None) -> np.ndarray:
    """Where the grey frame's ratio to the grey background, ``r = I / B``, divided by the illumination
    ``gain`` (T, H, W; :func:`illumination_gain`, 1 when None), lies in ``(lo, hi)`` and whose raw ratio
    varies over the :data:`UNIFORM_WINDOW`-px patch around each pixel by a standard deviation under
    ``max_std`` -> bool (T, H, W). A cast shadow scales the ground by one factor, whatever its texture
    (Jacques et al.'s grey-level shadow test); a person's own grey level does not follow the ground's.
    Dividing by the gain keeps a shadow in the range while the light drifts, as the other shadow tests
    do; the spread is the raw ratio's (the gain is smooth over a patch). ``frames`` and ``background``
    are BGR or already grey (:func:`grey`)."""
    import cv2

    gb = np.maximum(grey(np.asarray(background, np.float32)), 1.0)
    k = (UNIFORM_WINDOW, UNIFORM_WINDOW)
    out = np.empty(np.shape(frames)[:3], bool)
    for i, f in enumerate(frames):
        r = grey(f).astype(np.float32) / gb
        m = cv2.blur(r, k)
        sd = np.sqrt(np.maximum(cv2.blur(r * r, k) - m * m, 0))
        a = r if gain is None else r / gain[i]
        out[i] = (sd < max_std) & (a > lo) & (a < hi)
    return out


def illumination_gain(ratio, window: int) -> np.ndarray:
    """Slowly varying illumination change per frame: the median filter (``window`` px) of the brightness
    ratio ``ratio`` (T, H, W) = <I, B>/<B, B>. A person narrower than half the window does not move it."""
    import cv2

    q = np.clip(np.round(np.asarray(ratio) * 64.0), 0, 255).astype(np.uint8)  # ratio 0..4 in 1/64 steps
    return np.stack([cv2.medianBlur(x, window) for x in q]).astype(np.float32).clip(1.0) / 64.0


def is_monochrome(background) -> bool:
    """Whether a background image (H, W, 3) is grey-level: its colour channels equal up to a constant
    offset each (a codec's chroma bias), to within half a grey level on average. (Grey videos, KTH's and
    the synthetic grey scenes through MPEG-4, give 0.00-0.01; the Weizmann videos 2.2-3.3.)"""
    bg = np.asarray(background, np.float32)
    d = bg - bg.mean(axis=2, keepdims=True)
    d -= np.median(d.reshape(-1, 3), axis=0)
    return float(np.abs(d).mean()) < 0.5


def foreground_evidence(frames, background, params: SubtractionParams = SubtractionParams(), margin=None):
    """Weak and strong foreground maps (bool (T, H, W) each) of ``frames`` against ``background``.

    weak: ``d > low + margin`` and not shadow; strong: ``d > high + margin`` and not shadow (``d`` the
    RGB distance to the background rescaled by :func:`illumination_gain`; ``margin`` (H, W) grey
    levels, 0 when None: more evidence where the background is uncertain).
    """
    frames = _check_frames(frames)
    bg = np.ascontiguousarray(background, np.float32)
    if bg.shape != frames.shape[1:]:
        raise ValueError(f"background {bg.shape} does not match frames {frames.shape[1:]}")
    t, h, w, _ = frames.shape
    margin = np.zeros((h, w), np.float32) if margin is None else np.ascontiguousarray(margin, np.float32)
    frames = np.ascontiguousarray(frames)
    ratio = _brightness_ratio(frames, bg)
    if params.illumination_window:
        gain = illumination_gain(ratio, params.illumination_window)
    else:
        gain = np.ones((t, h, w), np.float32)
    flat_std = params.shadow_flat_std if params.shadow_flat > 0 else 0.0
    mono = is_monochrome(bg)
    min_texture = params.shadow_texture_grey if mono else params.shadow_texture
    texture_on, uniform_on = min_texture > 0 or flat_std > 0, mono and params.shadow_uniform_grey > 0
    if texture_on or uniform_on:  # the grey frames once (uint8), for both grey tests
        g_frames, g_bg = grey(frames), grey(bg)
    if texture_on:
        texture, flat = patch_texture(g_frames, g_bg, flat_std=flat_std, flat_noise=params.shadow_flat_noise)
        if min_texture <= 0:
            texture = np.ones((t, h, w), np.float32)
    else:
        texture, flat = np.ones((t, h, w), np.float32), np.zeros((t, h, w), np.bool_)
    if uniform_on:
        uniform = uniform_ratio(g_frames, g_bg, params.shadow_uniform_grey, params.shadow_uniform_min,
                                params.shadow_uniform_max, gain)
    else:
        uniform = np.zeros((t, h, w), np.bool_)
    weak = np.empty((t, h, w), np.bool_)
    strong = np.empty((t, h, w), np.bool_)
    _evidence(frames, bg, ratio, gain, texture, np.float32(min_texture), flat, uniform,
              np.float32(params.shadow_flat if params.shadow_flat > 0 else np.inf), margin, np.float32(params.low), np.float32(params.high),
              np.float32(params.shadow_min), np.float32(params.shadow_max), np.float32(params.shadow_chroma),
              weak, strong)
    return weak, strong


@numba.njit(cache=True, parallel=False, fastmath=True)
def _brightness_ratio(frames, bg):
    """<I, B> / <B, B> per pixel and frame (Horprasert's brightness distortion)."""
    t, h, w, _ = frames.shape
    out = np.empty((t, h, w), np.float32)
    for y in range(h):
        for x in range(w):
            b0, b1, b2 = bg[y, x, 0], bg[y, x, 1], bg[y, x, 2]
            inv = 1.0 / (b0 * b0 + b1 * b1 + b2 * b2 + 1e-6)
            for k in range(t):
                out[k, y, x] = (frames[k, y, x, 0] * b0 + frames[k, y, x, 1] * b1 + frames[k, y, x, 2] * b2) * inv
    return out


@numba.njit(cache=True, fastmath=True)
def _evidence(frames, bg, ratio, gain, texture, shadow_texture, flat, uniform, shadow_flat, margin, low, high, shadow_min, shadow_max,
              shadow_chroma, weak, strong):
    t, h, w, _ = frames.shape
    for k in range(t):
        for y in range(h):
            for x in range(w):
                g = gain[k, y, x]
                a = ratio[k, y, x] / g  # brightness ratio against the rescaled background
                d2 = 0.0
                c2 = 0.0
                for c in range(3):
                    b = bg[y, x, c] * g
                    f = np.float32(frames[k, y, x, c])
                    d2 += (f - b) * (f - b)
                    c2 += (f - a * b) * (f - a * b)
                shadow = ((a > shadow_min) and (a < shadow_max) and (c2 < shadow_chroma * shadow_chroma)
                          and (texture[k, y, x] >= shadow_texture or (flat[k, y, x] and a >= shadow_flat)
                               or uniform[k, y, x]))
                m = margin[y, x]
                lo = low + m
                hi = high + m
                weak[k, y, x] = (not shadow) and d2 > lo * lo
                strong[k, y, x] = (not shadow) and d2 > hi * hi


def clean_masks(weak, strong, params: SubtractionParams = SubtractionParams()) -> np.ndarray:
    """Morphology and blob selection per frame -> bool (T, H, W) with at most one blob per frame."""
    import cv2

    def disk(r):
        return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))

    out = np.zeros(weak.shape, bool)
    for t in range(len(weak)):
        x = weak[t].astype(np.uint8)
        if params.open_radius > 0:
            x = cv2.morphologyEx(x, cv2.MORPH_OPEN, disk(params.open_radius))
        if params.close_radius > 0:
            x = cv2.morphologyEx(x, cv2.MORPH_CLOSE, disk(params.close_radius))
        x = _fill_small_holes(x, params.max_hole)
        n, lab, stats, _ = cv2.connectedComponentsWithStats(x.astype(np.uint8), connectivity=8)
        if n <= 1:
            continue
        hits = np.bincount(lab[strong[t]], minlength=n)[:n]
        score = np.where(hits > 0, stats[:, cv2.CC_STAT_AREA], 0)
        score[0] = 0
        j = int(np.argmax(score))
        if score[j] >= params.min_area:
            out[t] = lab == j
    return out


def keep_largest(masks, min_area: int = 1) -> np.ndarray:
    """Each frame's largest 8-connected blob of ``masks`` (T, H, W); a frame whose largest blob is under
    ``min_area`` px is empty."""
    import cv2

    out = np.zeros(np.shape(masks), bool)
    for t, x in enumerate(np.asarray(masks, bool)):
        n, lab, stats, _ = cv2.connectedComponentsWithStats(x.astype(np.uint8), connectivity=8)
        if n > 1:
            j = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
            if stats[j, cv2.CC_STAT_AREA] >= min_area:
                out[t] = lab == j
    return out


#: Radius (body heights) of the disc whose opening of a silhouette leaves its core (:func:`limb_reach`):
#: the trunk and the thighs are wider than the disc (twice this), a shank or a forearm is not.
CORE_RADIUS = 0.04
#: Frames (either side) over which :func:`box_heights` takes the median of the silhouettes' heights.
HEIGHT_WINDOW = 12


def box_heights(masks) -> np.ndarray:
    """Body height (px) per frame of ``masks`` (T, H, W): the median over +-:data:`HEIGHT_WINDOW`
    frames of the silhouettes' box heights, counting only silhouettes clear of the top and bottom rows
    (a body cut there is shorter); the nearest such frames' when none is that near, 0 when none at all."""
    m = np.asarray(masks, bool)
    rows = m.any(2)
    on = rows.any(1) & ~rows[:, 0] & ~rows[:, -1]
    top = np.argmax(rows, 1)
    bottom = m.shape[1] - 1 - np.argmax(rows[:, ::-1], 1)
    h = (bottom - top + 1).astype(float)
    idx = np.flatnonzero(on)
    if not len(idx):
        return np.zeros(len(m))
    out = np.empty(len(m))
    for t in range(len(m)):
        near = idx[np.abs(idx - t) <= HEIGHT_WINDOW]
        if not len(near):
            d = np.abs(idx - t)
            near = idx[d == d.min()]
        out[t] = np.median(h[near])
    return out


def limb_reach(masks, reach: float) -> np.ndarray:
    """Each silhouette of ``masks`` (T, H, W) cut to the part connected to its core within ``reach``
    body heights (Euclidean distance from the core; :func:`box_heights`), the core being the largest
    blob of its opening by a disc of :data:`CORE_RADIUS` body heights. From the trunk and thighs a hand
    or a foot is at most about 0.45 body heights away; a shadow cast on the ground by a low sun goes
    on for body heights. A frame without a core (a foot or an arm in view) is left as it is."""
    import cv2

    m = np.asarray(masks, bool)
    out = m.copy()
    if reach <= 0:
        return out
    heights = box_heights(m)
    H, W = m.shape[1:]
    for t in np.flatnonzero(m.any((1, 2)) & (heights > 0)):
        r = max(1, int(round(CORE_RADIUS * heights[t])))
        # the silhouette's box with a margin wider than the disc: the same result, a fraction of the work
        ys, xs = np.flatnonzero(m[t].any(1)), np.flatnonzero(m[t].any(0))
        y0, y1 = max(ys[0] - r - 2, 0), min(ys[-1] + r + 3, H)
        x0, x1 = max(xs[0] - r - 2, 0), min(xs[-1] + r + 3, W)
        x = m[t, y0:y1, x0:x1].astype(np.uint8)
        core = cv2.morphologyEx(x, cv2.MORPH_OPEN, _disk(r))
        n, lab, stats, _ = cv2.connectedComponentsWithStats(core, connectivity=8)
        if n <= 1:
            continue
        core = (lab == 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))).astype(np.uint8)
        near = cv2.distanceTransform(1 - core, cv2.DIST_L2, cv2.DIST_MASK_PRECISE) <= reach * heights[t]
        _, lab = cv2.connectedComponents((x.astype(bool) & near).astype(np.uint8), connectivity=8)
        out[t] = False
        out[t, y0:y1, x0:x1] = lab == lab[core.astype(bool)][0]
    return out


def segment(frames, background, params: SubtractionParams = SubtractionParams(), margin=None) -> np.ndarray:
    """Silhouettes bool (T, H, W) of ``frames`` uint8 (T, H, W, 3) against ``background`` (H, W, 3);
    ``margin`` (H, W) raises both thresholds locally (see :func:`foreground_evidence`)."""
    weak, strong = foreground_evidence(frames, background, params, margin)
    return clean_masks(weak, strong, params)


def motion_span(masks) -> float:
    """How far the person travels: range of the silhouette centroid's x over the frames with a person,
    as a fraction of the image width (0 when fewer than two such frames)."""
    masks = np.asarray(masks, bool)
    area = masks.sum((1, 2))
    on = area > 0
    if on.sum() < 2:
        return 0.0
    xs = np.arange(masks.shape[2])
    cx = (masks[on].sum(1) * xs).sum(1) / area[on]
    return float((cx.max() - cx.min()) / masks.shape[2])


def extract_silhouettes(frames, params: SubtractionParams = SubtractionParams(), donors=()):
    """Silhouettes of one video: median background, repaired with ``donors`` (other videos' median
    backgrounds of the same scene) when given; when no donor repaired it, re-estimated from this
    video alone if its person stays in place (``params.inplace``: :func:`person_cover`,
    :func:`never_free_fraction`, :func:`inplace_background`); then :func:`segment`, with thresholds
    raised by ``repair_margin`` where the background is uncertain (inpainted); last, each silhouette cut to
    its limbs' reach (:func:`limb_reach`, ``params.reach``).

    Returns ``(masks bool (T, H, W), info dict)`` with ``background`` (float32 (H, W, 3)),
    ``repaired_fraction`` (of the image), the keys of :func:`repair_background`'s info, ``never_free``
    (:func:`never_free_fraction` of the first pass; NaN when not measured) and ``in_place`` (whether
    the background was re-estimated from the video alone).
    """
    frames = _check_frames(frames)
    bg = median_background(frames, params.background_frames)
    repaired = np.zeros(bg.shape[:2], bool)
    info = {"donors_used": 0, "fill": "none"}
    if len(donors) and params.donors > 0:
        bg, repaired, info = repair_background(bg, list(donors)[:params.donors], params)
    info.update(never_free=float("nan"), in_place=False)
    margin = np.where(repaired, params.repair_margin, 0.0) if info["fill"] == "inpaint" else None
    if info["donors_used"] == 0 and params.inplace != "off":
        weak, strong = foreground_evidence(frames, bg, params)
        cover = person_cover(weak, params)
        info["never_free"] = never_free_fraction(cover, params.inplace_min_free)
        if params.inplace == "always" or info["never_free"] > params.inplace_never_free:
            bg, repaired = inplace_background(frames, cover, params)
            info["in_place"], info["fill"] = True, "inpaint"
            margin = np.where(repaired, params.repair_margin, 0.0)
        else:  # (the first pass is the answer: no need to weigh the evidence twice)
            masks = clean_masks(weak, strong, params)
            return limb_reach(masks, params.reach), {**info, "background": bg, "repaired_fraction": 0.0}
    masks = segment(frames, bg, params, margin=margin)
    if info["in_place"] and params.inplace_refine == "grabcut":
        masks = keep_largest(refine_uncertain(frames, masks, repaired), params.min_area)
    return limb_reach(masks, params.reach), {**info, "background": bg, "repaired_fraction": float(repaired.mean())}


#: Where silhouettes come from (``extract.source``): background subtraction of the videos, or official masks.
SOURCES = ("video", "masks")


@dataclass(frozen=True)
class ExtractParams(SubtractionParams):
    """The whole ``extract.*`` group: the subtraction's parameters, the source, and the decoder's
    isolation and time limit (:class:`fqhma.data.video.Decoder`)."""

    source: str = param("video", one_of(SOURCES))
    isolate_decoder: bool = param(True, BOOLEAN)
    decode_timeout: float | None = param(300.0, number(0, lo_open=True, unit="s").or_null(" (no limit)"))

    def subtraction(self) -> SubtractionParams:
        return SubtractionParams(**{f.name: getattr(self, f.name) for f in fields(SubtractionParams)})


def subtraction_params(cfg):
    """Validated ``extract.*`` of background subtraction and decoding: ``(SubtractionParams,
    isolate_decoder, decode_timeout)`` (also the recogniser's, ``fqhma.cli``)."""
    e = from_config(ExtractParams, cfg, "extract")
    return e.subtraction(), e.isolate_decoder, e.decode_timeout
