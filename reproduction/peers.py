"""Strong outside baselines at an equal evaluation budget: scipy's DE, CMA-ES, pygmo.

Each runner takes a :class:`~island_aoa.Problem`, a population size, a number
of iterations and a seed, and spends exactly ``pop_size * (maxiter + 1)``
evaluations of the objective (fewer only if the library stops by itself),
counted here by :class:`BudgetRecorder`, never taken from the library.  They
return the same record as our own runs: the final value, the number of
evaluations and the best-so-far value on the common evaluation grid
``pop_size * (k + 1)``, ``k = 1 ... maxiter`` (where our methods end their
iterations), so every method can be drawn on one axis.

``cma`` and ``pygmo`` are optional: :func:`available` says whether one can be
imported (and why not), and the tables skip a missing one with a note.  They
are imported only inside the functions that use them.

>>> from island_aoa import get_benchmark
>>> out = run_scipy_de(get_benchmark("F1", 5), pop_size=10, maxiter=20, seed=3)
>>> out["nfev"], len(out["history"])
(210, 20)
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

import numpy as np

from island_aoa.problem import Problem

__all__ = [
    "CMA_SETTINGS",
    "DE_SETTINGS",
    "PYGMO_ALGORITHMS",
    "BudgetRecorder",
    "available",
    "evaluation_grid",
    "run_cma",
    "run_pygmo",
    "run_scipy_de",
]

#: pygmo algorithms used, with the settings we pass (pygmo's defaults otherwise).
#: ftol = xtol = 0 switch off SADE's own stopping tests, so it spends the whole budget.
PYGMO_ALGORITHMS: dict[str, dict[str, Any]] = {
    "sade": {"variant": 2, "variant_adptv": 1, "ftol": 0.0, "xtol": 0.0},
    "pso": {
        "omega": 0.7298,
        "eta1": 2.05,
        "eta2": 2.05,
        "max_vel": 0.5,
        "variant": 5,
        "neighb_type": 2,
        "neighb_param": 4,
    },
}

#: scipy DE settings besides the population (``init``) and the iterations.
DE_SETTINGS: dict[str, Any] = {
    "strategy": "best1bin",
    "mutation": [0.5, 1.0],
    "recombination": 0.7,
    "updating": "immediate",
    "polish": False,
    "tol": 0.0,
    "atol": 0.0,
    "init": "latinhypercube",
}

#: CMA-ES settings: the library's defaults (population 4 + 3 ln d) with box bounds
#: handled by cma's BoundTransform, started at a uniform random point with
#: sigma0 = 0.3 of the box width, restarted with a doubled population (IPOP) if it
#: stops before the budget is spent.
CMA_SETTINGS: dict[str, Any] = {"sigma0_fraction": 0.3, "restart_popsize_factor": 2}


def available(library: str) -> tuple[bool, str]:
    """Whether ``library`` (``"cma"`` or ``"pygmo"``) imports here, and a note if not."""
    try:
        module = importlib.import_module(library)
    except Exception as exc:  # ImportError, or a broken binary extension
        return (
            False,
            f"{library} is not available ({type(exc).__name__}: {exc}); install it with pip install {library}",
        )
    return True, f"{library} {getattr(module, '__version__', '?')}"


def evaluation_grid(pop_size: int, maxiter: int) -> np.ndarray:
    """Evaluation counts at which histories are recorded: ``pop_size * (k + 1)``, ``k = 1..maxiter``."""
    return pop_size * (np.arange(1, maxiter + 1) + 1)


class BudgetRecorder:
    """The objective as the outside libraries see it: counted, and with a trace.

    Parameters
    ----------
    problem : Problem
        The benchmark; a noisy one gets its noise from ``noise_rng``.
    budget : int
        The largest number of evaluations allowed; one more raises
        ``RuntimeError`` (the runners never ask for it).
    noise_rng : numpy.random.Generator, optional
        Needed if ``problem.noisy``.
    """

    def __init__(self, problem: Problem, budget: int, noise_rng: np.random.Generator | None = None):
        if problem.noisy and noise_rng is None:
            raise ValueError("a noisy problem needs noise_rng")
        self.problem = problem
        self.budget = int(budget)
        self.noise_rng = noise_rng
        self.nfev = 0
        self.best_f = np.inf
        self.best_x: np.ndarray | None = None
        self._trace: list[np.ndarray] = []  # best-so-far after each evaluation, in blocks

    @property
    def remaining(self) -> int:
        return self.budget - self.nfev

    def batch(self, X: Any) -> np.ndarray:
        """Values of the rows of ``X`` (shape ``(n, d)``), NaN stored as +inf."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        if X.shape[0] > self.remaining:
            raise RuntimeError(f"{X.shape[0]} evaluations asked with {self.remaining} left of {self.budget}")
        if self.problem.noisy:
            f = np.asarray(self.problem.evaluate(X, self.noise_rng), dtype=float)
        else:
            f = np.asarray(self.problem.evaluate(X), dtype=float)
        f = np.where(np.isnan(f), np.inf, f)
        running = np.minimum.accumulate(np.concatenate([[self.best_f], f]))[1:]
        i = int(np.argmin(f))
        if f[i] < self.best_f:
            self.best_f, self.best_x = float(f[i]), X[i].copy()
        self._trace.append(running)
        self.nfev += X.shape[0]
        return f

    def scalar(self, x: Any) -> float:
        """The value at one point ``x`` (shape ``(d,)``)."""
        return float(self.batch(np.asarray(x, dtype=float).reshape(1, -1))[0])

    def result(self, grid: np.ndarray) -> dict[str, Any]:
        """``fun``, ``nfev``, ``x`` and ``history`` (best-so-far at each count of ``grid``; NaN past ``nfev``)."""
        trace = np.concatenate(self._trace) if self._trace else np.empty(0)
        grid = np.asarray(grid)
        hist = np.full(grid.shape, np.nan)
        ok = (grid >= 1) & (grid <= trace.size)
        hist[ok] = trace[grid[ok] - 1]
        return {
            "fun": float(self.best_f),
            "nfev": int(self.nfev),
            "x": None if self.best_x is None else self.best_x.tolist(),
            "history": hist.tolist(),
        }


