"""Resampling of the condensation tracker's particles (Sec. II-B: new particles drawn in proportion to their
weights). Four schemes, each drawing its uniforms from the caller's generator:

- ``systematic``: one uniform ``u``, positions ``(u + j) / N`` (the paper's, and the default);
- ``stratified``: one uniform per stratum, positions ``(u_j + j) / N``;
- ``residual``: ``floor(N w_i)`` copies of particle ``i``, the remaining ``N - sum floor(N w_i)`` drawn
  multinomially from the residual weights ``N w_i - floor(N w_i)`` (Liu & Chen 1998);
- ``multinomial``: ``N`` independent uniforms, each the inverse of the cumulative weights.

Every scheme is unbiased: the expected number of copies of particle ``i`` is ``N w_i``. Weights may have any
positive scale (normalised here). The cumulative sum's last entry is set to exactly 1, so round-off never
indexes past the end. filterpy 2.0.0's ``monte_carlo`` is the tests' oracle on the same uniforms; its
residual scheme is biased (it takes ``w_i - floor(N w_i)`` as the residual) and its systematic and stratified
ones can index past the end when the weights' sum rounds below 1, which the tests show as well.
"""
from __future__ import annotations

import numba as nb
import numpy as np

SCHEMES = ("systematic", "stratified", "residual", "multinomial")


def _normalised(weights) -> np.ndarray:
    w = np.asarray(weights, dtype=float)
    s = w.sum()
    if w.ndim != 1 or w.size == 0 or not (np.isfinite(s) and s > 0) or (w < 0).any():
        raise ValueError("resampling weights must be a non-empty 1-D array, non-negative with a positive finite sum")
    return w / s


def _cumulative(w: np.ndarray) -> np.ndarray:
    cum = np.cumsum(w)
    cum[-1] = 1.0
    return cum


def systematic_resample(weights, rng: np.random.Generator) -> np.ndarray:
    """Indices (N,) int64 by systematic resampling: one uniform from ``rng``."""
    w = np.asarray(weights, dtype=float)
    _normalised(w)  # the checks
    out = np.empty(w.size, np.int64)
    _systematic_indices(w, w.sum(), rng.random(), out)
    return out


@nb.njit(cache=True)
def _systematic_indices(w, s, u, out):
    """:func:`systematic_resample`'s indices into ``out``: for the positions ``(u + j) / n`` the
    number of entries of ``cumsum(w / s)`` (its last set to 1) at or below each (as
    ``np.searchsorted(..., side="right")``; entries above a position follow all those at or below it
    even where round-off pushed a sum past 1, as the last is 1 and every position is below it)."""
    n = w.shape[0]
    cum = np.empty(n)
    c = 0.0
    for i in range(n):
        c += w[i] / s
        cum[i] = c
    cum[n - 1] = 1.0
    i = 0
    for j in range(n):
        pos = (u + j) / n
        while i < n and cum[i] <= pos:
            i += 1
        out[j] = min(i, n - 1)


def stratified_resample(weights, rng: np.random.Generator) -> np.ndarray:
    """Indices (N,) int64 by stratified resampling: ``N`` uniforms from ``rng``, one per stratum."""
    w = _normalised(weights)
    n = w.size
    positions = (rng.random(n) + np.arange(n)) / n
    return np.minimum(np.searchsorted(_cumulative(w), positions, side="right"), n - 1).astype(np.int64)


def multinomial_resample(weights, rng: np.random.Generator) -> np.ndarray:
    """Indices (N,) int64 by multinomial resampling: ``N`` independent uniforms from ``rng``, in draw order."""
    w = _normalised(weights)
    n = w.size
    return np.minimum(np.searchsorted(_cumulative(w), rng.random(n), side="right"), n - 1).astype(np.int64)


def residual_resample(weights, rng: np.random.Generator) -> np.ndarray:
    """Indices (N,) int64 by residual resampling: the deterministic copies ``floor(N w_i)`` in particle
    order, then ``N - sum floor(N w_i)`` multinomial draws (uniforms from ``rng``) on the residuals."""
    w = _normalised(weights)
    n = w.size
    copies = np.floor(n * w).astype(np.int64)
    fixed = np.repeat(np.arange(n, dtype=np.int64), copies)
    rest = n - fixed.size
    if rest == 0:
        return fixed
    residual = n * w - copies
    drawn = np.searchsorted(_cumulative(residual / residual.sum()), rng.random(rest), side="right")
    return np.concatenate([fixed, np.minimum(drawn, n - 1).astype(np.int64)])


_BY_NAME = {"systematic": systematic_resample, "stratified": stratified_resample,
            "residual": residual_resample, "multinomial": multinomial_resample}


def resample(scheme: str, weights, rng: np.random.Generator) -> np.ndarray:
    """Indices (N,) by the named scheme (one of :data:`SCHEMES`)."""
    try:
        return _BY_NAME[scheme](weights, rng)
    except KeyError:
        raise ValueError(f"resampling scheme {scheme!r}: allowed {' | '.join(SCHEMES)}") from None
