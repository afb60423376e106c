"""The settings of a run: one frozen, validated object from which the rest is derived.

:class:`RunSettings` lists every option :func:`~island_aoa.minimize` and
:class:`~island_aoa.IslandOptimizer` take (their signatures are made from its
fields), checks each once, and gives what the parts of a run need: the
strategy and island layout, the :class:`~island_aoa.coordinator.StoppingRules`,
the :class:`~island_aoa.migration.MigrationPolicy` and the seed.  Each field
says how a checkpoint treats it (``metadata["checkpoint"]``):

- ``"match"``: saved in the header, and a run resumes a file only when its
  value is the same (the method, the island layout, the budget, the seed, ...);
- ``"default"``: saved, and :meth:`IslandOptimizer.load` uses it unless told
  otherwise (``vectorized``);
- ``"free"``: not saved; it may differ between the run that wrote a file and
  the one that resumes it (``workers``, ``callback``, ``maxtime``, ...).
"""

from __future__ import annotations

import copy
import difflib
import inspect
import numbers
from collections.abc import Callable, Mapping
from dataclasses import MISSING, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from .coordinator import StoppingRules
from .island import Strategy
from .methods import METHODS
from .migration import MigrationPolicy
from .typing import ArrayLike, Callback, PathLike, SeedLike, Workers
from .validation import MAX_COUNT, check_bool, check_choice, check_int, check_real

__all__ = [
    "DEFAULT_MIGRATION_INTERVAL",
    "RunSettings",
    "resolve_method",
    "seed_sequence",
    "signature_with_settings",
]

#: T, the local-exchange period; chosen by the study in docs/algorithm.md
DEFAULT_MIGRATION_INTERVAL = 5


def _setting(default: Any, checkpoint: str) -> Any:
    return field(default=default, metadata={"checkpoint": checkpoint})


def seed_sequence(seed: SeedLike) -> np.random.SeedSequence:
    """``seed`` as a SeedSequence: None (fresh entropy), an int, a SeedSequence, a Generator or a RandomState.

    A Generator or a RandomState gives four 63-bit integers as the entropy
    (and is advanced by those draws), so the same generator state gives the
    same run.

    >>> seed_sequence(3).entropy
    3
    >>> seed_sequence(np.random.RandomState(0)).entropy == seed_sequence(np.random.RandomState(0)).entropy
    True
    """
    if seed is None or (isinstance(seed, numbers.Integral) and not isinstance(seed, bool)):
        if seed is not None and int(seed) < 0:
            raise ValueError(
                f"seed must be a non-negative integer, a SeedSequence, a Generator or None; got {seed!r}"
            )
        return np.random.SeedSequence(None if seed is None else int(seed))
    if isinstance(seed, np.random.SeedSequence):
        return seed
    if isinstance(seed, np.random.Generator):
        return np.random.SeedSequence(seed.integers(0, 2**63, size=4).tolist())
    if isinstance(seed, np.random.RandomState):  # scipy's legacy seed: four draws give the entropy
        return np.random.SeedSequence(seed.randint(0, 2**63, size=4, dtype=np.int64).tolist())
    raise TypeError(
        "seed must be a non-negative integer, a numpy SeedSequence, a Generator, a RandomState or None; "
        f"got {type(seed).__name__}"
    )


def resolve_method(method: str | Strategy) -> tuple[Strategy, int]:
    """The step and the default island count of ``method`` (a name or a Strategy).

    >>> resolve_method("APAOA")[1]
    4
    """
    if isinstance(method, Strategy):
        return method, 1
    if not isinstance(method, str) or method.lower() not in METHODS:
        raise ValueError(f"unknown method {method!r}; known methods: {', '.join(sorted(METHODS))}")
    spec = METHODS[method.lower()]
    return spec.strategy, spec.islands


