"""MEI/MHI baseline (fqhma.recognition.baselines.mhi) against direct definitions."""
from __future__ import annotations

import cv2
import numpy as np
import pytest
from scipy.spatial.distance import mahalanobis

from fqhma.recognition.baselines.mhi import MHIClassifier, mhi_descriptor, motion_history


def _moving_box(T=20, H=40, W=60, x0=5, y0=8, w=6, h=14, step=1, scale=1):
    m = np.zeros((T, H * scale, W * scale), bool)
    for t in range(T):
        x = (x0 + step * t) * scale
        m[t, y0 * scale:(y0 + h) * scale, x:x + w * scale] = True
    return m


def test_motion_history_matches_pixelwise_definition():
    rng = np.random.default_rng(0)
    masks = rng.random((12, 5, 6)) < 0.3
    tau = 4
    H = motion_history(masks, tau)
    ref = np.zeros(masks.shape)
    for t in range(1, len(masks)):
        for i in range(5):
            for j in range(6):
                moved = masks[t, i, j] != masks[t - 1, i, j]
                ref[t, i, j] = tau if moved else max(ref[t - 1, i, j] - 1, 0)
    np.testing.assert_array_equal(H, ref)


def test_descriptor_is_translation_and_nearly_scale_invariant():
    d0 = mhi_descriptor(_moving_box(), tau=5)
    d1 = mhi_descriptor(_moving_box(x0=20, y0=15), tau=5)
    np.testing.assert_allclose(d0, d1, atol=1e-9)
    d2 = mhi_descriptor(_moving_box(scale=3), tau=5)
    assert np.max(np.abs(d0[:2] - d2[:2])) < 0.1  # first Hu moments, up to rasterisation
    static = np.repeat(_moving_box()[:1], 10, axis=0)
    np.testing.assert_array_equal(mhi_descriptor(static, tau=5), np.zeros(14))


def test_descriptor_uses_cv2_hu_moments_of_the_last_window():
    masks = _moving_box(T=6)
    for t in range(6):  # an arm that grows: an asymmetric shape, all seven Hu moments non-zero
        masks[t, 9:11, 11 + t:14 + 2 * t] = True
    tau = 5  # only the last frame t = 5 is described
    H = motion_history(masks, tau)[5]
    hu = cv2.HuMoments(cv2.moments((H > 0).astype(np.uint8), binaryImage=True)).ravel()
    assert np.all(hu != 0)
    np.testing.assert_allclose(mhi_descriptor(masks, tau)[:7], -np.sign(hu) * np.log10(np.abs(hu)))


def test_classifier_is_mahalanobis_nearest_mean():
    rng = np.random.default_rng(1)
    D = np.r_[rng.normal(0, 1, (8, 14)), rng.normal(3, 1, (8, 14))]
    y = np.array(["a"] * 8 + ["b"] * 8)
    clf = MHIClassifier(shrinkage=0.2).fit(D, y)
    S = clf.decision_function(D)
    VI = clf.precision_
    for n in (0, 9):
        for k, c in enumerate("ab"):
            assert -S[n, k] == pytest.approx(mahalanobis(D[n], D[y == c].mean(0), VI))
    # the covariance is the pooled within-class one, shrunk towards its mean variance
    R = np.r_[D[:8] - D[:8].mean(0), D[8:] - D[8:].mean(0)]
    Sw = R.T @ R / 14
    S_ref = 0.8 * Sw + 0.2 * np.trace(Sw) / 14 * np.eye(14)
    np.testing.assert_allclose(np.linalg.inv(VI), S_ref, rtol=1e-8, atol=1e-10)
    assert np.mean(clf.predict(D) == y) == 1.0


def test_classifier_on_silhouettes_one_template_per_class():
    slow = [_moving_box(step=1, w=6 + i % 2) for i in range(2)]
    fast = [_moving_box(step=3, w=10, h=8 + i) for i in range(2)]
    clf = MHIClassifier(tau=5).fit([slow[0], fast[0]], ["slow", "fast"])  # singular within-class cov
    np.testing.assert_array_equal(clf.predict([slow[1], fast[1]]), ["slow", "fast"])
    with pytest.raises(ValueError, match="silhouettes"):
        mhi_descriptor(np.zeros((1, 4, 4), bool))
