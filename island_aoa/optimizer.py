"""``IslandOptimizer``: a run as an object (ask/tell, iteration, checkpoints); ``minimize`` wraps it."""

from __future__ import annotations

import copy
import hashlib
import inspect
import math
import numbers
import os
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .backends.base import Backend, RunSpec
from .backends.dask_backend import DaskBackend, is_dask_target
from .backends.processes import IslandPool, resolve_workers
from .backends.serial import SerialBackend
from .checkpoint import (
    CheckpointError,
    generator_from_state,
    generator_state,
    read_checkpoint,
    stack_arrays,
    stack_from_arrays,
    write_checkpoint,
)
from .coordinator import MESSAGES, Coordinator, StoppingRules
from .evaluation import GivenValues, MapValues
from .island import IslandStack, Strategy, apply_immigrants, split_stack, stack_islands
from .methods import METHODS
from .migration import Immigrants, MigrationPolicy
from .problem import Problem, as_problem, check_lower_upper, objective_name

if TYPE_CHECKING:
    from scipy.optimize import OptimizeResult

__all__ = ["DEFAULT_MIGRATION_INTERVAL", "CheckpointError", "IslandOptimizer"]

#: T, the local-exchange period; chosen by the study in docs/algorithm.md
DEFAULT_MIGRATION_INTERVAL = 5

#: evaluations must fit numpy's int64 counters
_MAX_COUNT = 2**63 - 1


def _check_int(name: str, value: Any, minimum: int, maximum: int = _MAX_COUNT, why: str = "") -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer >= {minimum}; got {value!r} ({type(value).__name__})")
    number = int(value)
    if number < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}; got {value!r}")
    if number > maximum:
        raise ValueError(f"{name} must be an integer <= {maximum}{why}; got {value!r}")
    return number


def _check_real(
    name: str, value: Any, *, positive: bool = False, minimum: float | None = None
) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number or None; got {value!r} ({type(value).__name__})")
    value = float(value)
    if math.isnan(value) or (positive and not value > 0) or (minimum is not None and value < minimum):
        need = "> 0" if positive else f">= {minimum}" if minimum is not None else "a number"
        raise ValueError(f"{name} must be {need}; got {value!r}")
    return value


def seed_sequence(seed: Any) -> np.random.SeedSequence:
    """``seed`` as a SeedSequence: None (fresh entropy), an int, a SeedSequence or a Generator."""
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
    raise TypeError(
        f"seed must be a non-negative integer, a numpy SeedSequence, a Generator or None; got {type(seed).__name__}"
    )


def resolve_method(method: str | Strategy) -> tuple[Strategy, int]:
    """The step and the default island count of ``method`` (a name or a Strategy)."""
    if isinstance(method, Strategy):
        return method, 1
    if not isinstance(method, str) or method.lower() not in METHODS:
        raise ValueError(f"unknown method {method!r}; known methods: {', '.join(sorted(METHODS))}")
    spec = METHODS[method.lower()]
    return spec.strategy, spec.islands


def _check_callback(callback: Any) -> None:
    if callback is None:
        return
    if not callable(callback):
        raise TypeError(f"callback must be callable or None; got {type(callback).__name__}")
    try:
        signature = inspect.signature(callback)
    except (TypeError, ValueError):  # a builtin without a signature: nothing to check
        return
    try:
        signature.bind(object())
    except TypeError:
        raise TypeError(
            f"callback{signature} cannot be called as callback(intermediate_result): island_aoa passes one "
            "OptimizeResult (x, fun, nfev, nit, history); scipy's old form callback(xk, convergence) is "
            "not supported; write def callback(intermediate_result): ..."
        ) from None


def _is_map(workers: Any) -> bool:
    if isinstance(workers, type) and issubclass(workers, Backend):
        raise TypeError(f"workers must be a Backend instance, not the class {workers.__name__}")
    return callable(workers) and not isinstance(workers, Backend) and not is_dask_target(workers)


def _digest(array: np.ndarray | None) -> str | None:
    if array is None:
        return None
    return hashlib.sha256(np.ascontiguousarray(array, dtype=float).tobytes()).hexdigest()


