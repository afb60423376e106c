"""Type aliases for what the public functions take.

>>> from island_aoa.typing import BoundsLike
>>> bounds: BoundsLike = [(-5, 5)] * 3
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Sequence
from typing import TYPE_CHECKING, Any, TypeAlias

import numpy as np

if TYPE_CHECKING:
    from .backends.base import Backend

__all__ = ["ArrayLike", "BoundsLike", "Callback", "PathLike", "SeedLike", "Workers"]

#: anything ``numpy.asarray`` turns into an array of numbers
ArrayLike: TypeAlias = "np.ndarray | Sequence[Any] | float"

#: box bounds: one ``(low, high)`` pair per dimension, or a ``scipy.optimize.Bounds``
#: (anything with ``lb`` and ``ub``)
BoundsLike: TypeAlias = "Sequence[Sequence[float]] | np.ndarray | Any"

#: a seed: None (fresh entropy), a non-negative int, a SeedSequence, a Generator or a
#: legacy RandomState (a seed is drawn from the latter two)
SeedLike: TypeAlias = (
    "int | np.integer | np.random.SeedSequence | np.random.Generator | np.random.RandomState | None"
)

#: where the work runs: an int (1: this process; N: worker processes; -1: every CPU), a
#: map-like callable ``workers(fun, iterable)``, an ``IslandPool`` or other Backend, a Dask
#: ``Client`` or cluster, or a scheduler address
Workers: TypeAlias = (
    "int | Callable[[Callable[..., Any], Iterable[Any]], Iterable[Any]] | Backend | str | Any"
)

#: ``callback(intermediate_result)`` or scipy's old ``callback(xk, convergence=...)``
Callback: TypeAlias = "Callable[..., Any]"

#: a file path
PathLike: TypeAlias = "str | os.PathLike[str]"