def scipy_callback(callback: Callable[..., Any]) -> Callable[[Any], Any]:
    """``callback`` as a function of the intermediate result, dispatched by its signature as scipy does.

    As scipy 1.17's ``differential_evolution``: a callback whose parameters
    are exactly ``intermediate_result`` (positional or keyword-only) is
    called as ``callback(intermediate_result=res)``; any other is called as
    ``callback(xk, convergence)``, with a copy of the best point and the
    result's ``convergence`` value.  A builtin without a signature is
    called the old way too.

    >>> seen = []
    >>> scipy_callback(lambda xk, convergence=0.0: seen.append((xk.tolist(), convergence)))(
    ...     type("R", (), {"x": np.array([1.0]), "convergence": 0.5})())
    >>> seen
    [([1.0], 0.5)]
    """
    if not callable(callback):
        raise TypeError(f"callback must be callable or None; got {type(callback).__name__}")
    try:
        signature: inspect.Signature | None = inspect.signature(callback)
    except (TypeError, ValueError):  # a builtin without a signature
        signature = None
    if signature is not None and set(signature.parameters) == {"intermediate_result"}:
        return lambda result: callback(intermediate_result=result)
    if signature is not None:
        try:
            signature.bind(None, None)
        except TypeError:
            raise TypeError(
                f"callback{signature} cannot be called either way scipy calls a callback: name its one "
                "parameter intermediate_result to get the OptimizeResult (def callback(intermediate_result): "
                "...), or take two, callback(xk, convergence), for the best point and the convergence value"
            ) from None
    return lambda result: callback(np.copy(result.x), result.convergence)


