"""``IslandOptimizer``: a run as an object (ask/tell, iteration, checkpoints); ``minimize`` wraps it."""

from __future__ import annotations

import contextlib
import copy
import hashlib
import math
import os
import warnings
import weakref
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .backends.base import Backend, RunSpec
from .backends.dask_backend import DaskBackend, is_dask_target
from .backends.processes import IslandPool, PoolValues, worker_count
from .backends.serial import SerialBackend
from .checkpoint import (
    CheckpointError,
    CheckpointReader,
    check_checksum,
    checkpoint_lock,
    generator_from_state,
    generator_state,
    implausible_state,
    open_checkpoint,
    stack_arrays,
    stack_expected,
    stack_from_arrays,
    state_checksum,
    write_checkpoint,
)
from .coordinator import Coordinator, CoordinatorState, StoppingRules
from .evaluation import GivenValues, MapValues
from .fingerprint import fingerprint
from .island import IslandStack, Strategy, apply_immigrants, split_stack, stack_islands
from .migration import Immigrants, MigrationPolicy
from .polish import Polished, polish
from .problem import Problem, as_problem, check_lower_upper, objective_name
from .settings import (
    DEFAULT_MIGRATION_INTERVAL,
    RunSettings,
    saved_seed,
    scipy_callback,
    signature_with_settings,
)
from .typing import BoundsLike

if TYPE_CHECKING:
    from scipy.optimize import OptimizeResult

__all__ = ["DEFAULT_MIGRATION_INTERVAL", "CheckpointError", "IslandOptimizer"]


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


def _problem(fun: Callable[..., Any] | Problem | None, bounds: BoundsLike, settings: RunSettings) -> Problem:
    """What ``fun`` and ``bounds`` describe, as a :class:`~island_aoa.problem.Problem`."""
    if fun is None:
        if bounds is None:
            raise ValueError("bounds is required when fun is None")
        checked = as_problem(_Unbound(), bounds, vectorized=settings.vectorized)  # bounds and layout checked
        return Problem(_Unbound(), checked.bounds, name="")
    return as_problem(fun, bounds, vectorized=settings.vectorized, args=settings.args)