class _Unbound:
    """The objective of an optimiser built with ``fun=None``: values come through ``tell``."""

    def __call__(self, X: np.ndarray) -> np.ndarray:
        raise RuntimeError(
            "this IslandOptimizer has no objective (fun=None): evaluate the points of ask() yourself and "
            "pass their values to tell(), or load it with IslandOptimizer.load(path, fun=...)"
        )


class IslandOptimizer:
    """A run of (adaptive parallel) AOA or another method, one step at a time.

    Takes the arguments of :func:`~island_aoa.minimize` (see there); ``fun``
    may be None for a run driven only by :meth:`ask` / :meth:`tell`.

    Use it as scipy's ``DifferentialEvolutionSolver``: iterate over it
    (``next`` runs one step: an epoch, or one iteration when a stopping rule,
    ``callback_every="iteration"`` or ``progress`` needs it) or call
    :meth:`run`; or ask and tell: :meth:`ask` returns every island's points
    of the next iteration, stacked island by island, and :meth:`tell` takes
    their values.  A loop of ask, evaluate, tell gives exactly what
    :func:`~island_aoa.minimize` gives with the same seed.  Use it as a
    context manager so that worker processes it started are shut down.

    Examples
    --------
    >>> import numpy as np
    >>> from island_aoa import IslandOptimizer
    >>> with IslandOptimizer(None, [(-5, 5)] * 3, maxiter=50, seed=0) as opt:
    ...     while not opt.done:
    ...         X = opt.ask()
    ...         opt.tell(X, (X ** 2).sum(axis=1))
    ...     res = opt.result()
    >>> res.nit, res.nfev, res.status
    (50, 2040, 1)
    """

    def __init__(
        self,
        fun: Callable[..., Any] | Problem | None,
        bounds: Any = None,
        *,
        args: tuple = (),
        method: str | Strategy = "apaoa",
        islands: int | None = None,
        pop_size: int = 40,
        maxiter: int = 500,
        migration_interval: int = DEFAULT_MIGRATION_INTERVAL,
        migrants: int = 1,
        workers: Any = 1,
        seed: Any = None,
        vectorized: bool | str = False,
        callback: Callable[[OptimizeResult], Any] | None = None,
        callback_every: str = "epoch",
        init: Any = None,
        x0: Any = None,
        maxfev: int | None = None,
        maxtime: float | None = None,
        f_target: float | None = None,
        tol: float | None = None,
        atol: float | None = None,
        progress: bool = False,
        checkpoint: str | os.PathLike | None = None,
    ) -> None:
        strategy, default_islands = resolve_method(method)
        islands = default_islands if islands is None else _check_int("islands", islands, 1)
        pop_size = _check_int("pop_size", pop_size, 2)
        migration_interval = _check_int("migration_interval", migration_interval, 1)
        migrants = _check_int("migrants", migrants, 1)
        if pop_size < 2 * islands or pop_size % islands:
            lo = max(2, pop_size // islands) * islands
            raise ValueError(
                f"pop_size must be a multiple of islands with at least 2 individuals per island; "
                f"got pop_size={pop_size} for islands={islands} (try pop_size={lo} or {lo + islands})"
            )
        # nfev = pop_size * (nit + 1) must fit the islands' int64 counters
        why = f" (pop_size * (maxiter + 1) evaluations must fit a 64-bit counter, pop_size={pop_size})"
        maxiter = _check_int("maxiter", maxiter, 1, _MAX_COUNT // pop_size - 1, why)
        if maxfev is not None:
            if isinstance(maxfev, numbers.Integral) and not isinstance(maxfev, bool) and maxfev < pop_size:
                raise ValueError(
                    f"maxfev must be at least pop_size={pop_size} (the initial population is evaluated "
                    f"whole); got {maxfev}"
                )
            why = " (a 64-bit evaluation counter)"
            maxfev = _check_int("maxfev", maxfev, pop_size, _MAX_COUNT, why)
        island_size = pop_size // islands
        if islands > 1 and migrants >= island_size:
            raise ValueError(
                f"migrants must be smaller than the island size ({island_size} = pop_size / islands); got {migrants}"
            )
        _check_callback(callback)
        if callback_every not in ("epoch", "iteration"):
            raise ValueError(f"callback_every must be 'epoch' or 'iteration'; got {callback_every!r}")
        if not isinstance(progress, bool):
            raise TypeError(f"progress must be True or False; got {progress!r}")
        if progress:
            try:
                import tqdm  # noqa: F401
            except ImportError:
                raise ImportError(
                    "progress=True needs the tqdm package: pip install 'island_aoa[progress]'"
                ) from None
        rules = StoppingRules(
            maxiter=maxiter,
            maxfev=maxfev,
            maxtime=_check_real("maxtime", maxtime, positive=True),
            f_target=_check_real("f_target", f_target),
            tol=_check_real("tol", tol, minimum=0.0),
            atol=_check_real("atol", atol, minimum=0.0),
        )
        if rules.f_target is not None and math.isinf(rules.f_target) and rules.f_target < 0:
            raise ValueError("f_target must be finite or +inf; got -inf (it would never be reached)")
        if not isinstance(args, tuple):
            args = (args,)
        if fun is None:
            if bounds is None:
                raise ValueError("bounds is required when fun is None")
            checked = as_problem(_Unbound(), bounds, vectorized=vectorized)  # bounds and layout checked
            problem = Problem(_Unbound(), checked.bounds, name="")
        else:
            problem = as_problem(fun, bounds, vectorized=vectorized, args=args)
        initial = _initial_population(init, x0, problem, islands, island_size)
        seed_given = seed is not None
        seed_seq = seed_sequence(seed)
        if checkpoint is not None:
            checkpoint = Path(checkpoint)
            if checkpoint.is_dir():
                raise IsADirectoryError(f"checkpoint must be a file path; {checkpoint} is a directory")

        self.problem = problem
        self.strategy = strategy
        self.method = method.lower() if isinstance(method, str) else repr(method)
        self.islands, self.island_size, self.pop_size = islands, island_size, pop_size
        self.policy = MigrationPolicy(migration_interval, migrants)
        self.rules = rules
        self.vectorized = vectorized
        self.callback, self.callback_every = callback, callback_every
        self.progress = progress
        self.checkpoint = checkpoint
        self.initial = initial
        self._seed_given = seed_given
        self._seed = seed_seq
        self.report_size = island_size if rules.spread else migrants
        self._workers = workers
        self._coordinator = self._new_coordinator()
        self._state: tuple[IslandStack, ...] | None = None  # islands to resume from
        self._started = False
        self._pending: dict[int, list[Immigrants]] = {}
        self._asked: np.ndarray | None = None
        self._bar: Any = None
        self._broken = False
        self._unchecked: frozenset[str] = frozenset()  # settings load() cannot know
        self._initial_digest = _digest(initial)
        self._backend, self._owned = self._make_backend(workers)
        try:
            if checkpoint is not None and not self._backend.can_snapshot():
                raise NotImplementedError(
                    f"checkpoint= needs a backend that can return its islands' state; "
                    f"{type(self._backend).__name__} cannot yet (Backend.snapshot): use workers=1 or a "
                    f"map-like workers callable"
                )
            if checkpoint is not None and checkpoint.exists():
                self._restore(*read_checkpoint(checkpoint), checkpoint)
        except BaseException:
            self.close()
            raise

    # -- construction helpers -------------------------------------------------

    def _make_backend(self, workers: Any) -> tuple[Backend, bool]:
        if _is_map(workers):
            return SerialBackend(MapValues(workers, self.problem)), True
        if is_dask_target(workers):
            return DaskBackend(workers), True
        if isinstance(workers, Backend):
            return workers, False
        try:
            n = resolve_workers(workers, self.islands)
        except TypeError as exc:
            raise TypeError(f"{exc}, a Backend, a Dask client or address, or a map-like callable") from None
        except ValueError as exc:
            raise ValueError(
                f"{exc}; to evaluate points in parallel whatever the island count, pass a map-like "
                f"callable such as multiprocessing.Pool({workers}).map"
            ) from None
        return (SerialBackend(), True) if n == 1 else (IslandPool(n), True)

    def _new_coordinator(self) -> Coordinator:
        coordinator_seed = self._seed_copy().spawn(self.islands + 1)[0]
        return Coordinator(
            pop_size=self.pop_size,
            policy=self.policy,
            rules=self.rules,
            rng=np.random.default_rng(coordinator_seed),
            callback=self.callback,
            callback_every=self.callback_every,
            fine=self.progress,
        )

    def _seed_copy(self) -> np.random.SeedSequence:
        # spawn() from a copy: the children do not depend on how often this runs, and a
        # SeedSequence passed as seed is left as it was
        return copy.deepcopy(self._seed)

    def _spec(self) -> RunSpec:
        _, *island_seeds = self._seed_copy().spawn(self.islands + 1)
        return RunSpec(
            self.problem,
            self.strategy,
            tuple(island_seeds),
            self.island_size,
            self.rules.maxiter,
            self.report_size,
            self.initial,
            self._state,
        )

    # -- settings, for checkpoints ----------------------------------------------

    def settings(self) -> dict:
        """What a checkpoint must agree on to be resumed by this run (JSON-compatible)."""
        seed = self._seed
        entropy = seed.entropy if not isinstance(seed.entropy, np.ndarray) else seed.entropy.tolist()
        return {
            "objective": self.problem.name,
            "dim": self.problem.dim,
            "lower": self.problem.lower.tolist(),
            "upper": self.problem.upper.tolist(),
            "method": self.method,
            "islands": self.islands,
            "island_size": self.island_size,
            "maxiter": self.rules.maxiter,
            "migration_interval": self.policy.interval,
            "migrants": self.policy.migrants,
            "seed": {
                "entropy": entropy,
                "spawn_key": list(seed.spawn_key),
                "pool_size": seed.pool_size,
                "n_children_spawned": seed.n_children_spawned,
            },
            "initial population (init, x0)": self._initial_digest,
            "maxfev": self.rules.maxfev,
            "f_target": self.rules.f_target,
            "tol": self.rules.tol,
            "atol": self.rules.atol,
        }

    # -- state ----------------------------------------------------------------

    @property
    def done(self) -> bool:
        """Whether a stopping rule has fired (or the callback stopped the run)."""
        return self._coordinator.done

    @property
    def nit(self) -> int:
        """Iterations run so far."""
        return self._coordinator.nit

    def _ensure_started(self) -> None:
        if self._started:
            return
        if isinstance(self.problem.function, _Unbound):
            raise RuntimeError(
                "this IslandOptimizer has no objective (fun=None): use ask() and tell(), "
                "or load it with IslandOptimizer.load(path, fun=...)"
            )
        self._check_usable()
        self._open_bar()
        try:
            reports = self._backend.start(self._spec())
        except BaseException:
            self._fail()
            raise
        self._started = True
        self._coordinator.begin(reports)
        self._state = None
        self._after_step()

    # -- stepping -------------------------------------------------------------

    def step(self) -> OptimizeResult:
        """Run one step (an epoch, or one iteration if a rule needs it); the run so far."""
        self._step()
        return self._coordinator.intermediate()

    def _step(self) -> None:
        if self._asked is not None:
            raise RuntimeError("step() called between ask() and tell(): tell() the values first")
        self._ensure_started()
        self._check_usable()
        if self.done:
            raise StopIteration
        coordinator = self._coordinator
        try:
            reports = self._backend.advance(coordinator.next_length(), self._pending)
        except BaseException:
            self._fail()
            raise
        self._pending = coordinator.observe(reports)
        self._after_step()

    def _fail(self) -> None:
        # the islands may be part-way through a step: nothing consistent can follow
        self._broken = True
        self._close_bar()

    def _check_usable(self) -> None:
        if self._broken:
            raise RuntimeError(
                "this run was interrupted in the middle of a step (an exception above); its islands are in "
                "an undefined state: start a new run, or resume from its last checkpoint"
            )

    def __iter__(self) -> Iterator[OptimizeResult]:
        return self

    def __next__(self) -> OptimizeResult:
        return self.step()

    def run(self) -> OptimizeResult:
        """Step until a stopping rule fires; the result."""
        try:
            self._ensure_started()
            while not self.done:
                self._step()  # without the intermediate result step() returns
        finally:
            self._close_bar()
        return self.result()

    def result(self) -> OptimizeResult:
        """The :class:`~scipy.optimize.OptimizeResult` as of now.

        With ``x``, ``fun``, ``nfev``, ``nit``, ``history``, ``success``, ``status`` and ``message``.
        """
        if not self._coordinator.reports:
            raise RuntimeError("result() called before the initial population was evaluated")
        return self._coordinator.result()

    # -- ask / tell -------------------------------------------------------------

    def _local(self) -> SerialBackend:
        backend = self._backend
        if not isinstance(backend, SerialBackend):
            raise RuntimeError(
                f"ask() and tell() need the islands in this process (workers=1 or a map-like callable); "
                f"this run uses {type(backend).__name__}"
            )
        return backend

    def ask(self) -> np.ndarray:
        """The points to evaluate next, shape ``(pop_size, d)``, island 0's first.

        First the initial population, then each iteration's candidates.  Until
        :meth:`tell` is called, ``ask`` returns the same points again.
        """
        backend = self._local()
        self._check_usable()
        if self._asked is not None:
            return self._asked.reshape(-1, self.problem.dim).copy()
        if not self._started:
            resumed = self._state is not None
            backend.prepare(self._spec())
            self._state = None
            self._started = True
            self._open_bar()
            if resumed:
                self._coordinator.begin(backend.reports())
        if self.done:
            raise RuntimeError(f"the run is over ({self._coordinator.result().message}); nothing to ask")
        backend.receive(self._pending)
        self._pending = {}
        self._asked = backend.ask()
        return self._asked.reshape(-1, self.problem.dim).copy()

    def tell(self, X: Any, y: Any) -> None:
        """Take the values ``y`` (shape ``(pop_size,)``) of the points ``X`` that :meth:`ask` returned."""
        backend = self._local()
        asked = self._asked
        if asked is None:
            raise RuntimeError("tell() called without a pending ask()")
        n, d = asked.shape[0] * asked.shape[1], asked.shape[2]
        X = np.asarray(X, dtype=float)
        if X.shape != (n, d) or not np.array_equal(X, asked.reshape(n, d)):
            raise ValueError(f"tell() takes the points that ask() returned, shape ({n}, {d}), unchanged")
        initial = backend.awaiting_initial
        reports = backend.tell(asked, GivenValues(y))
        self._asked = None
        if initial:
            self._coordinator.begin(reports)
        else:
            self._pending = self._coordinator.observe(reports)
        self._after_step()
        if self.done:
            self._close_bar()

    # -- checkpoints ----------------------------------------------------------

    def _after_step(self) -> None:
        coordinator = self._coordinator
        self._update_bar()
        if self.checkpoint is not None and (coordinator.nit % self.policy.interval == 0 or coordinator.done):
            self.save(self.checkpoint)

    def save(self, path: str | os.PathLike) -> Path:
        """Write the run's whole state to ``path`` atomically (see :mod:`island_aoa.checkpoint`).

        Between steps only (not between :meth:`ask` and :meth:`tell`).
        """
        if self._asked is not None:
            raise RuntimeError("save() called between ask() and tell(): tell() the values first")
        if self._state is not None:  # loaded, not started yet: the loaded islands
            stacks = [copy.deepcopy(s) for s in self._state]
        elif not self._coordinator.reports:
            raise RuntimeError("save() called before the initial population was evaluated")
        else:
            stacks = self._backend.snapshot()
        stack = stacks[0] if len(stacks) == 1 else stack_islands(stacks)
        if self._pending:  # what the next step would apply first
            incoming: dict[int, Sequence[Immigrants]] = dict(self._pending)
            apply_immigrants(stack, self.strategy, incoming)
        coordinator = self._coordinator
        islands_header, arrays = stack_arrays(stack)
        header = {
            "settings": self.settings(),
            "vectorized": self.vectorized,
            "coordinator": {
                "nit": coordinator.nit,
                "status": coordinator.status,
                "rng": generator_state(coordinator.rng),
            },
            "islands": islands_header,
        }
        arrays["history"] = np.concatenate(coordinator.history) if coordinator.history else np.empty(0)
        return write_checkpoint(path, header, arrays)

    def _restore(self, header: dict, arrays: dict[str, np.ndarray], path: Path) -> None:
        saved = header.get("settings")
        if not isinstance(saved, dict):
            raise CheckpointError(f"{path}: the checkpoint has no settings")
        mine = self.settings()
        for key, value in mine.items():
            theirs = saved.get(key, "(missing)")
            if key in self._unchecked:
                continue
            if key == "seed" and not self._seed_given and isinstance(theirs, dict):
                continue  # seed=None: continue the saved stream
            if key == "objective" and "" in (value, theirs):
                continue  # an optimiser without an objective matches any name
            if theirs != value:
                raise CheckpointError(
                    f"{path} was written by a run with other settings: {key} is {theirs!r} there and "
                    f"{value!r} here; use another checkpoint path or the same settings"
                )
        if not self._seed_given:
            s = saved["seed"]
            try:
                self._seed = _saved_seed(s)
            except (TypeError, ValueError, KeyError) as exc:
                raise CheckpointError(f"{path}: the saved seed is malformed ({exc})") from None
            self._coordinator = self._new_coordinator()
        state = header.get("coordinator")
        if not isinstance(state, dict):
            raise CheckpointError(f"{path}: the checkpoint has no coordinator state")
        nit, status = state.get("nit"), state.get("status")
        if not isinstance(nit, int) or not 0 <= nit <= self.rules.maxiter:
            raise CheckpointError(f"{path}: the saved iteration count {nit!r} is malformed")
        if status is not None and status not in range(len(MESSAGES)):
            raise CheckpointError(f"{path}: the saved status {status!r} is malformed")
        history = arrays.get("history")
        if history is None or history.shape != (nit,) or history.dtype.kind != "f":
            raise CheckpointError(f"{path}: the saved history should have {nit} values")
        stack = stack_from_arrays(
            header.get("islands"),
            arrays,
            path,
            (self.islands, self.island_size, self.problem.dim),
            self.problem.bounds,
        )
        if stack.iteration != nit or stack.maxiter != self.rules.maxiter:
            raise CheckpointError(f"{path}: the islands are at iteration {stack.iteration}, the run at {nit}")
        if int(stack.nfev.sum()) != self.pop_size * (nit + 1):
            raise CheckpointError(f"{path}: the saved evaluation counts do not match the iteration count")
        coordinator = self._coordinator
        coordinator.rng = generator_from_state(state.get("rng"), path, "the coordinator's generator")
        coordinator.nit = nit
        coordinator.history = [history.astype(float)] if nit else []
        coordinator.status = status
        self._state = tuple(split_stack(stack))
        if status is not None:  # a finished run: its result needs only the reports
            backend = SerialBackend()
            backend.prepare(self._spec())
            coordinator.reports = backend.reports()
            self._finished_backend = backend

    @classmethod
    def load(cls, path: str | os.PathLike, fun: Any = None, **options: Any) -> IslandOptimizer:
        """The optimiser saved at ``path``, with ``fun`` bound as its objective.

        ``options`` are those of the constructor that do not change the run
        (``args``, ``vectorized``, ``workers``, ``callback``,
        ``callback_every``, ``progress``, ``maxtime``, ``checkpoint``), plus
        ``method`` when the run used a Strategy object (it cannot be stored).
        """
        path = Path(path)
        header, arrays = read_checkpoint(path)
        saved = header.get("settings")
        if not isinstance(saved, dict):
            raise CheckpointError(f"{path}: the checkpoint has no settings")
        allowed = {
            "args",
            "vectorized",
            "workers",
            "callback",
            "callback_every",
            "progress",
            "maxtime",
            "checkpoint",
            "method",
        }
        unknown = set(options) - allowed
        if unknown:
            raise TypeError(
                f"load() takes only options that do not change the run ({', '.join(sorted(allowed))}); "
                f"got {', '.join(sorted(unknown))}"
            )
        try:
            lower, upper = check_lower_upper(saved["lower"], saved["upper"])
            s = saved["seed"]
            seed = _saved_seed(s)
            kwargs = dict(
                method=saved["method"],
                islands=saved["islands"],
                pop_size=saved["islands"] * saved["island_size"],
                maxiter=saved["maxiter"],
                migration_interval=saved["migration_interval"],
                migrants=saved["migrants"],
                maxfev=saved["maxfev"],
                f_target=saved["f_target"],
                tol=saved["tol"],
                atol=saved["atol"],
                vectorized=header.get("vectorized", False),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise CheckpointError(f"{path}: the checkpoint's settings are malformed ({exc})") from None
        kwargs.update(options)
        if (
            fun is not None
            and not isinstance(fun, Problem)
            and saved["objective"] not in ("", objective_name(fun))
        ):
            raise CheckpointError(
                f"{path} was written for the objective {saved['objective']!r}; got {objective_name(fun)!r}"
            )
        checkpoint = kwargs.pop("checkpoint", None)
        opt = cls(fun, list(zip(lower.tolist(), upper.tolist())), seed=seed, **kwargs)
        # the initial population is past (the islands hold its outcome); its digest cannot be checked
        opt._unchecked = frozenset({"initial population (init, x0)"})
        opt._restore(header, arrays, path)
        opt._initial_digest = saved.get("initial population (init, x0)")
        opt.checkpoint = None if checkpoint is None else Path(checkpoint)
        return opt

    # -- progress bar -----------------------------------------------------------

    def _open_bar(self) -> None:
        if self.progress and self._bar is None:
            from tqdm.auto import tqdm

            self._bar = tqdm(
                total=self._coordinator.cap, initial=self._coordinator.nit, unit="it", leave=True
            )

    def _update_bar(self) -> None:
        bar = self._bar
        if bar is None or not self._coordinator.reports:
            return
        coordinator = self._coordinator
        bar.update(coordinator.nit - bar.n)
        best = min(float(r.best_f[0]) for r in coordinator.reports)
        nfev = sum(r.nfev for r in coordinator.reports)
        bar.set_postfix(best=f"{best:.6g}", nfev=nfev, refresh=False)
        if coordinator.done:
            self._close_bar()

    def _close_bar(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    # -- context manager --------------------------------------------------------

    def close(self) -> None:
        """Close the progress bar and whatever backend this optimiser started (not one it was given)."""
        self._close_bar()
        if self._owned:
            self._backend.close()

    def __enter__(self) -> IslandOptimizer:
        return self

    def __exit__(self, *exc_info: Any) -> None:
        self.close()


def _saved_seed(saved: Any) -> np.random.SeedSequence:
    return np.random.SeedSequence(
        saved["entropy"],
        spawn_key=tuple(saved["spawn_key"]),
        pool_size=saved["pool_size"],
        n_children_spawned=saved["n_children_spawned"],
    )


def _initial_population(
    init: Any, x0: Any, problem: Problem, islands: int, island_size: int
) -> np.ndarray | None:
    """``init`` and ``x0`` checked and merged into ``(islands, n, d)`` (NaN rows: random draws)."""
    if init is None and x0 is None:
        return None
    d = problem.dim
    initial = np.full((islands, island_size, d), np.nan)
    if init is not None:
        initial[:] = _points("init", init, (islands * island_size, d), problem).reshape(
            islands, island_size, d
        )
    if x0 is not None:
        try:
            points = np.array(x0, dtype=float)
        except (TypeError, ValueError) as exc:
            raise TypeError(f"x0 must be a point of length {d} or an (m, {d}) array of points") from exc
        if points.ndim == 1:
            points = points[None, :]
        if points.ndim != 2 or points.shape[1] != d or not 1 <= points.shape[0] <= islands * island_size:
            raise ValueError(
                f"x0 must be a point of length {d} or an (m, {d}) array with 1 <= m <= pop_size = "
                f"{islands * island_size}; got shape {np.shape(x0)}"
            )
        points = _points("x0", points, points.shape, problem)
        # point j goes to island j mod I, row j // I: spread across the islands, first rows first
        j = np.arange(points.shape[0])
        initial[j % islands, j // islands] = points
    return initial


def _points(name: str, value: Any, shape: tuple, problem: Problem) -> np.ndarray:
    try:
        points = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(
            f"{name} must be an array of numbers of shape {shape}; got {type(value).__name__}"
        ) from exc
    if points.shape != shape:
        raise ValueError(f"{name} must have shape {shape}; got shape {points.shape}")
    lower, upper = problem.bounds
    outside = ~(
        np.isfinite(points).all(axis=1) & (points >= lower).all(axis=1) & (points <= upper).all(axis=1)
    )
    if outside.any():
        row = int(np.flatnonzero(outside)[0])
        raise ValueError(
            f"{name} row {row} is not a finite point within the bounds "
            f"({int(outside.sum())} of {shape[0]} rows are not): {points[row].tolist()}"
        )
    return points