@dataclass(frozen=True)
class RunSettings:
    """Every option of a run, checked; see :func:`~island_aoa.minimize` for what each means.

    Examples
    --------
    >>> s = RunSettings(method="apaoa", pop_size=40, maxiter=100)
    >>> s.islands, s.island_size, s.policy.interval, s.rules.maxiter
    (4, 10, 5, 100)
    >>> RunSettings(pop_size=42)
    Traceback (most recent call last):
    ...
    ValueError: pop_size must be a multiple of islands with at least 2 individuals per island; got pop_size=42 for islands=4 (try pop_size=40 or 44)
    """

    args: tuple = _setting((), "free")
    method: str | Strategy = _setting("apaoa", "match")
    islands: int | None = _setting(None, "match")
    pop_size: int = _setting(40, "match")
    maxiter: int = _setting(500, "match")
    migration_interval: int = _setting(DEFAULT_MIGRATION_INTERVAL, "match")
    migrants: int = _setting(1, "match")
    workers: Workers = _setting(1, "free")
    seed: SeedLike = _setting(None, "match")
    vectorized: bool | str = _setting(False, "default")
    callback: Callback | None = _setting(None, "free")
    callback_every: str = _setting("epoch", "free")
    init: ArrayLike | None = _setting(None, "match")
    x0: ArrayLike | None = _setting(None, "match")
    maxfev: int | None = _setting(None, "match")
    maxtime: float | None = _setting(None, "free")
    f_target: float | None = _setting(None, "match")
    tol: float | None = _setting(None, "match")
    atol: float | None = _setting(None, "match")
    progress: bool = _setting(False, "free")
    checkpoint: PathLike | None = _setting(None, "free")
    checkpoint_key: str | None = _setting(None, "match")
    polish: bool = _setting(False, "free")

    def __post_init__(self) -> None:
        strategy, default_islands = resolve_method(self.method)
        islands = default_islands if self.islands is None else check_int("islands", self.islands, minimum=1)
        pop_size = check_int("pop_size", self.pop_size, minimum=2)
        if pop_size < 2 * islands or pop_size % islands:
            lo = max(2, pop_size // islands) * islands
            raise ValueError(
                f"pop_size must be a multiple of islands with at least 2 individuals per island; "
                f"got pop_size={pop_size} for islands={islands} (try pop_size={lo} or {lo + islands})"
            )
        # nfev = pop_size * (nit + 1) must fit the islands' int64 counters
        why = f" (pop_size * (maxiter + 1) evaluations must fit a 64-bit counter, pop_size={pop_size})"
        maxiter = check_int(
            "maxiter",
            self.maxiter,
            minimum=0,
            maximum=MAX_COUNT // pop_size - 1,
            why=why,
            integral_float=True,
        )
        migrants = check_int("migrants", self.migrants, minimum=1)
        if islands > 1 and migrants >= pop_size // islands:
            raise ValueError(
                f"migrants must be smaller than the island size ({pop_size // islands} = pop_size / islands); "
                f"got {migrants}"
            )
        self._set(
            args=self.args if isinstance(self.args, tuple) else (self.args,),
            method=self.method.lower() if isinstance(self.method, str) else self.method,
            islands=islands,
            pop_size=pop_size,
            maxiter=maxiter,
            migration_interval=check_int("migration_interval", self.migration_interval, minimum=1),
            migrants=migrants,
            maxfev=self._checked_maxfev(pop_size),
            callback_every=check_choice("callback_every", self.callback_every, ("epoch", "iteration")),
            progress=check_bool("progress", self.progress),
            polish=check_bool("polish", self.polish),
            checkpoint_key=self._checked_key(),
            checkpoint=None if self.checkpoint is None else self._checked_path(self.checkpoint),
        )
        if self.callback is not None:
            scipy_callback(self.callback)  # checked now, not at the first epoch
        self._check_progress()
        self._check_rules()
        object.__setattr__(self, "_strategy", strategy)
        object.__setattr__(self, "_seed", seed_sequence(self.seed))

    def _set(self, **values: Any) -> None:
        for name, value in values.items():
            object.__setattr__(self, name, value)

    def _checked_maxfev(self, pop_size: int) -> int | None:
        if self.maxfev is None:
            return None
        why = " (a 64-bit evaluation counter)"
        maxfev = check_int("maxfev", self.maxfev, minimum=1, maximum=MAX_COUNT, why=why, integral_float=True)
        if maxfev < pop_size:
            raise ValueError(
                f"maxfev must be at least pop_size={pop_size} (the initial population is evaluated "
                f"whole); got {self.maxfev}"
            )
        return maxfev

    def _checked_key(self) -> str | None:
        key = self.checkpoint_key
        if key is not None and not (isinstance(key, str) and 0 < len(key) <= 256 and key.isprintable()):
            raise (ValueError if isinstance(key, str) else TypeError)(
                f"checkpoint_key must be None or a printable string of 1 to 256 characters; got {key!r}"
            )
        return key

    @staticmethod
    def _checked_path(path: PathLike) -> Path:
        checkpoint = Path(path)
        if checkpoint.is_dir():
            raise IsADirectoryError(f"checkpoint must be a file path; {checkpoint} is a directory")
        return checkpoint

    def _check_progress(self) -> None:
        if self.progress:
            try:
                import tqdm  # noqa: F401
            except ImportError:
                raise ImportError(
                    "progress=True needs the tqdm package: pip install 'island_aoa[progress]'"
                ) from None

    def _check_rules(self) -> None:
        def optional(name: str, **limits: Any) -> float | None:
            value = getattr(self, name)
            return None if value is None else check_real(name, value, finite=False, **limits)

        self._set(
            maxtime=optional("maxtime", positive=True),
            f_target=optional("f_target"),
            tol=optional("tol", minimum=0.0),
            atol=optional("atol", minimum=0.0),
        )
        if self.f_target is not None and self.f_target == -np.inf:
            raise ValueError("f_target must be finite or +inf; got -inf (it would never be reached)")

    # -- what the parts of a run need -----------------------------------------------

    @property
    def strategy(self) -> Strategy:
        """The step every island takes."""
        strategy: Strategy = object.__getattribute__(self, "_strategy")
        return strategy

    @property
    def method_name(self) -> str:
        """The method's name (a registry name, or the Strategy's repr)."""
        return self.method if isinstance(self.method, str) else repr(self.method)

    @property
    def island_size(self) -> int:
        """Members per island."""
        assert self.islands is not None
        return self.pop_size // self.islands

    @property
    def rules(self) -> StoppingRules:
        """When the run stops."""
        return StoppingRules(
            maxiter=self.maxiter,
            maxfev=self.maxfev,
            maxtime=self.maxtime,
            f_target=self.f_target,
            tol=self.tol,
            atol=self.atol,
        )

    @property
    def policy(self) -> MigrationPolicy:
        """When and what migrates."""
        return MigrationPolicy(self.migration_interval, self.migrants)

    @property
    def report_size(self) -> int:
        """How many best members each island reports: all of them (the result's ``population``)."""
        return self.island_size

    def seed_sequence(self) -> np.random.SeedSequence:
        """A copy of the run's SeedSequence (spawning from it leaves the settings as they were)."""
        return copy.deepcopy(object.__getattribute__(self, "_seed"))

    # -- checkpoints --------------------------------------------------------------

    @classmethod
    def names(cls, checkpoint: str | None = None) -> tuple[str, ...]:
        """The fields' names (those with that checkpoint treatment, if given), in signature order."""
        return tuple(f.name for f in fields(cls) if checkpoint in (None, f.metadata["checkpoint"]))

    def saved(self) -> dict[str, Any]:
        """The ``"match"`` and ``"default"`` settings as JSON values (``init``/``x0`` are left to the caller)."""
        out: dict[str, Any] = {}
        for name in (*self.names("match"), *self.names("default")):
            if name in ("init", "x0"):
                continue
            value = getattr(self, name)
            out[name] = self.method_name if name == "method" else value
        out["seed"] = _seed_state(object.__getattribute__(self, "_seed"))
        return out

    def replace(self, **changes: Any) -> RunSettings:
        """These settings with ``changes`` (checked again)."""
        values = {name: getattr(self, name) for name in self.names()}
        values.update(changes)
        return RunSettings(**values)

    @classmethod
    def from_options(cls, options: Mapping[str, Any], caller: str) -> RunSettings:
        """``RunSettings(**options)``, an unknown name refused as Python refuses one, with the nearest names."""
        known = cls.names()
        for name in options:
            if name not in known:
                near = difflib.get_close_matches(name, known, n=2)
                hint = f" (did you mean {' or '.join(map(repr, near))}?)" if near else ""
                raise TypeError(f"{caller}() got an unexpected keyword argument {name!r}{hint}")
        return cls(**options)


def _seed_state(seed: np.random.SeedSequence) -> dict[str, Any]:
    entropy = seed.entropy
    return {
        "entropy": entropy.tolist() if isinstance(entropy, np.ndarray) else entropy,
        "spawn_key": list(seed.spawn_key),
        "pool_size": seed.pool_size,
        "n_children_spawned": seed.n_children_spawned,
    }


def saved_seed(saved: Any) -> np.random.SeedSequence:
    """The SeedSequence a checkpoint header stored (KeyError, TypeError or ValueError if malformed)."""
    return np.random.SeedSequence(
        saved["entropy"],
        spawn_key=tuple(saved["spawn_key"]),
        pool_size=saved["pool_size"],
        n_children_spawned=saved["n_children_spawned"],
    )


def signature_with_settings(function: Callable[..., Any]) -> Callable[..., Any]:
    """Give ``function(fun, bounds=None, **options)`` the signature ``(fun, bounds=None, *, <settings>)``.

    The settings are :class:`RunSettings`' fields, with their defaults and
    types, so ``help()``, ``inspect.signature`` and editors show every option
    while the list itself is written once.
    """
    own = inspect.signature(function)
    head = [p for p in own.parameters.values() if p.kind is not inspect.Parameter.VAR_KEYWORD]
    settings = [
        inspect.Parameter(
            f.name,
            inspect.Parameter.KEYWORD_ONLY,
            default=f.default if f.default is not MISSING else inspect.Parameter.empty,
            annotation=f.type,
        )
        for f in fields(RunSettings)
    ]
    function.__signature__ = own.replace(parameters=[*head, *settings])  # type: ignore[attr-defined]
    return function
