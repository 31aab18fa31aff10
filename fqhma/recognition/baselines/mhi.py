"""Temporal templates of Bobick & Davis ("The recognition of human movement using temporal
templates", IEEE PAMI 2001), the classic template method the paper discusses (Sec. I): motion energy
(MEI) and motion history (MHI) images described by Hu moments, classified by Mahalanobis distance.

On silhouettes: the motion image is ``D_t = S_t xor S_{t-1}`` (pixels the silhouette gained or lost);
``H_t = tau`` where ``D_t``, else ``max(H_{t-1} - 1, 0)`` (frames); ``MEI_t = H_t > 0``,
``MHI_t = H_t / tau``. *Ours*: the sequence's descriptor is the mean, over every frame ``t >= tau``
(the last frame if the clip is shorter), of the 7 log Hu moments of ``MEI_t`` and of ``MHI_t`` (14
values), so that the whole clip is used; the covariance is the pooled within-class one, shrunk
towards its mean variance, because 1 % training gives one template per class.
"""
from __future__ import annotations

import cv2
import numpy as np


def _log_hu(img, binary: bool) -> np.ndarray:
    h = cv2.HuMoments(cv2.moments(img, binaryImage=binary)).ravel()
    a = np.abs(h)
    return np.where(a > 0, -np.sign(h) * np.log10(np.where(a > 0, a, 1.0)), 0.0)


def motion_history(masks, tau: int = 20) -> np.ndarray:
    """Motion history ``H_t`` (frames, float32, ``(T, H, W)``) of a silhouette sequence ``(T, H, W)``:
    ``H_0 = 0``; ``H_t = tau`` where ``S_t xor S_{t-1}``, else ``max(H_{t-1} - 1, 0)``."""
    masks = np.asarray(masks, dtype=bool)
    H = np.zeros(masks.shape, np.float32)
    for t in range(1, len(masks)):
        H[t] = np.where(masks[t] ^ masks[t - 1], np.float32(tau), np.maximum(H[t - 1] - 1.0, 0.0))
    return H


def mhi_descriptor(masks, tau: int = 20) -> np.ndarray:
    """14-value descriptor of a silhouette sequence ``(T, H, W)`` bool: mean log10 Hu moments
    (signed, ``-sign(h) log10 |h|``, 0 for an empty image) of the MEI (7) and the MHI (7) over the
    frames ``t >= min(tau, T - 1)``."""
    masks = np.asarray(masks, dtype=bool)
    if masks.ndim != 3 or len(masks) < 2:
        raise ValueError(f"silhouettes must be (T >= 2, H, W), got shape {masks.shape}")
    tau = int(tau)
    H = motion_history(masks, tau)
    out = [np.r_[_log_hu((h > 0).astype(np.uint8), True), _log_hu(h / tau, False)]
           for h in H[min(tau, len(masks) - 1):]]
    return np.mean(out, axis=0)


def mhi_descriptors(mask_list, tau: int = 20) -> np.ndarray:
    """Descriptors ``(n, 14)`` of a list of silhouette sequences."""
    return np.stack([mhi_descriptor(m, tau) for m in mask_list])


class MHIClassifier:
    """Nearest class mean under the Mahalanobis distance of MEI/MHI Hu-moment descriptors.

    X: list of silhouette arrays ``(T_i, H, W)``, or an ``(n, 14)`` array of precomputed
    :func:`mhi_descriptors` (the evaluation computes them once per sequence).
    ``shrinkage`` in [0, 1]: ``S = (1 - s) S_w + s (tr S_w / d) I``.
    """

    def __init__(self, tau: int = 20, shrinkage: float = 0.1):
        self.tau, self.shrinkage = int(tau), float(shrinkage)

    def _describe(self, X) -> np.ndarray:
        if isinstance(X, np.ndarray) and X.ndim == 2:
            return X.astype(float)
        return mhi_descriptors(X, self.tau)

    def fit(self, X, y, groups=None):
        D, y = self._describe(X), np.asarray(y)
        self.classes_ = np.unique(y)
        self.means_ = np.stack([D[y == c].mean(axis=0) for c in self.classes_])
        resid = D - self.means_[np.searchsorted(self.classes_, y)]
        dof = len(D) - len(self.classes_)
        if dof >= 1:
            S = resid.T @ resid / dof
        elif len(D) >= 2:  # one sample per class: the spread of the class means stands in
            S = np.cov(D, rowvar=False)
        else:
            S = np.eye(D.shape[1])
        d = S.shape[0]
        S = (1 - self.shrinkage) * S + self.shrinkage * (np.trace(S) / d + 1e-12) * np.eye(d)
        self.precision_ = np.linalg.pinv(S)
        return self

    def decision_function(self, X) -> np.ndarray:
        """Minus the Mahalanobis distance to every class mean, ``(n, n_classes)``."""
        diff = self._describe(X)[:, None, :] - self.means_[None]
        d2 = np.einsum("ncd,de,nce->nc", diff, self.precision_, diff)
        return -np.sqrt(np.maximum(d2, 0.0))

    def predict(self, X) -> np.ndarray:
        return self.classes_[np.argmax(self.decision_function(X), axis=1)]