def _noise_rng(problem: Problem, seed: int) -> np.random.Generator | None:
    # the noise stream is a child of the seed, apart from the optimiser's own stream
    return np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0]) if problem.noisy else None


def run_scipy_de(problem: Problem, pop_size: int = 40, maxiter: int = 500, seed: int = 0) -> dict[str, Any]:
    """``scipy.optimize.differential_evolution`` at the budget ``pop_size * (maxiter + 1)``.

    scipy's defaults (``best1bin``, mutation dithered in [0.5, 1),
    recombination 0.7, immediate updating), except: the population is
    ``pop_size`` points (a Latin hypercube drawn from the seed and passed as
    ``init``; scipy's default would be ``15 * d``), ``polish=False`` (the
    L-BFGS-B polish would spend evaluations outside the budget) and
    ``tol = atol = 0`` (no early stop unless the population's values are all
    equal).

    Examples
    --------
    >>> from island_aoa import get_benchmark
    >>> run_scipy_de(get_benchmark("F9", 4), pop_size=8, maxiter=10, seed=1)["nfev"]
    88
    """
    from scipy.optimize import differential_evolution
    from scipy.stats import qmc

    rng = np.random.default_rng(seed)
    lower, upper = problem.bounds
    init = qmc.scale(qmc.LatinHypercube(d=problem.dim, rng=rng).random(pop_size), lower, upper)
    recorder = BudgetRecorder(problem, pop_size * (maxiter + 1), _noise_rng(problem, seed))
    kw = {k: v for k, v in DE_SETTINGS.items() if k != "init"}
    kw["mutation"] = tuple(kw["mutation"])
    differential_evolution(
        recorder.scalar, list(zip(lower, upper, strict=True)), init=init, maxiter=maxiter, rng=rng, **kw
    )
    return recorder.result(evaluation_grid(pop_size, maxiter))


