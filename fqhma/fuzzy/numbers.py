"""Four-tuple fuzzy numbers and fuzzy qualitative quantity spaces (Sec. II-C, eq. 6 as corrected).

A fuzzy number ``[a, b, alpha, beta]`` is a trapezoid: membership 1 on the core ``[a, b]``, rising
linearly on ``[a - alpha, a]``, falling linearly on ``[b, b + beta]`` and 0 elsewhere; a zero spread
is a vertical edge (docs/paper-reading.md §1). The four parameters may be numpy arrays of a
common (broadcast) shape, so that one :class:`FuzzyNumber` holds a whole batch of fuzzy numbers and
the arithmetic is vectorised.

Arithmetic (docs/paper-reading.md §1), ``m = [a, b, alpha, beta]``, ``n = [c, d, gamma, delta]``:

* ``m + n = [a + c, b + d, alpha + gamma, beta + delta]``
* ``m - n = [a - d, b - c, alpha + delta, beta + gamma]``
* ``m * n`` and ``m / n``: the core is the interval product (quotient) of the cores, the support that
  of the supports, the spreads are what is left between them. Exact at membership 0 and 1, linear
  between. Division refuses a divisor whose support holds 0.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def _arr(v) -> np.ndarray:
    return np.asarray(v, dtype=float)


def _interval_mul(lo1, hi1, lo2, hi2):
    """Interval product ``[lo1, hi1] * [lo2, hi2]`` (elementwise over arrays)."""
    p = np.stack(np.broadcast_arrays(lo1 * lo2, lo1 * hi2, hi1 * lo2, hi1 * hi2))
    return p.min(axis=0), p.max(axis=0)


class FuzzyNumber:
    """A four-tuple (trapezoidal) fuzzy number ``[a, b, alpha, beta]`` (Sec. II-C).

    ``a <= b`` is the core, ``alpha, beta >= 0`` the left and right spreads, in the unit of the
    quantity it describes. Parameters may be arrays (a batch of fuzzy numbers); operators and
    :meth:`membership` broadcast.
    """

    __slots__ = ("a", "b", "alpha", "beta")
    __array_ufunc__ = None  # so that ``ndarray * FuzzyNumber`` defers to our __rmul__

    def __init__(self, a, b, alpha=0.0, beta=0.0):
        a, b, alpha, beta = np.broadcast_arrays(_arr(a), _arr(b), _arr(alpha), _arr(beta))
        tol = 1e-9 * (1.0 + np.abs(a) + np.abs(b))
        if np.any(~np.isfinite(a) | ~np.isfinite(b) | ~np.isfinite(alpha) | ~np.isfinite(beta)):
            raise ValueError("FuzzyNumber: a, b, alpha and beta must be finite")
        if np.any(a > b + tol):
            raise ValueError(f"FuzzyNumber: the core needs a <= b, got a={a}, b={b}")
        if np.any(alpha < -tol) or np.any(beta < -tol):
            raise ValueError(f"FuzzyNumber: spreads must be >= 0, got alpha={alpha}, beta={beta}")
        # Round-off from arithmetic can leave -1e-17 spreads or a > b by an ulp: clamp.
        self.a = a.copy()
        self.b = np.maximum(b, a)
        self.alpha = np.maximum(alpha, 0.0)
        self.beta = np.maximum(beta, 0.0)

    # ----------------------------------------------------------------- construction / views
    @classmethod
    def crisp(cls, x) -> "FuzzyNumber":
        """A crisp number (or array) as a degenerate fuzzy number ``[x, x, 0, 0]``."""
        x = _arr(x)
        return cls(x, x, 0.0, 0.0)

    @classmethod
    def from_cuts(cls, core, support) -> "FuzzyNumber":
        """The trapezoid with 1-cut ``core = (lo, hi)`` and 0-cut ``support = (lo, hi)``."""
        clo, chi = _arr(core[0]), _arr(core[1])
        slo, shi = _arr(support[0]), _arr(support[1])
        return cls(clo, chi, clo - slo, shi - chi)

    @property
    def shape(self) -> tuple:
        return self.a.shape

    @property
    def core(self) -> tuple[np.ndarray, np.ndarray]:
        """The 1-cut ``(a, b)``."""
        return self.a, self.b

    @property
    def support(self) -> tuple[np.ndarray, np.ndarray]:
        """The 0-cut (closure of the support) ``(a - alpha, b + beta)``."""
        return self.a - self.alpha, self.b + self.beta

    def cut(self, level):
        """The ``level``-cut ``(lo, hi)``, ``level`` in ``[0, 1]``: ``[a - (1-level) alpha, b + (1-level) beta]``."""
        lv = _arr(level)
        if np.any((lv < 0) | (lv > 1)):
            raise ValueError(f"cut level must be in [0, 1], got {level}")
        return self.a - (1.0 - lv) * self.alpha, self.b + (1.0 - lv) * self.beta

    def as_array(self) -> np.ndarray:
        """The parameters stacked on a last axis: shape ``shape + (4,)``, order ``a, b, alpha, beta``."""
        return np.stack([self.a, self.b, self.alpha, self.beta], axis=-1)

    def __getitem__(self, idx) -> "FuzzyNumber":
        return FuzzyNumber(self.a[idx], self.b[idx], self.alpha[idx], self.beta[idx])

    def __repr__(self) -> str:
        if self.a.ndim == 0:
            return f"FuzzyNumber({self.a:.6g}, {self.b:.6g}, {self.alpha:.6g}, {self.beta:.6g})"
        return f"FuzzyNumber(shape={self.shape})"

    def allclose(self, other: "FuzzyNumber", atol: float = 1e-12) -> bool:
        """True when all four parameters agree with ``other``'s to ``atol``."""
        return bool(np.allclose(self.as_array(), other.as_array(), atol=atol, rtol=0))

    # ----------------------------------------------------------------------- membership
    def membership(self, x) -> np.ndarray:
        """Membership degree of ``x`` (broadcast against the parameters), in ``[0, 1]``."""
        x = _arr(x)
        with np.errstate(divide="ignore", invalid="ignore"):
            rise = np.where(self.alpha > 0, (x - (self.a - self.alpha)) / self.alpha, 0.0)
            fall = np.where(self.beta > 0, ((self.b + self.beta) - x) / self.beta, 0.0)
        left = np.where(x >= self.a, 1.0, np.clip(rise, 0.0, 1.0))
        right = np.where(x <= self.b, 1.0, np.clip(fall, 0.0, 1.0))
        return np.minimum(left, right)

    # ----------------------------------------------------------------------- arithmetic
    @staticmethod
    def _coerce(other) -> "FuzzyNumber":
        return other if isinstance(other, FuzzyNumber) else FuzzyNumber.crisp(other)

    def __add__(self, other):
        n = self._coerce(other)
        return FuzzyNumber(self.a + n.a, self.b + n.b, self.alpha + n.alpha, self.beta + n.beta)

    __radd__ = __add__

    def __neg__(self):
        return FuzzyNumber(-self.b, -self.a, self.beta, self.alpha)

    def __sub__(self, other):
        n = self._coerce(other)
        return FuzzyNumber(self.a - n.b, self.b - n.a, self.alpha + n.beta, self.beta + n.alpha)

    def __rsub__(self, other):
        return self._coerce(other) - self

    def __mul__(self, other):
        n = self._coerce(other)
        clo, chi = _interval_mul(self.a, self.b, n.a, n.b)
        (s1, t1), (s2, t2) = self.support, n.support
        slo, shi = _interval_mul(s1, t1, s2, t2)
        return FuzzyNumber.from_cuts((clo, chi), (np.minimum(slo, clo), np.maximum(shi, chi)))

    __rmul__ = __mul__

    def reciprocal(self) -> "FuzzyNumber":
        """``1 / self``; ZeroDivisionError when the support ``[a - alpha, b + beta]`` holds 0."""
        slo, shi = self.support
        bad = (slo <= 0) & (shi >= 0)
        if np.any(bad):
            lo, hi = np.broadcast_to(slo, bad.shape)[bad], np.broadcast_to(shi, bad.shape)[bad]
            raise ZeroDivisionError(
                f"fuzzy division: the divisor's support [{lo.flat[0]:.6g}, {hi.flat[0]:.6g}] contains 0 "
                f"({int(bad.sum())} of {bad.size} divisor(s))")
        return FuzzyNumber.from_cuts((1.0 / self.b, 1.0 / self.a), (1.0 / shi, 1.0 / slo))

    def __truediv__(self, other):
        return self * self._coerce(other).reciprocal()

    def __rtruediv__(self, other):
        return self._coerce(other) * self.reciprocal()

    # ---------------------------------------------------------------------- comparisons
    def possibility(self, other: "FuzzyNumber") -> np.ndarray:
        """Height of the intersection ``sup_x min(mu_self(x), mu_other(x))`` (closed form), in ``[0, 1]``.

        Used to map a propagated fuzzy result back onto the states of a quantity space (Sec. II-D).
        """
        o = self._coerce(other)
        overlap_core = (self.a <= o.b) & (o.a <= self.b)

        def edge(left: FuzzyNumber, right: FuzzyNumber):
            # left's falling edge meets right's rising edge
            gap = (left.b + left.beta) - (right.a - right.alpha)
            den = left.beta + right.alpha
            with np.errstate(divide="ignore", invalid="ignore"):
                h = np.where(den > 0, gap / den, 0.0)
            return np.clip(h, 0.0, 1.0)

        h = np.where(self.b < o.a, edge(self, o), edge(o, self))
        return np.where(overlap_core, 1.0, h)