class IslandOptimizer:
    """A run of (adaptive parallel) AOA or another method, one step at a time.

    Takes the arguments of :func:`~island_aoa.minimize` (see there; they are
    the fields of :class:`~island_aoa.settings.RunSettings`); ``fun`` may be
    None for a run driven only by :meth:`ask` / :meth:`tell`.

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

    @signature_with_settings
    def __init__(
        self, fun: Callable[..., Any] | Problem | None, bounds: BoundsLike = None, **options: Any
    ) -> None:
        self._setup(fun, bounds, RunSettings.from_options(options, type(self).__name__))

    @classmethod
    def from_settings(
        cls, fun: Callable[..., Any] | Problem | None, bounds: BoundsLike, settings: RunSettings
    ) -> IslandOptimizer:
        """The optimiser of ``fun`` over ``bounds`` with ``settings`` (already checked)."""
        optimizer = cls.__new__(cls)
        optimizer._setup(fun, bounds, settings)
        return optimizer

    def _setup(
        self, fun: Callable[..., Any] | Problem | None, bounds: BoundsLike, settings: RunSettings
    ) -> None:
        self.settings = settings
        self.problem = _problem(fun, bounds, settings)
        self.initial = _initial_population(
            settings.init, settings.x0, self.problem, settings.islands or 1, settings.island_size
        )
        self.checkpoint: Path | None = settings.checkpoint  # type: ignore[assignment]
        self._seed_given = settings.seed is not None
        self._coordinator = self._new_coordinator()
        self._state: tuple[IslandStack, ...] | None = None  # islands to resume from
        self._started = False
        self._pending: dict[int, list[Immigrants]] = {}
        self._asked: np.ndarray | None = None
        self._bar: Any = None
        self._broken = False
        self._polished: Polished | None = None
        self._unchecked: frozenset[str] = frozenset()  # settings load() cannot know
        self._initial_digest = _digest(self.initial)
        self._fingerprint = self._objective_fingerprint(fun)
        self._backend, self._owned = self._make_backend(settings.workers)
        try:
            self._resume_if_saved()
        except BaseException:
            self.close()
            raise

    def _objective_fingerprint(self, fun: object) -> str | None:
        """The objective's fingerprint for checkpoints; None (with a warning when it matters) if it has none."""
        if fun is None:
            return None
        digest, reason = fingerprint(self.problem)
        if digest is None and self.checkpoint is not None and self.settings.checkpoint_key is None:
            warnings.warn(
                f"the objective {self.problem.name!r} cannot be fingerprinted ({reason}), so the checkpoint "
                f"{self.checkpoint} is matched to it by name only; pass checkpoint_key='...' to name it",
                UserWarning,
                stacklevel=4,
            )
        return digest

    def _resume_if_saved(self) -> None:
        checkpoint = self.checkpoint
        if checkpoint is None:
            return
        if not self._backend.can_snapshot():
            raise NotImplementedError(
                f"checkpoint= needs a backend that can return its islands' state; "
                f"{type(self._backend).__name__} cannot yet (Backend.snapshot): use workers=1 or a "
                f"map-like workers callable"
            )
        self._hold_lock(checkpoint)
        if checkpoint.exists():
            with open_checkpoint(checkpoint) as reader:
                self._restore(reader)

    def _hold_lock(self, checkpoint: Path) -> None:
        """Hold ``checkpoint``'s lock until :meth:`close` (or until this optimiser is collected)."""
        self._release_lock()
        locks = contextlib.ExitStack()
        locks.enter_context(checkpoint_lock(checkpoint))
        self._lock: weakref.finalize | None = weakref.finalize(self, locks.close)

    def _release_lock(self) -> None:
        lock = getattr(self, "_lock", None)
        if lock is not None:
            lock()
            self._lock = None

    # -- what the settings give ------------------------------------------------

    @property
    def strategy(self) -> Strategy:
        """The step every island takes."""
        return self.settings.strategy

    @property
    def method(self) -> str:
        """The method's name (or the Strategy's repr)."""
        return self.settings.method_name

    @property
    def islands(self) -> int:
        """Number of islands."""
        assert self.settings.islands is not None
        return self.settings.islands

    @property
    def island_size(self) -> int:
        """Members per island."""
        return self.settings.island_size

    @property
    def pop_size(self) -> int:
        """Members over all islands."""
        return self.settings.pop_size

    @property
    def rules(self) -> StoppingRules:
        """When the run stops."""
        return self._coordinator.rules

    @property
    def policy(self) -> MigrationPolicy:
        """When and what migrates."""
        return self._coordinator.policy

    # -- construction helpers -------------------------------------------------

    def _make_backend(self, workers: Any) -> tuple[Backend, bool]:
        if _is_map(workers):
            return SerialBackend(MapValues(workers, self.problem)), True
        if is_dask_target(workers):
            return DaskBackend(workers), True
        if isinstance(workers, Backend):
            return workers, False
        try:
            n = worker_count(workers)
        except TypeError as exc:
            raise TypeError(f"{exc}, a Backend, a Dask client or address, or a map-like callable") from None
        if n == 1:
            return SerialBackend(), True
        if n <= self.islands:  # the islands in n worker processes, a contiguous block each
            return IslandPool(n), True
        # more processes than islands: the islands stay here, each iteration's points are shared out
        pool = IslandPool(n)
        try:
            return SerialBackend(PoolValues(pool, self.problem)), True
        except BaseException:
            pool.close()
            raise

    def _new_coordinator(self) -> Coordinator:
        settings = self.settings
        coordinator_seed = settings.seed_sequence().spawn(self.islands + 1)[0]
        return Coordinator(
            pop_size=settings.pop_size,
            policy=settings.policy,
            rules=settings.rules,
            rng=np.random.default_rng(coordinator_seed),
            callback=None if settings.callback is None else scipy_callback(settings.callback),
            callback_every=settings.callback_every,
            fine=settings.progress,
        )

    def _spec(self) -> RunSpec:
        settings = self.settings
        _, *island_seeds = settings.seed_sequence().spawn(self.islands + 1)
        return RunSpec(
            self.problem,
            settings.strategy,
            tuple(island_seeds),
            settings.island_size,
            settings.maxiter,
            settings.report_size,
            self.initial,
            self._state,
        )

    # -- settings, for checkpoints ----------------------------------------------

    def header_settings(self) -> dict:
        """What a checkpoint must agree on to be resumed by this run (JSON-compatible)."""
        problem = self.problem
        return {
            "objective": problem.name,
            "dim": problem.dim,
            "lower": problem.lower.tolist(),
            "upper": problem.upper.tolist(),
            **self.settings.saved(),
            "initial population (init, x0)": self._initial_digest,
            # last: a change of bounds or settings is named as such, not as a new fingerprint
            "objective fingerprint": self._fingerprint,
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
        if self._state is not None and self._coordinator.done:
            # a finished checkpoint: its result is already whole; nothing runs and nothing is written
            self._started = True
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
        """Step until a stopping rule fires, polish if ``polish=True``; the result."""
        try:
            self._ensure_started()
            while not self.done:
                self._step()  # without the intermediate result step() returns
        finally:
            self._close_bar()
        if self.settings.polish and self._polished is None:
            result = self._coordinator.result()
            budget = None if self.rules.maxfev is None else self.rules.maxfev - int(result.nfev)
            self._polished = polish(self.problem, result.x, float(result.fun), budget)
        return self.result()

    def result(self) -> OptimizeResult:
        """The :class:`~scipy.optimize.OptimizeResult` as of now.

        With ``x``, ``fun``, ``nfev``, ``nit``, ``history``, ``population``,
        ``population_energies``, ``success``, ``status`` and ``message``; after
        :meth:`run` with ``polish=True``, ``x`` and ``fun`` are the polish's,
        its evaluations are in ``nfev`` and the message says what it did.
        """
        if not self._coordinator.reports:
            raise RuntimeError("result() called before the initial population was evaluated")
        result = self._coordinator.result()
        polished = self._polished
        if polished is not None:
            if polished.improved:
                result.x, result.fun = polished.x.copy(), polished.fun
            result.nfev = int(result.nfev) + polished.nfev
            result.message = f"{result.message} {polished.note}"
        return result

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
        state = self._coordinator.state()
        islands_header, arrays = stack_arrays(stack)
        header: dict[str, Any] = {
            "settings": self.header_settings(),
            "coordinator": {"nit": state.nit, "status": state.status, "rng": generator_state(state.rng)},
            "islands": islands_header,
        }
        arrays["history"] = state.history
        header["checksum"] = state_checksum(header, arrays)
        return write_checkpoint(path, header, arrays)

    def _check_saved_settings(self, saved: dict, path: Path) -> None:
        """CheckpointError unless ``saved`` (a header's settings) agrees with this run's."""
        default = set(RunSettings.names("default"))
        for key, value in self.header_settings().items():
            theirs = saved.get(key, "(missing)")
            if key in self._unchecked or key in default:
                continue
            if key == "seed" and not self._seed_given and isinstance(theirs, dict):
                continue  # seed=None: continue the saved stream
            if key == "objective" and "" in (value, theirs):
                continue  # an optimiser without an objective matches any name
            if key == "objective fingerprint" and (
                None in (value, theirs) or self.settings.checkpoint_key is not None or self.problem.name == ""
            ):
                continue  # matched by name (and checkpoint_key) only: see island_aoa.fingerprint
            if theirs != value:
                raise CheckpointError(
                    f"{path} was written by a run with other settings: {key} is {theirs!r} there and "
                    f"{value!r} here; use another checkpoint path or the same settings"
                )

    def _expected_arrays(self, header: dict, path: Path) -> tuple[dict, int]:
        """What this run's state may hold (each array's shape and dtype kinds) and its byte cap."""
        state, islands_part = header.get("coordinator"), header.get("islands")
        nit = state.get("nit") if isinstance(state, dict) else None
        if isinstance(nit, bool) or not isinstance(nit, int) or not 0 <= nit <= self.rules.maxiter:
            raise CheckpointError(f"{path}: the saved iteration count {nit!r} is malformed")
        names = islands_part.get("extra") if isinstance(islands_part, dict) else None
        if not isinstance(names, list) or not all(isinstance(k, str) for k in names):
            raise CheckpointError(f"{path}: the list of strategy arrays ('extra') is malformed")
        shape = (self.islands, self.island_size, self.problem.dim)
        declared = self.strategy.state_shapes(*shape)
        unknown = sorted(set(names) - set(declared))
        if unknown:
            raise CheckpointError(
                f"{path}: the checkpoint holds strategy arrays {unknown} that {type(self.strategy).__name__} "
                f"does not declare (Strategy.state_shapes)"
            )
        extra = {name: (declared[name], "fiub") for name in names}
        expected = {**stack_expected(shape, extra), "history": ((nit,), "f")}
        state_bytes = 8 * sum(math.prod(n or 0 for n in s) for s, _ in expected.values())
        return expected, 2 * state_bytes + 2**20

    def _restore(self, reader: CheckpointReader) -> None:
        header, path = reader.header, reader.path
        saved = header.get("settings")
        if not isinstance(saved, dict):
            raise CheckpointError(f"{path}: the checkpoint has no settings")
        self._check_saved_settings(saved, path)
        if not self._seed_given:
            try:
                self.settings = self.settings.replace(seed=saved_seed(saved["seed"]))
            except (TypeError, ValueError, KeyError) as exc:
                raise CheckpointError(f"{path}: the saved seed is malformed ({exc})") from None
            self._coordinator = self._new_coordinator()
        arrays = reader.arrays(*self._expected_arrays(header, path))
        state = header.get("coordinator")
        if not isinstance(state, dict):
            raise CheckpointError(f"{path}: the checkpoint has no coordinator state")
        history = arrays["history"]
        rng = generator_from_state(state.get("rng"), path, "the coordinator's generator")
        try:
            saved_state = CoordinatorState(state.get("nit"), state.get("status"), history, rng)  # type: ignore[arg-type]
            self._coordinator.restore(saved_state)  # checks what was read
        except ValueError as exc:
            raise CheckpointError(f"{path}: {exc}") from None
        nit = self._coordinator.nit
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
        check_checksum(header, arrays, path)  # after the checks that say what is wrong, when they can
        reason = implausible_state(stack, self._coordinator.state().history, self.island_size)
        if reason:
            raise CheckpointError(f"{path}: the saved state cannot come from a run: {reason}")
        self._state = tuple(split_stack(stack))
        if self._coordinator.done:  # a finished run: its result needs only the reports
            backend = SerialBackend()
            backend.prepare(self._spec())
            self._coordinator.reports = backend.reports()

    @classmethod
    def load(cls, path: str | os.PathLike, fun: Any = None, **options: Any) -> IslandOptimizer:
        """The optimiser saved at ``path``, with ``fun`` bound as its objective.

        ``options`` are the settings that do not change the run (``args``,
        ``workers``, ``callback``, ``callback_every``, ``progress``,
        ``maxtime``, ``checkpoint``, and ``vectorized``, which is saved and
        used unless given), plus ``method`` when the run used a Strategy
        object (it cannot be stored).
        """
        path = Path(path)
        with open_checkpoint(path) as reader:
            return cls._load(reader, fun, options)

    @classmethod
    def _load(cls, reader: CheckpointReader, fun: Any, options: dict[str, Any]) -> IslandOptimizer:
        header, path = reader.header, reader.path
        saved = header.get("settings")
        if not isinstance(saved, dict):
            raise CheckpointError(f"{path}: the checkpoint has no settings")
        allowed = {*RunSettings.names("free"), *RunSettings.names("default"), "method"}
        unknown = set(options) - allowed
        if unknown:
            raise TypeError(
                f"load() takes only options that do not change the run ({', '.join(sorted(allowed))}); "
                f"got {', '.join(sorted(unknown))}"
            )
        try:
            lower, upper = check_lower_upper(saved["lower"], saved["upper"])
            kept = {*RunSettings.names("match"), *RunSettings.names("default")} - {"init", "x0", "seed"}
            values = {name: saved[name] for name in kept}
            values["seed"] = saved_seed(saved["seed"])
            values.update(options, checkpoint=None)
            settings = RunSettings(**values)
        except (KeyError, TypeError, ValueError) as exc:
            raise CheckpointError(f"{path}: the checkpoint's settings are malformed ({exc})") from None
        if (
            fun is not None
            and not isinstance(fun, Problem)
            and saved["objective"] not in ("", objective_name(fun))
        ):
            raise CheckpointError(
                f"{path} was written for the objective {saved['objective']!r}; got {objective_name(fun)!r}"
            )
        opt = cls.from_settings(fun, list(zip(lower.tolist(), upper.tolist(), strict=True)), settings)
        if saved.get("objective") == "":  # written by an optimiser without an objective: any matches
            opt._unchecked = frozenset({"objective fingerprint"})
        # the initial population is past (the islands hold its outcome); its digest cannot be checked
        opt._unchecked = opt._unchecked | {"initial population (init, x0)"}
        opt._restore(reader)
        opt._initial_digest = saved.get("initial population (init, x0)")
        checkpoint = options.get("checkpoint")
        opt.checkpoint = None if checkpoint is None else Path(checkpoint)
        if opt.checkpoint is not None:
            opt._hold_lock(opt.checkpoint)
        return opt

    # -- progress bar -----------------------------------------------------------

    def _open_bar(self) -> None:
        if self.settings.progress and self._bar is None:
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
        self._release_lock()
        if self._owned:
            self._backend.close()

    def __enter__(self) -> IslandOptimizer:
        return self

    def __exit__(self, *exc_info: Any) -> None:
        self.close()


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
