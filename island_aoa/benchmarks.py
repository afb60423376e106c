"""The classic 23-function benchmark suite F1–F23, vectorised.

The functions follow the standard definitions of Yao, Liu & Lin (1999),
"Evolutionary programming made faster", IEEE Trans. Evol. Comput. 3(2),
as used by the Arithmetic Optimization Algorithm paper (Abualigah et al.,
2021) and the Grey Wolf Optimizer code base.  They are *not* the formulas as
typeset in Tables 1–3 of the APAOA paper, which contain misprints; see
``docs/benchmarks.md`` for the list of differences.

* F1–F7 are unimodal and F8–F13 multimodal; both groups scale to any
  dimension (30 by default, as in the paper).
* F14–F23 are low-dimensional multimodal functions of fixed dimension.

Every objective maps an ``(n, d)`` array, one point per row, to the ``(n,)``
array of values, with no Python loop over rows or coordinates; a row's value
depends neither on the other rows nor on the memory layout of the array, bit
for bit.  F7 is noisy: it is called as ``f(X, rng)`` and draws its noise from
``rng`` only.

:data:`BENCHMARKS` holds the 23 problems at the paper's dimensions;
:func:`get_benchmark` builds one at another dimension, optionally shifted;
:data:`BENCHMARK_INFO` describes each function.

The minima of F1–F7 and F9–F13 are exact.  Those of F8 and F14–F23 were
computed: the literature minimiser was polished with
``scipy.optimize.minimize`` (Nelder–Mead) and refined by solving
``grad f = 0`` with ``mpmath.findroot`` at 40 significant digits; the stored
``x_min`` and ``f_min`` are that root and the value there, rounded to double
precision.  Repeated ``scipy.optimize.differential_evolution`` runs on each
box found nothing lower.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .problem import Problem

__all__ = [
    "BENCHMARKS",
    "BENCHMARK_INFO",
    "BenchmarkInfo",
    "ShiftedFunction",
    "ackley",
    "branin",
    "get_benchmark",
    "goldstein_price",
    "griewank",
    "hartmann_3",
    "hartmann_6",
    "kowalik",
    "penalized_1",
    "penalized_2",
    "quartic",
    "quartic_with_noise",
    "random_shift",
    "rastrigin",
    "rosenbrock",
    "schwefel_1_2",
    "schwefel_2_21",
    "schwefel_2_22",
    "schwefel_2_26",
    "shekel_5",
    "shekel_7",
    "shekel_10",
    "shekel_foxholes",
    "six_hump_camel",
    # the objectives themselves
    "sphere",
    "step",
]

DEFAULT_DIM = 30


def _frozen(values: Any) -> np.ndarray:
    array = np.array(values, dtype=float)
    array.setflags(write=False)
    return array


def _points(X: Any, dim: int | None = None, name: str = "") -> np.ndarray:
    """``X`` as a C-ordered float array of shape ``(n, d)`` (``d = dim`` if given).

    Copying a non-C-ordered input keeps every reduction running along
    contiguous rows, so a row's value does not depend on the layout of ``X``.
    """
    X = np.ascontiguousarray(X, dtype=float)
    if X.ndim != 2:
        raise ValueError(f"X must have shape (n, d), one point per row; got shape {X.shape}")
    if dim is not None and X.shape[1] != dim:
        raise ValueError(
            f"{name} is defined for {dim} variables: X must have shape (n, {dim}); got shape {X.shape}"
        )
    return X


# ---------------------------------------------------------------------------
# F1–F7: unimodal, any dimension
# ---------------------------------------------------------------------------


def sphere(X: np.ndarray) -> np.ndarray:
    r"""F1, sphere: :math:`\sum_{i=1}^{d} x_i^2`."""
    X = _points(X)
    return np.add.reduce(X**2, axis=1)  # np.sum's reduction, without its Python wrapper


def schwefel_2_22(X: np.ndarray) -> np.ndarray:
    r"""F2, Schwefel's problem 2.22: :math:`\sum_i |x_i| + \prod_i |x_i|`."""
    X = _points(X)
    magnitude = np.abs(X)
    return np.sum(magnitude, axis=1) + np.prod(magnitude, axis=1)


def schwefel_1_2(X: np.ndarray) -> np.ndarray:
    r"""F3, Schwefel's problem 1.2: :math:`\sum_{i=1}^{d} (\sum_{j=1}^{i} x_j)^2`."""
    X = _points(X)
    return np.sum(np.cumsum(X, axis=1) ** 2, axis=1)


def schwefel_2_21(X: np.ndarray) -> np.ndarray:
    r"""F4, Schwefel's problem 2.21: :math:`\max_i |x_i|`."""
    X = _points(X)
    return np.max(np.abs(X), axis=1)


