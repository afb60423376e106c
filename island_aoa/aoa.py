"""The Arithmetic Optimization Algorithm's equations, as pure vectorised functions.

Abualigah et al., "The Arithmetic Optimization Algorithm", Computer Methods in
Applied Mechanics and Engineering 376 (2021) 113609, and the adaptive alpha of
the APAOA paper (eqs. 5-6).  Every function works on arrays with any leading
batch shape (``(n, d)`` for one island, ``(islands, n, d)`` for a stack) and
takes its random numbers as arguments.  The one module-level state is
:func:`step_scale`'s cache of the step scale per read-only bounds (at most 16
entries, holding the bounds it is keyed by); it changes no result, only how
often the scale is computed.

The choices made where the sources disagree are in ``docs/algorithm.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "AOAParams",
    "adaptive_alpha",
    "aoa_candidates",
    "moa",
    "mop",
    "step_scale",
]

#: machine epsilon; the "small number" of eqs. 3 and 6
EPSILON = float(np.finfo(float).eps)


@dataclass(frozen=True)
class AOAParams:
    """Static settings of AOA and APAOA (never changed by a run).

    Parameters
    ----------
    alpha : float
        The fixed sensitivity of MOP (eq. 2) when ``adaptive_alpha`` is off.
        The AOA paper uses 5.
    mu : float
        Step-scale control of eqs. 3-4.
    moa_min, moa_max : float
        Range of the Math Optimizer Accelerated function (eq. 1).
    adaptive_alpha : bool
        Use the per-individual alpha of eqs. 5-6 instead of ``alpha``.
    alpha_min, alpha_max : float
        Range of alpha' in eq. 5.
    epsilon : float
        The small number of eqs. 3 and 6.
    """

    alpha: float = 5.0
    mu: float = 0.499
    moa_min: float = 0.2
    moa_max: float = 1.0
    adaptive_alpha: bool = False
    alpha_min: float = 0.1
    alpha_max: float = 1.0
    epsilon: float = EPSILON

    def __post_init__(self) -> None:
        if not self.alpha > 0:
            raise ValueError(f"alpha must be > 0; got {self.alpha!r}")
        if not 0 <= self.moa_min <= self.moa_max <= 1:
            raise ValueError(
                f"need 0 <= moa_min <= moa_max <= 1; got moa_min={self.moa_min!r}, moa_max={self.moa_max!r}"
            )
        if not 0 <= self.alpha_min <= self.alpha_max <= 1:
            raise ValueError(
                f"need 0 <= alpha_min <= alpha_max <= 1; got alpha_min={self.alpha_min!r}, "
                f"alpha_max={self.alpha_max!r}"
            )
        if not self.epsilon > 0:
            raise ValueError(f"epsilon must be > 0; got {self.epsilon!r}")


def moa(t: int, maxiter: int, moa_min: float = 0.2, moa_max: float = 1.0) -> float:
    """Math Optimizer Accelerated at iteration ``t`` of ``maxiter`` (1-based)."""
    return moa_min + t * (moa_max - moa_min) / maxiter  # eq. 1


def mop(t: int, maxiter: int, alpha: float | np.ndarray) -> float | np.ndarray:
    """Math Optimizer Probability at iteration ``t`` of ``maxiter`` (1-based).

    ``alpha`` may be an array (one value per individual, eqs. 5-6); the result
    has its shape.
    """
    if not isinstance(alpha, np.ndarray) or alpha.ndim == 0:
        return 1.0 - (t / maxiter) ** (1.0 / np.asarray(alpha, dtype=float))  # eq. 2
    # the same operations, each into one buffer (alpha is a few dozen numbers per call)
    value = np.divide(1.0, alpha, dtype=float)
    np.power(t / maxiter, value, out=value)
    return np.subtract(1.0, value, out=value)


def adaptive_alpha(
    fitness: np.ndarray,
    alpha_min: float = 0.1,
    alpha_max: float = 1.0,
    epsilon: float = EPSILON,
) -> np.ndarray:
    """Per-individual alpha from the island's own fitness (eqs. 5-6).

    ``fitness`` has shape ``(..., n)``: the statistics f_min, f_avg, f_max are
    taken over the last axis (one island), over finite values only.

    Degenerate cases, chosen so that alpha is always finite and in
    ``[1 - alpha_max + epsilon, 1 - alpha_min + epsilon]``:

    * ``f_avg == f_min`` (this includes all fitness values equal): every
      ``f <= f_avg`` equals ``f_min``; its ratio is taken as 0, the limit of
      ``(f - f_min) / (f_avg - f_min)`` as ``f -> f_min``, so alpha' = alpha_min.
    * ``f_max == f_avg``: no ``f > f_avg`` exists, so the second branch is
      never used.
    * a non-finite ``f`` (NaN or +-inf): alpha' = alpha_min, as for the best
      and the worst finite individuals; it does not enter the statistics.
      An island with no finite value gives alpha' = alpha_min everywhere.
    """
    f = np.asarray(fitness, dtype=float)
    # The ufunc reductions are those of min/max/mean without their Python
    # wrappers (this runs once per iteration on a few dozen numbers).
    f_min = np.minimum.reduce(f, axis=-1, keepdims=True)
    f_max = np.maximum.reduce(f, axis=-1, keepdims=True)
    # Every value is finite if the sum of the islands' minima and maxima is (a NaN
    # propagates through min, max and the sum, an infinity makes it infinite or
    # NaN; a finite sum that overflows only sends the run to the general case,
    # which gives the same values).  Python's sum: a few numbers, and no warning.
    mins = f_min.ravel().tolist()
    if math.isfinite(sum(mins) + sum(f_max.ravel().tolist())):
        f_avg = np.add.reduce(f, axis=-1, keepdims=True)
        np.divide(f_avg, f.shape[-1], out=f_avg)
        # Below f_avg the ratio is (f - f_min) / (f_avg - f_min), above it
        # (f_max - f) / (f_max - f_avg), which is (f - f_max) / (f_avg - f_max)
        # bit for bit (negating both operands of a division is exact).  So one
        # reference per member, f_min or f_max, gives both branches.  A
        # denominator is 0 only below f_avg in an island where f_avg == f_min;
        # there f == f_min, and the numerator, +0.0, is kept as the ratio.  (The
        # difference of two unequal doubles is never 0, so no other island has
        # one, and most calls divide without a mask.)
        ref = np.where(f <= f_avg, f_min, f_max)
        ratio = np.subtract(f, ref)
        den = np.subtract(f_avg, ref, out=ref)
        if any(map(float.__eq__, f_avg.ravel().tolist(), mins)):
            np.divide(ratio, den, out=ratio, where=den != 0)
        else:
            np.divide(ratio, den, out=ratio)
    else:
        ratio = _ratio_general(f)
    # alpha' = alpha_min + (alpha_max - alpha_min) * ratio       eq. 5
    # alpha  = 1 - alpha' + epsilon                               eq. 6
    # (a ratio of -0.0, from 0 over a negative denominator, gives the alpha of +0.0)
    np.multiply(ratio, alpha_max - alpha_min, out=ratio)
    return np.subtract(1.0 - alpha_min + epsilon, ratio, out=ratio)


def _ratio_general(f: np.ndarray) -> np.ndarray:
    """The ratio of eq. 5 in [0, 1] for any values, non-finite ones and f_avg == f_min included."""
    if np.logical_and.reduce(np.isfinite(f), axis=None):
        f_min = np.minimum.reduce(f, axis=-1, keepdims=True)
        f_max = np.maximum.reduce(f, axis=-1, keepdims=True)
        f_avg = np.add.reduce(f, axis=-1, keepdims=True) / f.shape[-1]
    else:
        finite = np.isfinite(f)
        count = finite.sum(axis=-1, keepdims=True)
        f_min = np.where(finite, f, np.inf).min(axis=-1, keepdims=True)
        f_max = np.where(finite, f, -np.inf).max(axis=-1, keepdims=True)
        total = np.where(finite, f, 0.0).sum(axis=-1, keepdims=True)
        f_avg = np.divide(total, count, out=np.zeros_like(total), where=count > 0)
        # An island with no finite value: any common value gives every ratio 0.
        f_min, f_max = np.where(count > 0, f_min, 0.0), np.where(count > 0, f_max, 0.0)
        f = np.where(finite, f, f_min)  # ratio 0: alpha' = alpha_min
    below = f <= f_avg
    num = np.where(below, f - f_min, f_max - f)
    den = np.where(below, f_avg - f_min, f_max - f_avg)
    # Rounding is monotone, so 0 <= num <= den wherever den > 0: the ratio is
    # in [0, 1] without clipping, even where f_avg is rounded.
    return np.divide(num, den, out=np.zeros_like(num), where=den > 0)


#: step scales of read-only bounds, by identity: (lower, upper, mu) -> (lower, upper, scale)
_SCALES: dict[tuple[int, int, float], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}


def step_scale(lower: np.ndarray, upper: np.ndarray, mu: float) -> np.ndarray:
    """The step scale ``(upper - lower) * mu + lower`` of eqs. 3-4.

    A run asks for it every iteration with the same bounds; for read-only
    bounds that own their data (a :class:`~island_aoa.problem.Problem`'s do)
    it is computed once and kept while those arrays live (the cache holds
    them, so their ids stay theirs).

    Examples
    --------
    >>> step_scale(np.array([-10.0, 0.0]), np.array([10.0, 4.0]), 0.5)
    array([0., 2.])
    """
    fixed = (
        not (lower.flags.writeable or upper.flags.writeable) and lower.flags.owndata and upper.flags.owndata
    )
    if not fixed:
        return (upper - lower) * mu + lower
    key = (id(lower), id(upper), mu)
    hit = _SCALES.get(key)
    if hit is not None and hit[0] is lower and hit[1] is upper:
        return hit[2]
    scale = (upper - lower) * mu + lower
    scale.setflags(write=False)
    if len(_SCALES) >= 16:
        _SCALES.clear()
    _SCALES[key] = (lower, upper, scale)
    return scale


def aoa_candidates(
    best: np.ndarray,
    mop_value: float | np.ndarray,
    moa_value: float,
    r1: np.ndarray,
    r2: np.ndarray,
    r3: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    mu: float = 0.499,
    epsilon: float = EPSILON,
) -> np.ndarray:
    """New positions from the four arithmetic operators (eqs. 3-4), clipped.

    Parameters
    ----------
    best : ndarray, shape (..., 1, d)
        The island's best position, broadcast over its individuals.
    mop_value : float or ndarray, shape (..., n, 1)
        MOP (eq. 2), one value per individual when alpha is adaptive.
    moa_value : float
        MOA (eq. 1).
    r1, r2, r3 : ndarray, shape (..., n, d)
        Uniform [0, 1) numbers, one per (individual, dimension).  ``r1 > MOA``
        selects exploration (division or multiplication, chosen by ``r2``),
        otherwise exploitation (subtraction or addition, chosen by ``r3``).
    lower, upper : ndarray, shape (d,)
        The bounds; they also set the step scale ``(upper - lower) * mu + lower``.

    Returns
    -------
    ndarray, shape (..., n, d)
        Candidate positions, clipped to the bounds.

    Examples
    --------
    >>> import numpy as np
    >>> best = np.array([[1.0, -2.0]])
    >>> r = np.array([[0.9, 0.1]])           # r1 > MOA in dim 0, < MOA in dim 1
    >>> aoa_candidates(best, 0.5, 0.5, r, np.array([[0.2, 0.2]]), np.array([[0.2, 0.2]]),
    ...                np.array([-10.0, -10.0]), np.array([10.0, 10.0]), mu=0.5)
    array([[ 0., -2.]])
    """
    scale = step_scale(lower, upper, mu)
    step = mop_value * scale
    explore = best * np.where(r2 < 0.5, scale / (mop_value + epsilon), step)  # eq. 3
    # eq. 4, best - step where r3 < 0.5 and best + step elsewhere, with the sign
    # as a factor: r3 - 0.5 is negative exactly where r3 < 0.5 (+0.0 at 0.5), and
    # a product with +-1 is exact, so the bits are those of a select on r3 < 0.5,
    # without a select's branch on a random mask (the dearest call of the step).
    exploit = best + step * np.copysign(1.0, r3 - 0.5)
    out = np.where(r1 > moa_value, explore, exploit)
    return np.minimum(np.maximum(out, lower, out=out), upper, out=out)