def run_cma(
    problem: Problem, pop_size: int = 40, maxiter: int = 500, seed: int = 0, popsize: int | None = None
) -> dict[str, Any]:
    """CMA-ES (``cma``) at the budget ``pop_size * (maxiter + 1)`` evaluations.

    ``pop_size`` sets only the budget: CMA-ES runs with its own default
    population ``4 + floor(3 ln d)`` (:data:`CMA_SETTINGS`).  The normal draws
    come from a generator seeded with ``seed`` (cma's ``randn`` option), so
    cma never touches numpy's global generator.  When the last generation
    would overrun the budget, only the candidates that fit are evaluated.

    Examples
    --------
    >>> from island_aoa import get_benchmark
    >>> run_cma(get_benchmark("F1", 4), pop_size=8, maxiter=10, seed=1)["nfev"]  # doctest: +SKIP
    88
    """
    import cma

    rng = np.random.default_rng(seed)
    lower, upper = problem.bounds
    recorder = BudgetRecorder(problem, pop_size * (maxiter + 1), _noise_rng(problem, seed))
    while recorder.remaining > 0:
        opts = {
            "bounds": [lower.tolist(), upper.tolist()],
            "randn": lambda *shape: rng.standard_normal(shape),
            "seed": np.nan,  # with our randn cma uses no seed; NaN also keeps it from seeding numpy
            "maxfevals": recorder.remaining,
            "verbose": -9,
            "verb_log": 0,
            "verb_disp": 0,
        }
        if popsize is not None:
            opts["popsize"] = popsize
        x0 = rng.uniform(lower, upper)
        sigma0 = CMA_SETTINGS["sigma0_fraction"] * float(np.min(upper - lower))
        es = cma.CMAEvolutionStrategy(x0, sigma0, opts)
        while recorder.remaining > 0 and not es.stop():
            X = np.asarray(es.ask())
            if X.shape[0] > recorder.remaining:
                recorder.batch(X[: recorder.remaining])
                break
            f = recorder.batch(X)
            es.tell(list(X), f.tolist())
        popsize = CMA_SETTINGS["restart_popsize_factor"] * es.popsize
    return recorder.result(evaluation_grid(pop_size, maxiter))


class _PygmoProblem:
    """A pygmo user-defined problem over a :class:`BudgetRecorder`."""

    def __init__(self, recorder: BudgetRecorder):
        self.recorder = recorder

    def fitness(self, x: Any) -> list[float]:
        return [self.recorder.scalar(x)]

    def get_bounds(self) -> tuple[list[float], list[float]]:
        lower, upper = self.recorder.problem.bounds
        return lower.tolist(), upper.tolist()

    def get_name(self) -> str:
        return self.recorder.problem.name


def run_pygmo(
    problem: Problem, algorithm: str, pop_size: int = 40, maxiter: int = 500, seed: int = 0
) -> dict[str, Any]:
    """pygmo's ``sade`` or ``pso`` (:data:`PYGMO_ALGORITHMS`) for ``maxiter`` generations.

    The population of ``pop_size`` is drawn by pygmo from ``seed`` and
    evaluated once, and each generation evaluates ``pop_size`` trial points:
    ``pop_size * (maxiter + 1)`` evaluations in all.
    """
    import pygmo as pg

    settings = PYGMO_ALGORITHMS[algorithm]
    factory: Callable[..., Any] = {"sade": pg.sade, "pso": pg.pso}[algorithm]
    recorder = BudgetRecorder(problem, pop_size * (maxiter + 1), _noise_rng(problem, seed))
    pop = pg.population(pg.problem(_PygmoProblem(recorder)), size=pop_size, seed=seed % 2**32)
    algo = pg.algorithm(factory(gen=maxiter, seed=(seed + 1) % 2**32, **settings))
    pop = algo.evolve(pop)
    # pygmo works on its own copy of the user problem: read the recorder from there
    inner = pop.problem.extract(_PygmoProblem).recorder
    return inner.result(evaluation_grid(pop_size, maxiter))