def rosenbrock(X: np.ndarray) -> np.ndarray:
    r"""F5, generalised Rosenbrock.

    :math:`\sum_{i=1}^{d-1} [100 (x_{i+1} - x_i^2)^2 + (x_i - 1)^2]`; it needs
    ``d >= 2`` (for ``d = 1`` the sum is empty).
    """
    X = _points(X)
    head, tail = X[:, :-1], X[:, 1:]
    return np.sum(100.0 * (tail - head**2) ** 2 + (head - 1.0) ** 2, axis=1)


def step(X: np.ndarray) -> np.ndarray:
    r"""F6, step function: :math:`\sum_i \lfloor x_i + 0.5 \rfloor^2`.

    Its minimum 0 is attained on the whole cube :math:`[-0.5, 0.5)^d`.
    """
    X = _points(X)
    return np.sum(np.floor(X + 0.5) ** 2, axis=1)


def quartic(X: np.ndarray) -> np.ndarray:
    r"""The noise-free part of F7: :math:`\sum_{i=1}^{d} i\, x_i^4`."""
    X = _points(X)
    weights = np.arange(1, X.shape[1] + 1, dtype=float)
    return np.sum(weights * X**4, axis=1)


def quartic_with_noise(X: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    r"""F7, quartic with noise: :math:`\sum_{i=1}^{d} i\, x_i^4 + U[0, 1)`.

    Parameters
    ----------
    X : ndarray, shape (n, d)
        One point per row.
    rng : numpy.random.Generator
        Source of the noise; one ``rng.random(n)`` call draws one value per row,
        in row order.  The global numpy generator is never used.

    Returns
    -------
    ndarray, shape (n,)
        The noisy values.  At the minimiser ``x = 0`` the noise-free value is 0
        and the noisy value lies in ``[0, 1)``.
    """
    X = _points(X)
    return quartic(X) + rng.random(X.shape[0])


# ---------------------------------------------------------------------------
# F8–F13: multimodal, any dimension
# ---------------------------------------------------------------------------


def schwefel_2_26(X: np.ndarray) -> np.ndarray:
    r"""F8, Schwefel's problem 2.26: :math:`\sum_i -x_i \sin\sqrt{|x_i|}`.

    On :math:`[-500, 500]^d` its minimum is :math:`-418.98288727243370\, d` at
    :math:`x_i = 420.96874635998202`.  Outside that box it takes lower values
    (each coordinate term falls below its in-box minimum for
    :math:`x_i < -525.0963` or :math:`x_i > 666.2994`), which is why
    :func:`get_benchmark` limits the shifts it accepts for F8.
    """
    X = _points(X)
    return np.sum(-X * np.sin(np.sqrt(np.abs(X))), axis=1)


def rastrigin(X: np.ndarray) -> np.ndarray:
    r"""F9, generalised Rastrigin: :math:`\sum_i [x_i^2 - 10 \cos(2\pi x_i) + 10]`."""
    X = _points(X)
    return np.sum(X**2 - 10.0 * np.cos(2.0 * np.pi * X) + 10.0, axis=1)


def ackley(X: np.ndarray) -> np.ndarray:
    r"""F10, Ackley.

    :math:`-20 \exp(-0.2 \sqrt{\tfrac1d \sum_i x_i^2})
    - \exp(\tfrac1d \sum_i \cos 2\pi x_i) + 20 + e`.
    """
    X = _points(X)
    dim = X.shape[1]
    root_mean_square = np.sqrt(np.sum(X**2, axis=1) / dim)
    mean_cosine = np.sum(np.cos(2.0 * np.pi * X), axis=1) / dim
    return -20.0 * np.exp(-0.2 * root_mean_square) - np.exp(mean_cosine) + 20.0 + np.e


def griewank(X: np.ndarray) -> np.ndarray:
    r"""F11, Griewank: :math:`\tfrac{1}{4000}\sum_i x_i^2 - \prod_i \cos(x_i/\sqrt{i}) + 1`."""
    X = _points(X)
    root_index = np.sqrt(np.arange(1, X.shape[1] + 1, dtype=float))
    return np.sum(X**2, axis=1) / 4000.0 - np.prod(np.cos(X / root_index), axis=1) + 1.0


def _penalty(X: np.ndarray, a: float, k: float, m: int) -> np.ndarray:
    r"""Boundary penalty :math:`\sum_i u(x_i, a, k, m)` of F12 and F13.

    :math:`u = k (x - a)^m` for :math:`x > a`, :math:`k (-x - a)^m` for
    :math:`x < -a`, and 0 on :math:`[-a, a]`.
    """
    excess = np.maximum(np.abs(X) - a, 0.0)
    return np.sum(k * excess**m, axis=1)


def penalized_1(X: np.ndarray) -> np.ndarray:
    r"""F12, generalised penalized function 1.

    .. math::

        \frac{\pi}{d}\Big\{10 \sin^2(\pi y_1)
        + \sum_{i=1}^{d-1} (y_i - 1)^2 [1 + 10 \sin^2(\pi y_{i+1})]
        + (y_d - 1)^2\Big\} + \sum_{i=1}^{d} u(x_i, 10, 100, 4),

    with :math:`y_i = 1 + (x_i + 1)/4`.
    """
    X = _points(X)
    dim = X.shape[1]
    Y = 1.0 + (X + 1.0) / 4.0
    ripple = np.sum((Y[:, :-1] - 1.0) ** 2 * (1.0 + 10.0 * np.sin(np.pi * Y[:, 1:]) ** 2), axis=1)
    core = 10.0 * np.sin(np.pi * Y[:, 0]) ** 2 + ripple + (Y[:, -1] - 1.0) ** 2
    return np.pi / dim * core + _penalty(X, 10.0, 100.0, 4)


def penalized_2(X: np.ndarray) -> np.ndarray:
    r"""F13, generalised penalized function 2.

    .. math::

        0.1\Big\{\sin^2(3\pi x_1)
        + \sum_{i=1}^{d-1} (x_i - 1)^2 [1 + \sin^2(3\pi x_{i+1})]
        + (x_d - 1)^2 [1 + \sin^2(2\pi x_d)]\Big\}
        + \sum_{i=1}^{d} u(x_i, 5, 100, 4).
    """
    X = _points(X)
    ripple = np.sum((X[:, :-1] - 1.0) ** 2 * (1.0 + np.sin(3.0 * np.pi * X[:, 1:]) ** 2), axis=1)
    last = X[:, -1]
    core = (
        np.sin(3.0 * np.pi * X[:, 0]) ** 2
        + ripple
        + (last - 1.0) ** 2 * (1.0 + np.sin(2.0 * np.pi * last) ** 2)
    )
    return 0.1 * core + _penalty(X, 5.0, 100.0, 4)


# ---------------------------------------------------------------------------
# F14–F23: multimodal, fixed dimension
# ---------------------------------------------------------------------------

# Shekel's foxholes: the 25 holes on the 5 x 5 grid {-32, -16, 0, 16, 32}^2,
# first coordinate varying fastest (a_1j, a_2j of Yao et al.), one hole per row.
_FOXHOLE_GRID = np.array([-32.0, -16.0, 0.0, 16.0, 32.0])
_FOXHOLES = _frozen(np.column_stack([np.tile(_FOXHOLE_GRID, 5), np.repeat(_FOXHOLE_GRID, 5)]))
_FOXHOLE_INDEX = _frozen(np.arange(1, 26))


def shekel_foxholes(X: np.ndarray) -> np.ndarray:
    r"""F14, Shekel's foxholes (2 variables).

    :math:`\big[\tfrac{1}{500} + \sum_{j=1}^{25} 1 / (j + \sum_{i=1}^{2}
    (x_i - a_{ij})^6)\big]^{-1}`, the holes :math:`a_{\cdot j}` on the grid
    :math:`\{-32, -16, 0, 16, 32\}^2`.
    """
    X = _points(X, 2, "shekel_foxholes (F14)")
    sixth_powers = np.sum((X[:, None, :] - _FOXHOLES) ** 6, axis=2)
    return 1.0 / (1.0 / 500.0 + np.sum(1.0 / (_FOXHOLE_INDEX + sixth_powers), axis=1))


_KOWALIK_A = _frozen([0.1957, 0.1947, 0.1735, 0.1600, 0.0844, 0.0627, 0.0456, 0.0342, 0.0323, 0.0235, 0.0246])
_KOWALIK_B = _frozen(1.0 / np.array([0.25, 0.5, 1.0, 2.0, 4.0, 6.0, 8.0, 10.0, 12.0, 14.0, 16.0]))


def kowalik(X: np.ndarray) -> np.ndarray:
    r"""F15, Kowalik's least-squares fit (4 variables).

    :math:`\sum_{i=1}^{11} \big[a_i - \frac{x_1 (b_i^2 + b_i x_2)}{b_i^2 + b_i x_3 + x_4}\big]^2`,
    with :math:`1/b_i = 0.25, 0.5, 1, 2, 4, \dots, 16`.  The value is ``inf``
    (or ``nan`` where the numerator vanishes too) on the measure-zero set where
    a denominator is 0.
    """
    X = _points(X, 4, "kowalik (F15)")
    x1, x2, x3, x4 = (X[:, [j]] for j in range(4))
    b = _KOWALIK_B
    model = x1 * (b**2 + b * x2) / (b**2 + b * x3 + x4)
    return np.sum((_KOWALIK_A - model) ** 2, axis=1)


def six_hump_camel(X: np.ndarray) -> np.ndarray:
    r"""F16, six-hump camel back: :math:`4x_1^2 - 2.1x_1^4 + x_1^6/3 + x_1x_2 - 4x_2^2 + 4x_2^4`."""
    X = _points(X, 2, "six_hump_camel (F16)")
    x1, x2 = X[:, 0], X[:, 1]
    return 4.0 * x1**2 - 2.1 * x1**4 + x1**6 / 3.0 + x1 * x2 - 4.0 * x2**2 + 4.0 * x2**4


def branin(X: np.ndarray) -> np.ndarray:
    r"""F17, Branin.

    :math:`(x_2 - \frac{5.1}{4\pi^2} x_1^2 + \frac{5}{\pi} x_1 - 6)^2
    + 10 (1 - \frac{1}{8\pi}) \cos x_1 + 10`; its minimum :math:`5/(4\pi)` is
    attained at :math:`(-\pi, 12.275)`, :math:`(\pi, 2.275)` and
    :math:`(3\pi, 2.475)`.
    """
    X = _points(X, 2, "branin (F17)")
    x1, x2 = X[:, 0], X[:, 1]
    valley = x2 - 5.1 / (4.0 * np.pi**2) * x1**2 + 5.0 / np.pi * x1 - 6.0
    return valley**2 + 10.0 * (1.0 - 1.0 / (8.0 * np.pi)) * np.cos(x1) + 10.0


def goldstein_price(X: np.ndarray) -> np.ndarray:
    r"""F18, Goldstein–Price.

    :math:`[1 + (x_1 + x_2 + 1)^2 (19 - 14x_1 + 3x_1^2 - 14x_2 + 6x_1x_2 + 3x_2^2)]
    \times [30 + (2x_1 - 3x_2)^2 (18 - 32x_1 + 12x_1^2 + 48x_2 - 36x_1x_2 + 27x_2^2)]`.
    """
    X = _points(X, 2, "goldstein_price (F18)")
    x1, x2 = X[:, 0], X[:, 1]
    first = 1.0 + (x1 + x2 + 1.0) ** 2 * (
        19.0 - 14.0 * x1 + 3.0 * x1**2 - 14.0 * x2 + 6.0 * x1 * x2 + 3.0 * x2**2
    )
    second = 30.0 + (2.0 * x1 - 3.0 * x2) ** 2 * (
        18.0 - 32.0 * x1 + 12.0 * x1**2 + 48.0 * x2 - 36.0 * x1 * x2 + 27.0 * x2**2
    )
    return first * second


_HARTMANN_C = _frozen([1.0, 1.2, 3.0, 3.2])
_HARTMANN_3_A = _frozen([[3.0, 10.0, 30.0], [0.1, 10.0, 35.0], [3.0, 10.0, 30.0], [0.1, 10.0, 35.0]])
_HARTMANN_3_P = _frozen(
    [
        [0.3689, 0.1170, 0.2673],
        [0.4699, 0.4387, 0.7470],
        [0.1091, 0.8732, 0.5547],
        [0.03815, 0.5743, 0.8828],
    ]
)
_HARTMANN_6_A = _frozen(
    [
        [10.0, 3.0, 17.0, 3.5, 1.7, 8.0],
        [0.05, 10.0, 17.0, 0.1, 8.0, 14.0],
        [3.0, 3.5, 1.7, 10.0, 17.0, 8.0],
        [17.0, 8.0, 0.05, 10.0, 0.1, 14.0],
    ]
)
# p_32 = 0.1451 as in Yao et al. (1999) and Dixon & Szego (1978); some copies of
# the Grey Wolf Optimizer code have 0.1415, which moves the minimum to -3.32200.
_HARTMANN_6_P = _frozen(
    [
        [0.1312, 0.1696, 0.5569, 0.0124, 0.8283, 0.5886],
        [0.2329, 0.4135, 0.8307, 0.3736, 0.1004, 0.9991],
        [0.2348, 0.1451, 0.3522, 0.2883, 0.3047, 0.6650],
        [0.4047, 0.8828, 0.8732, 0.5743, 0.1091, 0.0381],
    ]
)


def _hartmann(X: np.ndarray, a: np.ndarray, p: np.ndarray) -> np.ndarray:
    r""":math:`-\sum_{i=1}^{4} c_i \exp(-\sum_j a_{ij} (x_j - p_{ij})^2)`."""
    exponents = np.sum(a * (X[:, None, :] - p) ** 2, axis=2)
    return -np.sum(_HARTMANN_C * np.exp(-exponents), axis=1)


def hartmann_3(X: np.ndarray) -> np.ndarray:
    r"""F19, Hartmann's 3-variable function on :math:`[0, 1]^3`."""
    X = _points(X, 3, "hartmann_3 (F19)")
    return _hartmann(X, _HARTMANN_3_A, _HARTMANN_3_P)


def hartmann_6(X: np.ndarray) -> np.ndarray:
    r"""F20, Hartmann's 6-variable function on :math:`[0, 1]^6`."""
    X = _points(X, 6, "hartmann_6 (F20)")
    return _hartmann(X, _HARTMANN_6_A, _HARTMANN_6_P)


_SHEKEL_A = _frozen(
    [
        [4.0, 4.0, 4.0, 4.0],
        [1.0, 1.0, 1.0, 1.0],
        [8.0, 8.0, 8.0, 8.0],
        [6.0, 6.0, 6.0, 6.0],
        [3.0, 7.0, 3.0, 7.0],
        [2.0, 9.0, 2.0, 9.0],
        [5.0, 5.0, 3.0, 3.0],
        [8.0, 1.0, 8.0, 1.0],
        [6.0, 2.0, 6.0, 2.0],
        [7.0, 3.6, 7.0, 3.6],
    ]
)
_SHEKEL_C = _frozen([0.1, 0.2, 0.2, 0.4, 0.4, 0.6, 0.3, 0.7, 0.5, 0.5])


def _shekel(X: np.ndarray, holes: int, name: str) -> np.ndarray:
    r""":math:`-\sum_{i=1}^{m} [(x - a_i)\cdot(x - a_i) + c_i]^{-1}` over the first ``m`` holes."""
    X = _points(X, 4, name)
    squared_distances = np.sum((X[:, None, :] - _SHEKEL_A[:holes]) ** 2, axis=2)
    return -np.sum(1.0 / (squared_distances + _SHEKEL_C[:holes]), axis=1)


def shekel_5(X: np.ndarray) -> np.ndarray:
    """F21, Shekel's function with 5 holes on ``[0, 10]^4``."""
    return _shekel(X, 5, "shekel_5 (F21)")


def shekel_7(X: np.ndarray) -> np.ndarray:
    """F22, Shekel's function with 7 holes on ``[0, 10]^4``."""
    return _shekel(X, 7, "shekel_7 (F22)")


def shekel_10(X: np.ndarray) -> np.ndarray:
    """F23, Shekel's function with 10 holes on ``[0, 10]^4``."""
    return _shekel(X, 10, "shekel_10 (F23)")


# ---------------------------------------------------------------------------
# Registry
# ---------------------------------------------------------------------------

UNIMODAL = "unimodal"
MULTIMODAL = "multimodal"
FIXED_DIMENSION_MULTIMODAL = "fixed-dimension multimodal"


@dataclass(frozen=True)
class BenchmarkInfo:
    """What defines one benchmark function, independent of its dimension.

    Attributes
    ----------
    name : str
        ``"F1"`` … ``"F23"``.
    title : str
        The function's usual name.
    kind : str
        ``"unimodal"``, ``"multimodal"`` or ``"fixed-dimension multimodal"``,
        the grouping of Yao et al. (1999) and of the paper's Tables 1–3.
    function : callable
        The vectorised objective, ``function(X)`` (``function(X, rng)`` if
        ``noisy``).
    lower, upper : tuple of float
        The search box: one value for every coordinate of a scalable function,
        one value per coordinate otherwise.
    f_min : float
        The global minimum on the box; for F8 the minimum *per coordinate*
        (see ``f_min_per_coordinate``).
    minimisers : tuple of tuple of float
        Known global minimisers; the first is the problem's ``x_min``.  For a
        scalable function each is a single value repeated in every coordinate.
    dim : int or None
        The fixed dimension, or None for a scalable function.
    min_dim : int
        The smallest dimension a scalable function is defined for.
    noisy : bool
        The function draws random numbers from the generator it is given.
    f_min_per_coordinate : bool
        ``f_min`` is per coordinate: the minimum is ``f_min * dim``.
    f_min_holds_on : tuple of float or None
        A per-coordinate interval of arguments outside which the function takes
        values below ``f_min``; shifts are limited so that a shifted problem only
        evaluates the function inside it.  None when ``f_min`` is a lower bound
        everywhere.
    """

    name: str
    title: str
    kind: str
    function: Callable[..., np.ndarray]
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    f_min: float
    minimisers: tuple[tuple[float, ...], ...]
    dim: int | None = None
    min_dim: int = 1
    noisy: bool = False
    f_min_per_coordinate: bool = False
    f_min_holds_on: tuple[float, float] | None = None

    @property
    def scalable(self) -> bool:
        """True for F1–F13, which take any dimension."""
        return self.dim is None

    @property
    def default_dim(self) -> int:
        """The paper's dimension: 30 for a scalable function, else its own."""
        return DEFAULT_DIM if self.dim is None else self.dim


def _scalable(
    name: str,
    title: str,
    kind: str,
    function: Callable[..., np.ndarray],
    bound: float,
    f_min: float,
    x_min: float,
    **extra: Any,
) -> BenchmarkInfo:
    return BenchmarkInfo(name, title, kind, function, (-bound,), (bound,), f_min, ((x_min,),), **extra)


def _fixed(
    name: str,
    title: str,
    function: Callable[..., np.ndarray],
    lower: float | Sequence[float],
    upper: float | Sequence[float],
    f_min: float,
    *minimisers: Sequence[float],
) -> BenchmarkInfo:
    dim = len(minimisers[0])

    def per_dimension(bound: float | Sequence[float]) -> tuple[float, ...]:
        return tuple(bound) if isinstance(bound, Sequence) else (bound,) * dim

    return BenchmarkInfo(
        name,
        title,
        FIXED_DIMENSION_MULTIMODAL,
        function,
        per_dimension(lower),
        per_dimension(upper),
        f_min,
        tuple(tuple(m) for m in minimisers),
        dim=dim,
    )


# Minimum of -t sin(sqrt|t|) over [-500, 500], at t = 420.96874635998202.
SCHWEFEL_2_26_MIN_PER_COORDINATE = -418.9828872724337
# Below -525.09626... and above 666.29944... the term -t sin(sqrt|t|) drops
# under its in-box minimum (roots of -t sin(sqrt|t|) = -418.98...), rounded inwards.
_SCHWEFEL_2_26_INTERVAL = (-525.0962, 666.2994)

BENCHMARK_INFO: dict[str, BenchmarkInfo] = {
    info.name: info
    for info in (
        _scalable("F1", "sphere", UNIMODAL, sphere, 100.0, 0.0, 0.0),
        _scalable("F2", "Schwefel 2.22", UNIMODAL, schwefel_2_22, 10.0, 0.0, 0.0),
        _scalable("F3", "Schwefel 1.2", UNIMODAL, schwefel_1_2, 100.0, 0.0, 0.0),
        _scalable("F4", "Schwefel 2.21", UNIMODAL, schwefel_2_21, 100.0, 0.0, 0.0),
        _scalable("F5", "Rosenbrock", UNIMODAL, rosenbrock, 30.0, 0.0, 1.0, min_dim=2),
        _scalable("F6", "step", UNIMODAL, step, 100.0, 0.0, 0.0),
        _scalable("F7", "quartic with noise", UNIMODAL, quartic_with_noise, 1.28, 0.0, 0.0, noisy=True),
        _scalable(
            "F8",
            "Schwefel 2.26",
            MULTIMODAL,
            schwefel_2_26,
            500.0,
            SCHWEFEL_2_26_MIN_PER_COORDINATE,
            420.96874635998205,
            f_min_per_coordinate=True,
            f_min_holds_on=_SCHWEFEL_2_26_INTERVAL,
        ),
        _scalable("F9", "Rastrigin", MULTIMODAL, rastrigin, 5.12, 0.0, 0.0),
        _scalable("F10", "Ackley", MULTIMODAL, ackley, 32.0, 0.0, 0.0),
        _scalable("F11", "Griewank", MULTIMODAL, griewank, 600.0, 0.0, 0.0),
        _scalable("F12", "penalized 1", MULTIMODAL, penalized_1, 50.0, 0.0, -1.0),
        _scalable("F13", "penalized 2", MULTIMODAL, penalized_2, 50.0, 0.0, 1.0),
        # Yao et al. and the Grey Wolf Optimizer code use [-65.536, 65.536]^2.
        _fixed(
            "F14",
            "Shekel's foxholes",
            shekel_foxholes,
            -65.536,
            65.536,
            0.9980038377944502,
            (-31.97833483565697, -31.978334837300796),
        ),
        _fixed(
            "F15",
            "Kowalik",
            kowalik,
            -5.0,
            5.0,
            0.00030748598780560606,
            (0.1928334529825086, 0.19083623878262915, 0.12311729627785713, 0.13576598998153702),
        ),
        _fixed(
            "F16",
            "six-hump camel back",
            six_hump_camel,
            -5.0,
            5.0,
            -1.0316284534898774,
            (0.08984201310031806, -0.7126564030207396),
            (-0.08984201310031806, 0.7126564030207396),
        ),
        _fixed(
            "F17",
            "Branin",
            branin,
            (-5.0, 0.0),
            (10.0, 15.0),
            0.3978873577297383,
            (np.pi, 2.275),
            (-np.pi, 12.275),
            (3 * np.pi, 2.475),
        ),
        _fixed("F18", "Goldstein-Price", goldstein_price, -2.0, 2.0, 3.0, (0.0, -1.0)),
        _fixed(
            "F19",
            "Hartmann 3",
            hartmann_3,
            0.0,
            1.0,
            -3.8627821478207554,
            (0.11461433858967197, 0.5556488499718569, 0.8525469535208657),
        ),
        _fixed(
            "F20",
            "Hartmann 6",
            hartmann_6,
            0.0,
            1.0,
            -3.3223680114155147,
            (
                0.20168951100670543,
                0.15001069182345797,
                0.476873974221897,
                0.2753324304940561,
                0.31165161660011326,
                0.6573005340656203,
            ),
        ),
        _fixed(
            "F21",
            "Shekel 5",
            shekel_5,
            0.0,
            10.0,
            -10.153199679058227,
            (4.000037152819676, 4.00013327659156, 4.000037152819676, 4.00013327659156),
        ),
        _fixed(
            "F22",
            "Shekel 7",
            shekel_7,
            0.0,
            10.0,
            -10.40294056681866,
            (4.000572916185823, 4.000689366185305, 3.9994897088591506, 3.9996061588586316),
        ),
        _fixed(
            "F23",
            "Shekel 10",
            shekel_10,
            0.0,
            10.0,
            -10.536409816692043,
            (4.000746531592046, 4.000592934138532, 3.9996633980403224, 3.9995098005868077),
        ),
    )
}


class ShiftedFunction:
    """``function(X - shift)``: a benchmark with its landscape moved by ``shift``.

    A module-level class rather than a closure, so that a shifted problem
    pickles with the standard :mod:`pickle` module.

    Parameters
    ----------
    function : callable
        A vectorised objective ``function(X, *args)``.
    shift : array_like, shape (d,)
        Added to the minimiser.
    """

    def __init__(self, function: Callable[..., np.ndarray], shift: Any):
        self.function = function
        self.shift = _frozen(shift)

    def __call__(self, X: np.ndarray, *args: Any) -> np.ndarray:
        """Values ``(n,)`` of the shifted function at the rows of ``X``."""
        # *args carries the generator of a noisy objective through unchanged.
        return self.function(X - self.shift, *args)

    def __repr__(self) -> str:
        return f"ShiftedFunction({getattr(self.function, '__name__', self.function)!r}, shift={self.shift!r})"


def _lookup(name: Any) -> BenchmarkInfo:
    key = name.upper() if isinstance(name, str) else None
    if key not in BENCHMARK_INFO:
        known = ", ".join(BENCHMARK_INFO)
        raise ValueError(f"name: unknown benchmark {name!r}; the known names are {known} (case-insensitive)")
    return BENCHMARK_INFO[key]


def _resolve_dim(info: BenchmarkInfo, dim: Any) -> int:
    if dim is None:
        return info.default_dim
    if isinstance(dim, bool) or not isinstance(dim, (int, np.integer)):
        raise ValueError(f"dim must be None or an integer >= 1; got {dim!r} ({type(dim).__name__})")
    dim = int(dim)
    if dim < 1:
        raise ValueError(f"dim must be None or an integer >= 1; got {dim}")
    if info.dim is not None and dim != info.dim:
        raise ValueError(
            f"dim: {info.name} ({info.title}) has the fixed dimension {info.dim}; dim must be "
            f"None or {info.dim}, got {dim}. Only F1-F13 take another dimension"
        )
    if dim < info.min_dim:
        raise ValueError(f"dim: {info.name} ({info.title}) needs dim >= {info.min_dim}; got {dim}")
    return dim


def _box(info: BenchmarkInfo, dim: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    lower = np.broadcast_to(np.array(info.lower), (dim,)).astype(float)
    upper = np.broadcast_to(np.array(info.upper), (dim,)).astype(float)
    x_min = np.broadcast_to(np.array(info.minimisers[0]), (dim,)).astype(float)
    return lower, upper, x_min


def _allowed_shift(info: BenchmarkInfo, dim: int) -> tuple[np.ndarray, np.ndarray]:
    """Per-coordinate range of shifts whose problem still has minimum ``f_min``.

    The shifted minimiser must stay in the box and, for F8, the shifted problem
    must only evaluate the function where ``f_min`` is a lower bound.
    """
    lower, upper, x_min = _box(info, dim)
    low, high = lower - x_min, upper - x_min
    if info.f_min_holds_on is not None:
        start, stop = info.f_min_holds_on
        low = np.maximum(low, upper - stop)  # upper - shift <= stop
        high = np.minimum(high, lower - start)  # lower - shift >= start
    return low, high


def _check_shift(info: BenchmarkInfo, dim: int, shift: Any) -> np.ndarray:
    try:
        shift = np.array(shift, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"shift must be an array of {dim} numbers; got {shift!r}") from exc
    if shift.shape != (dim,):
        raise ValueError(
            f"shift must have shape ({dim},) for {info.name} at dim={dim}; got shape {shift.shape}"
        )
    if not np.all(np.isfinite(shift)):
        raise ValueError(f"shift must be finite; got {shift}")
    lower, upper, x_min = _box(info, dim)
    outside = np.flatnonzero((x_min + shift < lower) | (x_min + shift > upper))
    if outside.size:
        j = int(outside[0])
        raise ValueError(
            f"shift moves the minimiser of {info.name} out of its box: coordinate {j} of "
            f"x_min + shift is {x_min[j] + shift[j]:.10g}, outside [{lower[j]:.10g}, {upper[j]:.10g}]; "
            f"shift[{j}] must lie in [{lower[j] - x_min[j]:.10g}, {upper[j] - x_min[j]:.10g}]"
        )
    low, high = _allowed_shift(info, dim)
    outside = np.flatnonzero((shift < low) | (shift > high))
    if outside.size:
        j = int(outside[0])
        # only F8's box limits shifts beyond keeping the minimiser inside, which was checked above
        assert info.f_min_holds_on is not None
        start, stop = info.f_min_holds_on
        raise ValueError(
            f"shift[{j}] = {shift[j]:.10g} is too large for {info.name} ({info.title}): the shifted "
            f"problem would evaluate the function outside [{start}, {stop}] per coordinate, where "
            f"it falls below f_min; shift[{j}] must lie in [{low[j]:.10g}, {high[j]:.10g}]"
        )
    return shift


def get_benchmark(name: str, dim: int | None = None, shift: Any = None) -> Problem:
    """Build benchmark ``name`` as a :class:`~island_aoa.problem.Problem`.

    Parameters
    ----------
    name : str
        ``"F1"`` … ``"F23"`` (case-insensitive).
    dim : int, optional
        The dimension of a scalable function (F1–F13), 30 by default.  A
        fixed-dimension function (F14–F23) accepts only None or its own
        dimension.
    shift : array_like, shape (dim,), optional
        Move the landscape: the problem is ``f(x - shift)`` on the same box,
        with minimiser ``x_min + shift`` and the same ``f_min``.  The shifted
        minimiser must stay in the box; for F8 the shift is further limited so
        that no point of the box maps to where Schwefel's function falls below
        ``f_min`` (``shift`` in ``[-166.2994, 25.0962]`` per coordinate).

    Returns
    -------
    Problem
        With ``name``, ``bounds``, ``f_min``, ``x_min`` and, for F7,
        ``noisy=True``; every other problem is ``rowwise`` (its islands are
        evaluated in one call).  It pickles with the standard :mod:`pickle` module.

    Raises
    ------
    ValueError
        For an unknown name, a bad dimension or a shift that moves the minimum.

    See Also
    --------
    random_shift : draw a shift that keeps the minimiser well inside the box.

    Examples
    --------
    >>> import numpy as np
    >>> problem = get_benchmark("F9", dim=5)
    >>> problem.dim, problem.f_min
    (5, 0.0)
    >>> rng = np.random.default_rng(7)
    >>> X = rng.uniform(problem.lower, problem.upper, size=(3, problem.dim))
    >>> problem.evaluate(X).shape
    (3,)
    >>> shifted = get_benchmark("F9", dim=5, shift=random_shift("F9", 5, rng))
    >>> float(shifted.evaluate(shifted.x_min[None, :])[0])
    0.0
    """
    info = _lookup(name)
    dim = _resolve_dim(info, dim)
    lower, upper, x_min = _box(info, dim)
    f_min = info.f_min * dim if info.f_min_per_coordinate else info.f_min
    function, label = info.function, info.name
    if shift is not None:
        shift = _check_shift(info, dim, shift)
        function, label, x_min = ShiftedFunction(function, shift), f"{info.name} shifted", x_min + shift
    return Problem(
        function,
        bounds=(lower, upper),
        name=label,
        f_min=f_min,
        x_min=x_min,
        noisy=info.noisy,
        rowwise=not info.noisy,  # each function reduces along the rows only (see the module docstring)
    )


def random_shift(name: str, dim: int | None, rng: Any, fraction: float = 0.8) -> np.ndarray:
    """Draw a shift that keeps the shifted minimiser inside ``fraction`` of the box.

    The shifted minimiser is uniform on the centred sub-box whose half-widths
    are ``fraction`` times the box's (intersected, for F8, with the shifts
    :func:`get_benchmark` accepts).

    Parameters
    ----------
    name : str
        ``"F1"`` … ``"F23"``.
    dim : int or None
        As for :func:`get_benchmark`.
    rng : numpy.random.Generator or int or SeedSequence
        Source of the draw (passed to :func:`numpy.random.default_rng`).
    fraction : float
        In ``(0, 1]``; 1 allows the whole box.

    Returns
    -------
    ndarray, shape (dim,)
        A shift for ``get_benchmark(name, dim, shift=...)``.

    Examples
    --------
    >>> import numpy as np
    >>> shift = random_shift("F1", 4, np.random.default_rng(0), fraction=0.5)
    >>> bool(np.all(np.abs(shift) <= 50.0))
    True
    """
    info = _lookup(name)
    dim = _resolve_dim(info, dim)
    if (
        isinstance(fraction, bool)
        or not isinstance(fraction, (int, float, np.floating, np.integer))
        or not 0.0 < fraction <= 1.0
    ):
        raise ValueError(f"fraction must be a number in (0, 1]; got {fraction!r}")
    rng = np.random.default_rng(rng)
    lower, upper, x_min = _box(info, dim)
    centre, half_width = (lower + upper) / 2.0, (upper - lower) / 2.0
    low_shift, high_shift = _allowed_shift(info, dim)
    low = np.maximum(centre - fraction * half_width, x_min + low_shift)
    high = np.minimum(centre + fraction * half_width, x_min + high_shift)
    if np.any(low > high):
        raise ValueError(
            f"fraction={fraction} leaves no admissible position for the minimiser of {info.name}; "
            f"use a larger fraction"
        )
    return rng.uniform(low, high) - x_min


BENCHMARKS: dict[str, Problem] = {name: get_benchmark(name) for name in BENCHMARK_INFO}
"""The 23 problems at the paper's dimensions (F1–F13 at 30)."""