@dataclass(frozen=True)
class QuantitySpace:
    """``n`` fuzzy qualitative states on ``[0, 1]`` with the corrected eq. (6) (docs/paper-reading.md §2).

    ``alpha = 1 / (n (kappa0 + 1) - 1)``, core width ``kappa0 * alpha``; adjacent states cross at
    membership 0.5 at ``((kappa0 + 1) i - 1/2) alpha``, ``i = 1 .. n-1``. States are 1-based.
    """

    n: int
    kappa0: float = 5.0

    def __post_init__(self):
        if not (isinstance(self.n, (int, np.integer)) and not isinstance(self.n, bool) and self.n >= 2):
            raise ValueError(f"quantity space: n must be an integer >= 2, got {self.n!r}")
        if not (np.isfinite(self.kappa0) and self.kappa0 > 0):
            raise ValueError(f"quantity space: kappa0 must be > 0, got {self.kappa0!r}")

    @property
    def alpha(self) -> float:
        """Spread of every state (eq. 6 corrected): ``1 / (n (kappa0 + 1) - 1)``."""
        return 1.0 / (self.n * (self.kappa0 + 1.0) - 1.0)

    @property
    def params(self) -> np.ndarray:
        """The ``(n, 4)`` array of ``[a, b, alpha, beta]`` of the states, in order."""
        k, al, n = self.kappa0, self.alpha, self.n
        i = np.arange(1, n + 1, dtype=float)
        a = (k + 1.0) * (i - 1.0) * al
        b = ((k + 1.0) * i - 1.0) * al
        p = np.stack([a, b, np.full(n, al), np.full(n, al)], axis=1)
        p[0] = [0.0, k * al, 0.0, al]
        p[-1] = [1.0 - k * al, 1.0, al, 0.0]
        return p

    @property
    def states(self) -> tuple[FuzzyNumber, ...]:
        """The ``n`` states ``QS(1) .. QS(n)`` as :class:`FuzzyNumber`, in order."""
        return tuple(FuzzyNumber(*row) for row in self.params)

    def as_fuzzy(self) -> FuzzyNumber:
        """All states as one batched :class:`FuzzyNumber` of shape ``(n,)``."""
        p = self.params
        return FuzzyNumber(p[:, 0], p[:, 1], p[:, 2], p[:, 3])

    def crossings(self) -> np.ndarray:
        """The ``n - 1`` points where adjacent states cross at membership 0.5: ``((kappa0+1) i - 1/2) alpha``."""
        i = np.arange(1, self.n, dtype=float)
        return ((self.kappa0 + 1.0) * i - 0.5) * self.alpha

    def membership(self, x) -> np.ndarray:
        """Membership of ``x`` (normalised, any shape) in every state: shape ``x.shape + (n,)``."""
        return self.as_fuzzy().membership(_arr(x)[..., None])

    def state(self, x) -> np.ndarray:
        """1-based index of the state of largest membership of ``x`` (ties to the lower index).

        Equal to ``1 +`` the number of crossings strictly below ``x``, which is how it is computed.
        """
        return (np.searchsorted(self.crossings(), _arr(x), side="left") + 1).astype(np.int64)

    def state_membership(self, x, state=None) -> np.ndarray:
        """Membership degree of ``x`` in ``state`` (1-based; default: :meth:`state` of ``x``)."""
        x = _arr(x)
        s = self.state(x) if state is None else np.asarray(state)
        p = self.params[s - 1]
        return FuzzyNumber(p[..., 0], p[..., 1], p[..., 2], p[..., 3]).membership(x)

    def position(self, state) -> np.ndarray:
        """Normalised position of a state in ``(0, 1]`` (eq. 7): ``state / n``."""
        return np.asarray(state, dtype=float) / self.n


def quantity_space(n: int, kappa0: float = 5.0) -> QuantitySpace:
    """The quantity space of ``n`` states on ``[0, 1]`` (corrected eq. 6); ``n >= 2``, ``kappa0 > 0``."""
    return QuantitySpace(int(n) if isinstance(n, (int, np.integer)) else n, float(kappa0))
